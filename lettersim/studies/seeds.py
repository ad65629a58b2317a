"""Why one training writes and another does not: each training seed's one-step fit beside its letters.

``seed_table`` sets, per model and training seed, what the training itself can see (the final
validation loss, and the one-step error on held-out trials relative to copying the slave) beside
what only the closed loop shows (the share of letters that succeed at the trained heights and
between them, from the protocol's results in ``claims.json``). If the one-step figures told the
writing seeds from the others, a validation loss would be enough to pick a training; they do not.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from lettersim.paths import data_dir
from lettersim.studies.protocol import TRAINING_SEEDS, seed_checkpoint

__all__ = ["WRITING_HEIGHTS_MM", "seed_table"]

WRITING_HEIGHTS_MM = (10.0, 25.0, 40.0, 55.0, 70.0)  # the trained heights and those between them


def seed_table(
    models: Sequence[str] = ("conv", "md", "plt"),
    seeds: Sequence[int] = TRAINING_SEEDS,
    seeds_dir: str | Path | None = None,
    claims: str | Path | None = None,
) -> list[dict]:
    """Per (model, training seed): ``val_loss`` (normalised MSE), ``one_step_vs_copy`` (the held-out
    one-step RMSE of theta over copying the slave's) and ``success``
    (letters that succeed / letters at 10-70 mm, ``successes`` and ``n``)."""
    claims_path = Path(claims) if claims is not None else data_dir() / "results" / "claims.json"
    per_model = json.loads(claims_path.read_text())["protocol"]["models"]
    rows = []
    for m in models:
        for i, s in enumerate(seeds):
            info = json.loads(seed_checkpoint(m, s, seeds_dir).with_suffix(".json").read_text())
            cells = [per_model[m][f"{h:g}"]["per_training_seed"][i] for h in WRITING_HEIGHTS_MM]
            ok, n = sum(c["successes"] for c in cells), sum(c["n"] for c in cells)
            ratio = info["one_step_rmse_val"]["theta"] / info["copy_slave_rmse_val"]["theta"]
            rows.append(
                {
                    "model": m,
                    "seed": int(s),
                    "val_loss": float(info["final_val_loss"]),
                    "one_step_vs_copy": float(ratio),
                    "successes": int(ok),
                    "n": int(n),
                    "success": ok / n,
                }
            )
    return rows
