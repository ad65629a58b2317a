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


def test_the_runs_are_the_notebooks_size_under_fast():
    assert checks.run_kwargs() == {k: v for k, v in RUN.items() if k != "progress"}


# -- exercise 1: PLT at 78 mm -------------------------------------------------------------------


def test_unlearned_height_check(runs):
    scores = runs["78"]
    share = sum(s.letters_ok for s in scores) / sum(s.n_letters for s in scores)
    assert share == 0.0  # 8 mm above the highest trained height, no letter succeeds
    right = checks.check_unlearned_height("fails", share)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct"), right.message
    wrong = checks.check_unlearned_height("writes", share)  # the share's point, the outcome unsaid
    assert not wrong.passed and wrong.points == 1.0 and "Hint:" in wrong.message and "fails" not in wrong.message
    assert "letters succeed" not in wrong.message
    guess_only = checks.check_unlearned_height("fails", 0.5)
    assert guess_only.points == 1.0 and "your prediction is right (1 point): PLT fails at 78 mm" in guess_only.message
    f1 = float(np.mean([s.f1 for s in scores]))
    assert "mean F1" in checks.check_unlearned_height("fails", f1).message
    assert "a number" in checks.check_unlearned_height("fails", "none").message
    assert "must be one of" in checks.check_unlearned_height("maybe", share).message
    for args in ((None, None), ("fails", None)):
        v = checks.check_unlearned_height(*args)
        assert v.message.startswith(NOT_DONE) and v.points == 0.0


def test_unlearned_height_is_judged_on_the_checks_own_run():
    """The share is the check's run's at the height asked: at 55 mm, where PLT writes, the right
    share there is what the check finds, and a share of 1 read off another run is not."""
    scores = checks._own(checks.BASE_MM)[0]
    share = sum(s.letters_ok for s in scores) / sum(s.n_letters for s in scores)
    assert share >= 0.5 and checks.check_unlearned_height("writes", share, height_mm=checks.BASE_MM).passed
    assert "not percent" in checks.check_unlearned_height("writes", 100 * share, height_mm=checks.BASE_MM).message
    assert checks.check_unlearned_height("fails", 1.0).points == 1.0  # at 78 mm: the prediction's point only


# -- exercise 2: the model's period doubled ----------------------------------------------------------


def _speed(run) -> float:
    return float(np.mean([checks.pen_speed_mm_s(t) for t in run[1]]))


def _force(run) -> float:
    return float(np.mean([s.force_mean_n for s in run[0]]))


def test_model_period_check(runs):
    timing, speed = runs["slow_timing"], _speed(runs["slow"])
    right = {"pen_speed": "smaller", "letter": "not written"}
    v = checks.check_model_period(right, timing, speed)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct"), v.message
    for wrong in ({"pen_speed": "same", "letter": "not written"}, {"pen_speed": "smaller", "letter": "written"}):
        v = checks.check_model_period(wrong, timing, speed)  # the run's point; the figures unsaid
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "mm/s" not in v.message
    assert "your model period is 20 ms" in checks.check_model_period(right, Timing(), speed).message
    other = checks.check_model_period(right, dataclasses.replace(timing, control_period_s=2e-3), speed)
    assert "change only model_period_s" in other.message and other.points == 0.0
    assert "must be a lettersim.params.Timing" in checks.check_model_period(right, 0.04, speed).message
    up = {"pen_speed": "up", "letter": "written"}
    assert "must be one of" in checks.check_model_period(up, timing, speed).message
    missing = ({"pen_speed": None, "letter": None}, timing, speed), (None, timing, speed), (right, None, 1.0)
    for pred, t, sp in missing:
        v = checks.check_model_period(pred, t, sp)
        assert v.message.startswith(NOT_DONE) and v.points == 0.0
    assert checks.check_model_period(right, timing, None).message.startswith(NOT_DONE)


def test_model_period_measurement_is_the_students_reading_of_the_checks_run(runs):
    """The right timing alone does not earn the run's point: the speed read must be the check's
    own run's (within 1 %), not the paper's setting's; the runs the student made are not read."""
    timing, speed, right = runs["slow_timing"], _speed(runs["slow"]), {"pen_speed": "smaller", "letter": "not written"}
    base = checks.check_model_period(right, timing, _speed(runs["base"]))
    assert base.points == 1.0 and "that is the run at the paper's setting" in base.message
    off = checks.check_model_period(right, timing, speed * 1.1)
    assert off.points == 1.0 and "the mean over your runs" in off.message and "your prediction is right" in off.message
    assert checks.check_model_period(right, timing, speed * 1.005).passed


# -- exercise 3: a softer DOB on the slave -------------------------------------------------------------


def test_slave_dob_check(runs):
    gains, force = runs["low_gains"], _force(runs["low"])
    right = {"pen_force": "smaller", "letter": "not written"}
    v = checks.check_slave_dob(right, gains, force)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct"), v.message
    for wrong in ({"pen_force": "larger", "letter": "not written"}, {"pen_force": "smaller", "letter": "written"}):
        v = checks.check_slave_dob(wrong, gains, force)  # the run's point; the figures unsaid
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and " N " not in v.message
    base = checks.check_slave_dob(right, gains, _force(runs["base"]))
    assert base.points == 1.0 and "that is the run at the paper's setting" in base.message
    assert checks.check_slave_dob(right, gains, force * 1.005).passed
    assert "yours: 40 rad/s" in checks.check_slave_dob(right, Gains(), force).message
    both = checks.check_slave_dob(right, Gains(g_dob_rad_s=5.0, g_rfob_rad_s=10.0), force)
    assert not both.passed and "g_rfob_rad_s" in both.message
    assert "Gains" in checks.check_slave_dob(right, {"g_dob_rad_s": 5.0}, force).message
    for pred, g, f in (({"pen_force": None, "letter": None}, gains, force), (right, None, force), (right, gains, None)):
        assert checks.check_slave_dob(pred, g, f).message.startswith(NOT_DONE)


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
