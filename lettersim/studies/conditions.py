"""The paper's questions under {ideal, touch} x {today's operator, the varied one} x input noise.

A *condition* is a device preset and an operator preset, the operator finding the paper by the ink
(``contact_by="sight"``: the same person on both devices; with "feel" the touch device's friction
reads as paper in the air, docs/device.md). Per condition: ``collect`` the 45 demonstrations (15 per
trained height, seed 0) into ``root/<condition>/demos``; per input noise, the training seeds of each
model (``protocol.train_seeds``, with any candidate recipe) into ``root/<condition>/noise<σ>``;
every checkpoint writes alone *on the condition's device* at the trained heights, 25/55/85 mm and
70-100 mm in 5 mm steps x the evaluation seeds (``protocol.evaluate_seeds``, the strict score).
Every stage resumes: a dataset whose ``condition.json`` shows the same condition and sizes is kept,
checkpoints and evaluations by their own checks. Each training seed, once trained and evaluated,
ends in a record, ``root/<condition>/noise<σ>/records/<model>_seed<k>.json`` (its spec: the condition,
the seed's training configuration and the protocol; its letters, the runs whose loop diverged, its
summary, the master's lead), written last; a record whose spec is the one asked for is that seed
done, without its checkpoint or the demonstrations. The records are small and shipped
(``data/results/conditions``), so a run that takes more than one machine's session goes on where
the last one stopped; the dataset's hash is kept in the record but not compared (another CPU's
demonstrations differ in their last bits).

The answers, by the rules of ``lettersim.studies.claims`` (fixed before any run):

- Q1: does the plain recipe (input noise 0) write at the trained heights? per model, "writes"
  (pooled success >= 80 %, Wilson lower bound >= 60 %) at each of 10, 40 and 70 mm.
- Q2: at 25, 55 and 85 mm, does CONV fail (upper bound < 20 %) where PLT writes? with the
  permutation p of their per-training-seed rates.
- Q3: per model, the highest height of 70, 75, ..., 100 mm up to which every height writes (None:
  not even 70 mm).
- Q4: what input noise does: per model the success pooled over the trained and interpolated
  heights with and without it and the permutation p; beside it the mechanism's figures: the master's
  lead over the slave in the demonstrations (free-motion sync error, worst joint, ``teleop_report``)
  and each model's one-step error on held-out trials against copying the slave (the seeds' summaries).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from lettersim._io import atomic_write_text, refuse_shipped, writable_dir
from lettersim.checks import check_size
from lettersim.collect import collect
from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.metrics import permutation_test, success_rate, teleop_report
from lettersim.models import MODELS, config_key
from lettersim.models.recipe import DATASET_NAME
from lettersim.operator.human import HumanConfig, human_config
from lettersim.params import INTERPOLATED_MM, MODEL_PERIOD_S, TRAINED_HEIGHTS_MM, TRUE_SLAVE
from lettersim.studies.protocol import (
    TRAINING_SEEDS,
    Protocol,
    ProtocolResult,
    evaluate_seeds,
    seed_checkpoint,
    seed_checkpoints,
    seed_config,
    train_seeds,
)
from lettersim.studies.verdicts import verdict

__all__ = [
    "CONDITIONS",
    "NOISES",
    "Q2_HEIGHTS_MM",
    "Q3_HEIGHTS_MM",
    "RECORDS",
    "answer",
    "answers_markdown",
    "condition_demos",
    "condition_operator",
    "protocol_heights",
    "run_conditions",
]

CONDITIONS = {  # name: (device preset, operator preset); the operator watches the ink on both devices
    "ideal-today": ("ideal", "today"),
    "ideal-varied": ("ideal", "varied"),
    "touch-today": ("touch", "today"),
    "touch-varied": ("touch", "varied"),
}
NOISES = (0.0, 0.3)  # the paper's plain recipe, and the shipped one's input noise (TrainConfig.input_noise)
Q2_HEIGHTS_MM = INTERPOLATED_MM  # Sec. V-B's unlearned heights
Q3_HEIGHTS_MM = tuple(float(h) for h in range(70, 101, 5))  # from the highest trained height to 100 mm
RECORDS = "records"  # root/<condition>/noise<σ>/records/<model>_seed<k>.json: one training seed's record
_RECORD_FILE = re.compile(r"(.+)_seed(\d+)")
GOAL_HEIGHT_MM = 85.0  # the extrapolation goal: PLT's strict success there (the paper's extrapolation, Sec. V-B)
TRIAL_S = 15.0  # one demonstration trial, as the shipped demonstrations' (Sec. V-A: three letters)


def _writes(r) -> bool:
    return verdict(r.rate, r.lo, r.hi) == "writes"


def _fails(r) -> bool:
    return verdict(r.rate, r.lo, r.hi) == "fails"


def condition_operator(name: str) -> HumanConfig:
    """The condition's operator: its preset, finding the paper by the ink (the same person on both devices)."""
    if name not in CONDITIONS:
        raise ValueError(f"condition = {name!r} is not known; allowed: {', '.join(CONDITIONS)}")
    return replace(human_config(CONDITIONS[name][1]), contact_by="sight")


