"""``python -m lettersim study NAME``: the questions asked under the protocol (``lettersim.studies``).

claims (the paper's C1-C6), benchmark (all five models), conditions (device x operator x input
noise), extrapolation (how far a height lies outside the trained poses), recipe (a training recipe
against the shipped one), sweep (the sampling-period grid).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from lettersim._io import atomic_write, atomic_write_text, refuse_shipped, writable_dir
from lettersim.cli.common import (
    HELP,
    INTERRUPTED,
    add_command,
    add_eval_jobs,
    add_fast,
    add_json,
    add_overwrite,
    add_recipe_flags,
    output_file,
    recipe_of,
)
from lettersim.models import MODELS
from lettersim.params import DEVICE_PRESETS
from lettersim.studies.benchmark import BENCHMARK_MODELS, benchmark_table, measure_benchmark, verdicts
from lettersim.studies.claims import measure_claims, measure_model_claims
from lettersim.studies.conditions import CONDITIONS, NOISES, answers_markdown, run_conditions
from lettersim.studies.every_seed import pen_table
from lettersim.studies.extrapolation import measure_extrapolation, pen_heights, wider_range_check
from lettersim.studies.protocol import TRAINING_SEEDS, Protocol
from lettersim.studies.recipes import CHECK_HEIGHTS_MM, check_recipe
from lettersim.studies.selection import Selection
from lettersim.studies.sweep import BACKENDS, SweepConfig, SweepInterrupted, run_sweep

__all__ = ["STUDIES", "add_study"]

SWEEP = SweepConfig()  # the sweep's defaults
PEN_HEIGHTS_MM = (10.0, 40.0, 70.0, 78.0, 85.0, 100.0)  # --pen: the trained heights, then up to where no model writes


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
        clock=args.clock,
        ensemble=args.ensemble,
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
            cells = "".join(
                f"{'-' if m is None else f'{m:.3f} ± {sd:.3f}':>16}" for m, sd in zip(means, stds, strict=True)
            )
            print(f"{f'theta {theta * 1e3:g} ms':>16}" + cells)
        print(f"computed {len(summary['computed'])}, skipped {len(summary['skipped'])} cells; wrote {args.out}")
    return 0


def _recipe_check(args: argparse.Namespace) -> int:
    protocol = Protocol(tuple(args.heights_mm), args.eval_seeds, args.duration_s, args.device)
    result = check_recipe(
        recipe_of(args) | ({"input_noise": args.input_noise} if args.input_noise is not None else {}),
        args.epochs,
        args.models,
        args.seeds,
        args.out,
        protocol,
        args.data,
        progress=not args.json,
        select=Selection(every=args.select_every) if args.select_every else None,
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
    """``run_conditions``' arguments from the command line (the jobs and their spec)."""
    a = args
    return (
        a.conditions,
        a.noises,
        a.out,
        a.models,
        a.seeds,
        recipe_of(a),
        a.epochs,
        a.eval_seeds,
        a.trials,
        a.duration_s,
    )


def _conditions_status(args: argparse.Namespace) -> int:
    got = run_conditions(*_conditions_run(args), progress=False, status=True)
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
    if not args.no_table:  # the records are checked by run_conditions, before any run
        refuse_shipped([Path(args.out) / f"conditions.{ext}" for ext in ("json", "md", "png")], args.overwrite)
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
    if args.pen:
        refuse_shipped([out / "pen_heights.json"], args.overwrite)
        return _pen(args, out)
    if args.wider:
        refuse_shipped([out / args.conditions[0] / "wider" / "wider.json"], args.overwrite)
        return _wider(args, out)
    refuse_shipped([out / "extrapolation.json", out / "extrapolation.png"], args.overwrite)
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


