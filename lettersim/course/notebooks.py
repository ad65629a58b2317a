"""Student versions and grading of the course notebooks, with nbgrader's preprocessors.

A course notebook is a solution notebook with nbgrader's cell metadata (``nbgrader`` key):

- *solution cells* (``solution: true``) hold the student's part between ``### BEGIN SOLUTION``
  and ``### END SOLUTION``; the student version replaces that region by ``STUB`` (a no-op, so
  the notebook still runs to the end and every check says "not done yet");
- *grade cells* (``grade: true``, ``locked: true``, ``points``) call a check, print its verdict
  and end with ``verdict.points``, which nbgrader's ``determine_grade`` reads as the grade
  (an error in the cell: 0 points).

No gradebook database is needed: ``student_version`` runs nbgrader's ``ClearSolutions``,
``ClearOutput`` and ``LockCells``; ``grade_notebook`` restores the grade cells from the
solution notebook (a student cannot edit a check away), executes the notebook with nbgrader's
``Execute`` and scores every grade cell with ``nbgrader.utils.determine_grade``.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import nbformat

from lettersim._io import atomic_write, refuse_shipped

__all__ = [
    "STUB",
    "course_notebooks",
    "exercises",
    "grade_notebook",
    "score",
    "student_version",
    "write_student_versions",
]

STUB = "pass  # YOUR CODE HERE"  # what a solution region becomes in the student version
# Interactive widgets are not graded, and executing them headless now and then never returns
# (the kernel idle, the client waiting for its reply: jupyter/nbclient#312, seen here on 04 and 07)
WIDGET_CALL = re.compile(r"\b(widgets\.\w+|band_split_explorer)\(")
SKIPPED_WIDGET = "pass  # an interactive widget: the grader does not run it"
NOTEBOOKS_DIR = Path(__file__).resolve().parents[2] / "notebooks"  # the checkout's solution notebooks


def _nbgrader(cell) -> dict:
    return cell.get("metadata", {}).get("nbgrader", {})


def exercises(nb) -> list[dict]:
    """The grade cells of a notebook, in order: [{"id", "max_points", "cell"}]."""
    return [
        {"id": _nbgrader(c)["grade_id"], "max_points": float(_nbgrader(c)["points"]), "cell": i}
        for i, c in enumerate(nb.cells)
        if _nbgrader(c).get("grade")
    ]


def course_notebooks(folder: str | Path = NOTEBOOKS_DIR) -> list[Path]:
    """The notebooks ``0*.ipynb`` of ``folder`` that have graded exercises (nbgrader grade cells)."""
    return [p for p in sorted(Path(folder).glob("0*.ipynb")) if exercises(nbformat.read(p, as_version=4))]


def student_version(nb):
    """A copy of solution notebook ``nb`` with its solutions stubbed, outputs and widget state
    cleared, grade cells locked."""
    from nbgrader.preprocessors import ClearOutput, ClearSolutions, LockCells

    nb = nbformat.from_dict(nb)  # a deep copy
    resources: dict = {}
    nb, resources = ClearSolutions(code_stub={"python": STUB}).preprocess(nb, resources)
    nb, resources = ClearOutput().preprocess(nb, resources)
    nb, resources = LockCells().preprocess(nb, resources)
    nb.metadata.pop("widgets", None)
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
    return nb


def _write_notebook(nb, path: str | Path) -> Path:
    """Write ``nb`` to ``path`` atomically: a reader (Jupyter, the grader) never sees half a notebook."""
    return atomic_write(path, lambda tmp: nbformat.write(nb, tmp), suffix=".ipynb")


def write_student_versions(out: str | Path, notebooks=None, overwrite: bool | None = None) -> list[Path]:
    """Write the student version of each solution notebook (default: ``course_notebooks()``) into ``out``.

    Every notebook is read and checked before any is written; a shipped notebook there (a solution
    tracked by git) is replaced only with ``overwrite`` (None: as ``lettersim._io.keep_shipped`` says).
    """
    out = Path(out)
    sources = [Path(p) for p in notebooks] if notebooks else course_notebooks()
    books = []
    for path in sources:
        nb = nbformat.read(path, as_version=4)
        if not exercises(nb):
            raise ValueError(f"{path} has no graded exercises (nbgrader grade cells)")
        books.append((student_version(nb), out / path.name))
    refuse_shipped([target for _, target in books], overwrite)
    return [_write_notebook(nb, target) for nb, target in books]


def _restore_grade_cells(nb, source) -> int:
    """Put the solution notebook's grade cells back into ``nb`` (matched by grade_id); return how many."""
    checks = {_nbgrader(c)["grade_id"]: c for c in source.cells if _nbgrader(c).get("grade")}
    restored = 0
    for i, cell in enumerate(nb.cells):
        gid = _nbgrader(cell).get("grade_id")
        if gid in checks and _nbgrader(cell).get("grade"):
            nb.cells[i] = nbformat.from_dict(checks[gid])
            restored += 1
    missing = set(checks) - {_nbgrader(c).get("grade_id") for c in nb.cells}
    if missing:
        raise ValueError(f"the notebook lacks the check cells {sorted(missing)}: start again from the student version")
    return restored


