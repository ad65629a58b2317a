"""Checks of notebook 04's exercises (where the energy lies in frequency; MD's band split).

Every expected answer is computed here at check time from the shipped demonstrations
(``lettersim.data_path("demos", "demos_20ms")``), and ties within the spread over the 45 trials
(two standard errors of the per-trial shares) are accepted. A missing answer gives
``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import signal

from lettersim.control.filters import LowPass, lowpass_coeffs
from lettersim.course.predictions import records
from lettersim.course.shipped import demos, stack
from lettersim.course.verdict import (
    Verdict,
    finite_array,
    float_arrays,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    prediction_verdict,
    standard_error,
    student_call,
    student_number,
)
from lettersim.data.preprocess import band_split, g_low_rad_s
from lettersim.params import LONG_PERIOD_S, MODEL_PERIOD_S
from lettersim.spectrum import psd

__all__ = [
    "band_split_beside",
    "BAND_CASES",
    "CHOICES",
    "ENERGY",
    "POINTS",
    "ST_D_S",
    "check_band_split",
    "check_glow_share",
    "check_hold_period",
    "g_low_verdict",
    "kept_share",
    "per_trial_share",
    "reference_band_split",
    "shares_measured",
    "spectra_beside",
]

POINTS = {"glow_share": 2.0, "hold_period": 2.0, "band_split": 3.0}  # per exercise, as in the notebook's metadata
# glow_share: 1 point for the prediction, 1 for the measurement (g_LOW and the shares)
CHOICES = ("theta", "tau", "same")
ST_D_S = 0.6  # exercise 1: the long period st_d [s] (notebook 04 uses 400 ms elsewhere)
HOLD_CHANNEL, HOLD_JOINT = "tau_res_s", 1  # exercise 2: the slave's torque, joint 2
ENERGY = 0.99  # exercise 2: the share of energy to keep below the Nyquist frequency
STEP_S = MODEL_PERIOD_S  # exercise 2: candidate periods are multiples of the data's 20 ms
N_SE = 2.0  # a tie: within this many standard errors over trials
FLOOR = 1e-3  # a share within 0.1 percentage point of the library's is right whatever the spread


@functools.lru_cache(maxsize=8)
def _spectra(name: str):
    """(Welch over all trials, as the notebook computes it; each trial's own), for ``name``."""
    x, period = stack(name), demos().period_s
    return psd(x, period), [psd(xi, period) for xi in x]


def per_trial_share(name: str, cutoff_rad_s: float) -> np.ndarray:
    return np.array([s.energy_below(cutoff_rad_s) for s in _spectra(name)[1]])


def kept_share(name: str, cutoff_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(share of ``name``'s energy below ``cutoff_rad_s`` per joint, Welch over all trials as in the
    notebook; its standard error over trials, from each trial's own share), both (3,)."""
    per_trial = per_trial_share(name, cutoff_rad_s)
    return _spectra(name)[0].energy_below(cutoff_rad_s), standard_error(per_trial)


# -- exercise 1: MD's cut-off for another long period ------------------------------------------


def _which_keeps_more(cutoff_rad_s: float) -> list[str]:
    """Per joint: "theta", "tau" or "same" (the per-trial difference within two standard errors)."""
    th, tq = per_trial_share("theta_s", cutoff_rad_s), per_trial_share("tau_res_s", cutoff_rad_s)
    diff = th - tq
    mean, se = diff.mean(axis=0), standard_error(diff)
    return ["same" if abs(m) <= N_SE * s else ("theta" if m > 0 else "tau") for m, s in zip(mean, se, strict=True)]


@records("prediction")
def check_glow_share(prediction, g_low, tau_share_below, st_d_s: float = ST_D_S) -> Verdict:
    """Exercise 1: g_LOW for ``st_d_s`` (eq. 10), the share of the slave torque's energy below it
    per joint (Welch over the 45 shipped trials, as ``spectrum.energy_below``), and the prediction
    whether theta or tau keeps more energy below it (one of ``CHOICES``)."""
    pts = POINTS["glow_share"]
    if (bad := prediction_verdict(prediction, CHOICES, "which keeps more energy below g_LOW", pts)) is not None:
        return bad
    if g_low is None or tau_share_below is None:
        return not_done(f"compute g_low for st_d = {st_d_s * 1e3:g} ms and tau_share_below (one share per joint)", pts)
    right_g = g_low_rad_s(st_d_s)
    outcome = _which_keeps_more(right_g)
    decided = [o for o in outcome if o != "same"]
    predicted_right = all(o in (prediction, "same") for o in outcome) and (prediction != "same" or not decided)
    measured = _glow_measured(g_low, tau_share_below, right_g, pts)
    theta, (ref, se) = kept_share("theta_s", right_g)[0], kept_share("tau_res_s", right_g)
    detail = (
        f"below it theta keeps {np.round(theta * 100, 1).tolist()} %, tau {np.round(ref * 100, 1).tolist()} % "
        f"per joint (+- {np.round(se * 100, 2).tolist()} over trials)"
    )
    hint = "the paper's Fig. 5: which signal's spectrum sits at the low frequencies, and which spreads wider?"
    return predicted_and_measured(measured, predicted_right, f"more per joint: {outcome}", hint, detail)


_SAID = {"theta_s": "the angle", "dtheta_s": "the velocity", "tau_res_s": "the torque"}


def _glow_measured(g_low, tau_share_below, right_g: float, pts: float) -> Verdict:
    """The verdict on exercise 1's measurement alone: g_LOW by eq. 10, then the torque's shares below it."""
    return shares_measured(g_low, {"tau_res_s": tau_share_below}, right_g, pts, (LONG_PERIOD_S,))


def g_low_verdict(g_low, right_g: float, pts: float, twice: str, shown_periods_s=()) -> Verdict | None:
    """The verdict on a ``g_low`` [rad/s] that is not eq. 10's ``right_g``: not a number, or another
    cut-off with a hint at the usual slip (twice it, ``twice`` being that hint; in Hz; the cut-off of
    one of ``shown_periods_s``, long periods the course showed before). None when it is right."""
    g, bad = student_number(g_low, "g_low", "a number in rad/s", pts)
    if bad is not None:
        return bad
    if abs(g - right_g) <= 1e-6 * right_g:
        return None
    hint = "eq. 10 gives the cut-off in rad/s from the long period in seconds"
    shown = [t for t in shown_periods_s if abs(g - g_low_rad_s(t)) <= 1e-6 * g]
    if abs(g - 2 * right_g) <= 1e-6 * right_g:
        hint = twice
    elif abs(g - right_g / (2 * math.pi)) <= 1e-6 * right_g:
        hint = "that is in Hz; the library's cut-offs are in rad/s"
    elif shown:
        hint = f"that is the cut-off for {shown[0] * 1e3:g} ms, shown before; this exercise's st_d is another one"
    return Verdict(False, f"not quite: g_low = {g:.4g} rad/s. Hint: {hint}", pts)


def shares_measured(g_low, shares: dict, right_g: float, pts: float, shown_periods_s=(LONG_PERIOD_S,)) -> Verdict:
    """The verdict on a g_LOW measurement alone: ``g_low`` [rad/s] is eq. 10's ``right_g``, then
    each channel's ``shares[name]`` (3,) below it ties with the library's within the spread.
    ``shown_periods_s``: long periods the course showed before (their cut-off gets its own hint)."""
    twice = "2 pi / st_d is the sampling frequency; the band split cuts at the Nyquist frequency, half of it"
    if (bad := g_low_verdict(g_low, right_g, pts, twice, shown_periods_s)) is not None:
        return bad
    for name, value in shares.items():
        share = finite_array(value)
        if share is None:
            return Verdict(False, f"not quite: {name}'s shares must be three finite shares, one per joint", pts)
        ref, se = kept_share(name, right_g)
        tol = np.maximum(N_SE * se, FLOOR)
        if (np.abs(share - ref) <= tol).all():
            continue
        hint = f"spectrum.energy_below(shipped.stack({name!r}), shipped.period_s, g_low) gives one share per joint"
        other = [o for o in _SAID if o != name and (np.abs(share - kept_share(o, right_g)[0]) <= tol).all()]
        if (share > 1.5).any():
            hint = "give shares in [0, 1], not percent"
        elif (np.abs(1 - share - ref) <= tol).all():
            hint = "that is the share above g_low; the question is the share below it"
        elif other:
            hint = f"that is {_SAID[other[0]]}'s share, another channel's; the question is {_SAID[name]}'s ({name})"
        return Verdict(
            False, f"not quite: your {name} shares {np.round(share, 4).tolist()} per joint. Hint: {hint}", pts
        )
    return Verdict(True, f"g_LOW = {right_g:.2f} rad/s and your shares below it are right", pts)


_UNITS = {"theta_s": "rad", "dtheta_s": "rad/s", "tau_res_s": "N m"}


def spectra_beside(names, g_low, joint: int = 1, notebooks_rad_s: float | None = None) -> list[dict]:
    """A g_LOW exercise's figure, one ``plotting.spectra_beside``'s arguments per channel of
    ``names``: the channel's spectrum (Welch over the shipped trials, joint ``joint``) with the band
    below the student's ``g_low`` (None while there is none) shaded beside the band below the
    notebook's (default: eq. 10 for 400 ms)."""
    if joint not in (0, 1, 2):
        raise ValueError(f"joint = {joint!r} is out of range; allowed: 0, 1, 2 (0-based: 1 is joint 2)")
    ref = g_low_rad_s(LONG_PERIOD_S) if notebooks_rad_s is None else float(notebooks_rad_s)
    try:
        g = float(g_low)
    except (TypeError, ValueError):  # not computed yet, or not a number: the check cell says so
        g = None
    g = g if g is not None and math.isfinite(g) and g > 0 else None
    out = []
    for name in names:
        spec = _spectra(name)[0]
        out.append(
            {
                "omega_rad_s": spec.omega_rad_s,
                "yours": spec.power[joint],
                "notebooks": spec.power[joint],
                "yours_cutoff_rad_s": g,
                "notebooks_cutoff_rad_s": ref,
                "labels": ("your g_LOW", f"g_LOW at {LONG_PERIOD_S * 1e3:g} ms"),
                "ylabel": f"PSD [{_UNITS.get(name, '')}$^2$/(rad/s)]",
                "title": f"{name}, joint {joint + 1}",
            }
        )
    return out


# -- exercise 2: how long may the torque be held? ----------------------------------------------


def _periods(max_period_s: float = 1.0) -> np.ndarray:
    return np.round(np.arange(1, int(round(max_period_s / STEP_S)) + 1) * STEP_S, 6)


def _accepted_periods(name: str = HOLD_CHANNEL, joint: int = HOLD_JOINT, energy: float = ENERGY) -> tuple[list, dict]:
    """(periods [s] whose answer passes, {period: (kept share, its standard error)}): a period
    passes if its kept share ties with ``energy`` or more (within ``N_SE`` standard errors) and
    the next multiple of 20 ms does not clearly keep ``energy``."""
    table = {}
    for t in _periods():
        kept, se = kept_share(name, math.pi / t)
        table[float(t)] = (float(kept[joint]), float(se[joint]))
    ok = []
    for t, (kept, se) in table.items():
        nxt = table.get(round(t + STEP_S, 6))
        clearly_longer = nxt is not None and nxt[0] - N_SE * nxt[1] >= energy
        if kept + N_SE * se >= energy and not clearly_longer:
            ok.append(t)
    return ok, table


def check_hold_period(longest_period_s, lost: dict | None) -> Verdict:
    """Exercise 2: ``lost`` = {period [s]: share of joint 2's slave torque energy above the Nyquist
    frequency pi / period}, as the student measured it (each checked), or empty when they set the
    period with ``widgets.hold_period_slider``; ``longest_period_s``: the longest multiple of 20 ms
    that keeps >= 99 % below pi / period (ties within the spread over trials accepted)."""
    pts = POINTS["hold_period"]
    if not lost and longest_period_s is None:
        return not_done(
            "measure the share lost for each period you try (lost = {period_s: share}), or set T with the slider, "
            "then give longest_period_s",
            pts,
        )
    try:
        mine = {round(float(t), 6): float(v) for t, v in dict(lost or {}).items()}
    except (TypeError, ValueError):
        return Verdict(False, "not quite: lost must map periods [s] to shares in [0, 1]", pts)
    name, j = HOLD_CHANNEL, HOLD_JOINT
    for t, v in sorted(mine.items()):
        if not t > 0:
            return Verdict(False, f"not quite: the period {t:g} s must be positive", pts)
        kept, se = kept_share(name, math.pi / t)
        if not abs(v - (1 - kept[j])) <= max(N_SE * se[j], FLOOR):
            hint = "lost = 1 - spectrum.energy_below(tau, shipped.period_s, np.pi / period_s)[1] (joint 2)"
            if v > 1.5:
                hint = "give shares in [0, 1], not percent"
            elif abs(v - kept[j]) <= max(N_SE * se[j], FLOOR):
                hint = "that is the share kept below the Nyquist frequency; the question is the share lost above it"
            elif other := [
                k for k in range(len(kept)) if k != j and abs(v - (1 - kept[k])) <= max(N_SE * se[k], FLOOR)
            ]:
                hint = f"that is joint {other[0] + 1}'s share ([{other[0]}]); joint 2 is column [{j}] (0-based)"
            elif abs(v - (1 - kept_share(name, 2 * math.pi / t)[0][j])) <= FLOOR:
                hint = "2 pi / T is the sampling frequency; what survives a period T lies below pi / T"
            return Verdict(False, f"not quite: at {t * 1e3:g} ms you have {v:.4f} lost. Hint: {hint}", pts)
    if longest_period_s is None:
        return not_done("give the longest period that keeps 99 % (longest_period_s)", pts)
    answer, bad = student_number(longest_period_s, "longest_period_s", "a period in s", pts)
    if bad is not None:
        return bad
    answer = round(answer, 6)
    ok, table = _accepted_periods()
    near = [t for t in table if abs(t - answer) <= 2 * STEP_S + 1e-9]
    show = "; ".join(f"{t * 1e3:g} ms: {table[t][0]:.2%} kept (+- {table[t][1]:.2%})" for t in sorted(near))
    if abs(answer / STEP_S - round(answer / STEP_S)) > 1e-6:
        return Verdict(False, f"not quite: {answer * 1e3:g} ms is not a multiple of 20 ms (the data's period)", pts)
    if mine and answer not in mine:
        return Verdict(False, f"not quite: you did not measure {answer * 1e3:g} ms: add it to your periods", pts)
    if answer in ok:
        return Verdict(True, f"correct: {answer * 1e3:g} ms. {show}", pts)
    kept, se = table.get(answer, (0.0, 0.0))
    if kept + N_SE * se < ENERGY:
        hint = "at that period more than 1 % of the energy lies above pi / T: try shorter periods"
    else:
        hint = "a longer period still keeps 99 %: try longer ones"
    return Verdict(False, f"not quite: {answer * 1e3:g} ms. Hint: {hint}", pts)


# -- exercise 3: build MD's band split -----------------------------------------------------------


def _band_inputs(period_s: float, duration_s: float = 4.0, seed: int = 0) -> np.ndarray:
    """A test signal (T, 2): a slow sway, a faster ripple, noise and a step, offset from zero."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / period_s))) * period_s
    slow = 0.3 * np.sin(2 * np.pi * 0.4 * t)[:, None] + np.array([0.5, -0.2])
    fast = 0.05 * np.sin(2 * np.pi * 6.0 * t)[:, None] * np.array([1.0, 2.0])
    step = np.where(t >= duration_s / 2, 0.1, 0.0)[:, None]
    return slow + fast + step + 0.01 * rng.standard_normal((len(t), 2))


BAND_CASES = (
    (5.0, MODEL_PERIOD_S),
    (20.0, MODEL_PERIOD_S),
    (40.0, 0.001),
)  # (cut-off [rad/s], period [s]) the split is checked at


def reference_band_split(cutoff_rad_s: float, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The library's causal split of ``_band_inputs``: what a student's split must give."""
    return band_split(_band_inputs(period_s), period_s, cutoff_rad_s, zero_phase=False)


def band_split_beside(my_band_split, cutoff_rad_s: float = 5.0, period_s: float = MODEL_PERIOD_S):
    """Channel 1 of the check's signal, for the notebook's figure: (t_s (T,), the signal, the
    library's low band, the student's low band or None while it is not written or fails)."""
    x = _band_inputs(period_s)
    ref_low, _ = reference_band_split(cutoff_rad_s, period_s)
    try:
        result = my_band_split(x.copy(), period_s, cutoff_rad_s) if my_band_split is not None else None
        mine = None if result is None else np.asarray(result[0], dtype=float)[:, 0]
    except Exception:  # the check cell reports the student's error; the figure shows the library's alone
        mine = None
    return np.arange(len(x)) * period_s, x[:, 0], ref_low[:, 0], mine


def check_band_split(my_band_split) -> Verdict:
    """Exercise 3: the student's ``my_band_split(x, period_s, cutoff_rad_s) -> (low, high)`` on
    (T, C) inputs against ``lettersim.data.band_split(..., zero_phase=False)``."""
    pts = POINTS["band_split"]
    name, references = "my_band_split", (band_split, reference_band_split, LowPass)
    if (bad := own_code_verdict(my_band_split, name, references, "write the filter yourself", pts)) is not None:
        return bad
    returns = "write its body and return (low, high)"
    for g, period in BAND_CASES:
        x = _band_inputs(period)
        result, bad = student_call(my_band_split, (x.copy(), period, g), name, returns, pts)
        if bad is not None:
            return bad
        if (bands := float_arrays(result, 2)) is None:
            return Verdict(False, "not quite: my_band_split must return two arrays (low, high)", pts)
        low, high = bands
        if low.shape != x.shape or high.shape != x.shape:
            return Verdict(False, f"not quite: low and high must have the input's shape {x.shape}", pts)
        ref_low, ref_high = reference_band_split(g, period)
        tol = 1e-9 + 1e-7 * np.abs(x).max()
        if not (np.abs(low - ref_low).max() <= tol and np.abs(high - ref_high).max() <= tol):
            k = int(np.argmax(np.abs(low - ref_low).max(axis=1) > tol))
            return Verdict(
                False,
                f"not quite: at {g:g} rad/s, T = {period * 1e3:g} ms your low band first differs at sample {k} "
                f"({np.round(low[k], 5).tolist()} vs {np.round(ref_low[k], 5).tolist()}). Hint: "
                + _band_hint(x, low, high, ref_low, g, period),
                pts,
            )
    return Verdict(True, "correct: your split matches MD's causal LPF_LOW, and low + high gives the signal back", pts)


def _band_hint(x, low, high, ref_low, g: float, period: float) -> str:
    """Name the usual mistake: high band not x - low, filter started at zero, backward Euler, zero phase."""
    tol = 1e-9 + 1e-7 * np.abs(x).max()
    if np.abs(low - ref_low).max() <= tol:
        return "the low band is right; the high band is the rest, x - low, so that the two sum back to x"
    if np.abs(high - ref_low).max() <= tol:
        return "low and high are swapped"
    b, a = lowpass_coeffs(g, period)
    if np.abs(low - signal.lfilter(b, a, x, axis=0)).max() <= tol:
        return "the filter starts at rest at zero; start it at rest at the first sample (u[-1] = y[-1] = x[0])"
    if np.abs(low - signal.filtfilt(b, a, x, axis=0, padtype="odd")).max() <= tol:
        return "that is the zero-phase split (filtfilt): it looks ahead, so it cannot run online in the loop"
    c = g * period
    y, euler = x[0].copy(), []
    for u in x:
        y = (y + c * u) / (1 + c)
        euler.append(y)
    if np.abs(low - np.array(euler)).max() <= tol:
        return "that is backward Euler; substitute s <- (2/T)(1 - z^-1)/(1 + z^-1) (Tustin) into g/(s + g)"
    return "y[k] = b0 (x[k] + x[k-1]) - a1 y[k-1] from Tustin's map, with x[-1] = y[-1] = x[0]"
