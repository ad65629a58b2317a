"""Checks of notebook 06's exercises (the shipped PLT writing alone, in the closed loop).

Every expected answer is computed here at check time: the check takes the setting the student
chose (the model's timing, the slave's gains) as a value and runs the shipped PLT itself with the
library's ``experiments.evaluate_model`` at the notebook's size (``run_kwargs``), beside the
paper's setting; the runs the student's code returned are not read. The letters are judged by the
strict letter score (``metrics.score_run``); "same" is accepted where the two runs' per-seed
figures differ by less than two standard errors (``compare_within_spread``). The measurement's
point asks for the student's own reading of their run (a share, a speed, a force), which must be
the check's run's. A missing answer gives ``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

import lettersim
from lettersim.course.predictions import records
from lettersim.course.verdict import (
    Verdict,
    compare_within_spread,
    finite_number,
    not_done,
    predicted_and_measured,
    prediction_verdict,
)
from lettersim.experiments import TrialScore, evaluate_model
from lettersim.params import INK_THRESHOLD_N, Gains, Timing
from lettersim.paths import data_path

__all__ = [
    "BASE_MM",
    "CHOICES",
    "DOB_LOW_RAD_S",
    "LETTER",
    "POINTS",
    "SLOW_PERIOD_S",
    "UNLEARNED_MM",
    "WRITES",
    "check_model_period",
    "check_slave_dob",
    "check_unlearned_height",
    "pen_speed_mm_s",
    "run_figures",
    "run_kwargs",
    "slave_dob_beside",
]

POINTS = {"unlearned_height": 2.0, "model_period": 2.0, "slave_dob": 2.0}  # as in the notebook's metadata
UNLEARNED_MM = 78.0  # exercise 1: a height between the trained 70 mm and the notebook's 85 mm
BASE_MM = 55.0  # exercises 2 and 3: an untrained height where PLT writes at the paper's settings
SLOW_PERIOD_S = 0.04  # exercise 2: the model's period, doubled from Sec. IV-A's 20 ms
DOB_LOW_RAD_S = 5.0  # exercise 3: the slave's DOB cut-off, from Table I's 40 rad/s
WRITES = ("writes", "fails")  # exercise 1: most letters succeed, or not
CHOICES = ("larger", "same", "smaller")
LETTER = ("written", "not written")  # exercises 2 and 3: most letters succeed, or not
N_SE = 2.0  # "same": within this many standard errors over seeds
LETTER_S = 15.0  # one letter per run, as the notebook's RUN
READ_TOL = 0.01  # a speed or force the student read, against the check's own run of the same setting, relative


def run_kwargs() -> dict:
    """The size of every run of the exercises (the notebook's ``RUN``): 2 evaluation seeds under
    ``lettersim.FAST``, else 4, one 15 s letter each."""
    return {"seeds": 2 if lettersim.FAST else 4, "duration_s": LETTER_S}


@functools.lru_cache(maxsize=8)
def _own_run(height_mm: float, gains: Gains = Gains(), timing: Timing = Timing(), seeds: int = 2):
    """The check's own run of the shipped PLT at ``height_mm``: (scores, trials) of ``evaluate_model``."""
    plt_path = data_path("models", "plt.pt")
    kw = {**run_kwargs(), "seeds": seeds}
    return evaluate_model(plt_path, [height_mm], progress=False, return_trials=True, gains=gains, timing=timing, **kw)


def _own(height_mm: float, gains: Gains = Gains(), timing: Timing = Timing()):
    return _own_run(float(height_mm), gains, timing, run_kwargs()["seeds"])


def _model_name(score) -> str:
    return str(getattr(score, "model", "")).upper()


def pen_speed_mm_s(trial) -> float:
    """The pen's mean speed along the paper while it leaves ink [mm/s]: the 1 kHz ink path's
    length over consecutive milliseconds, divided by their time."""
    ms = np.round(np.asarray(trial.ink_t_s) * 1e3).astype(int)
    xy = np.asarray(trial.ink_xy_mm, dtype=float)
    if len(ms) < 2:
        return 0.0
    step = np.diff(ms) == 1
    if not step.any():
        return 0.0
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1)[step].sum() / (step.sum() * 1e-3))


