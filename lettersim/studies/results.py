"""The headline figures: computed by ``reproduce``, shipped in ``data/results/headline.json``,
and written into the README's results section from there (never typed).

``headline(summary)`` picks the figures out of ``reproduce``'s summary; ``readme_section`` renders
them (with the shipped sampling-period sweep's summary) as Markdown; ``update_readme`` replaces the
text between the README's markers and ``readme_mismatch`` says whether the README disagrees with
the shipped file (a test calls it). ``python tools/readme_results.py`` does the writing.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lettersim._io import atomic_write_text
from lettersim.models import RECIPE_MEMBER_EPOCHS, RECIPE_MEMBERS
from lettersim.params import MODEL_PERIOD_S, TRAINED_HEIGHTS_MM
from lettersim.studies.benchmark import against_plt, benchmark_table
from lettersim.studies.every_seed import BETWEEN_MM, GOAL, RECIPE_SWEEP, goal_rows, rate_text, sweep_rows
from lettersim.studies.verdicts import P_SIGNIFICANT

__all__ = ["BEGIN", "END", "headline", "load_results", "readme_mismatch", "readme_section", "update_readme"]

BEGIN = "<!-- results:begin (made by tools/readme_results.py from data/results/headline.json; do not edit) -->"
END = "<!-- results:end -->"


def headline(summary: dict) -> dict:
    """The README's figures from ``reproduce``'s summary: per model and height the strict F1 and
    success rate (and the whole-run success before Trust), the plain recipe's, the height change."""
    auto = summary["stages"]["autonomy"]
    keep = ("f1_mean", "f1_std", "success_rate", "letters", "f1_whole_mean", "success_rate_whole")

    def table(per_model: dict) -> dict:
        return {name: {h: {k: row[k] for k in keep} for h, row in rows.items()} for name, rows in per_model.items()}

    change = auto["height_change_plt"]
    return {
        "fast": summary["fast"],
        "sweep": auto["sweep"],
        "models": table(auto["per_model"]),
        "plain": table(auto["per_model_plain"]),
        "successors": table(auto.get("per_model_successors", {})),  # ACT, AR (not yet in the README's section)
        "height_change_plt": {
            "from_mm": change["from_mm"],
            "to_mm": change["to_mm"],
            "seeds_writing_in_both": change["seeds_writing_in_both"],
            "seeds": change["seeds"],
            "dtheta2_rad": change["dtheta2_rad"]["mean"],
            "dtau2_nm": change["dtau2_nm"]["mean"],
            "tau2_writing_nm": change["tau2_writing_nm"]["mean"],
        },
    }


def _cell(row: dict | None) -> str:
    if row is None:
        return "–"
    return f"{row['f1_mean']:.2f} ({row['success_rate']:.0%}; before: {row['success_rate_whole']:.0%})"


def _model_table(models: dict) -> list[str]:
    heights = sorted({float(h) for rows in models.values() for h in rows})
    head = " | ".join(f"{h:g} mm{' (trained)' if h in TRAINED_HEIGHTS_MM else ''}" for h in heights)
    lines = [f"| model | {head} |", "|---" * (len(heights) + 1) + "|"]
    for name, rows in models.items():
        lines.append(f"| {name} | " + " | ".join(_cell(rows.get(f"{h:g}")) for h in heights) + " |")
    return lines


ONE_SEED = (
    "`reproduce`'s `results/table.md` tables the shipped checkpoints alone (training seed 0, one draw of the "
    "weights); read the intervals above."
)


