"""DAgger's takeover letters (lettersim.dagger): the policy writes, then the person; recorded, seeded, checked."""

import json
from dataclasses import replace

import numpy as np
import pytest

from lettersim.autonomy import run_autonomous
from lettersim.dagger import Dagger, aggregate, collect_dagger, takeover
from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.data.demo import CHANNELS
from lettersim.experiments import start_jitter_mm, world_ids
from lettersim.models import load_checkpoint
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


def test_aggregate_refuses_letters_of_another_length():
    base = Dataset.load(data_path("demos", "demos_20ms"))
    d = base[0]
    short = Dataset((replace(d, **{name: getattr(d, name)[:100] for name in CHANNELS}),), {})
    with pytest.raises(ValueError, match="the new letters last 2 s, the base's 15 s"):
        aggregate(base, short)
