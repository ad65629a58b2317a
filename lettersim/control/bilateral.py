"""Four-channel bilateral control (eqs. 1-4) with DOB-based acceleration control.

    tau_ref_s = J/2 (Kp + Kd s)(theta_m - theta_s) - Kf/2 (tau_res_m + tau_res_s)   (eq. 3)
    tau_ref_m = J/2 (Kp + Kd s)(theta_s - theta_m) - Kf/2 (tau_res_s + tau_res_m)   (eq. 4)
    tau_cmd   = tau_ref + tau_dis_hat                                              (DOB)

The sum of the two laws drives tau_res_m + tau_res_s to zero (action and reaction, eq. 2),
their difference drives theta_m - theta_s to zero (eq. 1). ``SlaveController`` is the same
slave law with the master's (theta, dtheta, tau_res) replaced by a reference stream: the
autonomous mode, where a learned model plays the master.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.checks import Diverged, check_cutoff
from lettersim.control.filters import PseudoDerivative
from lettersim.control.observers import (
    DisturbanceObserver,
    ReactionForceObserver,
    _coefficients,
    _stack,
    friction_gravity,
)
from lettersim.params import Gains, Timing

__all__ = [
    "ArmEstimator",
    "ArmState",
    "BilateralController",
    "ControlDiverged",
    "SlaveController",
    "common_inertia",
    "four_channel_law",
]

MAX_DTHETA_RAD_S = 6.0  # writing stays below 1 rad/s, a quick flick below 5: beyond, the loop is unstable


class ControlDiverged(Diverged):
    """The estimated joint speed left the plausible range: the loop is unstable (in ``world``, at ``t_s``)."""


@dataclass(frozen=True)
class ArmState:
    """What the controller knows about one arm (or k stacked arms) at one instant, (N, 3k)."""

    theta: np.ndarray  # encoder angles [rad]
    dtheta: np.ndarray  # pseudo-derivative velocity [rad/s]
    tau_res: np.ndarray  # RFOB reaction torque [N m]


class ArmEstimator:
    """Pseudo-derivative, DOB and RFOB of k stacked arms, batched over ``n`` worlds: (n, 3k)."""

    def __init__(self, params, gains: Gains, timing: Timing, n: int, j_nominal=None) -> None:
        dt = timing.control_period_s
        for name in ("g_pd_rad_s", "g_dob_rad_s", "g_rfob_rad_s"):
            check_cutoff(name, getattr(gains, name), dt)
        arms = _stack(params)
        self.params = arms
        self.coeffs = _coefficients(arms)  # friction and gravity per arm, eqs. 5-7 (read by control.fused)
        width = 3 * len(arms)
        self.tau_max = np.concatenate([p.tau_max_nm for p in arms])
        self.pd = PseudoDerivative(gains.g_pd_rad_s, dt, (n, width))
        self.dob = DisturbanceObserver(arms, gains.g_dob_rad_s, dt, n, j_nominal)
        # with equal cut-offs the RFOB's disturbance estimate is the DOB's: compute it once
        self._shared = gains.g_rfob_rad_s == gains.g_dob_rad_s
        self.rfob = None if self._shared else ReactionForceObserver(arms, gains.g_rfob_rad_s, dt, n, j_nominal)
        self.tau_cmd = np.zeros((n, width))

    def reset(self, theta0: np.ndarray, tau_cmd0: np.ndarray) -> None:
        """At rest at ``theta0``, held by ``tau_cmd0`` (e.g. the gravity torques)."""
        zero = np.zeros_like(theta0)
        self.pd.reset(theta0, zero)
        self.dob.reset(tau_cmd0, zero)
        if self.rfob is not None:
            self.rfob.reset(tau_cmd0, zero)
        self.tau_cmd = np.array(tau_cmd0, dtype=float)

    def sense(self, theta: np.ndarray) -> ArmState:
        """Velocity and reaction torque from this sample and the last applied torque."""
        dtheta = self.pd.step(theta)
        tau_dis = self.dob.step(self.tau_cmd, dtheta)
        if self.rfob is not None:
            tau_dis = self.rfob.step(self.tau_cmd, dtheta)
        tau_res = tau_dis - friction_gravity(theta, dtheta, self.coeffs)
        return ArmState(theta, dtheta, tau_res)

    def actuate(self, tau_ref: np.ndarray) -> np.ndarray:
        """tau_cmd = tau_ref + tau_dis_hat, saturated at the motor limits (as the motor will)."""
        tau_cmd = tau_ref + self.dob.tau_dis
        np.minimum(tau_cmd, self.tau_max, out=tau_cmd)
        np.maximum(tau_cmd, -self.tau_max, out=tau_cmd)
        self.tau_cmd = tau_cmd
        return tau_cmd


def _check_speed(dtheta: np.ndarray, gains: Gains, t_s: float, who: str) -> None:
    if not np.abs(dtheta).max() <= MAX_DTHETA_RAD_S:  # NaN fails too
        world = int(np.argmax(np.nan_to_num(np.abs(dtheta), nan=np.inf).max(axis=1)))
        raise ControlDiverged(
            f"{who} loop diverged in world {world} at t = {t_s:.3f} s (|dtheta| > {MAX_DTHETA_RAD_S} rad/s) "
            f"with gains Kp = {gains.kp}, Kd = {gains.kd}, Kf = {gains.kf}, g_DOB = {gains.g_dob_rad_s}, "
            f"g_RFOB = {gains.g_rfob_rad_s} rad/s: lower the gains (Table I: Kp 121, Kd 22, Kf 1)",
            world,
            float(t_s),
        )


def common_inertia(master, slave) -> np.ndarray:
    """The one J of eqs. 3-4: the mean of the two arms' (identified) inertias, shape (3,).

    With the DOB, each arm then behaves as this same inertia, so the force channel (common
    to both laws) accelerates both arms alike instead of pulling them apart.
    """
    return (master.j + slave.j) / 2


def four_channel_law(
    theta_m: np.ndarray,
    theta_s: np.ndarray,
    dtheta_m: np.ndarray,
    dtheta_s: np.ndarray,
    tau_res_m: np.ndarray,
    tau_res_s: np.ndarray,
    j_nominal: np.ndarray,
    gains: Gains = Gains(),
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 3-4 on (N, 3) states: (tau_ref_m, tau_ref_s) [N m], before the DOB adds its estimate.

    The reference the course's build-it-yourself exercise is checked against; ``BilateralController``
    computes the same law in place (no allocation per step).
    """
    pos = gains.kp * (theta_m - theta_s) + gains.kd * (dtheta_m - dtheta_s)
    force = 0.5 * gains.kf * (tau_res_m + tau_res_s)
    half_j = np.asarray(j_nominal) / 2
    return -half_j * pos - force, half_j * pos - force


