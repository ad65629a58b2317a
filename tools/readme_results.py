"""Ship the headline figures and write the README's results section from them.

``python tools/readme_results.py results/headline.json`` copies the file that
``python -m lettersim reproduce --out results`` wrote to ``data/results/headline.json`` and
rewrites the README between its results markers (with ``data/sweep/summary.json``);
``python tools/readme_results.py --check`` only says whether the README agrees with the shipped
file (tests/test_results.py does the same).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lettersim._io import atomic_write_text  # noqa: E402
from lettersim.results import readme_mismatch, update_readme  # noqa: E402

SHIPPED = ROOT / "data" / "results" / "headline.json"
SWEEP = ROOT / "data" / "sweep" / "summary.json"


def main(argv: list[str]) -> int:
    if argv == ["--check"]:
        problem = readme_mismatch(ROOT / "README.md", SHIPPED, SWEEP)
        print(problem or "README agrees with data/results/headline.json")
        return 1 if problem else 0
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    head = json.loads(Path(argv[0]).read_text())
    if head.get("fast"):
        print(f"error: {argv[0]} comes from reproduce --fast; ship a full run's figures", file=sys.stderr)
        return 2
    SHIPPED.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(SHIPPED, json.dumps(head, indent=1) + "\n")
    changed = update_readme(ROOT / "README.md", SHIPPED, SWEEP)
    print(f"wrote {SHIPPED}; README {'updated' if changed else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
