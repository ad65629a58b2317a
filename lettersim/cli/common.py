"""What every command shares: the shared flags, the output file's checks, the exit codes, one line for a file error."""

from __future__ import annotations

import argparse
from pathlib import Path

from lettersim._io import NotWritableError, refuse_shipped, writable_dir

__all__ = [
    "HELP",
    "INTERRUPTED",
    "RECIPE_FLAGS",
    "RESULTS",
    "add_command",
    "add_fast",
    "add_json",
    "add_overwrite",
    "add_recipe_flags",
    "os_error",
    "output_file",
    "recipe_of",
]

RESULTS = Path("results")  # where a command writes unless --out says otherwise: never the shipped data/

INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C
HELP = {  # each command's one line, for --help (read without importing the command)
    "bench": "run a benchmark and print its figures (sim, teleop, train, score, rollout)",
    "collect": "teleoperate the training letters and write a dataset",
    "course": "write the student notebooks, or grade one or a class (see notebooks/README.md)",
    "evaluate": "let a model write alone and score it; --protocol: every training seed x evaluation seed",
    "export": "write the shipped demonstrations in another format (LeRobot v3.0)",
    "reproduce": "run every stage of the paper and the claims, write results/",
    "score": "the strict letter score of saved trials (one .npz or a folder)",
    "sysid": "identify both arms (Sec. III) and write their parameters (default results/identified_params.json)",
    "train": "train a model into one checkpoint; --seeds: each model once per training seed (resumable)",
    "claims": "the paper's claims C1-C6 under the protocol (reproduce's claims stage)",
    "benchmark": "all five models' training seeds under the protocol",
    "conditions": "Q1-Q4 under {ideal, touch} x {today, varied} x input noise (docs/conditions.md)",
    "extrapolation": "how much of a letter at each height lies outside the trained poses",
    "recipe": "train a candidate recipe per seed and score it beside the shipped one (docs/training.md)",
    "sweep": "train and score a multi-rate LSTM per (theta, tau) sampling period",
    "study": "a question asked under the protocol: claims, benchmark, conditions, extrapolation, recipe, sweep",
}
RECIPE_FLAGS = {  # TrainConfig fields that train and the studies can change (docs/training.md)
    "lr": (float, "Adam's step size (default 1e-3)"),
    "lr_schedule": (str, "constant (default) or cosine: warm-up, then half a cosine to 0"),
    "warmup": (int, "cosine only: updates of linear warm-up (default 0)"),
    "batch_windows": (int, "windows per mini-batch (default 100, as in the paper)"),
    "window_len": (int, "samples per window (default 300, as in the paper)"),
}


def add_recipe_flags(p: argparse.ArgumentParser) -> None:
    """``--lr``, ``--lr-schedule``, ``--warmup``, ``--batch-windows``, ``--window-len`` (default: the recipe's)."""
    for name, (kind, text) in RECIPE_FLAGS.items():
        p.add_argument(f"--{name.replace('_', '-')}", type=kind, default=None, help=text)


def add_overwrite(p: argparse.ArgumentParser) -> None:
    """``--overwrite``: without it a command refuses to replace a shipped file (data folder, or tracked by git)."""
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace files the project ships (in lettersim.data_dir() or tracked by git); else refused",
    )


def add_command(sub, name: str, func) -> argparse.ArgumentParser:
    """The command ``name`` under the subparsers ``sub``: its one line of ``HELP``, run by ``func(args)``."""
    p = sub.add_parser(name, help=HELP[name])
    p.set_defaults(func=func)
    return p


def add_fast(p: argparse.ArgumentParser) -> None:
    """``--fast``: the small sizes CI runs."""
    p.add_argument("--fast", action="store_true", help="small sizes, as in CI")


def add_eval_jobs(p: argparse.ArgumentParser, default: int | None = 1) -> None:
    """``--jobs N``: training seeds evaluated at once, in N worker processes (the letters do not change)."""
    text = "default: one per CPU" if default is None else f"default: {default}"
    p.add_argument(
        "--jobs", type=int, default=default, help=f"training seeds evaluated at once, one process each ({text})"
    )


def add_json(p: argparse.ArgumentParser, bar: bool = True) -> None:
    """``--json``: one JSON line on stdout (and, where the command has one, ``bar``: no progress bar)."""
    p.add_argument("--json", action="store_true", help="print one JSON line" + (", no progress bar" if bar else ""))


def output_file(out: str | Path, overwrite: bool) -> Path:
    """``out`` as a Path, refused where it is a shipped file (unless ``overwrite``) and where its folder
    cannot be written: checked before any work, so a long run never ends in an unwritable path."""
    out = Path(out)
    refuse_shipped([out], overwrite)
    writable_dir(out.parent)
    return out


def recipe_of(args: argparse.Namespace) -> dict:
    """The ``TrainConfig`` changes given on the command line."""
    return {k: getattr(args, k) for k in RECIPE_FLAGS if getattr(args, k) is not None}


def os_error(err: OSError) -> str:
    """One line naming the path: ``cannot write /x/y: Permission denied``, ``/x/y: No such file or directory``."""
    if err.filename is None:
        return str(err)
    what = "cannot write " if isinstance(err, NotWritableError) else ""
    return f"{what}{err.filename}: {err.strerror or err}"
