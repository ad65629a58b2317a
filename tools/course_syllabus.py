"""Write the syllabus table of ``notebooks/README.md`` from the notebooks themselves.

``python tools/course_syllabus.py`` replaces the text between ``<!-- syllabus:begin -->`` and
``<!-- syllabus:end -->`` with one row per notebook: its title, the paper's sections (its
``**Paper**:`` line), its graded exercises with their points (nbgrader metadata) and its run
times (the ``**Run time**:`` line that ``tools/refresh_notebooks.py`` measured). ``--check``
exits 1 when the guide is out of date (``tests/test_course_framing.py`` does the same).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "notebooks" / "README.md"
BEGIN, END = "<!-- syllabus:begin -->", "<!-- syllabus:end -->"


def _row(path: Path) -> str:
    nb = nbformat.read(path, as_version=4)
    first = nb.cells[0].source
    title = first.splitlines()[0].lstrip("# ").split("·", 1)[1].strip()
    paper = re.search(r"\*\*Paper\*\*:\s*(.*?)(?:\n\n|\Z)", first, re.S).group(1).replace("\n", " ").rstrip(".")
    full, fast = re.search(r"\*\*Run time\*\*: about (\d+) s in full, (\d+) s with", first).groups()
    graded = [c.metadata["nbgrader"] for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")]
    ex = ", ".join(f"`{g['grade_id']}` ({g['points']:g})" for g in graded)
    total = sum(g["points"] for g in graded)
    return f"| `{path.name}` | {title} | {paper} | {ex} | {total:g} | {full} s | {fast} s |"


def syllabus(folder: Path = ROOT / "notebooks") -> str:
    """The syllabus table (markdown) of the notebooks ``0*.ipynb`` in ``folder``."""
    head = (
        "| notebook | topic | paper | graded exercises (points) | points | run time, full | run time, FAST |\n"
        "|---|---|---|---|---|---|---|"
    )
    return "\n".join([head] + [_row(p) for p in sorted(folder.glob("0*.ipynb"))])


def updated(text: str) -> str:
    """``text`` with the block between the syllabus markers replaced by the current table."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"{GUIDE} lacks the markers {BEGIN} ... {END}")
    before, rest = text.split(BEGIN, 1)
    _, after = rest.split(END, 1)
    return f"{before}{BEGIN}\n{syllabus()}\n{END}{after}"


if __name__ == "__main__":
    text = GUIDE.read_text()
    new = updated(text)
    if "--check" in sys.argv[1:]:
        sys.exit(
            0 if new == text else "notebooks/README.md's syllabus is out of date: run python tools/course_syllabus.py"
        )
    GUIDE.write_text(new)
    print(f"wrote the syllabus of {GUIDE}")
