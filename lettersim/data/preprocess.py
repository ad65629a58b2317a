"""Pre-processing for the models: resampling, the MD band split, min-max normalisation.

- ``resample``: anti-aliased (a zero-phase polyphase FIR, scipy.signal.resample_poly) from
  the 1 ms log to the model's period (20 ms) or the long period (400 ms).
- ``band_split``: LPF_LOW at g_LOW = pi / st_d (eq. 10; 7.85 rad/s for st_d = 400 ms); the low
  band is the filtered signal, the high band the rest, so they sum back to the signal exactly.
  ``zero_phase=True`` (filtfilt) for offline training data: no lag between the bands and the
  targets. ``zero_phase=False`` (a causal first-order filter) is what can run online, sample
  by sample, in the closed loop; the MD model uses the causal split in both, so that training
  sees what execution will (a choice the paper leaves open).
- ``MinMax``: eqs. 8-9, fitted on training data only, stored with a checkpoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy import signal

from lettersim.checks import check_cutoff
from lettersim.control.filters import lowpass_coeffs

__all__ = ["MinMax", "band_split", "g_low_rad_s", "resample", "subsample"]


def g_low_rad_s(long_period_s: float) -> float:
    """Eq. 10: the cut-off of LPF_LOW for a resampled period st_d [rad/s]."""
    if not long_period_s > 0:
        raise ValueError(f"long_period_s = {long_period_s!r} s must be positive")
    return math.pi / long_period_s


def resample(x: np.ndarray, period_s: float, new_period_s: float, axis: int = 0) -> np.ndarray:
    """Resample ``x`` sampled every ``period_s`` to ``new_period_s`` [s], with anti-aliasing."""
    if not (period_s > 0 and new_period_s > 0):
        raise ValueError(f"periods must be positive, got {period_s!r} s and {new_period_s!r} s")
    ratio = Fraction(new_period_s / period_s).limit_denominator(1000)
    if abs(float(ratio) - new_period_s / period_s) > 1e-9:
        raise ValueError(f"new_period_s / period_s = {new_period_s / period_s} is not a simple ratio")
    if ratio == 1:
        return np.array(x, copy=True)
    up, down = ratio.denominator, ratio.numerator
    return signal.resample_poly(np.asarray(x, dtype=float), up, down, axis=axis, padtype="line")


def subsample(x: np.ndarray, period_s: float, new_period_s: float, axis: int = 0) -> np.ndarray:
    """Keep every k-th sample, *without* anti-aliasing: what aliasing looks like."""
    k = int(round(new_period_s / period_s))
    if k < 1 or abs(k * period_s - new_period_s) > 1e-9:
        raise ValueError(f"new_period_s = {new_period_s} s must be a whole multiple of period_s = {period_s} s")
    return np.take(np.asarray(x), np.arange(0, np.shape(x)[axis], k), axis=axis)


def band_split(
    x: np.ndarray, period_s: float, cutoff_rad_s: float, zero_phase: bool = False, axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) bands of ``x`` with a first-order LPF at ``cutoff_rad_s``; low + high == x."""
    check_cutoff("cutoff_rad_s", cutoff_rad_s, period_s)
    b, a = lowpass_coeffs(cutoff_rad_s, period_s)
    x = np.asarray(x, dtype=float)
    if zero_phase:
        low = signal.filtfilt(b, a, x, axis=axis, padtype="odd")
    else:
        first = np.take(x, [0], axis=axis)
        zi = signal.lfilter_zi(b, a)
        shape = [1] * x.ndim
        shape[axis] = -1
        low, _ = signal.lfilter(b, a, x, axis=axis, zi=zi.reshape(shape) * first)
    return low, x - low


@dataclass(frozen=True)
class MinMax:
    """Min-max normalisation (eqs. 8-9) per feature; ``lo``/``hi`` from training data only."""

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray) -> MinMax:
        """Fit on training data of shape (..., features)."""
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, x.shape[-1])
        lo, hi = flat.min(axis=0), flat.max(axis=0)
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise ValueError("MinMax.fit: the training data holds NaN or inf")
        return cls(lo, np.where(hi > lo, hi, lo + 1.0))  # a constant feature maps to 0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Eq. 8: d_n = (d - d_min) / (d_max - d_min)."""
        return (np.asarray(x, dtype=float) - self.lo) / (self.hi - self.lo)

    def inverse(self, xn: np.ndarray) -> np.ndarray:
        """Eq. 9: d = d_n (d_max - d_min) + d_min."""
        return np.asarray(xn, dtype=float) * (self.hi - self.lo) + self.lo

    def to_dict(self) -> dict:
        return {"lo": self.lo.tolist(), "hi": self.hi.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> MinMax:
        lo, hi = np.asarray(d["lo"], dtype=float), np.asarray(d["hi"], dtype=float)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise ValueError(f"MinMax: lo and hi must be 1-D of equal length, got {lo.shape} and {hi.shape}")
        return cls(lo, hi)
