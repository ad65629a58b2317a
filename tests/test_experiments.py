import json

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.autonomy import Trial
from lettersim.data import Dataset
from lettersim.experiments import (
    SUCCESS_F1,
    TrialScore,
    evaluate_model,
    height_change,
    score_trial,
    start_pose,
    summarise,
    table_markdown,
    theta_range,
)
from lettersim.metrics import Registration, letter_score, n_strokes, registered_letter_score
from lettersim.models import load_checkpoint
from lettersim.operator import LETTER_A
from lettersim.params import TRUE_SLAVE
from lettersim.paths import data_dir, data_path
from lettersim.sim.kinematics import forward_kinematics
from lettersim.sim.touch import PEN_RADIUS_M, SHOULDER_HEIGHT_M

DATA = data_dir()


def test_start_pose_hovers_over_the_first_stroke():
    theta = start_pose([25.0, 85.0])
    tip = forward_kinematics(theta, TRUE_SLAVE)
    np.testing.assert_allclose((tip[:, 2] + SHOULDER_HEIGHT_M - PEN_RADIUS_M) * 1e3, [40.0, 100.0], atol=1e-9)
    np.testing.assert_allclose(-tip[:, 1] * 1e3, LETTER_A.home_mm[0], atol=1e-9)


def test_n_strokes_counts_pen_downs():
    f = np.zeros(1000)
    f[100:300] = 1.0  # a 200 ms stroke
    f[400:420] = 1.0  # a 20 ms touch: not a stroke
    f[600:900] = 1.0
    assert n_strokes(f, 1e-3) == 2


def test_success_threshold_is_calibrated_on_the_demonstrations():
    ds = Dataset.load(DATA / "demos" / "demos_20ms")
    f1 = [2 * m["coverage"] * m["precision"] / (m["coverage"] + m["precision"]) for m in (d.meta["letter"] for d in ds)]
    assert min(f1) >= 0.97 > SUCCESS_F1  # every human letter clears the bar with room to spare


@pytest.fixture(scope="module")
def human_scores():
    ds = Dataset.load(DATA / "demos" / "demos_20ms")
    inks = [d.pen_xy_mm[d.f_contact_n > 0.05] for d in ds]
    raw = np.array([letter_score(ink, LETTER_A.strokes_mm).f1 for ink in inks])
    registered = np.array([registered_letter_score(ink, LETTER_A.strokes_mm)[0].f1 for ink in inks])
    return raw, registered


def test_human_letters_against_the_one_canonical_a_need_registration(human_scores):
    raw, registered = human_scores
    # the person's letters vary in place, size and slant: against one fixed A at 2 mm, half fail
    assert np.median(raw) < SUCCESS_F1
    # registered within the operator's own range, every one of them is an A again
    assert registered.min() >= 0.97


def test_registration_recovers_a_known_transform():
    true = Registration((3.0, -2.0), 1.08, 0.05)
    strokes = true.apply(LETTER_A.strokes_mm)
    ink = np.concatenate([a + np.linspace(0, 1, 200)[:, None] * (b - a) for a, b in strokes])
    score, fit = registered_letter_score(ink, LETTER_A.strokes_mm)
    assert score.f1 > 0.99 and letter_score(ink, LETTER_A.strokes_mm).f1 < 0.8
    np.testing.assert_allclose(fit.shift_mm, true.shift_mm, atol=0.3)
    assert fit.scale == pytest.approx(1.08, abs=0.01) and fit.rotation_rad == pytest.approx(0.05, abs=0.01)


@pytest.mark.parametrize(
    "what",
    ["one leg", "shifted 15 mm", "a V"],
)
def test_registration_does_not_turn_a_wrong_letter_into_an_a(what):
    s = LETTER_A.strokes_mm
    if what == "one leg":
        strokes = s[:1]
    elif what == "shifted 15 mm":  # beyond the operator's +-6 mm
        strokes = s + np.array([15.0, 0.0])
    else:  # the A upside down, without its bar
        strokes = s[:2] * np.array([1.0, -1.0])
    ink = np.concatenate([a + np.linspace(0, 1, 200)[:, None] * (b - a) for a, b in strokes])
    assert registered_letter_score(ink, s)[0].f1 < SUCCESS_F1


