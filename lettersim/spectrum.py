"""Spectrum analysis of the demonstrations (the paper's Fig. 5).

Where does the energy of each signal lie? ``psd`` is Welch's estimate; ``energy_below`` the
share of a signal's variance below a cut-off; ``suggest_period`` the longest sampling period
whose Nyquist frequency still keeps a chosen share of the energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["Spectrum", "energy_below", "psd", "suggest_period"]


@dataclass(frozen=True)
class Spectrum:
    """One-sided power spectral density: omega_rad_s (F,), power (..., F) [unit^2 / (rad/s)]."""

    omega_rad_s: np.ndarray
    power: np.ndarray

    def energy_below(self, cutoff_rad_s: float) -> np.ndarray:
        """Share of the (detrended) signal's energy below ``cutoff_rad_s``, shape (...)."""
        w, p = self.omega_rad_s, self.power
        total = np.trapezoid(p, w, axis=-1)
        below = np.trapezoid(np.where(w <= cutoff_rad_s, p, 0.0), w, axis=-1)
        return below / np.where(total > 0, total, 1.0)


def psd(x: np.ndarray, period_s: float, segment_s: float = 5.0) -> Spectrum:
    """Welch PSD of ``x`` (T, ...) sampled every ``period_s``, averaged over trailing axes' trials.

    ``x`` may be (T,), (T, C) or (N, T, C) for N trials (then averaged over trials).
    """
    x = np.asarray(x, dtype=float)
    if not period_s > 0:
        raise ValueError(f"period_s = {period_s!r} s must be positive")
    trials = x if x.ndim == 3 else x[None]
    t = trials.shape[1]
    nper = min(t, max(16, int(round(segment_s / period_s))))
    f, p = signal.welch(trials, fs=1.0 / period_s, nperseg=nper, axis=1, detrend="constant")
    p = p.mean(axis=0)  # over trials: (F, C) or (F,)
    p = np.moveaxis(p, 0, -1)  # (C, F)
    return Spectrum(omega_rad_s=2 * math.pi * f, power=p / (2 * math.pi))


def energy_below(x: np.ndarray, period_s: float, cutoff_rad_s: float) -> np.ndarray:
    """Share of each channel's energy below ``cutoff_rad_s`` (e.g. 7.85 rad/s, eq. 10)."""
    return psd(x, period_s).energy_below(cutoff_rad_s)


def suggest_period(x: np.ndarray, period_s: float, energy: float = 0.99, max_period_s: float = 1.0) -> np.ndarray:
    """Per channel, the longest period (a multiple of ``period_s``) whose Nyquist pi / T keeps
    ``energy`` of the signal's energy below it [s]."""
    if not 0 < energy < 1:
        raise ValueError(f"energy = {energy!r} must lie in (0, 1)")
    spec = psd(x, period_s)
    w, p = spec.omega_rad_s, spec.power
    cum = np.cumsum(p, axis=-1)
    cum = cum / np.where(cum[..., -1:] > 0, cum[..., -1:], 1.0)
    idx = np.argmax(cum >= energy, axis=-1)
    w_needed = np.maximum(w[idx], 1e-9)
    period = math.pi / w_needed
    period = np.floor(period / period_s) * period_s
    return np.clip(period, period_s, max_period_s)
