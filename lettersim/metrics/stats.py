"""Success rates with intervals, and whether two of them differ (the protocol).

A model's success rate at a height pools the letters of several training seeds, each written
with several evaluation seeds. Letters of one training seed share its weights, so they are not
independent: ``SuccessRate`` gives the pooled Wilson interval (as if they were) beside one per
training seed, and ``permutation_test`` compares two models on their per-training-seed rates
(the unit that was repeated), exactly when the labelings are few enough to enumerate.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
from scipy import stats as sps

__all__ = ["SuccessRate", "permutation_test", "success_rate", "t_interval", "wilson_interval"]

MAX_EXACT_LABELINGS = 20_000  # above this the permutation test draws its labelings at random


def _whole(name: str, value, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lo:
        raise ValueError(f"{name} = {value!r} must be a whole number >= {lo}")
    return int(value)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for ``successes`` out of ``n`` Bernoulli trials (Wilson 1927).

    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0 or n
    successes: 5 of 5 gives (0.57, 1.0), 0 of 15 gives (0.0, 0.20).
    """
    n = _whole("n", n, 1)
    k = _whole("successes", successes, 0)
    if k > n:
        raise ValueError(f"successes = {k} exceeds n = {n} trials")
    if not (isinstance(confidence, float | int) and 0.5 <= confidence < 1.0):
        raise ValueError(f"confidence = {confidence!r} is out of range; allowed: [0.5, 1) (e.g. 0.95)")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # at k = 0 or n the bound is exactly 0 or 1; floating point may land a hair inside
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class SuccessRate:
    """Letters that succeed out of letters written, pooled and per training seed."""

    successes: int
    n: int
    rate: float
    lo: float  # pooled Wilson 95 % interval
    hi: float
    per_seed: tuple = ()  # ((successes, n, rate, lo, hi), ...) one per training seed

    def to_dict(self) -> dict:
        return {
            "successes": self.successes,
            "n": self.n,
            "rate": round(self.rate, 4),
            "wilson95": [round(self.lo, 4), round(self.hi, 4)],
            "per_training_seed": [
                {"successes": k, "n": n, "rate": round(r, 4), "wilson95": [round(lo, 4), round(hi, 4)]}
                for k, n, r, lo, hi in self.per_seed
            ],
        }


def success_rate(counts) -> SuccessRate:
    """The pooled rate and intervals from ``counts``: [(successes, n), ...], one pair per training seed."""
    pairs = [(_whole("successes", k, 0), _whole("n", n, 1)) for k, n in counts]
    if not pairs:
        raise ValueError("counts is empty: give one (successes, n) pair per training seed")
    per = tuple((k, n, k / n, *wilson_interval(k, n)) for k, n in pairs)
    k, n = sum(p[0] for p in pairs), sum(p[1] for p in pairs)
    return SuccessRate(k, n, k / n, *wilson_interval(k, n), per_seed=per)


def permutation_test(a, b, n_resamples: int = 10_000, seed: int = 0) -> float:
    """Two-sided p-value that samples ``a`` and ``b`` (1-D, e.g. per-training-seed success rates)
    have the same mean: the share of relabelings of the pooled values whose |mean difference| is
    at least the observed one. Every relabeling is enumerated when there are at most
    ``MAX_EXACT_LABELINGS`` (5 against 5: 252, smallest p 2/252 = 0.008); else ``n_resamples``
    drawn with ``seed``.
    """
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if len(a) < 1 or len(b) < 1:
        raise ValueError(f"both samples need values; got {len(a)} and {len(b)}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("the samples hold NaN or infinite values")
    pooled = np.concatenate([a, b])
    observed = abs(a.mean() - b.mean())
    tol = 1e-12 * max(1.0, observed)  # equal differences must count as "at least as large"
    total = pooled.sum()
    if math.comb(len(pooled), len(a)) <= MAX_EXACT_LABELINGS:
        hits = count = 0
        for idx in itertools.combinations(range(len(pooled)), len(a)):
            s = pooled[list(idx)].sum()
            diff = abs(s / len(a) - (total - s) / len(b))
            hits += diff >= observed - tol
            count += 1
        return hits / count
    n_resamples = _whole("n_resamples", n_resamples, 100)
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(n_resamples):
        s = pooled[rng.permutation(len(pooled))[: len(a)]].sum()
        hits += abs(s / len(a) - (total - s) / len(b)) >= observed - tol
    return (hits + 1) / (n_resamples + 1)  # the observed labeling counts once


def t_interval(x, confidence: float = 0.95) -> list[float]:
    """Student's t interval [lo, hi] for the mean of ``x`` (1-D, e.g. one figure per training seed);
    [nan, nan] with fewer than two values (no spread to say anything with)."""
    x = np.asarray(x, float)
    if len(x) < 2:
        return [float("nan"), float("nan")]
    half = sps.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
    return [float(x.mean() - half), float(x.mean() + half)]
