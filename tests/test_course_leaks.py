"""No checked answer of any course exercise is printed where a student reads: the student
notebooks, every one of them (the nine are handed out at once, so a later notebook must not
print an earlier one's answer either): their code and text, and what their non-exercise cells
print in the committed run; the README, the instructors' guide (notebooks/README.md) and any
docs; the installed package's own source (the checks' messages included); and what each check
says while its exercise is not done. The answers are kept with the tests (``course_answers``),
never in the package."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import nbformat
import pytest
from course_answers import ANSWERS, CODE, answer_strings

import lettersim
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
    package = Path(lettersim.__file__).parent
    for path in sorted(package.rglob("*.py")):
        texts[str(path.relative_to(ROOT))] = path.read_text()
    return texts


@pytest.fixture(scope="module")
def texts() -> dict[str, str]:
    return _student_texts()


def test_no_check_module_ships_its_answers():
    for name in CHECK_MODULES:
        assert not hasattr(importlib.import_module(f"lettersim.course.{name}"), "answer_strings"), name
    assert sorted(ANSWERS) == CHECK_MODULES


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


def _not_done_messages(module) -> list[str]:
    """What each of ``module``'s checks says with every answer missing (None)."""
    out = []
    for name, fn in inspect.getmembers(module, inspect.isfunction):
        if name.startswith("check_") and fn.__module__ == module.__name__:
            params = inspect.signature(fn).parameters.values()
            args = [None for p in params if p.default is inspect.Parameter.empty]
            out.append(fn(*args).message)
    return out


def _package(where: str) -> bool:
    """The installed package: its library holds the reference a build-it-yourself answer is checked
    against, and the checks rebuild it to name a mistake (the code answers ship by design)."""
    return where.startswith("lettersim/")


@pytest.mark.parametrize("name", CHECK_MODULES)
def test_no_checked_answer_is_printed_where_a_student_reads(name, texts):
    module = importlib.import_module(f"lettersim.course.{name}")
    answers = answer_strings(name)
    assert answers and all(isinstance(a, str) and len(a) >= 4 for a in answers), answers
    _own_notebook(module)
    read = dict(texts) | {f"{name}: not done": "\n".join(_not_done_messages(module))}
    leaks = [
        (a, where) for a in answers for where, text in read.items() if a in text and not (a in CODE and _package(where))
    ]
    assert not leaks, leaks
