"""Checks of notebook 02's exercises (four-channel bilateral control).

Every expected answer is computed here at check time. Where the student runs the simulation,
the check takes the setting they settled on (the gains, the cut-offs they tried) and runs it
again with the library's own code: the runs the student's code returned are not trusted. Ties
within a run's spread (figures per block of the run) are accepted. A missing answer gives
``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from lettersim.control import ControlDiverged, DisturbanceObserver, common_inertia, four_channel_law
from lettersim.control.observers import tip_force_estimate
from lettersim.course.predictions import records
from lettersim.course.verdict import (
    Verdict,
    compare_within_spread,
    finite_number,
    float_arrays,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    prediction_verdict,
    student_call,
    student_number,
)
from lettersim.metrics import teleop_report
from lettersim.operator import teleoperate
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, Gains

__all__ = [
    "dob_step_beside",
    "CHOICES",
    "POINTS",
    "GIVES_OUT",
    "RFOB_CORR_MIN",
    "RFOB_GRID",
    "check_dob_step",
    "check_four_channel",
    "check_rfob_cutoff",
    "check_softer_dob",
    "four_channel_inputs",
    "reference_dob",
    "rfob_beside",
    "rfob_correlations",
    "rfob_gives_out_first",
    "run_rfob_cutoffs",
    "softer_dob_beside",
    "softer_dob_figures",
    "softer_dob_read",
]

POINTS = {
    "softer_dob": 2.0,
    "rfob_cutoff": 2.0,
    "dob_step": 3.0,
    "four_channel": 3.0,
}  # per exercise, as in the notebook's metadata
CHOICES = ("larger", "same", "smaller")
RFOB_CORR_MIN = 0.9  # notebook 02's target for the RFOB's pen-force estimate
N_BLOCKS = 8  # a run is cut into this many consecutive blocks to measure its spread
RESOLUTION = 1.1  # exercise 2: a diverging cut-off must lie less than this factor below the answer
RFOB_GRID = (40.0, 20.0, 10.0, 9.0, 8.0, 7.5, 7.0)  # exercise 2: the check's own sweep, rad/s, high to low
GIVES_OUT = ("estimate", "loop")  # exercise 2: what fails first as g_RFOB is lowered
G_RFOB_MAX = 3000.0  # rad/s: below the RFOB's discrete limit pi/T at 1 ms
LETTER_MM, LETTER_S, LETTER_SEED = 40.0, 15.0, 0  # exercise 1: the notebook's letter
RFOB_S = 8.0  # exercise 2: each cut-off's run, as the notebook's sweep
READ_TOL = 0.01  # exercise 1: the student's figures against the check's own run of the same gains, relative


# -- exercise 1: a softer DOB ------------------------------------------------------------------


def _contact_masks(demo) -> tuple[np.ndarray, np.ndarray]:
    """(pen on paper, pen on paper at least 50 ms from a touch-down or lift-off), as teleop_report."""
    c = demo.f_contact_n > 1e-6
    edge = int(round(0.05 / demo.period_s))
    inner = c & (np.convolve(~c, np.ones(2 * edge + 1), mode="same") == 0)
    return c, inner


@functools.lru_cache(maxsize=4)
def _own_letter_figures(gains: Gains) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The notebook's letter (40 mm, 15 s, seed 0) run by the check with ``gains``: its
    ``softer_dob_figures`` per block, and the two figures over the whole writing as the student
    reads them (``softer_dob_read``)."""
    demo = teleoperate([LETTER_MM], LETTER_S, seed=LETTER_SEED, gains=gains, progress=False)[0]
    return softer_dob_figures(demo), softer_dob_read(demo)


def softer_dob_read(demo) -> dict[str, float]:
    """A run's two figures over the whole writing, as ``teleop_report`` gives them: joint 2's RMS
    of theta_m - theta_s with the pen on the paper [mrad], RMS(tau_m + tau_s) / RMS(tau_s)."""
    r = teleop_report(demo, TRUE_SLAVE)
    return {"sync_contact": float(r.sync_contact_rms_rad[1] * 1e3), "action_reaction": float(r.action_reaction)}


