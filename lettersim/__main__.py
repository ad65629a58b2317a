"""Command line: ``python -m lettersim {bench,reproduce} ...``."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main"]


def _bench(args: argparse.Namespace) -> int:
    from lettersim.bench import BENCHES

    kwargs = {}
    if args.worlds is not None:
        kwargs["n_worlds"] = args.worlds
    if args.steps is not None:
        kwargs["steps"] = args.steps
    result = BENCHES[args.name](**kwargs)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>20}: {value}")
    return 0


def _collect(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from lettersim.data.collect import collect

    t0 = time.perf_counter()
    ds = collect(args.heights_mm, args.trials, args.duration_s, seed=args.seed, progress=not args.json)
    elapsed = time.perf_counter() - t0
    out = Path(args.out)
    written = [str(p) for p in ds.save(out / "demos_1ms")]
    if args.period_ms:
        short = ds.__class__(tuple(d.resample(args.period_ms * 1e-3) for d in ds), ds.meta)
        written += [str(p) for p in short.save(out / f"demos_{args.period_ms:g}ms")]
    result = {"demos": len(ds), "collect_s": round(elapsed, 2), "files": written}
    print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from lettersim.reproduce import reproduce

    summary = reproduce(args.out, fast=args.fast)
    print(json.dumps(summary, indent=1))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from lettersim.bench import BENCHES

    parser = argparse.ArgumentParser(prog="python -m lettersim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("bench", help="run a benchmark and print its figures")
    p.add_argument("name", choices=sorted(BENCHES))
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.add_argument("--worlds", type=int, default=None, help="number of worlds in lockstep")
    p.add_argument("--steps", type=int, default=None, help="1 ms steps per measured block")
    p.set_defaults(func=_bench)
    p = sub.add_parser("collect", help="teleoperate the training letters and write a dataset")
    p.add_argument("--out", default="data/demos", help="output folder (default: data/demos)")
    p.add_argument("--heights-mm", type=float, nargs="+", default=[10.0, 40.0, 70.0])
    p.add_argument("--trials", type=int, default=15, help="trials per height (default 15)")
    p.add_argument("--duration-s", type=float, default=15.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--period-ms", type=float, default=20.0, help="also write a copy resampled to this period")
    p.add_argument("--json", action="store_true", help="print one JSON line, no progress bar")
    p.set_defaults(func=_collect)
    p = sub.add_parser("reproduce", help="run every implemented stage and write results/")
    p.add_argument("--out", default="results", help="output folder (default: results/)")
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")
    p.set_defaults(func=_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