def _every_seed_line(rows: list[dict]) -> str:
    """One sentence from ``every_seed.goal_rows`` of the shipped PLT and the clock's PLT-T (and one more
    for the ensemble of PLT-T trainings, where its row is there)."""
    by = {r["model"]: r for r in rows}
    plt, clock = by["plt"], by["plt-t"]
    return (
        "Every training seed (`docs/every_seed.md`): PLT-T (the time in the letter as a tenth input, not in the "
        f"paper) writes {rate_text(clock['trained'])} at the trained heights (every seed >= {min(clock['seeds']):.0%}) "
        f"against PLT's {rate_text(plt['trained'])} (seeds {min(plt['seeds']):.0%}-{max(plt['seeds']):.0%}); "
        f"{_between(clock)}." + (_ensemble_clause(by[ENSEMBLE]) if ENSEMBLE in by else "")
    )


ENSEMBLE = f"plt-t x{RECIPE_MEMBERS}"  # the ensemble row of the every-seed results: PLT-T trainings as one


def _between(row: dict) -> str:
    """``67% / 60% at 25 / 55 mm (goal 85 %: not met), 19% at 85 mm``."""
    rates = " / ".join(f"{row['at'][h].rate:.0%}" for h in BETWEEN_MM)
    heights = " / ".join(f"{h:g}" for h in BETWEEN_MM)
    return (
        f"{rates} at {heights} mm (goal {GOAL['between']:.0%}: {'met' if row['between_met'] else 'not met'}), "
        f"{row['at'][85.0].rate:.0%} at 85 mm"
    )


def _ensemble_clause(ens: dict) -> str:
    """The ensemble's figures, as the single PLT-T's, with whether the whole goal is met."""
    return (
        f" {RECIPE_MEMBERS} PLT-T trainings of {RECIPE_MEMBER_EPOCHS} updates as one "
        f"({RECIPE_MEMBERS * RECIPE_MEMBER_EPOCHS} updates; {len(ens['seeds'])} of disjoint seeds): "
        f"{rate_text(ens['trained'])} (every ensemble >= {min(ens['seeds']):.0%}), {_between(ens)}; "
        f"the goal at 10-70 mm {'met' if ens['met'] else 'not met'}."
    )


def readme_section(
    head: dict,
    sweep_summary: dict | None = None,
    claims: dict | None = None,
    bench: dict | None = None,
    every_seed: list[dict] | None = None,
    recipe_sweep: list[dict] | None = None,
) -> str:
    """The README's results section (Markdown, between the markers); with ``claims`` (``claims.json``),
    the paper's claims under the protocol first, then with ``bench`` (``benchmark.json``) the
    five models' benchmark; ``recipe_sweep``: the sweep under the every-seed recipe (``sweep_rows``)."""
    s = head["sweep"]
    lines = [
        f"Measured (`python -m lettersim reproduce`: {s['seeds']} evaluation seeds × {s['duration_s']:g} s = "
        f"{int(s['duration_s'] // 15)} letters per height; strict score: the letters' mean F1, and in brackets the "
        "share of letters that succeed, then the share of runs that passed the whole-run score used before):",
        "",
        *_model_table(head["models"]),
        "",
        "The paper's recipe without input noise (`data/models/plain`):",
        "",
        *_model_table(head["plain"]),
    ]
    c = head["height_change_plt"]
    if c["dtheta2_rad"] is not None:
        share = abs(c["dtau2_nm"]) / c["tau2_writing_nm"] if c["tau2_writing_nm"] else float("nan")
        lines += [
            "",
            f"Sudden height change (PLT, {c['from_mm']:g} → {c['to_mm']:g} mm, {c['seeds_writing_in_both']} of "
            f"{c['seeds']} seeds writing in both runs): θ2 moves by {c['dtheta2_rad']:+.3f} rad while τ2 changes by "
            f"{c['dtau2_nm'] * 1e3:+.1f} mN m ({share:.0%} of |τ2| while writing).",
        ]
    if sweep_summary is not None:
        lines += ["", *_sweep_lines(sweep_summary)]
    first = [*(_claim_lines(claims) if claims is not None else []), *(_bench_lines(bench) if bench is not None else [])]
    if first:  # over training seeds: one seed's tables are one draw, so they stay in reproduce's table.md
        sweep = ["", *_sweep_lines(sweep_summary)] if sweep_summary is not None else []
        sweep += ["", _recipe_sweep_line(recipe_sweep)] if recipe_sweep else []
        seeds = ["", _every_seed_line(every_seed)] if every_seed else []
        lines = [*first, *seeds, *sweep, "", ONE_SEED]
    return "\n".join(lines)


