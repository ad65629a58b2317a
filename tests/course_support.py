"""What every course notebook's tests share: its solution regions and its student version checked,
the grading of both versions, and the text a student reads before an exercise."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import ModuleType

import nbformat
import pytest

from lettersim.__main__ import main
from lettersim.course import NOT_DONE, STUB, course_notebooks, exercises, grade_notebook, student_version
from lettersim.course.predictions import FIRST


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


def check_no_points(result: dict, executed: Path, ids: list[str], max_points: float) -> None:
    """An untouched student version: graded 0 of ``max_points``, every check "not done yet", in
    the order ``ids``, and its executed copy has no error output (it ran to the end)."""
    assert (result["exercises"], result["passed"], result["points"], result["max_points"]) == (
        len(ids), 0, 0.0, max_points
    )  # fmt: skip
    assert [r["id"] for r in result["records"]] == ids
    assert all(r["verdict"].startswith(NOT_DONE) for r in result["records"]), result["records"]
    nb = nbformat.read(executed, as_version=4)
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors, errors


def check_full_points(result: dict, n_exercises: int, max_points: float) -> None:
    """A solution notebook: every exercise passed, every verdict "correct", every prediction the
    first one its check judged (the committed notebook carries the record)."""
    assert (result["passed"], result["points"]) == (n_exercises, max_points), result["records"]
    assert all(r["verdict"].startswith("correct") for r in result["records"])
    assert all(r["prediction"] in (None, FIRST) for r in result["records"]), result["records"]


def grade_student_version(path: Path, out: Path) -> tuple[Path, Path, dict]:
    """Write the student version of ``path`` into ``out`` with the CLI and grade it untouched:
    (student notebook, its executed copy, the grader's result)."""
    assert main(["course", "student", str(path), "--out", str(out)]) == 0
    student, executed = out / path.name, out / "executed.ipynb"
    return student, executed, grade_notebook(student, save_executed=executed)


def grade_by_cli(path: Path, capsys) -> dict:
    """``python -m lettersim course grade PATH --json``: its one JSON line, parsed."""
    capsys.readouterr()
    assert main(["course", "grade", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def text_before(nb, cell_index: int) -> str:
    """What a student reads above cell ``cell_index``: the cells' text and what they print (figures'
    and videos' base64 left out: it is not text, and would match short strings by chance)."""
    parts = []
    for c in nb.cells[:cell_index]:
        parts.append(c.source)
        for o in c.get("outputs", []):
            data = {
                k: v
                for k, v in o.get("data", {}).items()
                if not k.startswith("image/") and not (k == "text/html" and "base64," in v)
            }
            parts.append(o.get("text", "") + json.dumps(data))
    return "\n".join(parts)


def leaked(strings, text: str) -> list[str]:
    """The ``strings`` found in ``text`` (a list, not ``assert s not in text``: pytest would diff it all)."""
    return [s for s in strings if s in text]


def graded_student_fixture(path: Path):
    """A module-scoped fixture ``graded_student``: ``path``'s student version graded untouched, once
    per test module (``grade_student_version``'s triple). Assign it to ``graded_student`` there."""

    @pytest.fixture(scope="module")
    def graded_student(tmp_path_factory):
        return grade_student_version(path, tmp_path_factory.mktemp(f"student{path.name[:2]}"))

    return graded_student


class CourseNotebookBasics:
    """The four tests every course notebook passes. A test module subclasses it as ``TestBasics``,
    naming its notebook, its checks module and the counts it expects (typed there, so that a lost
    region or exercise fails), beside ``graded_student = graded_student_fixture(notebook)``."""

    notebook: Path
    checks: ModuleType
    n_regions: int  # solution regions the student version stubs
    n_exercises: int
    max_points: float

    def test_student_version_stubs_every_solution(self):
        check_student_version(self.notebook, n_regions=self.n_regions, n_exercises=self.n_exercises)

    def test_notebook_points_are_the_checks_points(self):
        nb = nbformat.read(self.notebook, as_version=4)
        assert {e["id"]: e["max_points"] for e in exercises(nb)} == self.checks.POINTS
        assert self.notebook in course_notebooks()

    def test_untouched_student_notebook_runs_to_the_end_for_no_points(self, graded_student):
        _, executed, result = graded_student
        assert result["error"] is None
        check_no_points(result, executed, list(self.checks.POINTS), self.max_points)

    def test_solution_notebook_gets_full_points(self, capsys):
        check_full_points(grade_by_cli(self.notebook, capsys), self.n_exercises, self.max_points)


def course_tests(name: str, checks: ModuleType, n_regions: int, n_exercises: int, max_points: float):
    """What a course notebook's test module starts with: (its path under ``notebooks/``, its
    ``graded_student`` fixture, its ``TestBasics`` class with the counts it expects)."""
    from lettersim.course.notebooks import NOTEBOOKS_DIR

    path = NOTEBOOKS_DIR / name
    counts = {"notebook": path, "checks": checks, "n_regions": n_regions, "n_exercises": n_exercises}
    basics = type("TestBasics", (CourseNotebookBasics,), {**counts, "max_points": max_points})
    return path, graded_student_fixture(path), basics
