"""How much of a letter at each paper height lies outside the trained poses.

No model writes at 85 mm (``conditions.json``). The models see the slave's angles scaled by their
training data's range (min-max); a letter that needs angles outside it asks the network to
extrapolate. This measures, per condition and without any model, how far each height is from the
training data: the condition's operator writes through the master on the condition's device at
10-100 mm (demonstration seed 1, not the training's 0), and per height it counts the 20 ms samples
whose slave angle lies outside the range of the condition's 45 training demonstrations
(``metrics.share_outside``: by more than 5 % of a joint's span, the margin of
``TrialScore.theta_outside``), per joint and any joint, and the furthest excursion [share of the
span]. ``plotting.extrapolation`` puts the models' success at those heights beside it.

``wider_range_check`` tests the reason rather than measuring a correlate: the same condition's
operator demonstrates at 10, 40 and 100 mm instead (85 mm's poses now inside the training range,
between trained heights), the model is trained on that once per training seed with the shipped
recipe, and it writes at 85 mm beside the heights that stay the same kind (55 mm between, 10 mm
trained, 70 mm now between).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from lettersim._io import atomic_write_text, writable_dir
from lettersim.autonomy import run_autonomous
from lettersim.checks import check_range
from lettersim.collect import collect
from lettersim.data import Dataset
from lettersim.metrics import excursion, outside_per_joint, pen_lift_mm, pose_range, share_outside
from lettersim.metrics.pose import MARGIN
from lettersim.models import Ensemble, load_checkpoint
from lettersim.models.recipe import DATASET_NAME
from lettersim.params import INK_THRESHOLD_N
from lettersim.paths import data_path
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM
from lettersim.studies.conditions import (
    CONDITIONS,
    GOAL_HEIGHT_MM,
    TRIAL_S,
    condition_demos,
    condition_operator,
    protocol_heights,
)
from lettersim.studies.protocol import TRAINING_SEEDS, Protocol, evaluate_seeds, seed_checkpoints, train_seeds

__all__ = ["EXTRAPOLATION_SEED", "WIDER_TRAINED_MM", "measure_extrapolation", "pen_heights", "wider_range_check"]

EXTRAPOLATION_SEED = 1  # the letters measured are not the training demonstrations (seed 0)
WIDER_TRAINED_MM = (10.0, 40.0, 100.0)  # trained heights whose range holds 85 mm's poses (the reason's test)
WIDER_EVAL_MM = (10.0, 55.0, 70.0, GOAL_HEIGHT_MM, 100.0)  # trained, between, between (was trained), goal, trained
PEN_SKIP_S = 1.0  # the first second of a run is the start pose, high above the paper: left out of the pen's lift
PEN_QUANTILE = 0.9  # the pen-up height: this quantile of the tip's height above the paper (pen-up moves are short)
PEN_DOWN_MM = 0.5  # a demonstration's pen counts as down within this of the paper (its logs hold no contact force)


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
        out["conditions"][name] = {
            "device": device,
            "operator": operator,
            "theta_lo_rad": [round(float(v), 5) for v in lo],
            "theta_hi_rad": [round(float(v), 5) for v in hi],
            "heights": _letters_outside(name, heights, trials, duration_s, lo, hi, demos[0].period_s),
        }
    atomic_write_text(root / "extrapolation.json", json.dumps(out, indent=1) + "\n")
    return out


def _letters_outside(name: str, heights, trials: int, duration_s: float, lo, hi, period_s: float) -> dict:
    """The condition's operator writes ``trials`` letters at each height (seed ``EXTRAPOLATION_SEED``);
    per height ("85") their angles, every ``period_s`` [s], against the training range [lo, hi]."""
    letters = collect(
        heights,
        trials,
        duration_s,
        EXTRAPOLATION_SEED,
        progress=False,
        operator=condition_operator(name),
        device=CONDITIONS[name][0],
    )
    return {
        f"{h:g}": _pooled([_measure(d.resample(period_s).theta_s, lo, hi) for d in letters if d.paper_height_mm == h])
        for h in heights
    }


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


def wider_range_check(
    root: str | Path = "results/conditions",
    name: str = "ideal-today",
    models: Sequence[str] = ("plt",),
    seeds: Sequence[int] = TRAINING_SEEDS,
    input_noise: float = 0.3,
    trained_mm: Sequence[float] = WIDER_TRAINED_MM,
    heights_mm: Sequence[float] = WIDER_EVAL_MM,
    trials: int = 15,
    eval_seeds: int = 5,
    duration_s: float = 45.0,
    epochs: int | None = None,
    progress: bool = True,
) -> dict:
    """Train on ``trained_mm`` instead of 10/40/70 mm and write at ``heights_mm``: does 85 mm write once
    its poses are inside the training range? Demonstrations (``trials`` per height, seed 0, the
    condition's operator and device) in ``root/<name>/wider/demos``, checkpoints beside them; every
    stage resumes. Writes ``root/<name>/wider/wider.json`` (the evaluation, ``ProtocolResult.to_dict``,
    and the share of an 85 mm letter outside the new range) and returns it."""
    condition_operator(name)  # an unknown condition fails here, before any folder is made
    for i, h in enumerate(trained_mm):
        check_range(f"trained_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    root = Path(root)
    folder = writable_dir(root / name / "wider")
    device = CONDITIONS[name][0]
    demos = condition_demos(name, root, trials, progress=progress, heights_mm=trained_mm, folder=folder / "demos")
    train_seeds(models, seeds, folder, demos, epochs, input_noise, progress=progress)
    protocol = Protocol(tuple(heights_mm), eval_seeds, duration_s, device)
    res = evaluate_seeds(seed_checkpoints(models, seeds, folder), protocol, folder / "_cache", progress=progress)
    trained = Dataset.load(demos / DATASET_NAME)
    lo, hi = pose_range(trained.stack("theta_s"))
    goal = _letters_outside(name, [GOAL_HEIGHT_MM], 3, TRIAL_S, lo, hi, trained[0].period_s)
    result = res.to_dict()
    result["checkpoints"] = {m: [str(Path(c).relative_to(root)) for c in cs] for m, cs in result["checkpoints"].items()}
    out = {
        "condition": name,
        "trained_mm": [float(h) for h in trained_mm],
        "input_noise": input_noise,
        "outside_at_goal": goal[f"{GOAL_HEIGHT_MM:g}"],
        "result": result,  # checkpoints relative to root
    }
    atomic_write_text(folder / "wider.json", json.dumps(out, indent=1) + "\n")
    return out


def _lift(lift_mm, period_s: float, contact) -> dict:
    """A run's pen lift (T,) [mm above the paper] after ``PEN_SKIP_S``: its pen-up height [mm]
    (``PEN_QUANTILE`` of it) and the share of ticks in ``contact`` (T,)."""
    keep = slice(round(PEN_SKIP_S / period_s), None)
    return {
        "pen_up_mm": round(float(np.quantile(lift_mm[keep], PEN_QUANTILE)), 2),
        "contact": round(float(np.mean(contact[keep])), 3),
    }


def pen_heights(
    checkpoints: Sequence[str | Path],
    heights_mm: Sequence[float],
    seed: int = 0,
    duration_s: float = TRIAL_S * 3,
    data: str | Path | None = None,
) -> dict:
    """How high the pen lifts between strokes when the model writes alone, beside the demonstrations.

    checkpoints: one checkpoint, or several that write as one (``models.Ensemble``); it writes at
    ``heights_mm`` with ``seed``'s sensor noise for ``duration_s`` [s]. Per height: the pen-up height
    [mm above the paper] and the share of 20 ms ticks with the pen on the paper (contact force above
    the ink threshold), both after the start pose. The demonstrations (``data``/demos_20ms, default
    the shipped ones) give the same per trained height, with contact read as a lift under ``PEN_DOWN_MM``,
    and ``highest_tip_as_paper_mm``: the highest the slave's tip goes in any of them after the start
    pose, as the paper height it would touch. A paper above that asks for a pen-up pose the data
    never hold.
    """
    paths = [Path(p) for p in checkpoints]
    if not paths:
        raise ValueError("checkpoints is empty: give one checkpoint, or several that write as one")
    heights = [float(h) for h in heights_mm]
    for i, h in enumerate(heights):
        check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    policy = load_checkpoint(paths[0]).model if len(paths) == 1 else Ensemble.load(paths)
    demos = Dataset.load((Path(data) if data is not None else data_path("demos")) / DATASET_NAME)
    period_s = demos[0].period_s
    skip = round(PEN_SKIP_S / period_s)
    trained, top_mm = {}, -np.inf
    for h in sorted({d.paper_height_mm for d in demos}):
        lifts = [pen_lift_mm(d.theta_s, h) for d in demos.at_height(h)]
        runs = [_lift(lift, period_s, lift < PEN_DOWN_MM) for lift in lifts]
        trained[f"{h:g}"] = {k: round(float(np.mean([r[k] for r in runs])), 3) for k in ("pen_up_mm", "contact")}
        top_mm = max(top_mm, h + max(float(lift[skip:].max()) for lift in lifts))  # the tip, as a paper height
    trials = run_autonomous(policy.stepper(), heights, duration_s, seed=seed, progress=False)
    written = {
        f"{h:g}": _lift(pen_lift_mm(tr.slave[:, :3], h), period_s, tr.contact_force_n > INK_THRESHOLD_N)
        for h, tr in zip(heights, trials, strict=True)
    }
    return {
        "checkpoints": [str(p) for p in paths],
        "model": policy.name,
        "seed": seed,
        "duration_s": duration_s,
        "pen_quantile": PEN_QUANTILE,
        "skip_s": PEN_SKIP_S,
        "demonstrations": trained,
        "highest_tip_as_paper_mm": round(top_mm, 2),
        "written": written,
    }
