"""The verdict rules every study applies, fixed before any run.

- A model *writes* at a height when its pooled success rate is >= ``WRITES_RATE`` (80 %) and the
  Wilson 95 % lower bound >= ``WRITES_LO`` (60 %); it *fails* there when the upper bound is below
  ``FAILS_HI`` (20 %); anything between is *neither*.
- A difference between two models (or recipes, or conditions) is a permutation test on their
  per-training-seed figures, significant at p < ``P_SIGNIFICANT`` (with five seeds against five the
  smallest p is 0.008).

The interval and the test themselves live in ``lettersim.metrics`` (``success_rate``, ``wilson_interval``,
``permutation_test``); this module says what counts.
"""

from __future__ import annotations

from lettersim.metrics import SuccessRate, permutation_test, success_rate, wilson_interval

__all__ = [
    "FAILS_HI",
    "P_SIGNIFICANT",
    "WRITES_LO",
    "WRITES_RATE",
    "fails",
    "permutation_test",
    "success_rate",
    "verdict",
    "wilson_interval",
    "writes",
]

WRITES_RATE = 0.8  # a model writes where >= 80 % of its letters succeed ...
WRITES_LO = 0.6  # ... and the pooled Wilson lower bound is >= 60 %
FAILS_HI = 0.2  # a model fails where the Wilson upper bound of its success rate is below 20 %
P_SIGNIFICANT = 0.05  # a permutation test on per-training-seed figures


def verdict(rate: float, lo: float, hi: float) -> str:
    """One success rate and its Wilson interval: "writes" (rate >= 80 %, lower bound >= 60 %),
    "fails" (upper bound < 20 %), else "neither"."""
    if rate >= WRITES_RATE and lo >= WRITES_LO:
        return "writes"
    return "fails" if hi < FAILS_HI else "neither"


def writes(r: SuccessRate) -> bool:
    """Whether a pooled ``SuccessRate`` writes by the rule."""
    return verdict(r.rate, r.lo, r.hi) == "writes"


def fails(r: SuccessRate) -> bool:
    """Whether a pooled ``SuccessRate`` fails by the rule."""
    return verdict(r.rate, r.lo, r.hi) == "fails"
