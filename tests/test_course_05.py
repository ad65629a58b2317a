"""The course on notebook 05: student version, grading, each check (right and wrong), no leaked answers."""

import nbformat
import numpy as np
import pytest
import torch
import torch.nn.functional as F
from course_answers import answer_strings
from course_support import course_tests, leaked, text_before

from lettersim.course import NOT_DONE, exercises
from lettersim.course import nb05_training as checks
from lettersim.data import g_low_rad_s
from lettersim.models import MDConfig, MDModel, MultiRateConfig, MultiRateLSTM, build_model

NB05, graded_student, TestBasics = course_tests("05_training_md_vs_plt.ipynb", checks, 6, 4, 9.0)


# -- exercise 1: hold periods of a multi-rate model -----------------------------------------------


def _hold_model(theta=0.6, dtheta=0.6, tau=0.06):
    return MultiRateLSTM(MultiRateConfig(theta_period_s=theta, dtheta_period_s=dtheta, tau_period_s=tau))


def test_hold_counts_check():
    model = _hold_model()
    counts = {"theta": 24, "dtheta": 24, "tau": 249}  # boundaries 0, 30, ..., 720 and 0, 3, ..., 747 of 750
    assert checks.input_changes(model) == counts
    held, se = checks.copy_rmse(model)
    fresh, _ = checks.copy_rmse(None)
    assert held["theta"] > 2 * fresh["theta"] and held["tau"] > fresh["tau"]  # holding costs the copy
    right = checks.check_hold_counts(model, counts, held)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    within = {g: held[g] + 1.5 * se[g] for g in ("theta", "tau")}
    assert checks.check_hold_counts(model, counts, within).passed
    beyond = {"theta": held["theta"] + 3 * se["theta"] + 1e-3, "tau": held["tau"]}
    assert not checks.check_hold_counts(model, counts, beyond).passed
    # off by one (the start counted as a change), and the 400 ms PLT's counts
    for wrong in ({"theta": 25, "dtheta": 25, "tau": 250}, {"theta": 37, "dtheta": 37, "tau": 249}):
        v = checks.check_hold_counts(model, wrong, held)  # the measurement's point; the counts unsaid
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "your measurement is right" in v.message
        assert "249" not in v.message and "24," not in v.message
    v = checks.check_hold_counts(model, counts, {"theta": fresh["theta"], "tau": held["tau"]})
    assert not v.passed and v.points == 1.0 and "unheld slave" in v.message and "your prediction is right" in v.message
    v = checks.check_hold_counts(model, counts, {g: 1e3 * held[g] for g in ("theta", "tau")})
    assert not v.passed and "mrad" in v.message
    assert checks.check_hold_counts(model, {"theta": 25, "dtheta": 25, "tau": 250}, beyond).points == 0.0
    v = checks.check_hold_counts(build_model("plt"), counts, held)
    assert not v.passed and "600 ms" in v.message
    v = checks.check_hold_counts(_hold_model(dtheta=0.02), counts, held)
    assert not v.passed and "the exercise asks for" in v.message
    assert "MultiRateLSTM" in checks.check_hold_counts(build_model("md"), counts, held).message
    assert "a number for each" in checks.check_hold_counts(model, {"theta": 24}, held).message
    assert checks.check_hold_counts(None, None, None).message.startswith(NOT_DONE)
    assert checks.check_hold_counts(model, None, None).message.startswith(NOT_DONE)
    assert checks.check_hold_counts(model, counts, None).message.startswith(NOT_DONE)


# -- exercise 2: MD at st_d = 800 ms ----------------------------------------------------------------


@pytest.fixture(scope="module")
def md_800():
    rms = {m: checks.low_theta_rms(0.8, m)[0] for m in ("hold", "interp")}
    return MDModel(MDConfig(long_period_s=0.8)), g_low_rad_s(0.8), rms


