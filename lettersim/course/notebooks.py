"""Student versions and grading of the course notebooks, with nbgrader's preprocessors.

A course notebook is a solution notebook with nbgrader's cell metadata (``nbgrader`` key):

- *solution cells* (``solution: true``) hold the student's part between ``### BEGIN SOLUTION``
  and ``### END SOLUTION``; the student version replaces that region by ``STUB`` (a no-op, so
  the notebook still runs to the end and every check says "not done yet");
- *grade cells* (``grade: true``, ``locked: true``, ``points``) call a check, print its verdict
  and end with ``verdict.points``, which nbgrader's ``determine_grade`` reads as the grade
  (an error in the cell: 0 points).

Each course notebook carries an id in its metadata (``metadata.lettersim.id``), which the
student version keeps. No gradebook database is needed: ``student_version`` runs nbgrader's
``ClearSolutions``, ``ClearOutput`` and ``LockCells``; ``grade_notebook`` finds the solution
notebook by that id (never by file name), puts its check cells in place of the student's and
grades no other cell (a student cannot edit a check away, nor add one), executes the notebook
with nbgrader's ``Execute`` and scores every check cell with ``nbgrader.utils.determine_grade``.

The student's kernel never computes a verdict: while grading, each check cell
(``v = checks.check_NAME(...)``) only writes its arguments as data (``lettersim.course.answers``),
and ``lettersim.course.recheck`` computes the verdicts in a fresh process, with the checks as
installed and the build-it-yourself functions rebuilt from the submission's source. What the
student's code patched in its kernel (a check, the library) is not there.
"""

from __future__ import annotations

import functools
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat

from lettersim._io import atomic_write, atomic_write_text, refuse_shipped
from lettersim.course.predictions import first_prediction
from lettersim.course.recheck import check_call, student_functions

__all__ = [
    "STUB",
    "NotGradable",
    "course_notebooks",
    "exercises",
    "grade_notebook",
    "notebook_id",
    "read_notebook",
    "score",
    "solution_notebooks",
    "student_version",
    "write_student_versions",
]

STUB = "pass  # YOUR CODE HERE"  # what a solution region becomes in the student version
# Interactive widgets are not graded, and executing them headless now and then never returns
# (the kernel idle, the client waiting for its reply: jupyter/nbclient#312, seen here on 04 and 07)
WIDGET_CALL = re.compile(r"\b(widgets\.\w+|band_split_explorer)\(")
SKIPPED_WIDGET = "pass  # an interactive widget: the grader does not run it"
TIMEOUT = "CellTimeoutError"  # the error nbgrader's Execute records for a cell that ran out of time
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
        if notebook_id(nb) is None:
            raise ValueError(f"{path} has no notebook id (metadata.lettersim.id): its submissions could not be graded")
        books.append((student_version(nb), out / path.name))
    refuse_shipped([target for _, target in books], overwrite)
    return [_write_notebook(nb, target) for nb, target in books]


def notebook_id(nb) -> str | None:
    """The course notebook's id (``metadata.lettersim.id``, e.g. "02_bilateral_control"), or None."""
    meta = nb.get("metadata", {}).get("lettersim", {})
    nid = meta.get("id") if isinstance(meta, dict) else None
    return nid if isinstance(nid, str) and nid else None


def solution_notebooks(source: str | Path | None = None) -> dict[str, Path]:
    """{notebook id: solution notebook}: the course's (``notebooks/``), or ``source``'s (a solution
    notebook, or a folder of them). A solution notebook without an id is an error."""
    if source is None:
        paths = course_notebooks()
    else:
        source = Path(source)
        if not source.exists():
            raise ValueError(f"--source {source}: no such file or folder")
        paths = course_notebooks(source) if source.is_dir() else [source]
    found: dict[str, Path] = {}
    for path in paths:
        nid = notebook_id(read_notebook(path))
        if nid is None:
            raise ValueError(f"{path}: no notebook id (metadata.lettersim.id): the grader cannot match submissions")
        if nid in found:
            raise ValueError(f"{path} and {found[nid]} share the notebook id {nid!r}")
        found[nid] = path
    return found


