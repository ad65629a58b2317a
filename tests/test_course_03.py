"""The course on notebook 03: student version, grading, each check (right and wrong), no leaked answers."""

import nbformat
import numpy as np
import pytest
from course_answers import answer_strings
from course_support import course_tests, leaked, text_before

from lettersim.collect import collect
from lettersim.course import NOT_DONE, exercises, shipped
from lettersim.course import nb03_demonstrations as checks
from lettersim.data import MinMax

NB03, graded_student, TestBasics = course_tests("03_demonstrations.ipynb", checks, 9, 4, 9.0)


# -- exercise 1: build the min-max normalisation -------------------------------------------------------


def _fit(x):
    flat = np.asarray(x, dtype=float).reshape(-1, np.shape(x)[-1])
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    return lo, np.where(hi > lo, hi, lo + 1.0)


def _norm(x, lo, hi):
    return (np.asarray(x) - lo) / (hi - lo)


def _denorm(xn, lo, hi):
    return np.asarray(xn) * (hi - lo) + lo


def _library_fit(x):
    m = MinMax.fit(x)
    return m.lo, m.hi


def _raw_fit(x):
    flat = np.asarray(x, dtype=float).reshape(-1, np.shape(x)[-1])
    return flat.min(axis=0), flat.max(axis=0)


def test_minmax_check():
    v = checks.check_minmax(_fit, _norm, _denorm)
    assert v.passed and v.points == 3.0 and v.message.startswith("correct"), v.message
    v = checks.check_minmax(_library_fit, _norm, _denorm)  # the library's own answer is not the student's
    assert not v.passed and v.points == 0.0 and "_library_fit uses the library's MinMax" in v.message, v.message
    for wrong, hint in (
        ((_raw_fit, _norm, _denorm), "never changes"),
        ((lambda x: (np.min(x, axis=0), np.max(x, axis=0)), _norm, _denorm), "every axis but the last"),
        ((_fit, lambda x, lo, hi: np.clip(_norm(x, lo, hi), 0, 1), _denorm), "do not clip"),
        ((_fit, lambda x, lo, hi: (np.asarray(x) - lo) / hi, _denorm), "eq. 8"),
        ((_fit, _norm, lambda xn, lo, hi: xn * hi + lo), "eq. 9"),
        ((lambda x: _fit(x)[::-1], _norm, _denorm), "minimum and maximum"),
    ):
        v = checks.check_minmax(*wrong)
        assert not v.passed and v.points == 0.0 and hint in v.message, v.message
    assert "raised ZeroDivisionError" in checks.check_minmax(lambda x: 1 / 0, _norm, _denorm).message
    assert "2 array(s)" in checks.check_minmax(lambda x: 1.0, _norm, _denorm).message
    for stubbed in ((lambda x: None, _norm, _denorm), (_fit, lambda *a: None, _denorm), (_fit, _norm, lambda *a: None)):
        assert checks.check_minmax(*stubbed).message.startswith(NOT_DONE)  # the untouched stubs
    assert checks.check_minmax(None, None, None).message.startswith(NOT_DONE)


def test_minmax_cases_fit_on_training_heights_only():
    (_, train, x), (_, given, wider) = checks.minmax_cases()
    assert train.shape == (30, 750, 9) and x.shape == (15, 750, 9)
    assert (np.ptp(given.reshape(-1, 4), axis=0) == 0).sum() == 1  # one constant feature
    m = MinMax.fit(given)
    assert (m(wider) < 0).any() and (m(wider) > 1).any()  # beyond the training range both ways


# -- exercise 2: the pen held every 100 ms --------------------------------------------------------------


@pytest.fixture(scope="module")
def held():
    return checks.held_pen_error_mm(0.1)