def softer_dob_figures(demo) -> dict[str, np.ndarray]:
    """Per block of the writing: joint 2's RMS sync error [mrad] and RMS(tau_m + tau_s) / RMS(tau_s)."""
    c, inner = _contact_masks(demo)
    e2 = (demo.theta_m - demo.theta_s)[c, 1] ** 2
    s = ((demo.tau_res_m + demo.tau_res_s)[inner] ** 2).mean(axis=1)
    r = (demo.tau_res_s[inner] ** 2).mean(axis=1)
    sync = np.sqrt([b.mean() for b in np.array_split(e2, N_BLOCKS)]) * 1e3
    blocks = zip(np.array_split(s, N_BLOCKS), np.array_split(r, N_BLOCKS), strict=True)
    ar = np.array([np.sqrt(a.mean() / b.mean()) for a, b in blocks])
    return {"sync_contact": sync, "action_reaction": ar}


_NAMES = {"sync_contact": "position error while writing (joint 2)", "action_reaction": "action-reaction error"}
_UNITS = {"sync_contact": (1.0, "{:.1f} mrad"), "action_reaction": (100.0, "{:.1f}%")}


def _read_measured(measured_low, g_dob_rad_s: float, pts: float) -> Verdict:
    """The measurement of exercise 1: the student's two figures against the check's own run."""
    try:
        mine = {k: finite_number(measured_low[k]) for k in _NAMES}
    except (TypeError, KeyError, IndexError):
        mine = {}
    if len(mine) != len(_NAMES) or None in mine.values():
        return Verdict(False, f"not quite: measured_low must give a number for each of {list(_NAMES)}", pts)
    ref = _own_letter_figures(Gains(g_dob_rad_s=g_dob_rad_s))[1]
    wrong = [k for k in _NAMES if not abs(mine[k] - ref[k]) <= READ_TOL * abs(ref[k])]
    if not wrong:
        return Verdict(True, f"your run at g_DOB = {g_dob_rad_s:g} rad/s, Table I's other gains, read right", pts)
    key = wrong[0]
    hint = "teleop_report(demo_low, ls.TRUE_SLAVE): sync_contact_rms_rad of joint 2 in mrad, and action_reaction"
    table_i = _own_letter_figures(Gains())[1][key]
    scale = {"sync_contact": (1e-3, "give it in mrad, not rad"), "action_reaction": (100.0, "a ratio, not percent")}
    if abs(mine[key] - table_i) <= READ_TOL * abs(table_i):
        hint = "that is the run at Table I's 40 rad/s (demo); read your run at the lower cut-off"
    elif abs(mine[key] - scale[key][0] * ref[key]) <= READ_TOL * abs(scale[key][0] * ref[key]):
        hint = scale[key][1]
    return Verdict(False, f"not quite: your {_NAMES[key]} is {mine[key]:.4g}. Hint: {hint}", pts)


@records("prediction")
def check_softer_dob(prediction, measured_low, gains_low, g_dob_rad_s: float = 15.0) -> Verdict:
    """Exercise 1: lowering g_DOB to ``g_dob_rad_s``, which figures grow, stay or shrink? The
    prediction and the measurement earn half the points each.

    ``prediction``: {"sync_contact": choice, "action_reaction": choice}, each one of ``CHOICES``;
    ``gains_low``: the student's gains, Table I's but g_DOB; ``measured_low``: the two figures of the
    student's run with them, as ``softer_dob_read`` gives them (the measurement's point: Table I's other
    gains, and the figures within ``READ_TOL`` of the check's own run). The check runs the letter
    again at ``g_dob_rad_s`` and with Table I's gains; it never reads the student's runs.
    """
    pts = POINTS["softer_dob"]
    if not isinstance(prediction, dict) or any(prediction.get(k) is None for k in _NAMES):
        return not_done(f"predict each of {list(_NAMES)} as one of {list(CHOICES)}", pts)
    bad = {k: v for k, v in prediction.items() if k in _NAMES and v not in CHOICES}
    if bad:
        return Verdict(False, f"{bad}: each prediction must be one of {list(CHOICES)}", pts)
    if not isinstance(gains_low, Gains) or abs(gains_low.g_dob_rad_s - g_dob_rad_s) > 1e-9:
        used = getattr(gains_low, "g_dob_rad_s", None)
        return not_done(f"run the letter with g_dob_rad_s={g_dob_rad_s:g} (your gains have {used})", pts)
    if measured_low is None:
        return not_done("read your run's two figures into measured_low", pts)
    (low, _), (ref, _) = _own_letter_figures(Gains(g_dob_rad_s=g_dob_rad_s)), _own_letter_figures(Gains())
    lines, right = [], True
    for key in _NAMES:
        scale, fmt = _UNITS[key]
        measured = compare_within_spread(low[key], ref[key])
        se = np.sqrt(low[key].var(ddof=1) / N_BLOCKS) * scale
        lines.append(
            f"{_NAMES[key]}: {fmt.format(ref[key].mean() * scale)} -> {fmt.format(low[key].mean() * scale)} "
            f"(+- {fmt.format(se)} between blocks): {measured}"
        )
        right = right and prediction[key] == measured
    if replace(gains_low, g_dob_rad_s=Gains().g_dob_rad_s) != Gains():
        run = Verdict(False, f"not quite: change only g_dob_rad_s from Table I's gains; yours are {gains_low}", pts)
    else:
        run = _read_measured(measured_low, g_dob_rad_s, pts)
    hint = (
        "the DOB rejects friction and the paper's drag only below g_DOB: what is left, the position loop "
        "(J Kp / 2) has to hold; and the force channel drives tau_res_m + tau_res_s to zero through the DOB's "
        "acceleration control, so g_DOB also sets how fast that sum is driven: compare each change with its spread"
    )
    return predicted_and_measured(run, right, "; ".join(lines), hint)


