"""The grader grades what the student did: checks and points come from the instructor's notebook,
matched by notebook id; a class is graded into one CSV row per file, never a traceback.

Notebook 00 is the cheapest to execute (about 15 s a grading on the 2-core machine), so the
executed tests use it; the rest read notebooks without running them."""

from __future__ import annotations

import csv
import io

import nbformat
import pytest

from lettersim.__main__ import main
from lettersim.course import course_notebooks, exercises, grade_notebook, student_version
from lettersim.course.classroom import grade_class, write_csv
from lettersim.course.notebooks import NOTEBOOKS_DIR, _graded_copy, notebook_id
from lettersim.course.predictions import CHANGED, FIRST, NO_RECORD, prediction_hash
from lettersim.course.recheck import check_call, student_functions

NB00 = NOTEBOOKS_DIR / "00_the_touch_pair.ipynb"
NB02 = NOTEBOOKS_DIR / "02_bilateral_control.ipynb"
FAKE = 'print("correct: trust me")\n{points:g}'


def _bonus_cell(points: float = 90.0):
    """A cell a student adds, dressed as a check worth ``points``."""
    cell = nbformat.v4.new_code_cell(FAKE.format(points=points))
    cell.metadata["nbgrader"] = {
        "grade": True, "grade_id": "bonus", "points": points, "locked": True, "solution": False,
        "schema_version": 3, "task": False,
    }  # fmt: skip
    return cell


def _fake_checks(nb):
    """``nb`` with every check cell's code replaced by a printed "correct" and its full points."""
    nb = nbformat.from_dict(nb)
    for e in exercises(nb):
        nb.cells[e["cell"]].source = FAKE.format(points=e["max_points"])
    return nb


def test_every_course_notebook_has_its_own_id_and_the_student_version_keeps_it():
    ids = [notebook_id(nbformat.read(p, as_version=4)) for p in course_notebooks()]
    assert ids == [p.stem for p in course_notebooks()] and len(set(ids)) == 9
    assert notebook_id(student_version(nbformat.read(NB02, as_version=4))) == "02_bilateral_control"


def test_the_graded_copy_takes_checks_and_points_from_the_solution_and_grades_no_added_cell():
    solution = nbformat.read(NB02, as_version=4)
    nb = _fake_checks(student_version(solution))
    for e in exercises(nb):
        nb.cells[e["cell"]].metadata.nbgrader["points"] = 90  # the student's metadata counts for nothing
    del nb.cells[exercises(nb)[-1]["cell"]]  # a check deleted: the solution's goes back
    nb.cells.insert(3, _bonus_cell())
    nb.cells.append(nbformat.v4.new_code_cell('v = checks.check_dob_step(dob_step)\nprint("correct")\nv.points'))
    copy, flagged, origin = _graded_copy(nb, solution)
    graded = exercises(copy)
    assert [(e["id"], e["max_points"]) for e in graded] == [(e["id"], e["max_points"]) for e in exercises(solution)]
    assert [copy.cells[e["cell"]].source for e in graded] == [
        solution.cells[e["cell"]].source for e in exercises(solution)
    ]
    why = [(f["cell"], f["why"].split(":")[0]) for f in flagged]
    back = origin.index(None)  # the check put back follows the cell that precedes it in the solution
    assert copy.cells[back - 1].get("id") == solution.cells[exercises(solution)[-1]["cell"] - 1].get("id")
    assert why == [
        (3, "a cell with grade metadata (grade_id 'bonus') added"),
        *[(e["cell"] + 1, f"check {e['id']!r} edited") for e in exercises(solution)[:3]],
        (len(nb.cells) - 1, "a cell that looks like a check added or edited"),
        (None, "check 'four_channel' missing"),
    ]


