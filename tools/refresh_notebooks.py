"""Execute notebooks: keep their figures from a full run and the text that nbval checks from a FAST one.

``python tools/refresh_notebooks.py notebooks/*.ipynb`` runs each notebook twice: in full
(LETTERSIM_FAST=0), keeping every cell's figures (PNG only, and embedded MP4 videos, so a reader opening it cold or on a
repository page sees them), and as CI does (LETTERSIM_FAST=1), keeping the printed text of cells
marked ``# NBVAL_CHECK_OUTPUT``, which becomes the reference that CI compares against. Progress
bars, widget views and other text are dropped, and so is the widget state. ``--no-figures``
skips the full run (and stores no figures). ``--text-only`` runs FAST only and replaces just the
checked cells' text, keeping every other cell's stored figures and the run-time line (for a change
to what a checked cell prints, not to a figure; the cells must be the same ones as before).
``--cells=ID,ID`` runs only the imports and those cells (new cells that read results files).

A check cell keeps the output that records the first prediction it judged
(``lettersim.course.predictions``): the committed solution is graded on it. The record file
beside the notebook is removed before the runs, so the record is this run's, not an older one's.

Each notebook's first cell states its run time on a line starting ``**Run time**:``; the refresh
rewrites that line with the two runs it just timed (kernel start included), so the figure a
reader sees is the last one measured. ``--no-figures`` leaves the line as it is.
"""

from __future__ import annotations

import datetime
import os
import re
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from lettersim.course.predictions import RECORD_FILE


def _execute(path: str, fast: bool):
    nb = nbformat.read(path, as_version=4)
    os.environ["LETTERSIM_FAST"] = "1" if fast else "0"  # the kernel inherits this process's environment
    NotebookClient(
        nb, timeout=1800, kernel_name="python3", resources={"metadata": {"path": os.path.dirname(path)}}
    ).execute()
    return nb


def _figures(outputs) -> list:
    """The PNG figures of a cell's outputs, its embedded videos (``lettersim.animation``) and the
    record of a check's first prediction."""
    kept = []
    for o in outputs:
        if o.get("output_type") not in ("display_data", "execute_result"):
            continue
        data = o.get("data", {})
        if "lettersim" in o.get("metadata", {}):
            kept.append(nbformat.v4.new_output("display_data", data=dict(data), metadata=dict(o["metadata"])))
        elif "image/png" in data:
            kept.append(nbformat.v4.new_output("display_data", data={"image/png": data["image/png"]}, metadata={}))
        elif "<video" in data.get("text/html", "") and "data:video/mp4;base64," in data.get("text/html", ""):
            video = {k: data[k] for k in ("text/html", "text/plain") if k in data}
            kept.append(nbformat.v4.new_output("display_data", data=video, metadata={}))
    return kept


def _checked_text(outputs) -> list:
    """The printed text of a checked cell (what nbval compares), without execution counts."""
    kept = [o for o in outputs if o.get("output_type") == "stream"]
    for o in kept:
        o.pop("execution_count", None)
    return kept


RUN_TIME = re.compile(r"^\*\*Run time\*\*:.*?(?=\n\n|\n\*\*|\Z)", re.S | re.M)


def _about(seconds: float) -> str:
    """A wall time rounded as a reader needs it: 5 s steps below a minute, 10 s steps above."""
    step = 5 if seconds < 60 else 10
    return f"{max(step, int(round(seconds / step)) * step)} s"


def run_time_line(full_s: float, fast_s: float, cores: int | None = None, day: str | None = None) -> str:
    """The first cell's run-time line for a full and a FAST run of ``full_s`` and ``fast_s`` seconds."""
    cores = cores or os.cpu_count()
    day = day or datetime.date.today().isoformat()
    return (
        f"**Run time**: about {_about(full_s)} in full, {_about(fast_s)} with `LETTERSIM_FAST=1` "
        f"({cores} CPU cores, measured {day} by `tools/refresh_notebooks.py`)."
    )


def set_run_time(nb, full_s: float, fast_s: float) -> None:
    """Rewrite the ``**Run time**:`` line of ``nb``'s first cell; a notebook without one is an error."""
    first = nb.cells[0]
    if first.cell_type != "markdown" or not RUN_TIME.search(first.source):
        raise ValueError("the notebook's first cell has no '**Run time**:' line to update")
    first.source = RUN_TIME.sub(run_time_line(full_s, fast_s), first.source, count=1)


