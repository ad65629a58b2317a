"""Checks for the classroom exercises of notebook 07: each takes a student's answer, returns a message.

An answer left at ``None`` gets a hint instead of a verdict, so a notebook run unattended (CI)
prints the same text every time. The expected answers are computed from the package (eq. 10,
the shipped sweep), never typed in.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

__all__ = [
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


def breaking_period_ms(grid, success_f1: float = 0.8, tau_period_s: float = 0.02) -> float | None:
    """The shortest theta period [ms] in a sweep (``sweep.load_sweep``) whose mean F1 at the given
    tau period falls below ``success_f1``, above a period that succeeds; None if none breaks."""
    taus = np.asarray(grid.tau_periods_s, dtype=float)
    col = int(np.argmin(np.abs(taus - tau_period_s)))
    if abs(taus[col] - tau_period_s) > 1e-9:
        raise ValueError(f"tau_period_s = {tau_period_s} s is not in the sweep; it has {sorted(taus.tolist())} s")
    f1 = np.asarray(grid.f1, dtype=float)[:, col]
    thetas = np.asarray(grid.theta_periods_s, dtype=float)
    order = np.argsort(thetas)
    ok_seen = False
    for i in order:
        if np.isnan(f1[i]):
            return None
        if f1[i] >= success_f1:
            ok_seen = True
        elif ok_seen:
            return float(round(thetas[i] * 1e3))
    return None


def check_breaking_period(answer_ms: float | None, grid, success_f1: float = 0.8) -> str:
    """Exercise 2: the theta period [ms] at which PLT (tau every 20 ms) stops writing, in the sweep."""
    expected = breaking_period_ms(grid, success_f1)
    if answer_ms is None:
        return "not answered yet: read the heat map's tau = 20 ms column from short theta periods to long ones"
    if expected is None:
        return "this sweep has no period at which a writing model breaks: run a wider grid"
    if abs(float(answer_ms) - expected) < 1e-6:
        verdict = f"correct: with theta held {expected:.0f} ms the mean letter score falls below {success_f1}"
        seeds = np.asarray(grid.f1_seeds, dtype=float)
        if seeds.shape[2] > 1:
            taus = np.asarray(grid.tau_periods_s, dtype=float)
            i = int(np.argmin(np.abs(np.asarray(grid.theta_periods_s) * 1e3 - expected)))
            per_seed = seeds[i, int(np.argmin(np.abs(taus - 0.02)))]
            verdict += f" ({int((per_seed < success_f1).sum())} of {len(per_seed)} training seeds fail there)"
        return verdict
    return f"not quite: at {float(answer_ms):.0f} ms look again at the mean F1 against the threshold {success_f1}"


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
    from lettersim.models import TrainConfig

    names = [f.name for f in fields(TrainConfig)]
    if answer is None:
        return "not answered yet: compare data/models/plain/conv.json with data/models/conv.json"
    if answer not in names:
        return f"{answer!r} is not a TrainConfig field; they are: {', '.join(names)}"
    if answer == "input_noise":
        return "correct: noise on the inputs stops the network from copying the slave (notebook 06)"
    return f"not quite: {answer} is the same in both checkpoints"
