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

import numpy as np

from lettersim._io import atomic_write_text
from lettersim.metrics import letters_in_run, permutation_test, success_rate
from lettersim.models import RECIPE_MEMBERS
from lettersim.params import LONG_PERIOD_S, MODEL_PERIOD_S, TRAINED_HEIGHTS_MM
from lettersim.paths import data_path
from lettersim.studies.protocol import PROTOCOL_HEIGHTS_MM, Protocol, ensembles, evaluate_seeds, pooled_stored
from lettersim.studies.recipes import load_checks

__all__ = [
    "BETWEEN_MM",
    "GOAL",
    "RECIPE_SWEEP",
    "checks_table",
    "goal_rows",
    "claims_table",
    "goal_table",
    "heights_table",
    "measure_goal",
    "model_label",
    "page_tables",
    "pen_table",
    "rate_text",
    "sweep_rows",
    "sweep_table",
    "training_text",
    "update_page",
]

BETWEEN_MM = (25.0, 55.0)
GOAL = {"trained": 0.90, "trained_lo": 0.85, "every_seed": 0.60, "between": 0.85, "at_85": 0.80}
RECIPE_DIR = ("models", "recipe")  # the recipe's shipped trainings, under data_dir(): <model>_seed<k>.pt
RECIPE_SEEDS = tuple(range(15))  # five disjoint ensembles of RECIPE_MEMBERS per model
GOAL_HEIGHTS_MM = tuple(sorted((*PROTOCOL_HEIGHTS_MM, 78.0)))  # the protocol's and the goal's 78 mm
# FAST: PLT-T's first ensemble (one unit: evaluated in this process, no workers to start) at the trained
# heights and between them, one 15 s letter each
FAST_GOAL = {
    "models": ("plt-t",),
    "seeds": RECIPE_SEEDS[:RECIPE_MEMBERS],
    "heights_mm": tuple(sorted((*TRAINED_HEIGHTS_MM, *BETWEEN_MM))),
}


def measure_goal(
    fast: bool = False, models=("plt-t", "conv-t", "md-t"), cache=None, jobs: int = 1, progress: bool = False
) -> dict:
    """The every-seed recipe's goal figures from its shipped trainings (``data/models/recipe``): each
    model's ensembles of RECIPE_MEMBERS disjoint seeds under the protocol at GOAL_HEIGHTS_MM
    (``ProtocolResult.to_dict()``, as ``evaluate --protocol --ensemble`` writes it; ``goal_rows`` reads it).
    ``fast``: FAST_GOAL's sizes, one evaluation seed of one 15 s letter."""
    seeds = FAST_GOAL["seeds"] if fast else RECIPE_SEEDS
    models = FAST_GOAL["models"] if fast else tuple(models)
    units = {
        f"{m} x{RECIPE_MEMBERS}": ensembles([data_path(*RECIPE_DIR, f"{m}_seed{k}.pt") for k in seeds], RECIPE_MEMBERS)
        for m in models
    }
    protocol = Protocol(FAST_GOAL["heights_mm"], 1, 15.0) if fast else Protocol(GOAL_HEIGHTS_MM)
    return evaluate_seeds(units, protocol, cache=cache, progress=progress, jobs=jobs).to_dict()


def goal_rows(path: str | Path, candidate: str) -> list[dict]:
    """One row per model of a protocol file: the trained heights pooled and per seed, 25, 55, 78 (where
    evaluated) and 85 mm, whether the goal is met and whether its part at 25 and 55 mm is, and the units'
    trainings (``ProtocolResult.training``: updates, windows and wall seconds per unit; None where not recorded)."""
    data = json.loads(Path(path).read_text())
    if "models" not in data:  # claims.json: the protocol's result sits under "protocol"
        data = data["protocol"]
    out = []
    for model, rows in data["models"].items():
        trained = pooled_stored(rows, TRAINED_HEIGHTS_MM)
        seeds = [r for _, _, r, _, _ in trained.per_seed]
        at = {h: pooled_stored(rows, (h,)) for h in (*BETWEEN_MM, 78.0, 85.0) if f"{h:g}" in rows}
        between_met = all(h in at and at[h].rate >= GOAL["between"] for h in BETWEEN_MM)
        met = (
            trained.rate >= GOAL["trained"]
            and trained.lo >= GOAL["trained_lo"]
            and min(seeds) >= GOAL["every_seed"]
            and between_met
        )
        row = {"candidate": candidate, "model": model, "trained": trained, "seeds": seeds, "at": at, "met": met}
        row["training"] = data.get("training", {}).get(model)
        out.append(row | {"between_met": between_met})
    return out


