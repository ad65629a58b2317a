"""The first prediction of an exercise is recorded: running the check again with a new prediction
does not earn the prediction's points, in the student's kernel or at grading."""

from __future__ import annotations

import ast
import importlib
import inspect

import nbformat
import pytest
from nbclient import NotebookClient

from lettersim.course import course_notebooks, exercises
from lettersim.course import nb00_touch_pair as checks00
from lettersim.course.notebooks import _checks_module
from lettersim.course.predictions import (
    CHANGED,
    FIRST,
    NO_RECORD,
    RECORD_FILE,
    first_prediction,
    graded,
    prediction_hash,
)
from lettersim.course.verdict import Verdict, predicted_and_measured, prediction_changed

RIGHT = Verdict(True, "your run", 2.0)


def test_a_changed_prediction_earns_nothing_and_hears_nothing_of_the_outcome():
    with prediction_changed("ab" * 32):
        v = predicted_and_measured(RIGHT, True, "it grows", "think again", "figures")
    assert v.points == 1.0 and not v.passed and v.prediction_points == 1.0
    assert "changed after its first check (recorded as abababababab)" in v.message
    assert "it grows" not in v.message and "think again" not in v.message and "figures" not in v.message
    assert predicted_and_measured(RIGHT, True, "it grows", "think again").points == 2.0  # outside the block


def test_the_hash_is_the_answer_not_its_spelling():
    key = "nb00_touch_pair/velocity_noise"
    assert prediction_hash(key, 3) == prediction_hash(key, 3.0) != prediction_hash(key, 9)
    assert prediction_hash(key, {"D": "same", "J": "larger"}) == prediction_hash(key, {"J": "larger", "D": "same"})
    assert prediction_hash(key, "same") != prediction_hash("nb00_touch_pair/sheet_reach", "same")


def test_the_grader_compares_the_graded_prediction_with_the_first():
    check = checks00.check_sheet_reach
    first = prediction_hash("nb00_touch_pair/sheet_reach", "theta1")
    right = ["theta2", 150.0]  # the prediction right, the height not: one point of two either way
    v, said = graded(check, right, {}, prediction_hash("nb00_touch_pair/sheet_reach", "theta2"))
    assert (v.points, said) == (1.0, FIRST)
    v, said = graded(check, right, {}, first)
    assert (v.points, said) == (0.0, CHANGED) and "changed after its first check" in v.message
    v, said = graded(check, right, {}, None)
    assert (v.points, said) == (1.0, NO_RECORD)
    v, said = graded(check, [None, 150.0], {}, first)  # no prediction judged: nothing to compare
    assert said is None and v.points == 0.0


def _prediction_checks(module) -> set[str]:
    """The module's checks that reach ``predicted_and_measured``, directly or through its own functions."""
    tree = ast.parse(inspect.getsource(module))
    defs = {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef)}
    calls = {n: {c.func.id for c in ast.walk(f) if isinstance(c, ast.Call) and isinstance(c.func, ast.Name)}
             for n, f in defs.items()}  # fmt: skip
    reach = {n for n, c in calls.items() if "predicted_and_measured" in c}
    while grown := {n for n, c in calls.items() if c & reach} - reach:
        reach |= grown
    return {n for n in reach if n.startswith("check_")}


@pytest.mark.parametrize("path", course_notebooks(), ids=lambda p: p.name[:2])
def test_every_check_that_scores_a_prediction_apart_records_it(path):
    module = importlib.import_module(_checks_module(nbformat.read(path, as_version=4)))
    found = _prediction_checks(module)
    recorded = {n for n in dir(module) if n.startswith("check_") and hasattr(getattr(module, n), "prediction_arg")}
    assert found == recorded


def _run(folder, cells: list[str]):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(folder)}}).execute()
    return nb


CHECK = "v = checks.check_sheet_reach(binds_first, highest_mm)\nprint(v)\nv.points"


def test_the_students_kernel_records_the_first_judged_prediction_across_a_restart(tmp_path):
    head = "from lettersim.course import nb00_touch_pair as checks\nbinds_first, highest_mm = None, 150.0"
    nb = _run(tmp_path, [head, CHECK, "binds_first = 'theta1'", CHECK, "binds_first = 'theta2'", CHECK])
    first = prediction_hash("nb00_touch_pair/sheet_reach", "theta1")
    assert first_prediction(nb.cells[1]) is None  # "not done yet" judged nothing
    assert [first_prediction(nb.cells[i]) for i in (3, 5)] == [("sheet_reach", first)] * 2
    said = "".join(o.get("text", "") for o in nb.cells[5].outputs)
    assert "your prediction changed after its first check" in said and "runs out first" not in said
    assert (tmp_path / RECORD_FILE).exists()
    again = _run(tmp_path, [head.replace("None", "'theta2'"), CHECK])  # a new kernel: the record stays
    assert first_prediction(again.cells[1]) == ("sheet_reach", first)
    assert "changed after its first check" in "".join(o.get("text", "") for o in again.cells[1].outputs)


def test_the_student_version_carries_no_record():
    from lettersim.course import student_version

    solution = nbformat.read(course_notebooks()[0], as_version=4)
    assert [first_prediction(solution.cells[e["cell"]]) is not None for e in exercises(solution)] == [False, True, True]
    student = student_version(solution)
    assert all(first_prediction(c) is None for c in student.cells)


@pytest.mark.parametrize("path", course_notebooks(), ids=lambda p: p.name[:2])
def test_every_committed_solution_carries_the_record_of_each_prediction(path):
    """The solution notebooks are graded on their records: ``tools/refresh_notebooks.py`` keeps them."""
    nb = nbformat.read(path, as_version=4)
    module = importlib.import_module(_checks_module(nb))
    for e in exercises(nb):
        recorded = hasattr(getattr(module, f"check_{e['id']}"), "prediction_arg")
        found = first_prediction(nb.cells[e["cell"]])
        assert (found is not None and found[0] == e["id"]) == recorded, (path.name, e["id"], found)
