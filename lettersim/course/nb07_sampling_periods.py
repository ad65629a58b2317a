"""Checks of notebook 07's exercises (choosing sampling periods: spectra, a live sweep, the shipped sweep).

Every expected answer is computed here at check time: from the shipped demonstrations
(``lettersim.data_path("demos", "demos_20ms")``, ties within two standard errors over the 45
trials), from the student's small sweep run again by the check, or from the shipped sweep (``data/sweep`` through
``sweep.load_sweep``, ties within two standard errors over the training seeds). Nothing is typed
in: a regenerated sweep changes the answers, not this module. A missing answer gives
``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools
import math
import tempfile

import numpy as np

from lettersim.course.nb04_spectrum import N_SE, STEP_S, kept_share, per_trial_share, shares_measured, spectra_beside
from lettersim.course.predictions import records
from lettersim.course.shipped import demos, stack
from lettersim.course.verdict import (
    Verdict,
    compare_within_spread,
    finite_number,
    not_done,
    predicted_and_measured,
    prediction_verdict,
    standard_error,
)
from lettersim.data.preprocess import g_low_rad_s
from lettersim.params import LONG_PERIOD_S, MODEL_PERIOD_S
from lettersim.paths import data_path
from lettersim.spectrum import suggest_period
from lettersim.studies.sweep import SweepConfig, SweepGrid, load_sweep, run_sweep

__all__ = [
    "CHANNELS",
    "ENERGY",
    "GROUPS",
    "LIVE_HOLD_S",
    "LIVE_MAX_EPOCHS",
    "PLT_CELL_MS",
    "POINTS",
    "ST_D_S",
    "accepted_holds",
    "breaking_period_ms",
    "check_best_cells",
    "check_glow_cutoff",
    "check_hold_98",
    "check_live_sweep",
    "least_below",
    "live_outcome",
    "run_small_sweep",
    "shipped_sweep",
    "spectra_beside",
    "tied_with_best",
]

POINTS = {"glow_cutoff": 2.0, "hold_98": 2.0, "live_sweep": 3.0, "best_cells": 2.0}  # as in the notebook's metadata
CHANNELS = ("theta_s", "dtheta_s", "tau_res_s")  # the slave's angle, velocity, torque (the dataset's names)
ST_D_S = 0.3  # exercise 1: a long period st_d [s] the course shows nowhere else (the paper: 400 ms)
ENERGY = 0.98  # exercise 2: the share of energy a hold must keep (the notebook shows 99 %)
GROUPS = ("theta_s", "tau_res_s")  # exercise 2: the angle group and the torque group, one period each
PLT_THETA_S = LONG_PERIOD_S  # PLT's angle hold (Sec. IV-D-2), exercise 2's yardstick
MAX_HOLD_S = 1.0  # exercise 2: candidate holds are multiples of 20 ms up to 1 s (as spectrum.suggest_period)
LIVE_HOLD_S = 1.0  # exercise 3: the theta hold set against CONV's 20 ms (the shipped sweep has 0.8 and 1.2 s)
LIVE_MAX_EPOCHS = 300  # exercise 3: more updates would make grading slow
LIVE_MAX_DURATION_S = 15.0  # exercise 3: one letter per run
PLT_CELL_MS = (400.0, 20.0)  # exercise 4: PLT's (theta, tau) periods [ms]
BORDER = 0.05  # a difference within 5 % of the two-standard-error line may be read either way
YES_NO = ("yes", "no")
LIVE_CHOICES = ("better", "same", "worse")
F1_TOL = 0.01  # exercise 3: a difference of means read off printed two-decimal F1s
LIVE_PREDICTION_POINTS = 1.0  # exercise 3: the prediction's share of its 3 points, the reading the rest


# -- exercise 1: MD's cut-off for st_d = 300 ms and what each channel keeps below it -----------


def least_below(cutoff_rad_s: float) -> list[list[str]]:
    """Per joint, the channels that keep the least energy below ``cutoff_rad_s``: the lowest
    (Welch over all trials) and any whose per-trial difference from it is within two standard errors."""
    shares = {c: per_trial_share(c, cutoff_rad_s) for c in CHANNELS}  # (45 trials, 3 joints) each
    welch = {c: kept_share(c, cutoff_rad_s)[0] for c in CHANNELS}
    out = []
    for j in range(3):
        low = min(CHANNELS, key=lambda c: welch[c][j])
        tied = []
        for c in CHANNELS:
            d = shares[c][:, j] - shares[low][:, j]
            if c == low or abs(d.mean()) <= N_SE * standard_error(d):
                tied.append(c)
        out.append(tied)
    return out


@records("least")
def check_glow_cutoff(least, g_low, shares, st_d_s: float = ST_D_S) -> Verdict:
    """Exercise 1: ``g_low`` for ``st_d_s`` (eq. 10), ``shares`` = {channel: share of its energy below
    g_low per joint (3,)} for the three channels (Welch over the 45 shipped trials, as
    ``spectrum.energy_below``), and the prediction ``least``: which channel keeps the least."""
    pts = POINTS["glow_cutoff"]
    what = "which channel keeps the least energy below g_LOW"
    if (bad := prediction_verdict(least, CHANNELS, what, pts)) is not None:
        return bad
    if g_low is None or shares is None:
        return not_done(f"compute g_low for st_d = {st_d_s * 1e3:g} ms and each channel's share below it", pts)
    if not isinstance(shares, dict) or set(shares) != set(CHANNELS):
        return Verdict(False, f"not quite: shares must be a dict with the keys {list(CHANNELS)}", pts)
    right_g = g_low_rad_s(st_d_s)
    measured = shares_measured(g_low, {c: shares[c] for c in CHANNELS}, right_g, pts, (LONG_PERIOD_S, 0.6))
    tied = least_below(right_g)
    line = "; ".join(f"{c} keeps {np.round(kept_share(c, right_g)[0] * 100, 1).tolist()} %" for c in CHANNELS)
    hint = (
        "the velocity is the angle's derivative: d/dt multiplies each frequency's amplitude by omega; "
        "where does that move the energy?"
    )
    outcome = f"per joint the least, within the spread: {tied}"
    return predicted_and_measured(measured, all(least in t for t in tied), outcome, hint, f"{line} per joint")


# -- exercise 2: the longest hold of each group that keeps 98 % ------------------------------------


def _periods() -> np.ndarray:
    return np.round(np.arange(1, int(round(MAX_HOLD_S / STEP_S)) + 1) * STEP_S, 6)


def accepted_holds(name: str, energy: float = ENERGY) -> tuple[list[float], dict]:
    """(holds [s] that pass for the group ``name``, {period: (kept share (3,), its standard error (3,))}).

    The group's three joints share one period, so every joint must keep ``energy`` below pi / T:
    a period passes if each joint's kept share ties with ``energy`` or more (within two standard
    errors over trials) and the next multiple of 20 ms does not clearly keep it on every joint.
    ``spectrum.suggest_period``'s answer (the shortest joint's) passes too."""
    table = {}
    for t in _periods():
        table[float(t)] = kept_share(name, math.pi / t)
    ok = []
    for t, (kept, se) in table.items():
        nxt = table.get(round(t + STEP_S, 6))
        clearly_longer = nxt is not None and bool((nxt[0] - N_SE * nxt[1] >= energy).all())
        if (kept + N_SE * se >= energy).all() and not clearly_longer:
            ok.append(t)
    from_library = round(float(suggest_period(stack(name), _period_s(), energy=energy).min()), 6)
    return sorted(set(ok) | {from_library}), table


def _period_s() -> float:
    return demos().period_s


def _hold_verdict(name: str, value, pts: float) -> Verdict | None:
    """None if ``value`` is an accepted hold for group ``name``; else a verdict with a hint."""
    t = finite_number(value)
    if t is None or not t > 0:
        return Verdict(False, f"not quite: the {name} hold must be a positive number in s, got {value!r}", pts)
    t = round(t, 6)
    if t > 5:
        return Verdict(False, f"not quite: {t:g} s for {name}: give the period in s, not ms", pts)
    if abs(t / STEP_S - round(t / STEP_S)) > 1e-6:
        return Verdict(
            False, f"not quite: {t * 1e3:g} ms for {name} is not a multiple of 20 ms (the data's period)", pts
        )
    ok, table = accepted_holds(name)
    if t in ok:
        return None
    kept, se = table.get(t, kept_share(name, math.pi / t))
    if not (kept + N_SE * se >= ENERGY).all():
        j = int(np.argmin(kept))
        hint = f"at {t * 1e3:g} ms joint {j + 1} keeps less than 98 % below pi / T: try shorter holds"
    else:
        hint = "a longer hold still keeps 98 % on every joint: try longer ones"
    return Verdict(False, f"not quite: {name} held {t * 1e3:g} ms. Hint: {hint}", pts)


@records("reaches_plt")
def check_hold_98(reaches_plt, theta_hold_s, tau_hold_s) -> Verdict:
    """Exercise 2: the longest hold [s] (a multiple of 20 ms) of the angle group and of the torque
    group whose Nyquist frequency pi / T keeps 98 % of every joint's energy below it, and the
    prediction ``reaches_plt`` ("yes"/"no"): may the torque group be held as long as PLT holds the angle?"""
    pts = POINTS["hold_98"]
    if reaches_plt is None:
        return not_done("predict whether the torque may be held as long as PLT holds the angle: 'yes' or 'no'", pts)
    if reaches_plt not in YES_NO:
        return Verdict(False, f"{reaches_plt!r}: the prediction must be 'yes' or 'no'", pts)
    if theta_hold_s is None or tau_hold_s is None:
        return not_done("give theta_hold_s and tau_hold_s, the longest holds keeping 98 %", pts)
    holds = (("theta_s", theta_hold_s), ("tau_res_s", tau_hold_s))
    wrong = [v for v in (_hold_verdict(name, value, pts) for name, value in holds) if v is not None]
    if wrong:
        measured = wrong[0]
    else:
        held = f"theta held {float(theta_hold_s) * 1e3:.0f} ms, tau {float(tau_hold_s) * 1e3:.0f} ms"
        measured = Verdict(True, f"{held} keep 98 % on every joint", pts)
    tau_ok = accepted_holds("tau_res_s")[0]
    outcome = {"yes" if t >= PLT_THETA_S - 1e-9 else "no" for t in tau_ok}
    said = f"the torque may be held as long as PLT's 400 ms: {' or '.join(sorted(outcome))}"
    hint = "compare the torque's spectrum with the angle's: which one still has energy above pi / 400 ms?"
    return predicted_and_measured(measured, reaches_plt in outcome, said, hint)


# -- exercise 3: a small sweep of your own -------------------------------------------------------


def live_outcome(grid: SweepGrid) -> tuple[float, set[str], np.ndarray, np.ndarray]:
    """(mean F1 of the long hold minus CONV's 20 ms, the accepted readings, both cells' per-seed
    F1) from a small sweep's grid: "better"/"worse" beyond two standard errors, else "same";
    both readings near the line (within 5 % of it)."""
    thetas = np.round(np.asarray(grid.theta_periods_s, dtype=float), 6)
    i_ref, i_new = int(np.argmin(np.abs(thetas - MODEL_PERIOD_S))), int(np.argmin(np.abs(thetas - LIVE_HOLD_S)))
    ref, new = np.asarray(grid.f1_seeds, float)[i_ref, 0], np.asarray(grid.f1_seeds, float)[i_new, 0]
    diff = float(new.mean() - ref.mean())
    word = {"larger": "better", "smaller": "worse", "same": "same"}
    accepted = {word[compare_within_spread(new, ref)]}
    for k in (1 - BORDER, 1 + BORDER):
        accepted.add(word[compare_within_spread(new, ref, n_se=N_SE * k)])
    return diff, accepted, new, ref


def _config_problem(cfg) -> str | None:
    if not isinstance(cfg, SweepConfig):
        return f"small must be a lettersim.studies.sweep.SweepConfig, got {type(cfg).__name__}"
    if sorted(np.round(cfg.theta_periods_s, 6)) != [MODEL_PERIOD_S, LIVE_HOLD_S]:
        return f"theta_periods_s = {cfg.theta_periods_s}: give CONV's 20 ms and the hold the exercise asks for, in s"
    if tuple(np.round(cfg.tau_periods_s, 6)) != (MODEL_PERIOD_S,):
        return f"tau_periods_s = {cfg.tau_periods_s}: hold the torque 20 ms only, as CONV and PLT"
    if len(cfg.seeds) < 2:
        return f"seeds = {cfg.seeds}: the spread over seeds needs at least two"
    if len(cfg.heights_mm) != 1:
        return f"heights_mm = {cfg.heights_mm}: one unlearned height is enough here"
    if cfg.epochs > LIVE_MAX_EPOCHS:
        return f"epochs = {cfg.epochs}: at most {LIVE_MAX_EPOCHS} here, so the notebook grades in time"
    if cfg.duration_s > LIVE_MAX_DURATION_S:
        return f"duration_s = {cfg.duration_s:g}: one letter (at most {LIVE_MAX_DURATION_S:g} s) is enough"
    return None


@functools.lru_cache(maxsize=2)
def run_small_sweep(cfg: SweepConfig) -> SweepGrid:
    """The check's own run of a small sweep ``cfg``: every cell trained and written in a folder of
    its own (serially, one torch thread per cell, on the shipped demonstrations), its grid."""
    with tempfile.TemporaryDirectory(prefix="lettersim-live-") as out:
        run_sweep(cfg, out, backend="serial", data=data_path("demos"), progress=False)
        return load_sweep(out)


def _live_measured(small, f1_diff, longer_hold, grid: SweepGrid, pts: float) -> Verdict:
    """Exercise 3's measurement alone: the student's reading of the grid of their sweep ``small``."""
    axes = (tuple(np.round(grid.theta_periods_s, 6)), tuple(np.round(grid.tau_periods_s, 6)))
    want = (tuple(sorted(np.round(small.theta_periods_s, 6))), (MODEL_PERIOD_S,))
    if axes != want or grid.f1_seeds.shape[2] != len(small.seeds):
        return Verdict(False, "not quite: the sweep read is another than `small`", pts)
    if np.isnan(grid.f1_seeds).any():
        return Verdict(False, "not quite: the sweep has cells without a score", pts)
    diff, accepted, new, ref = live_outcome(grid)
    mine = finite_number(f1_diff)
    seeds = f"1 s: {np.round(new, 2).tolist()}, 20 ms: {np.round(ref, 2).tolist()} per seed"
    if mine is None:
        return Verdict(False, f"not quite: f1_diff must be a number, got {f1_diff!r}", pts)
    if not abs(mine - diff) <= F1_TOL + 1e-9:
        hint = "the mean over your seeds of the 1 s cell minus that of the 20 ms cell (live.f1_seeds)"
        if abs(mine + diff) <= F1_TOL + 1e-9:
            hint = "the sign: the 1 s cell minus the 20 ms cell"
        return Verdict(False, f"not quite: f1_diff = {mine:.3f}. Hint: {hint}", pts)
    if longer_hold not in LIVE_CHOICES:
        return Verdict(False, f"{longer_hold!r}: longer_hold must be one of {list(LIVE_CHOICES)}", pts)
    if longer_hold not in accepted:
        return Verdict(
            False,
            f"not quite: {longer_hold!r} ({seeds}). Hint: is the difference of the means larger than two "
            "standard errors, sqrt(s1^2 / n + s2^2 / n) with s the standard deviation over your n seeds?",
            pts,
        )
    return Verdict(True, f"{longer_hold} ({seeds}; difference {diff:+.3f})", pts)


@records("prediction")
def check_live_sweep(prediction, small, f1_diff, longer_hold, grid: SweepGrid | None = None) -> Verdict:
    """Exercise 3: the student's small sweep ``small`` (a ``SweepConfig``: theta 20 ms and 1 s, tau
    20 ms, two seeds or more, one height, at most ``LIVE_MAX_EPOCHS`` updates); ``prediction``, made
    before the run: what that sweep reads, the 1 s hold "better", "same" or "worse" than 20 ms within
    two standard errors over its seeds (``LIVE_PREDICTION_POINTS``); ``f1_diff``: the mean F1 of the
    1 s hold minus the 20 ms one over the seeds, and ``longer_hold``: the reading (the rest of the
    points). The check runs ``small`` itself (``run_small_sweep``; ``grid``: a sweep's grid to judge
    against instead) and never reads the student's folder."""
    pts = POINTS["live_sweep"]
    if prediction is None:
        return not_done(f"predict, before you run, what your sweep reads: one of {list(LIVE_CHOICES)}", pts)
    if prediction not in LIVE_CHOICES:
        return Verdict(False, f"{prediction!r}: the prediction must be one of {list(LIVE_CHOICES)}", pts)
    if small is None:
        return not_done("build the SweepConfig `small` and run it", pts)
    if (problem := _config_problem(small)) is not None:
        return Verdict(False, f"not quite: {problem}", pts)
    if f1_diff is None or longer_hold is None:
        return not_done("run your sweep and read its grid: f1_diff and longer_hold", pts)
    grid = run_small_sweep(small) if grid is None else grid
    measured = _live_measured(small, f1_diff, longer_hold, grid, pts)
    _, accepted, _, _ = live_outcome(grid)
    outcome = f"a sweep of {len(small.seeds)} seeds and {small.epochs} updates reads {' or '.join(sorted(accepted))}"
    hint = (
        "how many seeds and updates has your sweep, against the shipped cells' 5 seeds and 2000 updates, and how "
        "far apart do two seeds of one cell land there?"
    )
    return predicted_and_measured(
        measured, prediction in accepted, outcome, hint, prediction_points=LIVE_PREDICTION_POINTS
    )


