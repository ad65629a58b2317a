"""The course machinery on notebook 01: student version, grading, each check, no leaked answers."""

import dataclasses

import nbformat
import numpy as np
import pytest
from course_support import course_tests, text_before

import lettersim as ls
from lettersim import sysid
from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb01_sysid as checks

NB01, graded_student, TestBasics = course_tests("01_system_identification.ipynb", checks, 6, 3, 7.0)


# -- the checks, each with its right answer and wrong ones ------------------------------------


@pytest.fixture(scope="module")
def noisy():
    return checks.noisy_j1_recordings()


def test_lpf_setting_check(noisy):
    right = checks.check_lpf_setting("lower", sysid.Preprocess(cutoff_rad_s=60.0, decimation=10), noisy)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    default = checks.check_lpf_setting("lower", sysid.Preprocess(), noisy)  # 150 rad/s: ~7 % low
    assert not default.passed and default.points == 1.0 and "above 2%" in default.message and "Hint:" in default.message
    assert "your prediction is right (1 point): a lower cut-off helps" in default.message
    backwards = checks.check_lpf_setting("higher", sysid.Preprocess(cutoff_rad_s=60.0, decimation=10), noisy)
    assert not backwards.passed and backwards.points == 1.0 and "your measurement is right" in backwards.message
    assert "lower" not in backwards.message and "default 150" not in backwards.message  # the outcome unsaid
    both = checks.check_lpf_setting("higher", sysid.Preprocess(), noisy)
    assert both.points == 0.0 and "lower" not in both.message and "default 150" not in both.message
    refused = checks.check_lpf_setting("lower", sysid.Preprocess(cutoff_rad_s=15.0, decimation=100), noisy)
    assert not refused.passed and "refuses your setting" in refused.message and "too short" in refused.message
    assert checks.check_lpf_setting(None, None, noisy).message.startswith(NOT_DONE)
    assert checks.check_lpf_setting("lower", None, noisy).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_lpf_setting("down", sysid.Preprocess(), noisy).message
    assert "must be a sysid.Preprocess" in checks.check_lpf_setting("lower", 60.0, noisy).message


def test_lpf_setting_figure_draws_the_acceleration_at_the_students_cutoff_and_the_default(noisy):
    mine = sysid.Preprocess(cutoff_rad_s=60.0, decimation=10)
    fig = checks.lpf_setting_beside(mine, noisy)
    theta, period = noisy[0].arm("slave")[0][:, 0], noisy[0].period_s
    for key, pre in (("yours", mine), ("notebooks", sysid.Preprocess())):
        accel = sysid.identify.derivatives(sysid.lowpass(theta, pre.cutoff_rad_s, period, pre.order), period)[1]
        np.testing.assert_array_equal(fig[key], accel)
    rows = sysid.identify.window_rows(noisy[0].windows[0], mine, period)
    assert fig["window"] == (rows[0] * period, rows[-1] * period)
    assert checks.lpf_setting_beside(None, noisy)["yours"] is None


def test_lpf_setting_errors_shrink_with_the_cutoff(noisy):
    e150 = np.abs(checks.j1_errors(sysid.Preprocess(), noisy))
    e60 = np.abs(checks.j1_errors(sysid.Preprocess(60.0, 2, 10), noisy))
    assert len(e150) == (2 if ls.FAST else 4) * 2  # noise draws x arms
    assert e150.min() > 0.04 and e60.max() < checks.J_TOLERANCE


def _fit(theta1, tau1, pre, window, filter_tau=True, offset=True):
    thf = sysid.lowpass(theta1, pre.cutoff_rad_s, pre.period_s, pre.order)
    tf = sysid.lowpass(tau1, pre.cutoff_rad_s, pre.period_s, pre.order) if filter_tau else tau1
    dth, ddth = sysid.identify.derivatives(thf, pre.period_s)
    idx = sysid.identify.window_rows(window, pre, pre.period_s)
    cols = [ddth[idx], dth[idx]] + ([np.ones(len(idx))] if offset else [])
    p = np.linalg.lstsq(np.stack(cols, axis=1), tf[idx], rcond=None)[0]
    return {"J": p[0], "D": p[1], "c": p[2] if offset else 0.0}


