"""Choosing a training's weights by closed-loop rollouts instead of keeping the last ones.

A training keeps its weights every ``every`` updates; each kept model writes alone at the trained
heights (10/40/70 mm) for ``selection_seeds`` evaluation seeds numbered from ``FIRST_SELECTION_SEED``
(disjoint from the protocol's 0-4, so the choice is checked on runs it never saw); the kept model
whose letters succeed most often wins (ties: the higher mean letter F1, then the later update).
This is how robomimic and Diffusion Policy pick a checkpoint (by rollout success, not by validation
loss), here with the strict letter score. No unlearned height takes part in the choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lettersim.checks import check_range, check_size
from lettersim.experiments import evaluate_model
from lettersim.params import LETTER_S, TRAINED_HEIGHTS_MM

__all__ = ["FIRST_SELECTION_SEED", "Selection"]

FIRST_SELECTION_SEED = 1000  # the protocol evaluates seeds 0-4; selection never sees them


@dataclass(frozen=True)
class Selection:
    """Keep the weights every ``every`` updates and choose among them by rollouts at the trained heights."""

    every: int = 200  # updates between kept weights: 10 candidates over the paper's 2000
    selection_seeds: int = 2  # evaluation seeds per trained height for the choice
    duration_s: float = LETTER_S  # one letter per run
    heights_mm: tuple = TRAINED_HEIGHTS_MM
    progress: bool = False

    def __post_init__(self) -> None:
        check_size("every", self.every, 1, 1_000_000)
        check_size("selection_seeds", self.selection_seeds, 1, 100)
        check_range("duration_s", self.duration_s, 15.0, 600.0, "s")
        if set(self.heights_mm) - set(TRAINED_HEIGHTS_MM):
            raise ValueError(f"heights_mm = {self.heights_mm}: the choice may use the trained heights only")

    @property
    def rule(self) -> str:
        return (
            f"most letters that succeed at {'/'.join(f'{h:g}' for h in self.heights_mm)} mm x "
            f"{self.selection_seeds} seeds from {FIRST_SELECTION_SEED} x {self.duration_s:g} s; ties: mean F1, later"
        )

    def key(self) -> dict:
        """What a stored summary records of the selection, to tell whether a checkpoint was made with it."""
        return {"every": self.every, "selection_seeds": self.selection_seeds, "duration_s": self.duration_s}

    def choose(self, candidates: list[tuple[int, object]]) -> tuple[int, dict]:
        """(index of the chosen (updates, model) pair, its record: every candidate's successes and F1)."""
        rows = []
        for updates, model in candidates:
            scores = evaluate_model(
                model,
                self.heights_mm,
                self.selection_seeds,
                self.duration_s,
                progress=self.progress,
                first_seed=FIRST_SELECTION_SEED,
                whole_run=False,  # the choice reads the strict score only
            )
            ok = sum(s.letters_ok for s in scores)
            n = sum(s.n_letters for s in scores)
            f1 = float(np.mean([s.f1 for s in scores]))
            rows.append({"updates": int(updates), "successes": int(ok), "n": int(n), "f1": round(f1, 4)})
        best = max(range(len(rows)), key=lambda i: (rows[i]["successes"], rows[i]["f1"], rows[i]["updates"]))
        return best, {"candidates": rows}
