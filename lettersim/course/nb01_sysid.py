"""Checks of notebook 01's exercises (system identification, Sec. III).

Every expected answer is computed here at check time, from the student's own setting or run
where the exercise has one; ties within the measured spread (between noise draws and arms)
are accepted. A missing answer gives ``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools

import numpy as np

import lettersim
from lettersim.course.predictions import records
from lettersim.course.verdict import (
    Verdict,
    compare_within_spread,
    finite_number,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    standard_error,
    student_call,
)
from lettersim.params import EncoderConfig
from lettersim.sysid.experiments import InertiaExperiment, inertia_plans, run_plans
from lettersim.sysid.identify import Preprocess, derivatives, identify_inertia, lowpass, window_rows
from lettersim.sysid.multidecimation import MDDemoConfig, fit_joint1, md_demo
from lettersim.sysid.pipeline import true_params

__all__ = [
    "ls_fit_beside",
    "CHOICES",
    "DIRECTIONS",
    "J_TOLERANCE",
    "MID_NOISE_RAD",
    "NOISY_RAD",
    "POINTS",
    "check_lpf_setting",
    "check_ls_fit",
    "check_md_mid_noise",
    "j1_errors",
    "lpf_setting_beside",
    "md_mid_figures",
    "noisy_j1_recordings",
]

POINTS = {"lpf_setting": 2.0, "ls_fit": 3.0, "md_mid_noise": 2.0}  # per exercise, as in the notebook's metadata
DIRECTIONS = ("lower", "higher")
CHOICES = ("larger", "same", "smaller")
DEFAULT_NOISE_RAD = EncoderConfig().noise_std_rad
NOISY_RAD = 20 * DEFAULT_NOISE_RAD  # exercise 1: 20x the encoder noise (as the MD demo)
MID_NOISE_RAD = 5 * DEFAULT_NOISE_RAD  # exercise 3: a noise the notebook does not show
J_TOLERANCE = 0.02  # exercise 1: |J1 / true - 1|
ERROR_TOL = 0.01  # exercise 3: the student's errors against the check's own run of the same configuration, relative
GRAVITY = (0.135, 0.11, 0.11)  # J1's regression does not use it (motor 1 carries no gravity)


# -- exercise 1: LPF and decimation at 20x the encoder noise -----------------------------------


def noisy_j1_recordings(n_seeds: int | None = None, seed: int = 0):
    """The J1 multisine experiment (4 s), once per noise draw, at 20x the encoder noise."""
    n = n_seeds or (2 if lettersim.FAST else 4)
    plan = inertia_plans(InertiaExperiment())[0]  # "inertia_j1"
    return run_plans([plan] * n, encoder=EncoderConfig(noise_std_rad=NOISY_RAD), seed=seed)


def j1_errors(pre: Preprocess, recs) -> np.ndarray:
    """J1 / true - 1 per (noise draw, arm) with pre-processing ``pre``; raises ValueError as
    ``identify_inertia`` does (too few rows, too weak a fit)."""
    truth = true_params()
    return np.array(
        [identify_inertia(r, arm, GRAVITY, pre)[0]["J1"] / truth[arm].j[0] - 1 for r in recs for arm in truth]
    )


def _mean_abs(e: np.ndarray) -> tuple[float, float]:
    """Mean |error| and its standard error over the cases."""
    a = np.abs(e)
    return float(a.mean()), float(standard_error(a)) if len(a) > 1 else 0.0


@records("prediction")
def check_lpf_setting(prediction, pre, recs=None) -> Verdict:
    """Exercise 1: ``prediction`` ("lower" or "higher": which cut-off than the default 150 rad/s
    helps) and ``pre`` (a ``Preprocess``) that identifies J1 within 2 % (both arms, mean over
    noise draws, within two standard errors) at 20x the encoder noise, a point each. ``recs``:
    the recordings to use (default: run them now)."""
    pts = POINTS["lpf_setting"]
    if prediction is None:
        return not_done("predict whether a lower or a higher cut-off helps (prediction_cutoff)", pts)
    if prediction not in DIRECTIONS:
        return Verdict(False, f"prediction_cutoff = {prediction!r} must be one of {list(DIRECTIONS)}", pts)
    if pre is None:
        return not_done("give your setting: my_pre = sysid.Preprocess(cutoff_rad_s=..., decimation=...)", pts)
    if not isinstance(pre, Preprocess):
        return Verdict(False, f"my_pre must be a sysid.Preprocess, not {type(pre).__name__}", pts)
    recs = noisy_j1_recordings() if recs is None else recs
    default = Preprocess()
    e_def, se_def = _mean_abs(j1_errors(default, recs))
    # which direction helps: the default against a cut-off half as high (same decimation where it fits)
    half = Preprocess(default.cutoff_rad_s / 2, default.order, default.decimation)
    e_half, se_half = _mean_abs(j1_errors(half, recs))
    helps = "lower" if e_half < e_def else "higher"
    setting = f"{pre.cutoff_rad_s:g} rad/s, every {pre.decimation} ms"
    try:
        e, se = _mean_abs(j1_errors(pre, recs))
    except ValueError as err:
        measured = Verdict(False, f"not quite: the fit refuses your setting: {err}", pts)
    else:
        mine = f"J1 error {e:.1%} +- {se:.1%} at {setting}"
        if e - 2 * se > J_TOLERANCE:
            hint = "Hint: noise differentiated twice grows as w^2; the multisine lines end at 60 rad/s"
            measured = Verdict(False, f"not quite: {mine}, above {J_TOLERANCE:.0%}. {hint}", pts)
        else:
            measured = Verdict(True, mine, pts)
    hint = "noise differentiated twice grows as w^2, and the LPF acts on both sides of the regression"
    detail = f"default 150 rad/s: {e_def:.1%} +- {se_def:.1%}; 75 rad/s: {e_half:.1%} +- {se_half:.1%}"
    return predicted_and_measured(measured, prediction == helps, f"a {helps} cut-off helps", hint, detail)


def lpf_setting_beside(pre, recs=None) -> dict:
    """The notebook's figure of exercise 1, as ``plotting.traces_beside``'s arguments: joint 1's
    acceleration [rad/s^2] of the slave in the first noisy J1 recording, filtered at the student's
    setting ``pre`` (None while there is none) beside the default 150 rad/s, the fit's rows shaded."""
    rec = (noisy_j1_recordings(1) if recs is None else recs)[0]
    theta = rec.arm("slave")[0][:, 0]
    default = Preprocess()

    def accel(p: Preprocess) -> np.ndarray:
        return derivatives(lowpass(theta, p.cutoff_rad_s, rec.period_s, p.order), rec.period_s)[1]

    mine = pre if isinstance(pre, Preprocess) else None
    rows = window_rows(rec.windows[0], mine or default, rec.period_s)
    setting = "none yet" if mine is None else f"{mine.cutoff_rad_s:g} rad/s, every {mine.decimation} ms"
    return {
        "t_s": rec.t_s,
        "yours": None if mine is None else accel(mine),
        "notebooks": accel(default),
        "window": (float(rows[0] * rec.period_s), float(rows[-1] * rec.period_s)),
        "labels": (f"your setting ({setting})", "150 rad/s, every 5 ms"),
        "ylabel": r"$\ddot\theta_1$ [rad/s$^2$]",
        "window_label": "the fit's rows",
        "title": "the acceleration the J1 fit regresses on, 20x the encoder noise",
    }


