"""Ship the headline figures and write the README's results section from them.

``python tools/readme_results.py results/headline.json [results/claims.json] [results/benchmark.json]``
copies the files that ``python -m lettersim reproduce --out results`` (or ``claims``, ``benchmark``)
wrote to ``data/results/`` (under their own names) and rewrites the README between its results
markers (with ``data/sweep/summary.json``, and the claims and the benchmark when
``data/results/claims.json`` and ``benchmark.json`` are there);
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
from lettersim.studies.results import readme_mismatch, update_readme  # noqa: E402

SHIPPED = ROOT / "data" / "results" / "headline.json"
SWEEP = ROOT / "data" / "sweep" / "summary.json"


def main(argv: list[str]) -> int:
    if argv == ["--check"]:
        problem = readme_mismatch(ROOT / "README.md", SHIPPED, SWEEP)
        print(problem or "README agrees with data/results/headline.json")
        return 1 if problem else 0
    extra = {Path(a).name for a in argv[1:]}
    if not argv or len(argv) > 3 or not extra <= {"claims.json", "benchmark.json"} or len(extra) != len(argv) - 1:
        print(__doc__, file=sys.stderr)
        return 2
    files = [json.loads(Path(a).read_text()) for a in argv]
    for name, content in zip(argv, files, strict=True):
        if content.get("fast"):
            print(f"error: {name} comes from a --fast run; ship a full run's figures", file=sys.stderr)
            return 2
    SHIPPED.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(SHIPPED, json.dumps(files[0], indent=1) + "\n")
    for name, content in zip(argv[1:], files[1:], strict=True):
        atomic_write_text(SHIPPED.with_name(Path(name).name), json.dumps(content, indent=1) + "\n")
    changed = update_readme(ROOT / "README.md", SHIPPED, SWEEP)
    print(f"wrote {SHIPPED}; README {'updated' if changed else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
