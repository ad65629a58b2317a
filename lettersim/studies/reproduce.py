"""``python -m lettersim reproduce``: run every implemented stage, write results/.

Each stage writes its figures as PNG and its numbers into ``results/summary.json``: the
simulated Touch pair, identification, bilateral control, the demonstrations with their spectra,
the trained models, and the models writing alone (the height sweep as ``results/table.md``,
Figs. 8/10 as ``ink_grid.png``, the F1 sweep, and the sudden height change of Fig. 11), and the
README's headline figures into ``results/headline.json`` (``tools/readme_results.py`` ships them
to ``data/results/`` and writes the README's results section from them), and the paper's claims
C1-C6 under the protocol into ``results/claims.json`` (``claims.measure_claims``; C1-C3 and
C5 need the training seeds of ``python -m lettersim train --seeds 0 1 2 3 4 --out data/models/seeds``).
``--retrain`` trains CONV, MD and PLT afresh into ``results/models/`` first (about 8 min; with
``--fast`` a few hundred updates, enough to run the pipeline, not to write well). The paper's
successors ACT and AR write beside them from their shipped checkpoints, when present
(``per_model_successors``; ``table.md`` lists all five), and all five models' training seeds
make the successors' benchmark, ``results/benchmark.json`` (``benchmark.measure_benchmark``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lettersim import spectrum
from lettersim._io import atomic_write, atomic_write_text
from lettersim.checks import check_size
from lettersim.data import Dataset, g_low_rad_s
from lettersim.data.dataset import file_sha256
from lettersim.experiments import evaluate_models, height_change_once, summarise, table_markdown
from lettersim.identified import identified_or_nominal
from lettersim.machine import available_cpus
from lettersim.metrics import teleop_report
from lettersim.models.recipe import train_and_save
from lettersim.operator import teleoperate
from lettersim.params import LONG_PERIOD_S, PAPER_MASTER, PAPER_SLAVE, TRAINED_HEIGHTS_MM
from lettersim.paths import data_path
from lettersim.sim import TouchPairWorld, effective_params, workspace
from lettersim.studies.benchmark import measure_benchmark, verdicts
from lettersim.studies.claims import measure_claims
from lettersim.studies.every_seed import goal_rows, measure_goal
from lettersim.studies.protocol import Protocol, seed_checkpoint, store_letters
from lettersim.studies.results import headline
from lettersim.sysid import run_sysid

__all__ = ["OUTPUTS", "reproduce"]

EVERY_SEED_FILE = "every_seed.json"  # the every-seed recipe's goal figures (every_seed.measure_goal)
OUTPUTS = (  # every file reproduce writes into its folder (the command checks them before any work)
    "touch_pair.png",
    "workspace.png",
    "teleoperation_ink.png",
    "demonstrations.png",
    "spectrum_joint1.png",
    "table.md",
    "ink_grid.png",
    "sweep_f1.png",
    "height_change.png",
    "claims.json",
    "benchmark.json",
    "summary.json",
    "headline.json",
    EVERY_SEED_FILE,  # with every_seed only
    *(f"models/{name}.{ext}" for name in ("conv", "md", "plt") for ext in ("pt", "json")),  # --retrain
)


def _save_figure(fig, path: Path) -> None:
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight"), suffix=".png")


def _foundation(out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lettersim import plotting
    from lettersim.render import render_world

    world = TouchPairWorld(1, 40.0)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    plotting.image(render_world(world, 0, "pair"), "The simulated Touch pair (paper at 40 mm)", ax=ax)
    _save_figure(fig, out / "touch_pair.png")
    plt.close(fig)
    ws = workspace()
    fig, ax = plt.subplots(figsize=(7, 4))
    plotting.workspace_ranges(ws, ax=ax)
    _save_figure(fig, out / "workspace.png")
    plt.close(fig)
    table = {}
    for arm, paper in (("master", PAPER_MASTER), ("slave", PAPER_SLAVE)):
        fit = effective_params(world.model, arm)
        model, ref = fit.params.as_dict(), paper.as_dict()
        table[arm] = {
            "J_1e-3_kg_m2": {
                "model": np.round(np.array(model["j_kg_m2"]) * 1e3, 3).tolist(),
                "paper": np.round(np.array(ref["j_kg_m2"]) * 1e3, 3).tolist(),
            },
            **{
                k: {"model": round(model[k] * 1e3, 2), "paper": round(ref[k] * 1e3, 2)}
                for k in ("d_nms_rad", "gc1_nm", "gc2_nm", "gc3_nm")
            },
            "gravity_structure_rel_residual": fit.rel_residual,
        }
    return {"effective_params_1e-3": table, "workspace_fraction_reachable": ws.fraction_reachable.tolist()}


def _control(out: Path) -> dict:
    import matplotlib.pyplot as plt

    from lettersim import plotting

    master, slave = identified_or_nominal()
    demos = teleoperate(TRAINED_HEIGHTS_MM, 15.0, seed=0, control_master=master, control_slave=slave, progress=False)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    rows = {}
    for ax, d in zip(axes, demos, strict=True):
        plotting.ink_vs_plan(d, ax=ax)
        r = teleop_report(d, slave)
        rows[f"{d.paper_height_mm:.0f}mm"] = {
            "sync_free_rms_mrad": np.round(r.sync_free_rms_rad * 1e3, 2).tolist(),
            "sync_contact_rms_mrad": np.round(r.sync_contact_rms_rad * 1e3, 1).tolist(),
            "action_reaction": round(r.action_reaction, 4),
            "writing_force_mean_n": round(r.force.mean_n, 3),
            "writing_force_in_band": round(r.force.in_band, 3),
            "rfob_force_corr": round(r.rfob_force_corr, 3),
            "coverage": round(r.letter.coverage, 3),
            "precision": round(r.letter.precision, 3),
        }
    _save_figure(fig, out / "teleoperation_ink.png")
    plt.close(fig)
    return rows


def _demonstrations(out: Path) -> dict:
    import matplotlib.pyplot as plt

    from lettersim import plotting

    path = data_path("demos", "demos_20ms")
    ds = Dataset.load(path)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    plotting.letters_overlay(ds, axes=axes)
    _save_figure(fig, out / "demonstrations.png")
    plt.close(fig)
    g = g_low_rad_s(LONG_PERIOD_S)
    energy = {
        name: np.round(spectrum.energy_below(ds.stack(name), ds.period_s, g), 4).tolist()
        for name in ("theta_s", "dtheta_s", "tau_res_s")
    }
    specs = {name: spectrum.psd(ds.stack(name), ds.period_s) for name in ("theta_s", "dtheta_s", "tau_res_s")}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.5))
    plotting.spectra(specs["theta_s"], specs["dtheta_s"], specs["tau_res_s"], joint=0, cutoff_rad_s=g, axes=axes)
    _save_figure(fig, out / "spectrum_joint1.png")
    plt.close(fig)
    return {
        "n_demos": len(ds),
        "legible": int(sum(d.meta["letter"]["legible"] for d in ds)),
        "energy_below_7.85_rad_s": energy,
    }


def _identification(out: Path, fast: bool) -> dict:
    result = run_sysid(seed=0, fast=fast).to_json()
    worst = {arm: max(abs(v) for v in errs.values()) for arm, errs in result["rel_error"].items()}
    md = result["md_vs_ls"]
    return {
        "rel_error": result["rel_error"],
        "worst_rel_error": worst,
        "md_vs_ls_D_error": {"ls": md["ls"]["rel_error"]["D"], "md": md["md"]["rel_error"]["D"]},
    }


def _models() -> dict:
    folder = data_path("models")
    rows = {}
    for name in ("conv", "md", "plt"):
        info = json.loads((folder / f"{name}.json").read_text())
        rows[name] = {
            k: info[k] for k in ("epochs", "wall_s", "final_train_loss", "final_val_loss", "one_step_rmse_val")
        }
    return rows


RETRAIN_FAST_EPOCHS = 200  # --retrain --fast: enough to run the pipeline, not to write well
FAST_SWEEP = {"heights_mm": (10.0, 55.0), "seeds": 1, "duration_s": 15.0}
FULL_SWEEP = {"heights_mm": (10.0, 25.0, 40.0, 55.0, 70.0, 85.0, 100.0), "seeds": 5, "duration_s": 45.0}


SUCCESSORS = {"act": "ACT", "ar": "AR"}  # the paper's successors (models/act.py, ar.py): shipped, never retrained


def successor_paths() -> dict[str, Path]:
    """The successors' shipped checkpoints that exist (``data/models/{act,ar}.pt``), by model name."""
    return {k: p for k in SUCCESSORS if (p := data_path("models", f"{k}.pt")).exists()}