class NotGradable(ValueError):
    """A file the grader refuses; ``reason`` says why in one line (the message adds the path)."""

    def __init__(self, path: str | Path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.reason = reason


def read_notebook(path: str | Path):
    """Read a notebook (version 4), or raise ``NotGradable`` saying in one line why it is not one."""
    path = Path(path)
    text = path.read_text(errors="replace")
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as err:
        raise NotGradable(path, f"not a notebook: broken JSON ({err})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("cells"), list) or "nbformat" not in raw:
        raise NotGradable(path, "not a notebook: JSON without nbformat and a list of cells")
    try:
        return nbformat.reads(text, as_version=4)
    except Exception as err:  # nbformat's own refusal (a version it cannot convert, a bad cell)
        why = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise NotGradable(path, f"not a notebook ({why})") from None


CHECK_LIKE = re.compile(r"checks\.check_\w+\s*\(|\bVerdict\s*\(|\.points\b|print\(\s*f?[\"']correct\b")


def _is_check_like(cell) -> bool:
    """A cell that would pass for a check: grade metadata, or code that calls a check or prints a verdict."""
    return bool(_nbgrader(cell).get("grade")) or (cell.cell_type == "code" and bool(CHECK_LIKE.search(cell.source)))


def _graded_copy(nb, source) -> tuple[object, list[dict], list[int | None]]:
    """The notebook to execute: ``nb`` (a submission) with the check cells of ``source`` (its
    solution notebook) in place of the student's, and no other cell graded.

    Each of the solution's check cells takes the place of the submission's cell with its grade_id
    (the one with its cell id first), or, when the student deleted it, goes in after the cell that
    precedes it in the solution (at the end if that cell is gone too). Every other cell that has
    grade metadata or looks like a check (calls ``checks.check_...``, makes a ``Verdict``, reads
    ``.points``, prints "correct") and is not one of the solution's own cells is kept but never
    graded. Returns (the copy, the flagged cells: [{"cell": index in the submission or None, "why"}],
    each cell's index in the submission or None for a check put back).
    """
    nb = nbformat.from_dict(nb)  # a deep copy
    checks = {_nbgrader(c)["grade_id"]: (k, c) for k, c in enumerate(source.cells) if _nbgrader(c).get("grade")}
    given = {c.source for c in source.cells} | {c.source for c in student_version(source).cells}
    origin: list[int | None] = list(range(len(nb.cells)))  # each cell's index in the submission
    flagged: list[dict] = []
    placed: dict[str, int] = {}  # grade_id -> the submission's cell that the solution's check replaces
    for gid, (_, check) in checks.items():
        same = [i for i, c in enumerate(nb.cells) if _nbgrader(c).get("grade") and _nbgrader(c).get("grade_id") == gid]
        if same:
            placed[gid] = next((i for i in same if nb.cells[i].get("id") == check.get("id")), same[0])
    for i, cell in enumerate(nb.cells):
        gid = _nbgrader(cell).get("grade_id")
        if placed.get(gid) == i:
            check = checks[gid][1]
            if cell.source != check.source:
                flagged.append({"cell": i, "why": f"check {gid!r} edited: graded with the instructor's check"})
            nb.cells[i] = nbformat.from_dict(check)
        elif _nbgrader(cell).get("grade"):
            flagged.append({"cell": i, "why": f"a cell with grade metadata (grade_id {gid!r}) added: not graded"})
            cell.metadata.nbgrader["grade"] = False
            cell.metadata.nbgrader.pop("points", None)
        elif _is_check_like(cell) and cell.source not in given:
            flagged.append({"cell": i, "why": "a cell that looks like a check added or edited: not graded"})
    for gid, (k, check) in checks.items():
        if gid in placed:
            continue
        before = source.cells[k - 1].get("id") if k else None
        after = [j + 1 for j, c in enumerate(nb.cells) if before is not None and c.get("id") == before]
        at = after[0] if after else len(nb.cells)
        nb.cells.insert(at, nbformat.from_dict(check))
        origin.insert(at, None)
        flagged.append({"cell": None, "why": f"check {gid!r} missing: the instructor's put back"})
    return nb, flagged, origin


def _errors(nb, origin: list[int | None]) -> list[dict]:
    """The exception each cell raised while grading, one per cell (a timeout over the interrupt it
    caused): [{"cell" (index in the submission), "type", "message", "check", "at" (index here)}]."""
    out = []
    for i, cell in enumerate(nb.cells):
        raised = [o for o in cell.get("outputs", []) if o.output_type == "error"]
        if raised:
            o = next((o for o in raised if o.ename == TIMEOUT), raised[0])
            check = bool(_nbgrader(cell).get("grade"))
            out.append({"cell": origin[i], "type": o.ename, "message": str(o.evalue), "check": check, "at": i})
    return out


def _describe(error: dict) -> str:
    where = "a restored check cell" if error["cell"] is None else f"cell {error['cell']}"
    return f"{error['type']}: {error['message']} (in {where})"


@functools.cache
def _timed_execute_class():
    """nbgrader's ``Execute`` with a deadline for the whole notebook: each cell may run for what
    is left of it, and the cells after it stay unexecuted (listed in ``skipped``)."""
    from nbgrader.preprocessors import Execute

    class TimedExecute(Execute):
        def preprocess(self, nb, resources=None, km=None):
            self.deadline = time.monotonic() + self.timeout
            self.skipped = []
            self.timeout_func = lambda cell: max(1, math.ceil(self.deadline - time.monotonic()))
            return super().preprocess(nb, resources, km)

        def preprocess_cell(self, cell, resources, index):
            if time.monotonic() >= self.deadline:
                if cell.cell_type == "code" and cell.source.strip():
                    cell.outputs = []
                    self.skipped.append(index)
                return cell, resources
            return super().preprocess_cell(cell, resources, index)

    return TimedExecute


def grade_notebook(
    path: str | Path, source: str | Path | None = None, timeout_s: int = 600, save_executed: str | Path | None = None
) -> dict:
    """Execute a student's notebook and score each exercise.

    The checks and their points come from the solution notebook with the submission's notebook
    id (``metadata.lettersim.id``) among ``source`` (a solution notebook or a folder of them;
    default: the checkout's ``notebooks/``); a submission whose id is not among them is refused
    (ValueError), whatever its file name. ``timeout_s``: for the whole notebook (the cells left
    when it runs out are not run; their checks get 0). ``save_executed``: also write the
    executed notebook there (the verdicts in its outputs).

    Returns {"notebook", "notebook_id", "exercises", "passed", "points", "max_points",
    "seconds", "error", "records", "flagged", "cell_errors"}: a record per exercise (id, points,
    max_points, passed, verdict: the check's message, error: the student's exception that
    stopped the check, or None, prediction: what the record of the student's first prediction
    says, ``predictions.FIRST``, ``CHANGED`` or ``NO_RECORD``, None where the check judged no
    prediction apart), the cells ``_graded_copy`` flagged, and every exception the
    submission's own cells (not the checks) raised: {"cell" (its index), "type", "message"}.
    """
    if not timeout_s > 0:
        raise ValueError(f"--timeout {timeout_s:g}: give the seconds the notebook may run, more than 0")
    path = Path(path)
    nb = read_notebook(path)
    sources = solution_notebooks(source)
    nid = notebook_id(nb)
    if nid is None and source is not None and Path(source).is_file():
        nid = next(iter(sources))  # an instructor's --source names the notebook it grades against
    if nid not in sources:
        known = ", ".join(sorted(sources))
        what = "no notebook id (metadata.lettersim.id)" if nid is None else f"the notebook id {nid!r}"
        raise NotGradable(path, f"{what}, not one of the course's ({known}): start again from the student version")
    solution = read_notebook(sources[nid])
    firsts = _first_predictions(nb)
    nb, flagged, origin = _graded_copy(nb, solution)
    widgets = {i: c.source for i, c in enumerate(nb.cells) if _is_widget_cell(c)}
    for i in widgets:
        nb.cells[i].source = SKIPPED_WIDGET
    t0 = time.perf_counter()
    error = None
    with tempfile.TemporaryDirectory(prefix="lettersim-grade-") as tmp:
        calls = _capture_answers(nb, Path(tmp), firsts)
        executor = _timed_execute_class()(timeout=int(timeout_s))
        try:
            executor.preprocess(nb, {"metadata": {"path": str(path.parent.resolve())}})
        except Exception as err:  # a dead kernel: grade what ran, every check after it gets 0
            error = f"{type(err).__name__}: {err}"
        timed_out = any(o.get("ename") == TIMEOUT for c in nb.cells for o in c.get("outputs", []))
        if (executor.skipped or timed_out) and error is None:
            error = f"the notebook ran out of its {timeout_s:g} s: {len(executor.skipped)} code cells after it not run"
        for i, text in widgets.items():
            nb.cells[i].source = text
        cwd = path.parent.resolve()
        failed, predictions = _verdicts_outside(nb, calls, origin, solution, cwd, Path(tmp), timeout_s)
        error = error or failed
    seconds = time.perf_counter() - t0
    if save_executed is not None:
        _write_notebook(nb, save_executed)
    cell_errors = _errors(nb, origin)
    records = score(nb)
    for record, ex in zip(records, exercises(nb), strict=True):
        record["error"] = _cause(cell_errors, ex["cell"], exercises(nb))
        record["prediction"] = predictions.get(ex["id"])
        if record["error"] is not None and not record["passed"]:
            record["verdict"] = f"the check could not run: {record['error']}" + (
                f" [{record['verdict']}]" if record["verdict"] else ""
            )
    return {
        "notebook": str(path),
        "notebook_id": nid,
        "exercises": len(records),
        "passed": sum(r["passed"] for r in records),
        "points": sum(r["points"] for r in records),
        "max_points": sum(r["max_points"] for r in records),
        "seconds": round(seconds, 1),
        "error": error,
        "records": records,
        "flagged": flagged,
        "cell_errors": [{k: e[k] for k in ("cell", "type", "message")} for e in cell_errors if not e["check"]],
    }


def _checks_module(solution) -> str:
    """The course module the solution notebook imports as ``checks``."""
    for cell in solution.cells:
        found = re.search(r"from lettersim\.course import (nb\d\d_\w+) as checks\b", cell.source)
        if cell.cell_type == "code" and found:
            return f"lettersim.course.{found.group(1)}"
    raise ValueError("the solution notebook imports no lettersim.course module as checks")


def _first_predictions(nb) -> dict[str, str]:
    """{grade_id: the hash of the first prediction} that the submission's check cells show
    (``lettersim.course.predictions``), read before its check cells are replaced."""
    out: dict[str, str] = {}
    for cell in nb.cells:
        gid = _nbgrader(cell).get("grade_id")
        found = first_prediction(cell) if _nbgrader(cell).get("grade") else None
        if found is not None and found[0] == gid:
            out.setdefault(gid, found[1])
    return out


def _capture_answers(nb, tmp: Path, firsts: dict[str, str]) -> dict[int, dict]:
    """Replace each check cell of ``nb`` by one that writes the check's arguments to a file in
    ``tmp`` (in the student's kernel) and computes nothing: {cell index: the call, its file, its
    source, the first prediction's hash from ``firsts`` or None}."""
    calls = {}
    for ex in exercises(nb):
        cell = nb.cells[ex["cell"]]
        call = check_call(cell.source)
        if call is None:  # an instructor's own cell (not a course check): it runs in the kernel as written
            continue
        name, args, kwargs = call
        answers = tmp / f"answers_{ex['cell']}.json"
        keywords = ", ".join(f"{k!r}: {v}" for k, v in kwargs.items())
        cell.source = (
            "import lettersim.course.answers as _lettersim_answers\n"
            f"_lettersim_answers.write_answers({str(answers)!r}, [{', '.join(args)}], {{{keywords}}})"
        )
        calls[ex["cell"]] = {"grade_id": ex["id"], "check": name, "names": args, "answers": answers}
        calls[ex["cell"]] |= {"max_points": ex["max_points"], "first_prediction": firsts.get(ex["id"])}
    return calls


def _verdicts_outside(nb, calls, origin, solution, cwd: Path, tmp: Path, timeout_s: float):
    """Put back each check cell's source and, for each whose answers the kernel wrote, the verdict
    computed by ``lettersim.course.recheck`` in a fresh process as the cell's output (the message
    printed, the points as its result). Returns (the error that stopped the checks or None,
    {grade_id: what the first prediction's record says} for the checks that judged one)."""
    if not calls:
        return None, {}
    checks_module = _checks_module(solution)
    checks = {e["id"]: solution.cells[e["cell"]].source for e in exercises(solution)}
    todo = []
    for i, call in calls.items():
        nb.cells[i].source = checks[call["grade_id"]]
        raised = any(o.output_type == "error" for o in nb.cells[i].get("outputs", []))
        if call["answers"].exists() and not raised:
            above = [
                c.source
                for c, o in zip(nb.cells[:i], origin[:i], strict=True)
                if c.cell_type == "code" and o is not None and not _nbgrader(c).get("grade")
            ]
            source, refused = student_functions(above)
            todo.append({**call, "answers": str(call["answers"]), "source": source, "refused": refused, "cell": i})
    if not todo:
        return None, {}
    request = tmp / "request.json"
    items = [{k: v for k, v in t.items() if k != "cell"} for t in todo]
    atomic_write_text(request, json.dumps({"module": checks_module, "checks": items}))
    try:
        done = subprocess.run(
            [sys.executable, "-I", "-m", "lettersim.course.recheck", str(request)],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
        )
        verdicts = json.loads(done.stdout.strip().splitlines()[-1]) if done.returncode == 0 else None
        why = None if verdicts is not None else (done.stderr.strip().splitlines() or ["no output"])[-1]
    except subprocess.TimeoutExpired:
        verdicts, why = None, f"the checks ran out of their {timeout_s:g} s"
    predictions = {v["grade_id"]: v["prediction"] for v in verdicts or [] if v.get("prediction") is not None}
    for t, v in zip(todo, verdicts or [None] * len(todo), strict=True):
        if v is None:
            v = {"message": f"the check could not run: {why}", "points": 0.0}
        nb.cells[t["cell"]].outputs = [
            nbformat.v4.new_output("stream", name="stdout", text=v["message"] + "\n"),
            nbformat.v4.new_output(
                "execute_result", data={"text/plain": repr(float(v["points"]))}, execution_count=None
            ),
        ]
    return (None if verdicts is not None else f"the checks could not run: {why}"), predictions


def _cause(cell_errors: list[dict], at: int, checks: list[dict]) -> str | None:
    """The student's exception behind the check cell ``at`` failing: the first error raised by a
    cell since the previous check, else the check cell's own; None when the check cell did not raise."""
    own = [e for e in cell_errors if e["at"] == at]
    if not own:
        return None
    previous = max((c["cell"] for c in checks if c["cell"] < at), default=-1)
    earlier = [e for e in cell_errors if previous < e["at"] < at and not e["check"]]
    return _describe((earlier or own)[0])


def _stdout(cell) -> str:
    text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream" and o.name == "stdout")
    errors = [f"{o.ename}: {o.evalue}" for o in cell.outputs if o.output_type == "error"]
    return (text.strip() + (" " if text.strip() and errors else "") + "; ".join(errors)).strip()


def _is_widget_cell(cell) -> bool:
    """A code cell outside the exercises that shows an interactive widget (``lettersim.widgets``)."""
    return cell.cell_type == "code" and not _nbgrader(cell) and bool(WIDGET_CALL.search(cell.source))


def score(nb) -> list[dict]:
    """One record per check cell of an executed notebook: id, points, max_points, passed, verdict.

    nbgrader's ``determine_grade`` reads the number the cell ends with (0 if the cell raised);
    a check cell that did not run, or ends with something other than a number from 0 to its
    points, gets 0 (nbgrader would give full points to a silent cell or to text).
    """
    from nbgrader.utils import determine_grade

    records = []
    for ex in exercises(nb):
        cell = nb.cells[ex["cell"]]
        results = [o for o in cell.get("outputs", []) if o.output_type == "execute_result"]
        ran = bool(results) and _number(results[0]) is not None
        points, max_points = (0.0, ex["max_points"])
        if ran and 0 <= _number(results[0]) <= max_points:
            points, max_points = determine_grade(cell)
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


def _number(result) -> float | None:
    """The number an ``execute_result`` shows, or None when it shows something else."""
    text = result.get("data", {}).get("text/plain", "")
    try:
        return float("".join(text) if isinstance(text, list) else text)
    except ValueError:
        return None
