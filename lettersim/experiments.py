"""Experiments with the trained models writing alone: evaluation over heights and seeds.

One world per (height, seed); the seed sets the encoder noise and a small random offset of
the start pose (±2 mm), so that seeds are real repetitions. A letter is a success when its F1
against the planned strokes reaches ``SUCCESS_F1`` (the human demonstrations score >= 0.97).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lettersim.autonomy import run_autonomous
from lettersim.metrics import letter_score, n_strokes, writing_force
from lettersim.operator.letters import LETTER_A, Letter
from lettersim.params import TRUE_SLAVE, check_range
from lettersim.sim.kinematics import inverse_kinematics
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM, PEN_RADIUS_M, SHOULDER_HEIGHT_M, PairLayout

__all__ = ["SUCCESS_F1", "TrialScore", "evaluate_model", "start_pose", "summarise"]

SUCCESS_F1 = 0.8


def start_pose(heights_mm, letter: Letter = LETTER_A, above_mm: float = 15.0, jitter_mm=None) -> np.ndarray:
    """Slave angles (N, 3) [rad] hovering ``above_mm`` over the letter's first stroke, as in training."""
    h = np.atleast_1d(np.asarray(heights_mm, dtype=float))
    apex = letter.home_mm
    tip = np.zeros((len(h), 3))
    tip[:, 0] = PairLayout().paper_forward_m + apex[1] * 1e-3
    tip[:, 1] = -apex[0] * 1e-3
    tip[:, 2] = (h + above_mm) * 1e-3 + PEN_RADIUS_M - SHOULDER_HEIGHT_M
    if jitter_mm is not None:
        tip += np.asarray(jitter_mm, dtype=float) * 1e-3
    return inverse_kinematics(tip, TRUE_SLAVE)


@dataclass(frozen=True)
class TrialScore:
    model: str
    height_mm: float
    seed: int
    f1: float
    coverage: float
    precision: float
    force_mean_n: float
    strokes: int


def evaluate_model(
    model_path: str | Path,
    heights_mm,
    seeds: int = 5,
    duration_s: float = 45.0,
    save_trials: str | Path | None = None,
    progress: bool = True,
) -> list[TrialScore]:
    """Let a checkpoint write alone at every height x seed (one batch); score each letter."""
    from lettersim.models import load_checkpoint

    heights = [float(h) for h in np.atleast_1d(heights_mm)]
    for i, h in enumerate(heights):
        check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    if not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise ValueError(f"seeds = {seeds!r} must be an integer >= 1")
    ckpt = load_checkpoint(model_path)
    name = ckpt.model.name if hasattr(ckpt.model, "name") else Path(model_path).stem
    grid_h = np.repeat(heights, seeds)
    grid_s = np.tile(np.arange(seeds), len(heights))
    jitter = np.stack([np.random.default_rng([int(s), 99]).uniform(-2.0, 2.0, 3) * [1, 1, 0] for s in grid_s])
    trials = run_autonomous(
        ckpt.model.stepper(),
        grid_h,
        duration_s,
        theta0=start_pose(grid_h, jitter_mm=jitter),
        reference_strokes_mm=LETTER_A.strokes_mm,
        seed=0,
        progress=progress,
    )
    scores = []
    for tr, h, s in zip(trials, grid_h, grid_s, strict=True):
        sc = letter_score(tr.ink_xy_mm, tr.reference_strokes_mm)
        force = writing_force(tr.contact_force_n, tr.t_s[1] - tr.t_s[0], window_s=0.02, edge_s=0.1)
        scores.append(
            TrialScore(
                str(name),
                float(h),
                int(s),
                sc.f1,
                sc.coverage,
                sc.precision,
                force.mean_n,
                n_strokes(tr.contact_force_n, tr.t_s[1] - tr.t_s[0], window_s=0.02),
            )
        )
        if save_trials is not None:
            tr.save(Path(save_trials) / f"{name}_{h:g}mm_seed{s}")
    return scores


def summarise(scores: list[TrialScore]) -> dict:
    """Per height: F1 mean and std, success rate (F1 >= SUCCESS_F1), mean writing force."""
    out = {}
    for h in sorted({s.height_mm for s in scores}):
        rows = [s for s in scores if s.height_mm == h]
        f1 = np.array([r.f1 for r in rows])
        out[f"{h:g}"] = {
            "f1_mean": round(float(f1.mean()), 4),
            "f1_std": round(float(f1.std()), 4),
            "success_rate": round(float((f1 >= SUCCESS_F1).mean()), 3),
            "force_mean_n": round(float(np.mean([r.force_mean_n for r in rows])), 3),
            "trials": [asdict(r) for r in rows],
        }
    return out