def run_figures(run) -> dict[str, np.ndarray]:
    """Per run (seed) of ``run`` = (scores, trials), as ``evaluate_model(..., return_trials=True)``
    returns them: the pen speed [mm/s], the mean writing force [N], the letters that succeed and
    their number, the letters' mean strict F1, and the period of the run's logs [s]."""
    scores, trials = run
    rows = []
    for sc, tr in zip(scores, trials, strict=True):
        t = np.asarray(tr.t_s)
        rows.append((pen_speed_mm_s(tr), sc.force_mean_n, sc.letters_ok, sc.n_letters, sc.f1, float(t[1] - t[0])))
    speed, force, ok, n, f1, period = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
    return {"speed": speed, "force": force, "ok": ok, "n": n, "f1": f1, "period": period}


def _as_run(run, name: str):
    """((scores, trials), None), (None, None) when missing, or (None, a hint)."""
    want = f"{name} must be what evaluate_model(..., return_trials=True) returns: (scores, trials)"
    if run is None:
        return None, None
    if not (isinstance(run, tuple) and len(run) == 2):
        return None, want
    scores, trials = (list(x) if isinstance(x, (list, tuple)) else None for x in run)
    if not scores or trials is None or len(scores) != len(trials):
        return None, want
    if not all(isinstance(s, TrialScore) for s in scores) or not all(hasattr(t, "ink_t_s") for t in trials):
        return None, want
    if len(trials) < 2:
        return None, f"{name} holds {len(trials)} run: run at least 2 seeds to measure the spread"
    heights = sorted({round(float(t.paper_height_mm), 3) for t in trials})
    if heights != [BASE_MM]:
        return None, f"{name} ran at {heights} mm; this exercise compares runs at {BASE_MM:g} mm"
    names = sorted({_model_name(s) for s in scores})
    if names != ["PLT"]:
        return None, f"{name} holds runs of {names}; this exercise runs the shipped PLT"
    return (scores, trials), None


def _share(ok: np.ndarray, n: np.ndarray) -> float:
    return float(ok.sum() / n.sum())


# -- exercise 1: an unlearned height -----------------------------------------------------------


@records("prediction")
def check_unlearned_height(prediction, success_share, height_mm: float = UNLEARNED_MM) -> Verdict:
    """Exercise 1: does PLT write at ``height_mm`` (one of ``WRITES``: most letters succeed, or
    not)? ``success_share``: the share of the letters that succeed in the student's run of the
    shipped PLT there, in [0, 1], against the check's own run (``run_kwargs``)."""
    pts = POINTS["unlearned_height"]
    what = f"whether PLT writes at {height_mm:g} mm"
    if (bad := prediction_verdict(prediction, WRITES, what, pts)) is not None:
        return bad
    if success_share is None:
        return not_done(f"run the shipped PLT at {height_mm:g} mm and give success_share: its letters' share", pts)
    scores = _own(height_mm)[0]
    ok = sum(s.letters_ok for s in scores)
    n = sum(s.n_letters for s in scores)
    share = ok / n
    mine = finite_number(success_share)
    if mine is None:
        return Verdict(False, f"not quite: success_share must be a number in [0, 1], got {success_share!r}", pts)
    if not abs(mine - share) <= 1e-6:
        hint = "sum(s.letters_ok for s in scores) / sum(s.n_letters for s in scores)"
        if abs(mine - 100 * share) <= 1e-4:
            hint = "give a share in [0, 1], not percent"
        elif abs(mine - np.mean([s.f1 for s in scores])) <= 1e-6:
            hint = "that is the letters' mean F1; the question is the share of letters that succeed"
        measured = Verdict(False, f"not quite: success_share = {mine:.4g}. Hint: {hint}", pts)
    else:
        measured = Verdict(True, f"your share of letters that succeed at {height_mm:g} mm", pts)
    outcome = "writes" if share >= 0.5 else "fails"
    reasons = [r for s in scores for v in s.letters for r in v["reasons"]]
    f1 = np.array([s.f1 for s in scores])
    line = (
        f"at {height_mm:g} mm {ok} of {n} letters succeed ({share:.0%}), F1 {f1.mean():.2f} +- {f1.std():.2f} "
        f"over {len(scores)} runs"
    )
    hint = (
        "the training data hold 10, 40 and 70 mm; how far above 70 mm do the slave's angles still lie inside "
        "the range the model was trained on?"
    )
    if outcome == "writes":
        why = "PLT writes above its highest trained height here: the slave's angles stay near its training range"
    else:
        example = f" (e.g. {reasons[0]})" if reasons else ""
        why = (
            f"only {height_mm - 70:g} mm above the trained 70 mm the letters already break{example}: the slave's "
            "angles leave the range of the training data and the network extrapolates"
        )
    return predicted_and_measured(
        measured, prediction == outcome, f"PLT {outcome} at {height_mm:g} mm", hint, f"{line}; {why}"
    )