# -- exercise 2: the least squares, built by hand ----------------------------------------------

LS_CASES = ((150.0, 5), (60.0, 10), (15.0, 50))  # (cut-off [rad/s], decimation) the fit is checked at


def ls_inputs(seed: int = 0, duration_s: float = 10.0, period_s: float = 1e-3):
    """Given inputs: joint 1 as J ddtheta + D dtheta = tau - c (J = 4.4e-3 kg m^2, D = 0.013
    N m s/rad, c = 2 mN m) driven by a multisine, with encoder noise. Returns (theta1, tau1, window)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s / period_s))
    t = np.arange(n) * period_s
    w = np.geomspace(0.5, 60.0, 12)
    tau = (0.015 * np.sin(np.outer(t, w) + rng.uniform(0, 2 * np.pi, len(w)))).sum(axis=1)
    j, d, c = 4.4e-3, 0.013, 2e-3
    theta, dtheta = np.zeros(n), 0.0
    for k in range(1, n):
        dtheta += (tau[k - 1] - c - d * dtheta) / j * period_s
        theta[k] = theta[k - 1] + dtheta * period_s
    theta += rng.normal(0.0, DEFAULT_NOISE_RAD, n)
    return theta, tau, (500, n - 500)


def check_ls_fit(fit) -> Verdict:
    """Exercise 2: the student's ``fit(theta1, tau1, pre, window) -> {"J", "D", "c"}`` against
    ``lettersim.sysid.fit_joint1`` on ``ls_inputs`` at each of ``LS_CASES``."""
    pts = POINTS["ls_fit"]
    yourself = "build the regressor and solve yourself"
    if (bad := own_code_verdict(fit, "fit_j_d", (fit_joint1, identify_inertia), yourself, pts)) is not None:
        return bad
    theta, tau, window = ls_inputs()
    returns = 'write its body and return {"J": ..., "D": ..., "c": ...}'
    for cut, dec in LS_CASES:
        pre = Preprocess(cut, 2, dec)
        mine, bad = student_call(fit, (theta.copy(), tau.copy(), pre, window), "fit_j_d", returns, pts)
        if bad is not None:
            return bad
        ref = fit_joint1(theta, tau, pre, window)
        try:
            got = {p: float(mine[p]) for p in ("J", "D")}
        except (KeyError, TypeError, ValueError, IndexError):
            return Verdict(False, 'not quite: return a dict {"J": ..., "D": ..., "c": ...} of floats', pts)
        off = [p for p in got if not abs(got[p] - ref[p]) <= 1e-6 * abs(ref[p])]
        if off:
            shown = ", ".join(f"{p} {got[p]:.5g} vs {ref[p]:.5g}" for p in off)
            return Verdict(
                False,
                f"not quite: at {cut:g} rad/s, every {dec} ms yours gives {shown} (the library's). Hint: "
                + _ls_hint(theta, tau, pre, window, got, ref),
                pts,
            )
    ref = fit_joint1(theta, tau, Preprocess(LS_CASES[0][0], 2, LS_CASES[0][1]), window)
    return Verdict(True, f"correct: your least squares matches the library's (J = {ref['J']:.4g} kg m^2)", pts)


def _ls_hint(theta, tau, pre, window, got, ref) -> str:
    """Name the usual mistake: tau left unfiltered, no offset column, or nothing wrong that we know."""
    thf = lowpass(theta, pre.cutoff_rad_s, pre.period_s, pre.order)
    dth, ddth = derivatives(thf, pre.period_s)
    idx = window_rows(window, pre, pre.period_s)
    phi = np.stack([ddth[idx], dth[idx], np.ones(len(idx))], axis=1)

    def close(p):
        return all(abs(got[k] - p[i]) <= 1e-6 * abs(p[i]) for i, k in enumerate(("J", "D")))

    if close(np.linalg.lstsq(phi, tau[idx], rcond=None)[0]):
        return "the torque is not filtered: the LPF must act on both sides of the regression (tau too)"
    if close(np.linalg.lstsq(phi[:, :2], lowpass(tau, pre.cutoff_rad_s, pre.period_s, pre.order)[idx], rcond=None)[0]):
        return "the regressor lacks the constant column (the offset c)"
    return "filter theta and tau alike, differentiate, keep window_rows, then solve [ddtheta, dtheta, 1] p = tau"


def ls_fit_beside(fit, seed: int = 0):
    """The torque each fit explains on ``ls_inputs`` at 150 rad/s / 5 ms, for the notebook's figure:
    (t_s (K,), the filtered torque (K,), the library's fit (K,), the student's fit (K,) or None
    while it is not written or fails [N m])."""
    theta, tau, window = ls_inputs(seed)
    pre = Preprocess(LS_CASES[0][0], 2, LS_CASES[0][1])
    thf = lowpass(theta, pre.cutoff_rad_s, pre.period_s, pre.order)
    dth, ddth = derivatives(thf, pre.period_s)
    idx = window_rows(window, pre, pre.period_s)
    measured = lowpass(tau, pre.cutoff_rad_s, pre.period_s, pre.order)[idx]

    def explained(p) -> np.ndarray:
        return p["J"] * ddth[idx] + p["D"] * dth[idx] + p["c"]

    ref = explained(fit_joint1(theta, tau, pre, window))
    try:
        mine = fit(theta.copy(), tau.copy(), pre, window) if fit is not None else None
        mine = None if mine is None else explained({k: float(mine[k]) for k in ("J", "D", "c")})
    except Exception:  # the check cell reports the student's error; the figure shows the library's alone
        mine = None
    return idx * pre.period_s, measured, ref, mine


# -- exercise 3: MD against single decimation at 5x the encoder noise ---------------------------


def md_mid_figures(demo) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{"D"|"J": (|LS error| per arm-run, |MD error| per arm-run)} of an ``md_demo`` result."""
    ls_e, md_e = demo.rel_errors("ls"), demo.rel_errors("md")
    return {p: (np.abs(ls_e[p]), np.abs(md_e[p])) for p in ("D", "J")}


