"""What every course notebook's tests share: its solution regions and its student version checked."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat

from lettersim.course import STUB, exercises, student_version


def solution_regions(source: str) -> list[str]:
    """The text inside each ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region of a cell."""
    return re.findall(r"### BEGIN SOLUTION\n(.*?)\n\s*### END SOLUTION", source, flags=re.S)


def check_student_version(path: Path, n_regions: int, n_exercises: int):
    """The student version of ``path`` stubs every solution region (no solution line left), clears
    every output and locks the check cells. Returns (solution, student) notebooks."""
    solution = nbformat.read(path, as_version=4)
    student = student_version(solution)
    regions = [r for c in solution.cells for r in solution_regions(c.source)]
    assert len(regions) == n_regions
    text = "\n".join(c.source for c in student.cells)
    assert "BEGIN SOLUTION" not in text and text.count(STUB) == len(regions)
    for region in regions:
        for line in region.splitlines():
            assert line.strip() not in text, f"solution line left in the student version: {line.strip()!r}"
    assert all(not c.get("outputs") for c in student.cells if c.cell_type == "code")
    assert [student.cells[e["cell"]].metadata["editable"] for e in exercises(student)] == [False] * n_exercises
    return solution, student