# -- exercise 4: the best cells of the shipped sweep ---------------------------------------------


def shipped_sweep() -> SweepGrid:
    """The shipped sweep (``data/sweep``), as ``load_sweep`` reads it now."""
    return load_sweep(data_path("sweep"))


def _cell_ms(grid: SweepGrid, i: int, j: int) -> tuple[float, float]:
    return float(round(grid.theta_periods_s[i] * 1e3)), float(round(grid.tau_periods_s[j] * 1e3))


def tied_with_best(grid: SweepGrid, n_se: float = N_SE) -> set[tuple[float, float]] | None:
    """The cells (theta ms, tau ms) of ``grid`` whose mean F1 lies within ``n_se`` standard errors
    (over the training seeds) of the best cell's: the best cell and every tie. None while a cell is missing."""
    f1, seeds = np.asarray(grid.f1, float), np.asarray(grid.f1_seeds, float)
    if np.isnan(seeds).any():
        return None
    bi, bj = np.unravel_index(int(np.argmax(f1)), f1.shape)
    out = set()
    for i in range(f1.shape[0]):
        for j in range(f1.shape[1]):
            if (i, j) == (bi, bj) or compare_within_spread(seeds[i, j], seeds[bi, bj], n_se=n_se) == "same":
                out.add(_cell_ms(grid, i, j))
    return out


