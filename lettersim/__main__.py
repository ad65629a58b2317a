"""Command line: ``python -m lettersim COMMAND`` (``--help`` lists the ten; docs/cli.md has every flag).

sysid, collect, train, evaluate, score, bench, export, course, reproduce, and ``study NAME`` for the
studies (claims, benchmark, conditions, extrapolation, recipe, sweep). A command's module
(``lettersim.cli.library`` or ``lettersim.cli.study``) is imported only when it runs, so ``--help``
needs neither torch nor MuJoCo. The names of the previous release (``seeds``, ``protocol``,
``claims``, ``benchmark``, ``conditions``, ``extrapolation``, ``recipe-check``, ``sweep``) still work
and say which command replaces them.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from lettersim.cli.common import HELP, INTERRUPTED, os_error

__all__ = ["ALIASES", "COMMANDS", "build_parser", "main"]

# command -> the module that defines it (its COMMANDS maps the name to a function adding its parser)
COMMANDS = {
    "sysid": "lettersim.cli.library",
    "collect": "lettersim.cli.library",
    "train": "lettersim.cli.library",
    "evaluate": "lettersim.cli.library",
    "score": "lettersim.cli.library",
    "study": "lettersim.cli.study",
    "reproduce": "lettersim.cli.library",
    "course": "lettersim.cli.library",
    "bench": "lettersim.cli.library",
    "export": "lettersim.cli.library",
}
# the previous release's names -> the words that replace them
ALIASES = {
    "seeds": ["train", "--seeds", "0", "1", "2", "3", "4"],
    "protocol": ["evaluate", "--protocol"],
    "claims": ["study", "claims"],
    "benchmark": ["study", "benchmark"],
    "conditions": ["study", "conditions"],
    "extrapolation": ["study", "extrapolation"],
    "recipe-check": ["study", "recipe"],
    "sweep": ["study", "sweep"],
}


def _top_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog="python -m lettersim",
        description="lettersim: the paper's experiment in MuJoCo, its models and its studies.",
        epilog="python -m lettersim COMMAND --help shows a command's flags (docs/cli.md lists them all).",
    )


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The parser with every command's flags (``commands``: only those, importing only their modules)."""
    parser = _top_parser()
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in commands or COMMANDS:
        importlib.import_module(COMMANDS[name]).COMMANDS[name](sub)
    return parser


def _help() -> str:
    parser = _top_parser()
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        sub.add_parser(name, help=HELP[name])
    return parser.format_help()


def main(argv: list[str] | None = None) -> int:
    """Run one command. Returns 0; 2 on bad input, a file that cannot be written or read, or one the
    project ships that the command would replace without ``--overwrite`` (one ``error: ...`` line on
    stderr, no traceback); 130 on Ctrl-C (one line: ``interrupted``, and for
    the sweep how many cells are done)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_help(), end="")
        return 0 if argv else 2
    if argv[0] in ALIASES:
        new = ALIASES[argv[0]]
        shown = " ".join(w for w in new if not w.isdigit())
        print(f"note: `{argv[0]}` is now `{shown}`; the old name works for this release", file=sys.stderr)
        argv = new + argv[1:]
    if argv[0] not in COMMANDS:
        _top_parser().error(f"unknown command {argv[0]!r}; choose from {', '.join(COMMANDS)}")
    args = build_parser([argv[0]]).parse_args(argv)
    from lettersim._io import keep_shipped
    from lettersim.paths import DataNotFound

    try:
        with keep_shipped(not getattr(args, "overwrite", False)):  # a shipped file is replaced only when asked
            return args.func(args)
    except (ValueError, DataNotFound) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {os_error(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C elsewhere: every file is written atomically, so none is left half-written
        print("interrupted", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
