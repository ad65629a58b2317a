"""Pre-processing and least squares (Sec. III, steps 3-4) for Table II's parameters.

Only what the device gives is used: encoder angles theta and the torque commands. For each
experiment the regression is linear in the parameters,

    gravity   (at rest)        tau2 = gc1 cos th2 + gc2 sin th3,   tau3 = gc3 sin th3   (eqs. 6-7)
    friction  (cruise)         tau1 = D dth1                                         (eq. 5)
    inertia   (multisine)      tau1 = J1 q1'' + D' q1' + c
                               tau2 - g2(th) = J2 q2'' + J23 q3'' + c,  tau3 - g3(th) = J3 q3'' + J23 q2'' + c

in motor coordinates q (q3 = theta3 - theta2, the elbow that motor 3 drives). J23 (the
elbow coupling) and D', c (offsets) are nuisance parameters: fitted, not reported.

Pre-processing: the same zero-phase low-pass filter on every column of the regression,
torque included (a linear filter on both sides keeps the equation exact), then
derivatives of the filtered angles by central differences, then decimation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal

from lettersim.checks import check_cutoff, check_range
from lettersim.control.filters import lowpass_coeffs
from lettersim.params import CONTROL_PERIOD_S, ArmParams
from lettersim.sysid.experiments import SYSID_GUESS, Recording

__all__ = [
    "Fit",
    "Identification",
    "Preprocess",
    "check_saturation",
    "derivatives",
    "identify_arm",
    "identify_friction",
    "identify_gravity",
    "identify_inertia",
    "identify_pair",
    "lowpass",
    "window_rows",
]

ARMS = ("master", "slave")
MIN_WINDOW_S = 0.15  # shortest hold / cruise window worth averaging
MIN_ROWS_PER_PARAM = 20  # after decimation
MIN_INERTIA_R2 = 0.9  # the model must explain this share of the excitation torque's variance


@dataclass(frozen=True)
class Preprocess:
    """Sec. III's pre-processing: an LPF against sensing noise, then decimation.

    The LPF is ``order`` first-order Tustin sections g/(s+g), run forward and backward
    (zero phase, so the torque and the angle stay aligned). Decimation keeps every
    ``decimation``-th sample; the cut-off must stay below the decimated Nyquist frequency.
    """

    cutoff_rad_s: float = 150.0  # above the excitation band (8-60 rad/s), far below 1 kHz's Nyquist
    order: int = 2  # first-order sections, each applied forward and backward
    decimation: int = 5  # 1 ms -> 5 ms
    period_s: float = CONTROL_PERIOD_S  # Sec. II-B: 1 ms control period (the recordings' rate)

    def __post_init__(self) -> None:
        if not isinstance(self.order, (int, np.integer)) or not 1 <= self.order <= 8:
            raise ValueError(f"order = {self.order!r} must be an integer in [1, 8] (first-order sections)")
        if not isinstance(self.decimation, (int, np.integer)) or not 1 <= self.decimation <= 10_000:
            raise ValueError(f"decimation = {self.decimation!r} must be an integer in [1, 10000] (samples)")
        check_range("period_s", self.period_s, 1e-5, 1.0, "s")
        check_cutoff("cutoff_rad_s", self.cutoff_rad_s, self.period_s)
        nyq = np.pi / (self.period_s * self.decimation)
        if not self.cutoff_rad_s < nyq:
            raise ValueError(
                f"cutoff_rad_s = {self.cutoff_rad_s} rad/s is above the Nyquist frequency {nyq:.4g} rad/s of the "
                f"decimated data ({self.period_s * self.decimation * 1e3:g} ms): lower the cut-off or the decimation"
            )


def lowpass(x: np.ndarray, cutoff_rad_s: float, period_s: float = CONTROL_PERIOD_S, order: int = 2) -> np.ndarray:
    """Zero-phase low-pass along axis 0: ``order`` Tustin g/(s+g) sections, forward and backward."""
    b, a = lowpass_coeffs(cutoff_rad_s, period_s)
    y = np.asarray(x, dtype=float)
    for _ in range(order):
        y = signal.filtfilt(b, a, y, axis=0)
    return y


def window_rows(window: tuple[int, int], pre: Preprocess, period_s: float) -> np.ndarray:
    """Sample indices kept from ``window``: its ends trimmed by 3 filter time constants
    (3 / cut-off, where the zero-phase filter still feels the data's edges), then decimated."""
    a, b = window
    edge = int(np.ceil(3.0 / (pre.cutoff_rad_s * period_s)))
    return np.arange(a + edge, b - edge, pre.decimation)


def derivatives(q: np.ndarray, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second central differences along axis 0: (dq [rad/s], ddq [rad/s^2])."""
    dq = np.gradient(q, period_s, axis=0)
    return dq, np.gradient(dq, period_s, axis=0)


def check_saturation(rec: Recording, arm: str, where: str) -> None:
    """Refuse data whose torque command reached a motor limit inside the windows used."""
    _, tau = rec.arm(arm)
    lim = rec.tau_max(arm)
    idx = np.concatenate([np.arange(a, b) for a, b in rec.windows])
    sat = np.abs(tau[idx]) >= lim * (1 - 1e-9)
    if sat.any():
        m = int(np.argmax(sat.mean(axis=0)))
        raise ValueError(
            f"{arm} motor {m + 1} reaches its {lim[m]} N m limit in {sat[:, m].mean():.1%} of the '{rec.name}' samples "
            f"(up to {np.abs(tau[idx, m]).max():.3f} N m commanded): saturated data cannot be fitted; {where}"
        )


@dataclass(frozen=True, eq=False)
class Fit:
    """One least-squares fit, kept for plotting: measured and fitted torque at the rows used."""

    name: str  # e.g. "gravity tau2"
    x: np.ndarray  # (n,) the abscissa for plots: time [s] or the row number
    measured: np.ndarray  # (n,) [N m]
    fitted: np.ndarray  # (n,) [N m]
    params: dict[str, float]  # SI units
    x_label: str = "t [s]"

    @property
    def rel_residual(self) -> float:
        """RMS residual / RMS measured torque."""
        return float(np.sqrt(np.mean((self.measured - self.fitted) ** 2) / np.mean(self.measured**2)))


def lstsq(
    phi: np.ndarray, y: np.ndarray, names: Sequence[str], what: str, hint: str, min_rows: int | None = None
) -> np.ndarray:
    """Least squares with checks: enough rows, no zero column, a well-conditioned regressor."""
    need = MIN_ROWS_PER_PARAM * phi.shape[1] if min_rows is None else min_rows
    if phi.shape[0] < need:
        raise ValueError(
            f"{what}: {phi.shape[0]} rows for {phi.shape[1]} parameters; need at least {need}: "
            f"the experiment is too short ({hint})"
        )
    scale = np.sqrt(np.mean(phi**2, axis=0))
    if (scale == 0).any():
        raise ValueError(f"{what}: regressor {names[int(np.argmin(scale))]} is identically zero: {hint}")
    cond = np.linalg.cond(phi / scale)
    if cond > 1e3:
        raise ValueError(
            f"{what}: the regressors ({', '.join(names)}) are nearly collinear (condition number {cond:.3g} > 1e3): "
            f"the experiment does not excite them separately; {hint}"
        )
    return np.linalg.lstsq(phi, y, rcond=None)[0]


def _check_window(rec: Recording, a: int, b: int, what: str, change: str) -> None:
    """Refuse an analysis window shorter than MIN_WINDOW_S, saying what to change."""
    if (b - a) * rec.period_s < MIN_WINDOW_S:
        raise ValueError(
            f"{what} window of '{rec.name}' lasts {(b - a) * rec.period_s:.3f} s, shorter than "
            f"{MIN_WINDOW_S} s: {change}"
        )


def _windows(recs: Sequence[Recording], arm: str, saturated: str, what: str, short: str):
    """(rec, theta, tau, a, b) for every analysis window [a, b) of every recording, in order, each checked
    first: a recording that saturated the motors is refused saying ``saturated``, a window shorter than
    MIN_WINDOW_S saying ``what`` and ``short`` (``_check_window``)."""
    for rec in recs:
        check_saturation(rec, arm, saturated)
        theta, tau = rec.arm(arm)
        for a, b in rec.windows:
            _check_window(rec, a, b, what, short)
            yield rec, theta, tau, a, b


def identify_gravity(recs: Sequence[Recording], arm: str) -> tuple[tuple[float, float, float], list[Fit]]:
    """gc1, gc2, gc3 [N m] from the hold windows of the gravity recordings (eqs. 6-7).

    Pre-processing here is the extreme case of LPF and decimation: each hold window is
    averaged to one sample (the pose and the torque that holds it).
    """
    hint = "use GravityExperiment with more, more widely spread poses"
    rows_theta, rows_tau = [], []
    saturated, short = "lower the poses' demands or raise the motors' limits", "lengthen hold_s - settle_s"
    for rec, theta, tau, a, b in _windows(recs, arm, saturated, "gravity: hold", f"{short} (GravityExperiment)"):
        drift = float(np.abs(theta[b - 1] - theta[a]).max())
        if drift > 5e-3:
            raise ValueError(
                f"gravity: the arm is still moving in a hold window of '{rec.name}' (it drifts {drift:.4f} rad); "
                "lengthen settle_s so that the arm comes to rest (GravityExperiment)"
            )
        rows_theta.append(theta[a:b].mean(axis=0))
        rows_tau.append(tau[a:b].mean(axis=0))
    if len(rows_theta) < 3:
        raise ValueError(f"gravity: {len(rows_theta)} poses for 3 coefficients; need at least 3 ({hint})")
    th, tq = np.array(rows_theta), np.array(rows_tau)
    c2, s3 = np.cos(th[:, 1]), np.sin(th[:, 2])
    if np.ptp(s3) < 0.2 or np.ptp(c2) < 0.05:
        raise ValueError(
            f"gravity: the poses span sin(theta3) over {np.ptp(s3):.3f} and cos(theta2) over {np.ptp(c2):.3f}; "
            f"need at least 0.2 and 0.05 to tell gc1 from gc2 ({hint})"
        )
    phi2 = np.stack([c2, s3], axis=1)
    # one row per pose: a handful of well-spread poses determine three coefficients
    gc1, gc2 = lstsq(phi2, tq[:, 1], ("cos th2", "sin th3"), "gravity tau2", hint, min_rows=3)
    gc3 = float(s3 @ tq[:, 2] / (s3 @ s3))
    rows = np.arange(len(th), dtype=float)
    fits = [
        Fit("gravity tau2", rows, tq[:, 1], phi2 @ [gc1, gc2], {"gc1_nm": gc1, "gc2_nm": gc2}, "pose"),
        Fit("gravity tau3", rows, tq[:, 2], gc3 * s3, {"gc3_nm": gc3}, "pose"),
    ]
    return (float(gc1), float(gc2), gc3), fits


def identify_friction(recs: Sequence[Recording], arm: str) -> tuple[float, Fit]:
    """D [N m s/rad] from the cruise windows of the friction recordings (eq. 5).

    Each cruise window gives one row: its speed (the slope of a straight line through the
    encoder angles) and its mean torque. D is the slope through the origin.
    """
    hint = "use FrictionExperiment with longer runs or more speeds"
    speeds, torques = [], []
    saturated, short = "lower the speeds (FrictionExperiment)", "lengthen travel_rad or lower the speed"
    for rec, theta, tau, a, b in _windows(recs, arm, saturated, "friction: cruise", f"{short} (FrictionExperiment)"):
        t = np.arange(b - a) * rec.period_s
        slope = np.polyfit(t, theta[a:b, 0], 1)[0]
        speeds.append(slope)
        torques.append(tau[a:b, 0].mean())
    w, tq = np.array(speeds), np.array(torques)
    if len(w) < 2 or np.abs(w).max() < 0.05:
        raise ValueError(
            f"friction: {len(w)} cruise windows, fastest at {np.abs(w).max() if len(w) else 0:.3f} rad/s; need at "
            f"least 2 windows and a speed above 0.05 rad/s to see D ({hint})"
        )
    d = float(w @ tq / (w @ w))
    return d, Fit("friction tau1", w, tq, d * w, {"d_nms_rad": d}, "dtheta1 [rad/s]")


def _regression_rows(
    rec: Recording, arm: str, pre: Preprocess, gravity: tuple[float, float, float]
) -> tuple[np.ndarray, ...]:
    """(t, dq, ddq, tau - gravity) over the excitation window: filtered, differentiated, decimated.

    Gravity (eqs. 6-7 with ``gravity`` = gc1, gc2, gc3) is evaluated at the raw encoder angles
    and then filtered like every other column, so the filtered equation stays exact.
    """
    theta, tau = rec.arm(arm)
    q = theta.copy()
    q[:, 2] -= theta[:, 1]  # elbow angle, driven by motor 3
    gc1, gc2, gc3 = gravity
    s3 = np.sin(theta[:, 2])
    g = np.stack([np.zeros(len(q)), gc1 * np.cos(theta[:, 1]) + gc2 * s3, gc3 * s3], axis=1)
    qf = lowpass(q, pre.cutoff_rad_s, rec.period_s, pre.order)
    yf = lowpass(tau - g, pre.cutoff_rad_s, rec.period_s, pre.order)
    dq, ddq = derivatives(qf, rec.period_s)
    idx = window_rows(rec.windows[0], pre, rec.period_s)
    return idx * rec.period_s, dq[idx], ddq[idx], yf[idx]


def identify_inertia(
    rec: Recording,
    arm: str,
    gravity: tuple[float, float, float],
    pre: Preprocess = Preprocess(),
    min_r2: float = MIN_INERTIA_R2,
) -> tuple[dict[str, float], list[Fit]]:
    """J1 (from 'inertia_j1') or J2, J3 (from 'inertia_j23') [kg m^2] by least squares.

    ``gravity`` (gc1, gc2, gc3) [N m], identified beforehand, is subtracted from the torques.
    ``min_r2``: the share of the torque's variance the fit must explain, else ``ValueError``
    (0 accepts any fit: to look at what a model without a term for some torque makes of it).
    """
    hint = f"raise InertiaExperiment.accel_rad_s2 or duration_s ('{rec.name}')"
    check_saturation(rec, arm, "lower InertiaExperiment.accel_rad_s2")
    if not rec.excited:
        raise ValueError(f"inertia: recording '{rec.name}' excites no motor; use inertia_plans()")
    t, dq, ddq, tg = _regression_rows(rec, arm, pre, gravity)
    one = np.ones_like(t)
    out, fits = {}, []
    for m in rec.excited:
        rms = float(np.sqrt(np.mean((ddq[:, m] - ddq[:, m].mean()) ** 2)))
        if rms < 0.5:
            raise ValueError(
                f"inertia: motor {m + 1}'s acceleration in '{rec.name}' is only {rms:.3g} rad/s^2 RMS (need 0.5): "
                f"the signal does not excite the inertia; {hint}"
            )
        if m == 0:
            phi, names = np.stack([ddq[:, 0], dq[:, 0], one], axis=1), ("ddq1", "dq1", "1")
        else:
            other = 2 if m == 1 else 1
            phi, names = np.stack([ddq[:, m], ddq[:, other], one], axis=1), (f"ddq{m + 1}", f"ddq{other + 1}", "1")
        y = tg[:, m]
        p = lstsq(phi, y, names, f"inertia J{m + 1}", hint)
        fit = Fit(f"inertia tau{m + 1}", t, y - p[2], phi[:, :2] @ p[:2], {f"J{m + 1}_kg_m2": float(p[0])})
        if 1 - fit.rel_residual**2 < min_r2:
            raise ValueError(
                f"inertia: the model explains only {1 - fit.rel_residual**2:.0%} of motor {m + 1}'s torque in "
                f"'{rec.name}' (need {min_r2:.0%}): the excitation is too weak against disturbances; {hint}"
            )
        out[f"J{m + 1}"] = float(p[0])
        fits.append(fit)
    return out, fits


@dataclass(frozen=True, eq=False)
class Identification:
    """Identified parameters of both arms, with every fit (arm -> list of ``Fit``)."""

    master: ArmParams
    slave: ArmParams
    fits: dict[str, list[Fit]]
    preprocess: Preprocess

    def arm(self, arm: str) -> ArmParams:
        if arm not in ARMS:
            raise ValueError(f"arm = {arm!r}; allowed: {ARMS}")
        return self.master if arm == "master" else self.slave


def _by_kind(recs: Sequence[Recording], kind: str) -> list[Recording]:
    out = [r for r in recs if r.kind == kind]
    if not out:
        raise ValueError(f"no '{kind}' recording among {[r.name for r in recs]}: run the full campaign")
    return out


def identify_arm(
    recs: Sequence[Recording],
    arm: str,
    pre: Preprocess = Preprocess(),
    base: ArmParams = SYSID_GUESS,
    min_inertia_r2: float = MIN_INERTIA_R2,
) -> tuple[ArmParams, list[Fit]]:
    """All of Table II's parameters of one arm, from a campaign's recordings.

    Kinematics, joint ranges and motor limits (data-sheet values) are taken from ``base``;
    ``min_inertia_r2``: see ``identify_inertia``'s ``min_r2``.
    """
    gravity, fits = identify_gravity(_by_kind(recs, "gravity"), arm)
    d, fit_d = identify_friction(_by_kind(recs, "friction"), arm)
    fits.append(fit_d)
    j = {}
    for rec in _by_kind(recs, "inertia"):
        est, f = identify_inertia(rec, arm, gravity, pre, min_inertia_r2)
        j |= est
        fits += f
    missing = [k for k in ("J1", "J2", "J3") if k not in j]
    if missing:
        raise ValueError(f"inertia: no recording excites {missing}; use inertia_plans()")
    params = base.with_(
        j_kg_m2=(j["J1"], j["J2"], j["J3"]), d_nms_rad=d, gc1_nm=gravity[0], gc2_nm=gravity[1], gc3_nm=gravity[2]
    )
    return params, fits


def identify_pair(
    recs: Sequence[Recording], pre: Preprocess = Preprocess(), min_inertia_r2: float = MIN_INERTIA_R2
) -> Identification:
    """Identify master and slave from the same recordings (both arms ran every plan).

    ``min_inertia_r2``: see ``identify_inertia``'s ``min_r2`` (0: keep a fit however poor).
    """
    out, fits = {}, {}
    for arm in ARMS:
        out[arm], fits[arm] = identify_arm(recs, arm, pre, min_inertia_r2=min_inertia_r2)
    return Identification(out["master"], out["slave"], fits, pre)
