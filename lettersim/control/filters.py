"""First-order low-pass filter and pseudo-derivative, discretised with the bilinear (Tustin) map.

Continuous forms (g: cut-off [rad/s]):
    low-pass          G(s) = g / (s + g)
    pseudo-derivative G(s) = g s / (s + g)      (a derivative rolled off above g)
Tustin (s <- 2/T (1 - z^-1)/(1 + z^-1)) keeps the response close to the continuous one up to
a good fraction of Nyquist (within 0.1% at 100 rad/s for T = 1 ms), without the half-sample
lag of backward Euler. Both filters run batched: the state has the input's shape.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from lettersim.checks import check_cutoff
from lettersim.params import CONTROL_PERIOD_S

__all__ = ["LowPass", "PseudoDerivative", "check_cutoff", "lowpass_coeffs", "pseudo_derivative_coeffs"]


def lowpass_coeffs(cutoff_rad_s: float, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the Tustin-discretised g / (s + g), for ``scipy.signal.lfilter``."""
    check_cutoff("cutoff_rad_s", cutoff_rad_s, period_s)
    b, a = signal.bilinear([cutoff_rad_s], [1.0, cutoff_rad_s], fs=1.0 / period_s)
    return np.asarray(b), np.asarray(a)


def pseudo_derivative_coeffs(cutoff_rad_s: float, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the Tustin-discretised g s / (s + g)."""
    check_cutoff("cutoff_rad_s", cutoff_rad_s, period_s)
    b, a = signal.bilinear([cutoff_rad_s, 0.0], [1.0, cutoff_rad_s], fs=1.0 / period_s)
    return np.asarray(b), np.asarray(a)


class _FirstOrder:
    """y[k] = b0 u[k] + b1 u[k-1] - a1 y[k-1], on arrays of any shape."""

    def __init__(self, b: np.ndarray, a: np.ndarray, shape: tuple[int, ...]) -> None:
        a0 = a[0]
        self.b0, self.b1, self.a1 = float(b[0] / a0), float(b[1] / a0), float(a[1] / a0)
        self.shape = tuple(shape)
        self.reset()

    def reset(self, u0: np.ndarray | None = None, y0: np.ndarray | None = None) -> None:
        """Start from input ``u0`` and output ``y0`` (zeros by default)."""
        self.u = np.zeros(self.shape) if u0 is None else np.array(u0, dtype=float).reshape(self.shape)
        self.y = np.zeros(self.shape) if y0 is None else np.array(y0, dtype=float).reshape(self.shape)

    def step(self, u: np.ndarray) -> np.ndarray:
        """Feed one sample of shape ``shape``; return the new output (a fresh array)."""
        y = self.b0 * u + self.b1 * self.u - self.a1 * self.y
        self.u = np.array(u, dtype=float)  # a copy: a caller may reuse its input buffer
        self.y = y
        return y


class LowPass(_FirstOrder):
    """First-order low-pass g / (s + g) at ``period_s``, batched over ``shape``."""

    def __init__(self, cutoff_rad_s: float, period_s: float = CONTROL_PERIOD_S, shape: tuple[int, ...] = (1,)) -> None:
        self.cutoff_rad_s, self.period_s = cutoff_rad_s, period_s
        super().__init__(*lowpass_coeffs(cutoff_rad_s, period_s), shape)

    def reset(self, u0: np.ndarray | None = None, y0: np.ndarray | None = None) -> None:
        """Start at rest: by default the output equals the first input (no start-up transient)."""
        super().reset(u0, u0 if y0 is None else y0)


class PseudoDerivative(_FirstOrder):
    """Velocity estimate g s / (s + g) of a sampled angle, batched over ``shape``."""

    def __init__(
        self, cutoff_rad_s: float = 40.0, period_s: float = CONTROL_PERIOD_S, shape: tuple[int, ...] = (1,)
    ) -> None:
        self.cutoff_rad_s, self.period_s = cutoff_rad_s, period_s
        super().__init__(*pseudo_derivative_coeffs(cutoff_rad_s, period_s), shape)
