"""Argument checkers shared by every layer: each raises ``ValueError`` naming the allowed range; and
``Diverged``, the error of a run that left its plausible range."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Diverged", "check_cutoff", "check_range", "check_size", "from_preset", "period_steps"]


class Diverged(RuntimeError):
    """A batched run left its plausible range; ``world`` and ``t_s`` name where and when (None: unknown)."""

    def __init__(self, message: str, world: int | None = None, t_s: float | None = None) -> None:
        super().__init__(message)
        self.world, self.t_s = world, t_s


def check_range(name: str, value: float, lo: float, hi: float, unit: str) -> None:
    """Raise ``ValueError`` unless ``lo <= value <= hi`` (and finite)."""
    if not (np.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{name} = {value!r} {unit} is out of range; allowed: [{lo}, {hi}] {unit}")


def check_size(name: str, value: int, lo: int, hi: int) -> None:
    """Raise ``ValueError`` unless ``value`` is an int in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{name} = {value!r} is out of range; allowed: whole numbers in [{lo}, {hi}]")


def from_preset(name: str, value, config_type: type, presets: dict):
    """``value`` itself if it is a ``config_type``, else the preset of that name in ``presets``;
    ``ValueError`` naming the allowed presets otherwise."""
    if isinstance(value, config_type):
        return value
    if value not in presets:
        raise ValueError(f"{name} = {value!r}; allowed: a {config_type.__name__} or one of {sorted(presets)}")
    return presets[value]


def check_cutoff(name: str, cutoff_rad_s: float, period_s: float) -> None:
    """Raise ``ValueError`` unless 0 < cutoff < pi / period (below Nyquist)."""
    if not (np.isfinite(period_s) and period_s > 0):
        raise ValueError(f"period_s = {period_s!r} s must be positive")
    nyquist = math.pi / period_s
    if not (np.isfinite(cutoff_rad_s) and 0 < cutoff_rad_s < nyquist):
        raise ValueError(
            f"{name} = {cutoff_rad_s!r} rad/s is out of range for a {period_s * 1e3:g} ms period; "
            f"allowed: (0, {nyquist:.4g}) rad/s (below Nyquist, pi / T)"
        )


def period_steps(name: str, period_s: float, model_period_s: float, max_s: float = 60.0) -> int:
    """The period in model steps; ``ValueError`` unless a whole multiple of ``model_period_s``."""
    ok = isinstance(period_s, int | float) and math.isfinite(period_s) and 0 < period_s <= max_s
    ratio = period_s / model_period_s if ok else float("nan")
    if not (ok and round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-6):
        raise ValueError(
            f"{name} = {period_s!r} s must be a whole multiple of the {model_period_s:g} s model period; "
            f"allowed: {model_period_s:g}, {2 * model_period_s:g}, ... up to {max_s:g} s"
        )
    return int(round(ratio))