def checkpoint_paths(out: Path, fast: bool, retrain: bool) -> dict[str, Path]:
    if not retrain:
        return {name: data_path("models", f"{name}.pt") for name in ("conv", "md", "plt")}

    (out / "models").mkdir(parents=True, exist_ok=True)
    paths = {}
    for name in ("conv", "md", "plt"):
        paths[name] = out / "models" / f"{name}.pt"
        epochs = RETRAIN_FAST_EPOCHS if fast else None
        train_and_save(name, data_path("demos"), paths[name], epochs=epochs, progress=False)
    return paths


CLAIMS_CACHE = "claims_cache"  # the protocol's letters of the claims and the benchmark, shared by both


def _share_with_protocol(
    paths: dict[str, Path], scores: dict[str, list], fast: bool, cache: Path, duration_s: float
) -> None:
    """The shipped checkpoints' letters (model -> path, model -> TrialScores), just written for the
    height sweep, into the protocol's cache under the training seed whose checkpoint they are (the
    shipped models are seed 0's, byte for byte): the claims and the benchmark do not write them again."""
    protocol = Protocol.sized(fast)
    for model, path in paths.items():
        unit = seed_checkpoint(model, 0)
        if unit.exists() and file_sha256(unit) == file_sha256(path):
            store_letters(unit, protocol, scores[model], cache, duration_s)


