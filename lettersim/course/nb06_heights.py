"""Checks of notebook 06's exercises (the shipped PLT writing alone, in the closed loop).

Every expected answer is computed here at check time from the student's own runs (the
``experiments.evaluate_model`` scores or trials the notebook made), judged by the strict letter
score (``metrics.score_run``); "same" is accepted where the two runs' per-seed figures differ by
less than two standard errors (``compare_within_spread``). A missing answer gives ``not done
yet`` and no points, never an error.
"""

from __future__ import annotations

import numpy as np

from lettersim.course.predictions import records
from lettersim.course.verdict import Verdict, compare_within_spread, not_done, predicted_and_measured
from lettersim.experiments import TrialScore
from lettersim.params import INK_THRESHOLD_N, Gains, Timing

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


def _runs(pairs, pts: float):
    """(the figures of each (name, run), None) or (None, a Verdict saying what is missing or wrong)."""
    out = []
    for name, run in pairs:
        got, hint = _as_run(run, name)
        if got is None:
            return None, (Verdict(False, f"not quite: {hint}", pts) if hint else not_done(f"run {name}", pts))
        out.append(run_figures(got))
    return out, None


def _share(ok: np.ndarray, n: np.ndarray) -> float:
    return float(ok.sum() / n.sum())


# -- exercise 1: an unlearned height -----------------------------------------------------------


@records("prediction")
def check_unlearned_height(prediction, scores, success_share, height_mm: float = UNLEARNED_MM) -> Verdict:
    """Exercise 1: does PLT write at ``height_mm`` (one of ``WRITES``: most letters succeed, or
    not)? ``scores``: the student's ``evaluate_model`` scores of the shipped PLT there;
    ``success_share``: the share of its letters that succeed, in [0, 1]."""
    pts = POINTS["unlearned_height"]
    if prediction is None:
        return not_done(f"predict whether PLT writes at {height_mm:g} mm: one of {list(WRITES)}", pts)
    if prediction not in WRITES:
        return Verdict(False, f"{prediction!r}: the prediction must be one of {list(WRITES)}", pts)
    if scores is None:
        return not_done(f"run the shipped PLT at {height_mm:g} mm (evaluate_model) into scores", pts)
    if isinstance(scores, tuple) and len(scores) == 2:
        scores = scores[0]
    scores = list(scores) if isinstance(scores, (list, tuple)) else [scores]
    if not scores or not all(isinstance(s, TrialScore) for s in scores):
        return Verdict(False, "not quite: scores must be the list that evaluate_model returns (TrialScores)", pts)
    heights = sorted({s.height_mm for s in scores})
    if heights != [float(height_mm)]:
        return Verdict(False, f"not quite: your runs are at {heights} mm; run only {height_mm:g} mm", pts)
    names = sorted({_model_name(s) for s in scores})
    if names != ["PLT"]:
        return Verdict(False, f"not quite: your runs are of {names}; this exercise runs the shipped PLT", pts)
    ok = sum(s.letters_ok for s in scores)
    n = sum(s.n_letters for s in scores)
    share = ok / n
    if success_share is None:
        return not_done("give success_share: the share of your run's letters that succeed", pts)
    try:
        mine = float(success_share)
    except (TypeError, ValueError):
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


def _prediction(prediction, key: str, pts: float):
    if not isinstance(prediction, dict) or prediction.get(key) is None or prediction.get("letter") is None:
        return not_done(f'predict {{"{key}": one of {list(CHOICES)}, "letter": one of {list(LETTER)}}}', pts)
    if prediction[key] not in CHOICES:
        return Verdict(False, f"{prediction[key]!r}: the {key} prediction must be one of {list(CHOICES)}", pts)
    if prediction["letter"] not in LETTER:
        return Verdict(False, f"{prediction['letter']!r}: the letter prediction must be one of {list(LETTER)}", pts)
    return None


