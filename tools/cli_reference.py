"""Write docs/cli.md from the parser: ``python tools/cli_reference.py``."""

from pathlib import Path

from lettersim.__main__ import build_parser
from lettersim._io import atomic_write_text
from lettersim.cli.common import HELP
from lettersim.cli.reference import cli_reference

if __name__ == "__main__":
    path = Path(__file__).resolve().parent.parent / "docs" / "cli.md"
    atomic_write_text(path, cli_reference(build_parser(), HELP))
    print(f"wrote {path}")