def _pen(args: argparse.Namespace, out: Path) -> int:
    heights = PEN_HEIGHTS_MM if args.heights_mm is None else args.heights_mm
    duration_s = 45.0 if args.duration_s is None else args.duration_s
    records = [pen_heights(paths, heights, duration_s=duration_s, data=args.data) for paths in args.pen]
    got = {"heights_mm": [float(h) for h in heights], "records": records}
    writable_dir(out)
    atomic_write_text(out / "pen_heights.json", json.dumps(got, indent=1) + "\n")
    if args.json:
        print(json.dumps(got))
        return 0
    print(pen_table(got))
    print(f"wrote {out / 'pen_heights.json'}")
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
    out = output_file(args.out, args.overwrite)
    cache = out.parent / f"{out.stem}_cache"
    if args.models is not None:
        seeds = TRAINING_SEEDS if args.seeds is None else tuple(args.seeds)
        claims = measure_model_claims(
            args.models, args.seeds_dir, cache, args.fast, not args.json, seeds, args.ensemble, args.jobs
        )
    elif args.seeds is not None or args.ensemble is not None:
        print("error: --seeds and --ensemble go with --models (C1-C3 of three models)", file=sys.stderr)
        return 2
    else:
        claims = measure_claims(args.fast, args.seeds_dir, cache=cache, progress=not args.json, jobs=args.jobs)
    atomic_write_text(out, json.dumps(claims, indent=1) + "\n")
    if args.json:
        print(json.dumps({"out": str(out), "verdicts": {c["id"]: c["verdict"] for c in claims["claims"]}}))
    else:
        for c in claims["claims"]:
            print(f"{c['id']} {c['verdict']}: {c['measured']}")
        for line in claims.get("missing", []):
            print(line)
        print(f"wrote {out}")
    return 0