def model_label(key: str) -> str:
    """A protocol file's model key as the tables name it: ``plt-t`` -> PLT-T, ``plt-t x3`` -> PLT-T x3."""
    name, _, rest = key.partition(" ")
    return name.upper() + (f" {rest}" if rest else "")


def rate_text(r) -> str:
    """A pooled rate with its Wilson 95 % interval: ``34% [28%, 40%]``."""
    return f"{r.rate:.0%} [{r.lo:.0%}, {r.hi:.0%}]"


def training_text(units: list | None) -> str:
    """A candidate's training per unit: ``2100 updates of 100x300, 462 s`` (the median of its units' wall
    seconds, as measured where each was trained); ``-`` where a unit's training was not recorded."""
    if not units or any(u is None for u in units):
        return "-"
    count = "/".join(str(n) for n in sorted({u["updates"] for u in units}))
    windows = "/".join(dict.fromkeys(u["windows"] for u in units))
    return f"{count} updates of {windows}, {float(np.median([u['wall_s'] for u in units])):.0f} s"


def goal_table(rows: list[dict]) -> str:
    """The Markdown table: candidate, model, trained heights pooled and per seed, 25/55/78/85 mm, goal met,
    and a unit's training (``training_text``)."""
    lines = [
        "| candidate | model | 10/40/70 mm pooled | per training seed | 25 mm | 55 mm | 78 mm | 85 mm | goal "
        "| training a unit |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [rate_text(r["at"][h]) if h in r["at"] else "-" for h in (*BETWEEN_MM, 78.0, 85.0)]
        seeds = " / ".join(f"{s:.0%}" for s in r["seeds"])
        met = "**met**" if r["met"] else "not met"
        lines.append(
            f"| {r['candidate']} | {model_label(r['model'])} | {rate_text(r['trained'])} | {seeds} | "
            + " | ".join(cells)
            + f" | {met} | {training_text(r.get('training'))} |"
        )
    return "\n".join(lines)


def checks_table(checks: list[dict]) -> str:
    """Every recipe check (``recipes.load_checks``) as Markdown rows: its tag, each model's pooled
    share at 10-70 mm with its interval and per seed, the permutation p against the shipped recipe's
    seeds, the mean training time and the verdict of the recipe check's rule."""
    lines = [
        "| candidate (tag) | model | 10-70 mm pooled | per training seed | p | training [s] | recipe rule |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in checks:
        for model, r in c["models"].items():
            a = r["candidate"]
            seeds = " / ".join(f"{s:.0%}" for s in a["per_training_seed"])
            verdict = "reaches" if r["reaches"] else "does not reach"
            lines.append(
                f"| `{c['tag']}` | {model.upper()} | {a['rate']:.0%} [{a['wilson95'][0]:.0%}, {a['wilson95'][1]:.0%}] "
                f"of {a['n']} | {seeds} | {r['p']:.2f} | {r['mean_training_s']:.0f} | {verdict} |"
            )
    return "\n".join(lines)


EVERY_SEED_DIR = ("results", "every_seed")
# the candidates measured under the whole protocol: (label, file under data_dir()); the shipped recipe's
# results are the claims', the others' lie in EVERY_SEED_DIR under the names keyed here
PROTOCOL_FILES = (("shipped (the paper's nine inputs)", ("results", "claims.json")),) + tuple(
    (label, (*EVERY_SEED_DIR, name))
    for name, label in {
        "clock_protocol.json": "clock (tenth input: the time in the letter)",
        "clock_more_protocol.json": "clock, training seeds 5-14 (the ensembles' other members, alone)",
        "clock700_protocol.json": "clock, 700 updates (a third of the recipe's 2000)",
        "clock700_cm_protocol.json": "clock, 700 updates: CONV-T's and MD-T's",
        "clock700_ensemble_protocol.json": "ensemble of three 700-update clock trainings (2100 updates in all)",
        "clock700_cm_ensemble_protocol.json": "ensemble of three 700-update clock trainings: CONV-T's and MD-T's",
        "clock700_other_seeds_protocol.json": "the same, PLT-T's training seeds 15-20 (two ensembles)",
        "clock300_ensemble_protocol.json": "ensemble of three 300-update clock trainings (900 updates, about 57 s)",
        "clock700_w40_protocol.json": "ensemble of three 700-update clock trainings of 40 windows an update",
        "clock700_w40_other_seeds_protocol.json": "the same, training seeds 15-20 (two ensembles)",
        "clock700_w32_protocol.json": "the quick recipe: three 700-update clock trainings of 32 windows an update",
        "clock700_w32_other_seeds_protocol.json": "the quick recipe, training seeds 15-20 (two ensembles)",
        "clock700_w32_cm_protocol.json": "the quick recipe: CONV-T's and MD-T's",
        "dart_protocol.json": "DART (pushes on the slave while collecting)",
        "dagger_protocol.json": "DAgger, one round (HG-DAgger's takeover from the shipped PLT seeds, 45 letters added)",
        "selection_protocol.json": "weights chosen by rollouts at 10/40/70 mm (every 200 updates, seeds from 1000)",
        "ensemble_protocol.json": "ensemble: the mean of three clock trainings (disjoint seeds 0-2, 3-5, ...)",
        "ensemble_cm_protocol.json": "ensemble: CONV-T's and MD-T's, as PLT-T's (disjoint seeds 0-2, 3-5, ...)",
    }.items()
)
# C1-C3 asked of other models: (heading, file in EVERY_SEED_DIR)
CLAIMS_FILES = (
    ("The clock variants, one training each", (*EVERY_SEED_DIR, "clock_claims.json")),
    ("The clock variants as ensembles of three trainings", (*EVERY_SEED_DIR, "ensemble_claims.json")),
    (
        "The clock variants as ensembles of three 700-update trainings (the recipe that meets the goal's PLT part)",
        (*EVERY_SEED_DIR, "clock700_ensemble_claims.json"),
    ),
    (
        "The quick recipe: the same with 32 windows an update (the letters of its protocol files above)",
        (*EVERY_SEED_DIR, "clock700_w32_claims.json"),
    ),
)
CHECK_FOLDERS = (("results", "recipes"), (*EVERY_SEED_DIR, "checks"))
RECIPE_SWEEP = "sweep_ens700"  # the sweep under the every-seed recipe: its folder in EVERY_SEED_DIR
# the sampling-period sweep asked again under a candidate: (heading, its folder under data_dir())
SWEEP_FOLDERS = (
    (
        "Three 700-update clock trainings writing as one (`study sweep --clock --ensemble 3 --epochs 700`)",
        (*EVERY_SEED_DIR, RECIPE_SWEEP),
    ),
)
MARKERS = {
    "claims": ("<!-- claims:begin -->", "<!-- claims:end -->"),
    "goal": ("<!-- goal:begin -->", "<!-- goal:end -->"),
    "checks": ("<!-- checks:begin -->", "<!-- checks:end -->"),
    "sweep": ("<!-- sweep:begin -->", "<!-- sweep:end -->"),
    "pen": ("<!-- pen:begin -->", "<!-- pen:end -->"),
    "wider": ("<!-- wider:begin -->", "<!-- wider:end -->"),
    "other": ("<!-- other:begin -->", "<!-- other:end -->"),
    "quick": ("<!-- quick:begin -->", "<!-- quick:end -->"),
}
PEN_FILE = (*EVERY_SEED_DIR, "pen_heights.json")
# the recipe's ensembles at heights between the protocol's (a check that it writes in general)
OTHER_HEIGHTS_FILE = (*EVERY_SEED_DIR, "other_heights_protocol.json")
# the same for the recipe with fewer windows an update: (label, file in EVERY_SEED_DIR)
QUICK_HEIGHTS_FILES = (
    ("32 windows, the quick recipe", (*EVERY_SEED_DIR, "clock700_w32_other_heights_protocol.json")),
    ("40 windows", (*EVERY_SEED_DIR, "clock700_w40_other_heights_protocol.json")),
)
# the recipe trained on demonstrations at 10/40/100 mm instead (a test of why 85 mm fails, not a candidate)
WIDER_FILES = (
    (*EVERY_SEED_DIR, "wider", "protocol.json"),
    (*EVERY_SEED_DIR, "wider", "pen_heights.json"),
)


def page_tables(root: Path) -> dict[str, str]:
    """The two generated tables of docs/every_seed.md from the results under ``root`` (a data folder)."""
    rows = [
        r
        for label, parts in PROTOCOL_FILES
        if root.joinpath(*parts).exists()
        for r in goal_rows(root.joinpath(*parts), label)
    ]
    checks = []
    for parts in CHECK_FOLDERS:
        folder = root.joinpath(*parts)
        if folder.is_dir() and any(folder.glob("*.json")):
            checks += load_checks(folder)
    tables = {"goal": goal_table(rows), "checks": checks_table(checks)}
    asked = [(head, root.joinpath(*parts)) for head, parts in CLAIMS_FILES]
    tables["claims"] = (
        "\n\n".join(f"{head}:\n\n" + claims_table(json.loads(f.read_text())) for head, f in asked if f.exists())
        or "(not measured yet)"
    )
    sweeps = [(head, root.joinpath(*parts)) for head, parts in SWEEP_FOLDERS]
    tables["sweep"] = (
        "\n\n".join(f"{head}:\n\n" + sweep_table(sweep_rows(f)) for head, f in sweeps if (f / "summary.json").exists())
        or "(not measured yet)"
    )
    pen = root.joinpath(*PEN_FILE)
    tables["pen"] = pen_table(json.loads(pen.read_text())) if pen.exists() else "(not measured yet)"
    wider, wider_pen = (root.joinpath(*parts) for parts in WIDER_FILES)
    parts = [heights_table(json.loads(wider.read_text())) if wider.exists() else "(not measured yet)"]
    parts += [pen_table(json.loads(wider_pen.read_text()))] if wider_pen.exists() else []
    tables["wider"] = "\n\n".join(parts)
    other = root.joinpath(*OTHER_HEIGHTS_FILE)
    tables["other"] = heights_table(json.loads(other.read_text())) if other.exists() else "(not measured yet)"
    quick = [(label, root.joinpath(*parts)) for label, parts in QUICK_HEIGHTS_FILES]
    quick = [heights_table(json.loads(f.read_text()), label).splitlines() for label, f in quick if f.exists()]
    tables["quick"] = "\n".join(quick[0][:2] + [row for t in quick for row in t[2:]]) if quick else "(not measured yet)"
    return tables


def sweep_rows(folder: str | Path, against: tuple[float, float] = (LONG_PERIOD_S, MODEL_PERIOD_S)) -> list[dict]:
    """Per cell of the sweep in ``folder`` (``summary.json`` and its cell files; only cells that have
    every seed): the periods [s], the letters that succeed pooled over heights and seeds (Wilson 95 %),
    per seed (the mean over heights), per height, the mean F1 per seed, and the permutation p of the
    per-seed success against the cell ``against`` (theta, tau) [s] (default PLT's 400 / 20 ms)."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    letters = letters_in_run(summary["config"]["duration_s"])  # the letters each run was scored on
    rows = []
    for i, th in enumerate(summary["theta_periods_s"]):
        for j, tau in enumerate(summary["tau_periods_s"]):
            names = summary["cells"][i][j]
            if None in names:
                continue
            cells = [json.loads((folder / n).read_text()) for n in names]
            counts = [(round(sum(c["success"]) * letters), letters * len(c["success"])) for c in cells]
            heights = {
                h: success_rate([(round(c["success"][k] * letters), letters) for c in cells])
                for k, h in enumerate(summary["heights_mm"])
            }
            rows.append(
                {
                    "periods_s": (th, tau),
                    "pooled": success_rate(counts),
                    "per_seed": [float(sum(c["success"]) / len(c["success"])) for c in cells],
                    "heights": heights,
                    "f1_per_seed": [c["f1_mean"] for c in cells],
                }
            )
    base = next((r for r in rows if r["periods_s"] == tuple(against)), None)
    for r in rows:
        r["p"] = None if base is None or r is base else permutation_test(r["per_seed"], base["per_seed"])
    return rows


def sweep_table(rows: list[dict]) -> str:
    """``sweep_rows`` as Markdown: hold periods, letters pooled, per seed, per height, F1 (mean ± sd), p."""
    heights = list(rows[0]["heights"]) if rows else []
    head = " | ".join(f"{h:g} mm" for h in heights)
    lines = [
        f"| theta / tau hold [ms] | letters that succeed | per seed | {head} | F1, mean ± sd over seeds | p |",
        "|---" * (5 + len(heights)) + "|",
    ]
    for r in rows:
        th, tau = (round(v * 1e3) for v in r["periods_s"])
        seeds = " / ".join(f"{v:.0%}" for v in r["per_seed"])
        at = " | ".join(rate_text(r["heights"][h]) for h in heights)
        f1 = f"{np.mean(r['f1_per_seed']):.2f} ± {np.std(r['f1_per_seed']):.2f}"
        p = "-" if r["p"] is None else f"{r['p']:.2f}"
        lines.append(f"| {th} / {tau} | {rate_text(r['pooled'])} | {seeds} | {at} | {f1} | {p} |")
    return "\n".join(lines)


def heights_table(result: dict, label: str = "") -> str:
    """A protocol result (``ProtocolResult.to_dict()``) as Markdown: per model the share of letters that
    succeed at each height, pooled over its training seeds (or ensembles), with the Wilson 95 % interval;
    ``label`` follows each model's name in brackets."""
    models = result["models"]
    heights = [float(h) for h in next(iter(models.values()))]
    lines = ["| model | " + " | ".join(f"{h:g} mm" for h in heights) + " |", "|---" * (len(heights) + 1) + "|"]
    for model, rows in models.items():
        cells = " | ".join(rate_text(pooled_stored(rows, (h,))) for h in heights)
        lines.append(f"| {model_label(model)}{f' ({label})' if label else ''} | {cells} |")
    return "\n".join(lines)


def pen_table(got: dict) -> str:
    """``study extrapolation --pen``'s result as Markdown: per model and the demonstrations, the pen-up
    height above the paper [mm] and the share of the time on the paper, per height."""
    heights = got["heights_mm"]
    head = " | ".join(f"{h:g} mm" for h in heights)
    lines = [f"| who | {head} |", "|---" * (len(heights) + 1) + "|"]

    def cell(r: dict | None) -> str:
        return "-" if r is None else f"{round(r['pen_up_mm'], 1) + 0.0:.1f} mm, {r['contact']:.0%} down"

    demos = got["records"][0]["demonstrations"]
    lines.append("| the person (demonstrations) | " + " | ".join(cell(demos.get(f"{h:g}")) for h in heights) + " |")
    for r in got["records"]:
        lines.append(f"| {r['model']} | " + " | ".join(cell(r["written"].get(f"{h:g}")) for h in heights) + " |")
    top = got["records"][0]["highest_tip_as_paper_mm"]
    return (
        "\n".join(lines)
        + f"\n\nThe highest the tip goes in any demonstration after the start pose: a paper at {top:.1f} mm."
    )


def claims_table(asked: dict) -> str:
    """C1-C3 asked of other models (``claims.measure_model_claims``): which model stood where, and each verdict."""
    k = asked.get("ensemble")
    size = f" x{k}" if k else ""
    places = ", ".join(f"{m.upper()}{size} for {p.upper()}" for p, m in asked["models"].items())
    units = ""
    if k:
        seeds = asked["training_seeds"]
        groups = [seeds[i : i + k] for i in range(0, len(seeds), k)]
        units = f" Each unit is the mean of {k} trainings (seeds {', '.join(f'{g[0]}-{g[-1]}' for g in groups)})."
    lines = [f"Models: {places}.{units}", "", "| claim | measured | verdict |", "|---|---|---|"]
    for c in asked["claims"]:
        lines.append(f"| {c['id']}: {c['claim']} | {c['measured']} | **{c['verdict']}** ({c['reason']}) |")
    return "\n".join(lines)


def update_page(page: Path, root: Path, write: bool = True) -> str | None:
    """Put the tables between their markers in ``page``; None if it was current, else what differed."""
    text = page.read_text()
    new = text
    for name, table in page_tables(root).items():
        begin, end = MARKERS[name]
        if new.count(begin) != 1 or new.count(end) != 1:
            raise ValueError(f"{page} needs one {begin} ... {end} pair")
        before, rest = new.split(begin)
        _, after = rest.split(end)
        new = before + begin + "\n" + table + "\n" + end + after
    if new == text:
        return None
    if write:
        atomic_write_text(page, new)
    return f"{page}: its tables differ from the results under {root}"
