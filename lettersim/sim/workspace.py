"""Which joint angles writing on the sheet needs, at each paper height."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.params import TRUE_SLAVE, ArmParams, tip_z_m
from lettersim.sim.kinematics import inverse_kinematics
from lettersim.sim.touch import PAPER_HALF_MM, PairLayout

__all__ = ["Workspace", "workspace"]


@dataclass(frozen=True)
class Workspace:
    """Joint angles over a grid on the sheet, per height.

    heights_mm: (H,); theta_rad: (H, G, 3) for the G grid points (NaN where out of reach);
    reachable: (H, G) boolean, within reach *and* within the joint ranges.
    """

    heights_mm: np.ndarray
    grid_xy_mm: np.ndarray
    theta_rad: np.ndarray
    reachable: np.ndarray
    params: ArmParams

    @property
    def fraction_reachable(self) -> np.ndarray:
        """Share of the sheet the pen can reach, per height, shape (H,)."""
        return self.reachable.mean(axis=1)


def workspace(
    heights_mm=np.arange(0.0, 111.0, 10.0),
    params: ArmParams = TRUE_SLAVE,
    layout: PairLayout = PairLayout(),
    n_grid: int = 19,
    margin_mm: float = 5.0,
) -> Workspace:
    """Inverse kinematics over an ``n_grid`` x ``n_grid`` grid on the sheet (``margin_mm`` in)."""
    heights = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    side = np.linspace(-PAPER_HALF_MM + margin_mm, PAPER_HALF_MM - margin_mm, n_grid)
    gx, gy = np.meshgrid(side, side)
    grid = np.stack([gx.ravel(), gy.ravel()], axis=1)
    lo, hi = np.array(params.theta_min_rad), np.array(params.theta_max_rad)
    theta = np.full((len(heights), len(grid), 3), np.nan)
    for i, h in enumerate(heights):
        for k, (px, py) in enumerate(grid):
            # paper x is to the right (-y in the arm's frame), paper y is forward (+x)
            tip = np.array([layout.paper_forward_m + py * 1e-3, -px * 1e-3, tip_z_m(h)])
            try:
                theta[i, k] = inverse_kinematics(tip, params, check_limits=False)
            except ValueError:
                pass
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(theta).all(axis=2) & (theta >= lo).all(axis=2) & (theta <= hi).all(axis=2)
    return Workspace(heights, grid, theta, ok, params)