def test_hold_pen_check(held):
    assert 1.0 < held.mean() < 2.0  # about 1.3 mm: tens of mm/s times half a period
    right = checks.check_hold_pen("1 to 2 mm", held)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    se = held.std(ddof=1) / np.sqrt(len(held))
    assert checks.check_hold_pen("1 to 2 mm", held + 1.5 * se).passed  # within the spread over trials
    assert not checks.check_hold_pen("1 to 2 mm", held + 3 * se).passed
    for wrong in ("below 1 mm", "above 2 mm"):  # the measurement's point, and not a word of the outcome
        v = checks.check_hold_pen(wrong, held)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message, v.message
        assert not leaked(["1 to 2 mm", f"{held.mean():.2f}", f"{held.mean():.3f}"], v.message), v.message
    v = checks.check_hold_pen("1 to 2 mm", held + 3 * se)  # the prediction's point; the right mean unsaid
    assert v.points == 1.0 and not leaked([f"{held.mean():.2f}", f"{held.mean():.3f}"], v.message), v.message
    assert checks.check_hold_pen("below 1 mm", held * 2).points == 0.0
    assert "40 ms" in checks.check_hold_pen("1 to 2 mm", checks.held_pen_error_mm(0.04)).message
    assert "120 ms" in checks.check_hold_pen("1 to 2 mm", checks.held_pen_error_mm(0.12)).message
    assert "not in um" in checks.check_hold_pen("1 to 2 mm", held * 1e3).message
    all_samples = []
    for d in shipped.demos():  # over every sample, pen up too
        k = np.arange(len(d)) // 5 * 5
        all_samples.append(np.sqrt(np.mean(np.sum((d.pen_xy_mm[k] - d.pen_xy_mm) ** 2, axis=1))))
    v = checks.check_hold_pen("1 to 2 mm", all_samples)
    assert not v.passed and "Hint:" in v.message
    assert "45 finite" in checks.check_hold_pen("1 to 2 mm", held[:10]).message
    assert "one of" in checks.check_hold_pen("1.3 mm", held).message
    assert checks.check_hold_pen(None, None).message.startswith(NOT_DONE)
    assert checks.check_hold_pen("1 to 2 mm", None).message.startswith(NOT_DONE)


# -- exercise 3: the longest hold within 2 mm -------------------------------------------------------------


def test_hold_limit_check():
    ok, table = checks.hold_limit_table()
    assert ok == [0.14]  # 1.95 mm; 160 ms lies 2.25 mm away, far beyond the spread
    measured = {round(k * 0.02, 2): table[round(k * 0.02, 6)][0] for k in range(5, 11)}
    right = checks.check_hold_limit(140, 0.14, measured)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    assert checks.check_hold_limit(180, 0.14, measured).passed  # a guess within 40 ms
    for guess in (60, 400):  # the measurement's point, and not a word of the answer
        v = checks.check_hold_limit(guess, 0.14, measured)
        assert not v.passed and v.points == 1.0 and "proportion to the period" in v.message, v.message
        assert not leaked(["140 ms", "0.14", f"{table[0.14][0]:.2f} mm"], v.message), v.message
    v = checks.check_hold_limit(160, 0.12, measured)  # the guess's point; the longest hold unsaid
    assert v.points == 1.0 and not leaked(["140 ms", "0.14"], v.message), v.message
    assert checks.check_hold_limit(400, 0.12, measured).points == 0.0
    assert "try shorter" in checks.check_hold_limit(140, 0.16, measured).message
    assert "a longer one" in checks.check_hold_limit(140, 0.12, measured).message
    assert "not in ms" in checks.check_hold_limit(140, 140, measured).message
    assert "did not measure" in checks.check_hold_limit(140, 0.14, {0.1: table[0.1][0]}).message
    assert "measure 160 ms too" in checks.check_hold_limit(140, 0.14, {0.14: table[0.14][0]}).message
    assert "not a multiple of 20 ms" in checks.check_hold_limit(140, 0.14, {0.13: 1.9}).message
    assert "not in um" in checks.check_hold_limit(140, 0.14, {0.1: table[0.1][0] * 1e3}).message
    v = checks.check_hold_limit(140, 0.14, {0.1: table[0.12][0]})  # another period's figure
    assert not v.passed and "Hint:" in v.message
    assert checks.check_hold_limit(None, None, {}).message.startswith(NOT_DONE)
    assert checks.check_hold_limit(140, None, {}).message.startswith(NOT_DONE)
    assert checks.check_hold_limit(140, None, measured).message.startswith(NOT_DONE)


