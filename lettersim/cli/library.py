"""The library's commands: sysid, collect, train, evaluate, score, bench, export, course, reproduce."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from lettersim._io import atomic_write_text, refuse_shipped, writable_dir
from lettersim.bench import BENCHES
from lettersim.cli.common import (
    RESULTS,
    add_command,
    add_eval_jobs,
    add_fast,
    add_json,
    add_overwrite,
    add_recipe_flags,
    output_file,
    recipe_of,
)
from lettersim.collect import check_collect, collect
from lettersim.course import grade_notebook, write_student_versions
from lettersim.course.classroom import grade_class, summary_table, write_csv
from lettersim.course.predictions import FIRST
from lettersim.dagger import EVALUATION_SEEDS, HANDOVER_S, Dagger, aggregate, collect_dagger
from lettersim.data import Dataset
from lettersim.data.export import export_lerobot
from lettersim.experiments import check_evaluation, evaluate_model, score_files, summarise
from lettersim.models import MODELS, load_checkpoint
from lettersim.models.recipe import train_and_save
from lettersim.operator import HUMAN_PRESETS, Disturbance
from lettersim.operator.human import CONTACT_BY, human_config
from lettersim.params import DEVICE_PRESETS, INTERPOLATED_MM, TRAINED_HEIGHTS_MM
from lettersim.paths import data_path
from lettersim.studies.protocol import (
    PROTOCOL_HEIGHTS_MM,
    TRAINING_SEEDS,
    Protocol,
    ensembles,
    evaluate_seeds,
    seed_checkpoints,
    seed_config,
    train_seeds,
)
from lettersim.studies.reproduce import OUTPUTS, reproduce
from lettersim.sysid import format_table_ii, peer_identify, peer_json, run_sysid, save_identified, table_ii

__all__ = ["COMMANDS"]

PAPER_THREE = ["conv", "md", "plt"]


def _bench(args: argparse.Namespace) -> int:
    kwargs = {}
    if args.worlds is not None:
        kwargs["n_worlds"] = args.worlds
    if args.steps is not None:
        kwargs["steps"] = args.steps
    if args.model is not None:
        if args.name != "rollout":
            raise ValueError(f"--model applies to the rollout bench only, not to {args.name!r}")
        kwargs["model_path"] = args.model
    result = BENCHES[args.name](**kwargs)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>20}: {value}")
    return 0


def _collect_dagger(args: argparse.Namespace) -> int:
    """``collect --dagger-models``: one DAgger round's letters, added to the base dataset (``lettersim.dagger``)."""
    if args.push_nm is not None or args.push_hold_s != Disturbance().hold_s:
        raise ValueError("--push-nm and --dagger-models are two ways of collecting: give one of them")
    if args.trials is not None:
        raise ValueError("--trials does not go with --dagger-models: it writes one letter per model, height and seed")
    cfg = Dagger(
        tuple(args.dagger_models),
        tuple(args.dagger_seeds) if args.dagger_seeds else EVALUATION_SEEDS,
        tuple(args.heights_mm),
        tuple(args.handover_s) if args.handover_s else HANDOVER_S,
        args.seed,
    )
    for path in cfg.models:  # a file that is no checkpoint fails here, before any folder
        load_checkpoint(path)
    base_dir = Path(args.dagger_base) if args.dagger_base is not None else data_path("demos")
    base = Dataset.load(base_dir / "demos_20ms")
    base_s = len(base[0]) * base.period_s
    if abs(args.duration_s - base_s) > 1e-9:
        raise ValueError(
            f"duration_s = {args.duration_s:g} s: DAgger's letters last as long as the base's, {base_s:g} s"
        )
    if abs(args.period_ms * 1e-3 - base.period_s) > 1e-12:
        keep = base.period_s * 1e3
        raise ValueError(f"period = {args.period_ms:g} ms: the aggregated dataset keeps the base's period, {keep:g} ms")
    out = Path(args.out) if args.out is not None else RESULTS / "dagger"
    names = ["dagger_1ms", f"demos_{args.period_ms:g}ms"]
    refuse_shipped([out / f"{n}{ext}" for n in names for ext in (".npz", ".json")], args.overwrite)
    writable_dir(out)
    t0 = time.perf_counter()
    new = collect_dagger(
        cfg,
        operator=replace(human_config(args.operator), contact_by=args.contact_by),
        device=args.device,
        duration_s=base_s,
        progress=not args.json,
    )
    elapsed = time.perf_counter() - t0
    written = [str(p) for p in new.save(out / names[0])]
    written += [str(p) for p in aggregate(base, new, str(base_dir / "demos_20ms")).save(out / names[1])]
    metas = [d.meta for d in new]
    result = {
        "demos": len(base) + len(new),
        "new": len(new),
        "taken_over": sum(m["dagger"]["taken_over"] for m in metas),
        "legible": sum(m["letter"]["legible"] for m in metas),
        "strict_success": sum(m["strict"]["success"] for m in metas),
        "lost": len(new.meta["dagger"]["lost"]),
        "collect_s": round(elapsed, 2),
        "files": written,
    }
    print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def _collect(args: argparse.Namespace) -> int:
    if args.dagger_models is not None:
        return _collect_dagger(args)
    for flag in ("dagger_seeds", "handover_s", "dagger_base"):
        if getattr(args, flag) is not None:
            raise ValueError(f"--{flag.replace('_', '-')} goes with --dagger-models")
    args.trials = 15 if args.trials is None else args.trials
    disturbance = None
    if args.push_nm is not None:
        disturbance = Disturbance((args.push_nm,) * 3, args.push_hold_s, args.seed)
    elif args.push_hold_s != Disturbance().hold_s:
        raise ValueError("--push-hold-s goes with --push-nm")
    period_s = args.period_ms * 1e-3 if args.period_ms else None
    check_collect(args.heights_mm, args.trials, args.duration_s, period_s)  # before any folder or simulation
    out = Path(args.out) if args.out is not None else RESULTS / "demos"
    names = ["demos_1ms"] + ([f"demos_{args.period_ms:g}ms"] if period_s else [])
    refuse_shipped([out / f"{n}{ext}" for n in names for ext in (".npz", ".json")], args.overwrite)
    writable_dir(out)
    t0 = time.perf_counter()
    ds = collect(
        args.heights_mm,
        args.trials,
        args.duration_s,
        seed=args.seed,
        progress=not args.json,
        operator=replace(human_config(args.operator), contact_by=args.contact_by),
        device=args.device,
        disturbance=disturbance,
    )
    elapsed = time.perf_counter() - t0
    written = [str(p) for p in ds.save(out / "demos_1ms")]
    if period_s:
        short = ds.__class__(tuple(d.resample(period_s) for d in ds), ds.meta)
        written += [str(p) for p in short.save(out / names[1])]
    result = {"demos": len(ds), "collect_s": round(elapsed, 2), "files": written}
    print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def _course(args: argparse.Namespace) -> int:
    if args.action == "student":
        if args.out is None:
            raise ValueError("course student needs --out DIR")
        written = write_student_versions(args.out, args.notebooks or None, overwrite=args.overwrite)
        print(json.dumps({"student_notebooks": [str(p) for p in written]}))
        return 0
    if args.out is not None:
        raise ValueError("course grade takes no --out (--csv: the class's grades; --save-executed: executed copies)")
    if not args.notebooks:
        raise ValueError("course grade needs a NOTEBOOK.ipynb, or a folder of submissions")
    if len(args.notebooks) == 1 and Path(args.notebooks[0]).is_file() and args.csv is None:
        return _grade_one(args)
    return _grade_class(args)