def _bench_lines(bench: dict) -> list[str]:
    p = bench["protocol"]
    seeds = max(p["n_training_seeds"].values())
    per = int(p["protocol"]["duration_s"] // 15) * p["protocol"]["eval_seeds"]
    c = next(iter(bench["height_change"].values()))
    return [
        "",
        f"The paper's models and their successors (`python -m lettersim study benchmark`; {seeds} training seeds × "
        f"{per} letters per height, strict score, Wilson 95 % intervals, the claims' rules; p: a permutation test "
        "against PLT on the per-seed shares; the sudden height change "
        f"{c['from_mm']:g} → {c['to_mm']:g} mm of every training seed: how many write on through it, and τ2's change "
        "relative to the writing torque):",
        "",
        *benchmark_table(bench),
        "",
        "Where a successor or MD/CONV writes differently from PLT by that test (p < 0.05; everywhere else the "
        "seeds cannot tell them apart): "
        + ("; ".join(line for line in against_plt(bench) if not line.endswith("no difference")) or "nowhere")
        + ".",
    ]


def _claim_lines(claims: dict) -> list[str]:
    rows = claims["claims"]
    seeds = max((c["n_training_seeds"] for c in rows), default=0)
    lines = [
        f"The paper's claims (`python -m lettersim study claims`; up to {seeds} training seeds per model, success "
        "pooled with Wilson 95 % intervals; the verdict rules are fixed in `lettersim/studies/verdicts.py`):",
        "",
        "| claim | measured | verdict |",
        "|---|---|---|",
    ]
    lines += [f"| {c['id']}: {c['claim']} | {c['measured']} | **{c['verdict']}** ({c['reason']}) |" for c in rows]
    lines += [f"- {m}" for m in claims.get("missing", [])]
    return lines


def _sweep_lines(sw: dict) -> list[str]:
    taus = sw["tau_periods_s"]
    j = taus.index(MODEL_PERIOD_S) if MODEL_PERIOD_S in taus else 0
    strict = sw.get("score") == "strict"
    means = " / ".join(
        f"{row[j]:.2f}" + (f" ({share[j]:.0%})" if strict else "")
        for row, share in zip(sw["f1_mean"], sw["success_rate"], strict=True)
    )
    thetas = "/".join(f"{t * 1e3:g}" for t in sw["theta_periods_s"])
    stds = [row[j] for row in sw["f1_std"]]
    score = sw.get("score", "whole-run registered F1 (before the strict score; not yet re-scored)")
    score = "the strict score; in brackets the share of letters that succeed" if strict else score
    heights = "/".join(f"{h:g}" for h in sw["heights_mm"])
    return [
        f"Sampling periods (`data/sweep`, notebook 07; mean F1 at {heights} mm over "
        f"training seeds {', '.join(str(k) for k in sw['seeds'])}; score: {score}): with τ held {taus[j] * 1e3:g} ms, "
        f"θ (and θ̇) held {thetas} ms give {means}, with a spread over seeds of {min(stds):.2f}–{max(stds):.2f}.",
    ]


def _recipe_sweep_line(rows: list[dict]) -> str:
    """The sweep's cells under the every-seed recipe: per τ hold the share of letters that succeed per θ hold,
    the F1's spread over ensembles, and the cells that differ from PLT's (permutation p < 0.05)."""
    taus = sorted({r["periods_s"][1] for r in rows})
    cols = {tau: [r for r in rows if r["periods_s"][1] == tau] for tau in taus}
    thetas = "/".join(f"{r['periods_s'][0] * 1e3:g}" for r in cols[taus[0]])
    shares = " and ".join(
        "/".join(f"{r['pooled'].rate:.0%}" for r in col) + f" (τ {tau * 1e3:g} ms)" for tau, col in cols.items()
    )
    sds = [float(np.std(r["f1_per_seed"])) for r in rows]
    apart = [
        f"{r['periods_s'][0] * 1e3:g}/{r['periods_s'][1] * 1e3:g} ms"
        for r in rows
        if r["p"] is not None and r["p"] < P_SIGNIFICANT
    ]
    return (
        f"Under the every-seed recipe ({RECIPE_MEMBERS} clock trainings of {RECIPE_MEMBER_EPOCHS} updates "
        f"as one; `docs/every_seed.md`), θ held {thetas} ms write {shares} of the letters, "
        f"F1 spread over seeds {min(sds):.2f}–{max(sds):.2f}; unlike PLT's cell "
        f"(p < {P_SIGNIFICANT:g}): {', '.join(apart) or 'none'}."
    )


def _split(text: str) -> tuple[str, str, str]:
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"the README needs exactly one {BEGIN!r} ... {END!r} pair")
    before, rest = text.split(BEGIN)
    middle, after = rest.split(END)
    return before, middle, after