def softer_dob_beside(demo_low, demo_ref) -> dict:
    """The notebook's figure of exercise 1, as ``plotting.traces_beside``'s arguments: joint 2's
    theta_m - theta_s [mrad] and tau_res_m + tau_res_s [mN m] in the student's run (None while
    there is none) beside Table I's, the pen-on-paper rows of the student's run shaded."""
    mine = None if demo_low is None or len(demo_low.t_s) != len(demo_ref.t_s) else demo_low

    def figures(demo) -> np.ndarray:
        return np.stack([(demo.theta_m - demo.theta_s)[:, 1], (demo.tau_res_m + demo.tau_res_s)[:, 1]], axis=1) * 1e3

    return {
        "t_s": demo_ref.t_s,
        "yours": None if mine is None else figures(mine),
        "notebooks": figures(demo_ref),
        "window": _contact_masks(mine if mine is not None else demo_ref)[0],
        "labels": ("your gains", "Table I"),
        "ylabel": [r"$\theta_{m,2} - \theta_{s,2}$ [mrad]", r"$\tau^{res}_{m,2} + \tau^{res}_{s,2}$ [mN m]"],
        "window_label": "pen on the paper",
        "title": "a softer DOB: the position error and the action-reaction error of joint 2",
    }


# -- exercise 2: how slow may the RFOB be? -----------------------------------------------------


def run_rfob_cutoffs(cutoffs_rad_s, duration_s: float = RFOB_S, height_mm: float = 40.0, seed: int = 0) -> dict:
    """One teleoperated letter per RFOB cut-off [rad/s]: {cut-off: Demo, or None if the loop diverged}."""
    runs = {}
    for g in sorted({float(g) for g in cutoffs_rad_s}, reverse=True):
        try:
            runs[g] = teleoperate([height_mm], duration_s, seed=seed, gains=Gains(g_rfob_rad_s=g), progress=False)[0]
        except ControlDiverged:
            runs[g] = None
    return runs


@functools.lru_cache(maxsize=32)
def _own_rfob_correlation(g: float) -> tuple[float, float] | None:
    """The check's own run at cut-off ``g`` (the notebook's 8 s letter), as ``rfob_correlations`` reads it."""
    return rfob_correlations(run_rfob_cutoffs([g], RFOB_S))[g]


def rfob_correlations(runs: dict) -> dict[float, tuple[float, float] | None]:
    """{cut-off: (correlation of the slave's RFOB pen-force estimate with the true force, its
    standard error: delete-a-block jackknife over ``N_BLOCKS`` blocks), or None if it diverged}."""
    out = {}
    for g, demo in runs.items():
        if demo is None:
            out[g] = None
            continue
        fz = tip_force_estimate(demo.theta_s, demo.tau_res_s, TRUE_SLAVE)[:, 2]
        f = demo.f_contact_n
        whole = float(np.corrcoef(fz, f)[0, 1])
        blocks = np.array_split(np.arange(len(f)), N_BLOCKS)
        keep = [np.setdiff1d(np.arange(len(f)), b) for b in blocks]
        jack = np.array([np.corrcoef(fz[k], f[k])[0, 1] for k in keep])
        se = float(np.sqrt((N_BLOCKS - 1) / N_BLOCKS * ((jack - jack.mean()) ** 2).sum()))
        out[g] = (whole, se)
    return out


