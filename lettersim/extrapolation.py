"""Science §4's goal, measured: how much of a letter at each paper height lies outside the trained poses.

No model writes at 85 mm (``conditions.json``). The models see the slave's angles scaled by their
training data's range (min-max); a letter that needs angles outside it asks the network to
extrapolate. This measures, per condition and without any model, how far each height is from the
training data: the condition's operator writes through the master on the condition's device at
10-100 mm (demonstration seed 1, not the training's 0), and per height it counts the 20 ms samples
whose slave angle lies outside the range of the condition's 45 training demonstrations
(``metrics.share_outside``: by more than 5 % of a joint's span, the margin of
``TrialScore.theta_outside``), per joint and any joint, and the furthest excursion [share of the
span]. ``plotting.extrapolation`` puts the models' success at those heights beside it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from tqdm.auto import tqdm

from lettersim._io import atomic_write_text, writable_dir
from lettersim.checks import check_range
from lettersim.collect import collect
from lettersim.conditions import CONDITIONS, TRIAL_S, condition_demos, protocol_heights
from lettersim.data import Dataset
from lettersim.metrics import excursion, outside_per_joint, pose_range, share_outside
from lettersim.metrics.pose import MARGIN
from lettersim.models.recipe import DATASET_NAME
from lettersim.operator.human import human_config
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM

__all__ = ["EXTRAPOLATION_SEED", "measure_extrapolation"]

EXTRAPOLATION_SEED = 1  # the letters measured are not the training demonstrations (seed 0)


def measure_extrapolation(
    names: Sequence[str] = tuple(CONDITIONS),
    root: str | Path = "results/conditions",
    heights_mm: Sequence[float] | None = None,
    trials: int = 3,
    duration_s: float = TRIAL_S,
    demo_trials: int = 15,
    progress: bool = True,
) -> dict:
    """Per condition and height, how much of the operator's letter lies outside the training poses.

    names: conditions (``conditions.CONDITIONS``); root: the conditions' folder, whose
    ``<condition>/demos`` (collected there if missing, ``condition_demos`` with ``demo_trials``)
    give the training range; heights_mm: where the operator writes (default: the protocol's, 10-100
    mm), ``trials`` letters of ``duration_s`` [s] each. Writes ``root/extrapolation.json`` and
    returns it: per condition the range [rad] and per height ``outside`` (any joint), ``per_joint``
    and ``excursion`` (J,).
    """
    heights = [float(h) for h in (protocol_heights() if heights_mm is None else heights_mm)]
    for i, h in enumerate(heights):
        check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials = {trials!r} must be an integer >= 1")
    check_range("duration_s", duration_s, 0.1, 120.0, "s")
    root = writable_dir(root)
    out = {
        "heights_mm": heights,
        "trials": trials,
        "duration_s": duration_s,
        "seed": EXTRAPOLATION_SEED,
        "margin": MARGIN,
        "conditions": {},
    }
    for name in tqdm(list(names), desc="extrapolation (conditions)", disable=not progress):
        demos = Dataset.load(condition_demos(name, root, demo_trials, progress=progress) / DATASET_NAME)
        lo, hi = pose_range(demos.stack("theta_s"))
        device, operator = CONDITIONS[name]
        human = replace(human_config(operator), contact_by="sight")  # as the condition's demonstrations
        letters = collect(
            heights, trials, duration_s, EXTRAPOLATION_SEED, progress=False, operator=human, device=device
        )
        per_height = {}
        for h in heights:
            theta = [d.resample(demos[0].period_s).theta_s for d in letters if d.paper_height_mm == h]
            per_height[f"{h:g}"] = [_measure(t, lo, hi) for t in theta]
        out["conditions"][name] = {
            "device": device,
            "operator": operator,
            "theta_lo_rad": [round(float(v), 5) for v in lo],
            "theta_hi_rad": [round(float(v), 5) for v in hi],
            "heights": {h: _pooled(rows) for h, rows in per_height.items()},
        }
    atomic_write_text(root / "extrapolation.json", json.dumps(out, indent=1) + "\n")
    return out


def _measure(theta, lo, hi) -> dict:
    return {
        "n": len(theta),
        "outside": share_outside(theta, lo, hi),
        "per_joint": outside_per_joint(theta, lo, hi),
        "excursion": excursion(theta, lo, hi),
    }


def _pooled(rows: list[dict]) -> dict:
    """The letters of one height together: shares weighted by samples, the furthest excursion."""
    n = sum(r["n"] for r in rows)
    joints = range(len(rows[0]["per_joint"]))
    return {
        "outside": round(sum(r["outside"] * r["n"] for r in rows) / n, 4),
        "per_joint": [round(sum(r["per_joint"][j] * r["n"] for r in rows) / n, 4) for j in joints],
        "excursion": [round(max(float(r["excursion"][j]) for r in rows), 4) for j in joints],
    }