def test_summarise():
    """Success: the share of all letters that succeed (not of runs); the older whole-run rate beside it."""
    rows = [
        TrialScore("plt", 25.0, s, f1, 1.0, 1.0, ok, 3, whole, 0.5, 1.0, 3)
        for s, (f1, ok, whole) in enumerate([(0.9, 3, 0.9), (0.5, 1, 0.85), (0.85, 2, 0.7), (0.1, 0, 0.1)])
    ]
    out = summarise(rows)["25"]
    assert out["success_rate"] == 0.5 and out["letters"] == 12 and out["f1_mean"] == pytest.approx(0.5875)
    assert out["success_rate_whole"] == 0.5 and out["f1_whole_mean"] == pytest.approx(0.6375)
    assert [r.success_rate for r in rows] == [1.0, 1 / 3, 2 / 3, 0.0]
    table = table_markdown({"PLT": summarise(rows)})
    assert "25 mm" in table and "0.59 ± 0.32 (50%)" in table and table.count("\n") == 3


def test_height_change_compares_with_the_same_run_unmoved():
    hc = height_change(
        DATA / "models" / "plt.pt", 55.0, 40.0, at_s=0.8, seeds=2, duration_s=3.0, window_s=0.5, progress=False
    )
    t = hc.moved[0].t_s
    for m, u in zip(hc.moved, hc.unmoved, strict=True):
        before = t < 0.8
        np.testing.assert_array_equal(m.slave[before], u.slave[before])  # one run until the move
        assert not np.array_equal(m.slave[~before], u.slave[~before])
    # the paper drops 15 mm under a pen that was writing: for the 0.5 s after, the moved pen is in
    # the air (no force, no tick where both write), the unmoved one goes on writing at about 0.44 N
    np.testing.assert_array_equal(hc.force_moved_n, [0.0, 0.0])
    assert (hc.force_unmoved_n > 0.3).all() and (hc.both_writing_s == 0.0).all()
    d = hc.to_dict()
    assert d["seeds"] == 2 and d["seeds_writing_in_both"] == 0  # nothing to compare: no made-up means
    for key in ("dtheta2_rad", "dtau2_nm", "force_moved_n", "force_unmoved_n"):
        assert d[key] == {"mean": None, "std": None}, key
    with pytest.raises(ValueError, match="to_mm = 150"):
        height_change(DATA / "models" / "plt.pt", 55.0, 150.0, progress=False)


def test_evaluate_runs_a_checkpoint_and_saves_trials(tmp_path):
    scores = evaluate_model(
        DATA / "models" / "plt.pt", [40.0], seeds=2, duration_s=1.0, save_trials=tmp_path, progress=False
    )
    assert [(s.model, s.height_mm, s.seed) for s in scores] == [("PLT", 40.0, 0), ("PLT", 40.0, 1)]
    saved = sorted(tmp_path.glob("*.npz"))
    assert [p.name for p in saved] == ["PLT_40mm_seed0.npz", "PLT_40mm_seed1.npz"]
    lo, hi = theta_range(load_checkpoint(data_path("models", "plt.pt")).model)
    starts = []
    for path, score in zip(saved, scores, strict=True):
        with np.load(path) as z:
            trial = Trial(**{k: z[k] for k in z.files})
        assert len(trial.ink_xy_mm) > 100  # it wrote (at 1 kHz, over 0.1 s of ink)
        assert score_trial(trial, "PLT", score.seed, lo, hi) == score  # the score of the trial it saved
        starts.append(trial.slave[0, :3])
    assert not np.array_equal(*starts)  # the seeds start the pen in different places


