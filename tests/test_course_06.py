"""The course on notebook 06: student version, grading, each check (right and wrong), no leaked answers."""

import dataclasses

import nbformat
import numpy as np
import pytest
from course_answers import answer_strings
from course_support import (
    CourseNotebookBasics,
    graded_student_fixture,
    text_before,
)

from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb06_heights as checks
from lettersim.course.notebooks import NOTEBOOKS_DIR
from lettersim.experiments import evaluate_model
from lettersim.params import INK_THRESHOLD_N, Gains, Timing
from lettersim.paths import data_path

NB06 = NOTEBOOKS_DIR / "06_height_experiments.ipynb"
RUN = dict(seeds=2, duration_s=15.0, progress=False)  # the notebook's FAST size


graded_student = graded_student_fixture(NB06)


class TestBasics(CourseNotebookBasics):
    notebook, checks, n_regions, n_exercises, max_points = NB06, checks, 6, 3, 6.0


# -- the runs the checks judge (the shipped PLT, as the notebook makes them under FAST) -------------


@pytest.fixture(scope="module")
def runs():
    plt_ckpt = data_path("models", "plt.pt")
    slow_timing, low_gains = Timing(model_period_s=checks.SLOW_PERIOD_S), Gains(g_dob_rad_s=checks.DOB_LOW_RAD_S)
    return {
        "78": evaluate_model(plt_ckpt, [checks.UNLEARNED_MM], **RUN),
        "base": evaluate_model(plt_ckpt, [checks.BASE_MM], return_trials=True, **RUN),
        "slow": evaluate_model(plt_ckpt, [checks.BASE_MM], return_trials=True, timing=slow_timing, **RUN),
        "low": evaluate_model(plt_ckpt, [checks.BASE_MM], return_trials=True, gains=low_gains, **RUN),
        "slow_timing": slow_timing,
        "low_gains": low_gains,
    }


# -- exercise 1: PLT at 78 mm -------------------------------------------------------------------


def test_unlearned_height_check(runs):
    scores = runs["78"]
    share = sum(s.letters_ok for s in scores) / sum(s.n_letters for s in scores)
    assert share == 0.0  # 8 mm above the highest trained height, no letter succeeds
    right = checks.check_unlearned_height("fails", scores, share)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct"), right.message
    wrong = checks.check_unlearned_height("writes", scores, share)  # the share's point, the outcome unsaid
    assert not wrong.passed and wrong.points == 1.0 and "Hint:" in wrong.message and "fails" not in wrong.message
    assert "letters succeed" not in wrong.message
    guess_only = checks.check_unlearned_height("fails", scores, 0.5)
    assert guess_only.points == 1.0 and "your prediction is right (1 point): PLT fails at 78 mm" in guess_only.message
    f1 = float(np.mean([s.f1 for s in scores]))
    assert "mean F1" in checks.check_unlearned_height("fails", scores, f1).message
    assert "not quite" in checks.check_unlearned_height("fails", scores, 0.5).message
    assert "a number" in checks.check_unlearned_height("fails", scores, "none").message
    md = [dataclasses.replace(s, model="MD") for s in scores]
    assert "shipped PLT" in checks.check_unlearned_height("fails", md, share).message
    at_70 = [dataclasses.replace(s, height_mm=70.0) for s in scores]
    assert "run only 78 mm" in checks.check_unlearned_height("fails", at_70, share).message
    assert "TrialScores" in checks.check_unlearned_height("fails", [1, 2], share).message
    assert "must be one of" in checks.check_unlearned_height("maybe", scores, share).message
    for args in ((None, None, None), ("fails", None, None), ("fails", scores, None)):
        v = checks.check_unlearned_height(*args)
        assert v.message.startswith(NOT_DONE) and v.points == 0.0


def test_unlearned_height_writes_where_most_letters_succeed(runs):
    ok = [dataclasses.replace(s, letters_ok=s.n_letters) for s in runs["78"]]
    assert checks.check_unlearned_height("writes", ok, 1.0).passed
    assert checks.check_unlearned_height("fails", ok, 1.0).points == 1.0
    assert "not percent" in checks.check_unlearned_height("writes", ok, 100.0).message


# -- exercise 2: the model's period doubled ----------------------------------------------------------


