"""The verdict of one exercise check, and the spread helpers the checks share.

A check returns a ``Verdict``; the notebook's check cell prints it and ends with
``verdict.points``, which nbgrader reads as the cell's (partial) grade.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "NOT_DONE",
    "Verdict",
    "block_means",
    "compare_within_spread",
    "not_done",
    "prediction_verdict",
    "standard_error",
]

NOT_DONE = "not done yet"  # how every check's message starts while the answer is missing


@dataclass(frozen=True)
class Verdict:
    """A check's outcome: ``passed``, a short ``message`` (a hint when wrong), ``points`` earned."""

    passed: bool
    message: str
    max_points: float = 1.0
    done: bool = True  # False: the answer is still None or the stub untouched

    @property
    def points(self) -> float:
        """``max_points`` if passed, else 0 (what nbgrader reads from the check cell)."""
        return float(self.max_points) if self.passed else 0.0

    def __str__(self) -> str:
        return self.message


def not_done(what: str, max_points: float) -> Verdict:
    """The verdict of an exercise whose answer is still missing: no points, no error."""
    return Verdict(False, f"{NOT_DONE}: {what}", max_points, done=False)


def prediction_verdict(prediction, choices, what: str, max_points: float) -> Verdict | None:
    """The verdict on a prediction that is missing (``not done yet``: "predict <what>: one of ...")
    or not one of ``choices``; None when it is one of them and the check goes on."""
    if prediction is None:
        return not_done(f"predict {what}: one of {list(choices)}", max_points)
    if prediction not in choices:
        return Verdict(False, f"{prediction!r}: the prediction must be one of {list(choices)}", max_points)
    return None


def block_means(values: np.ndarray, n_blocks: int = 5) -> np.ndarray:
    """Split ``values`` (T,) into ``n_blocks`` consecutive blocks; return each block's mean."""
    return np.array([b.mean() for b in np.array_split(np.asarray(values, dtype=float), n_blocks)])


def standard_error(values) -> np.ndarray | float:
    """The standard error of the mean over axis 0 (trials, seeds, blocks): std (ddof=1) / sqrt(n)."""
    values = np.asarray(values)  # its own dtype: the checks' figures stay what they were
    return values.std(axis=0, ddof=1) / math.sqrt(len(values))


def compare_within_spread(new: np.ndarray, ref: np.ndarray, n_se: float = 2.0) -> str:
    """'larger', 'same' or 'smaller': the mean of the per-block figures ``new`` against ``ref``,
    'same' when the difference is within ``n_se`` standard errors of the two blocks' spread."""
    new, ref = np.asarray(new, dtype=float), np.asarray(ref, dtype=float)
    se = np.sqrt(new.var(ddof=1) / len(new) + ref.var(ddof=1) / len(ref))
    diff = new.mean() - ref.mean()
    if abs(diff) <= n_se * se:
        return "same"
    return "larger" if diff > 0 else "smaller"