def test_the_strict_score_alone_is_the_full_scores_strict_part():
    """whole_run=False (the protocol's evaluation) leaves out only the whole-run scores: every
    strict figure, force and stroke is the full score's to the bit."""
    from dataclasses import replace

    path = DATA / "models" / "plt.pt"
    full = evaluate_model(path, [25.0, 55.0], seeds=1, duration_s=3.0, progress=False)
    strict = evaluate_model(path, [25.0, 55.0], seeds=1, duration_s=3.0, progress=False, whole_run=False)
    assert all(np.isnan(s.f1_whole) and np.isnan(s.f1_unregistered) for s in strict)
    assert all(np.isfinite(s.f1_whole) and np.isfinite(s.f1_unregistered) for s in full)
    assert [replace(s, f1_whole=0.0, f1_unregistered=0.0) for s in strict] == [
        replace(s, f1_whole=0.0, f1_unregistered=0.0) for s in full
    ]


def test_a_checkpoints_height_change_runs_once_per_process(tmp_path, monkeypatch):
    """height_change_once: the same checkpoint bytes and seeds (wherever the file lies) give the runs
    of the first call; other seeds or other bytes run afresh."""
    from lettersim import experiments

    calls = []

    def counting(path, seeds, progress):
        calls.append((path.name, seeds))
        return ("change", path.name, seeds)

    monkeypatch.setattr(experiments, "height_change", counting)
    unique = np.random.default_rng().bytes(32)  # bytes no other test's checkpoint has
    a, same, other = tmp_path / "a.pt", tmp_path / "same.pt", tmp_path / "other.pt"
    a.write_bytes(unique)
    same.write_bytes(unique)
    other.write_bytes(unique + b"!")
    first = experiments.height_change_once(a, 2)
    assert experiments.height_change_once(same, 2) is first and calls == [("a.pt", 2)]
    experiments.height_change_once(a, 3)
    experiments.height_change_once(other, 2)
    assert calls == [("a.pt", 2), ("a.pt", 3), ("other.pt", 2)]


def test_height_changes_run_in_worker_processes_are_the_same_runs(monkeypatch):
    from lettersim import experiments

    paths = [DATA / "models" / "seeds" / f"{m}_seed1.pt" for m in ("plt", "conv")]
    experiments.height_changes_at_once(paths, 2, jobs=2)
    monkeypatch.setattr(experiments, "height_change", None)  # what the workers ran is read, not run again
    runs = [experiments.height_change_once(p, 2) for p in paths]
    monkeypatch.undo()
    for p, got in zip(paths, runs, strict=True):
        here = height_change(p, seeds=2, progress=False)
        assert got.to_dict() == here.to_dict()
        for a, b in zip([*got.moved, *got.unmoved], [*here.moved, *here.unmoved], strict=True):
            assert np.array_equal(a.slave, b.slave) and np.array_equal(a.ink_xy_mm, b.ink_xy_mm)
    with pytest.raises(ValueError, match="jobs = 0"):
        experiments.height_changes_at_once(paths, 2, jobs=0)


def test_evaluate_cli_prints_one_json_line(capsys):
    args = [
        "evaluate",
        "--model",
        str(DATA / "models" / "conv.pt"),
        "--heights-mm",
        "25",
        "--seeds",
        "1",
        "--duration-s",
        "0.5",
        "--json",
    ]
    assert main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    scores = evaluate_model(data_path("models", "conv.pt"), [25.0], seeds=1, duration_s=0.5, progress=False)
    want = {"model": args[2], "heights_mm": [25.0], "seeds": 1, "per_height": summarise(scores)}
    assert json.loads(lines[0]) == json.loads(json.dumps(want))  # the library's numbers, as JSON


@pytest.mark.parametrize(
    "kwargs, match",
    [({"heights_mm": [120.0]}, r"heights_mm\[0\] = 120.0 mm"), ({"heights_mm": [40.0], "seeds": 0}, "seeds = 0")],
)
def test_evaluate_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        evaluate_model(DATA / "models" / "plt.pt", duration_s=0.5, progress=False, **kwargs)


def test_table_markdown_without_f1_shows_the_success_shares_only():
    """What notebook 06 checks in CI: verdicts, which do not move with a CPU's last bits."""
    summaries = {"PLT": {"55": {"f1_mean": 0.91, "f1_std": 0.02, "success_rate": 2 / 3}}}
    assert table_markdown(summaries, f1=False).splitlines()[2] == "| PLT | 67% |"
    assert table_markdown(summaries).splitlines()[2] == "| PLT | 0.91 ± 0.02 (67%) |"
