"""Checks of notebook 05's exercises (hold periods of a multi-rate model; MD at another st_d; a training
step; the clock input, built by hand).

Every expected answer is computed here at check time from the shipped demonstrations
(``lettersim.data_path("demos", "demos_20ms")``) and, where the student built a model, from that
model. Measured figures tie within the spread over the 45 trials (two standard errors of the
per-trial figures). A missing answer gives ``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import copy
import functools

import numpy as np
import torch

from lettersim.course.nb04_spectrum import g_low_verdict
from lettersim.course.predictions import records
from lettersim.course.shipped import demos
from lettersim.course.verdict import (
    Verdict,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    prediction_verdict,
    standard_error,
    student_call,
)
from lettersim.data.preprocess import g_low_rad_s
from lettersim.data.windows import sample_windows
from lettersim.models.md import MDConfig, MDModel
from lettersim.models.multirate import MultiRateLSTM
from lettersim.models.net import GROUPS, slave_master_arrays, with_clock
from lettersim.models.train import TrainConfig, Trainer, build_model, fit, split_trials, training_threads
from lettersim.params import LETTER_S, LONG_PERIOD_S, MODEL_PERIOD_S

__all__ = [
    "HOLD_PERIODS_S",
    "MD_CHOICES",
    "POINTS",
    "ST_D_S",
    "CLOCK_CASES",
    "STEP_CFG",
    "check_hold_counts",
    "check_md_period",
    "check_clock",
    "check_train_step",
    "copy_rmse",
    "input_changes",
    "low_theta_rms",
    "step_loss_curves",
]

POINTS = {"hold_counts": 2.0, "md_period": 2.0, "train_step": 3.0, "clock": 2.0}  # as the notebook's metadata
HOLD_PERIODS_S = {"theta": 0.6, "dtheta": 0.6, "tau": 0.06}  # exercise 1: periods used nowhere else in the course
ST_D_S = 0.8  # exercise 2: MD's long period st_d [s] (notebooks 04/05 use 400 and 600 ms elsewhere)
MD_CHOICES = ("hold", "interp", "same")
N_SE = 2.0  # a tie: within this many standard errors over trials
STEP_CFG = TrainConfig(input_noise=0.0, chunks=1)  # exercise 3: the library's step without input noise, one chunk
STEP_SEED = 5  # exercise 3: the windows the check draws (another seed than the notebook's loss curves)
N_CHECK_STEPS = 3  # exercise 3: updates compared (the second one finds a missing zero_grad)
WEIGHT_TOL = 1e-6  # exercise 3: largest |difference| of any weight after the updates
# exercise 4: (step_s, k0, trials, steps): the model's 20 ms from the start, a window from step 40, the
# 1 ms control period in float32
CLOCK_CASES = ((MODEL_PERIOD_S, 0, 3, 750), (MODEL_PERIOD_S, 40, 2, 300), (0.001, 7, 1, 50))


@functools.lru_cache(maxsize=1)
def _arrays() -> tuple[np.ndarray, np.ndarray]:
    return slave_master_arrays(demos())  # (45, 750, 9) each


# -- exercise 1: hold periods of a multi-rate model ----------------------------------------------


def _steps_of(periods_s: dict) -> tuple[int, ...]:
    return tuple(int(round(periods_s[g] / MODEL_PERIOD_S)) for g in GROUPS)


def input_changes(model: MultiRateLSTM, trial: int = 0) -> dict[str, int]:
    """How many times each input group (theta, dtheta, tau) that ``model`` sees changes in one trial."""
    held = model.hold(_arrays()[0][trial : trial + 1])[0]  # (750, 9)
    return {g: int(np.count_nonzero(np.any(np.diff(held[:, c], axis=0) != 0, axis=1))) for g, c in GROUPS.items()}


def copy_rmse(model: MultiRateLSTM | None = None) -> tuple[dict[str, float], dict[str, float]]:
    """({group: RMS error of copying what ``model`` sees of the slave as the master 20 ms later},
    {group: its standard error over trials}), over all shipped trials; tau copied as -tau_s.
    ``model=None``: the unheld slave (CONV's inputs)."""
    x, y = _arrays()
    seen = x if model is None else model.hold(x)
    err = seen[:, :-1].copy()
    err[..., GROUPS["tau"]] *= -1.0
    err -= y[:, 1:]
    rms, se = {}, {}
    for g, cols in GROUPS.items():
        per_trial = np.sqrt(np.mean(err[..., cols] ** 2, axis=(1, 2)))
        rms[g] = float(np.sqrt(np.mean(err[..., cols] ** 2)))
        se[g] = float(standard_error(per_trial))
    return rms, se


def _as_dict(value, keys) -> dict | None:
    try:
        return {k: float(dict(value)[k]) for k in keys}
    except (TypeError, ValueError, KeyError):
        return None


@records("predicted_changes")
def check_hold_counts(model, predicted_changes, measured_copy_rmse) -> Verdict:
    """Exercise 1: ``model`` a ``MultiRateLSTM`` holding (theta, dtheta, tau) for ``HOLD_PERIODS_S``;
    ``predicted_changes`` {group: how often its input changes in one 15 s trial}; ``measured_copy_rmse``
    {"theta", "tau": RMS error of copying the held slave as the master 20 ms later, all trials}."""
    pts = POINTS["hold_counts"]
    if model is None:
        return not_done("build the model with the hold periods asked for", pts)
    if not isinstance(model, MultiRateLSTM):
        return Verdict(False, f"not quite: build a MultiRateLSTM, not a {type(model).__name__}", pts)
    want = _steps_of(HOLD_PERIODS_S)
    have = model.config.periods_steps
    if have != want:
        ms = lambda steps: {g: f"{20 * s} ms" for g, s in zip(GROUPS, steps, strict=True)}  # noqa: E731
        return Verdict(False, f"not quite: your model holds {ms(have)}; the exercise asks for {ms(want)}", pts)
    if predicted_changes is None:
        return not_done("predict how often each input changes (predicted_changes)", pts)
    pred = _as_dict(predicted_changes, GROUPS)
    if pred is None:
        return Verdict(False, f"not quite: predicted_changes must give a number for each of {list(GROUPS)}", pts)
    counts = input_changes(model)
    if measured_copy_rmse is None:
        return not_done("measure the copy error of the held inputs (copy_rmse_held)", pts)
    mine = _as_dict(measured_copy_rmse, ("theta", "tau"))
    if mine is None:
        return Verdict(False, "not quite: copy_rmse_held must give a number for 'theta' and for 'tau'", pts)
    ref, se = copy_rmse(model)
    fresh, _ = copy_rmse(None)
    measured = Verdict(True, "your copy errors of the held inputs", pts)
    for g in ("theta", "tau"):
        if not abs(mine[g] - ref[g]) <= max(N_SE * se[g], 1e-3 * ref[g]):
            hint = "copy what the model sees (model.hold(x)) at step k, tau as -tau, against the master y at k + 1"
            if abs(mine[g] - fresh[g]) <= 1e-3 * fresh[g]:
                hint = "that is the error of copying the unheld slave; copy what the model sees, model.hold(x)"
            elif abs(mine[g] - 1e3 * ref[g]) <= 1e-3 * 1e3 * ref[g]:
                hint = "give it in rad and N m, not mrad and mN m"
            measured = Verdict(False, f"not quite: your copy error of {g} is {mine[g]:.4g}. Hint: {hint}", pts)
            break
    unit = {"theta": ("mrad", 1e3), "tau": ("mN m", 1e3)}
    lines = "; ".join(f"{g}: held {ref[g] * k:.1f} {u} vs fresh {fresh[g] * k:.1f} {u}" for g, (u, k) in unit.items())
    n_samples = _arrays()[0].shape[1]
    hint = (
        f"a trial has {n_samples} samples (15 s); a hold of p steps takes a new sample at steps 0, p, 2p, ... "
        f"(the last boundary below {n_samples}); the first one is where the input starts, not a change"
    )
    right = all(pred[g] == counts[g] for g in GROUPS)
    return predicted_and_measured(measured, right, f"input changes per trial {counts}", hint, f"copy error {lines}")


# -- exercise 2: MD at another long period ---------------------------------------------------------


def _ideal_low_per_trial(long_period_s: float, mode: str) -> np.ndarray:
    """Per trial: RMS error on theta (the three joints) of a perfect RNN_LOW combined by ``mode``."""
    md = MDModel(MDConfig(long_period_s=long_period_s, combine=mode))
    combined, truth = md.ideal_low(_arrays()[1], mode)
    return np.sqrt(np.mean((combined - truth)[..., GROUPS["theta"]] ** 2, axis=(1, 2)))


@functools.lru_cache(maxsize=8)
def low_theta_rms(long_period_s: float, mode: str) -> tuple[float, float]:
    """(RMS error on the master's theta of a perfect RNN_LOW at ``long_period_s`` combined by ``mode``,
    over all trials, time and joints; its standard error over trials) [rad]."""
    md = MDModel(MDConfig(long_period_s=long_period_s, combine=mode))
    combined, truth = md.ideal_low(_arrays()[1], mode)
    per_trial = _ideal_low_per_trial(long_period_s, mode)
    rms = float(np.sqrt(np.mean((combined - truth)[..., GROUPS["theta"]] ** 2)))
    return rms, float(standard_error(per_trial))


def _growth(st_d_s: float) -> str:
    """Which error grows by the larger factor from 400 ms to ``st_d_s``: 'hold', 'interp' or 'same'."""
    ratio = {m: _ideal_low_per_trial(st_d_s, m) / _ideal_low_per_trial(LONG_PERIOD_S, m) for m in ("hold", "interp")}
    diff = ratio["interp"] - ratio["hold"]
    if abs(diff.mean()) <= N_SE * standard_error(diff):
        return "same"
    return "interp" if diff.mean() > 0 else "hold"


@records("grows_more")
def check_md_period(model, g_low, n_low, theta_rms, grows_more, st_d_s: float = ST_D_S) -> Verdict:
    """Exercise 2: ``model`` an ``MDModel`` with st_d = ``st_d_s``; ``g_low`` its cut-off (eq. 10)
    [rad/s]; ``n_low`` RNN_LOW's inputs in one 15 s trial; ``theta_rms`` {"hold", "interp": RMS
    error on theta of a perfect RNN_LOW at st_d} [rad]; ``grows_more``: which of the two grows by
    the larger factor from 400 ms (one of ``MD_CHOICES``)."""
    pts = POINTS["md_period"]
    if (bad := prediction_verdict(grows_more, MD_CHOICES, "which error grows more from 400 ms", pts)) is not None:
        return bad
    if model is None or g_low is None or n_low is None or theta_rms is None:
        return not_done(f"build MD with st_d = {st_d_s * 1e3:g} ms and give g_low, n_low and theta_rms", pts)
    if not isinstance(model, MDModel):
        return Verdict(False, f"not quite: build an MDModel, not a {type(model).__name__}", pts)
    if abs(model.config.long_period_s - st_d_s) > 1e-9 or model.config.cutoff_rad_s is not None:
        return Verdict(
            False,
            f"not quite: your MD has st_d = {model.config.long_period_s * 1e3:g} ms and cut-off "
            f"{model.config.g_low_rad_s:.4g} rad/s; set long_period_s = {st_d_s:g} s and leave the cut-off to eq. 10",
            pts,
        )
    measured = _md_measured(model, g_low, n_low, theta_rms, st_d_s, pts)
    outcome = _growth(st_d_s)
    right_g, right_n = g_low_rad_s(st_d_s), len(range(0, _arrays()[0].shape[1], model.config.ratio))
    table = {m: (low_theta_rms(LONG_PERIOD_S, m)[0], low_theta_rms(st_d_s, m)[0]) for m in ("hold", "interp")}
    lines = "; ".join(f"{m}: {1e3 * a:.1f} -> {1e3 * b:.1f} mrad (x {b / a:.2f})" for m, (a, b) in table.items())
    lines = (
        f"g_LOW = {right_g:.2f} rad/s, {right_n} RNN_LOW inputs per trial; from 400 ms to {st_d_s * 1e3:g} ms, {lines}"
    )
    said = {"same": "both errors grow by the same factor", "hold": "the hold's error grows by the larger factor"}
    said["interp"] = "the interpolation's error grows by the larger factor"
    hint = "a hold's error grows with the slope times the period; a straight line between two samples misses by the "
    hint += "curvature times the period squared"
    return predicted_and_measured(measured, grows_more == outcome, said[outcome], hint, lines)


def _md_measured(model, g_low, n_low, theta_rms, st_d_s: float, pts: float) -> Verdict:
    """Exercise 2's measurement alone: g_LOW, RNN_LOW's inputs per trial and both errors of ``model``."""
    right_g = g_low_rad_s(st_d_s)
    twice = (
        "that is 2 pi / st_d, the long stream's sampling frequency (and the cut-off for half the period); "
        "the split cuts at the Nyquist frequency, half of it"
    )
    if (bad := g_low_verdict(g_low, right_g, pts, twice)) is not None:
        return bad
    n_samples = _arrays()[0].shape[1]
    right_n = len(range(0, n_samples, model.config.ratio))
    if n_low != right_n:
        hint = (
            f"RNN_LOW takes the low band at steps 0, {model.config.ratio}, {2 * model.config.ratio}, ... of the "
            f"{n_samples} samples; md.low_stream(low).shape[1] counts them"
        )
        return Verdict(False, f"not quite: n_low = {n_low!r}. Hint: {hint}", pts)
    mine = _as_dict(theta_rms, ("hold", "interp"))
    if mine is None:
        return Verdict(False, "not quite: theta_rms must give a number for 'hold' and for 'interp'", pts)
    for mode in ("hold", "interp"):
        ref, se = low_theta_rms(st_d_s, mode)
        if not abs(mine[mode] - ref) <= max(N_SE * se, 1e-3 * ref):
            hint = f"md.ideal_low(y, {mode!r}) at st_d = {st_d_s * 1e3:g} ms; RMS over trials, time and theta's columns"
            if abs(mine[mode] - low_theta_rms(LONG_PERIOD_S, mode)[0]) <= 1e-3 * ref:
                hint = "that is the error at 400 ms; use your own MD"
            elif abs(mine[mode] - 1e3 * ref) <= 1e-3 * 1e3 * ref:
                hint = "give it in rad, not mrad"
            return Verdict(False, f"not quite: your {mode} error is {mine[mode]:.4g} rad. Hint: {hint}", pts)
    return Verdict(True, f"your MD at st_d = {st_d_s * 1e3:g} ms: its cut-off, its inputs and both errors", pts)


# -- exercise 3: one training step, built by the student -----------------------------------------


@functools.lru_cache(maxsize=1)
def _step_setup() -> tuple[MultiRateLSTM, dict]:
    """A fresh PLT (seed 0) with its normaliser fitted on the training trials, and its streams."""
    x, y = _arrays()
    train_idx, _ = split_trials(demos().heights_mm, STEP_CFG.val_per_height, STEP_CFG.seed)
    model = build_model("plt", seed=0)
    model.normaliser = model.fit_normaliser(x[train_idx], y[train_idx])
    return model, model.prepare(x[train_idx], y[train_idx])


def _windows(gen: torch.Generator, streams: dict, cfg: TrainConfig = STEP_CFG):
    return sample_windows(gen, streams["x"].shape[0], streams["x"].shape[1], cfg.batch_windows, cfg.window_len)


def _copy(streams: dict) -> dict:
    """The streams for a student's step: copies, so that a step that writes into them spoils nothing."""
    return {k: v.clone() for k, v in streams.items()}


def _max_diff(a, b) -> float:
    with torch.no_grad():
        return max(float((p - q).abs().max()) for p, q in zip(a.parameters(), b.parameters(), strict=True))


def check_train_step(my_train_step, n_steps: int = N_CHECK_STEPS) -> Verdict:
    """Exercise 3: ``my_train_step(model, optimiser, streams, trial, start, window_len) -> loss`` against
    the library's ``Trainer.step`` (no input noise, one chunk) on copies of one PLT, the same
    windows, ``n_steps`` updates: the losses (before each update) and the weights after them."""
    pts = POINTS["train_step"]
    if my_train_step is None:
        return not_done("write my_train_step", pts)
    base, streams = _step_setup()
    lib, mine = copy.deepcopy(base), copy.deepcopy(base)
    optimiser = torch.optim.Adam(mine.parameters(), lr=STEP_CFG.lr)
    gen = torch.Generator().manual_seed(STEP_SEED)
    returns = "write its body and return the loss"
    with training_threads():
        trainer = Trainer(lib, streams, STEP_CFG)
        try:
            for i in range(n_steps):
                trial, start = _windows(gen, streams)
                ref_loss = trainer.step(trial, start)
                args = (mine, optimiser, _copy(streams), trial.clone(), start.clone(), STEP_CFG.window_len)
                loss, bad = student_call(my_train_step, args, "my_train_step", returns, pts)
                if bad is not None:
                    return bad
                try:
                    loss = float(loss)
                except (TypeError, ValueError, RuntimeError):
                    return Verdict(
                        False, f"not quite: my_train_step must return the loss as a number, got {loss!r}", pts
                    )
                diff = _max_diff(mine, lib)
                if not abs(loss - ref_loss) <= 1e-5 * ref_loss:
                    hint = "the mean squared error of model(xb) against yb, over the windows' every step and output"
                    if abs(loss - ref_loss * STEP_CFG.batch_windows * STEP_CFG.window_len * 9) <= 1e-3 * loss:
                        hint = "that is the sum of squared errors; the library's loss is their mean"
                    elif i > 0 and diff > WEIGHT_TOL:
                        hint = "your first update differs from the library's; see which part of the step changes them"
                    return Verdict(
                        False,
                        f"not quite: at update {i + 1} your loss {loss:.6g}, the library's {ref_loss:.6g}. Hint: "
                        + hint,
                        pts,
                    )
                if diff > WEIGHT_TOL:
                    if _max_diff(mine, base) == 0:
                        hint = "the weights did not move: call optimiser.step() after loss.backward()"
                    elif i > 0:
                        hint = (
                            "the first update matched, a later one not: gradients add up in .grad, so call "
                            "optimiser.zero_grad() before loss.backward(); and step the optimiser given (Adam "
                            "keeps its moments from one update to the next)"
                        )
                    else:
                        hint = "compute the loss from model(xb), call loss.backward() once, then optimiser.step()"
                    return Verdict(
                        False, f"not quite: after update {i + 1} a weight differs by {diff:.2e}. Hint: {hint}", pts
                    )
        finally:
            trainer.close()
    return Verdict(
        True,
        f"correct: {n_steps} updates, losses equal to the library's and every weight within {WEIGHT_TOL:g} "
        f"(largest difference {diff:.1e})",
        pts,
    )


def step_loss_curves(my_train_step, epochs: int = 30, dataset=None) -> tuple[np.ndarray, np.ndarray]:
    """(student's, library's) training losses (epochs,): ``my_train_step`` run ``epochs`` times on a
    copy of the fresh PLT, on the windows ``fit(..., STEP_CFG)`` draws, beside ``fit`` itself."""
    dataset = demos() if dataset is None else dataset
    base, streams = _step_setup()
    mine = copy.deepcopy(base)
    optimiser = torch.optim.Adam(mine.parameters(), lr=STEP_CFG.lr)
    cfg = TrainConfig(epochs=epochs, input_noise=0.0, chunks=1)
    gen = torch.Generator().manual_seed(cfg.seed)
    losses = np.full(epochs, np.nan)
    with training_threads():
        for e in range(epochs):
            trial, start = _windows(gen, streams, cfg)
            out = my_train_step(mine, optimiser, _copy(streams), trial, start, cfg.window_len)
            if out is None:
                break
            losses[e] = float(out)
    history = fit(copy.deepcopy(base), dataset, cfg, progress=False)
    return losses, history.train_loss


# -- exercise 4: the clock, the tenth input --------------------------------------------------------


def _clock_inputs(case: int) -> np.ndarray:
    """(N, T, 9) inputs for the clock check: a slice of the shipped trials, in float32 for one case."""
    x, _ = _arrays()
    n, t = CLOCK_CASES[case][2:]
    out = x[:n, :t]
    return out.astype(np.float32) if case == 2 else out


def check_clock(my_with_clock) -> Verdict:
    """Exercise 4: ``my_with_clock(x, step_s, letter_s, k0) -> x with one more column``, the time since
    the letter began in letters, against ``models.net.with_clock`` at ``CLOCK_CASES``."""
    pts = POINTS["clock"]
    name, yourself = "my_with_clock", "build the column yourself"
    if (bad := own_code_verdict(my_with_clock, name, (with_clock,), yourself, pts)) is not None:
        return bad
    returns = "write its body and return the inputs with the clock"
    for i, (step_s, k0, _, _) in enumerate(CLOCK_CASES):
        x = _clock_inputs(i)
        mine, bad = student_call(my_with_clock, (x.copy(), step_s, LETTER_S, k0), name, returns, pts)
        if bad is not None:
            return bad
        ref = with_clock(x, step_s, LETTER_S, k0)
        mine = np.asarray(mine)
        if mine.shape != ref.shape:
            return Verdict(
                False, f"not quite: for x of shape {x.shape} return shape {ref.shape}, got {mine.shape}", pts
            )
        if mine.dtype != x.dtype:
            return Verdict(False, f"not quite: keep the inputs' dtype ({x.dtype}), got {mine.dtype}", pts)
        if not np.array_equal(mine[..., :-1], x):
            return Verdict(False, "not quite: the nine inputs must come back unchanged, the clock after them", pts)
        clock, want = mine[..., -1].astype(float), ref[..., -1].astype(float)
        if np.abs(clock - want).max() > 1e-6:
            hint = _clock_hint(clock, want, step_s, k0)
            where = f"with step_s = {step_s * 1e3:g} ms and k0 = {k0}"
            return Verdict(False, f"not quite: {where} your clock is not the library's. Hint: {hint}", pts)
    return Verdict(True, f"correct: your clock matches the library's in {len(CLOCK_CASES)} cases", pts)


def _clock_hint(clock: np.ndarray, want: np.ndarray, step_s: float, k0: int) -> str:
    """Name the usual mistake: seconds not letters, the offset k0 left out, one row out, trials apart."""
    one = step_s / LETTER_S  # one step, in letters

    def near(a, b) -> bool:
        return bool(np.allclose(a, b, atol=1e-6))

    if near(clock, want * LETTER_S):
        return "the clock counts letters, not seconds: divide the time by letter_s"
    if k0 and near(clock, want - k0 * one):
        return "row k is (k0 + k) steps into the letter: a window that starts later starts its clock later"
    if near(clock, want + one) or near(clock, want - one):
        return "row 0 is the window's first step, at k0 * step_s: not one step later or earlier"
    if not near(clock, clock[:1]):
        return "every trial of the batch has the same clock: the time since its letter began"
    return "row k of every trial is (k0 + k) * step_s / letter_s"


# -- the answers, as a student could find them printed ---------------------------------------------