def test_md_period_check(md_800):
    model, g, rms = md_800
    assert g == pytest.approx(np.pi / 0.8)
    assert model.low_stream(model.split(np.zeros((1, 750, 9)))[0]).shape[1] == 19
    right = checks.check_md_period(model, g, 19, rms, "interp")
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    for wrong in ("hold", "same"):  # interpolation's error grows by the larger factor, beyond the spread
        v = checks.check_md_period(model, g, 19, rms, wrong)  # the measurement's point; the figures unsaid
        assert not v.passed and v.points == 1.0 and "curvature" in v.message and "mrad" not in v.message
        assert "interpolation's error grows" not in v.message
    for bad_g, hint in ((2 * g, "sampling frequency"), (g / (2 * np.pi), "in Hz"), (3 * g, "eq. 10")):
        v = checks.check_md_period(model, bad_g, 19, rms, "interp")
        assert not v.passed and v.points == 1.0 and hint in v.message and "mrad" not in v.message
    assert checks.check_md_period(model, 3 * g, 19, rms, "hold").points == 0.0
    for bad_n in (18, 38, 18.75):
        v = checks.check_md_period(model, g, bad_n, rms, "interp")
        assert not v.passed and "low_stream" in v.message
    at_400 = {m: checks.low_theta_rms(0.4, m)[0] for m in ("hold", "interp")}
    assert "400 ms" in checks.check_md_period(model, g, 19, at_400, "interp").message
    assert "not mrad" in checks.check_md_period(model, g, 19, {m: 1e3 * r for m, r in rms.items()}, "interp").message
    v = checks.check_md_period(MDModel(), g, 19, rms, "interp")
    assert not v.passed and "long_period_s = 0.8" in v.message
    v = checks.check_md_period(MDModel(MDConfig(long_period_s=0.8, cutoff_rad_s=3.0)), g, 19, rms, "interp")
    assert not v.passed and "eq. 10" in v.message
    assert "MDModel" in checks.check_md_period(build_model("plt"), g, 19, rms, "interp").message
    assert "must be one of" in checks.check_md_period(model, g, 19, rms, "linear").message
    assert checks.check_md_period(None, None, None, None, None).message.startswith(NOT_DONE)
    assert checks.check_md_period(None, None, None, None, "interp").message.startswith(NOT_DONE)


# -- exercise 3: one training step ------------------------------------------------------------------


def _windows(streams, trial, start, window_len):
    steps = start[:, None] + torch.arange(window_len)
    return streams["x"][trial[:, None], steps], streams["y"][trial[:, None], steps]


def _right(model, optimiser, streams, trial, start, window_len):
    xb, yb = _windows(streams, trial, start, window_len)
    loss = F.mse_loss(model(xb), yb)
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return loss.item()


def _right_by_hand(model, optimiser, streams, trial, start, window_len):
    """The same step with the loss written out and a tensor returned (accepted)."""
    pairs = list(zip(trial.tolist(), start.tolist(), strict=True))
    xb = torch.stack([streams["x"][i, s : s + window_len] for i, s in pairs])
    yb = torch.stack([streams["y"][i, s : s + window_len] for i, s in pairs])
    loss = ((model(xb) - yb) ** 2).mean()
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return loss.detach()


def _no_zero_grad(model, optimiser, streams, trial, start, window_len):
    xb, yb = _windows(streams, trial, start, window_len)
    loss = F.mse_loss(model(xb), yb)
    loss.backward()
    optimiser.step()
    return loss.item()


def _no_step(model, optimiser, streams, trial, start, window_len):
    xb, yb = _windows(streams, trial, start, window_len)
    loss = F.mse_loss(model(xb), yb)
    optimiser.zero_grad()
    loss.backward()
    return loss.item()


def _sum_loss(model, optimiser, streams, trial, start, window_len):
    xb, yb = _windows(streams, trial, start, window_len)
    loss = F.mse_loss(model(xb), yb, reduction="sum")
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return loss.item()


def _shifted_target(model, optimiser, streams, trial, start, window_len):
    xb, _ = _windows(streams, trial, start, window_len)
    _, yb = _windows(streams, trial, start - 1, window_len)  # the master at k, not k + 1
    loss = F.mse_loss(model(xb), yb)
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return loss.item()


