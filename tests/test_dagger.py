"""DAgger's takeover letters (lettersim.dagger): the policy writes, then the person; recorded, seeded, checked."""

import json
from dataclasses import replace

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.autonomy import run_autonomous
from lettersim.dagger import Dagger, aggregate, collect_dagger, takeover
from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.data.demo import CHANNELS
from lettersim.experiments import start_jitter_mm, world_ids
from lettersim.metrics import Registration
from lettersim.models import load_checkpoint
from lettersim.operator import LETTER_A
from lettersim.operator.teleop import start_pose
from lettersim.paths import data_path

PLT = str(data_path("models", "seeds", "plt_seed1.pt"))  # a shipped seed that sets off down the wrong leg
HAND_S = 1.0  # the handover of the short letters below [s]: the policy has left the apex by then


@pytest.fixture(scope="module")
def plt():
    return load_checkpoint(PLT).model


@pytest.fixture(scope="module")
def letter(plt):
    """One 3 s takeover letter at 40 mm, evaluation seed 2000: the policy until 1 s, then the person."""
    return takeover(plt.stepper(), [40.0], [2000], [HAND_S], 3.0, trial_ids=[7], seed=3, progress=False)[0]


def test_a_takeover_letter_is_the_policys_run_until_the_handover_then_the_persons(plt, letter):
    alone = run_autonomous(
        plt.stepper(),
        [40.0],
        3.0,
        theta0=start_pose([40.0], jitter_mm=start_jitter_mm([2000])),
        seed=0,
        world_ids=world_ids([40.0], [2000]),
        progress=False,
    )[0]
    k = int(round(HAND_S / 0.02))  # model ticks before the handover
    # until the handover the slave moves as in the policy's evaluation run, bit for bit
    np.testing.assert_array_equal(letter.theta_s[::20][:k], alone.slave[:k, :3])
    np.testing.assert_array_equal(letter.tau_res_s[::20][:k], alone.slave[:k, 6:])
    # the master channels are the policy's command, each output at the time it predicts (20 ms on)
    np.testing.assert_allclose(letter.theta_m[20 : 20 * k : 20], alone.reference[: k - 1, :3], atol=1e-12)
    assert not letter.f_hand_m[: 20 * k].any()  # no hand on the master while the policy writes
    # then the person holds the master: its hand pushes, and the slave leaves the policy's path
    assert np.abs(letter.f_hand_m[20 * k :]).max() > 0.1  # N
    assert np.abs(letter.theta_s[::20][k + 10 : 150] - alone.slave[k + 10 : 150, :3]).max() > 1e-2  # rad
    # it lifts the pen first (the reach), so no ink is laid while it carries the stylus
    assert letter.f_contact_n[20 * k + 300 : 20 * k + 1200].max() < 0.05  # N
    meta = letter.meta["dagger"]
    assert meta["evaluation_seed"] == 2000 and meta["handover_s"] == HAND_S and meta["taken_over"] is True
    assert meta["strokes_left"] == [s for s, c in enumerate(meta["strokes_drawn"]) if c < 0.7]
    # nothing drawn yet: the person writes the A where the run's start put it (the arm's x, y are the paper's y, -x)
    assert meta["placed"] is None and meta["strokes_left"] == [0, 1, 2]
    jitter = start_jitter_mm([2000])[0]
    np.testing.assert_allclose(letter.reference_strokes_mm, LETTER_A.strokes_mm + [-jitter[1], jitter[0]])