def _demos_spec(name: str, trials: int, duration_s: float) -> dict:
    human = condition_operator(name)
    check_size("trials", trials, 1, 1000)  # demonstrations per trained height; before any folder is made
    spec = {
        "condition": name,
        "device": CONDITIONS[name][0],
        "operator": asdict(human),
        "trials": trials,
        "duration_s": duration_s,
    }
    return json.loads(json.dumps(spec))  # as it reads back from a file


def _record_spec(demos: dict, noise: float, model: str, seed: int, epochs, recipe, protocol: Protocol) -> dict:
    training = config_key(seed_config(model, seed, epochs, noise, recipe))
    spec = {"demos": demos, "noise": noise, "model": model, "training": training, "protocol": asdict(protocol)}
    return json.loads(json.dumps(spec))


def _load_record(file: Path, spec: dict) -> dict | None:
    """The record there if it was made under ``spec``; None if it is missing, unreadable or another run's."""
    try:
        got = json.loads(file.read_text())
    except (OSError, ValueError):
        return None
    return got if isinstance(got, dict) and got.get("spec") == spec else None


def _seed_record(name, root: Path, folder: Path, spec: dict, model: str, seed: int, run: dict, progress) -> dict:
    """Train (unless its checkpoint is there) and evaluate one training seed; its record, written last."""
    demos = condition_demos(name, root, run["trials"], progress=progress)
    got = train_seeds(
        [model], [seed], folder, demos, run["epochs"], spec["noise"], progress=False, recipe=run["recipe"]
    )
    path = seed_checkpoints([model], [seed], folder)[model][0]
    res = evaluate_seeds({model: [path]}, run["protocol"], folder / "_cache", progress=False)
    record = {
        "spec": spec,
        "dataset_npz_sha256": file_sha256(demos / f"{DATASET_NAME}.npz"),
        "lead_sync_free_max_rad": json.loads((demos / "lead.json").read_text())["sync_free_max_rad"],
        "summary": {k: v for k, v in got[0].items() if k != "kept"},
        "checkpoint": str(path.relative_to(root)),
        "letters": {f"{h:g}": rows[0] for h, rows in res.letters[model].items()},
        "diverged": res.diverged[model][0],  # {height: [[eval seed, t_s]]}: runs whose loop diverged
    }
    atomic_write_text(folder / RECORDS / f"{model}_seed{seed}.json", json.dumps(record) + "\n")
    return record