def _grade_one(args: argparse.Namespace) -> int:
    if args.jobs != 1:
        raise ValueError("--jobs applies to a folder of submissions, not to one notebook")
    if args.save_executed is not None:  # before the notebook runs (minutes)
        refuse_shipped([args.save_executed], args.overwrite)
        writable_dir(Path(args.save_executed).parent)
    result = grade_notebook(
        args.notebooks[0], source=args.source, timeout_s=args.timeout, save_executed=args.save_executed
    )
    if args.json:
        print(json.dumps(result))
        return 0
    for r in result["records"]:
        print(f"{r['id']:>16}: {r['points']:g}/{r['max_points']:g}  {r['verdict']}")
        if r.get("prediction") not in (None, FIRST):
            print(f"{'':>16}  its prediction: {r['prediction']}")
    total = f"{result['points']:g}/{result['max_points']:g} points"
    print(f"{result['passed']} of {result['exercises']} exercises passed, {total}")
    for f in result["flagged"]:
        where = "" if f["cell"] is None else f"cell {f['cell']}: "
        print(f"flagged: {where}{f['why']}")
    for e in result["cell_errors"]:
        print(f"cell {e['cell']} raised {e['type']}: {e['message']}")
    if result["error"]:
        print(f"the notebook stopped: {result['error']}")
    return 0


