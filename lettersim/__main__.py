"""Command line: ``python -m lettersim COMMAND``, one per stage (``--help`` lists them).

bench, benchmark, claims, collect, course, evaluate, export, protocol, reproduce, score, seeds, sweep, sysid, train.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from lettersim._io import NotWritableError, atomic_write, atomic_write_text, writable_dir
from lettersim.bench import BENCHES
from lettersim.benchmark import BENCHMARK_MODELS, benchmark_table, measure_benchmark, verdicts
from lettersim.claims import measure_claims
from lettersim.collect import collect
from lettersim.conditions import CONDITIONS, NOISES, answers_markdown, records_status, run_conditions
from lettersim.course import grade_notebook, write_student_versions
from lettersim.data import Dataset
from lettersim.data.export import export_lerobot
from lettersim.experiments import evaluate_model, score_files, summarise
from lettersim.extrapolation import measure_extrapolation, wider_range_check
from lettersim.identified import default_path
from lettersim.models import MODELS
from lettersim.models.recipe import train_and_save
from lettersim.operator import HUMAN_PRESETS
from lettersim.operator.human import CONTACT_BY, human_config
from lettersim.params import DEVICE_PRESETS, TRAINED_HEIGHTS_MM
from lettersim.paths import DataNotFound, data_dir, data_path
from lettersim.protocol import (
    PROTOCOL_HEIGHTS_MM,
    TRAINING_SEEDS,
    Protocol,
    evaluate_seeds,
    seed_checkpoints,
    train_seeds,
)
from lettersim.recipe_check import CHECK_HEIGHTS_MM, check_recipe
from lettersim.reproduce import reproduce
from lettersim.sweep import BACKENDS, SweepConfig, SweepInterrupted, run_sweep
from lettersim.sysid import format_table_ii, peer_identify, peer_json, run_sysid, save_identified, table_ii

__all__ = ["main"]

INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C
SWEEP = SweepConfig()  # the sweep command's defaults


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


def _collect(args: argparse.Namespace) -> int:
    out = writable_dir(args.out if args.out is not None else data_dir() / "demos")  # before the simulation
    t0 = time.perf_counter()
    ds = collect(
        args.heights_mm,
        args.trials,
        args.duration_s,
        seed=args.seed,
        progress=not args.json,
        operator=replace(human_config(args.operator), contact_by=args.contact_by),
        device=args.device,
    )
    elapsed = time.perf_counter() - t0
    written = [str(p) for p in ds.save(out / "demos_1ms")]
    if args.period_ms:
        short = ds.__class__(tuple(d.resample(args.period_ms * 1e-3) for d in ds), ds.meta)
        written += [str(p) for p in short.save(out / f"demos_{args.period_ms:g}ms")]
    result = {"demos": len(ds), "collect_s": round(elapsed, 2), "files": written}
    print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def _course(args: argparse.Namespace) -> int:
    if args.action == "student":
        if args.out is None:
            raise ValueError("course student needs --out DIR")
        written = write_student_versions(args.out, args.notebooks or None)
        print(json.dumps({"student_notebooks": [str(p) for p in written]}))
        return 0
    if len(args.notebooks) != 1 or args.out is not None:
        raise ValueError("course grade takes one NOTEBOOK.ipynb and no --out")
    result = grade_notebook(args.notebooks[0], source=args.source, save_executed=args.save_executed)
    if args.json:
        print(json.dumps(result))
    else:
        for r in result["records"]:
            print(f"{r['id']:>16}: {r['points']:g}/{r['max_points']:g}  {r['verdict']}")
        total = f"{result['points']:g}/{result['max_points']:g} points"
        print(f"{result['passed']} of {result['exercises']} exercises passed, {total}")
        if result["error"]:
            print(f"the notebook stopped: {result['error']}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    if args.save_trials is not None:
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


def _reproduce(args: argparse.Namespace) -> int:
    writable_dir(args.out)
    summary = reproduce(args.out, fast=args.fast, retrain=args.retrain)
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


def _sweep(args: argparse.Namespace) -> int:
    backend = args.backend or ("dask" if args.scheduler else "joblib")
    if args.scheduler is not None and backend != "dask":
        raise ValueError(f"--scheduler applies to --backend dask only, not to {backend!r}")
    cfg = SweepConfig(
        theta_periods_s=tuple(ms / 1e3 for ms in args.theta_periods_ms),
        tau_periods_s=tuple(ms / 1e3 for ms in args.tau_periods_ms),
        heights_mm=tuple(args.heights_mm),
        epochs=args.epochs,
        duration_s=args.duration_s,
        seeds=tuple(args.seeds),
    )
    try:
        summary = run_sweep(
            cfg, args.out, backend, n_jobs=args.jobs, client=args.scheduler, data=args.data, progress=not args.json
        )
    except SweepInterrupted as stop:  # the pool is shut down and every finished cell is on disk
        print(stop, file=sys.stderr)
        return INTERRUPTED
    if args.json:
        print(json.dumps(summary))
    else:
        taus = "".join(f"{f'tau {tau * 1e3:g} ms':>16}" for tau in summary["tau_periods_s"])
        print(f"mean F1 over {cfg.heights_mm} mm, ± std over seeds {cfg.seeds}\n{'':>16}{taus}")
        rows = zip(summary["theta_periods_s"], summary["f1_mean"], summary["f1_std"], strict=True)
        for theta, means, stds in rows:
            cells = "".join(f"{f'{m:.3f} ± {sd:.3f}':>16}" for m, sd in zip(means, stds, strict=True))
            print(f"{f'theta {theta * 1e3:g} ms':>16}" + cells)
        print(f"computed {len(summary['computed'])}, skipped {len(summary['skipped'])} cells; wrote {args.out}")
    return 0


def _sysid(args: argparse.Namespace) -> int:
    writable_dir(Path(args.out if args.out is not None else default_path()).parent)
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


RECIPE_FLAGS = {  # TrainConfig fields that train and seeds can change (Science §5's shorter trainings)
    "lr": (float, "Adam's step size (default 1e-3)"),
    "lr_schedule": (str, "constant (default) or cosine: warm-up, then half a cosine to 0"),
    "warmup": (int, "cosine only: updates of linear warm-up (default 0)"),
    "batch_windows": (int, "windows per mini-batch (default 100, as in the paper)"),
    "window_len": (int, "samples per window (default 300, as in the paper)"),
}


def _add_recipe_flags(p: argparse.ArgumentParser) -> None:
    for name, (kind, text) in RECIPE_FLAGS.items():
        p.add_argument(f"--{name.replace('_', '-')}", type=kind, default=None, help=text)


def _recipe(args: argparse.Namespace) -> dict:
    return {k: getattr(args, k) for k in RECIPE_FLAGS if getattr(args, k) is not None}


def _train(args: argparse.Namespace) -> int:
    writable_dir(Path(args.out).parent)
    summary = train_and_save(
        args.model,
        args.data if args.data is not None else data_path("demos"),
        args.out,
        epochs=args.epochs,
        seed=args.seed,
        input_noise=args.input_noise,
        progress=not args.json,
        recipe=_recipe(args),
    )
    print(json.dumps(summary) if args.json else "\n".join(f"{k}: {v}" for k, v in summary.items()))
    return 0


def _seeds(args: argparse.Namespace) -> int:
    summaries = train_seeds(
        args.models,
        args.seeds,
        args.out,
        args.data,
        args.epochs,
        args.input_noise,
        progress=not args.json,
        recipe=_recipe(args),
    )
    rows = [{k: s.get(k) for k in ("model", "seed", "epochs", "input_noise", "wall_s", "kept")} for s in summaries]
    if args.json:
        print(json.dumps({"out": str(args.out or data_dir() / "models" / "seeds"), "checkpoints": rows}))
    else:
        for r in rows:
            what = "kept (same recipe and dataset)" if r["kept"] else f"trained in {r['wall_s']} s"
            print(f"{r['model']} seed {r['seed']}: {what}")
    return 0


def _protocol(args: argparse.Namespace) -> int:
    out = Path(args.out)
    writable_dir(out.parent)
    protocol = Protocol(tuple(args.heights_mm), args.eval_seeds, args.duration_s, args.device)
    ckpts = seed_checkpoints(args.models, args.seeds, args.seeds_dir)
    result = evaluate_seeds(ckpts, protocol, cache=out.parent / f"{out.stem}_cache", progress=not args.json)
    atomic_write_text(out, json.dumps(result.to_dict(), indent=1) + "\n")
    if args.json:
        print(json.dumps({"out": str(out)} | result.to_dict()))
    else:
        for m in args.models:
            cells = [f"{h:g} mm {result.rate(m, h).rate:.0%}" for h in protocol.heights_mm]
            print(f"{m}: " + ", ".join(cells))
        print(f"wrote {out}")
    return 0


def _recipe_check(args: argparse.Namespace) -> int:
    protocol = Protocol(tuple(args.heights_mm), args.eval_seeds, args.duration_s, args.device)
    result = check_recipe(
        _recipe(args) | ({"input_noise": args.input_noise} if args.input_noise is not None else {}),
        args.epochs,
        args.models,
        args.seeds,
        args.out,
        protocol,
        args.data,
        progress=not args.json,
    )
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"recipe {result['tag']} ({result['rule']}):")
    for m, r in result["models"].items():
        c, s = r["candidate"], r["shipped"]
        print(
            f"  {m}: {c['rate']:.0%} [{c['wilson95'][0]:.0%}, {c['wilson95'][1]:.0%}] of {c['n']} letters against "
            f"the shipped {s['rate']:.0%} [{s['wilson95'][0]:.0%}, {s['wilson95'][1]:.0%}], p = {r['p']:.3f}; "
            f"{r['mean_training_s']:.0f} s per training; reaches: {r['reaches']}, fast: {r['fast']}"
        )
    print(f"wrote {Path(args.out) / result['tag'] / 'recipe_check.json'}")
    return 0


def _conditions_run(args: argparse.Namespace) -> tuple:
    """The arguments ``run_conditions`` and ``records_status`` share, from the command line."""
    a = args
    return a.conditions, a.noises, a.out, a.models, a.seeds, _recipe(a), a.epochs, a.eval_seeds, a.trials, a.duration_s


def _conditions_status(args: argparse.Namespace) -> int:
    got = records_status(*_conditions_run(args))
    if args.json:
        print(json.dumps(got))
        return 0
    n_seeds, missing = len(args.seeds), 0
    print(f"records in {args.out} (training seeds {' '.join(map(str, args.seeds))}):")
    for name, by_noise in got.items():
        for noise, by_model in by_noise.items():
            cells = [f"{m.upper()} {len(done)}/{n_seeds}" for m, done in by_model.items()]
            missing += sum(n_seeds - len(done) for done in by_model.values())
            print(f"  {name:13s} noise {noise:4s} " + "  ".join(cells))
    print(f"{missing} training seeds to go (each a training and its evaluation; see docs/conditions.md for the cost)")
    return 0


def _conditions(args: argparse.Namespace) -> int:
    if args.status:
        return _conditions_status(args)
    table = run_conditions(*_conditions_run(args), progress=not args.json, write_table=not args.no_table)
    out = Path(args.out)
    if args.no_table:
        done = len(args.conditions) * len(args.noises) * len(args.models) * len(args.seeds)
        print(json.dumps({"records": done}) if args.json else f"{done} training seeds have a record in {out}")
        return 0
    atomic_write_text(out / "conditions.md", answers_markdown(table))
    _conditions_figure(table, out / "conditions.png")
    if args.json:
        print(json.dumps(table))
        return 0
    for name, a in table["answers"].items():
        print(f"{name} (lead {a['lead_sync_free_max_mrad']} mrad):")
        if "Q1" in a:
            print(f"  Q1 plain recipe writes at 10/40/70 mm: {a['Q1']}")
        for noise in table["noises"]:
            print(f"  noise {noise:g}: Q3 writes up to {a[f'noise {noise:g}']['Q3']} mm")
    print(f"wrote {out / 'conditions.json'}, conditions.md (the Q1-Q4 table) and conditions.png (success per panel)")
    return 0


def _conditions_figure(table: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lettersim.plotting import conditions_success

    fig = conditions_success(table)[0, 0].figure
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=90), suffix=".png")
    plt.close(fig)


def _extrapolation(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lettersim.plotting import extrapolation

    out = Path(args.out)
    if args.wider:
        return _wider(args, out)
    got = measure_extrapolation(
        args.conditions,
        out,
        args.heights_mm,
        args.trials,
        15.0 if args.duration_s is None else args.duration_s,
        args.demo_trials,
        not args.json,
    )
    table = out / "conditions.json"
    conditions = json.loads(table.read_text()) if table.exists() else None
    fig = extrapolation(got, conditions)[0].figure
    atomic_write(out / "extrapolation.png", lambda tmp: fig.savefig(tmp, dpi=90), suffix=".png")
    plt.close(fig)
    if args.json:
        print(json.dumps(got))
        return 0
    for name, c in got["conditions"].items():
        shares = ", ".join(f"{h} {r['outside']:.0%}" for h, r in c["heights"].items())
        print(f"{name}: letter outside the trained poses at {shares}")
    print(f"wrote {out / 'extrapolation.json'} and extrapolation.png (beside conditions.json's success)")
    return 0


def _wider(args: argparse.Namespace, out: Path) -> int:
    name = args.conditions[0]
    got = wider_range_check(
        out,
        name,
        args.models,
        args.seeds,
        trials=args.demo_trials,
        eval_seeds=args.eval_seeds,
        duration_s=45.0 if args.duration_s is None else args.duration_s,
        epochs=args.epochs,
        progress=not args.json,
    )
    if args.json:
        print(json.dumps(got))
        return 0
    trained = "/".join(f"{h:g}" for h in got["trained_mm"])
    for m, rows in got["result"]["models"].items():
        rates = ", ".join(
            f"{h} mm {r['rate']:.0%} [{r['wilson95'][0]:.0%}, {r['wilson95'][1]:.0%}]" for h, r in rows.items()
        )
        print(f"{name}, {m.upper()} trained at {trained} mm: {rates}")
    print(f"an 85 mm letter outside the new range: {got['outside_at_goal']['outside']:.0%}")
    print(f"wrote {out / name / 'wider' / 'wider.json'}")
    return 0


def _claims(args: argparse.Namespace) -> int:
    out = Path(args.out)
    writable_dir(out.parent)
    claims = measure_claims(args.fast, args.seeds_dir, cache=out.parent / f"{out.stem}_cache", progress=not args.json)
    atomic_write_text(out, json.dumps(claims, indent=1) + "\n")
    if args.json:
        print(json.dumps({"out": str(out), "verdicts": {c["id"]: c["verdict"] for c in claims["claims"]}}))
    else:
        for c in claims["claims"]:
            print(f"{c['id']} {c['verdict']}: {c['measured']}")
        for line in claims["missing"]:
            print(line)
        print(f"wrote {out}")
    return 0


def _benchmark(args: argparse.Namespace) -> int:
    out = Path(args.out)
    writable_dir(out.parent)
    try:
        bench = measure_benchmark(
            args.fast, args.seeds_dir, out.parent / f"{out.stem}_cache", args.models, progress=not args.json
        )
    except FileNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    atomic_write_text(out, json.dumps(bench, indent=1) + "\n")
    if args.json:
        print(json.dumps({"out": str(out), "verdicts": verdicts(bench)}))
    else:
        print("\n".join(benchmark_table(bench)))
        print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m lettersim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("bench", help="run a benchmark and print its figures")
    p.add_argument("name", choices=sorted(BENCHES))
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.add_argument("--worlds", type=int, default=None, help="number of worlds in lockstep")
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        help="steps per measured block (sim, teleop, rollout: 1 ms steps; train: updates)",
    )
    p.add_argument("--model", default=None, help="rollout: the checkpoint (default: the shipped models/plt.pt)")
    p.set_defaults(func=_bench)
    p = sub.add_parser("collect", help="teleoperate the training letters and write a dataset")
    p.add_argument("--out", default=None, help="output folder (default: demos/ in lettersim.data_dir())")
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(TRAINED_HEIGHTS_MM))
    p.add_argument("--trials", type=int, default=15, help="trials per height (default 15)")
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
        help="how the operator finds the paper: feel (the shipped demonstrations) or sight (the ink, 0.2 s late; "
        "for --device touch, docs/device.md)",
    )
    p.add_argument(
        "--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the simulated hardware (default: ideal)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_collect)
    p = sub.add_parser("course", help="write the student notebooks, or grade one (see notebooks/README.md)")
    p.add_argument("action", choices=["student", "grade"])
    p.add_argument("notebooks", nargs="*", help="student: solution notebooks (default: all with exercises); grade: one")
    p.add_argument("--out", default=None, help="student: the folder for the student notebooks")
    p.add_argument("--source", default=None, help="grade: the solution notebook (default: notebooks/ of the same name)")
    p.add_argument("--save-executed", default=None, help="grade: also write the executed notebook here")
    p.add_argument("--json", action="store_true", help="grade: print one JSON line")
    p.set_defaults(func=_course)
    p = sub.add_parser("evaluate", help="let a trained model write alone at several heights and score it")
    p.add_argument("--model", required=True, help="a checkpoint, e.g. data/models/plt.pt")
    p.add_argument("--heights-mm", type=float, nargs="+", default=[25.0, 55.0, 85.0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--duration-s", type=float, default=45.0, help="three letters (default 45 s)")
    p.add_argument("--save-trials", default=None, help="folder for one .npz per trial")
    p.add_argument(
        "--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the simulated hardware (default: ideal)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_evaluate)
    p = sub.add_parser("export", help="write the shipped demonstrations in another format (LeRobot v3.0)")
    p.add_argument("--format", required=True, choices=["lerobot"])
    p.add_argument("--out", required=True, help="a new, empty folder")
    p.add_argument("--data", default=None, help="a dataset to export (default: the shipped demos/demos_20ms)")
    p.set_defaults(func=_export)
    p = sub.add_parser("reproduce", help="run every implemented stage and write results/")
    p.add_argument("--out", default="results", help="output folder (default: results/)")
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")
    p.add_argument("--retrain", action="store_true", help="train CONV, MD and PLT afresh instead of the shipped ones")
    p.set_defaults(func=_reproduce)
    p = sub.add_parser("score", help="the strict letter score of saved trials (one .npz or a folder)")
    p.add_argument("path", help="a .npz with ink_xy_mm, ink_t_s, reference_strokes_mm, or a folder of them")
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.set_defaults(func=_score)
    p = sub.add_parser("sweep", help="train and score a multi-rate LSTM per (theta, tau) sampling period")
    p.add_argument("--out", default="results/sweep", help="output folder, one JSON per cell (default: results/sweep)")
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument("--theta-periods-ms", type=float, nargs="+", default=[p * 1e3 for p in SWEEP.theta_periods_s])
    p.add_argument("--tau-periods-ms", type=float, nargs="+", default=[p * 1e3 for p in SWEEP.tau_periods_s])
    p.add_argument(
        "--epochs", type=int, default=SWEEP.epochs, help=f"mini-batch updates per cell (default {SWEEP.epochs})"
    )
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(SWEEP.heights_mm))
    p.add_argument(
        "--duration-s", type=float, default=SWEEP.duration_s, help=f"default {SWEEP.duration_s:g} s (three letters)"
    )
    seeds = " ".join(map(str, SWEEP.seeds))
    p.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=list(SWEEP.seeds),
        help=f"training seeds, one run each (default {seeds})",
    )
    p.add_argument("--backend", choices=list(BACKENDS), default=None, help="default: joblib")
    p.add_argument("--jobs", type=int, default=2, help="cells at once (joblib; dask without --scheduler)")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address, e.g. tcp://host:8786")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_sweep)
    p = sub.add_parser("sysid", help="identify both arms (Sec. III) and write data/identified_params.json")
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.add_argument("--out", default=None, help="params file (default: identified_params.json in lettersim.data_dir())")
    p.add_argument("--seed", type=int, default=0, help="encoder noise and excitation seed")
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")
    p.add_argument("--peer", action="store_true", help="also fit with mujoco.sysid (about 10 s more)")
    p.set_defaults(func=_sysid)
    p = sub.add_parser("train", help="train CONV, MD, PLT (Table III), ACT or AR and write a checkpoint")
    p.add_argument("--model", required=True, choices=list(MODELS))
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument("--out", required=True, help="checkpoint file, e.g. data/models/plt.pt (a .json summary beside it)")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default 2000, as in the paper)")
    p.add_argument("--seed", type=int, default=0, help="initial weights, validation split and mini-batches")
    p.add_argument(
        "--input-noise",
        type=float,
        default=None,
        help="std of the Gaussian noise on the normalised inputs (default 0.3; 0: the paper's plain recipe)",
    )
    _add_recipe_flags(p)
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_train)
    p = sub.add_parser("seeds", help="train each model once per training seed into data/models/seeds/ (resumable)")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["conv", "md", "plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS))
    p.add_argument("--out", default=None, help="folder (default: models/seeds/ in lettersim.data_dir())")
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default: the recipe's)")
    p.add_argument("--input-noise", type=float, default=None, help="default: the recipe's (0.3)")
    _add_recipe_flags(p)
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_seeds)
    p = sub.add_parser("protocol", help="every training seed at every height x evaluation seed, with intervals")
    p.add_argument("--out", default="results/protocol.json", help="JSON file (a _cache folder goes beside it)")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["conv", "md", "plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="training seeds")
    p.add_argument("--seeds-dir", default=None, help="default: models/seeds/ in lettersim.data_dir()")
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(PROTOCOL_HEIGHTS_MM))
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--duration-s", type=float, default=45.0)
    p.add_argument("--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the hardware that writes")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_protocol)
    p = sub.add_parser("claims", help="the paper's claims C1-C6 under Science's protocol (reproduce's claims stage)")
    p.add_argument("--out", default="results/claims.json", help="JSON file (a _cache folder goes beside it)")
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")
    p.add_argument("--seeds-dir", default=None, help="training seeds (default: models/seeds/ in lettersim.data_dir())")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_claims)
    p = sub.add_parser("benchmark", help="Successors: all five models' training seeds under Science's protocol")
    p.add_argument("--out", default="results/benchmark.json", help="JSON file (a _cache folder goes beside it)")
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=list(BENCHMARK_MODELS))
    p.add_argument("--seeds-dir", default=None, help="training seeds (default: models/seeds/ in lettersim.data_dir())")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_benchmark)
    p = sub.add_parser("conditions", help="Science §4: Q1-Q4 under {ideal, touch} x {today, varied} x input noise")
    p.add_argument("--conditions", nargs="+", choices=list(CONDITIONS), default=list(CONDITIONS))
    p.add_argument("--noises", type=float, nargs="+", default=list(NOISES), help="input noises (default 0 0.3)")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["conv", "md", "plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="training seeds")
    p.add_argument("--out", default="results/conditions", help="folder: demonstrations, seeds, conditions.json")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default: the recipe's 2000)")
    _add_recipe_flags(p)
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--trials", type=int, default=15, help="demonstrations per trained height (default 15)")
    p.add_argument("--duration-s", type=float, default=45.0, help="each evaluation run [s] (default 45)")
    p.add_argument("--status", action="store_true", help="only list the training seeds that have a record; no run")
    p.add_argument(
        "--no-table", action="store_true", help="train and record only; leave conditions.json/.md/.png as they are"
    )
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_conditions)
    p = sub.add_parser(
        "extrapolation", help="Science §4's goal: how much of a letter at each height lies outside the trained poses"
    )
    p.add_argument("--conditions", nargs="+", choices=list(CONDITIONS), default=list(CONDITIONS))
    p.add_argument("--out", default="results/conditions", help="the conditions' folder (their demos, conditions.json)")
    p.add_argument("--heights-mm", type=float, nargs="+", default=None, help="default: the protocol's, 10-100 mm")
    p.add_argument("--trials", type=int, default=3, help="letters of the operator's per height (default 3)")
    p.add_argument(
        "--duration-s", type=float, default=None, help="each letter trial [s] (default 15), with --wider each run (45)"
    )
    p.add_argument("--demo-trials", type=int, default=15, help="the conditions' demonstrations per trained height")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.add_argument(
        "--wider",
        action="store_true",
        help="test the reason instead: train on 10/40/100 mm (the first condition) and write at 85 mm",
    )
    p.add_argument("--models", nargs="+", choices=["conv", "md", "plt"], default=["plt"], help="with --wider")
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="with --wider: training seeds")
    p.add_argument("--epochs", type=int, default=None, help="with --wider: mini-batch updates (the recipe's 2000)")
    p.add_argument("--eval-seeds", type=int, default=5, help="with --wider: evaluation seeds (default 5)")
    p.set_defaults(func=_extrapolation)
    p = sub.add_parser(
        "recipe-check", help="Science §5: train a shorter recipe per seed, score it beside the shipped one"
    )
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="training seeds")
    p.add_argument("--out", default="results/recipes", help="folder: one subfolder per recipe")
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default: the recipe's 2000)")
    p.add_argument("--input-noise", type=float, default=None, help="default: the recipe's (0.3)")
    _add_recipe_flags(p)
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(CHECK_HEIGHTS_MM))
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--duration-s", type=float, default=45.0)
    p.add_argument("--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the hardware that writes")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_recipe_check)
    return parser


def _os_error(err: OSError) -> str:
    """One line naming the path: ``cannot write /x/y: Permission denied``, ``/x/y: No such file or directory``."""
    if err.filename is None:
        return str(err)
    what = "cannot write " if isinstance(err, NotWritableError) else ""
    return f"{what}{err.filename}: {err.strerror or err}"


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand. Returns 0; 2 on bad input or a file that cannot be written or read (one
    ``error: ...`` line on stderr, no traceback); 130 on Ctrl-C (one line: ``interrupted``, and for
    the sweep how many cells are done)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, DataNotFound) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {_os_error(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C elsewhere: every file is written atomically, so none is left half-written
        print("interrupted", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