def test_a_stroke_the_policy_drew_is_not_written_again_and_the_rest_joins_it(plt):
    late = takeover(plt.stepper(), [40.0], [2000], [3.76], 7.5, progress=False)[0]  # the right leg drawn by then
    meta = late.meta["dagger"]
    assert meta["strokes_left"] == [0, 2] and meta["strokes_drawn"][1] >= 0.7
    reg = meta["placed"]  # the A the drawn leg belongs to, as the strict score registers it
    jitter = start_jitter_mm([2000])[0]
    start = LETTER_A.strokes_mm + [-jitter[1], jitter[0]]
    placed = Registration(tuple(reg["shift_mm"]), reg["scale"], reg["rotation_rad"]).apply(start)
    np.testing.assert_allclose(late.reference_strokes_mm, placed, atol=1e-9)
    # the person's first ink lands at the left leg's start (the apex) of that A, not where the policy was
    after = late.ink_mask & (np.arange(len(late)) >= 3760)
    first = late.pen_xy_mm[np.flatnonzero(after)[0]]
    assert np.linalg.norm(first - placed[0, 0]) < 2.0  # mm


def test_a_takeover_letter_is_the_same_alone_as_in_a_batch_and_from_the_same_seed(plt, letter):
    pair = takeover(
        plt.stepper(), [70.0, 40.0], [2001, 2000], [2.0, HAND_S], 3.0, trial_ids=[8, 7], seed=3, progress=False
    )
    for name in ("theta_m", "theta_s", "f_hand_m", "pen_xy_mm"):
        np.testing.assert_array_equal(getattr(pair[1], name), getattr(letter, name))
    other = takeover(plt.stepper(), [40.0], [2000], [HAND_S], 3.0, trial_ids=[7], seed=4, progress=False)[0]
    assert np.abs(other.f_hand_m - letter.f_hand_m).max() > 1e-3  # another person's seed, another hand


def test_the_new_letters_name_their_policy_and_handover_and_repeat_from_the_seed(tmp_path):
    cfg = Dagger((PLT,), (2000,), (40.0,), (0.5, 2.5), seed=5)
    first = collect_dagger(cfg, duration_s=3.0, progress=False)
    again = collect_dagger(cfg, duration_s=3.0, progress=False)
    (d,) = first.demos
    np.testing.assert_array_equal(d.theta_m, again[0].theta_m)
    np.testing.assert_array_equal(d.pen_xy_mm, again[0].pen_xy_mm)
    meta = d.meta["dagger"]
    assert meta["policy"] == {"file": PLT, "sha256": file_sha256(PLT), "model": "PLT"}
    assert 0.5 <= meta["handover_s"] <= 2.5 and meta["handover_s"] == cfg.handovers([100_000])[0]
    assert {"legible", "coverage", "precision"} <= set(d.meta["letter"]) and "success" in d.meta["strict"]
    assert first.meta["dagger"]["round"]["evaluation_seeds"] == [2000]
    moved = collect_dagger(Dagger((PLT,), (2000,), (40.0,), (0.5, 2.5), seed=6), duration_s=3.0, progress=False)
    assert moved[0].meta["dagger"]["handover_s"] != meta["handover_s"]  # another seed, another handover
    # saved and read back, the record is the same
    first.save(tmp_path / "dagger_1ms")
    assert Dataset.load(tmp_path / "dagger_1ms")[0].meta["dagger"] == json.loads(json.dumps(meta))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"models": ()}, "models is empty"),
        ({"models": ("nowhere.pt",)}, "model nowhere.pt: no such checkpoint file"),
        ({"evaluation_seeds": (4,)}, r"evaluation_seeds\[0\] = 4 is out of range; allowed: whole numbers in \[2000, "),
        ({"evaluation_seeds": (1000,)}, r"evaluation_seeds\[0\] = 1000 is out of range"),
        ({"evaluation_seeds": (2000, 2000)}, "each seed once"),
        ({"heights_mm": (40.0, 25.0)}, r"heights_mm = \[40.0, 25.0\] mm: DAgger collects at the trained heights only"),
        ({"handover_s": (3.0, 2.0)}, r"handover_s\[1\] = 2.0 s is out of range; allowed: \[3.0, 14.0\] s"),
        ({"handover_s": (0.5, 20.0)}, r"handover_s\[1\] = 20.0 s is out of range; allowed: \[0.5, 14.0\] s"),
        ({"handover_s": (1.0,)}, "give two times"),
        ({"seed": -1}, r"seed = -1 is out of range"),
    ],
)
def test_a_bad_round_is_a_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Dagger(**({"models": (PLT,)} | kwargs))