# -- exercises 2 and 3: one setting of the loop changed, against the paper's -------------------


def _incomplete(prediction, key: str, setting, reading, kind: type, asked: str, names: tuple, pts: float):
    """The verdict on exercise 2's or 3's answer while a part is missing or of the wrong kind: the
    prediction of ``key`` and the letter; ``setting``, the student's ``kind`` (``Timing``, ``Gains``)
    with ``asked`` (``"field=value"``) changed; ``reading``, their runs' figure; ``names``, the two's
    names in the notebook. None when all are there and the check goes on."""
    if not isinstance(prediction, dict) or prediction.get(key) is None or prediction.get("letter") is None:
        return not_done(f'predict {{"{key}": one of {list(CHOICES)}, "letter": one of {list(LETTER)}}}', pts)
    if prediction[key] not in CHOICES:
        return Verdict(False, f"{prediction[key]!r}: the {key} prediction must be one of {list(CHOICES)}", pts)
    if prediction["letter"] not in LETTER:
        return Verdict(False, f"{prediction['letter']!r}: the letter prediction must be one of {list(LETTER)}", pts)
    if setting is None or reading is None:
        return not_done(f"run PLT at {BASE_MM:g} mm with {kind.__name__}({asked}), read {names[1]}", pts)
    if not isinstance(setting, kind):
        return Verdict(False, f"not quite: {names[0]} must be a lettersim.params.{kind.__name__}, got {setting!r}", pts)
    return None


def _read(value, ref: float, other: float, what: str, unit: str, pts: float) -> Verdict:
    """The measurement of exercise 2 or 3: ``value``, the student's ``what`` of their runs, against
    the check's own run's ``ref`` (``other``: the paper's setting's, named in the hint)."""
    mine = finite_number(value)
    if mine is None:
        return Verdict(False, f"not quite: your {what} must be a number in {unit}, got {value!r}", pts)
    if abs(mine - ref) <= READ_TOL * abs(ref):
        return Verdict(True, f"your runs, their {what} read right", pts)
    hint = f"the mean over your runs of each one's {what}"
    if abs(mine - other) <= READ_TOL * abs(other):
        hint = "that is the run at the paper's setting (base); read your own runs"
    return Verdict(False, f"not quite: your {what} is {mine:.4g} {unit}. Hint: {hint}", pts)


def _compare(prediction, key: str, unit: str, new: dict, ref: dict, what: str, measured: Verdict, hint: str):
    """The verdict once the setting is the asked one: the prediction (the direction of ``key`` and
    whether the letter is written, judged on the check's runs' figures) and ``measured``."""
    field = {"pen_speed": "speed", "pen_force": "force"}[key]
    direction = compare_within_spread(new[field], ref[field], N_SE)
    share = _share(new["ok"], new["n"])
    letter = "written" if share >= 0.5 else "not written"
    line = (
        f"{what}: {key.replace('_', ' ')} {new[field].mean():.2f} {unit} against {ref[field].mean():.2f} {unit} "
        f"at the paper's setting ({direction}); {int(new['ok'].sum())} of {int(new['n'].sum())} letters succeed "
        f"({share:.0%}; {_share(ref['ok'], ref['n']):.0%} at the paper's setting): {letter}"
    )
    right = all(prediction[k] == truth for k, truth in ((key, direction), ("letter", letter)))
    return predicted_and_measured(measured, right, line, hint)