def _grade_class(args: argparse.Namespace) -> int:
    if args.save_executed is not None:
        writable_dir(args.save_executed)
    if args.csv is not None:
        writable_dir(Path(args.csv).parent)  # before any notebook runs
    rows, ids = grade_class(
        args.notebooks, source=args.source, timeout_s=args.timeout, jobs=args.jobs, save_dir=args.save_executed
    )
    text = write_csv(rows, ids, args.csv)
    if args.json:
        print(json.dumps({"csv": args.csv, "rows": rows}))
    else:
        print(summary_table(rows))
        print(f"wrote {args.csv}" if args.csv is not None else text.rstrip("\n"))
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    if args.protocol:
        if args.model is not None or args.save_trials is not None:
            raise ValueError(
                "evaluate --protocol takes --models and --seeds (training seeds), not --model/--save-trials"
            )
        return _protocol(args)
    if args.model is None:
        raise ValueError("evaluate needs --model CHECKPOINT.pt (or --protocol: every training seed of --models)")
    if args.models is not None or args.seeds_dir is not None:
        raise ValueError("--models and --seeds-dir go with evaluate --protocol")
    if args.seeds is not None:  # one number: the evaluation seeds, as --eval-seeds
        if len(args.seeds) != 1:
            raise ValueError(
                f"--seeds {' '.join(map(str, args.seeds))}: without --protocol give one number of "
                "evaluation seeds (or --eval-seeds N)"
            )
        args.eval_seeds = args.seeds[0]
    args.seeds = args.eval_seeds
    args.heights_mm = list(INTERPOLATED_MM) if args.heights_mm is None else args.heights_mm
    check_evaluation(args.heights_mm, args.seeds, args.duration_s)  # before the trials' folder is made
    if args.save_trials is not None:
        load_checkpoint(args.model)  # a file that is no checkpoint: no folder either
        writable_dir(args.save_trials)
    scores = evaluate_model(
        args.model,
        args.heights_mm,
        args.seeds,
        args.duration_s,
        save_trials=args.save_trials,
        progress=not args.json,
        device=args.device,
    )
    result = {"model": args.model, "heights_mm": args.heights_mm, "seeds": args.seeds, "per_height": summarise(scores)}
    if args.device != "ideal":
        result["device"] = args.device
    if args.json:
        print(json.dumps(result))
    else:
        for h, row in result["per_height"].items():
            print(
                f"{h:>5} mm: F1 {row['f1_mean']:.2f} +- {row['f1_std']:.2f}, success {row['success_rate']:.0%}, "
                f"force {row['force_mean_n']:.2f} N"
            )
    return 0