def test_hold_limit_accepts_a_neighbour_that_ties_within_the_spread(monkeypatch):
    """A synthetic table: 160 ms lies 2.01 +- 0.01 mm away, a tie with 2 mm; 180 ms clearly beyond."""
    means = {0.14: (1.95, 0.01), 0.16: (2.01, 0.01), 0.18: (2.3, 0.01)}

    def fake(period_s, dataset=None):
        mm, se = means.get(round(period_s, 6), (1.0 if period_s < 0.14 else 3.0, 0.01))
        return mm + se * np.sqrt(45) * np.linspace(-1, 1, 45) / np.linspace(-1, 1, 45).std(ddof=1)

    monkeypatch.setattr(checks, "held_pen_error_mm", fake)
    checks.hold_limit_table.cache_clear()
    try:
        ok, _ = checks.hold_limit_table()
        assert ok == [0.14, 0.16]
    finally:
        checks.hold_limit_table.cache_clear()


# -- exercise 4: three letters at 25 mm ------------------------------------------------------------------


@pytest.fixture(scope="module")
def trials_25():
    trials = collect(heights_mm=[25.0], trials=3, duration_s=15.0, seed=11, progress=False)
    return trials, [checks.letter_passes(d) for d in trials]


def test_unseen_height_check(trials_25):
    trials, passed = trials_25
    assert passed == [True, True, True]  # the operator finds the paper by feel at any height
    right = checks.check_unseen_height("all", trials, passed)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    for wrong in ("some", "none"):  # the measurement's point; the outcome unsaid
        v = checks.check_unseen_height(wrong, trials, passed)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message
        assert "3 of your 3" not in v.message and "'all'" not in v.message, v.message
    v = checks.check_unseen_height("all", trials, [True, False, True])  # the prediction's point
    assert not v.passed and v.points == 1.0 and "wrong for trial(s) [1]" in v.message
    assert checks.check_unseen_height("none", trials, [True, False, True]).points == 0.0
    assert "at least 3" in checks.check_unseen_height("all", list(trials)[:2], passed[:2]).message
    assert "collect them at 25 mm" in checks.check_unseen_height("all", shipped.demos().demos[:3], passed).message
    assert "one of" in checks.check_unseen_height("most", trials, passed).message
    assert checks.check_unseen_height(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_unseen_height("all", None, None).message.startswith(NOT_DONE)


def test_unseen_height_rejects_short_trials():
    short = collect(heights_mm=[25.0], trials=3, duration_s=2.0, seed=0, progress=False)
    assert "whole letters" in checks.check_unseen_height("all", short, [False] * 3).message


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, held):
    path, executed, _ = graded_student
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: eqs. 8-9 as code
        answers = [
            "- d_min) / (d_max - d_min)",
            "* (d_max - d_min) + d_min",
            "d_min + 1.0)",
            "reshape(-1, x.shape[-1])",
        ]
        assert not leaked(answers, text_before(nb, at["minmax"]))
        # exercise 2: the held pen's distance at 100 ms and its band
        answers = [f"{held.mean():.2f} mm", f"{held.mean():.3f}", 'pen_band = "', "hold_index(len(demo), 5)"]
        assert not leaked(answers, text_before(nb, at["hold_pen"]))
        # exercise 3: the longest hold, its distance, the guess
        ok, table = checks.hold_limit_table()
        answers = ["predicted_limit_ms = 1"]
        for t in ok:
            answers += [f"{t * 1e3:.0f} ms", f"= {t:g}", f"{table[t][0]:.2f} mm"]
        assert not leaked(answers, text_before(nb, at["hold_limit"]))
        # exercise 4: the prediction
        assert not leaked(['pass_25 = "'], text_before(nb, at["unseen_height"]))


def test_answer_strings_name_the_checked_answers(held):
    strings = list(answer_strings(checks.__name__))
    assert f"{held.mean():.2f} mm" in strings and '= "1 to 2 mm"' in strings and "140 ms" in strings
    assert all(len(s) >= 5 for s in strings)
