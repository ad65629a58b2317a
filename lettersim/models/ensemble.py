"""An ensemble of trained models: in the closed loop, the mean of their outputs.

Not in the paper. Several trainings of one recipe that differ only in their seed write alone side
by side: every 20 ms each member reads the same slave state and predicts the master's (theta,
dtheta, tau_res) 20 ms ahead, and the ensemble commands the mean of those predictions [raw units].
Each member keeps its own LSTM state. Its cost is the members' together: k members, k times one
model's stepping (the simulation's cost stays the same).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lettersim.data.preprocess import MinMax
from lettersim.models.checkpoint import load_checkpoint

__all__ = ["QUICK_RECIPE_WINDOWS", "RECIPE_MEMBERS", "RECIPE_MEMBER_EPOCHS", "Ensemble", "EnsembleStepper"]

# The recipe that writes every letter of every unit at 10-78 mm (docs/every_seed.md): this many clock
# trainings (conv-t, md-t, plt-t) of this many updates each, writing as one
RECIPE_MEMBERS = 3
RECIPE_MEMBER_EPOCHS = 700
# The same recipe with this many windows per update instead of the paper's 100 (Sec. IV-C): a step costs
# about a third of one, so the three trainings fit the minute (docs/every_seed.md, "The recipe in a minute")
QUICK_RECIPE_WINDOWS = 32


class EnsembleStepper:
    """``autonomy.Policy``: every member's stepper on the same inputs; the mean of their (N, 9) outputs."""

    def __init__(self, steppers: Sequence) -> None:
        self.steppers = list(steppers)

    def reset(self, n: int) -> None:
        for s in self.steppers:
            s.reset(n)

    def step(self, theta_s: np.ndarray, dtheta_s: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """Slave (N, 3) each [rad, rad/s, N m] -> the members' mean master command (N, 9)."""
        out = self.steppers[0].step(theta_s, dtheta_s, tau_s)
        for s in self.steppers[1:]:
            out = out + s.step(theta_s, dtheta_s, tau_s)
        return out / len(self.steppers)


class Ensemble:
    """Trained models (``SeqModel``, two or more) that write as one: ``stepper()`` averages them.

    ``name``: the members' common name with the count, e.g. "PLT-T x3". ``normaliser["x"]`` spans
    every member's training range, so that the score's check of the slave's range (``theta_range``)
    asks whether the ensemble left all of its members' data.
    """

    def __init__(self, members: Sequence) -> None:
        members = list(members)
        if len(members) < 2:
            raise ValueError(f"an ensemble needs at least 2 members; got {len(members)}")
        names = sorted({m.name for m in members})
        if len(names) != 1:
            got = ", ".join(names)
            raise ValueError(f"an ensemble's members must be one model trained with other seeds; got {got}")
        self.members = members
        self.name = f"{names[0]} x{len(members)}"

    @classmethod
    def load(cls, paths: Sequence[str | Path]) -> Ensemble:
        """The ensemble of the checkpoints at ``paths`` (``models.load_checkpoint``)."""
        return cls([load_checkpoint(p).model for p in paths])

    @property
    def normaliser(self) -> dict[str, MinMax]:
        ranges = [m.normaliser["x"] if "x" in m.normaliser else m.normaliser["x_low"] for m in self.members]
        lo = np.min([r.lo[:3] for r in ranges], axis=0)
        hi = np.max([r.hi[:3] for r in ranges], axis=0)
        return {"x": MinMax(lo, hi)}

    def stepper(self) -> EnsembleStepper:
        return EnsembleStepper([m.stepper() for m in self.members])