def _rfob_fails(g: float) -> str | None:
    """What gives out at cut-off ``g`` in the check's own run: "loop" (it diverged), "estimate"
    (the correlation is below 0.9 beyond two standard errors), or None (neither)."""
    corr = _own_rfob_correlation(g)
    if corr is None:
        return "loop"
    return "estimate" if corr[0] + 2 * corr[1] < RFOB_CORR_MIN else None


@functools.lru_cache(maxsize=1)
def rfob_gives_out_first() -> tuple[str, float]:
    """(what gives out first as g_RFOB is lowered along ``RFOB_GRID``: "estimate" or "loop", the
    first cut-off where it does [rad/s]), from the check's own runs."""
    for g in RFOB_GRID:
        if (what := _rfob_fails(g)) is not None:
            return what, g
    raise RuntimeError(f"neither the estimate nor the loop gives out down to {RFOB_GRID[-1]:g} rad/s")


def _cutoffs(tried) -> list[float] | None:
    try:
        out = sorted({float(g) for g in tried})
    except (TypeError, ValueError):
        return None
    return out if out and all(0 < g <= G_RFOB_MAX for g in out) else None


@records("gives_out_first")
def check_rfob_cutoff(gives_out_first, lowest_g_rfob, g_rfob_tried) -> Verdict:
    """Exercise 2, a prediction and a measurement (half the points each).

    ``gives_out_first``: what fails first as g_RFOB is lowered from Table I's 40 rad/s, one of
    ``GIVES_OUT`` ("estimate": the pen-force estimate's correlation with the true force drops
    below 0.9 while the loop still runs; "loop": the loop diverges while the estimate still
    correlates >= 0.9 within the spread); ``lowest_g_rfob``: the lowest of the student's cut-offs
    ``g_rfob_tried`` [rad/s] at which the notebook's 8 s letter runs without diverging, where a
    cut-off they tried less than ``RESOLUTION`` times below it diverges. The check runs each
    cut-off again and never reads the student's runs.
    """
    pts = POINTS["rfob_cutoff"]
    if (v := prediction_verdict(gives_out_first, GIVES_OUT, "what gives out first (gives_out_first)", pts)) is not None:
        return v
    if lowest_g_rfob is None or not g_rfob_tried:
        return not_done("run the sweep, then give the lowest cut-off that still runs (lowest_g_rfob)", pts)
    tried = _cutoffs(g_rfob_tried)
    if tried is None:
        return Verdict(False, f"not quite: g_rfob_tried must be cut-offs in (0, {G_RFOB_MAX:g}] rad/s", pts)
    answer, v = student_number(lowest_g_rfob, "lowest_g_rfob", "a cut-off in rad/s", pts)
    if v is not None:
        return v
    runs = {g: _own_rfob_correlation(g) is not None for g in tried}

    def show(g: float) -> str:
        return f"{g:g} rad/s " + ("runs" if runs[g] else "diverges")

    table = "; ".join(show(g) for g in tried)
    if answer not in runs:
        measured = Verdict(False, f"not quite: {answer:g} rad/s is not among your runs ({table}): add it", pts)
    elif not runs[answer]:
        measured = Verdict(False, f"not quite: the loop diverges at {answer:g} rad/s. Your runs: {table}", pts)
    elif lower := [g for g in tried if g < answer and runs[g]]:
        measured = Verdict(
            False, f"not quite: {max(lower):g} rad/s also runs, and it is lower. Your runs: {table}", pts
        )
    elif not [g for g in tried if answer / RESOLUTION <= g < answer and not runs[g]]:
        measured = Verdict(
            False,
            f"not quite: nothing you ran between {answer / RESOLUTION:.3g} and {answer:g} rad/s diverges: narrow it "
            f"down (less than {RESOLUTION:g} times apart). Your runs: {table}",
            pts,
        )
    else:
        edge = max(g for g in tried if g < answer)
        measured = Verdict(True, f"the loop runs at {answer:g} rad/s and diverges at {edge:g} rad/s", pts)
    what, at = rfob_gives_out_first()
    above = _own_rfob_correlation(min((g for g in RFOB_GRID if g > at), default=RFOB_GRID[0]))
    if what == "loop":
        outcome = "the loop gives out first: it diverges while the estimate still correlates about 0.9"
        detail = f"the check's sweep: {at:g} rad/s diverges, one step above the estimate's correlation is "
        detail += f"{above[0]:.3f} +- {above[1]:.3f}"
    else:
        outcome = "the estimate gives out first: its correlation drops below 0.9 while the loop still runs"
        detail = f"the check's sweep: below 0.9 at {at:g} rad/s"
    hint = (
        "the RFOB's estimate is the force channel's feedback: a slower estimate is a lag inside the loop, and "
        "a lag in a feedback loop costs phase margin before it costs accuracy"
    )
    return predicted_and_measured(measured, gives_out_first == what, outcome, hint, detail)


