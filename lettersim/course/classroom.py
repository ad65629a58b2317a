"""Grading a class: every submission in a folder, one CSV row each, a summary table.

A submission that cannot be graded (not a notebook, broken JSON, an unknown notebook id) is one
row with its reason in ``error``, never a crash of the batch; a notebook that runs past its time
is graded for what ran.
"""

from __future__ import annotations

import csv
import io
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from lettersim._io import atomic_write_text
from lettersim.course.notebooks import NotGradable, exercises, grade_notebook, read_notebook, solution_notebooks
from lettersim.course.predictions import FIRST

__all__ = ["FIXED_COLUMNS", "grade_class", "submissions", "summary_table", "write_csv"]

FIXED_COLUMNS = ("student_file", "notebook_id")  # then one column per exercise, then the totals
TAIL_COLUMNS = ("total", "max_points", "seconds", "flagged", "predictions", "exceptions", "error")


def submissions(paths) -> list[Path]:
    """The files to grade: each path, and every file of each folder (sorted; hidden files and
    folders, e.g. ``.ipynb_checkpoints``, left out)."""
    out = []
    for p in (Path(p) for p in paths):
        if p.is_dir():
            out += sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith("."))
        elif p.exists():
            out.append(p)
        else:
            raise ValueError(f"{p}: no such file or folder")
    return out


def _row(path: Path, result: dict | None, error: str | None, seconds: float) -> dict:
    row = {"student_file": str(path), "notebook_id": "", "points": {}, "total": "", "max_points": ""}
    row |= {"seconds": round(seconds, 1), "flagged": "", "predictions": "", "exceptions": "", "error": error or ""}
    row["records"] = []
    if result is None:
        return row
    row["notebook_id"] = result["notebook_id"]
    row["points"] = {r["id"]: r["points"] for r in result["records"]}
    row["total"], row["max_points"] = result["points"], result["max_points"]
    row["flagged"] = "; ".join(
        f"cell {f['cell']}: {f['why']}" if f["cell"] is not None else f["why"] for f in result["flagged"]
    )
    row["predictions"] = "; ".join(
        f"{r['id']}: {r['prediction']}" for r in result["records"] if r.get("prediction") not in (None, FIRST)
    )
    row["exceptions"] = "; ".join(f"cell {e['cell']}: {e['type']}: {e['message']}" for e in result["cell_errors"])
    row["error"] = result["error"] or ""
    row["records"] = result["records"]
    return row


def _grade_one(path: Path, source, timeout_s: float, save_dir: Path | None) -> dict:
    t0 = time.perf_counter()
    if path.suffix != ".ipynb":
        return _row(
            path,
            None,
            f"not a notebook: a {path.suffix or 'file without extension'}{' file' if path.suffix else ''}",
            0.0,
        )
    try:
        save = None if save_dir is None else save_dir / f"{path.stem}.graded.ipynb"
        result = grade_notebook(path, source=source, timeout_s=timeout_s, save_executed=save)
    except NotGradable as err:  # not a notebook, broken JSON, an unknown id: one line
        return _row(path, None, err.reason, time.perf_counter() - t0)
    except (ValueError, OSError) as err:  # unreadable, or a check cell the solution lacks
        return _row(path, None, str(err), time.perf_counter() - t0)
    except Exception as err:  # the grader itself failed on this file: say so, go on with the others
        return _row(path, None, f"{type(err).__name__}: {err}", time.perf_counter() - t0)
    return _row(path, result, None, time.perf_counter() - t0)


def grade_class(
    paths, source=None, timeout_s: float = 600, jobs: int = 1, save_dir: str | Path | None = None, progress=None
) -> tuple[list[dict], list[str]]:
    """Grade every submission among ``paths`` (notebooks and folders of them), ``jobs`` at a time,
    each within ``timeout_s`` seconds. Returns (one row per file in order, the exercise ids in
    the course's order). ``progress``: called with each row as it is done."""
    if jobs < 1:
        raise ValueError(f"--jobs {jobs}: give 1 or more notebooks graded at a time")
    if not timeout_s > 0:
        raise ValueError(f"--timeout {timeout_s:g}: give the seconds each notebook may run, more than 0")
    files = submissions(paths)
    sources = solution_notebooks(source)  # checked once, before any kernel starts
    save_dir = None if save_dir is None else Path(save_dir)
    if save_dir is not None:
        save_dir.mkdir(parents=True, exist_ok=True)

    def one(path: Path) -> dict:
        row = _grade_one(path, source, timeout_s, save_dir)
        if progress is not None:
            progress(row)
        return row

    with ThreadPoolExecutor(max_workers=jobs) as pool:  # each notebook runs in its own kernel process
        rows = list(pool.map(one, files))
    ids = [e["id"] for nid in sorted(sources) for e in exercises(read_notebook(sources[nid]))]
    return rows, ids


def write_csv(rows: list[dict], ids: list[str], path: str | Path | None = None) -> str:
    """The CSV of ``rows`` (one column per exercise id that any row has), written to ``path`` if given."""
    used = [i for i in ids if any(i in r["points"] for r in rows)]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*FIXED_COLUMNS, *used, *TAIL_COLUMNS])
    for r in rows:
        points = [_fmt(r["points"].get(i, "")) for i in used]
        w.writerow([r[c] for c in FIXED_COLUMNS] + points + [_fmt(r[c]) for c in TAIL_COLUMNS])
    text = buf.getvalue()
    if path is not None:
        atomic_write_text(path, text)
    return text


def _fmt(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def summary_table(rows: list[dict]) -> str:
    """One line per submission (points, time, what went wrong), and the class's total."""
    width = max([len(Path(r["student_file"]).name) for r in rows] + [10])
    lines = []
    for r in rows:
        name = Path(r["student_file"]).name
        score = f"{_fmt(r['total'])}/{_fmt(r['max_points'])}" if r["notebook_id"] else "-"
        notes = [r["error"]] if r["error"] else []
        notes += [f"flagged: {r['flagged']}"] if r["flagged"] else []
        notes += [f"predictions: {r['predictions']}"] if r["predictions"] else []
        notes += [f"raised: {r['exceptions']}"] if r["exceptions"] else []
        head = f"{name:<{width}}  {r['notebook_id'] or '-':<30} {score:>7} {r['seconds']:>6.1f} s"
        lines.append(f"{head}  {' | '.join(notes)}".rstrip())
    graded = sum(1 for r in rows if r["notebook_id"])
    lines.append(f"{graded} of {len(rows)} files graded, {sum(1 for r in rows if r['flagged'])} flagged")
    return "\n".join(lines)