def condition_demos(
    name: str,
    root: str | Path,
    trials: int = 15,
    duration_s: float = TRIAL_S,
    progress=True,
    heights_mm: Sequence[float] = TRAINED_HEIGHTS_MM,
    folder: str | Path | None = None,
) -> Path:
    """The condition's demonstrations (``demos_20ms``, ``trials`` per height of ``heights_mm``, seed 0) in
    ``folder`` (default ``root/<name>/demos``), collected unless already there; returns the folder.

    Also writes ``lead.json`` beside them: per demonstration the master's free-motion lead over the
    slave (worst joint's sync RMS [rad], ``teleop_report`` on the 1 ms run, which is not kept).
    """
    spec = _demos_spec(name, trials, duration_s) | {"heights_mm": [float(h) for h in heights_mm]}
    human = condition_operator(name)
    folder = writable_dir(Path(root) / name / "demos" if folder is None else folder)
    done = folder / "condition.json"
    if done.exists() and (folder / f"{DATASET_NAME}.npz").exists():
        try:
            if json.loads(done.read_text()) == json.loads(json.dumps(spec)):
                return folder
        except ValueError:
            pass
    ds = collect(heights_mm, trials, duration_s, seed=0, progress=progress, operator=human, device=spec["device"])
    lead = [float(np.max(teleop_report(d, TRUE_SLAVE).sync_free_rms_rad)) for d in ds]
    short = Dataset(tuple(d.resample(MODEL_PERIOD_S) for d in ds), ds.meta)
    short.save(folder / DATASET_NAME)
    atomic_write_text(folder / "lead.json", json.dumps({"sync_free_max_rad": lead}) + "\n")
    atomic_write_text(done, json.dumps(spec, indent=1) + "\n")  # last: the folder is whole once it is there
    return folder


def _of_model(summaries: list | dict, models: Sequence[str], model: str) -> list:
    """The summaries of ``model``: ``summaries[model]`` of {model: [summary]}, or among ``train_seeds``'s
    list, which comes model by model, seed by seed (the same number of seeds each)."""
    if isinstance(summaries, dict):
        return summaries[model]
    per = len(summaries) // len(models)
    i = list(models).index(model)
    return summaries[i * per : (i + 1) * per]


def answer(results: dict, summaries: dict, lead: dict, models: Sequence[str]) -> dict:
    """Q1-Q4 from {condition: {noise: ProtocolResult}}, the seeds' {condition: {noise: [summary]}} (or
    {model: [summary]} per noise) and {condition: [lead per demonstration]}; see the module's doc for the rules."""
    out = {}
    for cond, by_noise in results.items():
        rows = {}
        plain = by_noise.get(0.0)
        if plain is not None:
            rows["Q1"] = {m: {f"{h:g}": _writes(plain.rate(m, h)) for h in TRAINED_HEIGHTS_MM} for m in models}
        for noise, res in by_noise.items():
            q = rows.setdefault(f"noise {noise:g}", {})
            if "conv" in models and "plt" in models:
                q["Q2"] = {
                    f"{h:g}": {
                        "conv_fails": _fails(res.rate("conv", h)),
                        "plt_writes": _writes(res.rate("plt", h)),
                        "p": round(res.compare("conv", "plt", h), 4),
                    }
                    for h in Q2_HEIGHTS_MM
                }
            q["one_step_vs_copy"] = {
                m: [
                    {
                        g: round(s["one_step_rmse_val"][g] / s["copy_slave_rmse_val"][g], 3)
                        for g in s["one_step_rmse_val"]
                    }
                    for s in _of_model(summaries[cond][noise], models, m)
                ]
                for m in models
            }
            q["Q3"] = {}
            for m in models:
                top = None
                for h in Q3_HEIGHTS_MM:
                    if not _writes(res.rate(m, h)):
                        break
                    top = h
                q["Q3"][m] = top
        if len(by_noise) >= 2 and 0.0 in by_noise:
            heights = TRAINED_HEIGHTS_MM + Q2_HEIGHTS_MM
            q4 = {}
            for noise, res in by_noise.items():
                if noise == 0.0:
                    continue
                for m in models:
                    a, b = res.pooled(m, heights), by_noise[0.0].pooled(m, heights)
                    rates = [[p[2] for p in r.per_seed] for r in (a, b)]
                    q4[m] = {
                        f"noise {noise:g}": round(a.rate, 4),
                        "noise 0": round(b.rate, 4),
                        "p": round(permutation_test(*rates), 4),
                    }
            rows["Q4"] = q4
        rows["lead_sync_free_max_mrad"] = round(1e3 * float(np.median(lead[cond])), 2)
        out[cond] = rows
    return out


def protocol_heights() -> tuple[float, ...]:
    """Where every training seed writes [mm]: the trained heights, Q2's and Q3's, in order."""
    return tuple(sorted(set(TRAINED_HEIGHTS_MM) | set(Q2_HEIGHTS_MM) | set(Q3_HEIGHTS_MM)))