def _raw_derivatives(theta1, tau1, pre, window):  # filters tau but differentiates the raw angle
    dth, ddth = sysid.identify.derivatives(theta1, pre.period_s)
    tf = sysid.lowpass(tau1, pre.cutoff_rad_s, pre.period_s, pre.order)
    idx = sysid.identify.window_rows(window, pre, pre.period_s)
    p = np.linalg.lstsq(np.stack([ddth[idx], dth[idx], np.ones(len(idx))], axis=1), tf[idx], rcond=None)[0]
    return {"J": p[0], "D": p[1], "c": p[2]}


def test_ls_fit_check():
    v = checks.check_ls_fit(_fit)
    assert v.passed and v.points == 3.0
    unfiltered = checks.check_ls_fit(lambda *a: _fit(*a, filter_tau=False))
    assert not unfiltered.passed and "both sides" in unfiltered.message
    no_offset = checks.check_ls_fit(lambda *a: _fit(*a, offset=False))
    assert not no_offset.passed and "constant column" in no_offset.message
    raw = checks.check_ls_fit(_raw_derivatives)
    assert not raw.passed and "Hint:" in raw.message
    assert checks.check_ls_fit(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_ls_fit(None).message.startswith(NOT_DONE)
    assert "raised ZeroDivisionError" in checks.check_ls_fit(lambda *a: 1 / 0).message
    assert "return a dict" in checks.check_ls_fit(lambda *a: (1.0, 2.0)).message

    def copied(theta1, tau1, pre, window):
        return sysid.fit_joint1(theta1, tau1, pre, window)

    assert "yourself" in checks.check_ls_fit(copied).message


def test_ls_inputs_recover_the_joint():
    theta, tau, window = checks.ls_inputs()
    fit = sysid.fit_joint1(theta, tau, sysid.Preprocess(), window)
    assert fit["J"] == pytest.approx(4.4e-3, rel=0.01) and fit["D"] == pytest.approx(0.013, rel=0.01)


@pytest.fixture(scope="module")
def md_mid():
    return sysid.md_demo(sysid.MDDemoConfig(n_worlds=2, noise_std_rad=checks.MID_NOISE_RAD), seed=0)


def _md_measured(demo) -> dict:
    return {p: checks.compare_within_spread(md, ls_) for p, (ls_, md) in checks.md_mid_figures(demo).items()}


def _errors(demo) -> dict:
    """What the student reads from their run: each method's mean |relative error| per parameter."""
    return {m: {p: float(np.abs(demo.rel_errors(m)[p]).mean()) for p in ("D", "J")} for m in ("ls", "md")}


def test_md_mid_noise_check(md_mid):
    right, errors = _md_measured(md_mid), _errors(md_mid)
    assert right == {"D": "smaller", "J": "same"}  # J comes from the same pre-processing in both
    v = checks.check_md_mid_noise(right, md_mid, errors)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct")
    for key in right:
        wrong = dict(right, **{key: next(c for c in checks.CHOICES if c != right[key])})
        v = checks.check_md_mid_noise(wrong, md_mid, errors)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "your measurement is right" in v.message
        assert "MD smaller" not in v.message and "MD same" not in v.message and "%" not in v.message
    assert checks.check_md_mid_noise({"D": "smaller", "J": None}, md_mid, errors).message.startswith(NOT_DONE)
    assert checks.check_md_mid_noise(right, None, errors).message.startswith(NOT_DONE)
    assert checks.check_md_mid_noise(right, md_mid, None).message.startswith(NOT_DONE)
    loud = sysid.md_demo(sysid.MDDemoConfig(n_worlds=1, duration_s=13.0), seed=0)  # 20x: not the asked noise
    assert checks.check_md_mid_noise(right, loud, errors).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_md_mid_noise(dict(right, D="less"), md_mid, errors).message


def test_md_mid_noise_measurement_is_the_students_reading_of_the_run(md_mid):
    """The right configuration alone does not earn the measurement's point: the errors read must
    be the check's own run's, with a hint for percent, swapped methods and the 20x run's errors."""
    right, errors = _md_measured(md_mid), _errors(md_mid)
    loud = _errors(sysid.md_demo(sysid.MDDemoConfig(n_worlds=2), seed=0))
    for given, hint in (
        ({m: {p: 100 * v for p, v in d.items()} for m, d in errors.items()}, "as a fraction, not percent"),
        ({"ls": errors["md"], "md": errors["ls"]}, "ls and md are swapped"),
        (loud, "those are the errors at 20x the noise"),
        ({"ls": {"D": 0.5, "J": 0.5}, "md": {"D": 0.5, "J": 0.5}}, "the mean over the arm-runs"),
        ({"ls": {"D": 0.5}}, "must be {"),
    ):
        v = checks.check_md_mid_noise(right, md_mid, given)
        assert v.points == 1.0 and hint in v.message and "your prediction is right" in v.message, (hint, v.message)
    near = {m: {p: v * 1.005 for p, v in d.items()} for m, d in errors.items()}  # within 1 % of the run
    assert checks.check_md_mid_noise(right, md_mid, near).passed


def test_md_mid_noise_is_graded_on_the_checks_own_run(md_mid):
    """A demo whose errors were made up is not read: the check runs the configuration again."""
    forged = dataclasses.replace(md_mid, ls=[f.joined for f in md_mid.md])  # "LS" is MD: every figure ties
    assert _md_measured(forged) == {"D": "same", "J": "same"} != _md_measured(md_mid)
    v = checks.check_md_mid_noise(_md_measured(forged), forged, _errors(forged))
    assert v.points == 0.0  # neither the forged reading nor the prediction it suggests is the check's run
    short = sysid.md_demo(
        sysid.MDDemoConfig(n_worlds=2, noise_std_rad=checks.MID_NOISE_RAD, duration_s=13.0), seed=0
    )  # another setting than the notebook's: the run's point is lost, the prediction still judged
    v = checks.check_md_mid_noise(_md_measured(md_mid), short, _errors(short))
    assert v.points == 1.0 and "change nothing else" in v.message and "your prediction is right" in v.message
    assert checks.check_md_mid_noise(_md_measured(md_mid), forged, _errors(md_mid)).passed


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, noisy, md_mid):
    path, executed, _ = graded_student
    pre = sysid.Preprocess(cutoff_rad_s=60.0, decimation=10)  # the solution's setting
    e_def = np.abs(checks.j1_errors(sysid.Preprocess(), noisy)).mean()
    e_sol = np.abs(checks.j1_errors(pre, noisy)).mean()
    figs = checks.md_mid_figures(md_mid)
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: the direction, a passing setting, the errors at 20x noise
        before = text_before(nb, at["lpf_setting"])
        for s in (
            'prediction_cutoff = "lower"',
            "cutoff_rad_s=60",
            "decimation=10",
            f"J1 error {e_sol:.1%}",
            f"{e_def:.1%}",
        ):
            assert s not in before, s
        # exercise 2: the regressor and the solve
        before = text_before(nb, at["ls_fit"])
        for s in ("np.ones(len(idx))", "np.linalg.lstsq", "[ddth[idx], dth[idx]"):
            assert s not in before, s
        # exercise 3: the directions and the figures at 5x noise
        before = text_before(nb, at["md_mid_noise"])
        for s in ('"D": "smaller"', '"J": "same"', "noise_std_rad=5", "MD smaller", "MD same"):
            assert s not in before, s
        for ls_abs, md_abs in figs.values():
            assert f"{ls_abs.mean():.3%}" not in before and f"{md_abs.mean():.3%}" not in before


def test_ls_fit_beside_draws_the_students_fit_or_none():
    t, measured, ref, mine = checks.ls_fit_beside(_fit)
    assert t.shape == measured.shape == ref.shape == mine.shape and np.allclose(mine, ref, rtol=1e-6, atol=1e-9)
    assert np.corrcoef(ref, measured)[0, 1] > 0.9  # the library's fit explains the torque
    unfiltered = checks.ls_fit_beside(lambda *a: _fit(*a, filter_tau=False))[3]
    assert not np.allclose(unfiltered, ref, rtol=1e-3)
    assert checks.ls_fit_beside(None)[3] is None and checks.ls_fit_beside(lambda *a: None)[3] is None
    assert checks.ls_fit_beside(lambda *a: 1 / 0)[3] is None