@records("prediction")
def check_model_period(prediction, slow_timing, slow_speed, period_s: float = SLOW_PERIOD_S) -> Verdict:
    """Exercise 2: the model's period doubled to ``period_s``: does the pen move faster, the same or
    slower while writing, and is the letter still written in its 15 s? ``prediction``:
    {"pen_speed": one of ``CHOICES``, "letter": one of ``LETTER``}; ``slow_timing``: the student's
    ``Timing`` (only its model period changed); ``slow_speed``: the mean pen speed [mm/s] of their
    runs with it (``pen_speed_mm_s`` of each trial). The check runs PLT at 55 mm with
    ``slow_timing`` and with the paper's timing itself."""
    pts = POINTS["model_period"]
    asked, names = f"model_period_s={period_s:g}", ("slow_timing", "slow_speed")
    if (bad := _incomplete(prediction, "pen_speed", slow_timing, slow_speed, Timing, asked, names, pts)) is not None:
        return bad
    if abs(slow_timing.model_period_s - period_s) > 1e-9:
        return Verdict(
            False,
            f"not quite: your model period is {slow_timing.model_period_s * 1e3:g} ms; run {period_s * 1e3:g} ms",
            pts,
        )
    if replace(slow_timing, model_period_s=Timing().model_period_s) != Timing():
        return Verdict(
            False, f"not quite: change only model_period_s from the paper's Timing; yours: {slow_timing}", pts
        )
    base, slow = run_figures(_own(BASE_MM)), run_figures(_own(BASE_MM, timing=slow_timing))
    measured = _read(slow_speed, slow["speed"].mean(), base["speed"].mean(), "pen speed", "mm/s", pts)
    hint = (
        "the LSTM's clock is its step count: it learned a letter as some 750 steps of 20 ms, whatever "
        "time the steps really take"
    )
    what = f"model period {period_s * 1e3:g} ms"
    return _compare(prediction, "pen_speed", "mm/s", slow, base, what, measured, hint)


@records("prediction")
def check_slave_dob(prediction, low_gains, low_force, g_dob_rad_s: float = DOB_LOW_RAD_S) -> Verdict:
    """Exercise 3: the slave's DOB cut-off lowered to ``g_dob_rad_s`` while PLT writes: is the pen
    force while writing larger, the same or smaller, and is the letter still written?
    ``prediction``: {"pen_force": one of ``CHOICES``, "letter": one of ``LETTER``}; ``low_gains``:
    the student's gains (Table I's but g_DOB); ``low_force``: the mean writing force [N] of their
    runs with them (each ``TrialScore``'s ``force_mean_n``). The check runs PLT at 55 mm with
    ``low_gains`` and with Table I's itself."""
    pts = POINTS["slave_dob"]
    asked, names = f"g_dob_rad_s={g_dob_rad_s:g}", ("low_gains", "low_force")
    if (bad := _incomplete(prediction, "pen_force", low_gains, low_force, Gains, asked, names, pts)) is not None:
        return bad
    changed = {
        k: getattr(low_gains, k)
        for k in vars(Gains())
        if k != "g_dob_rad_s" and getattr(low_gains, k) != getattr(Gains(), k)
    }
    if abs(low_gains.g_dob_rad_s - g_dob_rad_s) > 1e-9 or changed:
        return Verdict(
            False,
            f"not quite: change only g_dob_rad_s, to {g_dob_rad_s:g} rad/s (yours: {low_gains.g_dob_rad_s:g} rad/s"
            + (f", and {changed}" if changed else "")
            + ")",
            pts,
        )
    base, low = run_figures(_own(BASE_MM)), run_figures(_own(BASE_MM, gains=low_gains))
    measured = _read(low_force, low["force"].mean(), base["force"].mean(), "pen force", "N", pts)
    hint = (
        "the DOB is what makes the slave stiff: below its cut-off it cancels friction, gravity and the paper's "
        "push-back; above it the slave yields to them"
    )
    return _compare(prediction, "pen_force", "N", low, base, f"g_DOB = {g_dob_rad_s:g} rad/s", measured, hint)


def slave_dob_beside(base, low) -> dict:
    """The notebook's figure of exercise 3, as ``plotting.traces_beside``'s arguments: the true pen
    force [N] of the first trial in the student's run ``low`` (None while there is none) beside the
    first of ``base`` (Table I's gains), the writing (pen on the paper) shaded."""
    ref = base[1][0]
    got, _ = _as_run(low, "low")
    mine = None if got is None or len(got[1][0].t_s) != len(ref.t_s) else got[1][0]
    return {
        "t_s": np.asarray(ref.t_s),
        "yours": None if mine is None else np.asarray(mine.contact_force_n),
        "notebooks": np.asarray(ref.contact_force_n),
        "window": np.asarray(ref.contact_force_n if mine is None else mine.contact_force_n) > INK_THRESHOLD_N,
        "labels": (f"g_DOB = {DOB_LOW_RAD_S:g} rad/s (your gains)", "g_DOB = 40 rad/s (Table I)"),
        "ylabel": "pen force [N]",
        "window_label": "pen on the paper",
        "title": f"PLT writing alone at {BASE_MM:g} mm: the slave's pen force",
    }