def _protocol(args: argparse.Namespace) -> int:
    args.models = PAPER_THREE if args.models is None else args.models
    args.seeds = list(TRAINING_SEEDS) if args.seeds is None else args.seeds
    args.heights_mm = list(PROTOCOL_HEIGHTS_MM) if args.heights_mm is None else args.heights_mm
    out = Path(args.out) if args.out is not None else RESULTS / "protocol.json"
    protocol = Protocol(tuple(args.heights_mm), args.eval_seeds, args.duration_s, args.device)  # before any folder
    ckpts = seed_checkpoints(args.models, args.seeds, args.seeds_dir)
    if args.ensemble is not None:  # each "training seed" is an ensemble of that many seeds
        ckpts = {f"{m} x{args.ensemble}": ensembles(ps, args.ensemble, args.cyclic) for m, ps in ckpts.items()}
    elif args.cyclic:
        raise ValueError("--cyclic goes with --ensemble K")
    out = output_file(out, args.overwrite)
    cache = out.parent / f"{out.stem}_cache"
    result = evaluate_seeds(ckpts, protocol, cache=cache, progress=not args.json, jobs=args.jobs)
    atomic_write_text(out, json.dumps(result.to_dict(), indent=1) + "\n")
    if args.json:
        print(json.dumps({"out": str(out)} | result.to_dict()))
    else:
        for m in result.checkpoints:
            cells = [f"{h:g} mm {result.rate(m, h).rate:.0%}" for h in protocol.heights_mm]
            print(f"{m}: " + ", ".join(cells))
        print(f"wrote {out}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    refuse_shipped([Path(args.out) / name for name in OUTPUTS], args.overwrite)
    writable_dir(args.out)
    summary = reproduce(args.out, fast=args.fast, retrain=args.retrain, jobs=args.jobs, every_seed=args.every_seed)
    print(json.dumps(summary, indent=1))
    return 0


def _score(args: argparse.Namespace) -> int:
    result = score_files(args.path)
    if args.json:
        print(json.dumps(result))
    else:
        for rec in result["files"]:
            verdicts = " | ".join("ok" if v["success"] else "; ".join(v["reasons"]) for v in rec["letters"])
            print(f"{rec['file']}: {rec['success_rate']:.0%} of {rec['n_letters']} letters ({verdicts})")
        print(f"all: {result['success_rate']:.0%} of {result['n_letters']} letters succeed")
    return 0


def _export(args: argparse.Namespace) -> int:
    source = args.data if args.data is not None else data_path("demos", "demos_20ms")
    out = export_lerobot(Dataset.load(source), args.out)
    print(json.dumps({"format": args.format, "source": str(source), "out": str(out)}))
    return 0


def _sysid(args: argparse.Namespace) -> int:
    if args.seed < 0:  # run_sysid's own check would come after the folder
        raise ValueError(f"seed = {args.seed!r} must be a non-negative integer")
    args.out = output_file(args.out if args.out is not None else RESULTS / "identified_params.json", args.overwrite)
    report = run_sysid(seed=args.seed, fast=args.fast)
    result = report.to_json()
    extra = None
    if args.peer:
        peer = peer_identify(report.recordings)
        extra = {"peer": {"master": peer.master, "slave": peer.slave}}
        result["peer"] = peer_json(peer, report.true)
    path = save_identified(
        report.identification.master,
        report.identification.slave,
        args.out,
        command="python -m lettersim sysid" + (" --fast" if args.fast else ""),
        seed=args.seed,
        encoder_noise_std_rad=report.encoder.noise_std_rad,
        rel_error=result["rel_error"],
    )
    result["params_file"] = str(path)
    if args.json:
        print(json.dumps(result))
    else:
        print(format_table_ii(table_ii(report.identified, report.true, extra)))
        md = result["md_vs_ls"]
        print(
            f"joint 1, encoder noise {md['noise_std_rad']} rad: D error single-decimation LS "
            f"{md['ls']['rel_error']['D']:.3%}, MD {md['md']['rel_error']['D']:.3%}; "
            f"J1 error {md['ls']['rel_error']['J']:.3%} (both: MD takes J from the same band)"
        )
        print(f"wrote {path}")
    return 0


def _train(args: argparse.Namespace) -> int:
    if args.seeds is not None:
        return _seeds(args)
    if args.model is None or args.out is None:
        raise ValueError("train needs --model NAME and --out FILE.pt (or --seeds K ...: each of --models per seed)")
    if args.models is not None:
        raise ValueError("--models goes with --seeds (one training per model and seed); for one model give --model")
    seed_config(args.model, args.seed, args.epochs, args.input_noise, recipe_of(args))  # a bad recipe: no folder
    refuse_shipped([Path(args.out), Path(args.out).with_suffix(".json")], args.overwrite)
    writable_dir(Path(args.out).parent)
    summary = train_and_save(
        args.model,
        args.data if args.data is not None else data_path("demos"),
        args.out,
        epochs=args.epochs,
        seed=args.seed,
        input_noise=args.input_noise,
        progress=not args.json,
        recipe=recipe_of(args),
    )
    print(json.dumps(summary) if args.json else "\n".join(f"{k}: {v}" for k, v in summary.items()))
    return 0


def _seeds(args: argparse.Namespace) -> int:
    if args.model is not None and args.models is not None:
        raise ValueError("give --model or --models, not both")
    args.models = [args.model] if args.model is not None else (args.models or PAPER_THREE)
    args.out = Path(args.out) if args.out is not None else RESULTS / "models" / "seeds"
    summaries = train_seeds(  # refuses, before any training, to retrain a shipped checkpoint without --overwrite
        args.models,
        args.seeds,
        args.out,
        args.data,
        args.epochs,
        args.input_noise,
        progress=not args.json,
        recipe=recipe_of(args),
    )
    rows = [{k: s.get(k) for k in ("model", "seed", "epochs", "input_noise", "wall_s", "kept")} for s in summaries]
    if args.json:
        print(json.dumps({"out": str(args.out), "checkpoints": rows}))
    else:
        for r in rows:
            what = "kept (same recipe and dataset)" if r["kept"] else f"trained in {r['wall_s']} s"
            print(f"{r['model']} seed {r['seed']}: {what}")
    return 0


def add_bench(sub) -> None:
    p = add_command(sub, "bench", _bench)
    p.add_argument("name", choices=sorted(BENCHES))
    add_json(p, bar=False)
    p.add_argument("--worlds", type=int, default=None, help="number of worlds in lockstep")
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        help="steps per measured block (sim, teleop, rollout: 1 ms steps; train: updates)",
    )
    p.add_argument("--model", default=None, help="rollout: the checkpoint (default: the shipped models/plt.pt)")