def _stdout(cell) -> str:
    text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream" and o.name == "stdout")
    errors = [f"{o.ename}: {o.evalue}" for o in cell.outputs if o.output_type == "error"]
    return (text.strip() + (" " if text.strip() and errors else "") + "; ".join(errors)).strip()


def grade_notebook(
    path: str | Path, source: str | Path | None = None, timeout_s: int = 600, save_executed: str | Path | None = None
) -> dict:
    """Execute a student's notebook and score each exercise.

    ``source``: the solution notebook whose check cells are restored first (default: the
    checkout's ``notebooks/`` file of the same name, if there is one). Returns
    {"notebook", "exercises", "passed", "points", "max_points", "seconds", "error", "records": [...]},
    a record per exercise: id, points, max_points, passed, verdict (the check's message).
    ``save_executed``: also write the executed notebook there (the verdicts in its outputs).
    """
    from nbgrader.preprocessors import Execute

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    source = Path(source) if source is not None else NOTEBOOKS_DIR / path.name
    if source.exists() and source.resolve() != path.resolve():
        _restore_grade_cells(nb, nbformat.read(source, as_version=4))
    widgets = {i: c.source for i, c in enumerate(nb.cells) if _is_widget_cell(c)}
    for i in widgets:
        nb.cells[i].source = SKIPPED_WIDGET
    t0 = time.perf_counter()
    error = None
    try:
        Execute(timeout=timeout_s).preprocess(nb, {"metadata": {"path": str(path.parent.resolve())}})
    except Exception as err:  # a dead kernel: grade what ran, every check after it gets 0
        error = f"{type(err).__name__}: {err}"
    for i, source in widgets.items():
        nb.cells[i].source = source
    seconds = time.perf_counter() - t0
    if save_executed is not None:
        _write_notebook(nb, save_executed)
    records = score(nb)
    return {
        "notebook": str(path),
        "exercises": len(records),
        "passed": sum(r["passed"] for r in records),
        "points": sum(r["points"] for r in records),
        "max_points": sum(r["max_points"] for r in records),
        "seconds": round(seconds, 1),
        "error": error,
        "records": records,
    }


def _is_widget_cell(cell) -> bool:
    """A code cell outside the exercises that shows an interactive widget (``lettersim.widgets``)."""
    return cell.cell_type == "code" and not _nbgrader(cell) and bool(WIDGET_CALL.search(cell.source))


def score(nb) -> list[dict]:
    """One record per check cell of an executed notebook: id, points, max_points, passed, verdict.

    nbgrader's ``determine_grade`` reads the number the cell ends with (0 if the cell raised);
    a check cell that did not run, or printed no number, gets 0 (nbgrader would give it full
    points, as it does to an assert-style test that stays silent).
    """
    from nbgrader.utils import determine_grade

    records = []
    for ex in exercises(nb):
        cell = nb.cells[ex["cell"]]
        ran = any(o.output_type == "execute_result" for o in cell.get("outputs", []))
        points, max_points = determine_grade(cell) if ran else (0.0, ex["max_points"])
        verdict = _stdout(cell) if ran else (_stdout(cell) or "the check cell did not run")
        records.append(
            {
                "id": ex["id"],
                "points": float(points),
                "max_points": max_points,
                "passed": points == max_points,
                "verdict": verdict,
            }
        )
    return records
