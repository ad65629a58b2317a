"""Does a candidate training recipe write as well as the shipped one? ``check_recipe``.

A candidate recipe (``TrainConfig`` changes: fewer updates, a cosine schedule, another batch or
window) is trained once per training seed (``protocol.train_seeds`` into ``out/<tag>/``, resumable),
every checkpoint writes alone at the trained and interpolated heights x evaluation seeds
(``protocol.evaluate_seeds``, the strict score), and the letters are set beside the shipped
recipe's five training seeds under the same protocol: read from ``data/results/claims.json`` when
that file was made with the same evaluation seeds and run length, else evaluated (and cached).

The rule, fixed in code before any candidate ran: per model, the candidate *reaches* the shipped
recipe when, pooled over the heights and training seeds, its share of letters that succeed is at
least the shipped share minus ``MARGIN``, and a permutation test on the per-training-seed shares
(each seed's letters pooled over the heights) does not find it worse (p >= 0.05 whenever it is
lower). It is *fast* when its trainings took ``TARGET_S`` or less on average, as timed by
``fit`` on this machine (a loaded machine reads long: say so beside the figure).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lettersim._io import atomic_write_text, writable_dir
from lettersim.metrics import SuccessRate, permutation_test
from lettersim.models import CLOCK_MODELS, TrainConfig
from lettersim.paths import data_dir, data_path
from lettersim.studies.protocol import (
    TRAINING_SEEDS,
    Protocol,
    evaluate_seeds,
    pooled_stored,
    seed_checkpoints,
    train_seeds,
)
from lettersim.studies.selection import Selection

__all__ = ["CHECK_HEIGHTS_MM", "MARGIN", "TARGET_S", "check_recipe", "load_checks", "recipe_samples", "recipe_tag"]

CHECK_HEIGHTS_MM = (10.0, 25.0, 40.0, 55.0, 70.0)  # the trained heights and the two between them
MARGIN = 0.05  # a candidate may succeed this much less often (pooled share) and still reach the recipe
TARGET_S = 60.0  # a writing model in a minute on 2 cores
ALPHA = 0.05


def recipe_tag(epochs: int | None, recipe: dict) -> str:
    """A folder name for a candidate: its changes in a fixed order, e.g. ``epochs600_lr0.003_lr_schedulecosine``."""
    items = ({"epochs": epochs} if epochs is not None else {}) | dict(sorted(recipe.items()))
    return "_".join(f"{k}{v:g}" if isinstance(v, float) else f"{k}{v}" for k, v in items.items()) or "shipped"


def _from_claims(model: str, protocol: Protocol, claims_path: Path) -> SuccessRate | None:
    """The shipped seeds' pooled rate from claims.json, if it was made with ``protocol``."""
    try:
        stored = json.loads(claims_path.read_text())["protocol"]
        same = stored["protocol"]["eval_seeds"] == protocol.eval_seeds
        same &= stored["protocol"]["duration_s"] == protocol.duration_s
        same &= stored["protocol"].get("device", "ideal") == protocol.device
        rate = pooled_stored(stored["models"][model], protocol.heights_mm)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return rate if same else None


def _summary(rate: SuccessRate) -> dict:
    """The record's form of a pooled rate: its per-seed shares as plain numbers (the permutation's units)."""
    return rate.to_dict() | {"per_training_seed": [round(r, 4) for _, _, r, _, _ in rate.per_seed]}