def add_collect(sub) -> None:
    p = add_command(sub, "collect", _collect)
    p.add_argument("--out", default=None, help="output folder (default: results/demos)")
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(TRAINED_HEIGHTS_MM))
    p.add_argument("--trials", type=int, default=None, help="trials per height (default 15)")
    p.add_argument("--duration-s", type=float, default=15.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--period-ms", type=float, default=20.0, help="also write a copy resampled to this period")
    p.add_argument(
        "--operator",
        choices=sorted(HUMAN_PRESETS),
        default="today",
        help="who writes: today (the shipped demonstrations) or varied (docs/operator.md)",
    )
    p.add_argument(
        "--contact-by",
        choices=list(CONTACT_BY),
        default="feel",
        help="how the operator finds the paper: feel (the shipped demonstrations) or sight (the ink, 0.2 s late)",
    )
    p.add_argument(
        "--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the simulated hardware (default: ideal)"
    )
    p.add_argument(
        "--push-nm",
        type=float,
        default=None,
        help="DART: push the slave's joints with Gaussian torques of this std [N m] while the person writes",
    )
    p.add_argument(
        "--push-hold-s", type=float, default=Disturbance().hold_s, help="DART: each push lasts this long [s]"
    )
    p.add_argument(
        "--dagger-models",
        nargs="+",
        default=None,
        help="DAgger (HG-DAgger's takeover): checkpoints that write alone until the person takes over and finishes; "
        "writes dagger_1ms (the new letters) and demos_20ms (the base's and the new; docs/every_seed.md)",
    )
    p.add_argument(
        "--dagger-seeds",
        type=int,
        nargs="+",
        default=None,
        help="DAgger: the rollouts' evaluation seeds, >= 2000 (default 2000 2001 2002)",
    )
    p.add_argument(
        "--handover-s",
        type=float,
        nargs=2,
        default=None,
        metavar=("EARLIEST", "LATEST"),
        help="DAgger: the person takes the master at a time drawn uniformly in [EARLIEST, LATEST] s (default 0.5 4)",
    )
    p.add_argument(
        "--dagger-base",
        default=None,
        help="DAgger: the dataset folder (its demos_20ms) the new letters are added to (default: the shipped demos/)",
    )
    add_json(p)
    add_overwrite(p)


def add_course(sub) -> None:
    p = add_command(sub, "course", _course)
    p.add_argument("action", choices=["student", "grade"])
    p.add_argument(
        "notebooks",
        nargs="*",
        help="student: solution notebooks (default: all with exercises); grade: one submission, "
        "or folders (and notebooks) of a class's submissions",
    )
    p.add_argument("--out", default=None, help="student: the folder for the student notebooks")
    p.add_argument(
        "--source",
        default=None,
        help="grade: the solution notebook, or a folder of them, matched by notebook id (default: notebooks/)",
    )
    p.add_argument(
        "--save-executed", default=None, help="grade: also write the executed notebook here (a class: a folder)"
    )
    p.add_argument("--csv", default=None, help="grade: write one row per submission here (a class)")
    p.add_argument("--timeout", type=float, default=600.0, help="grade: seconds each notebook may run (default: 600)")
    p.add_argument("--jobs", type=int, default=1, help="grade: notebooks graded at a time (a class; default: 1)")
    p.add_argument("--json", action="store_true", help="grade: print one JSON line")
    add_overwrite(p)


def add_evaluate(sub) -> None:
    p = add_command(sub, "evaluate", _evaluate)
    p.add_argument("--model", default=None, help="a checkpoint, e.g. data/models/plt.pt")
    p.add_argument("--protocol", action="store_true", help="every training seed of --models, pooled with intervals")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=None, help="--protocol: default conv md plt")
    p.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="--protocol: training seeds (default 0-4); else: as --eval-seeds",
    )
    p.add_argument("--seeds-dir", default=None, help="--protocol: default models/seeds/ in lettersim.data_dir()")
    p.add_argument(
        "--ensemble",
        type=int,
        default=None,
        help="--protocol: each unit the mean of K training seeds' outputs, --seeds taken K at a time in order",
    )
    p.add_argument(
        "--cyclic", action="store_true", help="--ensemble: unit i holds seeds i..i+K-1 of --seeds (they share members)"
    )
    add_eval_jobs(p)
    p.add_argument("--eval-seeds", type=int, default=5, help="evaluation seeds per height (default 5)")
    p.add_argument(
        "--heights-mm", type=float, nargs="+", default=None, help="default 25 55 85; --protocol: 10 25 ... 100"
    )
    p.add_argument("--duration-s", type=float, default=45.0, help="three letters (default 45 s)")
    p.add_argument("--save-trials", default=None, help="folder for one .npz per trial")
    p.add_argument("--out", default=None, help="--protocol: JSON file (default results/protocol.json; a _cache beside)")
    p.add_argument(
        "--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the simulated hardware (default: ideal)"
    )
    add_json(p)
    add_overwrite(p)


