"""How much of a run's pose lies outside the range of the training data, and how high it lifts the pen.

The models see the slave's angles scaled by their training data's range (min-max); a pose outside it
asks the network to extrapolate. A sample counts as outside where any joint lies beyond the range by
more than ``MARGIN`` of that joint's span.
"""

from __future__ import annotations

import numpy as np

from lettersim.params import TRUE_SLAVE, height_at_tip_mm
from lettersim.sim.kinematics import forward_kinematics

MARGIN = 0.05  # of a joint's training span: closer to the range's edge than this is not counted as outside


def _as_poses(theta, lo, hi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    theta = np.asarray(theta, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if theta.ndim != 2 or lo.shape != (theta.shape[1],) or hi.shape != lo.shape:
        raise ValueError(f"theta of shape {theta.shape} needs (T, J) with lo and hi of shape (J,), got {lo.shape}")
    if not np.all(hi > lo):
        raise ValueError(f"the training range must have hi > lo per joint, got lo {lo} and hi {hi} [rad]")
    return theta, lo, hi


def pose_range(theta) -> tuple[np.ndarray, np.ndarray]:
    """Per joint the min and max [rad] of ``theta`` (..., J): the range a min-max normaliser learns."""
    flat = np.asarray(theta, dtype=float).reshape(-1, np.shape(theta)[-1])
    return flat.min(axis=0), flat.max(axis=0)


def _outside(theta, lo, hi, margin: float) -> np.ndarray:
    """(T, J): where a joint of ``theta`` lies outside [lo, hi] by more than ``margin`` of its span."""
    theta, lo, hi = _as_poses(theta, lo, hi)
    pad = margin * (hi - lo)
    return (theta < lo - pad) | (theta > hi + pad)


def outside_per_joint(theta, lo, hi, margin: float = MARGIN) -> np.ndarray:
    """(J,) share of the samples of ``theta`` (T, J) [rad] whose joint lies outside [lo, hi] by more than
    ``margin`` of its span."""
    return _outside(theta, lo, hi, margin).mean(axis=0)


def share_outside(theta, lo, hi, margin: float = MARGIN) -> float:
    """Share of the samples of ``theta`` (T, J) [rad] with any joint outside [lo, hi] by more than
    ``margin`` of its span."""
    return float(np.any(_outside(theta, lo, hi, margin), axis=1).mean())


def excursion(theta, lo, hi) -> np.ndarray:
    """(J,) how far each joint of ``theta`` (T, J) goes beyond [lo, hi] at most, as a share of its span
    (negative: it stays that far inside)."""
    theta, lo, hi = _as_poses(theta, lo, hi)
    return np.max(np.maximum(lo - theta, theta - hi), axis=0) / (hi - lo)


def pen_lift_mm(theta, height_mm: float, params=TRUE_SLAVE) -> np.ndarray:
    """(T,) how far the pen tip stands above the paper at ``height_mm`` [mm] for slave angles ``theta``
    (T, 3) [rad] (forward kinematics with ``params``, the slave's design values by default); 0 in
    contact (the paper stops the pen, up to its small press into it)."""
    z_m = forward_kinematics(np.asarray(theta, dtype=float), params)[:, 2]
    return height_at_tip_mm(z_m) - height_mm
