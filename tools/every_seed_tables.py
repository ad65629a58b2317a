"""Rewrite the generated tables of docs/every_seed.md from the shipped results: ``python tools/every_seed_tables.py``
(``--check`` only says whether they are current; tests/test_every_seed.py does the same)."""

import sys
from pathlib import Path

from lettersim.paths import data_dir
from lettersim.studies.every_seed import update_page

PAGE = Path(__file__).resolve().parent.parent / "docs" / "every_seed.md"

if __name__ == "__main__":
    problem = update_page(PAGE, data_dir(), write="--check" not in sys.argv)
    print(problem or f"{PAGE} is current")
    sys.exit(1 if problem and "--check" in sys.argv else 0)
