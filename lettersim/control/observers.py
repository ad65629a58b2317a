"""Disturbance observer (DOB) and reaction force observer (RFOB), batched over worlds.

With nominal inertia J_n and the pseudo-derivative velocity dtheta:
    tau_dis_hat = LPF_g( tau_cmd + J_n g dtheta ) - J_n g dtheta          (DOB)
    tau_res     = tau_dis_hat - D dtheta1 - gravity terms of eqs. 5-7     (RFOB)
The RFOB uses the ``ArmParams`` it is given (nominal or identified), never MuJoCo's own
dynamics. Sign: tau_res is the reaction torque, minus the external torque on the arm.

Several arms can be stacked along the last axis (shape (N, 3k), k arms' joints in a row):
pass a sequence of ``ArmParams``; one call then serves a master and its slave.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lettersim.control.filters import LowPass
from lettersim.params import CONTROL_PERIOD_S, ArmParams
from lettersim.sim.kinematics import tip_jacobian

__all__ = ["DisturbanceObserver", "ReactionForceObserver", "friction_gravity", "tip_force_estimate"]


def _stack(params: ArmParams | Sequence[ArmParams]) -> list[ArmParams]:
    return [params] if isinstance(params, ArmParams) else list(params)


def _coefficients(params) -> np.ndarray:
    """(k, 4) rows of (D, gc1, gc2, gc3) for k stacked arms."""
    return np.array([[p.d_nms_rad, p.gc1_nm, p.gc2_nm, p.gc3_nm] for p in _stack(params)])


def friction_gravity(theta: np.ndarray, dtheta: np.ndarray, params) -> np.ndarray:
    """What eqs. 5-7 subtract: (D dtheta1, gc1 cos th2 + gc2 sin th3, gc3 sin th3) per arm.

    theta, dtheta: (..., 3k) for k arms stacked; params: one ``ArmParams``, k of them, or
    their (k, 4) coefficient rows from ``_coefficients`` (the fast path).
    """
    c = params if isinstance(params, np.ndarray) else _coefficients(params)
    k = len(c)
    th = theta.reshape(theta.shape[:-1] + (k, 3))
    s3 = np.sin(th[..., 2])
    out = np.empty(th.shape)
    out[..., 0] = c[:, 0] * dtheta.reshape(th.shape)[..., 0]
    out[..., 1] = c[:, 1] * np.cos(th[..., 1]) + c[:, 2] * s3
    out[..., 2] = c[:, 3] * s3
    return out.reshape(theta.shape)


class DisturbanceObserver:
    """tau_dis_hat for ``n`` worlds, shape (n, 3k), cut-off ``cutoff_rad_s``, period ``period_s``.

    ``j_nominal`` (3k,) overrides the arms' own inertias (see ``bilateral.common_inertia``).
    """

    def __init__(
        self,
        params,
        cutoff_rad_s: float = 40.0,
        period_s: float = CONTROL_PERIOD_S,
        n: int = 1,
        j_nominal: np.ndarray | None = None,
    ) -> None:
        self.params = params
        arms = _stack(params)
        self.cutoff_rad_s = cutoff_rad_s
        own = np.concatenate([p.j for p in arms])
        self.j_nominal = own if j_nominal is None else np.asarray(j_nominal, dtype=float)
        if self.j_nominal.shape != own.shape:
            raise ValueError(f"j_nominal must have shape {own.shape} in kg m^2, got {self.j_nominal.shape}")
        self.jg = self.j_nominal * cutoff_rad_s  # J_n g, shape (3k,): the observer's gain (read by control.fused)
        self.lpf = LowPass(cutoff_rad_s, period_s, (n, 3 * len(arms)))  # its low-pass state u, y (control.fused)
        self.tau_dis = np.zeros((n, 3 * len(arms)))

    def reset(self, tau_cmd0: np.ndarray, dtheta0: np.ndarray) -> None:
        """Start in steady state with the arm held by ``tau_cmd0`` at velocity ``dtheta0``."""
        u0 = tau_cmd0 + self.jg * dtheta0
        self.lpf.reset(u0)
        self.tau_dis = u0 - self.jg * dtheta0

    def step(self, tau_cmd: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        """Feed the torque applied in the last period and the current velocity; return tau_dis_hat."""
        jgd = self.jg * dtheta
        self.tau_dis = self.lpf.step(tau_cmd + jgd) - jgd
        return self.tau_dis


class ReactionForceObserver(DisturbanceObserver):
    """tau_res = DOB estimate minus friction and gravity by eqs. 5-7 (shape (n, 3k))."""

    def step_res(self, tau_cmd: np.ndarray, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        return self.step(tau_cmd, dtheta) - friction_gravity(theta, dtheta, self.params)


def tip_force_estimate(theta: np.ndarray, tau_res: np.ndarray, params: ArmParams) -> np.ndarray:
    """The force the environment exerts on one arm's stylus tip, from the RFOB, (..., 3) [N].

    tau_res is in motor coordinates (motor 3 drives the elbow, theta3 is the forearm's own
    angle), so the tip Jacobian is taken in those: d/dq2 = d/dtheta2 + d/dtheta3. The
    environment's torque is -tau_res, hence F = -J_q^-T tau_res.
    """
    jac = tip_jacobian(theta, params)  # d tip / d theta, (..., 3, 3)
    jq = jac.copy()
    jq[..., :, 1] += jac[..., :, 2]
    return -np.linalg.solve(np.swapaxes(jq, -1, -2), tau_res[..., None])[..., 0]