def _before_runs(prediction, key: str, run, setting: tuple[str, object], kind: type, ask: str, pts: float):
    """The verdict that stops exercise 2 or 3 before its runs are read, or None: the prediction
    missing or not one of the choices, the run or its setting missing (``ask``: what to run), or
    the setting (its name, its value) not a ``kind``."""
    if (bad := _prediction(prediction, key, pts)) is not None:
        return bad
    name, value = setting
    if run is None or value is None:
        return not_done(ask, pts)
    if not isinstance(value, kind):
        return Verdict(False, f"not quite: {name} must be a lettersim.params.{kind.__name__}, got {value!r}", pts)
    return None


def _compare(prediction, key: str, unit: str, new: dict, ref: dict, what: str, pts: float, hint: str) -> Verdict:
    """The prediction's point, once the runs are the asked ones (the measurement's point): the
    direction of ``key`` and whether the letter is written, judged on the runs' figures."""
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
    measured = Verdict(True, f"your runs ({what})", pts)
    return predicted_and_measured(measured, right, line, hint)


@records("prediction")
def check_model_period(prediction, base, slow, slow_timing, period_s: float = SLOW_PERIOD_S) -> Verdict:
    """Exercise 2: the model's period doubled to ``period_s``: does the pen move faster, the same or
    slower while writing, and is the letter still written in its 15 s? ``prediction``:
    {"pen_speed": one of ``CHOICES``, "letter": one of ``LETTER``}; ``base``: the notebook's PLT
    runs at 55 mm at 20 ms, ``slow``: the student's with ``slow_timing``, each the (scores, trials)
    of ``evaluate_model(..., return_trials=True)``."""
    pts = POINTS["model_period"]
    ask = f"run PLT at {BASE_MM:g} mm with Timing(model_period_s={period_s:g})"
    if (bad := _before_runs(prediction, "pen_speed", slow, ("slow_timing", slow_timing), Timing, ask, pts)) is not None:
        return bad
    if abs(slow_timing.model_period_s - period_s) > 1e-9:
        return Verdict(
            False,
            f"not quite: your model period is {slow_timing.model_period_s * 1e3:g} ms; run {period_s * 1e3:g} ms",
            pts,
        )
    figs, bad = _runs((("base", base), ("slow", slow)), pts)
    if bad is not None:
        return bad
    base, slow = figs
    if not np.allclose(slow["period"], period_s) or not np.allclose(base["period"], Timing().model_period_s):
        return Verdict(
            False,
            f"not quite: the runs' logs tick every {np.unique(np.round(base['period'] * 1e3, 3)).tolist()} ms "
            f"(base) and {np.unique(np.round(slow['period'] * 1e3, 3)).tolist()} ms (slow); pass timing=slow_timing "
            "to the slow run only",
            pts,
        )
    hint = (
        "the LSTM's clock is its step count: it learned a letter as some 750 steps of 20 ms, whatever "
        "time the steps really take"
    )
    return _compare(prediction, "pen_speed", "mm/s", slow, base, f"model period {period_s * 1e3:g} ms", pts, hint)


@records("prediction")
def check_slave_dob(prediction, base, low, low_gains, g_dob_rad_s: float = DOB_LOW_RAD_S) -> Verdict:
    """Exercise 3: the slave's DOB cut-off lowered to ``g_dob_rad_s`` while PLT writes: is the pen
    force while writing larger, the same or smaller, and is the letter still written?
    ``prediction``: {"pen_force": one of ``CHOICES``, "letter": one of ``LETTER``}; ``low``: the
    student's (scores, trials) at 55 mm with ``low_gains``; ``base``: at Table I's gains."""
    pts = POINTS["slave_dob"]
    ask = f"run PLT at {BASE_MM:g} mm with Gains(g_dob_rad_s={g_dob_rad_s:g})"
    if (bad := _before_runs(prediction, "pen_force", low, ("low_gains", low_gains), Gains, ask, pts)) is not None:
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
    figs, bad = _runs((("base", base), ("low", low)), pts)
    if bad is not None:
        return bad
    base, low = figs
    hint = (
        "the DOB is what makes the slave stiff: below its cut-off it cancels friction, gravity and the paper's "
        "push-back; above it the slave yields to them"
    )
    return _compare(prediction, "pen_force", "N", low, base, f"g_DOB = {g_dob_rad_s:g} rad/s", pts, hint)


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