def check_recipe(
    recipe: dict,
    epochs: int | None = None,
    models: Sequence[str] = ("plt",),
    seeds: Sequence[int] = TRAINING_SEEDS,
    out: str | Path = "results/recipes",
    protocol: Protocol = Protocol(CHECK_HEIGHTS_MM),
    data: str | Path | None = None,
    shipped_seeds: str | Path | None = None,
    claims: str | Path | None = None,
    progress: bool = True,
    select: Selection | None = None,
) -> dict:
    """Train ``recipe`` (TrainConfig changes; ``epochs`` updates) per seed, score it beside the shipped recipe.

    Writes ``out/<tag>/recipe_check.json`` (atomically) and returns it: per model the candidate's
    and the shipped recipe's pooled success with its Wilson 95 % interval and per-seed shares, the
    permutation p, the candidate's mean training wall time [s], ``reaches`` and ``fast``.
    """
    TrainConfig(**(({"epochs": epochs} if epochs is not None else {}) | recipe))  # a bad recipe fails here, not later
    tag = recipe_tag(epochs, recipe)
    if select is not None:  # the weights chosen by rollouts: not a TrainConfig change, so said in the tag
        tag = f"select{select.every}" if tag == "shipped" else f"select{select.every}_{tag}"
    if any(m in CLOCK_MODELS for m in models):  # the clock is the model's, not the TrainConfig's: say it in the tag
        tag = "clock" if tag == "shipped" else f"clock_{tag}"
    other_data = data is not None and Path(data).resolve() != data_path("demos").resolve()
    if other_data:  # other demonstrations (DART's, DAgger's): the data's folder names the candidate
        tag = Path(data).name if tag == "shipped" else f"{Path(data).name}_{tag}"
    folder = writable_dir(Path(out) / tag)
    trained = train_seeds(models, seeds, folder, data, epochs, progress=progress, recipe=recipe, select=select)
    cand = evaluate_seeds(seed_checkpoints(models, seeds, folder), protocol, folder / "_cache", progress)
    claims_path = Path(claims) if claims is not None else data_dir() / "results" / "claims.json"
    result = {
        "recipe": ({"epochs": epochs} if epochs is not None else {}) | recipe,
        "tag": folder.name,
        "protocol": {"heights_mm": list(protocol.heights_mm), "eval_seeds": protocol.eval_seeds},
        "rule": f"reaches: pooled share >= shipped - {MARGIN:g} and, if lower, permutation p >= {ALPHA:g}; "
        f"fast: mean training <= {TARGET_S:g} s",
        "selection": None if select is None else select.key() | {"rule": select.rule},
        "data": {"folder": str(data)} if other_data else None,
        "per_seed_training_s": [s["wall_s"] for s in trained],
        "models": {},
    }
    for i, m in enumerate(models):
        base = m.removesuffix("-t") if m in CLOCK_MODELS else m  # a clock model is set beside the paper's model
        shipped = _from_claims(base, protocol, claims_path) if shipped_seeds is None else None
        source = f"{claims_path} (its protocol)"
        if shipped is None:
            checkpoints = seed_checkpoints((base,), seeds, shipped_seeds)
            ship = evaluate_seeds(checkpoints, protocol, folder / "_shipped", progress)
            shipped, source = ship.pooled(base, protocol.heights_mm), "the shipped seeds, evaluated"
        a, b = _summary(cand.pooled(m, protocol.heights_mm)), _summary(shipped)
        p = permutation_test(a["per_training_seed"], b["per_training_seed"])
        mean_s = float(np.mean([s["wall_s"] for s in trained[i * len(seeds) : (i + 1) * len(seeds)]]))
        reaches = a["rate"] >= b["rate"] - MARGIN and (a["rate"] >= b["rate"] or p >= ALPHA)
        result["models"][m] = {
            "candidate": a,
            "shipped": b | {"from": source},
            "p": round(p, 4),
            "mean_training_s": round(mean_s, 1),
            "reaches": bool(reaches),
            "fast": bool(mean_s <= TARGET_S),
        }
    atomic_write_text(folder / "recipe_check.json", json.dumps(result, indent=1) + "\n")
    return result


def recipe_samples(recipe: dict) -> int:
    """Samples one training processes (updates x windows x window length): the recipe's cost on any
    machine, where its seconds depend on the CPU and what else runs (``recipe`` as stored, its
    other fields the shipped ``TrainConfig``'s)."""
    cfg = TrainConfig(**recipe)
    return cfg.epochs * cfg.batch_windows * cfg.window_len


def load_checks(folder: str | Path | None = None) -> list[dict]:
    """The recipe checks in ``folder`` (default: the shipped ``data/results/recipes/``; one
    ``recipe_check.json`` each, named by its tag), in order of their cost (``recipe_samples``)."""
    folder = Path(folder) if folder is not None else data_dir() / "results" / "recipes"
    files = sorted(folder.glob("*.json"))
    if not files:
        raise FileNotFoundError(
            f"no recipe checks in {folder}: make them with `python -m lettersim study recipe --models plt ...`"
        )
    checks = [json.loads(f.read_text()) for f in files]
    return sorted(checks, key=lambda c: (recipe_samples(c["recipe"]), c["tag"]))