def _mean_abs_errors(demo) -> dict[str, dict[str, float]]:
    """{"ls"|"md": {"D"|"J": mean |relative error| over the arm-runs}} of an ``md_demo`` result."""
    return {m: {p: float(np.mean(np.abs(demo.rel_errors(m)[p]))) for p in ("D", "J")} for m in ("ls", "md")}


def _errors_given(errors) -> dict[str, dict[str, float]] | None:
    try:
        got = {m: {p: finite_number(errors[m][p]) for p in ("D", "J")} for m in ("ls", "md")}
    except (TypeError, KeyError, IndexError):
        return None
    return got if all(v is not None for d in got.values() for v in d.values()) else None


def _errors_measured(errors, cfg: MDDemoConfig, pts: float) -> Verdict:
    """The measurement of exercise 3: the student's mean |errors| against the check's own run with ``cfg``."""
    got = _errors_given(errors)
    if got is None:
        return Verdict(False, 'not quite: errors_mid must be {"ls": {"D": ..., "J": ...}, "md": {...}} of numbers', pts)
    ref = _mean_abs_errors(_own_md_demo(cfg))

    def close(a, b) -> bool:
        return all(abs(a[m][p] - b[m][p]) <= ERROR_TOL * abs(b[m][p]) for m in ("ls", "md") for p in ("D", "J"))

    if close(got, ref):
        return Verdict(True, f"your errors at {cfg.noise_std_rad:g} rad noise, {cfg.n_worlds} worlds", pts)
    hint = "per method, the mean over the arm-runs of |demo_mid.rel_errors(method)[p]|, as a fraction"
    if close({m: {p: v / 100 for p, v in d.items()} for m, d in got.items()}, ref):
        hint = "give each error as a fraction, not percent"
    elif close({"ls": got["md"], "md": got["ls"]}, ref):
        hint = "ls and md are swapped"
    elif close(got, _mean_abs_errors(_own_md_demo(MDDemoConfig(n_worlds=cfg.n_worlds)))):
        hint = "those are the errors at 20x the noise; read your run at 5x"
    return Verdict(False, f"not quite: your errors_mid differ from your run's. Hint: {hint}", pts)


