"""The course on notebook 04: student version, grading, each check (right and wrong), no leaked answers."""

import math

import nbformat
import numpy as np
import pytest
from course_support import course_tests, leaked, text_before
from scipy import signal

from lettersim.control.filters import lowpass_coeffs
from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb04_spectrum as checks
from lettersim.data import band_split, g_low_rad_s

NB04, graded_student, TestBasics = course_tests("04_spectrum_analysis.ipynb", checks, 5, 3, 7.0)


# -- exercise 1: g_LOW for st_d = 600 ms and the torque's share below it --------------------------


@pytest.fixture(scope="module")
def tau_600():
    g = g_low_rad_s(0.6)
    ref, se = checks.kept_share("tau_res_s", g)
    return g, ref, se


def test_glow_share_check(tau_600):
    g, share, se = tau_600
    assert g == pytest.approx(math.pi / 0.6)
    right = checks.check_glow_share("theta", g, share)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    # within the spread over trials passes, beyond it fails
    assert checks.check_glow_share("theta", g, share + np.maximum(1.5 * se, 0.0005)).passed
    assert not checks.check_glow_share("theta", g, share + 3 * se + 2e-3).passed
    answers = [f"{g:.2f}", "'theta'", *(f"{x * 100:.1f}" for x in share)]
    for wrong in ("tau", "same"):  # the angle keeps more on every joint, beyond the spread
        v = checks.check_glow_share(wrong, g, share)  # the measurement's point, and not a word of the outcome
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message, v.message
        assert not [a for a in answers if a in v.message], v.message
    for bad_g, hint in ((2 * g, "sampling frequency"), (g / (2 * math.pi), "in Hz"), (g_low_rad_s(0.4), "400 ms")):
        v = checks.check_glow_share("theta", bad_g, share)  # the prediction's point; g_LOW unsaid
        assert not v.passed and v.points == 1.0 and hint in v.message and f"{g:.2f}" not in v.message, v.message
    assert checks.check_glow_share("tau", 2 * g, share).points == 0.0
    assert "not percent" in checks.check_glow_share("theta", g, share * 100).message
    assert "share above" in checks.check_glow_share("theta", g, 1 - share).message
    theta = checks.kept_share("theta_s", g)[0]
    assert "angle's share" in checks.check_glow_share("theta", g, theta).message
    assert "three finite shares" in checks.check_glow_share("theta", g, share[:2]).message
    assert checks.check_glow_share(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_glow_share("theta", None, None).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_glow_share("angle", g, share).message


# -- exercise 2: the longest hold of joint 2's torque that keeps 99 % --------------------------------


def _lost(periods, fn=lambda kept: 1 - kept):
    return {round(float(t), 2): float(fn(checks.kept_share("tau_res_s", math.pi / t)[0][1])) for t in periods}


@pytest.fixture(scope="module")
def lost_all():
    return _lost(np.arange(1, 31) * 0.02)


def test_hold_period_check(lost_all):
    ok, table = checks._accepted_periods()
    assert ok == [0.34]  # 360 ms keeps 98.8 %, more than two standard errors below 99 %
    right = checks.check_hold_period(0.34, lost_all)
    assert right.passed and right.points == 2.0
    too_short = checks.check_hold_period(0.32, lost_all)
    assert not too_short.passed and "try longer" in too_short.message
    too_long = checks.check_hold_period(0.36, lost_all)
    assert not too_long.passed and "try shorter" in too_long.message
    assert "not a multiple of 20 ms" in checks.check_hold_period(0.33, lost_all).message
    assert "did not measure" in checks.check_hold_period(0.34, _lost([0.1, 0.2])).message
    kept = checks.check_hold_period(0.34, _lost([0.1, 0.34], fn=lambda k: k))
    assert not kept.passed and "share kept" in kept.message
    assert "not percent" in checks.check_hold_period(0.34, _lost([0.34], fn=lambda k: 100)).message
    for wrong_joint in (0, 2):  # joint 1's or joint 3's column for joint 2's
        lost = {t: float(1 - checks.kept_share("tau_res_s", math.pi / t)[0][wrong_joint]) for t in (0.1, 0.34)}
        message = checks.check_hold_period(0.34, lost).message
        assert f"joint {wrong_joint + 1}'s share ([{wrong_joint}])" in message and "2 pi / T" not in message, message
    assert checks.check_hold_period(None, {}).message.startswith(NOT_DONE)
    assert checks.check_hold_period(0.34, {}).passed  # set with the slider: the recorded value alone
    assert checks.check_hold_period(0.34, None).passed
    assert "try shorter" in checks.check_hold_period(0.5, None).message
    assert "must be a period in s" in checks.check_hold_period("long", None).message
    assert checks.check_hold_period(None, lost_all).message.startswith(NOT_DONE)


def test_hold_period_accepts_a_neighbour_that_ties_within_the_spread(monkeypatch):
    """A synthetic table: 360 ms keeps 98.98 % +- 0.02 %, a tie with 99 %; 380 ms clearly fails."""
    shares = {0.32: (0.993, 1e-4), 0.34: (0.991, 1e-4), 0.36: (0.9898, 2e-4), 0.38: (0.985, 1e-4)}

    def fake(name, cutoff_rad_s):
        t = round(math.pi / cutoff_rad_s, 6)
        kept, se = shares.get(t, (0.999 if t < 0.32 else 0.98, 1e-4))
        return np.full(3, kept), np.full(3, se)

    monkeypatch.setattr(checks, "kept_share", fake)
    ok, _ = checks._accepted_periods()
    assert ok == [0.34, 0.36]  # 340 ms (the exact answer) and its neighbour within the spread


# -- exercise 3: build MD's band split ----------------------------------------------------------------


def _library(x, period_s, cutoff_rad_s):
    return band_split(x, period_s, cutoff_rad_s, zero_phase=False)


def _tustin_loop(x, period_s, cutoff_rad_s):
    a = cutoff_rad_s * period_s
    b0, a1 = a / (2 + a), (a - 2) / (a + 2)
    low, xp, yp = np.empty_like(x), x[0], x[0]
    for k in range(len(x)):
        low[k] = b0 * (x[k] + xp) - a1 * yp
        xp, yp = x[k], low[k]
    return low, x - low


def _from_zero(x, period_s, cutoff_rad_s):
    low = signal.lfilter(*lowpass_coeffs(cutoff_rad_s, period_s), x, axis=0)
    return low, x - low


def _backward_euler(x, period_s, cutoff_rad_s):
    c = cutoff_rad_s * period_s
    low, y = np.empty_like(x), x[0]
    for k in range(len(x)):
        y = (y + c * x[k]) / (1 + c)
        low[k] = y
    return low, x - low


def _zero_phase(x, period_s, cutoff_rad_s):
    low = signal.filtfilt(*lowpass_coeffs(cutoff_rad_s, period_s), x, axis=0, padtype="odd")
    return low, x - low


def _swapped(x, period_s, cutoff_rad_s):
    return _tustin_loop(x, period_s, cutoff_rad_s)[::-1]


def _high_is_x(x, period_s, cutoff_rad_s):
    return _tustin_loop(x, period_s, cutoff_rad_s)[0], x


def test_band_split_check():
    v = checks.check_band_split(_tustin_loop)
    assert v.passed and v.points == 3.0, v.message
    v = checks.check_band_split(_library)  # band_split(..., zero_phase=False): the library's own answer
    assert not v.passed and v.points == 0.0 and "uses the library's band_split" in v.message, v.message
    for wrong, hint in (
        (_from_zero, "at rest at zero"),
        (_backward_euler, "backward Euler"),
        (_zero_phase, "zero-phase"),
        (_swapped, "swapped"),
        (_high_is_x, "x - low"),
    ):
        v = checks.check_band_split(wrong)
        assert not v.passed and v.points == 0.0 and hint in v.message, v.message
    assert (
        "T = 1 ms"
        in checks.check_band_split(lambda x, t, g: _library(x, 0.02, g) if t < 0.01 else _library(x, t, g)).message
    )
    assert "input's shape" in checks.check_band_split(lambda x, t, g: (x[:, 0], x[:, 0])).message
    assert "raised ZeroDivisionError" in checks.check_band_split(lambda *a: 1 / 0).message
    assert checks.check_band_split(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_band_split(None).message.startswith(NOT_DONE)


# -- no answer shows before its exercise ---------------------------------------------------------


def _shares(share) -> list[str]:
    """The ways a per-joint share may be printed: rounded percent lists, single values."""
    out = [str(np.round(share * 100, 1)), str(np.round(share * 100, 1).tolist())]
    for s in share:
        out += [f"{s * 100:.1f} %", f"{s * 100:.1f}%", f"{s:.2%}", f"{s:.3f}", f"{s:.4f}"]
    return out


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, tau_600):
    path, executed, _ = graded_student
    g, share, _ = tau_600
    ok, table = checks._accepted_periods()
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: g_LOW at 600 ms, the torque's shares below it, the prediction
        answers = [f"{g:.2f}", f"{g:.3f}", f"{g:.4g}", "pi / 0.6", "g_low_rad_s(0.6)", 'keeps_more = "theta"']
        assert not leaked(answers + _shares(share), text_before(nb, at["glow_share"]))
        # exercise 2: the longest period, in every unit, and the shares lost there
        answers = [f"{1 - table[t][0]:.2%}" for t in ok]
        for t in ok:
            answers += [f"{t * 1e3:.0f} ms", f"{t * 1e3:g}]", f" {t * 1e3:.0f} ", f"= {t:g}", f"{t:.2f}"]
        assert not leaked(answers, text_before(nb, at["hold_period"]))
        # exercise 3: the Tustin coefficients and the update
        answers = ["(a - 2) / (a + 2)", "a / (2 + a)", "b0 * (x[k] + x_prev)"]
        assert not leaked(answers, text_before(nb, at["band_split"]))


def test_band_split_beside_draws_the_students_low_band_or_none():
    t, x, ref, mine = checks.band_split_beside(_tustin_loop)
    assert t.shape == x.shape == ref.shape == mine.shape and np.allclose(mine, ref, atol=1e-12)
    _, _, _, euler = checks.band_split_beside(_backward_euler)
    assert not np.allclose(euler, ref, atol=1e-6)  # a wrong split shows as a different line
    assert checks.band_split_beside(None)[3] is None and checks.band_split_beside(lambda *a: None)[3] is None
    assert checks.band_split_beside(lambda *a: 1 / 0)[3] is None  # the check cell reports the error


def test_band_split_explorer_says_where_it_splits():
    """The label names the cut-off the top panel splits at, which is the cut-off slider's."""
    import matplotlib.pyplot as plt

    from lettersim import widgets
    from lettersim.course.shipped import demos

    plt.close("all")
    panel = widgets.band_split_explorer(demos()[0], channel="tau_res_s", joint=1)
    (cutoff, period), label = panel.children[0].children, panel.children[1]
    for value in (3.0, 12.0):
        cutoff.value, period.value = value, 600
        split_at = plt.gcf().axes[0].get_title().split(" split at ")[1]
        assert f"splits at the cut-off slider's {split_at}" in label.value, (label.value, split_at)
        assert label.value.startswith("Nyquist of 600 ms: 5.24 rad/s")
    plt.close("all")


def test_glow_share_figure_shades_below_the_students_and_the_notebooks_cutoff():
    from lettersim.course.shipped import demos, stack
    from lettersim.spectrum import psd

    figs = checks.spectra_beside(("theta_s", "tau_res_s"), g_low_rad_s(0.6))
    for fig, name in zip(figs, ("theta_s", "tau_res_s"), strict=True):
        spec = psd(stack(name), demos().period_s)
        np.testing.assert_allclose(fig["notebooks"], spec.power[1])
        np.testing.assert_allclose(fig["omega_rad_s"], spec.omega_rad_s)
        assert fig["yours_cutoff_rad_s"] == g_low_rad_s(0.6) and fig["notebooks_cutoff_rad_s"] == g_low_rad_s(0.4)
    assert checks.spectra_beside(("tau_res_s",), None)[0]["yours_cutoff_rad_s"] is None
    with pytest.raises(ValueError, match="joint = 3 is out of range"):
        checks.spectra_beside(("tau_res_s",), 1.0, joint=3)


def test_hold_period_widget_is_skipped_by_the_grader_and_the_value_is_recorded_in_code():
    from lettersim.course.notebooks import _is_widget_cell

    nb = nbformat.read(NB04, as_version=4)
    cells = {c.get("id"): c for c in nb.cells}
    slider = cells["hold_period-slider"]
    assert "widgets.hold_period_slider(" in slider.source and _is_widget_cell(slider)
    answer = cells["hold_period_answer"]
    assert not _is_widget_cell(answer) and "longest_period_s = " in answer.source