SIDECAR = str(data_path("demos", "demos_20ms.json"))
BAD_CLI = {  # flags after `collect --out DIR`, the one line after "error: "
    "a protocol seed": (["--dagger-models", PLT, "--dagger-seeds", "3"], "evaluation_seeds[0] = 3 is out of range"),
    "an unlearned height": (["--dagger-models", PLT, "--heights-mm", "55"], "heights_mm = [55.0] mm: DAgger"),
    "a late handover": (["--dagger-models", PLT, "--handover-s", "1", "15"], "handover_s[1] = 15.0 s is out of range"),
    "a short letter": (["--dagger-models", PLT, "--duration-s", "5"], "duration_s = 5 s: DAgger's letters last as"),
    "DART as well": (["--dagger-models", PLT, "--push-nm", "0.002"], "--push-nm and --dagger-models are two ways"),
    "trials": (["--dagger-models", PLT, "--trials", "3"], "--trials does not go with --dagger-models"),
    "no models": (["--dagger-seeds", "2000"], "--dagger-seeds goes with --dagger-models"),
    "not a checkpoint": (["--dagger-models", SIDECAR], f"{SIDECAR}: cannot be read as a checkpoint"),
}


@pytest.mark.parametrize("case", list(BAD_CLI))
def test_collect_refuses_a_bad_dagger_round_before_any_folder(case, tmp_path, capsys):
    flags, why = BAD_CLI[case]
    assert main(["collect", "--out", str(tmp_path / "x" / "deep"), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {why}") and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_collect_adds_the_new_letters_to_the_shipped_ones_and_leaves_those_as_they_are(tmp_path, capsys):
    shipped = data_path("demos", "demos_20ms.npz")
    before = file_sha256(shipped)
    out = tmp_path / "dagger"
    argv = ["collect", "--dagger-models", PLT, "--heights-mm", "10", "--dagger-seeds", "2003", "--out", str(out)]
    assert main([*argv, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert (result["demos"], result["new"]) == (46, 1)
    assert file_sha256(shipped) == before
    base, new = Dataset.load(data_path("demos", "demos_20ms")), Dataset.load(out / "dagger_1ms")
    both = Dataset.load(out / "demos_20ms")
    assert len(both) == 46 and new.period_s == 0.001 and both.period_s == base.period_s
    for name in ("theta_m", "theta_s", "tau_res_s", "pen_xy_mm"):
        np.testing.assert_array_equal(both.stack(name)[:45], base.stack(name))
    assert [d.meta for d in both.demos[:45]] == [d.meta for d in base.demos]
    assert both[45].meta["dagger"]["policy"]["file"] == PLT
    record = both.meta["dagger_rounds"][-1]
    assert (record["n_base"], record["n_new"]) == (45, 1) and record["base"].endswith("demos_20ms")
    made_here = ("dagger_rounds", "n_demos")
    assert {k: v for k, v in both.meta.items() if k not in made_here} == {
        k: base.meta[k] for k in base.meta if k not in made_here
    }
    # the shipped folder itself is refused, naming the file, unless told
    assert main([*argv[:-1], str(data_path("demos"))]) == 2
    assert "demos_20ms.npz" in capsys.readouterr().err and file_sha256(shipped) == before


def test_aggregate_refuses_letters_of_another_length():
    base = Dataset.load(data_path("demos", "demos_20ms"))
    d = base[0]
    short = Dataset((replace(d, **{name: getattr(d, name)[:100] for name in CHANNELS}),), {})
    with pytest.raises(ValueError, match="the new letters last 2 s, the base's 15 s"):
        aggregate(base, short)
