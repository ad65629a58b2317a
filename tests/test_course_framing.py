"""Every notebook of the course is framed: what it teaches, what it assumes, the paper's section,
its run time as the refresh tool measured it, and a summary at the end."""

import importlib.util
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("0*.ipynb"))
_spec = importlib.util.spec_from_file_location("refresh_notebooks", ROOT / "tools" / "refresh_notebooks.py")
refresh_tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(refresh_tool)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_each_notebook_opens_with_its_objectives_needs_section_and_run_time(path):
    first = nbformat.read(path, as_version=4).cells[0]
    assert first.cell_type == "markdown" and first.source.startswith(f"# {path.name[:2]} ·")
    for head in ("**You will**", "**You need**", "**Paper**:"):
        assert head in first.source, head
    objectives = re.search(r"\*\*You will\*\*(.*?)\n\n", first.source, re.S).group(1)
    assert objectives.count("\n- ") >= 2, objectives  # three or so objectives, as bullets
    line = refresh_tool.RUN_TIME.search(first.source).group(0)
    assert re.fullmatch(
        r"\*\*Run time\*\*: about \d+ s in full, \d+ s with `LETTERSIM_FAST=1` \(\d+ CPU cores, measured "
        r"\d{4}-\d\d-\d\d by `tools/refresh_notebooks.py`\)\.",
        line,
    ), line  # written by the refresh tool, not typed


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_each_notebook_closes_with_a_summary(path):
    last = nbformat.read(path, as_version=4).cells[-1]
    assert last.cell_type == "markdown" and last.source.startswith("## Summary")
    assert last.source.count("\n- ") >= 2


def test_the_refresh_tool_rewrites_the_run_time_line():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("# 09 · x\n\n**Paper**: Sec. I.\n\n**Run time**: about 3 s,\nold.\n\nmore")
    ]
    refresh_tool.set_run_time(nb, 184.0, 47.0)
    assert "about 180 s in full, 45 s with `LETTERSIM_FAST=1`" in nb.cells[0].source
    assert "old." not in nb.cells[0].source and nb.cells[0].source.endswith("\n\nmore")
    assert refresh_tool._about(2.0) == "5 s" and refresh_tool._about(61.0) == "60 s"
    nb.cells[0].source = "# 09 · x"
    with pytest.raises(ValueError, match="no '\\*\\*Run time\\*\\*:' line"):
        refresh_tool.set_run_time(nb, 1.0, 1.0)


_spec2 = importlib.util.spec_from_file_location("course_syllabus", ROOT / "tools" / "course_syllabus.py")
syllabus_tool = importlib.util.module_from_spec(_spec2)
_spec2.loader.exec_module(syllabus_tool)
GUIDE = ROOT / "notebooks" / "README.md"


def _graded(path) -> dict[str, float]:
    cells = nbformat.read(path, as_version=4).cells
    return {
        c.metadata["nbgrader"]["grade_id"]: c.metadata["nbgrader"]["points"]
        for c in cells
        if c.metadata.get("nbgrader", {}).get("grade")
    }


def _guide_rows() -> list[list[str]]:
    """The instructors' exercise table: [notebook, id, points, knob, ...] per row."""
    rows = [line.split("|")[1:-1] for line in GUIDE.read_text().splitlines() if re.match(r"\| 0\d \| `", line)]
    return [[cell.strip() for cell in r] for r in rows]


def test_the_guides_syllabus_is_what_the_notebooks_say():
    text = GUIDE.read_text()
    assert syllabus_tool.updated(text) == text, "run python tools/course_syllabus.py"
    assert all(f"`{p.name}`" in text for p in NOTEBOOKS)


def test_every_notebook_has_three_graded_exercises_and_the_guide_lists_each_with_its_points():
    from lettersim.course import course_notebooks

    assert course_notebooks() == NOTEBOOKS  # all eight are course notebooks
    listed = {(r[0], r[1].strip("`")): float(r[2]) for r in _guide_rows()}
    graded = {(p.name[:2], gid): float(pts) for p in NOTEBOOKS for gid, pts in _graded(p).items()}
    assert listed == graded
    assert all(sum(1 for nb, _ in graded if nb == p.name[:2]) >= 3 for p in NOTEBOOKS)


def test_at_least_half_the_exercises_change_a_cutoff_or_a_period():
    knobs = [r[3] for r in _guide_rows()]
    changing = [k for k in knobs if "cut-off" in k or "period" in k]
    assert len(changing) * 2 >= len(knobs), knobs


def test_a_student_notebook_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """The writer stops half-way (a full disk, Ctrl-C): the notebook there before is left as it was."""
    from lettersim.course import notebooks

    source = NOTEBOOKS[0]
    (tmp_path / source.name).write_text("the student's own work")

    def half_way(nb, fp):
        Path(fp).write_text('{"cells": [')
        raise KeyboardInterrupt

    monkeypatch.setattr(notebooks.nbformat, "write", half_way)
    with pytest.raises(KeyboardInterrupt):
        notebooks.write_student_versions(tmp_path, [source])
    assert [p.name for p in tmp_path.iterdir()] == [source.name]  # no temporary left beside it
    assert (tmp_path / source.name).read_text() == "the student's own work"


def test_course_student_writes_the_eight_student_notebooks(tmp_path, capsys):
    from lettersim.__main__ import main

    assert main(["course", "student", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.ipynb")) == [p.name for p in NOTEBOOKS]