def refresh_text(path: str) -> None:
    """Only the checked cells' text, from a FAST run; every other stored output stays."""
    stored = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    nb = _execute(path, fast=True)
    if len(nb.cells) != len(stored.cells):
        raise ValueError(f"{path}: the cells changed since the run; refresh it whole")
    for cell, run in zip(stored.cells, nb.cells, strict=True):
        if cell.cell_type == "code" and "NBVAL_CHECK_OUTPUT" in cell.source:
            cell.outputs = _checked_text(run.outputs)
    nbformat.write(stored, path)
    print(f"refreshed the checked text of {path}: FAST run {time.perf_counter() - t0:.0f} s")


def refresh_cells(path: str, ids: list[str]) -> None:
    """Run only the first code cell (the imports) and the cells ``ids``, and store their outputs.

    For new cells that read shipped results files (notebook 06's conditions): their output is the
    same in a FAST and a full run, so one run gives both the checked text and the figures; every
    other cell keeps what it has. Execution counts are renumbered in order.
    """
    stored = nbformat.read(path, as_version=4)
    code = [c for c in stored.cells if c.cell_type == "code"]
    missing = [i for i in ids if i not in {c.get("id") for c in code}]
    if missing:
        raise ValueError(f"{path}: no code cell with id {', '.join(missing)}")
    sub = nbformat.v4.new_notebook(metadata=stored.metadata)
    sub.cells = [code[0]] + [c for c in code if c.get("id") in ids and c is not code[0]]
    tmp = path + ".cells.ipynb"
    nbformat.write(sub, tmp)
    try:
        t0 = time.perf_counter()
        run = _execute(tmp, fast=True)
    finally:
        os.remove(tmp)
    outputs = {c.get("id"): c.outputs for c in run.cells}
    for count, cell in enumerate(code, start=1):
        cell.execution_count = count
        if cell.get("id") in ids:
            if "NBVAL_CHECK_OUTPUT" in cell.source:
                cell.outputs = _checked_text(outputs[cell.get("id")])
            else:
                cell.outputs = _figures(outputs[cell.get("id")])
    nbformat.write(stored, path)
    print(f"refreshed cells {', '.join(ids)} of {path}: {time.perf_counter() - t0:.0f} s")


def _records(outputs) -> list:
    """The record of a check's first prediction among a cell's outputs (kept without figures too)."""
    return [o for o in _figures(outputs) if "lettersim" in o.get("metadata", {})]


def refresh(path: str, figures: bool = True) -> None:
    (Path(path).parent / RECORD_FILE).unlink(missing_ok=True)
    t0 = time.perf_counter()
    nb = _execute(path, fast=True)
    t_fast = time.perf_counter() - t0
    full = _execute(path, fast=False) if figures else None
    t_full = time.perf_counter() - t0 - t_fast
    count = 0
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        count += 1
        # nbval skips a reference output whose cell has no execution count, and refuses stored
        # outputs (the figures) of a cell without one: every code cell gets its count
        cell.execution_count = count
        if "NBVAL_CHECK_OUTPUT" in cell.source:
            cell.outputs = _checked_text(cell.outputs)
        else:
            cell.outputs = _figures(full.cells[i].outputs) if full is not None else _records(cell.outputs)
    nb.metadata.pop("widgets", None)  # no stored widget state: it goes stale and bloats the file
    if full is not None:
        set_run_time(nb, t_full, t_fast)
    nbformat.write(nb, path)
    size_mb = os.path.getsize(path) / 1e6
    print(f"refreshed {path}: FAST run {t_fast:.0f} s, full run {t_full:.0f} s, {size_mb:.2f} MB")


if __name__ == "__main__":
    args = sys.argv[1:]
    with_figures = "--no-figures" not in args
    cells = [a.split("=", 1)[1].split(",") for a in args if a.startswith("--cells=")]
    for p in (a for a in args if not a.startswith("--")):
        if cells:
            refresh_cells(p, cells[0])
        elif "--text-only" in args:
            refresh_text(p)
        else:
            refresh(p, figures=with_figures)