def _job(root: Path, name: str, noise: float, model: str, seed: int, recipe, epochs, eval_seeds, trials, duration_s):
    """One training seed's job: its protocol, folder and record spec, and its record if one of that spec
    is there (else None)."""
    protocol = Protocol(protocol_heights(), eval_seeds, duration_s, CONDITIONS[name][0])
    folder = root / name / f"noise{noise:g}"
    spec = _record_spec(_demos_spec(name, trials, TRIAL_S), noise, model, seed, epochs, recipe, protocol)
    return protocol, folder, spec, _load_record(folder / RECORDS / f"{model}_seed{seed}.json", spec)


def _folder_records(root: Path, run: tuple) -> dict:
    """Every record under ``root`` made under this study's configuration ``run`` (recipe, epochs, eval
    seeds, trials, duration), whichever conditions, noises, models and seeds: {(condition, noise,
    model, seed): record}. Another configuration's records (or a file that is no record) are left out."""
    found = {}
    for name in CONDITIONS:
        for folder in sorted((root / name).glob("noise*")):
            try:
                noise = float(folder.name.removeprefix("noise"))
            except ValueError:
                continue
            if folder.name != f"noise{noise:g}":  # the folder _job would name: no other spelling
                continue
            for file in sorted((folder / RECORDS).glob("*.json")):
                got = _RECORD_FILE.fullmatch(file.stem)
                if got is None or got[1] not in MODELS:
                    continue
                key = (name, noise, got[1], int(got[2]))
                record = _job(root, *key, *run)[3]
                if record is not None:
                    found[key] = record
    return found


def _table(root: Path, records: dict, recipe, epochs, eval_seeds: int, eval_duration_s: float) -> dict:
    """conditions.json from ``records`` {(condition, noise, model, seed): record}: every condition, noise
    and model among them (in the order of ``CONDITIONS`` and ``MODELS``), each with the training seeds it
    has a record of.

    Raises ``ValueError`` naming a missing cell (a condition and noise without any seed of a model):
    the answers compare the models within each condition and noise.
    """
    names = [n for n in CONDITIONS if any(k[0] == n for k in records)]
    noises = sorted({k[1] for k in records})
    found = {k[2] for k in records}
    models = [m for m in MODELS if m in found]  # one order whatever was asked for: the same table
    seeds = {
        (n, s, m): sorted(k[3] for k in records if k[:3] == (n, s, m)) for n in names for s in noises for m in models
    }
    missing = [cell for cell, ks in seeds.items() if not ks]
    if missing:
        n, s, m = missing[0]
        raise ValueError(
            f"no table: {root} holds records of {len(records)} training seeds but none of {m} under {n}, "
            f"noise {s:g} ({len(missing)} such cells); run them too, or give --no-table"
        )
    heights = protocol_heights()
    results, summaries, lead = {}, {}, {}
    for name in names:
        protocol = Protocol(heights, eval_seeds, eval_duration_s, CONDITIONS[name][0])
        lead[name] = next(r for k, r in records.items() if k[0] == name)["lead_sync_free_max_rad"]
        for noise in noises:
            got = {m: [records[(name, noise, m, k)] for k in seeds[(name, noise, m)]] for m in models}
            letters = {m: {h: [r["letters"][f"{h:g}"] for r in rs] for h in heights} for m, rs in got.items()}
            paths = {m: [Path(r["checkpoint"]) for r in rs] for m, rs in got.items()}  # relative to root
            results.setdefault(name, {})[noise] = ProtocolResult(protocol, paths, letters)
            summaries.setdefault(name, {})[noise] = {m: [r["summary"] for r in rs] for m, rs in got.items()}
    every = sorted({k[3] for k in records})
    return {
        "conditions": {
            n: {"device": CONDITIONS[n][0], "operator": CONDITIONS[n][1], "contact_by": "sight"} for n in names
        },
        "noises": noises,
        "models": models,
        "recipe": ({"epochs": epochs} if epochs is not None else {}) | (recipe or {}),
        "n_training_seeds": len(every),
        "training_seeds": every,
        "n_eval_seeds": eval_seeds,
        "answers": answer(results, summaries, lead, models),
        # the demonstrations are the same seed's everywhere, but their floats differ between CPUs: a run
        # resumed on another machine re-collects them, and its records say so by their dataset's hash
        "demonstration_sets": {
            n: sorted({r["dataset_npz_sha256"] for j, r in records.items() if j[0] == n}) for n in names
        },
        "success": {n: {f"{s:g}": results[n][s].to_dict()["models"] for s in noises} for n in names},
    }


