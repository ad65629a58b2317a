"""Helpers that several test modules share."""

import numpy as np
import pytest

from lettersim.autonomy import run_autonomous
from lettersim.experiments import start_pose
from lettersim.operator import LETTER_A


def assert_error_names(make, words) -> None:
    """``make()`` raises ``ValueError`` and its message holds every one of ``words``."""
    with pytest.raises(ValueError) as err:
        make()
    for word in words:
        assert word in str(err.value)


def write_a(policy, heights_mm, duration_s: float, **kwargs):
    """``run_autonomous``: ``policy`` writes the letter A from the training start pose at each of
    ``heights_mm``, without a progress bar; ``kwargs`` go to ``run_autonomous``."""
    heights = np.asarray(heights_mm, dtype=float)
    return run_autonomous(
        policy,
        heights,
        duration_s,
        theta0=start_pose(heights),
        reference_strokes_mm=LETTER_A.strokes_mm,
        progress=False,
        **kwargs,
    )