def load_results(headline_path: Path, sweep_summary_path: Path | None) -> tuple:
    """The headline, the sweep's summary, the claims and the benchmark (``claims.json``, ``benchmark.json``
    beside the headline) and the every-seed rows (``every_seed/clock_protocol.json`` beside it, with the
    claims, and ``every_seed/clock700_ensemble_protocol.json`` where it is there) and, with the claims, the
    sweep under the every-seed recipe (``every_seed/`` + ``RECIPE_SWEEP``), those that are there."""
    head = json.loads(Path(headline_path).read_text())
    sweep = None
    if sweep_summary_path is not None and Path(sweep_summary_path).exists():
        sweep = json.loads(Path(sweep_summary_path).read_text())
    beside = [Path(headline_path).with_name(n) for n in ("claims.json", "benchmark.json")]
    claims, bench = (json.loads(p.read_text()) if p.exists() else None for p in beside)
    clock = Path(headline_path).with_name("every_seed") / "clock_protocol.json"
    ensemble = clock.with_name("clock700_ensemble_protocol.json")
    rows = None
    if claims is not None and clock.exists():
        rows = goal_rows(beside[0], "shipped") + goal_rows(clock, "clock")
        rows += goal_rows(ensemble, "ensemble") if ensemble.exists() else []
    recipe = clock.with_name(RECIPE_SWEEP)
    recipe_sweep = sweep_rows(recipe) if claims is not None and (recipe / "summary.json").exists() else None
    return head, sweep, claims, bench, rows, recipe_sweep


def update_readme(readme: str | Path, headline_path: str | Path, sweep_summary_path: str | Path | None = None) -> bool:
    """Rewrite the README's results section from the files; True if the README changed."""
    readme = Path(readme)
    text = readme.read_text()
    before, middle, after = _split(text)
    new = "\n" + readme_section(*load_results(Path(headline_path), sweep_summary_path)) + "\n"
    if new == middle:
        return False
    atomic_write_text(readme, before + BEGIN + new + END + after)
    return True


def readme_mismatch(
    readme: str | Path, headline_path: str | Path, sweep_summary_path: str | Path | None = None
) -> str | None:
    """None if the README's results section is what the files give; else the first differing line."""
    _, middle, _ = _split(Path(readme).read_text())
    want = readme_section(*load_results(Path(headline_path), sweep_summary_path)).splitlines()
    have = middle.strip("\n").splitlines()
    for i, (a, b) in enumerate(zip(have, want, strict=False)):
        if a != b:
            return f"line {i + 1} of the results section: README has {a!r}, the results give {b!r}"
    if len(have) != len(want):
        return f"the results section has {len(have)} lines, the results give {len(want)}"
    return None
