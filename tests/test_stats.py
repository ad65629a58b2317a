"""Wilson intervals and the permutation test against values known by hand or from the literature."""

import math

import numpy as np
import pytest

from lettersim.metrics import permutation_test, success_rate, t_interval, wilson_interval


def test_wilson_matches_published_values():
    # Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605
    lo, hi = wilson_interval(81, 263)
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)
    lo, hi = wilson_interval(15, 148)
    assert (round(lo, 4), round(hi, 4)) == (0.0624, 0.1605)


def test_wilson_at_the_edges_is_not_empty():
    assert wilson_interval(0, 15) == (0.0, pytest.approx(0.2039, abs=1e-4))
    lo, hi = wilson_interval(5, 5)
    assert hi == 1.0 and lo == pytest.approx(0.5655, abs=1e-4)


def test_wilson_narrows_with_n_and_widens_with_confidence():
    w = [np.subtract(*wilson_interval(n // 2, n)[::-1]) for n in (10, 100, 1000)]
    assert w[0] > w[1] > w[2]
    assert np.subtract(*wilson_interval(5, 10, 0.99)[::-1]) > np.subtract(*wilson_interval(5, 10)[::-1])


@pytest.mark.parametrize(
    ("k", "n", "conf", "match"),
    [
        (6, 5, 0.95, "exceeds n = 5"),
        (1, 0, 0.95, "n = 0 must be"),
        (-1, 5, 0.95, "successes = -1"),
        (1.5, 5, 0.95, "successes = 1.5"),
        (1, 5, 1.0, r"confidence = 1.0 is out of range; allowed: \[0.5, 1\)"),
    ],
)
def test_wilson_rejects_bad_input(k, n, conf, match):
    with pytest.raises(ValueError, match=match):
        wilson_interval(k, n, conf)


def test_success_rate_pools_seeds_and_keeps_each():
    r = success_rate([(15, 15), (0, 15), (9, 15)])
    assert (r.successes, r.n) == (24, 45) and r.rate == pytest.approx(24 / 45)
    assert (r.lo, r.hi) == wilson_interval(24, 45)
    assert [p[:2] for p in r.per_seed] == [(15, 15), (0, 15), (9, 15)]
    d = r.to_dict()
    assert d["per_training_seed"][1]["wilson95"] == [0.0, round(wilson_interval(0, 15)[1], 4)]
    with pytest.raises(ValueError, match="counts is empty"):
        success_rate([])


def test_permutation_exact_five_against_five():
    # all five of one above all five of the other: only the observed split and its mirror are as extreme
    assert permutation_test([1, 1, 1, 1, 1], [0, 0, 0, 0, 0]) == pytest.approx(2 / math.comb(10, 5))
    assert permutation_test([0.6, 0.2, 0.4], [0.6, 0.2, 0.4]) == 1.0
    # by hand: a = {3, 4, 5}, b = {1, 2}, |4 - 1.5| = 2.5; of the 10 labelings only a = {1, 2, 3}
    # (|2 - 4.5| = 2.5) is as extreme
    assert permutation_test([3, 4, 5], [1, 2]) == pytest.approx(2 / math.comb(5, 3))


def test_permutation_random_when_large_and_seeded():
    rng = np.random.default_rng(1)
    a, b = rng.normal(0, 1, 30), rng.normal(0, 1, 30)
    p1, p2 = permutation_test(a, b, seed=3), permutation_test(a, b, seed=3)
    assert p1 == p2 and 0.05 < p1 <= 1.0  # same distribution: not significant
    assert permutation_test(a + 2.0, b, n_resamples=2000) < 0.001
    with pytest.raises(ValueError, match="NaN or infinite"):
        permutation_test([np.nan, 1], [0, 1])
    with pytest.raises(ValueError, match="both samples need values"):
        permutation_test([], [0, 1])


def test_t_interval_is_students_for_the_mean_and_nan_without_spread():
    # mean 2, sd 1, n 3: half-width t(0.975, 2) / sqrt(3) = 4.3027 / 1.7321
    np.testing.assert_allclose(t_interval([1.0, 2.0, 3.0]), [2 - 2.48414, 2 + 2.48414], atol=1e-4)
    np.testing.assert_allclose(t_interval([1.0, 2.0, 3.0], confidence=0.9), [2 - 1.68585, 2 + 1.68585], atol=1e-4)
    assert np.isnan(t_interval([5.0])).all()