def breaking_period_ms(grid: SweepGrid, tau_period_s: float = MODEL_PERIOD_S, n_se: float = N_SE) -> float | None:
    """The shortest theta period [ms] whose mean F1 over the seeds lies more than ``n_se`` standard
    errors below the 20 ms cell's (CONV), at ``tau_period_s``; None if none does (or a cell is missing)."""
    taus = np.asarray(grid.tau_periods_s, float)
    j = int(np.argmin(np.abs(taus - tau_period_s)))
    if abs(taus[j] - tau_period_s) > 1e-9:
        raise ValueError(f"tau_period_s = {tau_period_s} s is not in the sweep; it has {sorted(taus.tolist())} s")
    seeds = np.asarray(grid.f1_seeds, float)[:, j, :]
    if seeds.shape[1] < 2:
        raise ValueError(f"the sweep has {seeds.shape[1]} training seed per cell; a break needs at least 2")
    if np.isnan(seeds).any():
        return None
    thetas = np.asarray(grid.theta_periods_s, float)
    order = np.argsort(thetas)
    for i in order[1:]:
        if compare_within_spread(seeds[i], seeds[order[0]], n_se=n_se) == "smaller":
            return float(round(thetas[i] * 1e3))
    return None


def _cells(value) -> set[tuple[float, float]] | None:
    try:
        cells = {(float(a), float(b)) for a, b in value}
    except (TypeError, ValueError):
        return None
    return cells if cells and all(math.isfinite(a) and math.isfinite(b) for a, b in cells) else None


