"""Checks of notebook 00's exercises (the Touch pair: encoders, velocity, workspace).

Every expected answer is computed here at check time: the pseudo-derivative by
``lettersim.control.PseudoDerivative`` on the same inputs, the velocity noise from the student's
own encoder log, the reach limit by ``lettersim.sim.workspace``. A missing answer gives
``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy import signal

from lettersim.control.filters import PseudoDerivative, lowpass_coeffs
from lettersim.course.predictions import records
from lettersim.course.verdict import (
    Verdict,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    prediction_verdict,
    student_call,
    student_number,
)
from lettersim.params import CONTROL_PERIOD_S, EncoderConfig, Gains
from lettersim.sim import TouchPairWorld, workspace

__all__ = [
    "FACTORS",
    "JOINTS",
    "NOISE_CUTOFF_RAD_S",
    "PD_CASES",
    "POINTS",
    "check_pseudo_derivative",
    "check_sheet_reach",
    "check_velocity_noise",
    "encoder_still",
    "free_swing",
    "reach_table",
    "reference_pseudo_derivative",
    "velocity_noise_beside",
    "velocity_rms",
]

POINTS = {"pseudo_derivative": 3.0, "velocity_noise": 2.0, "sheet_reach": 2.0}  # as in the notebook's metadata
# velocity_noise and sheet_reach: 1 point for the prediction, 1 for the measurement
PD_CASES = ((40.0, 0.001), (150.0, 0.001), (40.0, 0.004), (150.0, 0.004))  # (cut-off [rad/s], period [s])
NOISE_CUTOFF_RAD_S = 120.0  # exercise 2: the cut-off the notebook does not show (it shows Table I's 40)
FACTORS = (1.0, 1.7, 3.0, 9.0)  # exercise 2: how much the noise may grow, 40 -> 120 rad/s
STILL_SEED, STILL_N = 1, 2000  # exercise 2, the notebook's log: encoder seed, readings (2 s at 1 kHz)
JOINTS = ("theta1", "theta2", "theta3", "reach")  # exercise 3: which runs out first ("reach": arm too short)
REACH_HEIGHTS_MM = np.arange(100.0, 201.0, 1.0)  # exercise 3: the whole millimetres scanned
SLIP_TOL = 0.05  # exercise 2: an RMS within 5 % of a usual slip's is taken for that slip
RMS_TOL = 0.01  # exercise 2: an RMS within 1 % of the library's on the same log is right (std ~ RMS at rest)


def _as_matrix(value, cols: int = 3) -> np.ndarray | None:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return a if a.ndim == 2 and a.shape[1] == cols and len(a) >= 2 and np.isfinite(a).all() else None


# -- exercise 1: build the pseudo-derivative ---------------------------------------------------


def reference_pseudo_derivative(theta: np.ndarray, period_s: float, cutoff_rad_s: float) -> np.ndarray:
    """The library's velocity estimate of ``theta`` (T, C): ``PseudoDerivative`` started at rest at
    the first sample (input theta[0], output 0), stepped once per row."""
    theta = np.asarray(theta, dtype=float)
    pd = PseudoDerivative(cutoff_rad_s, period_s, theta.shape[1:])
    pd.reset(theta[0], np.zeros(theta.shape[1:]))
    return np.array([pd.step(row) for row in theta])


def _pd_inputs(period_s: float, duration_s: float = 1.0, seed: int = 0) -> np.ndarray:
    """Encoder-like angles (T, 3): a swing, a step and noise, quantised like the Touch's encoders."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / period_s)))[:, None] * period_s
    theta = np.array([0.1, 0.76, 0.38]) + 0.2 * np.sin(2 * np.pi * np.array([1.5, 0.8, 2.5]) * t)
    theta = theta + np.where(t >= duration_s / 2, 0.01, 0.0) + 5e-5 * rng.standard_normal(theta.shape)
    res = EncoderConfig().resolution_rad
    return np.round(theta / res) * res


