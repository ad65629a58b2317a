"""Does every training seed write? The goal's figures, per candidate recipe and model, from protocol results.

The goal, fixed before the candidates ran: at the trained heights (10/40/70 mm) the pooled share of
letters that succeed >= 90 % with a Wilson lower bound >= 85 %, and every training seed >= 60 %; at
25 and 55 mm >= 85 % each; then 78 and 85 mm reported (the paper's extrapolation, goal >= 80 % at
85 mm). ``goal_rows`` reads ``ProtocolResult.to_dict()`` files (``evaluate --protocol``, or
``claims.json``'s ``protocol``) and ``goal_table`` writes the Markdown table of docs/every_seed.md.
"""

from __future__ import annotations

import json
from pathlib import Path

from lettersim.metrics import success_rate
from lettersim.params import TRAINED_HEIGHTS_MM

__all__ = ["BETWEEN_MM", "GOAL", "goal_rows", "goal_table"]

BETWEEN_MM = (25.0, 55.0)
GOAL = {"trained": 0.90, "trained_lo": 0.85, "every_seed": 0.60, "between": 0.85, "at_85": 0.80}


def _pooled(rows: dict, heights) -> tuple:
    cells = [rows[f"{h:g}"]["per_training_seed"] for h in heights]
    per_seed = [(sum(c[k]["successes"] for c in cells), sum(c[k]["n"] for c in cells)) for k in range(len(cells[0]))]
    return success_rate(per_seed)


def goal_rows(path: str | Path, candidate: str) -> list[dict]:
    """One row per model of a protocol file: the trained heights pooled and per seed, 25, 55, 78 (where
    evaluated) and 85 mm, and whether the goal is met."""
    data = json.loads(Path(path).read_text())
    if "models" not in data:  # claims.json: the protocol's result sits under "protocol"
        data = data["protocol"]
    out = []
    for model, rows in data["models"].items():
        trained = _pooled(rows, TRAINED_HEIGHTS_MM)
        seeds = [r for _, _, r, _, _ in trained.per_seed]
        at = {h: _pooled(rows, (h,)) for h in (*BETWEEN_MM, 78.0, 85.0) if f"{h:g}" in rows}
        met = (
            trained.rate >= GOAL["trained"]
            and trained.lo >= GOAL["trained_lo"]
            and min(seeds) >= GOAL["every_seed"]
            and all(at[h].rate >= GOAL["between"] for h in BETWEEN_MM)
        )
        out.append({"candidate": candidate, "model": model, "trained": trained, "seeds": seeds, "at": at, "met": met})
    return out


def _rate(r) -> str:
    return f"{r.rate:.0%} [{r.lo:.0%}, {r.hi:.0%}]"


def goal_table(rows: list[dict]) -> str:
    """The Markdown table: candidate, model, trained heights pooled and per seed, 25/55/78/85 mm, goal met."""
    lines = [
        "| candidate | model | 10/40/70 mm pooled | per training seed | 25 mm | 55 mm | 78 mm | 85 mm | goal |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [_rate(r["at"][h]) if h in r["at"] else "-" for h in (*BETWEEN_MM, 78.0, 85.0)]
        seeds = " / ".join(f"{s:.0%}" for s in r["seeds"])
        met = "**met**" if r["met"] else "not met"
        lines.append(
            f"| {r['candidate']} | {r['model'].upper()} | {_rate(r['trained'])} | {seeds} | "
            + " | ".join(cells)
            + f" | {met} |"
        )
    return "\n".join(lines)
