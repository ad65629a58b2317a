"""The course on notebook 00: student version, grading, each check (right and wrong), no leaked answers."""

import nbformat
import numpy as np
import pytest
from course_answers import answer_strings
from course_support import course_tests, leaked, text_before
from scipy import signal

from lettersim.control import PseudoDerivative
from lettersim.control.filters import lowpass_coeffs
from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb00_touch_pair as checks

NB00, graded_student, TestBasics = course_tests("00_the_touch_pair.ipynb", checks, 5, 3, 7.0)


# -- exercise 1: build the pseudo-derivative ---------------------------------------------------------


def _tustin_loop(theta, period_s, g):
    gt = g * period_s
    b0, a1 = 2 * g / (2 + gt), (gt - 2) / (gt + 2)
    out, prev, y = np.empty_like(theta), theta[0], np.zeros(theta.shape[1:])
    for k in range(len(theta)):
        y = b0 * (theta[k] - prev) - a1 * y
        prev, out[k] = theta[k], y
    return out


def _lfilter_at_rest(theta, period_s, g):
    b, a = signal.bilinear([g, 0.0], [1.0, g], fs=1 / period_s)
    zi = signal.lfilter_zi(b, a)[:, None] * theta[0]  # the steady state of a constant input: output 0
    return signal.lfilter(b, a, theta, axis=0, zi=zi)[0]


def _from_zero(theta, period_s, g):
    return _tustin_loop(np.vstack([np.zeros((1, theta.shape[1])), theta]), period_s, g)[1:]


def _difference(theta, period_s, g):
    return np.vstack([np.zeros((1, theta.shape[1])), np.diff(theta, axis=0) / period_s])


def _backward_euler(theta, period_s, g):
    out, prev, y = np.empty_like(theta), theta[0], np.zeros(theta.shape[1:])
    for k in range(len(theta)):
        y = (y + g * (theta[k] - prev)) / (1 + g * period_s)
        prev, out[k] = theta[k], y
    return out


def _lowpass(theta, period_s, g):
    return signal.lfilter(*lowpass_coeffs(g, period_s), theta, axis=0)


def _library_filter(theta, period_s, cutoff_rad_s):
    pd = PseudoDerivative(cutoff_rad_s, period_s, theta.shape[1:])
    pd.reset(theta[0], np.zeros(theta.shape[1:]))
    return np.array([pd.step(row) for row in theta])


