"""The successors' benchmark: all five models under the protocol, and the sudden height change.

Every model's training seeds (``data/models/seeds/{model}_seed{k}.pt``, ``python -m lettersim
train --seeds 0 1 2 3 4 --out data/models/seeds``) write alone at 10-100 mm x the evaluation seeds
(``protocol.Protocol``, the strict score), and each seed meets the sudden height change of Fig. 11 (55 -> 40 mm at 7 s,
``experiments.height_change``). Per model and height group (the trained heights, those between
them, 85 mm, 100 mm): the letters that succeed, pooled with a Wilson interval and per training
seed, the verdict by the claims' rules (``claims.WRITES_RATE`` ...: "writes", "fails" or
"neither") and, against PLT, the permutation p of the per-seed shares. The height change: how
many seeds write on through it, the move of theta2 and the change of tau_res2 relative to the
writing torque, with t intervals over the training seeds, as claim C5 reads PLT's.

``python -m lettersim study benchmark --out results/benchmark.json`` writes it (``reproduce`` too, sharing
the claims' cache, so CONV, MD and PLT are evaluated once); the README's five-model table comes
from the shipped ``data/results/benchmark.json`` (``lettersim.studies.results``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lettersim.experiments import height_change_once, height_changes_at_once
from lettersim.metrics import permutation_test, t_interval
from lettersim.params import TRAINED_HEIGHTS_MM
from lettersim.studies.protocol import TRAINING_SEEDS, Protocol, ProtocolResult, evaluate_seeds, seed_checkpoints
from lettersim.studies.verdicts import FAILS_HI, P_SIGNIFICANT, WRITES_LO, WRITES_RATE, verdict

__all__ = [
    "BENCHMARK_MODELS",
    "HEIGHT_GROUPS",
    "against_plt",
    "benchmark_table",
    "group_rates",
    "measure_benchmark",
    "verdict",
    "verdicts",
]

BENCHMARK_MODELS = ("conv", "md", "plt", "act", "ar")
NAMES = {"conv": "CONV", "md": "MD", "plt": "PLT", "act": "ACT", "ar": "AR"}
HEIGHT_GROUPS = {  # Sec. V-B's heights: those the demonstrations had, those between, those above
    "trained": TRAINED_HEIGHTS_MM,
    "between": (25.0, 55.0),
    "85 mm": (85.0,),
    "100 mm": (100.0,),
}


def verdicts(bench: dict) -> dict:
    """{model: {height group: verdict}} of a benchmark (the command's and reproduce's summary)."""
    return {m: {g: r["verdict"] for g, r in rows.items()} for m, rows in bench["groups"].items()}


def group_rates(result: ProtocolResult, models: Sequence[str]) -> dict:
    """Per model and height group (those of the protocol only) the pooled success, its verdict, and p against PLT."""
    heights = set(result.protocol.heights_mm)
    out = {}
    for m in models:
        rows = {}
        for name, hs in HEIGHT_GROUPS.items():
            hs = [h for h in hs if h in heights]
            if not hs:
                continue
            r = result.pooled(m, hs)
            row = r.to_dict() | {"heights_mm": hs, "verdict": verdict(r.rate, r.lo, r.hi)}
            if m != "plt" and "plt" in models:
                seeds = [[p[2] for p in x.per_seed] for x in (r, result.pooled("plt", hs))]
                row["p_vs_plt"] = round(permutation_test(*seeds), 4)
            rows[name] = row
        out[m] = rows
    return out


def _interval(x: list) -> list | None:
    """The t interval over the seeds, or None with fewer than two (JSON has no NaN)."""
    return t_interval(x) if len(x) >= 2 else None


def _change(paths: Sequence, n_eval: int, progress: bool) -> dict:
    """The height change of every training seed, as claim C5 reads PLT's (seeds writing together for
    0.2 s or more), except that tau_res2's change is the mean of |change| / writing torque per seed,
    where C5 takes |mean of change / writing torque|."""
    dth, dta, writing = [], [], 0
    for p in paths:
        c = height_change_once(p, n_eval, progress)
        ok = c.both_writing_s >= 0.2
        if ok.any():
            writing += 1
            dth.append(float(np.mean(c.dtheta2_rad[ok])))
            dta.append(float(np.mean(np.abs(c.dtau2_nm[ok]) / c.tau2_writing_nm[ok])))
        first = c
    return {
        "from_mm": first.from_mm,
        "to_mm": first.to_mm,
        "seeds_writing_through": writing,
        "seeds": len(paths),
        "dtheta2_rad": {"mean": float(np.mean(dth)) if dth else None, "t95": _interval(dth)},
        "dtau2_rel": {"mean": float(np.mean(dta)) if dta else None, "t95": _interval(dta)},
    }


def measure_benchmark(
    fast: bool = False,
    seeds_dir=None,
    cache=None,
    models: Sequence[str] = BENCHMARK_MODELS,
    progress: bool = False,
    jobs: int = 1,
) -> dict:
    """The five-model benchmark as ``reproduce`` runs it; ``fast``: the claims' FAST protocol (25/55/85/100 mm,
    one evaluation seed, one 15 s letter) and one height-change seed. Raises FileNotFoundError naming
    the missing training seed (and the command that makes it). ``jobs``: training seeds evaluated
    at once (``protocol.evaluate_seeds``)."""
    ckpts = seed_checkpoints(models, TRAINING_SEEDS, seeds_dir)
    protocol = Protocol.sized(fast)
    result = evaluate_seeds(ckpts, protocol, cache=cache, progress=progress, jobs=jobs)
    n_eval = 1 if fast else 5
    height_changes_at_once([p for m in models for p in ckpts[m]], n_eval, jobs)
    return {
        "fast": bool(fast),
        "rules": {
            "writes": f"pooled success >= {WRITES_RATE:.0%} and Wilson lower bound >= {WRITES_LO:.0%}",
            "fails": f"Wilson upper bound < {FAILS_HI:.0%}",
            "differs": f"permutation test on per-training-seed shares, p < {P_SIGNIFICANT}",
        },
        "protocol": result.to_dict(),
        "groups": group_rates(result, models),
        "height_change": {m: _change(ckpts[m], n_eval, progress) for m in models},
    }


def _pct(row: dict) -> str:
    lo, hi = row["wilson95"]
    p = f"; p = {row['p_vs_plt']:.3f}" if "p_vs_plt" in row else ""
    return f"{row['rate']:.0%} [{lo:.0%}, {hi:.0%}] {row['verdict']}{p}"


def benchmark_table(bench: dict) -> list[str]:
    """Markdown rows: per model the pooled success per height group (interval, verdict, p against PLT)
    and the height change (seeds writing through it; tau_res2's change relative to writing)."""
    groups = [g for g in HEIGHT_GROUPS if any(g in rows for rows in bench["groups"].values())]
    lines = [
        "| model | " + " | ".join(groups) + " | height change: seeds writing through | τ2 change |",
        "|---" * (len(groups) + 3) + "|",
    ]
    for m, rows in bench["groups"].items():
        c = bench["height_change"][m]
        tau = c["dtau2_rel"]["mean"]
        cells = [_pct(rows[g]) if g in rows else "–" for g in groups]
        tau_cell = "–" if tau is None else f"{tau:.0%}"
        lines.append(
            f"| {NAMES.get(m, m)} | " + " | ".join(cells) + f" | {c['seeds_writing_through']} of {c['seeds']} | "
            f"{tau_cell} |"
        )
    return lines


def against_plt(bench: dict) -> list[str]:
    """One line per model other than PLT and height group: its success beside PLT's and whether it
    writes better ("better"/"worse": p < ``P_SIGNIFICANT`` by the permutation test, else "no difference")."""
    plt = bench["groups"].get("plt")
    if plt is None:
        raise ValueError("the benchmark has no PLT to compare with: run it with --models ... plt")
    lines = []
    for m, rows in bench["groups"].items():
        if m == "plt":
            continue
        for g, r in rows.items():
            base = plt[g]["rate"]
            word = "no difference"
            if r["p_vs_plt"] < P_SIGNIFICANT:
                word = "better" if r["rate"] > base else "worse"
            name, p = NAMES.get(m, m), r["p_vs_plt"]
            lines.append(f"{name} against PLT, {g}: {r['rate']:.0%} against {base:.0%}, p = {p:.3f}: {word}")
    return lines