def _best_measured(best_cells_ms, grid: SweepGrid, pts: float) -> Verdict:
    """Exercise 4's measurement alone: the cells that tie with the best."""
    strict, loose, tight = (tied_with_best(grid, N_SE * k) for k in (1.0, 1 + BORDER, 1 - BORDER))
    if strict is None:
        return Verdict(False, "the sweep is not finished: some cells have no score yet", pts)
    mine = _cells(best_cells_ms)
    if mine is None:
        return Verdict(False, "not quite: best_cells_ms must be a list of (theta ms, tau ms) pairs", pts)
    known = {_cell_ms(grid, i, j) for i in range(len(grid.theta_periods_s)) for j in range(len(grid.tau_periods_s))}
    if not mine <= known:
        if all(a < 10 and b < 10 for a, b in mine):
            return Verdict(False, "not quite: give the periods in ms, not s", pts)
        return Verdict(False, f"not quite: {sorted(mine - known)} are not cells of the sweep (periods in ms)", pts)
    if not tight <= mine <= loose:
        if len(mine) == 1 and len(strict) > 1:
            hint = "the highest mean alone is not the answer: which cells lie within two standard errors of it?"
        elif mine - loose:
            hint = f"{len(mine - loose)} of your cells lie more than two standard errors below the best"
        else:
            hint = f"{len(tight - mine)} cell(s) within two standard errors of the best are missing"
        return Verdict(False, f"not quite: {len(mine)} cell(s). Hint: {hint} (the standard error of a "
                       "difference of two means over n seeds: sqrt(s1^2 / n + s2^2 / n))", pts)  # fmt: skip
    return Verdict(True, f"{len(strict)} cell(s) tie with the best within two standard errors", pts)