def run_conditions(
    names: Sequence[str] = tuple(CONDITIONS),
    noises: Sequence[float] = NOISES,
    root: str | Path = "results/conditions",
    models: Sequence[str] = ("conv", "md", "plt"),
    seeds: Sequence[int] = TRAINING_SEEDS,
    recipe: dict | None = None,
    epochs: int | None = None,
    eval_seeds: int = 5,
    trials: int = 15,
    eval_duration_s: float = 45.0,
    progress: bool = True,
    write_table: bool = True,
    status: bool = False,
) -> dict | None:
    """Every stage for the asked conditions, noises, models and seeds (resumable); then writes
    ``root/conditions.json`` and returns it.

    ``status=True``: which of the asked training seeds have a record of this spec under ``root``,
    {condition: {noise: {model: [seed, ...]}}}; reads the records only, trains and writes nothing.

    The table is made from *every* record in ``root`` of this configuration (recipe, epochs, eval
    seeds, trials, duration), not only from the seeds asked for now: a run of one seed adds that
    seed to the table, it never shrinks the table to it. ``write_table=False`` leaves
    ``conditions.json`` as it is and returns None: a job that trains a few of the seeds (a queue of
    single-seed runs) ends in their records, and the table is made once from all of them.
    """
    run = (recipe, epochs, eval_seeds, trials, eval_duration_s)
    jobs = []  # every asked training seed with its record if one is there: planned before any run
    for name, noise, m, k in ((n, float(s), m, int(k)) for n in names for m in models for s in noises for k in seeds):
        jobs.append(((name, noise, m, k), *_job(Path(root), name, noise, m, k, *run)))
    if status:
        done: dict = {}
        for (name, noise, m, k), *_, record in jobs:
            by_model = done.setdefault(name, {}).setdefault(f"{noise:g}", {}).setdefault(m, [])
            by_model += [k] if record is not None else []
        return done
    root = writable_dir(root)
    todo = [j for j in jobs if j[4] is None]
    refuse_shipped(
        f
        for (_, _, m, k), _, folder, _, _ in todo
        for f in (
            folder / RECORDS / f"{m}_seed{k}.json",
            *(seed_checkpoint(m, k, folder).with_suffix(e) for e in (".pt", ".json")),
        )
    )
    # model by model, both noises each: a run stopped part-way has whole models (the first named first)
    bar = tqdm(todo, desc="conditions (training seeds)", disable=not progress)
    for (name, noise, m, k), protocol, folder, spec, _ in bar:
        bar.set_postfix_str(f"{name}, noise {noise:g}, {m} seed {k}")
        run_args = {"trials": trials, "epochs": epochs, "recipe": recipe, "protocol": protocol}
        _seed_record(name, root, folder, spec, m, k, run_args, progress)
    if not write_table:
        return None
    table = _table(root, _folder_records(root, run), recipe, epochs, eval_seeds, eval_duration_s)
    atomic_write_text(root / "conditions.json", json.dumps(table, indent=1) + "\n")
    return table


def _pooled(models: dict, model: str, heights: Sequence[float]):
    """``model``'s success pooled over ``heights`` (a ``success_rate``), from conditions.json's success."""
    per = [models[model][f"{h:g}"]["per_training_seed"] for h in heights]
    return success_rate(
        [(sum(p[k]["successes"] for p in per), sum(p[k]["n"] for p in per)) for k in range(len(per[0]))]
    )


def _rate_text(r) -> str:
    return f"{r.rate:.0%} [{r.lo:.0%}, {r.hi:.0%}]"