def test_model_period_check(runs):
    base, slow, timing = runs["base"], runs["slow"], runs["slow_timing"]
    right = {"pen_speed": "smaller", "letter": "not written"}
    v = checks.check_model_period(right, base, slow, timing)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct"), v.message
    for wrong in ({"pen_speed": "same", "letter": "not written"}, {"pen_speed": "smaller", "letter": "written"}):
        v = checks.check_model_period(wrong, base, slow, timing)  # the runs' point; the figures unsaid
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "mm/s" not in v.message
    assert "your model period is 20 ms" in checks.check_model_period(right, base, slow, Timing()).message
    swapped = checks.check_model_period(right, slow, base, timing)  # the slow run as the baseline
    assert not swapped.passed and "tick every" in swapped.message
    one = (slow[0][:1], slow[1][:1])
    assert "at least 2 seeds" in checks.check_model_period(right, base, one, timing).message
    assert "(scores, trials)" in checks.check_model_period(right, base, slow[1], timing).message
    assert (
        "must be one of"
        in checks.check_model_period({"pen_speed": "up", "letter": "written"}, base, slow, timing).message
    )
    for pred, s in (({"pen_speed": None, "letter": None}, slow), (None, slow), (right, None)):
        v = checks.check_model_period(pred, base, s, timing)
        assert v.message.startswith(NOT_DONE) and v.points == 0.0


# -- exercise 3: a softer DOB on the slave -------------------------------------------------------------


def test_slave_dob_check(runs):
    base, low, gains = runs["base"], runs["low"], runs["low_gains"]
    right = {"pen_force": "smaller", "letter": "not written"}
    v = checks.check_slave_dob(right, base, low, gains)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct"), v.message
    for wrong in ({"pen_force": "larger", "letter": "not written"}, {"pen_force": "smaller", "letter": "written"}):
        v = checks.check_slave_dob(wrong, base, low, gains)  # the runs' point; the figures unsaid
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and " N " not in v.message
    same = checks.check_slave_dob({"pen_force": "same", "letter": "written"}, base, base, gains)  # no change at all
    assert same.passed, same.message
    assert "yours: 40 rad/s" in checks.check_slave_dob(right, base, low, Gains()).message
    both = checks.check_slave_dob(right, base, low, Gains(g_dob_rad_s=5.0, g_rfob_rad_s=10.0))
    assert not both.passed and "g_rfob_rad_s" in both.message
    at_78 = (runs["78"], [dataclasses.replace(t, paper_height_mm=78.0) for t in low[1]])
    assert "ran at [78.0] mm" in checks.check_slave_dob(right, base, at_78, gains).message
    assert "Gains" in checks.check_slave_dob(right, base, low, {"g_dob_rad_s": 5.0}).message
    for pred, lo in (({"pen_force": None, "letter": None}, low), (right, None)):
        assert checks.check_slave_dob(pred, base, lo, gains).message.startswith(NOT_DONE)


def test_pen_speed_of_a_known_path():
    from types import SimpleNamespace

    t = np.arange(1000) * 1e-3  # 1 s of ink at 1 kHz along x at 20 mm/s, then a lift and a jump
    xy = np.stack([20 * t, np.zeros_like(t)], axis=1)
    trial = SimpleNamespace(ink_t_s=np.concatenate([t, t + 2.0]), ink_xy_mm=np.concatenate([xy, xy + 50.0]))
    assert checks.pen_speed_mm_s(trial) == pytest.approx(20.0)  # the jump while the pen is up is no ink
    assert checks.pen_speed_mm_s(SimpleNamespace(ink_t_s=np.zeros(0), ink_xy_mm=np.zeros((0, 2)))) == 0.0


# -- no answer shows before its exercise -----------------------------------------------------------


def test_answer_strings_and_no_answer_appears_before_its_exercise(graded_student):
    strings = list(answer_strings(checks.__name__))
    assert len(strings) >= 5 and all(len(s) >= 5 for s in strings)
    assert "PLT fails at 78 mm" in strings
    path, executed, _ = graded_student
    literals = {
        "unlearned_height": ['writes_at_78 = "fails"', "fails at 78", "78 mm 0 of"],
        "model_period": ['"pen_speed": "smaller"', "timing=Timing(model_period_s=0.04)"],
        "slave_dob": ['"pen_force": "smaller"', "low_gains = Gains(g_dob_rad_s=5.0)"],
    }
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        for e in exercises(nb):
            before = text_before(nb, e["cell"])
            leaked = [s for s in strings + literals[e["id"]] if s in before]
            assert not leaked, (e["id"], leaked)


def test_slave_dob_figure_draws_the_students_pen_force_beside_table_is(runs):
    base, low = runs["base"], runs["low"]
    fig = checks.slave_dob_beside(base, low)
    np.testing.assert_array_equal(fig["yours"], low[1][0].contact_force_n)
    np.testing.assert_array_equal(fig["notebooks"], base[1][0].contact_force_n)
    np.testing.assert_array_equal(fig["window"], low[1][0].contact_force_n > INK_THRESHOLD_N)
    assert checks.slave_dob_beside(base, None)["yours"] is None
