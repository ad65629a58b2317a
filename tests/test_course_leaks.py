"""No checked answer of any course exercise is printed where a student reads before answering:
the student notebooks up to the exercise's own (their text, and what their non-exercise cells
print in the committed run; the course goes in order, so a later notebook may use an earlier
answer), the README and the instructors' guide (notebooks/README.md), and any docs."""

from __future__ import annotations

import importlib
import pkgutil

import nbformat
import pytest

import lettersim.course
from lettersim.course import course_notebooks, exercises, student_version
from lettersim.course.notebooks import NOTEBOOKS_DIR

ROOT = NOTEBOOKS_DIR.parent
CHECK_MODULES = sorted(m.name for m in pkgutil.iter_modules(lettersim.course.__path__) if m.name.startswith("nb"))


def _printed(cell) -> str:
    """What a cell printed, text only (figures are base64 and would match anything)."""
    parts = []
    for o in cell.get("outputs", []):
        parts.append(o.get("text", ""))
        parts.append(o.get("data", {}).get("text/plain", ""))
    return "\n".join(parts)


def _student_texts() -> dict[str, str]:
    texts = {}
    for path in course_notebooks():
        solution = nbformat.read(path, as_version=4)
        student = student_version(solution)
        printed = [_printed(c) for c in solution.cells if not c.metadata.get("nbgrader")]
        texts[path.name] = "\n".join([c.source for c in student.cells] + printed)
    for path in [ROOT / "README.md", NOTEBOOKS_DIR / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        if path.exists():
            texts[str(path.relative_to(ROOT))] = path.read_text()
    return texts


@pytest.fixture(scope="module")
def texts() -> dict[str, str]:
    return _student_texts()


def test_every_course_notebooks_exercises_have_a_check_module():
    points = {}
    for name in CHECK_MODULES:
        points.update(importlib.import_module(f"lettersim.course.{name}").POINTS)
    for path in course_notebooks():
        for e in exercises(nbformat.read(path, as_version=4)):
            assert points.get(e["id"]) == e["max_points"], (path.name, e["id"])


def _own_notebook(module) -> str:
    """The name of the notebook that holds ``module``'s exercises."""
    ids = set(module.POINTS)
    names = [p.name for p in course_notebooks() if ids & {e["id"] for e in exercises(nbformat.read(p, as_version=4))}]
    assert len(names) == 1, (module.__name__, names)
    return names[0]


@pytest.mark.parametrize("name", CHECK_MODULES)
def test_no_checked_answer_is_printed_where_a_student_reads(name, texts):
    module = importlib.import_module(f"lettersim.course.{name}")
    answers = module.answer_strings()
    assert answers and all(isinstance(a, str) and len(a) >= 4 for a in answers), answers
    own = _own_notebook(module)
    read = {w: t for w, t in texts.items() if not w.endswith(".ipynb") or w <= own}
    leaks = [(a, where) for a in answers for where, text in read.items() if a in text]
    assert not leaks, leaks