def test_pseudo_derivative_check():
    for right in (_tustin_loop, _lfilter_at_rest):
        v = checks.check_pseudo_derivative(right)
        assert v.passed and v.points == 3.0 and v.message.startswith("correct"), v.message
    reference = checks.reference_pseudo_derivative
    for borrowed, name in (
        (reference, "reference_pseudo_derivative"),
        (lambda th, t, g: reference(th, t, g), "reference_pseudo_derivative"),
        (_library_filter, "PseudoDerivative"),
    ):  # the library's own answer is not the student's
        v = checks.check_pseudo_derivative(borrowed)
        assert not v.passed and v.points == 0.0 and f"uses the library's {name}" in v.message, v.message
    for wrong, hint in (
        (_from_zero, "at rest at zero"),
        (_difference, "plain difference"),
        (_backward_euler, "backward Euler"),
        (lambda th, t, g: -_tustin_loop(th, t, g), "sign"),
        (_lowpass, "low-pass"),
    ):
        v = checks.check_pseudo_derivative(wrong)
        assert not v.passed and v.points == 0.0 and hint in v.message, v.message
    at_1ms = checks.check_pseudo_derivative(lambda th, t, g: _tustin_loop(th, 0.001, g))  # ignores the period
    assert not at_1ms.passed and "T = 4 ms" in at_1ms.message
    at_40 = checks.check_pseudo_derivative(lambda th, t, g: _tustin_loop(th, t, 40.0))  # ignores the cut-off
    assert not at_40.passed and "g = 150 rad/s" in at_40.message
    assert "input's shape" in checks.check_pseudo_derivative(lambda th, t, g: th[:, 0]).message
    assert "raised ZeroDivisionError" in checks.check_pseudo_derivative(lambda *a: 1 / 0).message
    assert checks.check_pseudo_derivative(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_pseudo_derivative(None).message.startswith(NOT_DONE)


def test_reference_is_the_controllers_filter_started_at_rest():
    theta = checks._pd_inputs(0.001)
    pd = PseudoDerivative(40.0, 0.001, (3,))
    pd.reset(theta[0], np.zeros(3))
    assert np.array_equal(checks.reference_pseudo_derivative(theta, 0.001, 40.0)[5], [pd.step(r) for r in theta][5])


# -- exercise 2: velocity noise at 120 rad/s -----------------------------------------------------------


@pytest.fixture(scope="module")
def still():
    theta = checks.encoder_still()
    return theta, checks.velocity_rms(theta, 120.0), checks.velocity_rms(theta, 40.0)


def test_velocity_noise_check(still):
    theta, rms, rms_40 = still
    assert 2.8 < (rms / rms_40).mean() < 3.0  # the high-frequency gain of g s / (s + g) is g
    right = checks.check_velocity_noise(3, theta, rms)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    assert checks.check_velocity_noise(3.0, theta, rms * 1.005).passed  # within 1 %
    ratio = f"{(rms / rms_40).mean():.2f}"
    for wrong in (1, 1.7, 9):  # the measurement's point, and not a word of the outcome
        v = checks.check_velocity_noise(wrong, theta, rms)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message
        assert not leaked([ratio, "3x", f"{rms_40[0] * 1e3:.2f}", f"{rms[0] * 1e3:.2f}"], v.message), v.message
    assert checks.check_velocity_noise(9, theta, rms * 1.2).points == 0.0
    assert "40 rad/s" in checks.check_velocity_noise(3, theta, rms_40).message
    pd = PseudoDerivative(120.0, 1e-3, (3,))
    pd.reset(np.zeros(3), np.zeros(3))  # started at zero, not at the first reading
    from_zero = np.sqrt((np.array([pd.step(th) for th in theta]) ** 2).mean(axis=0))
    assert "not at zero" in checks.check_velocity_noise(3, theta, from_zero).message
    raw = np.sqrt(((np.diff(theta, axis=0) / 1e-3) ** 2).mean(axis=0))  # a raw finite difference
    for slip in (raw, np.sqrt((np.gradient(theta, 1e-3, axis=0) ** 2).mean(axis=0))):
        message = checks.check_velocity_noise(3, theta, slip).message
        assert "raw finite difference" in message and "not at zero" not in message, message
    assert "Hint: run the pseudo-derivative" in checks.check_velocity_noise(3, theta, rms * 100).message
    v = checks.check_velocity_noise(3, theta, rms * 1.2)  # the prediction's point; the right RMS unsaid
    assert not v.passed and v.points == 1.0 and "Hint:" in v.message and f"{rms[0] * 1e3:.2f}" not in v.message
    assert "one of" in checks.check_velocity_noise(2, theta, rms).message
    assert "moves" in checks.check_velocity_noise(3, checks.free_swing()[1], rms).message
    assert "three finite" in checks.check_velocity_noise(3, theta, rms[:2]).message
    assert "(T, 3)" in checks.check_velocity_noise(3, theta[:, :2], rms).message
    assert checks.check_velocity_noise(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_velocity_noise(3, theta, None).message.startswith(NOT_DONE)


def test_velocity_noise_is_graded_on_the_students_own_log(still):
    """Another encoder seed gives other figures; the check measures them on the log it is given."""
    other = checks.encoder_still(seed=7)
    assert checks.check_velocity_noise(3, other, checks.velocity_rms(other, 120.0)).passed
    assert not checks.check_velocity_noise(3, other, still[1] * 1.3).passed


def test_velocity_noise_figure_draws_the_estimate_at_both_cutoffs_over_the_whole_log(still):
    theta, rms, _ = still
    fig = checks.velocity_noise_beside(theta, 120.0, rms)
    np.testing.assert_array_equal(fig["yours"], checks.reference_pseudo_derivative(theta, 1e-3, 120.0))
    np.testing.assert_array_equal(fig["notebooks"], checks.reference_pseudo_derivative(theta, 1e-3, 40.0))
    assert fig["window"] == (0.0, (len(theta) - 1) * 1e-3) and f"{rms[0] * 1e3:.1f}" in fig["title"]
    assert "your RMS" not in checks.velocity_noise_beside(theta, 120.0, None)["title"]
    with pytest.raises(ValueError, match=r"theta_still has shape \(5,\); expected \(T, 3\)"):
        checks.velocity_noise_beside(np.zeros(5))


# -- exercise 3: the highest paper height with the whole sheet in reach -------------------------------


def test_sheet_reach_check():
    answer, binds, share = checks.reach_table()
    assert (answer, binds) == (163.0, "theta2")  # the upper arm's upper limit (1.75 rad)
    assert share[answer] == 1.0 and share[answer + 1] < 1.0
    right = checks.check_sheet_reach("theta2", 163)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    assert checks.check_sheet_reach("theta2", 163.2).passed
    for wrong_binds in ("theta1", "theta3", "reach"):  # the height's point, and not a word of the outcome
        v = checks.check_sheet_reach(wrong_binds, 163)
        assert not v.passed and v.points == 1.0 and not leaked(["theta2", "163", "99.2"], v.message), v.message
    for wrong, hint in ((160, "1 mm steps"), (162, "higher up"), (170, "look lower"), (110, "stand"), (0.163, "in m")):
        v = checks.check_sheet_reach("theta2", wrong)  # the prediction's point; the height unsaid
        assert not v.passed and v.points == 1.0 and hint in v.message, v.message
        assert not leaked([" 163 mm", "164 mm"], v.message), v.message
    assert checks.check_sheet_reach("theta1", 170).points == 0.0
    assert "one of" in checks.check_sheet_reach("elbow", 163).message
    assert checks.check_sheet_reach(None, None).message.startswith(NOT_DONE)
    assert checks.check_sheet_reach("theta2", None).message.startswith(NOT_DONE)


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, still):
    path, executed, _ = graded_student
    _, rms, rms_40 = still
    answer, binds, _ = checks.reach_table()
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: the Tustin coefficients and the update
        answers = ["(gT - 2) / (gT + 2)", "2 * cutoff_rad_s / (2 + gT)", "b0 * (theta[k] - theta_prev)"]
        assert not leaked(answers, text_before(nb, at["pseudo_derivative"]))
        # exercise 2: the noise at 120 rad/s and the factor
        answers = [f"{(rms / rms_40).mean():.2f}", "grows_by = 3", str(np.round(rms * 1e3, 2))]
        answers += [f"{r * 1e3:.2f}" for r in rms]
        assert not leaked(answers, text_before(nb, at["velocity_noise"]))
        # exercise 3: the height and what binds
        answers = [f"{answer:.0f} mm", f"{answer:.0f}.", f"= {answer:.0f}", f'binds_first = "{binds}"']
        assert not leaked(answers, text_before(nb, at["sheet_reach"]))


def test_answer_strings_name_the_checked_answers(still):
    strings = list(answer_strings(checks.__name__))
    assert "163 mm" in strings and 'binds_first = "theta2"' in strings
    assert f"{still[1][0] * 1e3:.2f} mrad/s" in strings
    assert all(len(s) >= 5 for s in strings)  # no bare short numbers