def _pooled_text(models: dict, model: str, heights: Sequence[float]) -> str:
    return _rate_text(_pooled(models, model, heights))


def _goal_text(models: dict) -> str:
    """The extrapolation goal: PLT at 85 mm with its interval; ✓ where it writes (>= 80 %, lower bound >= 60 %)."""
    if "plt" not in models:
        return "(needs PLT)"
    r = _pooled(models, "plt", (GOAL_HEIGHT_MM,))
    return f"{_rate_text(r)} {'✓' if _writes(r) else '✗'}"


def answers_markdown(table: dict) -> str:
    """Q1-Q4 of ``conditions.json`` as one Markdown table, a row per condition and input noise.

    ✓ writes / ✗ does not (the claims' rules); Q2's cell per height: CONV fails, PLT writes, and the
    permutation p of their per-seed rates; Q3: the highest of 70-100 mm up to which each model writes
    (- none); goal: PLT's success at 85 mm with its interval, ✓ where it writes; Q4: each model's
    success pooled over 10-70 mm (trained and between) with its Wilson 95 % interval and, on the noisy
    row, p against noise 0; mean F1: the letters' F1 over those heights and training seeds (how much
    of the letter a model draws where it fails); one-step / copy: each model's held-out one-step
    error over copying the slave (angle, median over training seeds; < 1 beats it).
    """
    answers, success = table.get("answers"), table.get("success")
    if not answers or not success:
        raise ValueError("table has no answers: expected conditions.json (run_conditions' result)")
    heights = TRAINED_HEIGHTS_MM + Q2_HEIGHTS_MM[:2]
    head = [
        "condition",
        "noise",
        "lead [mrad]",
        "Q1 plain writes 10/40/70",
        "Q2 25/55/85: CONV fails, PLT writes (p)",
        "Q3 writes up to [mm]",
        "goal: PLT 85 mm",
        "Q4 10-70 mm success",
        "mean F1 10-70 mm",
        "one-step / copy (θ)",
    ]
    rows = []
    for cond, a in answers.items():
        for noise in table["noises"]:
            key = f"noise {noise:g}"
            models = success[cond][f"{noise:g}"]
            q1 = "; ".join(
                f"{m.upper()} " + "".join("✓" if w else "✗" for w in v.values()) for m, v in a.get("Q1", {}).items()
            )
            q2 = a[key].get("Q2")
            q2 = (
                "; ".join(
                    f"{h}: {'✓' if c['conv_fails'] else '✗'}{'✓' if c['plt_writes'] else '✗'} ({c['p']:.2f})"
                    for h, c in q2.items()
                )
                if q2
                else "(needs CONV and PLT)"
            )
            q3 = "; ".join(f"{m.upper()} {'-' if top is None else f'{top:g}'}" for m, top in a[key]["Q3"].items())
            q4 = a.get("Q4", {})
            rates = []
            for m in models:
                p = q4.get(m, {}).get("p") if noise != 0.0 else None
                rates.append(
                    f"{m.upper()} {_pooled_text(models, m, heights)}" + (f" p {p:.2f}" if p is not None else "")
                )
            f1 = [
                f"{m.upper()} {np.mean([models[m][f'{h:g}']['f1_per_training_seed'] for h in heights]):.2f}"
                for m in models
            ]
            got = a[key]["one_step_vs_copy"]
            ratio = [f"{m.upper()} {np.median([g['theta'] for g in got[m]]):.2f}" for m in models]
            lead = a["lead_sync_free_max_mrad"]
            rows.append(
                [
                    cond,
                    f"{noise:g}",
                    f"{lead:g}",
                    q1 if noise == 0.0 else "",
                    q2,
                    q3,
                    _goal_text(models),
                    "; ".join(rates),
                    "; ".join(f1),
                    "; ".join(ratio),
                ]
            )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    sets = {c: len(s) for c, s in table.get("demonstration_sets", {}).items() if len(s) > 1}
    if sets:
        lines += [
            "",
            "Trained on more than one collection of the same demonstrations (re-collected on another machine, "
            "whose floats differ): " + ", ".join(f"{c} {k}" for c, k in sets.items()) + ".",
        ]
    return "\n".join(lines) + "\n"
