"""docs/cli.md, made from the parser itself: every command, its one line, its flags and defaults.

``python tools/cli_reference.py`` writes it; ``tests/test_cli.py`` fails when it is stale.
"""

from __future__ import annotations

import argparse

__all__ = ["cli_reference"]

HEADER = """# Command reference

Made from the parser by `python tools/cli_reference.py` (a test fails when this page is stale).
`python -m lettersim COMMAND --help` prints the same for one command. Every command that writes
validates its arguments and its output folder before any work, writes each file atomically, and
exits 2 with one `error: ...` line on bad input (130 on Ctrl-C). Default outputs go under `results/`;
nothing is written into the shipped `data/` unless `--out` names it, and a command that would replace
a shipped file (any file already in `lettersim.data_dir()`, or one tracked by git) refuses, naming
it, unless given `--overwrite`.
"""


def _flags(parser: argparse.ArgumentParser) -> list[str]:
    rows = ["| flag | default | what |", "|---|---|---|"]
    for action in parser._actions:  # argparse offers no public list of a parser's arguments
        if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
            continue
        name = ", ".join(action.option_strings) or action.dest
        if action.choices is not None:
            name += " {" + ",".join(map(str, action.choices)) + "}"
        value = action.default
        if value is None or value is False or value == argparse.SUPPRESS:
            default = ""
        elif isinstance(value, list | tuple):
            default = "`" + " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + "`"
        else:
            default = f"`{value:g}`" if isinstance(value, float) else f"`{value}`"
        rows.append(f"| `{name}` | {default} | {(action.help or '').replace('|', '/')} |")
    return rows


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def cli_reference(parser: argparse.ArgumentParser, helps: dict[str, str]) -> str:
    """The markdown page for ``parser`` (the full one, ``lettersim.__main__.build_parser()``)."""
    out = [HEADER]
    for name, sub in _subcommands(parser).items():
        out += [f"## `{name}`", "", helps[name], ""]
        nested = _subcommands(sub)
        if nested:
            for inner, p in nested.items():
                out += [f"### `{name} {inner}`", "", helps[inner], ""] + _flags(p) + [""]
        else:
            out += _flags(sub) + [""]
    return "\n".join(out).rstrip() + "\n"