def _benchmark(args: argparse.Namespace) -> int:
    out = output_file(args.out, args.overwrite)
    try:
        bench = measure_benchmark(
            args.fast, args.seeds_dir, out.parent / f"{out.stem}_cache", args.models, not args.json, args.jobs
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


STUDIES = ("claims", "benchmark", "conditions", "extrapolation", "recipe", "sweep")


def add_study(top) -> None:
    """``study {claims,benchmark,conditions,extrapolation,recipe,sweep}`` under the top-level parser ``top``."""
    study = top.add_parser("study", help=HELP["study"])
    sub = study.add_subparsers(dest="study", required=True, metavar="{" + ",".join(STUDIES) + "}")
    p = add_command(sub, "claims", _claims)
    p.add_argument("--out", default="results/claims.json", help="JSON file (a _cache folder goes beside it)")
    add_fast(p)
    p.add_argument("--seeds-dir", default=None, help="training seeds (default: models/seeds/ in lettersim.data_dir())")
    p.add_argument(
        "--models",
        nargs=3,
        choices=list(MODELS),
        default=None,
        help="C1-C3 only, of three models in CONV's, MD's and PLT's places (e.g. conv-t md-t plt-t)",
    )
    p.add_argument("--seeds", type=int, nargs="+", default=None, help="--models: training seeds (default 0-4)")
    p.add_argument(
        "--ensemble",
        type=int,
        default=None,
        help="--models: each unit the mean of K training seeds' outputs, --seeds taken K at a time in order",
    )
    add_eval_jobs(p)
    add_json(p)
    add_overwrite(p)
    p = add_command(sub, "benchmark", _benchmark)
    p.add_argument("--out", default="results/benchmark.json", help="JSON file (a _cache folder goes beside it)")
    add_fast(p)
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=list(BENCHMARK_MODELS))
    p.add_argument("--seeds-dir", default=None, help="training seeds (default: models/seeds/ in lettersim.data_dir())")
    add_eval_jobs(p)
    add_json(p)
    add_overwrite(p)
    p = add_command(sub, "conditions", _conditions)
    p.add_argument("--conditions", nargs="+", choices=list(CONDITIONS), default=list(CONDITIONS))
    p.add_argument("--noises", type=float, nargs="+", default=list(NOISES), help="input noises (default 0 0.3)")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["conv", "md", "plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="training seeds")
    p.add_argument("--out", default="results/conditions", help="folder: demonstrations, seeds, conditions.json")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default: the recipe's 2000)")
    add_recipe_flags(p)
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--trials", type=int, default=15, help="demonstrations per trained height (default 15)")
    p.add_argument("--duration-s", type=float, default=45.0, help="each evaluation run [s] (default 45)")
    p.add_argument("--status", action="store_true", help="only list the training seeds that have a record; no run")
    p.add_argument(
        "--no-table", action="store_true", help="train and record only; leave conditions.json/.md/.png as they are"
    )
    add_json(p)
    add_overwrite(p)
    p = add_command(sub, "extrapolation", _extrapolation)
    p.add_argument("--conditions", nargs="+", choices=list(CONDITIONS), default=list(CONDITIONS))
    p.add_argument("--out", default="results/conditions", help="the conditions' folder (their demos, conditions.json)")
    p.add_argument("--heights-mm", type=float, nargs="+", default=None, help="default: the protocol's, 10-100 mm")
    p.add_argument("--trials", type=int, default=3, help="letters of the operator's per height (default 3)")
    p.add_argument(
        "--duration-s", type=float, default=None, help="each letter trial [s] (default 15), with --wider each run (45)"
    )
    p.add_argument("--demo-trials", type=int, default=15, help="the conditions' demonstrations per trained height")
    add_json(p)
    p.add_argument(
        "--wider",
        action="store_true",
        help="test the reason instead: train on 10/40/100 mm (the first condition) and write at 85 mm",
    )
    p.add_argument("--models", nargs="+", choices=["conv", "md", "plt"], default=["plt"], help="with --wider")
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="with --wider: training seeds")
    p.add_argument("--epochs", type=int, default=None, help="with --wider: mini-batch updates (the recipe's 2000)")
    p.add_argument("--eval-seeds", type=int, default=5, help="with --wider: evaluation seeds (default 5)")
    p.add_argument(
        "--pen",
        nargs="+",
        action="append",
        default=None,
        metavar="CHECKPOINT",
        help="measure how high the pen lifts instead: these checkpoints (several: writing as one) write at "
        "--heights-mm (default 10 40 70 78 85 100), beside the demonstrations; repeat for another model; "
        "writes OUT/pen_heights.json",
    )
    p.add_argument("--data", default=None, help="with --pen: the demonstrations beside (default: the shipped demos/)")
    add_overwrite(p)
    p = add_command(sub, "recipe", _recipe_check)
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=["plt"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(TRAINING_SEEDS), help="training seeds")
    p.add_argument("--out", default="results/recipes", help="folder: one subfolder per recipe")
    p.add_argument("--data", default=None, help="dataset folder holding demos_20ms (default: the shipped demos/)")
    p.add_argument("--epochs", type=int, default=None, help="mini-batch updates (default: the recipe's 2000)")
    p.add_argument("--input-noise", type=float, default=None, help="default: the recipe's (0.3)")
    add_recipe_flags(p)
    p.add_argument("--heights-mm", type=float, nargs="+", default=list(CHECK_HEIGHTS_MM))
    p.add_argument("--eval-seeds", type=int, default=5)
    p.add_argument("--duration-s", type=float, default=45.0)
    p.add_argument("--device", choices=sorted(DEVICE_PRESETS), default="ideal", help="the hardware that writes")
    p.add_argument(
        "--select-every",
        type=int,
        default=0,
        help="keep the weights every N updates and choose by rollouts at 10/40/70 mm (seeds from 1000); 0: the last",
    )
    add_json(p)
    add_overwrite(p)
    p = add_command(sub, "sweep", _sweep)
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
    p.add_argument(
        "--clock",
        action="store_true",
        help="not in the paper: each cell's model also sees the time since the letter began (PLT-T at 400/20 ms)",
    )
    p.add_argument(
        "--ensemble",
        type=int,
        default=SWEEP.ensemble,
        help="not in the paper: trainings per cell and seed, writing as one (the mean of their outputs); "
        "seed k's members are seeds k*N ... k*N+N-1 (default 1: one training)",
    )
    p.add_argument("--backend", choices=list(BACKENDS), default=None, help="default: joblib")
    p.add_argument("--jobs", type=int, default=2, help="cells at once (joblib; dask without --scheduler)")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address, e.g. tcp://host:8786")
    add_json(p)
    add_overwrite(p)


COMMANDS = {"study": add_study}