def _autonomy(out: Path, fast: bool, retrain: bool, jobs: int = 1) -> dict:
    import matplotlib.pyplot as plt

    from lettersim import plotting

    paths = checkpoint_paths(out, fast, retrain)
    sweep = FAST_SWEEP if fast else FULL_SWEEP
    paper = {"conv": "CONV", "md": "MD", "plt": "PLT"}
    names = paper | SUCCESSORS
    shipped = dict(paths) | successor_paths()  # model -> checkpoint: the paper's three, then its successors
    plain_dir = data_path("models", "plain")
    both = {("shipped", m): p for m, p in shipped.items()} | {("plain", m): plain_dir / f"{m}.pt" for m in paths}
    runs = evaluate_models(both, sweep["heights_mm"], sweep["seeds"], sweep["duration_s"], progress=False, jobs=jobs)
    summaries = {names[m]: summarise(runs[("shipped", m)][0]) for m in shipped}
    trials = {names[m]: runs[("shipped", m)][1] for m in shipped}
    plain = {names[m]: summarise(runs[("plain", m)][0]) for m in paths}
    scores = {m: runs[("shipped", m)][0] for m in shipped}
    _share_with_protocol(shipped, scores, fast, out / CLAIMS_CACHE, sweep["duration_s"])
    atomic_write_text(out / "table.md", table_markdown(summaries))  # the paper's three, then its successors
    rows = len(trials)
    fig, axes = plt.subplots(rows, len(sweep["heights_mm"]), figsize=(2.2 * len(sweep["heights_mm"]), 2.3 * rows))
    axes = np.atleast_2d(axes)
    plotting.ink_grid(trials, axes=axes)
    _save_figure(fig, out / "ink_grid.png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    plotting.sweep_f1(summaries, ax=ax)
    _save_figure(fig, out / "sweep_f1.png")
    plt.close(fig)
    change = height_change_once(paths["plt"], seeds=1 if fast else 5)  # claim C5 reads the same runs
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    plotting.height_change(change.moved[0], change.at_s, axes=axes)
    _save_figure(fig, out / "height_change.png")
    plt.close(fig)
    keys = ("f1_mean", "f1_std", "success_rate", "letters", "f1_whole_mean", "success_rate_whole", "force_mean_n")
    keys += ("theta_outside",)

    def per_model(summ: dict, only=None) -> dict:
        return {
            name: {h: {k: row[k] for k in keys} for h, row in s.items()}
            for name, s in summ.items()
            if only is None or name in only
        }

    return {
        "sweep": dict(sweep),
        "per_model": per_model(summaries, paper.values()),
        "per_model_successors": per_model(summaries, SUCCESSORS.values()),
        "per_model_plain": per_model(plain),
        "height_change_plt": change.to_dict(),
    }


def _every_seed(out: Path, fast: bool, jobs: int) -> dict:
    """The every-seed recipe's goal figures from its shipped trainings into ``out/every_seed.json``; per
    model the trained heights pooled (rate and Wilson 95 % bounds), per ensemble, the rate at each of the goal's
    other heights that was measured (25, 55, 78, 85 mm), and whether the goal is met."""
    atomic_write_text(out / EVERY_SEED_FILE, json.dumps(measure_goal(fast, jobs=jobs), indent=1) + "\n")
    return {
        r["model"]: {
            "trained": [r["trained"].rate, r["trained"].lo, r["trained"].hi],
            "per_ensemble": r["seeds"],
            "at_mm": {f"{h:g}": r["at"][h].rate for h in r["at"]},
            "met": r["met"],
        }
        for r in goal_rows(out / EVERY_SEED_FILE, "recipe")
    }


def reproduce(
    out: str | Path = "results",
    fast: bool = False,
    retrain: bool = False,
    jobs: int | None = None,
    every_seed: bool = False,
) -> dict:
    """Run every stage; write ``out/summary.json``, ``out/table.md`` and figures. Returns the summary.

    ``jobs``: worker processes for the checkpoints the height sweep, the claims and the benchmark
    evaluate and their height changes (default: one per CPU; the results do not depend on it).
    ``every_seed``: also the every-seed recipe's goal figures (``every_seed.measure_goal``, about 5 min
    more on two cores) into ``out/every_seed.json`` and the summary's ``every_seed`` stage.
    """
    jobs = available_cpus() if jobs is None else jobs
    check_size("jobs", jobs, 1, 256)  # before any stage, not minutes later in the claims
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {"fast": bool(fast), "retrain": bool(retrain), "stages": {}}
    summary["stages"]["foundation"] = _foundation(out)
    summary["stages"]["identification"] = _identification(out, fast)
    summary["stages"]["control"] = _control(out)
    summary["stages"]["demonstrations"] = _demonstrations(out)
    summary["stages"]["models"] = _models()
    summary["stages"]["autonomy"] = _autonomy(out, fast, retrain, jobs)
    claims = measure_claims(fast, cache=out / CLAIMS_CACHE, jobs=jobs)
    summary["stages"]["claims"] = {
        "missing": claims["missing"],
        "verdicts": {c["id"]: c["verdict"] for c in claims["claims"]},
    }
    atomic_write_text(out / "claims.json", json.dumps(claims, indent=1) + "\n")
    try:  # the same cache: CONV, MD and PLT's seeds were evaluated for the claims just now
        bench = measure_benchmark(fast, cache=out / CLAIMS_CACHE, jobs=jobs)
    except FileNotFoundError as err:
        summary["stages"]["benchmark"] = {"missing": str(err)}
    else:
        summary["stages"]["benchmark"] = {"verdicts": verdicts(bench)}
        atomic_write_text(out / "benchmark.json", json.dumps(bench, indent=1) + "\n")
    if every_seed:
        summary["stages"]["every_seed"] = _every_seed(out, fast, jobs)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    atomic_write_text(out / "headline.json", json.dumps(headline(summary), indent=1) + "\n")
    return summary