class BilateralController:
    """The four-channel law for ``n`` master/slave pairs; ``step`` once per control period."""

    def __init__(self, master, slave, gains: Gains = Gains(), timing: Timing = Timing(), n: int = 1) -> None:
        self.gains, self.timing, self.n = gains, timing, n
        self.j_nominal = common_inertia(master, slave)
        # master and slave stacked: (n, 6) arrays, one numpy call serves both arms
        self.est = ArmEstimator([master, slave], gains, timing, n, np.tile(self.j_nominal, 2))
        self._j2 = self.j_nominal / 2
        self._tau_ref = np.zeros((n, 6))
        self.steps = 0

    def reset(self, theta_m: np.ndarray, theta_s: np.ndarray, tau_m0: np.ndarray, tau_s0: np.ndarray) -> None:
        self.est.reset(np.concatenate([theta_m, theta_s], axis=1), np.concatenate([tau_m0, tau_s0], axis=1))
        self.steps = 0

    def step6(self, theta: np.ndarray) -> tuple[np.ndarray, ArmState]:
        """Encoder angles (N, 6) [master | slave] -> (tau_cmd (N, 6), state of both arms)."""
        g = self.gains
        st = self.est.sense(theta)
        self.steps += 1
        _check_speed(st.dtheta, g, self.steps * self.timing.control_period_s, "bilateral")
        th, dth, res = st.theta, st.dtheta, st.tau_res
        # (Kp + Kd s)(theta_m - theta_s), and half the sum of the reaction torques
        pos = g.kp * (th[:, :3] - th[:, 3:]) + g.kd * (dth[:, :3] - dth[:, 3:])
        force = 0.5 * g.kf * (res[:, :3] + res[:, 3:])
        ref = self._tau_ref
        np.multiply(pos, self._j2, out=ref[:, 3:])
        np.negative(ref[:, 3:], out=ref[:, :3])
        ref[:, :3] -= force
        ref[:, 3:] -= force
        return self.est.actuate(ref), st

    def step(self, theta_m: np.ndarray, theta_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, ArmState, ArmState]:
        """Encoder angles (N, 3) each -> (tau_cmd_m, tau_cmd_s, master state, slave state)."""
        tau, st = self.step6(np.concatenate([theta_m, theta_s], axis=1))
        sm = ArmState(st.theta[:, :3], st.dtheta[:, :3], st.tau_res[:, :3])
        ss = ArmState(st.theta[:, 3:], st.dtheta[:, 3:], st.tau_res[:, 3:])
        return tau[:, :3], tau[:, 3:], sm, ss


class SlaveController:
    """The slave half of eq. 3, following a reference (theta, dtheta, tau_res) stream."""

    def __init__(self, slave, gains: Gains = Gains(), timing: Timing = Timing(), n: int = 1, j_nominal=None) -> None:
        """``j_nominal``: the inertia of the teleoperation law (``common_inertia``); the slave's own J by default."""
        self.gains, self.timing, self.n = gains, timing, n
        self.j_nominal = slave.j if j_nominal is None else np.asarray(j_nominal, dtype=float)
        self.s = ArmEstimator(slave, gains, timing, n, self.j_nominal)
        self.js2 = self.j_nominal / 2  # J_n / 2, eq. 3's position gain factor (read by control.fused)
        self.steps = 0

    def reset(self, theta_s: np.ndarray, tau_s0: np.ndarray) -> None:
        self.s.reset(theta_s, tau_s0)
        self.steps = 0

    def sense(self, theta_s: np.ndarray) -> ArmState:
        """The slave's state from its encoders (N, 3): what a policy reads."""
        ss = self.s.sense(theta_s)
        self.steps += 1
        _check_speed(ss.dtheta, self.gains, self.steps * self.timing.control_period_s, "slave")
        return ss

    def act(self, ss: ArmState, reference: np.ndarray) -> np.ndarray:
        """Eq. 3 with the master replaced by ``reference`` (N, 9) = (theta, dtheta, tau_res)."""
        g = self.gains
        pos = g.kp * (reference[:, :3] - ss.theta) + g.kd * (reference[:, 3:6] - ss.dtheta)
        return self.s.actuate(self.js2 * pos - 0.5 * g.kf * (reference[:, 6:] + ss.tau_res))

    def step(
        self, theta_s: np.ndarray, theta_ref: np.ndarray, dtheta_ref: np.ndarray, tau_ref: np.ndarray
    ) -> tuple[np.ndarray, ArmState]:
        """Slave encoders and the reference master stream, (N, 3) each -> (tau_cmd_s, slave state)."""
        ss = self.sense(theta_s)
        return self.act(ss, np.concatenate([theta_ref, dtheta_ref, tau_ref], axis=1)), ss