def rfob_beside(runs: dict, lowest_g_rfob, reference_rad_s: float = 40.0) -> dict:
    """The notebook's figure of exercise 2, as ``plotting.traces_beside``'s arguments: the slave's
    pen-force estimate [N] in the student's run at ``lowest_g_rfob`` (None while there is none)
    beside the run at ``reference_rad_s``, the true force drawn too, the pen-on-paper rows shaded."""
    ref = runs.get(reference_rad_s) if isinstance(runs, dict) else None
    ref = ref if ref is not None else run_rfob_cutoffs([reference_rad_s], RFOB_S)[reference_rad_s]
    mine = runs.get(float(lowest_g_rfob)) if isinstance(runs, dict) and lowest_g_rfob is not None else None

    def estimate(demo) -> np.ndarray:
        return tip_force_estimate(demo.theta_s, demo.tau_res_s, TRUE_SLAVE)[:, 2]

    yours = None if mine is None or len(mine.t_s) != len(ref.t_s) else estimate(mine)
    g = "none yet" if yours is None else f"{float(lowest_g_rfob):g} rad/s"
    return {
        "t_s": ref.t_s,
        "yours": yours,
        "notebooks": estimate(ref),
        "truth": ref.f_contact_n,
        "window": ref.f_contact_n > 1e-6,
        "labels": (f"g_RFOB = {g} (yours)", f"g_RFOB = {reference_rad_s:g} rad/s (Table I)"),
        "ylabel": "pen force [N]",
        "window_label": "pen on the paper",
        "title": "the slave's RFOB estimate of the pen force",
    }


# -- exercise 3: build one DOB step ------------------------------------------------------------


def _step_disturbance_inputs(period_s: float, duration_s: float = 0.5, seed: int = 0):
    """Inputs to a DOB: a free inertia (TRUE_SLAVE's J) driven by a known torque and a step
    disturbance of 0.02 N m at 0.1 s. Returns (tau_cmd (T, 3), dtheta (T, 3), tau_dis (T, 3))."""
    rng = np.random.default_rng(seed)
    steps = int(round(duration_s / period_s))
    t = np.arange(steps) * period_s
    tau_cmd = 0.01 * np.sin(2 * np.pi * 1.5 * t[:, None] + rng.uniform(0, np.pi, 3))
    tau_dis = np.where(t[:, None] >= 0.1, 0.02, 0.0) * np.ones(3)
    dtheta = np.cumsum((tau_cmd - tau_dis) / TRUE_SLAVE.j * period_s, axis=0)
    return tau_cmd, dtheta, tau_dis


def reference_dob(cutoff_rad_s: float, period_s: float) -> np.ndarray:
    """The library's DOB estimate (T, 3) on ``_step_disturbance_inputs``: what a student's step must give."""
    tau_cmd, dtheta, _ = _step_disturbance_inputs(period_s)
    dob = DisturbanceObserver(TRUE_SLAVE, cutoff_rad_s, period_s, n=1)
    return np.array([dob.step(u[None], w[None])[0] for u, w in zip(tau_cmd, dtheta, strict=True)])


