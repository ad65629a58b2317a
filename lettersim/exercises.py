"""Checks for the classroom exercises of notebook 07: each takes a student's answer, returns a message.

An answer left at ``None`` gets a hint instead of a verdict, so a notebook run unattended (CI)
prints the same text every time. The expected answers are computed from the package (eq. 10,
the shipped sweep), never typed in.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from lettersim.models import TrainConfig

__all__ = [
    "NO_BREAK",
    "best_cell_ms",
    "breaking_period_ms",
    "check_best_cell",
    "check_breaking_period",
    "check_g_low",
    "check_make_conv_write",
]


def check_g_low(answer_rad_s: float | None, st_d_s: float = 0.4) -> str:
    """Exercise 1: the largest LPF_LOW cut-off [rad/s] a 400 ms low stream allows (eq. 10)."""
    expected = math.pi / st_d_s
    if answer_rad_s is None:
        return f"not answered yet: which cut-off keeps the low band below the Nyquist frequency of {st_d_s:g} s?"
    if not np.isfinite(answer_rad_s) or answer_rad_s <= 0:
        return f"{answer_rad_s!r} rad/s is not a cut-off: it must be a positive number"
    if abs(answer_rad_s - expected) <= 0.01 * expected:
        return f"correct: eq. 10, g_LOW = pi / st_d = {expected:.2f} rad/s"
    side = "above" if answer_rad_s > expected else "below"
    return (
        f"not quite: {answer_rad_s:.2f} rad/s is {side} the limit; "
        f"sampled every {st_d_s:g} s, what is the Nyquist frequency?"
    )


NO_BREAK = "none"  # the answer to exercise 2 when no period in the sweep breaks PLT


def _seeds_at_tau(grid, tau_period_s: float) -> np.ndarray:
    """The per-seed mean F1 (n_theta, n_seeds) of the sweep's column at ``tau_period_s``."""
    taus = np.asarray(grid.tau_periods_s, dtype=float)
    col = int(np.argmin(np.abs(taus - tau_period_s)))
    if abs(taus[col] - tau_period_s) > 1e-9:
        raise ValueError(f"tau_period_s = {tau_period_s} s is not in the sweep; it has {sorted(taus.tolist())} s")
    return np.asarray(grid.f1_seeds, dtype=float)[:, col, :]


def breaking_period_ms(grid, tau_period_s: float = 0.02, n_se: float = 2.0) -> float | None:
    """The shortest theta period [ms] of a sweep (``sweep.load_sweep``) at which holding theta
    makes the model write worse than not holding it: its mean F1 over the training seeds lies
    more than ``n_se`` standard errors below the shortest theta period's (CONV's 20 ms), at the
    given tau period. None if no period does so: then the sweep cannot tell a break from the
    spread between seeds. Needs at least two seeds per cell, and every cell finished."""
    seeds = _seeds_at_tau(grid, tau_period_s)  # (n_theta, n_seeds)
    n = seeds.shape[1]
    if n < 2:
        raise ValueError(f"the sweep has {n} training seed per cell; a break needs at least 2 to be told from chance")
    if np.isnan(seeds).any():
        return None
    thetas = np.asarray(grid.theta_periods_s, dtype=float)
    order = np.argsort(thetas)
    ref = seeds[order[0]]
    for i in order[1:]:
        se = np.sqrt((ref.var(ddof=1) + seeds[i].var(ddof=1)) / n)
        if ref.mean() - seeds[i].mean() > n_se * se:
            return float(round(thetas[i] * 1e3))
    return None


def check_breaking_period(answer_ms: float | str | None, grid) -> str:
    """Exercise 2: the theta period [ms] at which PLT (tau every 20 ms) writes worse than CONV
    beyond the seeds' spread, or ``"none"`` if no period of the sweep does."""
    expected = breaking_period_ms(grid)
    if answer_ms is None:
        return (
            "not answered yet: in the tau = 20 ms column, compare each theta period's seeds with the 20 ms cell's; "
            f"give a period in ms, or {NO_BREAK!r}"
        )
    said_none = isinstance(answer_ms, str) and answer_ms.strip().lower() == NO_BREAK
    if isinstance(answer_ms, str) and not said_none:
        return f"{answer_ms!r}: give a theta period in ms, or {NO_BREAK!r}"
    seeds = _seeds_at_tau(grid, 0.02)
    worst = int(np.argmin(seeds.mean(axis=1)))
    worst_ms = float(grid.theta_periods_s[worst]) * 1e3
    if expected is None and said_none:
        return (
            f"correct: no theta period is worse than 20 ms beyond two standard errors over {seeds.shape[1]} seeds; "
            f"the lowest mean ({worst_ms:.0f} ms: seeds {np.round(seeds[worst], 2).tolist()}) is within the spread"
        )
    if expected is None:
        return (
            f"not quite: {float(answer_ms):.0f} ms is lower on average, but its seeds overlap the 20 ms cell's: "
            "is the difference larger than the spread between seeds?"
        )
    if not said_none and abs(float(answer_ms) - expected) < 1e-6:
        return f"correct: with theta held {expected:.0f} ms the model writes worse than CONV, beyond the seeds' spread"
    return "not quite: compare each cell's mean with the 20 ms cell's, against their standard errors"


def best_cell_ms(grid) -> tuple[float, float] | None:
    """The (theta, tau) periods [ms] of the sweep's best mean F1; None while a cell is missing."""
    f1 = np.asarray(grid.f1, dtype=float)
    if np.isnan(f1).any():
        return None
    i, j = np.unravel_index(int(np.argmax(f1)), f1.shape)
    return float(round(grid.theta_periods_s[i] * 1e3)), float(round(grid.tau_periods_s[j] * 1e3))


def check_best_cell(answer_ms: tuple[float, float] | None, grid) -> str:
    """Exercise 4: which (theta period, tau period) [ms] of the sweep writes best at unlearned heights?"""
    expected = best_cell_ms(grid)
    if answer_ms is None:
        return "not answered yet: read the heat map; give (theta period, tau period) in ms"
    if expected is None:
        return "the sweep is not finished: some cells have no score yet"
    if len(answer_ms) != 2:
        return f"{answer_ms!r}: give two periods, (theta ms, tau ms)"
    if all(abs(float(a) - e) < 1e-6 for a, e in zip(answer_ms, expected, strict=True)):
        return f"correct: theta {expected[0]:.0f} ms, tau {expected[1]:.0f} ms has the highest mean F1"
    return f"not quite: ({float(answer_ms[0]):.0f}, {float(answer_ms[1]):.0f}) ms is not the highest cell"


def check_make_conv_write(answer: str | None) -> str:
    """Exercise 3: which ``TrainConfig`` field turns the paper's failing CONV into one that writes?"""
    names = [f.name for f in fields(TrainConfig)]
    if answer is None:
        return "not answered yet: compare data/models/plain/conv.json with data/models/conv.json"
    if answer not in names:
        return f"{answer!r} is not a TrainConfig field; they are: {', '.join(names)}"
    if answer == "input_noise":
        return "correct: noise on the inputs stops the network from copying the slave (notebook 06)"
    return f"not quite: {answer} is the same in both checkpoints"
