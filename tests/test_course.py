"""The course machinery on notebook 02: student version, grading, each check, no leaked answers."""

import json

import nbformat
import numpy as np
import pytest
from course_support import check_full_points, check_no_points, check_student_version, solution_regions, text_before

import lettersim as ls
from lettersim.__main__ import main
from lettersim.course import NOT_DONE, STUB, course_notebooks, exercises, grade_notebook, score, student_version
from lettersim.course import nb02_bilateral as checks
from lettersim.course.notebooks import NOTEBOOKS_DIR, _graded_copy
from lettersim.operator import teleoperate

NB02 = NOTEBOOKS_DIR / "02_bilateral_control.ipynb"


def test_student_version_stubs_every_solution_and_clears_outputs():
    solution, student = check_student_version(NB02, n_regions=8, n_exercises=4)
    assert "widgets" not in student.metadata
    assert solution.cells[0].source == student.cells[0].source  # the rest is untouched


def test_notebook_points_are_the_checks_points():
    nb = nbformat.read(NB02, as_version=4)
    assert {e["id"]: e["max_points"] for e in exercises(nb)} == checks.POINTS
    assert NB02 in course_notebooks()


@pytest.fixture(scope="module")
def graded_student(tmp_path_factory):
    """The student version of notebook 02, written and graded by the CLI (the notebook is executed)."""
    out = tmp_path_factory.mktemp("student")
    assert main(["course", "student", "--out", str(out)]) == 0
    path = out / NB02.name
    executed = out / "executed.ipynb"
    return path, executed


