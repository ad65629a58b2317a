import math

import numpy as np
import pytest

from lettersim.exercises import (
    best_cell_ms,
    breaking_period_ms,
    check_best_cell,
    check_breaking_period,
    check_g_low,
    check_make_conv_write,
)
from lettersim.sweep import SweepGrid


def test_g_low_check_follows_eq_10():
    assert check_g_low(math.pi / 0.4).startswith("correct")
    assert check_g_low(10.0).startswith("not quite") and "above" in check_g_low(10.0)
    assert check_g_low(None).startswith("not answered yet")
    assert check_g_low(math.pi / 0.2, st_d_s=0.2).startswith("correct")


def _grid(f1_seeds) -> SweepGrid:
    """A one-column (tau 20 ms) sweep over theta 20/400/800 ms from per-seed mean F1s."""
    f1_seeds = np.asarray(f1_seeds, dtype=float)[:, None, :]
    return SweepGrid(np.array([0.02, 0.4, 0.8]), np.array([0.02]), f1_seeds.mean(axis=2), f1_seeds)


def test_breaking_period_needs_a_drop_beyond_the_seeds_spread():
    clear = _grid([[0.85, 0.8, 0.9], [0.84, 0.86, 0.82], [0.3, 0.35, 0.25]])  # 800 ms: far below, tight seeds
    assert breaking_period_ms(clear) == 800.0
    assert check_breaking_period(800, clear).startswith("correct")
    assert check_breaking_period("none", clear).startswith("not quite")
    assert check_breaking_period(400, clear).startswith("not quite")
    noisy = _grid([[0.85, 0.6, 0.7], [0.8, 0.7, 0.75], [0.9, 0.2, 0.6]])  # 800 ms lower on average, seeds overlap
    assert breaking_period_ms(noisy) is None
    assert check_breaking_period("None ", noisy).startswith("correct: no theta period")
    assert "overlap" in check_breaking_period(800, noisy)
    assert check_breaking_period(None, noisy).startswith("not answered yet")
    assert "give a theta period in ms" in check_breaking_period("soon", noisy)


def test_breaking_period_refuses_one_seed_and_unknown_tau():
    one_seed = _grid([[0.9], [0.8], [0.3]])
    with pytest.raises(ValueError, match="1 training seed per cell; a break needs at least 2"):
        breaking_period_ms(one_seed)
    with pytest.raises(ValueError, match="tau_period_s = 0.1 s is not in the sweep"):
        breaking_period_ms(one_seed, tau_period_s=0.1)
    unfinished = _grid([[0.9, 0.8], [np.nan, 0.8], [0.3, 0.2]])
    assert breaking_period_ms(unfinished) is None


def test_best_cell_is_read_from_the_grid():
    grid = SweepGrid(
        np.array([0.02, 0.2, 0.4, 0.8]),
        np.array([0.02, 0.2]),
        np.array([[0.6, 0.5], [0.85, 0.7], [0.9, 0.8], [0.5, 0.4]]),
        np.full((4, 2, 1), np.nan),
    )
    nan = np.full((4, 2), np.nan)
    unfinished = SweepGrid(grid.theta_periods_s, grid.tau_periods_s, nan, nan[..., None])
    assert best_cell_ms(grid) == (400.0, 20.0) and best_cell_ms(unfinished) is None
    assert check_best_cell((400, 20), grid).startswith("correct")
    assert check_best_cell((20, 20), grid).startswith("not quite")
    assert check_best_cell(None, grid).startswith("not answered yet")


def test_make_conv_write_check():
    assert check_make_conv_write("input_noise").startswith("correct")
    assert check_make_conv_write("epochs").startswith("not quite")
    assert "not a TrainConfig field" in check_make_conv_write("dropout")
