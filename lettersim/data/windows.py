"""Mini-batches of the paper's Sec. IV-C and the sample-and-hold of multi-rate inputs.

The paper's mini-batch: (1) pick a trial at random, (2) pick 300 consecutive samples of it at
random, (3) repeat 100 times. ``sample_windows`` draws the (trial, start) pairs from a
``torch.Generator`` (so a seed fixes them); ``gather`` cuts the windows out of whole trials held
as one tensor, by indexing, with no Python loop over windows.

``hold_index`` is the sample-and-hold used by the PLT model and the MD model's 400 ms stream:
the held value at step k is the sample at the latest hold boundary at or before k, where
boundaries are whole multiples of the hold period counted from the start of the trial (absolute
time, not from the start of a window), so the closed loop, which starts at the trial's start,
can reproduce it online.
"""

from __future__ import annotations

import numpy as np
import torch

__all__ = ["fixed_windows", "gather", "hold_index", "sample_windows"]


def _check_counts(n_trials: int, n_samples: int, length: int) -> None:
    if n_trials < 1:
        raise ValueError(f"n_trials = {n_trials} must be >= 1")
    if not 1 <= length <= n_samples:
        raise ValueError(f"window length = {length} samples is out of range; allowed: [1, {n_samples}] samples")


def sample_windows(
    generator: torch.Generator, n_trials: int, n_samples: int, batch: int = 100, length: int = 300
) -> tuple[torch.Tensor, torch.Tensor]:
    """Sec. IV-C: ``batch`` windows of ``length`` samples, each from a trial drawn at random.

    Returns (trial (B,), start (B,)) int64: trial uniform in [0, n_trials), start uniform in
    [0, n_samples - length], drawn independently for every window (with replacement).
    """
    _check_counts(n_trials, n_samples, length)
    if batch < 1:
        raise ValueError(f"batch = {batch} windows must be >= 1")
    trial = torch.randint(0, n_trials, (batch,), generator=generator)
    start = torch.randint(0, n_samples - length + 1, (batch,), generator=generator)
    return trial, start


def fixed_windows(n_trials: int, n_samples: int, length: int, per_trial: int = 10) -> tuple[torch.Tensor, torch.Tensor]:
    """A fixed grid of windows for validation: ``per_trial`` starts spread evenly over each trial."""
    _check_counts(n_trials, n_samples, length)
    starts = np.unique(np.linspace(0, n_samples - length, per_trial).round().astype(np.int64))
    trial = np.repeat(np.arange(n_trials), len(starts))
    return torch.from_numpy(trial), torch.from_numpy(np.tile(starts, n_trials))


def gather(x: torch.Tensor, trial: torch.Tensor, start: torch.Tensor, length: int) -> torch.Tensor:
    """Windows of whole trials: x (N, T, C) -> (B, length, C), row b = x[trial[b], start[b] + i]."""
    steps = start[:, None] + torch.arange(length)  # (B, L)
    return x[trial[:, None], steps]


def hold_index(n_samples: int, period_steps: int) -> np.ndarray:
    """(T,) index of the held sample: ``k -> period_steps * (k // period_steps)`` (absolute time)."""
    if period_steps < 1:
        raise ValueError(f"period_steps = {period_steps} must be >= 1")
    k = np.arange(n_samples)
    return (k // period_steps) * period_steps