def free_swing(duration_s: float = 1.0, height_mm: float = 40.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t [s], the master's encoder angles, its true velocity [rad/s]), each row 1 ms, while both arms
    fall from the start pose with no torque: the master's forearm swings like a pendulum."""
    world = TouchPairWorld(n_worlds=1, heights_mm=height_mm)
    zero = np.zeros((1, 3))
    theta, dtheta = [], []
    for _ in range(int(round(duration_s / world.dt_s))):
        world.step(zero, zero)
        theta.append(world.read_encoders()[0][0])
        dtheta.append(world.dtheta_true()[0][0])
    return np.arange(len(theta)) * world.dt_s, np.array(theta), np.array(dtheta)


def check_pseudo_derivative(my_pseudo_derivative) -> Verdict:
    """Exercise 1: ``my_pseudo_derivative(theta, period_s, cutoff_rad_s) -> dtheta`` on (T, 3) angles
    against ``reference_pseudo_derivative`` at the cut-offs and periods of ``PD_CASES``."""
    pts = POINTS["pseudo_derivative"]
    name, references = "my_pseudo_derivative", (PseudoDerivative, reference_pseudo_derivative)
    if (bad := own_code_verdict(my_pseudo_derivative, name, references, "build the filter yourself", pts)) is not None:
        return bad
    for g, period in PD_CASES:
        theta = _pd_inputs(period)
        args = (theta.copy(), period, g)
        mine, bad = student_call(my_pseudo_derivative, args, name, "write its body and return dtheta", pts)
        if bad is not None:
            return bad
        try:
            mine = np.asarray(mine, dtype=float)
        except (TypeError, ValueError):
            return Verdict(False, "not quite: my_pseudo_derivative must return an array of velocities", pts)
        if mine.shape != theta.shape:
            return Verdict(False, f"not quite: dtheta must have the input's shape {theta.shape}, got {mine.shape}", pts)
        ref = reference_pseudo_derivative(theta, period, g)
        tol = 1e-9 + 1e-7 * np.abs(ref).max()
        err = np.abs(mine - ref).max(axis=1)
        if not err.max() <= tol:
            k = int(np.argmax(err > tol))
            return Verdict(
                False,
                f"not quite: at g = {g:g} rad/s, T = {period * 1e3:g} ms your velocity first differs at sample {k} "
                f"({np.round(mine[k], 4).tolist()} vs {np.round(ref[k], 4).tolist()} rad/s). Hint: "
                + _pd_hint(theta, mine, ref, g, period),
                pts,
            )
    cases = ", ".join(f"{g:g} rad/s at {t * 1e3:g} ms" for g, t in PD_CASES)
    return Verdict(True, f"correct: your pseudo-derivative matches the library's at {cases}", pts)


def _pd_hint(theta, mine, ref, g: float, period: float) -> str:
    """Name the usual mistake: started from zero, backward Euler, a plain difference, a low-pass."""
    tol = 1e-9 + 1e-7 * np.abs(ref).max()

    def same(x) -> bool:
        return bool(np.abs(mine - x).max() <= tol)

    b = np.array([2 * g, -2 * g]) / (2 + g * period)
    a = np.array([1.0, (g * period - 2) / (g * period + 2)])
    if same(signal.lfilter(b, a, theta, axis=0)):
        return "the filter starts at rest at zero angle; start it at rest at the first sample (theta[-1] = theta[0])"
    if same(np.vstack([np.zeros((1, theta.shape[1])), np.diff(theta, axis=0) / period])):
        return "that is a plain difference (theta[k] - theta[k-1]) / T: it has no roll-off above g"
    c = g * period
    y, prev, euler = np.zeros(theta.shape[1]), theta[0], []
    for u in theta:
        y = (y + g * (u - prev)) / (1 + c)
        prev = u
        euler.append(y)
    if same(np.array(euler)):
        return "that is backward Euler; substitute s <- (2/T)(1 - z^-1)/(1 + z^-1) (Tustin) into g s / (s + g)"
    if same(-ref):
        return "the sign is flipped: a rising angle has a positive velocity"
    if same(signal.lfilter(*lowpass_coeffs(g, period), theta, axis=0)):
        return "that is the low-pass g / (s + g); the pseudo-derivative is g s / (s + g), a rolled-off derivative"
    return "y[k] = b0 (theta[k] - theta[k-1]) - a1 y[k-1] with b0 = 2g / (2 + gT) and a1 = (gT - 2) / (gT + 2)"


# -- exercise 2: velocity noise at a higher cut-off --------------------------------------------


def encoder_still(n: int = STILL_N, seed: int = STILL_SEED, height_mm: float = 40.0) -> np.ndarray:
    """The slave's encoder read ``n`` times with the arm held still (the world is not stepped), (n, 3) [rad]."""
    world = TouchPairWorld(n_worlds=1, heights_mm=height_mm, seed=seed)
    return np.array([world.read_encoders()[1][0] for _ in range(n)])


def velocity_rms(theta: np.ndarray, cutoff_rad_s: float, period_s: float = CONTROL_PERIOD_S) -> np.ndarray:
    """RMS over time of the library's pseudo-derivative of ``theta`` (T, 3), per joint [rad/s]."""
    return np.sqrt((reference_pseudo_derivative(theta, period_s, cutoff_rad_s) ** 2).mean(axis=0))


def _raw_difference_rms(theta: np.ndarray, period_s: float = CONTROL_PERIOD_S) -> list[np.ndarray]:
    """The RMS per joint of unfiltered differences of ``theta``: backward (np.diff) and central (np.gradient)."""
    return [
        np.sqrt((d**2).mean(axis=0)) for d in (np.diff(theta, axis=0) / period_s, np.gradient(theta, period_s, axis=0))
    ]


def _from_zero_rms(theta: np.ndarray, cutoff_rad_s: float, period_s: float = CONTROL_PERIOD_S) -> np.ndarray:
    """The RMS per joint of the pseudo-derivative started at theta = 0 instead of at the first reading."""
    pd = PseudoDerivative(cutoff_rad_s, period_s, theta.shape[1:])
    pd.reset(np.zeros(theta.shape[1:]), np.zeros(theta.shape[1:]))
    return np.sqrt((np.array([pd.step(row) for row in theta]) ** 2).mean(axis=0))


def _nearest_factor(ratio: float) -> float:
    return min(FACTORS, key=lambda f: abs(np.log(f) - np.log(ratio)))


@records("grows_by")
def check_velocity_noise(grows_by, theta_still, rms_high, cutoff_rad_s: float = NOISE_CUTOFF_RAD_S) -> Verdict:
    """Exercise 2: ``grows_by``, the predicted factor (one of ``FACTORS``) by which the velocity noise
    grows from Table I's 40 rad/s to ``cutoff_rad_s``; ``rms_high`` (3,), the RMS of the
    pseudo-derivative of ``theta_still`` (the encoder at rest, (T, 3)) at ``cutoff_rad_s``, per joint."""
    pts = POINTS["velocity_noise"]
    if grows_by is None:
        return not_done(f"predict the factor by which the noise grows: one of {list(FACTORS)}", pts)
    try:
        predicted = float(grows_by)
    except (TypeError, ValueError):
        return Verdict(False, f"{grows_by!r}: the prediction must be one of {list(FACTORS)}", pts)
    if not any(abs(predicted - f) <= 1e-9 for f in FACTORS):
        return Verdict(False, f"{grows_by!r}: the prediction must be one of {list(FACTORS)}", pts)
    if theta_still is None or rms_high is None:
        return not_done(f"log the encoder at rest (theta_still) and measure rms_{cutoff_rad_s:.0f}", pts)
    theta = _as_matrix(theta_still)
    if theta is None or len(theta) < 200:
        return Verdict(False, "not quite: theta_still must be an encoder log of shape (T, 3), T >= 200 [rad]", pts)
    counts = np.ptp(theta, axis=0) / EncoderConfig().resolution_rad
    if counts.max() > 20:
        return Verdict(False, "not quite: theta_still moves; read the encoder with the arm held still", pts)
    ref_40, ref = velocity_rms(theta, Gains().g_pd_rad_s), velocity_rms(theta, cutoff_rad_s)
    if not (ref > 0).all():
        return Verdict(False, "not quite: theta_still shows no noise on some joint: use the default encoder", pts)
    try:
        rms = np.asarray(rms_high, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        rms = np.zeros(0)
    if rms.shape != (3,) or not np.isfinite(rms).all():
        return Verdict(False, "not quite: rms_high must hold three finite RMS values, one per joint [rad/s]", pts)
    ratio = float(np.mean(ref / ref_40))
    right = _nearest_factor(ratio)
    if (np.abs(rms - ref) <= RMS_TOL * ref).all():
        measured = Verdict(True, f"your RMS at {cutoff_rad_s:g} rad/s is {np.round(ref * 1e3, 2).tolist()} mrad/s", pts)
    else:
        hint = (
            f"run the pseudo-derivative at {cutoff_rad_s:g} rad/s on theta_still, then sqrt(mean(dtheta**2)) per joint"
        )
        if (np.abs(rms - ref_40) <= RMS_TOL * ref_40).all():
            hint = f"that is the noise at 40 rad/s; the question is {cutoff_rad_s:g} rad/s"
        elif any((np.abs(rms - raw) <= SLIP_TOL * raw).all() for raw in _raw_difference_rms(theta)):
            hint = (
                "that is a raw finite difference (theta[k] - theta[k-1]) / T: it passes the encoder's noise at "
                f"every frequency; filter it: g s / (s + g) rolls it off above g = {cutoff_rad_s:g} rad/s"
            )
        elif (np.abs(rms - (zero := _from_zero_rms(theta, cutoff_rad_s))) <= SLIP_TOL * zero).all():
            hint = "start the filter at rest at the first reading (theta[-1] = theta_still[0]), not at zero"
        measured = Verdict(False, f"not quite: your RMS {np.round(rms, 5).tolist()} rad/s. Hint: {hint}", pts)
    outcome = f"the noise grows about {right:g}x, in proportion to g"
    detail = f"{ratio:.2f}x the {np.round(ref_40 * 1e3, 2).tolist()} mrad/s at 40 rad/s"
    hint = "at high frequencies g s / (s + g) -> g: white encoder noise comes out multiplied by about g"
    return predicted_and_measured(measured, abs(predicted - right) <= 1e-9, outcome, hint, detail)


def velocity_noise_beside(theta_still, cutoff_rad_s: float = NOISE_CUTOFF_RAD_S, rms_high=None) -> dict:
    """The notebook's figure of exercise 2, as ``plotting.traces_beside``'s arguments: the velocity
    estimate of ``theta_still`` at ``cutoff_rad_s`` beside Table I's 40 rad/s [rad/s], per joint,
    the whole log shaded (the RMS is taken over it); the student's ``rms_high`` in the title."""
    theta = _as_matrix(theta_still)
    if theta is None:
        raise ValueError(f"theta_still has shape {np.shape(theta_still)}; expected (T, 3) encoder angles [rad]")
    t_s = np.arange(len(theta)) * CONTROL_PERIOD_S
    g40 = Gains().g_pd_rad_s
    try:
        said = f": your RMS {np.round(np.asarray(rms_high, dtype=float) * 1e3, 1).tolist()} mrad/s"
    except (TypeError, ValueError):  # not numbers: the check cell says so
        said = ""
    said = "" if rms_high is None else said
    return {
        "t_s": t_s,
        "yours": reference_pseudo_derivative(theta, CONTROL_PERIOD_S, cutoff_rad_s),
        "notebooks": reference_pseudo_derivative(theta, CONTROL_PERIOD_S, g40),
        "window": (float(t_s[0]), float(t_s[-1])),
        "labels": (f"g = {cutoff_rad_s:g} rad/s", f"g = {g40:g} rad/s (Table I)"),
        "ylabel": r"$\dot\theta_{j}$ [rad/s]",
        "window_label": "the RMS's window",
        "title": "the velocity estimate of the encoder at rest" + said,
    }


# -- exercise 3: how high may the paper go? ----------------------------------------------------


@functools.lru_cache(maxsize=1)
def reach_table() -> tuple[float, str, dict]:
    """(highest whole-mm height whose sheet is wholly in reach, what fails first above it (one of
    ``JOINTS``), {height: share of the sheet in reach}) from ``sim.workspace`` over ``REACH_HEIGHTS_MM``."""
    ws = workspace(heights_mm=REACH_HEIGHTS_MM)
    share = dict(zip(ws.heights_mm.tolist(), ws.fraction_reachable.tolist(), strict=True))
    fails = np.flatnonzero(ws.fraction_reachable < 1.0)
    first = int(fails[0])
    th = ws.theta_rad[first][~ws.reachable[first]]
    lo, hi = np.array(ws.params.theta_min_rad), np.array(ws.params.theta_max_rad)
    if np.isnan(th).any():
        binds = "reach"
    else:
        out = ((th < lo) | (th > hi)).sum(axis=0)
        binds = JOINTS[int(np.argmax(out))]
    return float(ws.heights_mm[first - 1]), binds, share


@records("binds_first")
def check_sheet_reach(binds_first, highest_mm) -> Verdict:
    """Exercise 3: ``binds_first``, which joint runs out of range first as the paper rises (one of
    ``JOINTS``), and ``highest_mm``, the highest whole-mm paper height at which the pen still reaches
    the whole sheet (``sim.workspace``'s grid)."""
    pts = POINTS["sheet_reach"]
    if (bad := prediction_verdict(binds_first, JOINTS, "what runs out first as the paper rises", pts)) is not None:
        return bad
    if highest_mm is None:
        return not_done("find highest_mm, the highest paper height whose whole sheet is in reach", pts)
    h, bad = student_number(highest_mm, "highest_mm", "a height in mm", pts)
    if bad is not None:
        return bad
    answer, binds, share = reach_table()
    if abs(h - answer) > 0.5:
        if h < 0.5:
            hint = "give the height in mm (0.1 m is 100 mm), not in m"
        elif h <= 110.0:
            hint = "110 mm is only the paper stand's range; the workspace analysis goes higher: scan heights above it"
        elif h < answer and round(h) % 5 == 0:
            hint = "the sheet is still wholly in reach a little higher: scan in 1 mm steps"
        elif h < answer:
            hint = "the sheet is still wholly in reach higher up"
        else:
            reach = share.get(float(round(h)))
            at = f"at {h:g} mm only {reach:.1%} of the sheet is in reach" if reach is not None else "too high"
            hint = f"{at}: look lower"
        measured = Verdict(False, f"not quite: {h:g} mm. Hint: {hint}", pts)
    else:
        measured = Verdict(
            True, f"{answer:.0f} mm; at {answer + 1:.0f} mm {share[answer + 1]:.1%} of the sheet is in reach", pts
        )
    hint = "look at the figure above: which band nears its dashed limit as the paper rises?"
    return predicted_and_measured(measured, binds_first == binds, f"{binds} runs out first", hint)