def _run_student_dob(dob_step, cutoff_rad_s: float, period_s: float) -> np.ndarray | None:
    tau_cmd, dtheta, _ = _step_disturbance_inputs(period_s)
    state, out = (np.zeros(3), np.zeros(3)), []
    for u, w in zip(tau_cmd, dtheta, strict=True):
        result = dob_step(u, w, state, TRUE_SLAVE.j, cutoff_rad_s, period_s)
        if result is None:
            return None
        tau_dis, state = result
        out.append(np.asarray(tau_dis, dtype=float).reshape(3))
    return np.array(out)


CASES = ((40.0, 1e-3), (15.0, 1e-3), (40.0, 4e-3))  # (g_DOB [rad/s], period [s]) the step is checked at


def check_dob_step(dob_step) -> Verdict:
    """Exercise 3: the student's ``dob_step(tau_cmd, dtheta, state, j_n, g_rad_s, period_s) ->
    (tau_dis_hat, state)`` against ``lettersim.control.DisturbanceObserver`` on given inputs."""
    pts = POINTS["dob_step"]
    yourself = "write the Tustin step yourself"
    if (bad := own_code_verdict(dob_step, "dob_step", (DisturbanceObserver, reference_dob), yourself, pts)) is not None:
        return bad
    returns = "write its body and return (tau_dis_hat, (u, y))"
    for g, period in CASES:
        mine, bad = student_call(_run_student_dob, (dob_step, g, period), "dob_step", returns, pts)
        if bad is not None:
            return bad
        ref = reference_dob(g, period)
        err = np.abs(mine - ref).max()
        if not err <= 1e-9 + 1e-6 * np.abs(ref).max():
            k = int(np.argmax(np.abs(mine - ref).max(axis=1) > 1e-9 + 1e-6 * np.abs(ref).max()))
            return Verdict(
                False,
                f"not quite: at g = {g:g} rad/s, T = {period * 1e3:g} ms your estimate first differs at step {k} "
                f"({np.round(mine[k], 5).tolist()} vs {np.round(ref[k], 5).tolist()} N m). Hint: "
                + _dob_hint(mine, ref, g, period),
                pts,
            )
    ref = reference_dob(*CASES[0])
    return Verdict(True, f"correct: your DOB finds the 0.02 N m step (estimate {ref[-1].mean():.4f} N m at 0.5 s)", pts)


def _dob_hint(mine: np.ndarray, ref: np.ndarray, g: float, period: float) -> str:
    """Name the usual mistake: backward Euler instead of Tustin, or the J g dtheta left in."""
    tau_cmd, dtheta, _ = _step_disturbance_inputs(period)
    jgd = TRUE_SLAVE.j * g * dtheta
    if np.allclose(mine, ref + jgd, atol=1e-9):
        return "the estimate is LPF(tau_cmd + J g dtheta) minus J g dtheta"
    a = g * period
    y, euler = np.zeros(3), []
    for u in tau_cmd + jgd:
        y = (y + a * u) / (1 + a)
        euler.append(y)
    if np.allclose(mine, np.array(euler) - jgd, atol=1e-9):
        return "that is backward Euler; substitute s <- (2/T)(1 - z^-1)/(1 + z^-1) (Tustin) into g/(s + g)"
    return "y[k] = b0 (u[k] + u[k-1]) - a1 y[k-1] with u = tau_cmd + J g dtheta; b0, a1 from Tustin's map"


def dob_step_beside(dob_step, cutoff_rad_s: float = 40.0, period_s: float = 1e-3):
    """Joint 1 of the check's run, for the notebook's figure: (t_s (T,), the library's estimate,
    the student's estimate or None while it is not written or fails, the true disturbance) [N m]."""
    _, _, tau_dis = _step_disturbance_inputs(period_s)
    ref = reference_dob(cutoff_rad_s, period_s)
    try:
        mine = _run_student_dob(dob_step, cutoff_rad_s, period_s) if dob_step is not None else None
    except Exception:  # the check cell reports the student's error; the figure shows the library's alone
        mine = None
    t_s = np.arange(len(ref)) * period_s
    return t_s, ref[:, 0], None if mine is None else mine[:, 0], tau_dis[:, 0]


# -- exercise 4: build one step of the four-channel law ----------------------------------------

FOUR_CHANNEL_GAINS = (
    Gains(),
    Gains(kp=64.0, kd=9.0, kf=0.0),
    Gains(kp=150.0, kd=30.0, kf=2.5),
)  # Table I, and two others