def test_untouched_student_notebook_runs_to_the_end_for_no_points(graded_student, capsys):
    path, executed = graded_student
    capsys.readouterr()
    assert main(["course", "grade", str(path), "--json", "--save-executed", str(executed)]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    check_no_points(result, executed, list(checks.POINTS), 10.0)


def test_solution_notebook_gets_full_points():
    result = grade_notebook(NB02)
    check_full_points(result, 4, 10.0)


def test_a_partly_done_notebook_gets_the_points_of_what_is_right(tmp_path):
    solution = nbformat.read(NB02, as_version=4)
    nb = student_version(solution)
    cells = {c.get("id"): c for c in nb.cells}
    answer = {c.get("id"): solution_regions(c.source) for c in solution.cells}
    cells["dob_step_code"].source = cells["dob_step_code"].source.replace(STUB, answer["dob_step_code"][0].strip())
    for cid in ("softer_dob_run", "softer_dob_read"):
        cells[cid].source = cells[cid].source.replace(STUB, answer[cid][0])
    cells["softer_dob_predict"].source += '\nprediction = {"sync_contact": "same", "action_reaction": "same"}'
    path = tmp_path / NB02.name
    nbformat.write(nb, path)
    result = grade_notebook(path)
    by_id = {r["id"]: r for r in result["records"]}
    assert (result["passed"], result["points"]) == (1, 4.0), result["records"]  # softer_dob: the measurement's point
    assert by_id["dob_step"]["passed"] and by_id["softer_dob"]["verdict"].startswith("not quite (1 of 2")
    assert "Hint:" in by_id["softer_dob"]["verdict"] and by_id["rfob_cutoff"]["verdict"].startswith(NOT_DONE)


def test_a_student_cannot_edit_a_check_away():
    solution = nbformat.read(NB02, as_version=4)
    nb = student_version(solution)
    for e in exercises(nb):
        nb.cells[e["cell"]].source = "2.0"  # would claim the points without a check
    copy, flagged, _ = _graded_copy(nb, solution)
    assert [copy.cells[e["cell"]].source for e in exercises(copy)] == [
        solution.cells[e["cell"]].source for e in exercises(solution)
    ]
    assert len(flagged) == 4
    del nb.cells[exercises(nb)[0]["cell"]]
    copy, flagged, _ = _graded_copy(nb, solution)
    assert [e["id"] for e in exercises(copy)] == list(checks.POINTS)  # the deleted check is put back
    assert flagged[-1] == {"cell": None, "why": "check 'softer_dob' missing: the instructor's put back"}


def test_score_reads_each_check_cells_number():
    nb = student_version(nbformat.read(NB02, as_version=4))
    first, second, third = (nb.cells[e["cell"]] for e in exercises(nb)[:3])
    first.outputs = [
        nbformat.v4.new_output("stream", name="stdout", text="correct: ...\n"),
        nbformat.v4.new_output("execute_result", data={"text/plain": "2.0"}, execution_count=1),
    ]
    second.outputs = [nbformat.v4.new_output("error", ename="NameError", evalue="name 'v'", traceback=[])]
    records = score(nb)  # the third and fourth did not run
    assert [(r["points"], r["passed"]) for r in records] == [(2.0, True), (0.0, False), (0.0, False), (0.0, False)]
    assert records[0]["verdict"] == "correct: ..." and "NameError" in records[1]["verdict"]
    assert records[2]["verdict"] == "the check cell did not run"


# -- the checks, each with its right answer and wrong ones ------------------------------------


@pytest.fixture(scope="module")
def softer_runs():
    gains = ls.Gains(g_dob_rad_s=15.0)
    ref = teleoperate([40.0], duration_s=15.0, seed=0, progress=False)[0]
    low = teleoperate([40.0], duration_s=15.0, seed=0, gains=gains, progress=False)[0]
    return ref, low, gains


def _measured(ref, low) -> dict:
    a, b = checks.softer_dob_figures(low), checks.softer_dob_figures(ref)
    return {k: checks.compare_within_spread(a[k], b[k]) for k in a}


def test_softer_dob_check(softer_runs):
    ref, low, gains = softer_runs
    right, read = _measured(ref, low), checks.softer_dob_read(low)
    assert right["sync_contact"] == "larger"  # the DOB no longer holds the arms together against the paper
    v = checks.check_softer_dob(right, read, gains)
    assert v.passed and v.points == 2.0 and v.message.startswith("correct")
    for key in right:
        wrong = dict(right, **{key: next(c for c in checks.CHOICES if c != right[key])})
        v = checks.check_softer_dob(wrong, read, gains)
        assert not v.passed and v.points == 1.0 and "Hint:" in v.message and "your measurement is right" in v.message
        assert " mrad" not in v.message and "%" not in v.message  # the measured figures are not said
    other = checks.check_softer_dob(right, read, ls_gains(gains, kp=200.0))  # more than g_DOB changed
    assert not other.passed and other.points == 1.0 and "change only g_dob_rad_s" in other.message
    assert "your prediction is right (1 point)" in other.message
    half = {"sync_contact": "larger", "action_reaction": None}
    assert checks.check_softer_dob(half, read, gains).message.startswith(NOT_DONE)
    assert checks.check_softer_dob(right, read, ls.Gains()).message.startswith(NOT_DONE)  # not run at 15 rad/s
    assert checks.check_softer_dob(right, None, gains).message.startswith(NOT_DONE)  # not read
    assert "must be one of" in checks.check_softer_dob(dict(right, sync_contact="more"), read, gains).message


def test_softer_dob_measurement_is_the_students_reading_of_the_run(softer_runs):
    """The right gains alone do not earn the measurement's point: the figures read must be the
    check's own run's, with a hint for Table I's run, rad and percent."""
    ref, low, gains = softer_runs
    right, read = _measured(ref, low), checks.softer_dob_read(low)
    for given, hint in (
        (checks.softer_dob_read(ref), "that is the run at Table I's 40 rad/s"),
        (dict(read, sync_contact=read["sync_contact"] * 1e-3), "give it in mrad, not rad"),
        (dict(read, action_reaction=read["action_reaction"] * 100), "a ratio, not percent"),
        (dict(read, action_reaction=0.5), "teleop_report(demo_low, ls.TRUE_SLAVE)"),
        ({"sync_contact": 1.0}, "measured_low must give a number for each of"),
    ):
        v = checks.check_softer_dob(right, given, gains)
        assert v.points == 1.0 and hint in v.message and "your prediction is right" in v.message, (hint, v.message)
    near = {k: x * 1.005 for k, x in read.items()}  # within 1 % of the check's run
    assert checks.check_softer_dob(right, near, gains).passed


@pytest.fixture(scope="module")
def rfob_runs():
    return checks.run_rfob_cutoffs([40.0, 20.0, 10.0, 8.0, 7.5], duration_s=8.0)


def test_rfob_cutoff_is_set_by_the_loop_not_the_estimate(rfob_runs):
    corr = checks.rfob_correlations(rfob_runs)
    assert rfob_runs[7.5] is None and rfob_runs[8.0] is not None  # the loop diverges between 8 and 7.5 rad/s
    assert all(c + 2 * se >= checks.RFOB_CORR_MIN for c, se in (corr[g] for g in (40.0, 20.0, 10.0, 8.0)))
    assert checks.rfob_gives_out_first() == ("loop", 7.5)


def test_rfob_cutoff_check(rfob_runs):
    tried = list(rfob_runs)
    right = checks.check_rfob_cutoff("loop", 8.0, tried)
    assert right.passed and right.points == 2.0 and "diverges at 7.5 rad/s" in right.message
    wrong_guess = checks.check_rfob_cutoff("estimate", 8.0, tried)
    assert wrong_guess.points == 1.0 and "your measurement is right" in wrong_guess.message
    assert "7.5" not in wrong_guess.message and "diverges" not in wrong_guess.message  # not answered
    too_high = checks.check_rfob_cutoff("loop", 10.0, [40.0, 10.0, 7.0])
    assert too_high.points == 1.0 and "narrow it down" in too_high.message
    assert "7.5" not in too_high.message  # a right guess with a wrong measurement is not told the edge
    lower = checks.check_rfob_cutoff("loop", 10.0, tried)
    assert lower.points == 1.0 and "8 rad/s also runs" in lower.message
    diverged = checks.check_rfob_cutoff("estimate", 7.5, tried)
    assert diverged.points == 0.0 and "the loop diverges at 7.5 rad/s" in diverged.message
    assert "not among your runs" in checks.check_rfob_cutoff("loop", 12.0, tried).message
    assert checks.check_rfob_cutoff(None, 8.0, tried).message.startswith(NOT_DONE)  # no prediction
    assert checks.check_rfob_cutoff("loop", None, tried).message.startswith(NOT_DONE)
    assert "must be one of" in checks.check_rfob_cutoff(20.0, 8.0, tried).message
    assert "g_rfob_tried must be cut-offs in (0, 3000] rad/s" in checks.check_rfob_cutoff("loop", 8.0, [-1.0]).message


def test_the_checks_grade_their_own_runs_of_the_students_setting(softer_runs):
    """A run the student's code made up is not read: the check runs the setting again."""
    ref, low, gains = softer_runs
    tied = {"sync_contact": "same", "action_reaction": "same"}  # true of the Table I run against itself
    forged = checks.softer_dob_read(ref)  # "my run at 15 rad/s" read from Table I's
    assert checks.check_softer_dob(tied, forged, gains).points == 0.0
    assert checks.check_softer_dob(_measured(ref, low), checks.softer_dob_read(low), gains).passed


def test_the_exercise_figures_draw_the_students_run_beside_the_notebooks(softer_runs, rfob_runs):
    ref, low, _ = softer_runs
    fig = checks.softer_dob_beside(low, ref)
    np.testing.assert_array_equal(fig["yours"][:, 0], (low.theta_m - low.theta_s)[:, 1] * 1e3)
    np.testing.assert_array_equal(fig["notebooks"][:, 1], (ref.tau_res_m + ref.tau_res_s)[:, 1] * 1e3)
    np.testing.assert_array_equal(fig["window"], low.f_contact_n > 1e-6)
    assert checks.softer_dob_beside(None, ref)["yours"] is None
    fig = checks.rfob_beside(rfob_runs, 8.0)
    est = ls.control.observers.tip_force_estimate(rfob_runs[8.0].theta_s, rfob_runs[8.0].tau_res_s, ls.TRUE_SLAVE)
    np.testing.assert_array_equal(fig["yours"], est[:, 2])
    np.testing.assert_array_equal(fig["truth"], rfob_runs[40.0].f_contact_n)
    assert not np.allclose(fig["yours"], fig["notebooks"])
    assert checks.rfob_beside(rfob_runs, None)["yours"] is None


def _tustin(tau_cmd, dtheta, state, j_n, g_rad_s, period_s):
    a = g_rad_s * period_s
    jgd = j_n * g_rad_s * dtheta
    u = tau_cmd + jgd
    y = a / (2 + a) * (u + state[0]) - (a - 2) / (a + 2) * state[1]
    return y - jgd, (u, y)


def _backward_euler(tau_cmd, dtheta, state, j_n, g_rad_s, period_s):
    a = g_rad_s * period_s
    jgd = j_n * g_rad_s * dtheta
    u = tau_cmd + jgd
    y = (state[1] + a * u) / (1 + a)
    return y - jgd, (u, y)


def _forgot_jgd(tau_cmd, dtheta, state, j_n, g_rad_s, period_s):
    tau_dis, new = _tustin(tau_cmd, dtheta, state, j_n, g_rad_s, period_s)
    return tau_dis + j_n * g_rad_s * dtheta, new


def _only_at_1ms(tau_cmd, dtheta, state, j_n, g_rad_s, period_s):
    return _tustin(tau_cmd, dtheta, state, j_n, g_rad_s, 1e-3)  # ignores the sampling period


def test_dob_step_check():
    v = checks.check_dob_step(_tustin)
    assert v.passed and v.points == 3.0
    euler = checks.check_dob_step(_backward_euler)
    assert not euler.passed and "backward Euler" in euler.message
    jgd = checks.check_dob_step(_forgot_jgd)
    assert not jgd.passed and "minus J g dtheta" in jgd.message
    period = checks.check_dob_step(_only_at_1ms)
    assert not period.passed and "T = 4 ms" in period.message
    assert checks.check_dob_step(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_dob_step(None).message.startswith(NOT_DONE)
    assert "raised ZeroDivisionError" in checks.check_dob_step(lambda *a: 1 / 0).message


def _law(
    theta_m,
    theta_s,
    dtheta_m,
    dtheta_s,
    tau_res_m,
    tau_res_s,
    j_n,
    gains,
    *,
    pos_scale=0.5,
    force_scale=0.5,
    pos_sign=1.0,
    force_sign=1.0,
):
    pos = gains.kp * (theta_m - theta_s) + gains.kd * (dtheta_m - dtheta_s)
    force = force_sign * force_scale * gains.kf * (tau_res_m + tau_res_s)
    return -pos_sign * pos_scale * j_n * pos - force, pos_sign * pos_scale * j_n * pos - force


def test_four_channel_check():
    v = checks.check_four_channel(_law)
    assert v.passed and v.points == 3.0 and v.message.startswith("correct")
    for borrowed in (ls.control.four_channel_law, lambda *a: ls.control.four_channel_law(*a)):  # the library's
        v = checks.check_four_channel(borrowed)
        assert not v.passed and v.points == 0.0 and "uses the library's four_channel_law" in v.message, v.message
    full_j = checks.check_four_channel(lambda *a: _law(*a, pos_scale=1.0))
    assert not full_j.passed and "J/2 each" in full_j.message
    no_half = checks.check_four_channel(lambda *a: _law(*a, force_scale=1.0))
    assert not no_half.passed and "left out the 1/2" in no_half.message
    sign = checks.check_four_channel(lambda *a: _law(*a, pos_sign=-1.0))
    assert not sign.passed and "pulled towards the other" in sign.message
    force_sign = checks.check_four_channel(lambda *a: _law(*a, force_sign=-1.0))
    assert not force_sign.passed and "both laws subtract" in force_sign.message
    kf_ignored = checks.check_four_channel(lambda *a: _law(*a[:7], ls_gains(a[7], kf=1.0)))  # Kf taken as 1 always
    assert not kf_ignored.passed and "Kf = 0" in kf_ignored.message
    assert not checks.check_four_channel(lambda *a: (a[0], a[1])).passed
    shape = checks.check_four_channel(lambda *a: tuple(x[0] for x in _law(*a)))
    assert not shape.passed and "expected (6, 3)" in shape.message
    assert checks.check_four_channel(lambda *a: None).message.startswith(NOT_DONE)  # the untouched stub
    assert checks.check_four_channel(None).message.startswith(NOT_DONE)
    assert "raised ZeroDivisionError" in checks.check_four_channel(lambda *a: 1 / 0).message


def ls_gains(g, **changes):
    from dataclasses import replace

    return replace(g, **changes)


def test_reference_dob_recovers_the_step():
    est = checks.reference_dob(40.0, 1e-3)
    np.testing.assert_allclose(est[-1], 0.02, atol=2e-4)


# -- no answer shows before its exercise ---------------------------------------------------------


def test_no_answer_appears_in_the_student_version_before_its_exercise(graded_student, softer_runs, rfob_runs):
    path, executed = graded_student
    if not executed.exists():  # the grading test wrote it; run alone, grade here
        grade_notebook(path, save_executed=executed)
    for nb in (nbformat.read(path, as_version=4), nbformat.read(executed, as_version=4)):
        at = {e["id"]: e["cell"] for e in exercises(nb)}
        # exercise 1: the directions, and the figures measured at 15 rad/s
        ref, low, _ = softer_runs
        fig = checks.softer_dob_figures(low)
        before = text_before(nb, at["softer_dob"])
        answer = _measured(ref, low)
        assert f'"sync_contact": "{answer["sync_contact"]}"' not in before
        assert f"{fig['sync_contact'].mean():.1f} mrad" not in before
        assert f"{fig['action_reaction'].mean() * 100:.1f}%" not in before
        # exercise 2: what gives out first, and the lowest cut-off that runs
        passing = [g for g in rfob_runs if checks.check_rfob_cutoff("loop", g, list(rfob_runs)).passed]
        assert passing == [8.0]
        before = text_before(nb, at["rfob_cutoff"])
        assert 'gives_out_first = "loop"' not in before
        for g in passing:
            for s in (f"{g:g} rad/s", f"{g:.1f} rad/s", f"g_rfob_rad_s={g:g}", f"lowest_g_rfob = {g:g}"):
                assert s not in before, s
        # exercise 3: the Tustin coefficients and the update
        before = text_before(nb, at["dob_step"])
        for s in ("(a - 2) / (a + 2)", "a / (2 + a)", "b0 * (u + u_prev)"):
            assert s not in before
        # exercise 4: the law's code
        before = text_before(nb, at["four_channel"])
        for s in ("j_n / 2 * pos", "kf / 2 * (tau_res_m", "gains.kd * (dtheta_m - dtheta_s)"):
            assert s not in before


def test_dob_step_beside_draws_the_students_estimate_or_none():
    t, ref, mine, truth = checks.dob_step_beside(_tustin)
    assert t.shape == ref.shape == mine.shape == truth.shape and np.allclose(mine, ref, atol=1e-12)
    assert truth[-1] == 0.02 and abs(ref[-1] - 0.02) < 2e-4
    assert not np.allclose(checks.dob_step_beside(_backward_euler)[2], ref, atol=1e-6)
    assert checks.dob_step_beside(None)[2] is None and checks.dob_step_beside(lambda *a: None)[2] is None
    assert checks.dob_step_beside(lambda *a: 1 / 0)[2] is None


def test_the_grader_does_not_run_interactive_widgets(tmp_path):
    """A widget cell is skipped while grading (executing widgets headless can hang) and kept as it was."""
    nb = nbformat.v4.new_notebook(metadata={"lettersim": {"id": "widgets"}})
    nb.cells = [
        nbformat.v4.new_code_cell("# NBVAL_IGNORE_OUTPUT\nwidgets.train_and_try(undefined_dataset)"),
        nbformat.v4.new_code_cell("1 / 0  # not a widget: it runs, and fails"),
    ]
    path = tmp_path / "w.ipynb"
    nbformat.write(nb, path)
    executed = tmp_path / "w.graded.ipynb"
    assert grade_notebook(path, source=path, save_executed=executed)["error"] is None
    cells = nbformat.read(executed, as_version=4).cells
    assert cells[0].source.endswith("widgets.train_and_try(undefined_dataset)") and not cells[0].outputs  # no NameError
    assert [o.ename for o in cells[1].outputs if o.output_type == "error"] == ["ZeroDivisionError"]  # it ran


def test_standard_error_is_the_spread_of_the_mean_over_axis_0():
    from lettersim.course.verdict import standard_error

    x = np.array([[1.0, 10.0], [2.0, 14.0], [4.0, 12.0]])
    np.testing.assert_allclose(standard_error(x), x.std(axis=0, ddof=1) / np.sqrt(3), rtol=0, atol=0)
    assert standard_error([2.0, 4.0]) == pytest.approx(1.0)  # std 1.414 / sqrt(2)


def test_borrowed_finds_the_librarys_reference_however_it_is_reached():
    from lettersim.course.verdict import borrowed

    law = ls.control.four_channel_law
    alias = law

    def nested(*a):
        def inner():
            return alias(*a)

        return inner()

    def closure():
        ref = law
        return lambda *a: ref(*a)

    for fn in (law, lambda *a: law(*a), lambda *a: ls.control.four_channel_law(*a), nested, closure()):
        assert borrowed(fn, (law,)) is not None, fn
    assert borrowed(_tustin, (law, checks.DisturbanceObserver)) is None  # the student's own code
    bare: dict = {}
    exec("def mine(x):\n    return 2 * x", bare)  # no __name__: its __module__ is None
    assert borrowed(bare["mine"], (law,)) is None
