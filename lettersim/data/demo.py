"""A demonstration: one trial's 1 kHz log of both arms, the paper and the ink."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lettersim.data.preprocess import resample
from lettersim.params import INK_THRESHOLD_N

__all__ = ["CHANNELS", "Demo"]

# the per-step arrays of a Demo, with their units
CHANNELS = {
    "theta_m": "rad",
    "dtheta_m": "rad/s",
    "tau_res_m": "N m",
    "theta_s": "rad",
    "dtheta_s": "rad/s",
    "tau_res_s": "N m",
    "tau_cmd_m": "N m",
    "tau_cmd_s": "N m",
    "f_hand_m": "N",
    "f_contact_n": "N",
    "pen_xy_mm": "mm",
}


@dataclass(frozen=True, eq=False)
class Demo:
    """One trial. Arrays are (T, 3) unless noted; row k is time k * period_s.

    theta/dtheta/tau_res are what the controller saw (encoder angles, pseudo-derivative, RFOB);
    f_contact_n (T,) is the true pen force and pen_xy_mm (T, 2) the true pen position on the
    paper, both for evaluation only. reference_strokes_mm (S, 2, 2) is what the operator meant.
    """

    period_s: float
    paper_height_mm: float
    theta_m: np.ndarray
    dtheta_m: np.ndarray
    tau_res_m: np.ndarray
    theta_s: np.ndarray
    dtheta_s: np.ndarray
    tau_res_s: np.ndarray
    tau_cmd_m: np.ndarray
    tau_cmd_s: np.ndarray
    f_hand_m: np.ndarray
    f_contact_n: np.ndarray
    pen_xy_mm: np.ndarray
    reference_strokes_mm: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.theta_m)
        for name in CHANNELS:
            arr = np.asarray(getattr(self, name))
            if len(arr) != n:
                raise ValueError(f"Demo.{name} has {len(arr)} rows, theta_m has {n}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.theta_m)

    @property
    def t_s(self) -> np.ndarray:
        return np.arange(len(self)) * self.period_s

    @property
    def duration_s(self) -> float:
        return len(self) * self.period_s

    @property
    def ink_mask(self) -> np.ndarray:
        """(T,) where the pen left ink (normal force above the ink threshold)."""
        return self.f_contact_n > INK_THRESHOLD_N

    @property
    def ink_xy_mm(self) -> np.ndarray:
        return self.pen_xy_mm[self.ink_mask]

    def resample(self, period_s: float) -> Demo:
        """The same trial every ``period_s`` [s], anti-aliased (see ``data.preprocess.resample``)."""
        if period_s < self.period_s:
            raise ValueError(f"period_s = {period_s} s: can only resample to periods >= {self.period_s} s")
        arrays = {name: resample(getattr(self, name), self.period_s, period_s) for name in CHANNELS}
        return Demo(
            period_s=period_s,
            paper_height_mm=self.paper_height_mm,
            reference_strokes_mm=self.reference_strokes_mm,
            meta=dict(self.meta),
            **arrays,
        )
