"""The clock input: the time since the letter began, in letters, as one more column of a model's input.

Not in the paper: its models see the slave's nine signals only. ``with_clock`` adds the column to
whole trials (training, ``predict``); ``StepClock`` adds the same column one model step at a time
(the steppers of the closed loop).
"""

from __future__ import annotations

import numpy as np

__all__ = ["StepClock", "with_clock"]


def with_clock(x: np.ndarray, step_s: float, letter_s: float, k0: int = 0) -> np.ndarray:
    """x (N, T, F) with one more column: the time since the letter began, row k at (k0 + k) * step_s,
    in letters (t / letter_s: 0 at the start, 1 at its end), the models' tenth input where they take one.

    Not in the paper: its models see the slave's nine signals only. A trial is one letter from its
    start, and the closed loop starts every letter afresh (``run_autonomous``'s ``letter_s``), so
    the clock is the same quantity in training and online.
    """
    x = np.asarray(x)
    t = (k0 + np.arange(x.shape[1])) * step_s / letter_s
    return np.concatenate([x, np.broadcast_to(t[None, :, None], (*x.shape[:2], 1)).astype(x.dtype)], axis=-1)


class StepClock:
    """``with_clock``'s column one model step at a time, for a stepper: at step k (from the letter's
    start) the time k * model_period_s / letter_s; a config without the clock adds nothing."""

    def __init__(self, config) -> None:
        """``config``: a model's config with ``clock``, ``model_period_s`` [s] and ``letter_s`` [s]."""
        self.step = config.model_period_s / config.letter_s if config.clock else None

    def append(self, xn: np.ndarray, k: int) -> np.ndarray:
        """xn (n, F) with the clock of step ``k`` as one more column (n, F + 1); xn itself without the clock."""
        if self.step is None:
            return xn
        return np.concatenate([xn, np.full((len(xn), 1), k * self.step)], axis=1)