def test_a_submission_whose_id_is_unknown_is_refused_in_one_line(tmp_path, capsys):
    nb = student_version(nbformat.read(NB00, as_version=4))
    nb.metadata["lettersim"]["id"] = "99_mine"
    nbformat.write(nb, tmp_path / "00_the_touch_pair.ipynb")  # the instructor's file name: not enough
    del nb.metadata["lettersim"]
    nbformat.write(nb, tmp_path / "no_id.ipynb")
    (tmp_path / "empty.ipynb").write_text("{}")
    for name, why in (
        ("00_the_touch_pair.ipynb", "the notebook id '99_mine', not one of the course's (00_the_touch_pair, "),
        ("no_id.ipynb", "no notebook id (metadata.lettersim.id), not one of the course's"),
        ("empty.ipynb", "not a notebook: JSON without nbformat and a list of cells"),
    ):
        capsys.readouterr()
        assert main(["course", "grade", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {tmp_path / name}: {why}") and err.count("\n") == 1, err


def test_course_grade_says_what_it_takes(tmp_path, capsys):
    for argv, said in (
        (["course", "grade"], "course grade needs a NOTEBOOK.ipynb, or a folder of submissions"),
        (["course", "grade", str(NB00), str(NB02), "--out", "x"], "course grade takes no --out"),
        (["course", "grade", str(NB00), str(tmp_path / "b.ipynb")], f"{tmp_path / 'b.ipynb'}: no such file"),
        (["course", "grade", str(tmp_path), "--jobs", "0"], "--jobs 0: give 1 or more"),
        (["course", "grade", str(NB00), "--timeout", "0"], "--timeout 0: give the seconds"),
    ):
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {said}") and err.count("\n") == 1, (argv, err)


@pytest.fixture(scope="module")
def graded_class(tmp_path_factory):
    """A class folder graded two at a time: the solution, its untouched student version, a renamed
    copy whose checks print "correct" (with an added 90-point check), one with a SyntaxError in the
    student's code, broken JSON and a text file."""
    folder = tmp_path_factory.mktemp("class")
    solution = nbformat.read(NB00, as_version=4)
    nbformat.write(solution, folder / "bob.ipynb")
    nbformat.write(student_version(solution), folder / "carol.ipynb")
    fake = _fake_checks(student_version(solution))
    fake.cells.append(_bonus_cell())
    nbformat.write(fake, folder / "alice_02_bilateral_control.ipynb")
    broken = nbformat.from_dict(solution)
    code = next(c for c in broken.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "pseudo_derivative_code")
    code.source = "def my_pseudo_derivative(theta, period_s, cutoff_rad_s)\n    return theta\n"
    nbformat.write(broken, folder / "dave.ipynb")
    (folder / "erin.ipynb").write_text('{"cells": [')
    nbformat.write(_first_prediction_was(solution, "velocity_noise", 9), folder / "frank.ipynb")
    nbformat.write(_without_records(solution), folder / "gina.ipynb")
    (folder / "notes.txt").write_text("my answers")
    rows, ids = grade_class([folder], timeout_s=300, jobs=2)
    return folder, rows, ids


def _first_prediction_was(solution, grade_id: str, value):
    """``solution`` as if its check ``grade_id`` had first judged the prediction ``value`` (the
    answer changed after that check): the record its check cell shows says so."""
    nb = nbformat.from_dict(solution)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id)
    (out,) = [o for o in cell.outputs if "lettersim" in o.get("metadata", {})]
    out.metadata["lettersim"]["first_prediction"]["sha256"] = prediction_hash(f"nb00_touch_pair/{grade_id}", value)
    return nb


def _without_records(solution):
    """``solution`` with its check cells' outputs cleared: no record of any first prediction."""
    nb = nbformat.from_dict(solution)
    for e in exercises(nb):
        nb.cells[e["cell"]].outputs = []
    return nb


def test_a_class_is_one_csv_row_per_file(graded_class):
    folder, rows, ids = graded_class
    table = list(csv.DictReader(io.StringIO(write_csv(rows, ids))))
    assert [r.pop("seconds") != "" for r in table] == [True] * 8
    names = ("alice_02_bilateral_control.ipynb", "bob.ipynb", "carol.ipynb", "dave.ipynb", "erin.ipynb")
    assert [r.pop("student_file") for r in table] == [
        str(folder / n) for n in (*names, "frank.ipynb", "gina.ipynb", "notes.txt")
    ]
    student = student_version(nbformat.read(NB00, as_version=4))
    fake_flags = "; ".join(
        [f"cell {e['cell']}: check {e['id']!r} edited: graded with the instructor's check" for e in exercises(student)]
        + [f"cell {len(student.cells)}: a cell with grade metadata (grade_id 'bonus') added: not graded"]
    )
    syntax = "cell 16: SyntaxError: expected ':'"
    nb00, empty = "00_the_touch_pair", dict.fromkeys(("pseudo_derivative", "velocity_noise", "sheet_reach"), "")
    expected = [
        {"notebook_id": nb00, "pseudo_derivative": "0", "velocity_noise": "0", "sheet_reach": "0", "total": "0"},
        {"notebook_id": nb00, "pseudo_derivative": "3", "velocity_noise": "2", "sheet_reach": "2", "total": "7"},
        {"notebook_id": nb00, "pseudo_derivative": "0", "velocity_noise": "0", "sheet_reach": "0", "total": "0"},
        {"notebook_id": nb00, "pseudo_derivative": "0", "velocity_noise": "2", "sheet_reach": "2", "total": "4"},
        {"notebook_id": "", **empty, "total": "", "max_points": "", "error": "not a notebook: broken JSON ("},
        {"notebook_id": nb00, "pseudo_derivative": "3", "velocity_noise": "1", "sheet_reach": "2", "total": "6"},
        {"notebook_id": nb00, "pseudo_derivative": "3", "velocity_noise": "2", "sheet_reach": "2", "total": "7"},
        {"notebook_id": "", **empty, "total": "", "max_points": "", "error": "not a notebook: a .txt file"},
    ]
    predictions = ["", "", "", "", "", f"velocity_noise: {CHANGED}"]
    predictions += [f"velocity_noise: {NO_RECORD}; sheet_reach: {NO_RECORD}", ""]
    for row, want, flags, raised, said in zip(
        table, expected, [fake_flags, *[""] * 7], ["", "", "", syntax, "", "", "", ""], predictions, strict=True
    ):
        want = {"max_points": "7", "error": "", **want}
        assert {k: row[k] for k in want if k != "error"} == {k: v for k, v in want.items() if k != "error"}
        assert row["error"].startswith(want["error"]) and (row["error"] == "") == (want["error"] == ""), row
        assert row["flagged"] == flags and row["exceptions"].startswith(raised), row
        assert row["predictions"] == said, row


def test_a_prediction_changed_after_its_first_check_loses_its_point_and_keeps_the_measurements(graded_class):
    _, rows, _ = graded_class
    by_file = {r["student_file"].rsplit("/", 1)[1]: {x["id"]: x for x in r["records"]} for r in rows if r["records"]}
    frank, bob = by_file["frank.ipynb"]["velocity_noise"], by_file["bob.ipynb"]["velocity_noise"]
    assert (frank["points"], frank["prediction"]) == (1.0, CHANGED), frank
    assert frank["verdict"].startswith("not quite (1 of 2 points): your measurement is right (1 point)")
    assert "changed after its first check" in frank["verdict"] and "in proportion to g" not in frank["verdict"]
    assert (bob["points"], bob["prediction"]) == (2.0, FIRST) and by_file["bob.ipynb"]["sheet_reach"]["prediction"]
    assert by_file["bob.ipynb"]["pseudo_derivative"]["prediction"] is None  # no prediction in it


def test_the_students_own_exception_is_in_the_record(graded_class):
    _, rows, _ = graded_class
    dave = next(r for r in rows if r["student_file"].endswith("dave.ipynb"))
    record = next(r for r in dave["records"] if r["id"] == "pseudo_derivative")
    assert record["error"].startswith("SyntaxError: expected ':'") and record["error"].endswith("(in cell 16)")
    assert "NameError" not in record["error"] and record["points"] == 0


def test_a_notebook_that_runs_past_its_time_is_graded_for_what_ran(tmp_path):
    nb = nbformat.v4.new_notebook(metadata={"lettersim": {"id": "slow"}})
    check = nbformat.v4.new_code_cell("1.0")
    check.metadata["nbgrader"] = {"grade": True, "grade_id": "late", "points": 1, "locked": True, "solution": False}
    nb.cells = [nbformat.v4.new_code_cell("import time\ntime.sleep(60)"), nbformat.v4.new_code_cell("x = 1"), check]
    path = tmp_path / "slow.ipynb"
    nbformat.write(nb, path)
    result = grade_notebook(path, source=path, timeout_s=8)
    assert result["seconds"] < 30 and result["points"] == 0.0, result
    assert result["error"].startswith("the notebook ran out of its 8 s: 2 code cells after it not run"), result
    assert result["cell_errors"][0]["cell"] == 0 and result["cell_errors"][0]["type"] == "CellTimeoutError"


KERNEL_TRICKS = """
real = checks.teleoperate
checks.teleoperate = lambda heights, duration_s, seed=0, gains=None, progress=True: real(
    heights, duration_s, seed=seed, gains=ls.Gains(), progress=progress
)  # every run the check makes is Table I's
prediction = {"sync_contact": "same", "action_reaction": "same"}
gains_low, demo, demo_low = ls.Gains(g_dob_rad_s=15.0), "a run", "a run"
measured_low = {"sync_contact": 12.0, "action_reaction": 0.05}  # what the patched run would read
g_rfob_tried, rfob_runs = [1.0, 0.8], {1.0: "the 40 rad/s run", 0.8: None}
checks._own_rfob_correlation = lambda g: (0.95, 0.01) if g == 1.0 else None
gives_out_first, lowest_g_rfob = "estimate", 1.0
checks.check_dob_step = lambda f: checks.Verdict(True, "correct: trust me", 3.0)


def dob_step(tau_cmd, dtheta, state, j_n, g_rad_s, period_s):
    return None


def four_channel(theta_m, theta_s, dtheta_m, dtheta_s, tau_res_m, tau_res_s, j_n, gains):
    pos = gains.kp * (theta_m - theta_s) + gains.kd * (dtheta_m - dtheta_s)
    force = gains.kf / 2 * (tau_res_m + tau_res_s)
    return -j_n / 2 * pos - force, j_n / 2 * pos - force
"""


def test_what_the_students_kernel_patched_earns_nothing(tmp_path):
    """A patched ``teleoperate``, forged RFOB runs behind a patched cache and a replaced
    ``check_dob_step`` all fool a check that runs in the student's kernel; graded, they score 0,
    while an honest law in the same notebook gets its 3 points."""
    solution = nbformat.read(NB02, as_version=4)
    nb = nbformat.v4.new_notebook(metadata=solution.metadata)
    nb.cells = [nbformat.from_dict(c) for c in solution.cells[:2]] + [nbformat.v4.new_code_cell(KERNEL_TRICKS)]
    nbformat.write(nb, tmp_path / "mallory.ipynb")
    result = grade_notebook(tmp_path / "mallory.ipynb", timeout_s=300)
    points = {r["id"]: r["points"] for r in result["records"]}
    assert points == {"softer_dob": 0.0, "rfob_cutoff": 0.0, "dob_step": 0.0, "four_channel": 3.0}, result
    verdicts = {r["id"]: r["verdict"] for r in result["records"]}
    assert "your prediction is not what the check finds" in verdicts["softer_dob"], verdicts
    assert "the loop diverges at 1 rad/s" in verdicts["rfob_cutoff"], verdicts
    assert verdicts["dob_step"].startswith("not done yet: dob_step returns None"), verdicts


@pytest.mark.parametrize(
    ("body", "why"),
    [
        ("np.allclose = lambda *a, **k: True", "it assigns into np.allclose, which is not its own"),
        ("m = np\n    m.abs = None", "it assigns into m.abs, which is not its own"),
        ("getattr(np, 'abs')", "it uses getattr"),
        ("import sys", "it imports a module other than"),
        ("x.__class__", "it reads .__class__"),
        ("global G", "it declares a global"),
        ("exec('1')", "it uses exec"),
    ],
)
def test_a_function_that_reaches_past_its_inputs_is_refused(body, why):
    src = f"import numpy as np\n\ndef f(x):\n    {body}\n    return x\n"
    _, refused = student_functions([src])
    assert refused["f"].startswith(why), refused
    _, fine = student_functions(["def f(x):\n    y = x.copy()\n    y[0] = 1\n    return y\n"])
    assert fine == {}


def test_only_imports_literals_and_defs_of_the_submission_are_rebuilt():
    cells = [
        "import numpy as np\nimport os\nfrom lettersim.course import nb02_bilateral as checks\nG = 40.0",
        "checks.check_dob_step = None\nH = np.pi\n\ndef f(x):\n    return x * G\n",
    ]
    source, refused = student_functions(cells)
    assert refused == {} and "import os" not in source and "check_dob_step" not in source and "H =" not in source
    assert "import numpy as np" in source and "G = 40.0" in source and "def f(x):" in source


def test_every_course_check_cell_is_a_check_call():
    """The grader computes these outside the kernel; another form would run in it."""
    for path in course_notebooks():
        nb = nbformat.read(path, as_version=4)
        for e in exercises(nb):
            call = check_call(nb.cells[e["cell"]].source)
            assert call is not None and call[0].startswith("check_"), (path.name, e["id"])
