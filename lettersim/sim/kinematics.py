"""Kinematics of a Touch-like arm, in the device's own joint angles.

theta1 is the base yaw, theta2 the upper arm's elevation above horizontal, theta3 the
forearm's own angle from hanging straight down (positive reaching forward), as the
Touch reports it through its parallel linkage. All functions broadcast over a leading
batch axis: ``theta`` has shape (..., 3) in rad, positions are in m in the arm's base
frame (x forward, z up, origin on the yaw axis at shoulder height).
"""

from __future__ import annotations

import numpy as np

from lettersim.params import ArmParams

__all__ = ["forward_kinematics", "inverse_kinematics", "tip_jacobian"]


def _reach(params: ArmParams) -> tuple[float, float]:
    return params.upper_arm_m, params.forearm_m + params.stylus_m


def forward_kinematics(theta: np.ndarray, params: ArmParams) -> np.ndarray:
    """Stylus tip position, shape (..., 3) [m], for joint angles ``theta`` (..., 3) [rad]."""
    theta = np.asarray(theta, dtype=float)
    l1, lf = _reach(params)
    t1, t2, t3 = theta[..., 0], theta[..., 1], theta[..., 2]
    r = l1 * np.cos(t2) + lf * np.sin(t3)
    z = l1 * np.sin(t2) - lf * np.cos(t3)
    return np.stack([r * np.cos(t1), r * np.sin(t1), z], axis=-1)


def tip_jacobian(theta: np.ndarray, params: ArmParams) -> np.ndarray:
    """d(tip position)/d(theta), shape (..., 3, 3) [m/rad]: rows x, y, z; columns theta1..3."""
    theta = np.asarray(theta, dtype=float)
    l1, lf = _reach(params)
    t1, t2, t3 = theta[..., 0], theta[..., 1], theta[..., 2]
    r = l1 * np.cos(t2) + lf * np.sin(t3)
    c1, s1 = np.cos(t1), np.sin(t1)
    dr2, dr3 = -l1 * np.sin(t2), lf * np.cos(t3)
    jac = np.zeros(theta.shape[:-1] + (3, 3))
    jac[..., 0, 0], jac[..., 0, 1], jac[..., 0, 2] = -r * s1, dr2 * c1, dr3 * c1
    jac[..., 1, 0], jac[..., 1, 1], jac[..., 1, 2] = r * c1, dr2 * s1, dr3 * s1
    jac[..., 2, 1], jac[..., 2, 2] = l1 * np.cos(t2), lf * np.sin(t3)
    return jac


def inverse_kinematics(tip: np.ndarray, params: ArmParams, check_limits: bool = True) -> np.ndarray:
    """Joint angles (..., 3) [rad] that put the stylus tip at ``tip`` (..., 3) [m], elbow up.

    Raises ``ValueError`` naming the point if it is out of reach or (with ``check_limits``)
    needs an angle outside the joint ranges.
    """
    tip = np.asarray(tip, dtype=float)
    if tip.shape[-1:] != (3,):
        raise ValueError(f"tip must have shape (..., 3) in m, got {tip.shape}")
    l1, lf = _reach(params)
    t1 = np.arctan2(tip[..., 1], tip[..., 0])
    r = np.hypot(tip[..., 0], tip[..., 1])
    z = tip[..., 2]
    d = np.hypot(r, z)
    cos_a = (l1**2 + d**2 - lf**2) / (2 * l1 * np.maximum(d, 1e-12))
    bad = (np.abs(cos_a) > 1) | (d > l1 + lf) | (d < abs(l1 - lf))
    if np.any(bad):
        where = tip[bad][0] if tip.ndim > 1 else tip
        raise ValueError(
            f"stylus tip {np.round(where * 1e3, 1).tolist()} mm is out of reach: the distance from "
            f"the shoulder must lie in [{abs(l1 - lf) * 1e3:.0f}, {(l1 + lf) * 1e3:.0f}] mm"
        )
    t2 = np.arctan2(z, r) + np.arccos(np.clip(cos_a, -1, 1))
    ex, ez = l1 * np.cos(t2), l1 * np.sin(t2)
    t3 = np.arctan2(r - ex, ez - z)
    theta = np.stack([t1, t2, t3], axis=-1)
    if check_limits:
        lo, hi = np.asarray(params.theta_min_rad), np.asarray(params.theta_max_rad)
        out = (theta < lo) | (theta > hi)
        if np.any(out):
            idx = np.argwhere(out)[0]
            joint = int(idx[-1])
            val = float(theta[tuple(idx)])
            raise ValueError(
                f"reaching {np.round(tip[tuple(idx[:-1])] * 1e3, 1).tolist()} mm needs theta{joint + 1} = "
                f"{val:.3f} rad, outside the joint range [{lo[joint]}, {hi[joint]}] rad"
            )
    return theta