def add_export(sub) -> None:
    p = add_command(sub, "export", _export)
    p.add_argument("--format", required=True, choices=["lerobot"])
    p.add_argument("--out", required=True, help="a new, empty folder")
    p.add_argument("--data", default=None, help="a dataset to export (default: the shipped demos/demos_20ms)")


def add_reproduce(sub) -> None:
    p = add_command(sub, "reproduce", _reproduce)
    p.add_argument("--out", default="results", help="output folder (default: results/)")
    add_fast(p)
    p.add_argument("--retrain", action="store_true", help="train CONV, MD and PLT afresh instead of the shipped ones")
    p.add_argument(
        "--every-seed",
        action="store_true",
        help="also the every-seed recipe's goal figures from data/models/recipe into every_seed.json "
        "(about 5 min more on two cores; docs/every_seed.md)",
    )
    add_eval_jobs(p, default=None)
    add_overwrite(p)


def add_score(sub) -> None:
    p = add_command(sub, "score", _score)
    p.add_argument("path", help="a .npz with ink_xy_mm, ink_t_s, reference_strokes_mm, or a folder of them")
    add_json(p, bar=False)


def add_sysid(sub) -> None:
    p = add_command(sub, "sysid", _sysid)
    add_json(p, bar=False)
    p.add_argument("--out", default=None, help="params file (default: results/identified_params.json)")
    p.add_argument("--seed", type=int, default=0, help="encoder noise and excitation seed")
    add_fast(p)
    p.add_argument("--peer", action="store_true", help="also fit with mujoco.sysid (about 10 s more)")
    add_overwrite(p)


def add_train(sub) -> None:
    p = add_command(sub, "train", _train)
    p.add_argument("--model", default=None, choices=list(MODELS), help="one model")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=None, help="with --seeds (default conv md plt)")
    p.add_argument(
        "--seeds", type=int, nargs="+", default=None, help="training seeds: one checkpoint per model and seed in --out"
    )
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument(
        "--out",
        default=None,
        help="checkpoint file (a .json beside it); with --seeds a folder (default results/models/seeds)",
    )
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default 2000, as in the paper)")
    p.add_argument("--seed", type=int, default=0, help="one model: initial weights, validation split and mini-batches")
    p.add_argument(
        "--input-noise",
        type=float,
        default=None,
        help="std of the Gaussian noise on the normalised inputs (default 0.3; 0: the paper's plain recipe)",
    )
    add_recipe_flags(p)
    add_json(p)
    add_overwrite(p)


COMMANDS = {
    "sysid": add_sysid,
    "collect": add_collect,
    "train": add_train,
    "evaluate": add_evaluate,
    "score": add_score,
    "bench": add_bench,
    "export": add_export,
    "course": add_course,
    "reproduce": add_reproduce,
}
