"""Stroke plans: the letter A in the stroke order of the paper's Fig. 9.

Paper coordinates [mm]: origin at the sheet's centre, x to the right, y away from the slave's
base. A plan is a sequence of phases; the operator (``human``) turns it into hand motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.params import LETTER_S

__all__ = ["LETTER_A", "Letter", "PHASES", "letter_a"]

# phase kinds, in the order a letter uses them
HOLD, DESCEND, WRITE, LIFT, MOVE = range(5)
PHASES = {HOLD: "hold", DESCEND: "descend", WRITE: "write", LIFT: "lift", MOVE: "move"}


@dataclass(frozen=True)
class Letter:
    """Strokes (S, 2, 2): S strokes of (start, end) points [mm], written in order."""

    name: str
    strokes_mm: np.ndarray
    write_s: tuple[float, ...]  # duration of each stroke [s]
    move_s: tuple[float, ...]  # pen-up move after each stroke (the last one returns home) [s]
    duration_s: float = LETTER_S  # one letter, as in Sec. V-A (750 samples of 20 ms)
    lift_s: float = 0.12  # a quick lift: a slow one lets the lagging slave drag a hook
    settle_s: float = 0.5

    def __post_init__(self) -> None:
        s = np.asarray(self.strokes_mm, dtype=float)
        if s.ndim != 3 or s.shape[1:] != (2, 2):
            raise ValueError(f"strokes_mm must have shape (S, 2, 2) in mm, got {s.shape}")
        if len(self.write_s) != len(s) or len(self.move_s) != len(s):
            raise ValueError("write_s and move_s need one duration per stroke")
        object.__setattr__(self, "strokes_mm", s)

    @property
    def home_mm(self) -> np.ndarray:
        """Where each letter starts and ends, hovering: above the first stroke's start."""
        return self.strokes_mm[0, 0]

    def transformed(self, scale: float, rotation_rad: float, offset_mm) -> np.ndarray:
        """The strokes as one trial plans them: scaled and rotated about the centre, then shifted."""
        c, s = np.cos(rotation_rad), np.sin(rotation_rad)
        rot = np.array([[c, -s], [s, c]])
        return self.strokes_mm * scale @ rot.T + np.asarray(offset_mm, dtype=float)

    def planned_length_mm(self) -> float:
        return float(np.linalg.norm(self.strokes_mm[:, 1] - self.strokes_mm[:, 0], axis=1).sum())


def letter_a(height_mm: float = 50.0, width_mm: float = 40.0) -> Letter:
    """The letter A (Fig. 9): apex -> lower left; apex -> lower right; crossbar left -> right."""
    h, w = height_mm / 2, width_mm / 2
    apex, left, right = (0.0, h), (-w, -h), (w, -h)
    bar_y = -0.1 * h  # the crossbar a little below half height
    bar_x = w * (h - bar_y) / (2 * h)
    strokes = np.array([[apex, left], [apex, right], [(-bar_x, bar_y), (bar_x, bar_y)]])
    return Letter("A", strokes, write_s=(2.4, 2.4, 1.4), move_s=(1.2, 1.2, 1.4))


LETTER_A = letter_a()
