"""The shipped 20 ms demonstrations as the checks read them: loaded once per process."""

from __future__ import annotations

import functools

import numpy as np

from lettersim.data import Dataset
from lettersim.paths import data_path

__all__ = ["demos", "stack"]


@functools.lru_cache(maxsize=1)
def demos() -> Dataset:
    """The 45 shipped demonstrations (``data/demos/demos_20ms``)."""
    return Dataset.load(data_path("demos", "demos_20ms"))


@functools.lru_cache(maxsize=16)
def stack(name: str) -> np.ndarray:
    """One channel of every shipped demonstration, (45, T, 3)."""
    return demos().stack(name)