def four_channel_inputs(n: int = 6, seed: int = 0) -> dict[str, np.ndarray]:
    """States of ``n`` master/slave pairs, (n, 3) each, in writing's ranges: the check's given inputs."""
    rng = np.random.default_rng(seed)
    th_m = rng.uniform(-0.5, 0.5, (n, 3))
    return {
        "theta_m": th_m,
        "theta_s": th_m + rng.normal(0, 0.02, (n, 3)),
        "dtheta_m": rng.normal(0, 0.5, (n, 3)),
        "dtheta_s": rng.normal(0, 0.5, (n, 3)),
        "tau_res_m": rng.normal(0, 0.05, (n, 3)),
        "tau_res_s": rng.normal(0, 0.05, (n, 3)),
    }


def _four_channel_hint(mine_m, mine_s, x: dict, j_n: np.ndarray, g: Gains) -> str:
    """Name the usual mistake: J instead of J/2, the force's 1/2 left out, a sign."""
    pos = g.kp * (x["theta_m"] - x["theta_s"]) + g.kd * (x["dtheta_m"] - x["dtheta_s"])
    force = 0.5 * g.kf * (x["tau_res_m"] + x["tau_res_s"])
    ref_m, ref_s = four_channel_law(*x.values(), j_n, g)
    if np.allclose(mine_s, ref_s + j_n / 2 * pos, atol=1e-12):
        return "the position term is J (Kp + Kd s)(theta_m - theta_s): eqs. 3-4 share it, J/2 each"
    if np.allclose(mine_s, ref_s - force, atol=1e-12):
        return "the force term is Kf/2 (tau_res_m + tau_res_s): you left out the 1/2"
    if np.allclose(mine_m, -ref_m - 2 * force, atol=1e-12) or np.allclose(mine_s, -ref_s - 2 * force, atol=1e-12):
        return "the position term's sign: each arm is pulled towards the other (theta_s - theta_m for the master)"
    if np.allclose(mine_s, ref_s + 2 * force, atol=1e-12):
        return "the force term's sign: both laws subtract Kf/2 (tau_res_m + tau_res_s), so their sum drives it to 0"
    return "tau_ref_s = J/2 (Kp + Kd s)(theta_m - theta_s) - Kf/2 (tau_res_m + tau_res_s); the master's mirrors it"


def check_four_channel(law) -> Verdict:
    """Exercise 4: ``law(theta_m, theta_s, dtheta_m, dtheta_s, tau_res_m, tau_res_s, j_n, gains) ->
    (tau_ref_m, tau_ref_s)`` against ``lettersim.control.four_channel_law`` at Table I's and two other gains."""
    pts = POINTS["four_channel"]
    yourself = "write eqs. 3-4 yourself"
    if (bad := own_code_verdict(law, "your law", (four_channel_law,), yourself, pts, write="four_channel")) is not None:
        return bad
    x = four_channel_inputs()
    j_n = common_inertia(TRUE_MASTER, TRUE_SLAVE)
    for g in FOUR_CHANNEL_GAINS:
        args = (*(v.copy() for v in x.values()), j_n.copy(), g)
        out, bad = student_call(law, args, "your law", "return (tau_ref_m, tau_ref_s)", pts)
        if bad is not None:
            return bad
        if (mine := float_arrays(out, 2)) is None:
            return Verdict(False, "not quite: return two arrays, (tau_ref_m, tau_ref_s), each (N, 3) [N m]", pts)
        mine_m, mine_s = mine
        ref_m, ref_s = four_channel_law(*x.values(), j_n, g)
        if mine_m.shape != ref_m.shape or mine_s.shape != ref_s.shape:
            return Verdict(
                False,
                f"not quite: shapes {mine_m.shape}, {mine_s.shape}; expected {ref_m.shape} each (N worlds, 3 joints)",
                pts,
            )
        tol = 1e-12 + 1e-9 * max(np.abs(ref_m).max(), np.abs(ref_s).max())
        if not (np.abs(mine_m - ref_m).max() <= tol and np.abs(mine_s - ref_s).max() <= tol):
            return Verdict(
                False,
                f"not quite at Kp = {g.kp:g}, Kd = {g.kd:g}, Kf = {g.kf:g}. Hint: "
                + _four_channel_hint(mine_m, mine_s, x, j_n, g),
                pts,
            )
    return Verdict(True, "correct: your law is eqs. 3-4 (checked at Table I's gains and two others)", pts)