@records("prediction")
def check_md_mid_noise(prediction, demo, errors_mid, noise_std_rad: float = MID_NOISE_RAD) -> Verdict:
    """Exercise 3: at ``noise_std_rad`` is MD's error of D and of J1 larger, the same (within two
    standard errors over the arm-runs) or smaller than single-decimation least squares'? The
    prediction and the measurement earn half the points each. The measurement: ``demo``'s
    configuration (the notebook's at ``noise_std_rad``; the check reads only ``demo.config`` and runs
    the demo itself) and ``errors_mid``, the student's reading of their run: {"ls" | "md": {"D" | "J":
    mean |relative error| over the arm-runs}}, within ``ERROR_TOL`` of the check's own run."""
    pts = POINTS["md_mid_noise"]
    if not isinstance(prediction, dict) or any(prediction.get(k) is None for k in ("D", "J")):
        return not_done(f'predict {{"D": ..., "J": ...}}, each one of {list(CHOICES)}', pts)
    bad = {k: v for k, v in prediction.items() if k in ("D", "J") and v not in CHOICES}
    if bad:
        return Verdict(False, f"{bad}: each prediction must be one of {list(CHOICES)}", pts)
    used = getattr(getattr(demo, "config", None), "noise_std_rad", None)
    if used is None or abs(used - noise_std_rad) > 1e-12:
        return not_done(f"run md_demo with noise_std_rad={noise_std_rad:g} (yours has {used})", pts)
    if errors_mid is None:
        return not_done("read your run's errors into errors_mid", pts)
    cfg = demo.config
    notebooks = MDDemoConfig(n_worlds=cfg.n_worlds if cfg.n_worlds in (2, 4) else 4, noise_std_rad=noise_std_rad)
    if cfg != notebooks:
        run = Verdict(False, "not quite: give the 20x demo's configuration 5x the noise and change nothing else", pts)
    else:
        run = _errors_measured(errors_mid, notebooks, pts)
    figs = md_mid_figures(_own_md_demo(notebooks))
    lines, right = [], True
    for p, (ls_abs, md_abs) in figs.items():
        measured = compare_within_spread(md_abs, ls_abs)
        lines.append(f"{p}: LS {ls_abs.mean():.3%}, MD {md_abs.mean():.3%} over {len(ls_abs)} arm-runs: MD {measured}")
        right = right and prediction[p] == measured
    hint = (
        "D is fitted where D dtheta matters (below D/J1 ~ 3 rad/s): which method filters that band alone? And "
        "which band does MD take J from, and what pre-processing does the single fit use?"
    )
    return predicted_and_measured(run, right, "; ".join(lines), hint)


@functools.lru_cache(maxsize=2)
def _own_md_demo(cfg: MDDemoConfig):
    """The check's own MD demo with ``cfg`` (seed 0, as the notebook's)."""
    return md_demo(cfg, seed=0)
