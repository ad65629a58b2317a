"""The course on notebook 08: student version, grading, each check (right and wrong), no leaked answers."""

import nbformat
import numpy as np
import pytest
from course_support import course_tests, leaked, text_before

from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb08_successors as checks
from lettersim.course.verdict import compare_within_spread, standard_error
from lettersim.models.act import temporal_ensemble

NB08, graded_student, TestBasics = course_tests("08_after_the_paper.ipynb", checks, 5, 3, 7.0)


def test_no_answer_is_printed_before_its_check(graded_student):
    """What a student reads above each check (the text and the outputs of the untouched student
    version) holds none of the measured figures the check compares."""
    _, executed, _ = graded_student
    nb = nbformat.read(executed, as_version=4)
    cells = {e["id"]: e["cell"] for e in exercises(nb)}
    k = checks.held_out()[2].shape[2]
    first, last = checks.horizon_rmse(0)[0], checks.horizon_rmse(k - 1)[0]
    old = checks.weight_rmse(checks.M_OLD)[0]
    for gid, values in (("horizon", (first, last)), ("ensemble_weight", (old,))):
        text = text_before(nb, cells[gid])
        strings = [f"{v:.4f}" for v in values] + [f"{v * 1e3:.1f} mrad" for v in values]
        assert not leaked(strings, text), gid


# -- exercise 1: temporal ensembling, built ------------------------------------------------------


def _newest_first(chunks, coeff):
    """The slip a student makes: weight 1 on the newest chunk, exp(-m) less for each older one."""
    n, t_len, k, f = chunks.shape
    out = np.zeros((n, t_len, f))
    for t in range(t_len):
        ages = np.arange(min(t, k - 1) + 1)  # j, newest first
        w = np.exp(-coeff * ages)
        out[:, t] = np.einsum("j,njf->nf", w, chunks[:, t - ages, ages]) / w.sum()
    return out


def _oldest_first(chunks, coeff):
    """The temporal ensemble written out: weight exp(-m i), i = 0 the oldest chunk that predicted the step."""
    n, t_len, k, f = chunks.shape
    out = np.zeros((n, t_len, f))
    for t in range(t_len):
        ages = np.arange(min(t, k - 1), -1, -1)
        w = np.exp(-coeff * np.arange(len(ages)))
        out[:, t] = np.einsum("j,njf->nf", w, chunks[:, t - ages, ages]) / w.sum()
    return out


def test_ensemble_check():
    right = checks.check_ensemble(_oldest_first)
    assert right.passed and right.points == 3.0 and right.message.startswith("correct")
    for borrowed in (temporal_ensemble, lambda c, m: temporal_ensemble(c, m)):  # the library's own answer
        v = checks.check_ensemble(borrowed)
        assert not v.passed and "uses the library's temporal_ensemble" in v.message, v.message
    reversed_ = checks.check_ensemble(_newest_first)
    assert not reversed_.passed and "reversed" in reversed_.message
    plain_mean = checks.check_ensemble(lambda c, m: _oldest_first(c, 0.0))  # right only where m = 0
    assert not plain_mean.passed and "Hint:" in plain_mean.message
    newest = checks.check_ensemble(lambda c, m: c[:, :, 0])  # no ensembling: the newest chunk's next step
    assert not newest.passed and "first row is right" in newest.message
    assert "shape" in checks.check_ensemble(lambda c, m: c[:, :, 0, 0]).message
    assert "raised ValueError" in checks.check_ensemble(lambda c, m: np.zeros(3).reshape(2, 2)).message
    assert checks.check_ensemble(None).message.startswith(NOT_DONE)
    assert checks.check_ensemble(lambda c, m: None).message.startswith(NOT_DONE)


def test_ensemble_beside_draws_yours_or_nothing():
    t, lib, yours = checks.ensemble_beside(temporal_ensemble)
    np.testing.assert_array_equal(lib, yours)
    assert np.isnan(checks.ensemble_beside(None)[2]).all() and len(t) == len(lib)
    assert np.isnan(checks.ensemble_beside(lambda c, m: None)[2]).all()  # the student's stub


# -- exercises 2 and 3: on the shipped ACT's held-out letters ------------------------------------


@pytest.fixture(scope="module")
def horizon():
    k = checks.held_out()[2].shape[2]
    return k, checks.horizon_rmse(0), checks.horizon_rmse(k - 1)


def _outcome(new, ref):
    return compare_within_spread(new, ref, checks.N_SE)


def test_horizon_check(horizon):
    k, (first, b_first), (last, b_last) = horizon
    x, y, chunks = checks.held_out()
    to_rad = checks.shipped_act().model.normaliser["y"].inverse
    pred = to_rad(chunks[:, :-1, 0])[..., :3]
    assert first == pytest.approx(float(np.sqrt(((pred - y[:, 1:, :3]) ** 2).mean())), rel=1e-12)
    outcome = _outcome(b_last, b_first)
    right = checks.check_horizon(outcome, first, last)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    for wrong in set(checks.CHOICES) - {outcome}:  # the measurement's point; the outcome unsaid
        v = checks.check_horizon(wrong, first, last)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "against the first" not in v.message
    v = checks.check_horizon(outcome, first * 1e3, last)  # the prediction's point
    assert v.points == 1.0 and "your prediction is right" in v.message
    se = standard_error(b_first)
    assert checks.check_horizon(outcome, first + 1.5 * se, last).passed  # within the spread
    assert not checks.check_horizon(outcome, first + 3 * se + 1e-5, last).passed
    assert "mrad" in checks.check_horizon(outcome, first * 1e3, last).message
    slip = checks.check_horizon(outcome, first, checks.horizon_rmse(k - 2)[0])
    assert slip.passed or f"element {k - 2}" in slip.message  # the one-off slip is named unless the two tie
    assert checks.check_horizon(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_horizon(outcome, None, last).message.startswith(NOT_DONE)
    assert "finite numbers" in checks.check_horizon(outcome, float("nan"), last).message
    assert "must be one of" in checks.check_horizon("bigger", first, last).message
    with pytest.raises(ValueError, match="step = 50 is out of range"):
        checks.horizon_rmse(k)


def test_ensemble_weight_check():
    (old, b_old), (base, b_base) = checks.weight_rmse(checks.M_OLD), checks.weight_rmse(checks.M_BASE)
    outcome = _outcome(b_old, b_base)
    right = checks.check_ensemble_weight(outcome, old)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    for wrong in set(checks.CHOICES) - {outcome}:  # the measurement's point, and not a word of the outcome
        v = checks.check_ensemble_weight(wrong, old)
        assert not v.passed and v.points == 1.0 and "your measurement is right" in v.message
        assert outcome not in v.message.replace(wrong, "") and f"{base * 1e3:.2f}" not in v.message
    guess = checks.check_ensemble_weight(outcome, old * 1.5)  # the prediction's point; the error unsaid
    assert guess.points == 1.0 and f"{old * 1e3:.2f}" not in guess.message and outcome in guess.message
    if not checks._near(base, old, b_old):
        assert "m = 0.01" in checks.check_ensemble_weight(outcome, base).message
    assert "mrad" in checks.check_ensemble_weight(outcome, old * 1e3).message
    assert checks.check_ensemble_weight(None, None).message.startswith(NOT_DONE)
    assert checks.check_ensemble_weight(outcome, None).message.startswith(NOT_DONE)
    assert "finite number" in checks.check_ensemble_weight(outcome, "a lot").message