@records("plt_among_best")
def check_best_cells(plt_among_best, best_cells_ms, grid: SweepGrid | None = None) -> Verdict:
    """Exercise 4: every cell (theta ms, tau ms) of the shipped sweep whose mean F1 ties with the
    best one's within two standard errors over the seeds, and the prediction ``plt_among_best``
    ("yes"/"no"): is PLT's cell (400 ms, 20 ms) one of them? A point each. ``grid``: the sweep
    (default: shipped)."""
    pts = POINTS["best_cells"]
    if plt_among_best is None:
        return not_done("predict whether PLT's cell (theta 400 ms, tau 20 ms) is among the best: 'yes' or 'no'", pts)
    if plt_among_best not in YES_NO:
        return Verdict(False, f"{plt_among_best!r}: the prediction must be 'yes' or 'no'", pts)
    if best_cells_ms is None:
        return not_done("list the cells that tie with the best, as (theta ms, tau ms)", pts)
    grid = shipped_sweep() if grid is None else grid
    measured = _best_measured(best_cells_ms, grid, pts)
    tight, loose = (tied_with_best(grid, N_SE * k) for k in (1 - BORDER, 1 + BORDER))
    if tight is None:
        return measured
    outcome = {"yes" if PLT_CELL_MS in s else "no" for s in (tight, loose)}
    said = f"PLT's cell is {'not ' * ('no' in outcome)}among the best"
    hint = "look at the heat map: how far is PLT's cell from the best, counted in standard errors over the seeds?"
    return predicted_and_measured(measured, plt_among_best in outcome, said, hint)


# -- the answers, as a student could find them printed -------------------------------------------
