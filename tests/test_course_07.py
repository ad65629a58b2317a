"""The course on notebook 07: student version, grading, each check (right and wrong), no leaked answers.

The shipped sweep (data/sweep) gets regenerated: every expected answer about it is computed here
from the grid, as the checks do, never typed in.
"""

import math

import nbformat
import numpy as np
import pytest
from course_answers import answer_strings
from course_support import course_tests, leaked, text_before

from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb07_sampling_periods as checks
from lettersim.data import g_low_rad_s
from lettersim.studies.sweep import SweepConfig, SweepGrid

NB07, graded_student, TestBasics = course_tests("07_sampling_period_explorer.ipynb", checks, 9, 4, 9.0)


# -- exercise 1: g_LOW for st_d = 300 ms and each channel's share below it -------------------------


@pytest.fixture(scope="module")
def shares_300():
    g = g_low_rad_s(0.3)
    return g, {c: checks.kept_share(c, g)[0] for c in checks.CHANNELS}


def test_glow_cutoff_check(shares_300):
    g, shares = shares_300
    assert g == pytest.approx(math.pi / 0.3)
    assert checks.least_below(g) == [["dtheta_s"]] * 3  # the velocity keeps the least, beyond the spread
    right = checks.check_glow_cutoff("dtheta_s", g, shares)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    for wrong in ("theta_s", "tau_res_s"):  # the measurement's point, and not a word of the outcome
        v = checks.check_glow_cutoff(wrong, g, shares)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "your measurement is right" in v.message
        assert "dtheta_s" not in v.message and " %" not in v.message
    v = checks.check_glow_cutoff("dtheta_s", 2 * g, shares)  # the prediction's point; the cut-off unsaid
    assert v.points == 1.0 and f"{g:.2f}" not in v.message
    for bad_g, hint in ((2 * g, "sampling frequency"), (g / (2 * math.pi), "in Hz"), (g_low_rad_s(0.4), "before")):
        v = checks.check_glow_cutoff("dtheta_s", bad_g, shares)
        assert not v.passed and hint in v.message
    assert "must be a number" in checks.check_glow_cutoff("dtheta_s", "fast", shares).message
    tau = checks.kept_share("tau_res_s", g)
    nudged = {**shares, "tau_res_s": tau[0] + np.maximum(1.5 * tau[1], 0.0005)}  # within the spread
    assert checks.check_glow_cutoff("dtheta_s", g, nudged).passed
    far = {**shares, "tau_res_s": tau[0] + 3 * tau[1] + 2e-3}
    assert not checks.check_glow_cutoff("dtheta_s", g, far).passed
    percent = {**shares, "theta_s": 100 * shares["theta_s"]}
    assert "not percent" in checks.check_glow_cutoff("dtheta_s", g, percent).message
    above = {**shares, "dtheta_s": 1 - shares["dtheta_s"]}
    assert "share above" in checks.check_glow_cutoff("dtheta_s", g, above).message
    swapped = {**shares, "dtheta_s": shares["theta_s"]}
    assert "another channel" in checks.check_glow_cutoff("dtheta_s", g, swapped).message
    assert "three finite shares" in checks.check_glow_cutoff("dtheta_s", g, {**shares, "theta_s": [0.9]}).message
    assert "keys" in checks.check_glow_cutoff("dtheta_s", g, shares["theta_s"]).message
    assert checks.check_glow_cutoff(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_glow_cutoff("dtheta_s", None, None).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_glow_cutoff("velocity", g, shares).message


# -- exercise 2: the longest hold of each group keeping 98 % ------------------------------------------


def test_hold_98_check():
    theta_ok, _ = checks.accepted_holds("theta_s")
    tau_ok, table = checks.accepted_holds("tau_res_s")
    kept, se = table[tau_ok[0]]
    assert (kept + 2 * se >= 0.98).all()  # the accepted holds are computed, not typed: they keep 98 % ...
    assert max(tau_ok) < 0.4 <= min(theta_ok)  # ... and the torque may not be held as long as PLT holds theta
    th, ta = max(theta_ok), min(tau_ok)
    right = checks.check_hold_98("no", th, ta)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    wrong = checks.check_hold_98("yes", th, ta)
    assert not wrong.passed and wrong.points == 1.0 and "your prediction is not what the check finds" in wrong.message
    assert f"{ta * 1e3:.0f} ms" not in wrong.message and ": no" not in wrong.message  # the outcome unsaid
    too_long = checks.check_hold_98("no", th, round(max(tau_ok) + 0.02, 2))
    assert not too_long.passed and too_long.points == 1.0 and "try shorter" in too_long.message
    too_short = checks.check_hold_98("no", round(min(theta_ok) - 0.04, 2), ta)
    assert not too_short.passed and "try longer" in too_short.message
    assert "not a multiple of 20 ms" in checks.check_hold_98("no", th, ta + 0.005).message
    assert "not ms" in checks.check_hold_98("no", th * 1e3, ta).message
    assert "positive number" in checks.check_hold_98("no", th, "long").message
    assert checks.check_hold_98(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_hold_98("no", th, None).message.startswith(NOT_DONE)
    assert "'yes' or 'no'" in checks.check_hold_98("maybe", th, ta).message


def test_hold_98_group_needs_every_joint_and_accepts_ties(monkeypatch):
    """A synthetic group: joint 3 binds; 260 ms ties with 98 % within the spread, 280 ms clearly fails."""
    binding = {0.24: (0.983, 1e-4), 0.26: (0.9795, 5e-4), 0.28: (0.975, 1e-4)}

    def fake(name, cutoff_rad_s):
        t = round(math.pi / cutoff_rad_s, 6)
        kept, se = binding.get(t, (0.999 if t < 0.24 else 0.96, 1e-4))
        return np.array([0.999, 0.999, kept]), np.full(3, se)

    monkeypatch.setattr(checks, "kept_share", fake)
    monkeypatch.setattr(checks, "suggest_period", lambda *a, **k: np.array([1.0, 1.0, 0.24]))
    ok, _ = checks.accepted_holds("tau_res_s")
    assert ok == [0.24, 0.26]  # the library's 240 ms and its neighbour within the spread; not joint 1's 1 s


# -- exercise 3: a small sweep of one's own -------------------------------------------------------------


def _small(**changes) -> SweepConfig:
    kw = dict(theta_periods_s=(0.02, 1.0), tau_periods_s=(0.02,), heights_mm=(55.0,), seeds=(0, 1), epochs=5)
    return SweepConfig(**{**kw, "duration_s": 15.0, **changes})


def _live(f1_seeds, thetas=(0.02, 1.0)) -> SweepGrid:
    """A small sweep's grid, as ``load_sweep`` gives it: one tau column at 20 ms."""
    f1_seeds = np.asarray(f1_seeds, dtype=float)[:, None, :]  # (n_theta, 1, n_seeds)
    return SweepGrid(np.array(thetas), np.array([0.02]), f1_seeds.mean(axis=2), f1_seeds)


def test_live_sweep_check_grades_the_prediction_and_the_reading_apart():
    worse = _live([[0.80, 0.82, 0.81], [0.30, 0.32, 0.31]])  # 1 s: far below, tight
    diff, three = 0.31 - 0.81, _small(seeds=(0, 1, 2))
    right = checks.check_live_sweep("worse", three, diff, "worse", grid=worse)
    assert right.passed and right.points == 3.0 and right.message.startswith("correct")
    guess = checks.check_live_sweep("same", three, round(diff, 2), "worse", grid=worse)
    assert guess.points == 2.0 and "your prediction is not what the check finds (0 of 1 point)" in guess.message
    assert "reads worse" not in guess.message  # a wrong prediction is not told the reading
    for reading in ("same", "better"):
        v = checks.check_live_sweep("worse", three, diff, reading, grid=worse)
        assert not v.passed and v.points == 1.0 and "standard errors" in v.message
        assert "your prediction is right (1 point): a sweep of 3 seeds and 5 updates reads worse" in v.message
    assert "the sign" in checks.check_live_sweep("worse", three, -diff, "worse", grid=worse).message
    assert "Hint" in checks.check_live_sweep("worse", three, diff + 0.05, "worse", grid=worse).message
    overlap = _live([[0.8, 0.4], [0.5, 0.6]])  # lower on average, seeds overlap
    assert checks.check_live_sweep("same", _small(), -0.05, "same", grid=overlap).passed
    assert checks.check_live_sweep("worse", _small(), -0.05, "worse", grid=overlap).points == 0.0
    zeros = _live([[0.0, 0.0], [0.0, 0.0]])  # FAST-sized runs may write nothing
    assert checks.check_live_sweep("same", _small(), 0.0, "same", grid=zeros).passed


def test_live_sweep_check_runs_the_students_sweep_itself():
    """The grid judged is the check's own run of ``small``: a reading made up for another grid
    earns nothing, the reading of the run earns its points."""
    grid = checks.run_small_sweep(_small())
    diff, accepted, _, _ = checks.live_outcome(grid)
    reading = sorted(accepted)[0]
    assert checks.check_live_sweep(reading, _small(), diff, reading).passed
    v = checks.check_live_sweep(reading, _small(), diff + 0.3, reading)
    assert v.points == 1.0 and "f1_diff" in v.message
    assert not any(checks.check_live_sweep(r, _small(), diff, r).points for r in {"better", "worse"} - accepted)


def test_live_sweep_check_wants_the_asked_sweep():
    run = _live([[0.8, 0.4], [0.5, 0.6]])
    for cfg, hint in (
        (_small(theta_periods_s=(0.02, 0.8)), "theta_periods_s"),
        (_small(tau_periods_s=(0.2,)), "tau_periods_s"),
        (_small(seeds=(0,)), "at least two"),
        (_small(epochs=2000), "at most"),
        (_small(heights_mm=(25.0, 55.0)), "one unlearned height"),
        (_small(duration_s=45.0), "one letter"),
        ({"theta_periods_s": (0.02, 1.0)}, "SweepConfig"),
    ):
        v = checks.check_live_sweep("same", cfg, -0.05, "same", grid=run)
        assert not v.passed and hint in v.message, v.message
    three = _live([[0.8, 0.4], [0.5, 0.6], [0.5, 0.6]], thetas=(0.02, 0.4, 1.0))
    assert "another than `small`" in checks.check_live_sweep("same", _small(), -0.05, "same", grid=three).message
    assert checks.check_live_sweep("same", _small(), None, None).message.startswith(NOT_DONE)
    assert checks.check_live_sweep("same", None, None, None).message.startswith(NOT_DONE)
    assert checks.check_live_sweep(None, None, None, None).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_live_sweep("lower", _small(), -0.05, "same", grid=run).message


# -- exercise 4: the best cells of the shipped sweep -----------------------------------------------------


def _grid(f1_seeds, thetas=(0.02, 0.4, 0.8), taus=(0.02, 0.2)) -> SweepGrid:
    f1_seeds = np.asarray(f1_seeds, dtype=float)  # (n_theta, n_tau, n_seeds)
    return SweepGrid(np.array(thetas), np.array(taus), f1_seeds.mean(axis=2), f1_seeds)


SYNTHETIC = [  # theta 20/400/800 ms x tau 20/200 ms, three seeds each
    [[0.60, 0.62, 0.61], [0.70, 0.90, 0.80]],  # (20, 200) ties with the best: its seeds spread wide
    [[0.85, 0.86, 0.87], [0.50, 0.52, 0.51]],  # (400, 20): the best
    [[0.30, 0.31, 0.32], [0.84, 0.85, 0.86]],  # (800, 200): within two standard errors of the best
]


def test_tied_with_best_and_breaking_period_on_a_synthetic_grid():
    grid = _grid(SYNTHETIC)
    assert checks.tied_with_best(grid) == {(400.0, 20.0), (20.0, 200.0), (800.0, 200.0)}
    assert checks.breaking_period_ms(grid) == 800.0  # tau 20 ms: 800 ms lies far below 20 ms; 400 ms above
    unfinished = _grid(np.where(np.eye(3, 2)[..., None] > 0, np.nan, SYNTHETIC))
    assert checks.tied_with_best(unfinished) is None and checks.breaking_period_ms(unfinished) is None
    with pytest.raises(ValueError, match="1 training seed per cell"):
        checks.breaking_period_ms(_grid(np.asarray(SYNTHETIC)[..., :1]))
    with pytest.raises(ValueError, match="tau_period_s = 0.1 s is not in the sweep"):
        checks.breaking_period_ms(grid, tau_period_s=0.1)


def test_best_cells_check_on_a_synthetic_grid():
    grid = _grid(SYNTHETIC)
    best = [(400, 20), (20, 200), (800, 200)]
    right = checks.check_best_cells("yes", best, grid)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    no = checks.check_best_cells("no", best, grid)  # PLT's cell is the best here
    assert no.points == 1.0 and "your measurement is right" in no.message and "among the best" not in no.message
    alone = checks.check_best_cells("yes", [(400, 20)], grid)
    assert not alone.passed and alone.points == 1.0 and "alone" in alone.message
    extra = checks.check_best_cells("yes", [*best, (20, 20)], grid)
    assert not extra.passed and "more than two standard errors below" in extra.message
    missing = checks.check_best_cells("yes", best[:2], grid)
    assert not missing.passed and "missing" in missing.message
    assert "in ms, not s" in checks.check_best_cells("yes", [(0.4, 0.02)], grid).message
    assert "not cells of the sweep" in checks.check_best_cells("yes", [(300, 20)], grid).message
    assert "pairs" in checks.check_best_cells("yes", 400, grid).message
    assert checks.check_best_cells(None, None, grid).message.startswith(NOT_DONE)
    assert checks.check_best_cells("yes", None, grid).message.startswith(NOT_DONE)
    assert "'yes' or 'no'" in checks.check_best_cells("probably", best, grid).message


def test_best_cells_check_on_the_shipped_sweep():
    """Whatever the shipped sweep holds now: its tied cells pass, the other prediction and a partial list fail."""
    grid = checks.shipped_sweep()
    tied = checks.tied_with_best(grid)
    assert tied, "the shipped sweep is unfinished"
    plt = "yes" if checks.PLT_CELL_MS in tied else "no"
    assert checks.check_best_cells(plt, sorted(tied)).passed
    assert not checks.check_best_cells({"yes": "no", "no": "yes"}[plt], sorted(tied)).passed
    cells = {(float(round(a * 1e3)), float(round(b * 1e3))) for a in grid.theta_periods_s for b in grid.tau_periods_s}
    assert not checks.check_best_cells(plt, sorted(cells)).passed or tied == cells
    if len(tied) > 1:
        assert not checks.check_best_cells(plt, sorted(tied)[1:]).passed


def test_answer_strings_come_from_the_checks():
    strings = list(answer_strings(checks.__name__))
    assert f"{g_low_rad_s(0.3):.2f} rad/s" in strings
    assert f"all: {min(checks.accepted_holds('tau_res_s')[0]) * 1e3:.0f} ms" in strings
    best = checks.tied_with_best(checks.shipped_sweep())
    assert all(f"({a:.0f}, {b:.0f})" in strings for a, b in best if (a, b) != checks.PLT_CELL_MS)
    assert not [s for s in strings if len(s) < 6]  # nothing as bare as "10"


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, shares_300):
    path, executed, _ = graded_student
    g, shares = shares_300
    theta_ok, _ = checks.accepted_holds("theta_s")
    tau_ok, _ = checks.accepted_holds("tau_res_s")
    best = checks.tied_with_best(checks.shipped_sweep())
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: g_LOW at 300 ms, the shares below it, the prediction
        answers = [f"{g:.2f}", f"{g:.3f}", "pi / 0.3", "g_low_rad_s(0.3)", 'keeps_least = "dtheta_s"']
        answers += [str(np.round(s * 100, 1).tolist()) for s in shares.values()]
        assert not leaked(answers, text_before(nb, at["glow_cutoff"]))
        # exercise 2: the longest holds at 98 %, and how one gets them
        answers = ["energy=0.98", "energy = 0.98", 'torque_as_long = "no"']
        answers += [f"all: {t * 1e3:.0f} ms" for t in theta_ok + tau_ok]
        assert not leaked(answers, text_before(nb, at["hold_98"]))
        # exercise 3: the solution's sweep and reading
        answers = ["seeds=(0, 1),\n", "var(ddof=1)", "(0.02, 1.0)),"]
        assert not leaked(answers, text_before(nb, at["live_sweep"]))
        # exercise 4: the tied cells in every format, their count, the conclusions of the sweep
        answers = ["within two standard errors of the best:", "Ties, not a winner", "tied_with_best("]
        for th, ta in best:
            answers += [f"({th:.0f}, {ta:.0f})", f"theta {th:.0f} / tau {ta:.0f} ms", f"θ {th:.0f} / τ {ta:.0f} ms"]
        answers = [a for a in answers if a != "(400, 20)"]  # PLT's cell is named in the question itself
        assert not leaked(answers, text_before(nb, at["best_cells"]))