def test_train_step_check():
    for right in (_right, _right_by_hand):
        v = checks.check_train_step(right)
        assert v.passed and v.points == 3.0 and v.message.startswith("correct"), v.message
    for wrong, hint in (
        (_no_zero_grad, "zero_grad"),
        (_no_step, "optimiser.step()"),
        (_sum_loss, "sum of squared errors"),
        (_shifted_target, "mean squared error"),
    ):
        v = checks.check_train_step(wrong)
        assert not v.passed and v.points == 0.0 and hint in v.message, v.message
    assert "raised ZeroDivisionError" in checks.check_train_step(lambda *a: 1 / 0).message
    assert "as a number" in checks.check_train_step(lambda *a: "low").message
    assert checks.check_train_step(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_train_step(None).message.startswith(NOT_DONE)


def test_step_loss_curves_lie_on_the_library_curve():
    mine, library = checks.step_loss_curves(_right, epochs=3)
    np.testing.assert_allclose(mine, library, rtol=1e-6)
    stub, library = checks.step_loss_curves(lambda *a: None, epochs=2)
    assert np.isnan(stub).all() and np.isfinite(library).all()


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, md_800):
    path, executed, _ = graded_student
    _, g, rms = md_800
    held, _ = checks.copy_rmse(_hold_model())
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: the counts and the held copy errors
        answers = ["24 changes", "'theta': 24", "'tau': 249", "= 24", "750 // 30", "theta_period_s=0.6"]
        answers += [f"{held['theta'] * 1e3:.1f} mrad", f"{held['tau'] * 1e3:.1f} mN m", f"{held['theta']:.4f}"]
        assert not leaked(answers, text_before(nb, at["hold_counts"]))
        # exercise 2: g_LOW at 800 ms, RNN_LOW's inputs, the errors there, the prediction
        answers = [f"{g:.2f}", f"{g:.3f}", "pi / 0.8", "long_period_s=0.8", "19 RNN_LOW", 'grows_more = "interp"']
        for r in rms.values():
            answers += [f"{r * 1e3:.1f} mrad", f"{r * 1e3:.2f} mrad", f"{r:.4f}"]
        assert not leaked(answers, text_before(nb, at["md_period"]))
        # exercise 3: the body of the step
        answers = ["loss.backward()", "optimiser.zero_grad()", "start[:, None] + torch.arange"]
        assert not leaked(answers, text_before(nb, at["train_step"]))


def test_answer_strings_are_the_checked_answers():
    strings = list(answer_strings(checks.__name__))
    assert f"{g_low_rad_s(0.8):.2f} rad/s" in strings and "24 changes" in strings
    assert all(len(s) >= 4 for s in strings)


# -- exercise 4: the clock ---------------------------------------------------------------------------


def _clock(x, step_s, letter_s, k0=0, scale=1.0, shift=0):
    t = (k0 + shift + np.arange(x.shape[1])) * step_s / letter_s * scale
    return np.concatenate([x, np.broadcast_to(t[None, :, None], (*x.shape[:2], 1)).astype(x.dtype)], axis=-1)


def test_clock_check():
    right = checks.check_clock(_clock)
    assert right.passed and right.points == 2.0 and right.message.startswith("correct")
    wrong = {
        "letters, not seconds": lambda x, s, L, k0=0: _clock(x, s, L, k0, scale=L),
        "starts its clock later": lambda x, s, L, k0=0: _clock(x, s, L, 0),
        "not one step later": lambda x, s, L, k0=0: _clock(x, s, L, k0, shift=1),
        "keep the inputs' dtype": lambda x, s, L, k0=0: _clock(x.astype(np.float64), s, L, k0),
        "come back unchanged": lambda x, s, L, k0=0: _clock(x * 2, s, L, k0),
        "return shape": lambda x, s, L, k0=0: x,
        "raised ZeroDivisionError": lambda x, s, L, k0=0: 1 / 0,
    }
    for message, fn in wrong.items():
        v = checks.check_clock(fn)
        assert not v.passed and v.points == 0.0 and message in v.message, (message, v.message)
    from lettersim.models import with_clock

    borrowed = checks.check_clock(lambda x, s, L, k0=0: with_clock(x, s, L, k0))
    assert not borrowed.passed and "uses the library's with_clock" in borrowed.message
    assert checks.check_clock(None).message.startswith(NOT_DONE)
    assert checks.check_clock(lambda *a: None).message.startswith(NOT_DONE)
    assert [c[:2] for c in checks.CLOCK_CASES][1] == (0.02, 40)  # a window that does not start the letter
