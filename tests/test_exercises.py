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


def test_breaking_period_is_read_from_the_grid():
    grid = SweepGrid(
        np.array([0.02, 0.2, 0.4, 0.8]),
        np.array([0.02, 0.2]),
        np.array([[0.6, 0.5], [0.85, 0.7], [0.9, 0.8], [0.5, 0.4]]),
        np.full((4, 2, 1), np.nan),
    )
    assert breaking_period_ms(grid) == 800.0  # the first failure after a success
    assert check_breaking_period(800, grid).startswith("correct")
    assert check_breaking_period(400, grid).startswith("not quite")
    assert check_breaking_period(None, grid).startswith("not answered yet")
    with pytest.raises(ValueError, match="tau_period_s = 0.1 s is not in the sweep"):
        breaking_period_ms(grid, tau_period_s=0.1)
    nan = np.full((4, 2), np.nan)
    unfinished = SweepGrid(grid.theta_periods_s, grid.tau_periods_s, nan, nan[..., None])
    assert breaking_period_ms(unfinished) is None
    assert best_cell_ms(grid) == (400.0, 20.0) and best_cell_ms(unfinished) is None
    assert check_best_cell((400, 20), grid).startswith("correct")
    assert check_best_cell((20, 20), grid).startswith("not quite")
    assert check_best_cell(None, grid).startswith("not answered yet")


def test_breaking_period_check_counts_the_failing_seeds():
    f1_seeds = np.array([[[0.9, 0.85, 0.7]], [[0.6, 0.85, 0.5]]])  # (theta 20/400 ms, tau 20 ms, 3 seeds)
    grid = SweepGrid(np.array([0.02, 0.4]), np.array([0.02]), f1_seeds.mean(axis=2), f1_seeds)
    assert breaking_period_ms(grid) == 400.0
    assert check_breaking_period(400, grid).endswith("(2 of 3 training seeds fail there)")


def test_make_conv_write_check():
    assert check_make_conv_write("input_noise").startswith("correct")
    assert check_make_conv_write("epochs").startswith("not quite")
    assert "not a TrainConfig field" in check_make_conv_write("dropout")
