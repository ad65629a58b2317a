"""Checks of notebook 03's exercises (the demonstrations: normalisation, sampling, an unseen height).

Every expected answer is computed here at check time: the normalisation by
``lettersim.data.MinMax`` on the shipped demonstrations and on given inputs, the held pen's
error from the shipped demonstrations (ties within two standard errors over the 45 trials),
the letter scores by ``lettersim.metrics.score_run`` on the student's own trials. A missing
answer gives ``not done yet`` and no points, never an error.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from lettersim.course.predictions import records
from lettersim.course.shipped import demos
from lettersim.course.verdict import (
    Verdict,
    borrowed,
    float_arrays,
    not_done,
    predicted_and_measured,
    prediction_verdict,
    standard_error,
    student_number,
)
from lettersim.data import Dataset, MinMax
from lettersim.data.windows import hold_index
from lettersim.metrics import score_run
from lettersim.operator.letters import LETTER_A
from lettersim.params import LONG_PERIOD_S, MODEL_PERIOD_S

__all__ = [
    "BANDS",
    "CHOICES_25",
    "FEATURES",
    "HOLD_PERIOD_S",
    "POINTS",
    "UNSEEN_HEIGHT_MM",
    "check_hold_limit",
    "check_hold_pen",
    "hold_limit_table",
    "check_minmax",
    "check_unseen_height",
    "held_pen_error_mm",
    "letter_passes",
    "minmax_cases",
]

POINTS = {
    "minmax": 3.0,
    "hold_pen": 2.0,
    "hold_limit": 2.0,
    "unseen_height": 2.0,
}  # per exercise, as in the notebook's metadata; hold_pen, hold_limit: 1 for the prediction, 1 for the measurement
FEATURES = ("theta_s", "dtheta_s", "tau_res_s")  # the models' inputs: the slave's 9 features
HOLD_PERIOD_S = 0.1  # exercise 2: the period the notebook does not show (it shows 40 ms)
TOL_MM = 2.0  # exercise 2: the strict letter score's distance to a stroke that still counts
BANDS = ("below 1 mm", "1 to 2 mm", "above 2 mm")  # exercise 2's prediction
STEP_S = MODEL_PERIOD_S  # exercise 3: candidate hold periods are multiples of the data's 20 ms
MAX_HOLD_S = LONG_PERIOD_S  # exercise 3: the longest period scanned (PLT's long period)
GUESS_MS = 40.0  # exercise 3: a prediction within this of the answer is right (two steps of 20 ms)
UNSEEN_HEIGHT_MM = 25.0  # exercise 3: a height the models never see in training
CHOICES_25 = ("all", "some", "none")  # exercise 3: how many of the trials pass the strict score
N_SE = 2.0


# -- exercise 1: build the min-max normalisation -----------------------------------------------


def minmax_cases() -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(what, training data (..., F), data to normalise (..., F)): the shipped demonstrations'
    9 inputs, fitted on the 10 and 70 mm trials and applied to the 40 mm ones; and given inputs
    with a constant feature, three axes and values outside the training range."""
    d = demos()
    x = np.concatenate([d.stack(name) for name in FEATURES], axis=-1)  # (45, 750, 9)
    h = d.heights_mm
    rng = np.random.default_rng(3)
    given = rng.normal(size=(2, 40, 4)) * np.array([1.0, 1e-3, 50.0, 0.0]) + np.array([0.0, 0.5, -20.0, 7.0])
    wider = rng.normal(size=(5, 4)) * 3 * np.array([1.0, 1e-3, 50.0, 0.0]) + np.array([0.0, 0.5, -20.0, 7.0])
    return [
        ("the shipped demonstrations (fitted on 10 and 70 mm, applied to 40 mm)", x[h != 40.0], x[h == 40.0]),
        ("given inputs (2, 40, 4) with a constant feature, applied beyond their range", given, wider),
    ]


def _arrays(result, n: int, what: str):
    if result is None:
        return None, f"{what} returns None: write its body"
    if (out := float_arrays(result if n > 1 else (result,), n)) is None:
        return None, f"{what} must return {n} array(s)"
    return out, ""


def check_minmax(my_minmax_fit, my_normalise, my_denormalise) -> Verdict:
    """Exercise 1: ``my_minmax_fit(x) -> (d_min, d_max)`` per feature (last axis), ``my_normalise(x,
    d_min, d_max)`` (eq. 8) and ``my_denormalise(d_n, d_min, d_max)`` (eq. 9) against ``MinMax``."""
    pts = POINTS["minmax"]
    if my_minmax_fit is None or my_normalise is None or my_denormalise is None:
        return not_done("write my_minmax_fit, my_normalise and my_denormalise", pts)
    for fn in (my_minmax_fit, my_normalise, my_denormalise):
        if (used := borrowed(fn, (MinMax,))) is not None:
            name = getattr(fn, "__name__", "your function")
            return Verdict(False, f"not quite: {name} uses the library's {used}; write eqs. 8-9 yourself", pts)
    for what, train, x in minmax_cases():
        ref = MinMax.fit(train)
        try:
            fitted, why = _arrays(my_minmax_fit(train.copy()), 2, "my_minmax_fit")
            if fitted is None:
                return not_done(why, pts) if "None" in why else Verdict(False, f"not quite: {why}", pts)
            d_min, d_max = fitted
            normed, why = _arrays(my_normalise(x.copy(), ref.lo.copy(), ref.hi.copy()), 1, "my_normalise")
            if normed is None:
                return not_done(why, pts) if "None" in why else Verdict(False, f"not quite: {why}", pts)
            back, why = _arrays(my_denormalise(ref(x), ref.lo.copy(), ref.hi.copy()), 1, "my_denormalise")
            if back is None:
                return not_done(why, pts) if "None" in why else Verdict(False, f"not quite: {why}", pts)
        except Exception as err:  # a student's bug is a verdict, not a crash of the check cell
            return Verdict(False, f"not quite: on {what} your code raised {type(err).__name__}: {err}", pts)
        (normed,), (back,), f = normed, back, train.shape[-1]
        if d_min.shape != (f,) or d_max.shape != (f,):
            return Verdict(
                False,
                f"not quite: on {what} d_min and d_max must hold one value per feature, shape ({f},), got "
                f"{d_min.shape} and {d_max.shape}. Hint: take the min and max over every axis but the last",
                pts,
            )
        if not (np.allclose(d_min, ref.lo, rtol=1e-12, atol=0) and np.allclose(d_max, ref.hi, rtol=1e-12, atol=0)):
            flat = train.reshape(-1, f)
            hint = "d_min and d_max are the training data's minimum and maximum per feature (eq. 8)"
            if np.allclose(d_min, ref.lo) and np.allclose(d_max, flat.max(axis=0)):
                hint = "a feature that never changes has d_max = d_min: give it d_max = d_min + 1 so that it maps to 0"
            return Verdict(
                False, f"not quite: on {what} your d_min or d_max differ from the library's. Hint: {hint}", pts
            )
        tol = 1e-9
        if normed.shape != x.shape or not np.abs(normed - ref(x)).max() <= tol:
            hint = "d_n = (d - d_min) / (d_max - d_min), feature by feature (eq. 8); no clipping"
            if normed.shape == x.shape and np.abs(normed - np.clip(ref(x), 0, 1)).max() <= tol:
                hint = "do not clip: data outside the training range maps outside [0, 1], and eq. 9 must undo it"
            return Verdict(False, f"not quite: on {what} my_normalise differs from eq. 8. Hint: {hint}", pts)
        if back.shape != x.shape or not np.abs(back - x).max() <= 1e-9 * (1 + np.abs(x).max()):
            hint = "d = d_n (d_max - d_min) + d_min (eq. 9): it undoes eq. 8"
            return Verdict(False, f"not quite: on {what} my_denormalise does not give the data back. Hint: {hint}", pts)
    return Verdict(
        True, "correct: your eqs. 8-9 match lettersim.data.MinMax on the demonstrations and the given inputs", pts
    )


# -- exercise 2: the pen held every 100 ms -------------------------------------------------------


def held_pen_error_mm(period_s: float, dataset: Dataset | None = None) -> np.ndarray:
    """Per trial: the RMS distance [mm] between the pen held every ``period_s`` (a multiple of the
    data's period, ``windows.hold_index``) and the pen itself, over the samples where it inks."""
    d = demos() if dataset is None else dataset
    k = int(round(period_s / d.period_s))
    if k < 1 or abs(k * d.period_s - period_s) > 1e-9:
        raise ValueError(f"period_s = {period_s} s must be a whole multiple of {d.period_s} s")
    out = []
    for demo in d:
        held = demo.pen_xy_mm[hold_index(len(demo), k)]
        dist = np.linalg.norm(held - demo.pen_xy_mm, axis=1)[demo.ink_mask]
        out.append(math.sqrt(float(np.mean(dist**2))))
    return np.array(out)


def _band(mm: float) -> str:
    return BANDS[0] if mm < 1.0 else (BANDS[1] if mm <= TOL_MM else BANDS[2])


@records("prediction")
def check_hold_pen(prediction, pen_error_mm, period_s: float = HOLD_PERIOD_S) -> Verdict:
    """Exercise 2: ``prediction``, one of ``BANDS`` for the mean RMS distance of the held pen at
    ``period_s``; ``pen_error_mm`` (45,), that distance per shipped trial, in the dataset's order."""
    pts = POINTS["hold_pen"]
    if (bad := prediction_verdict(prediction, BANDS, "how far the held pen lies from the pen", pts)) is not None:
        return bad
    if pen_error_mm is None:
        return not_done(f"measure pen_error_mm at {period_s * 1e3:g} ms, one RMS distance per trial", pts)
    ref = held_pen_error_mm(period_s)
    try:
        mine = np.asarray(pen_error_mm, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        mine = np.zeros(0)
    if mine.shape != ref.shape or not np.isfinite(mine).all():
        return Verdict(False, f"not quite: pen_error_mm must hold {len(ref)} finite distances, one per trial [mm]", pts)
    se = standard_error(ref)
    band = _band(float(ref.mean()))
    if abs(mine.mean() - ref.mean()) <= N_SE * se + 1e-6:
        measured = Verdict(
            True, f"held every {period_s * 1e3:g} ms your pen lies {mine.mean():.2f} mm from itself", pts
        )
    else:
        hint = "the RMS over the inked samples of |pen_xy_mm[hold_index(len(d), k)] - pen_xy_mm|, per trial"
        for other in (0.04, STEP_S * round(period_s / STEP_S - 1), STEP_S * round(period_s / STEP_S + 1)):
            if other > 0 and abs(mine.mean() - held_pen_error_mm(other).mean()) <= N_SE * se:
                hint = f"that is the error at {other * 1e3:g} ms; the question is {period_s * 1e3:g} ms"
                break
        else:
            if abs(mine.mean() / 1e3 - ref.mean()) <= N_SE * se:
                hint = "give the distance in mm, not in um"
            elif mine.mean() < ref.mean():
                hint = "count only the samples where the pen inks (d.ink_mask): the pen in the air moves faster"
        measured = Verdict(False, f"not quite: your mean {mine.mean():.3f} mm. Hint: {hint}", pts)
    outcome = f"the held pen lies {band} from the pen while writing"
    detail = f"{ref.mean():.2f} mm +- {se:.3f} over trials; the strict score forgives {TOL_MM:g} mm"
    hint = "the pen writes at tens of mm/s; a held sample is on average half a period old"
    return predicted_and_measured(measured, prediction == band, outcome, hint, detail)


# -- exercise 3: the longest hold that keeps the pen within the strict score's tolerance -----------


@functools.lru_cache(maxsize=1)
def hold_limit_table() -> tuple[list[float], dict[float, tuple[float, float]]]:
    """(periods [s] whose answer passes, {period: (mean held-pen distance [mm], its standard error
    over trials)}) for every multiple of 20 ms up to ``MAX_HOLD_S``. A period passes if its mean
    ties with ``TOL_MM`` or less (within ``N_SE`` standard errors) and the next multiple of 20 ms
    does not clearly stay within it."""
    table = {}
    for k in range(1, int(round(MAX_HOLD_S / STEP_S)) + 1):
        t = round(k * STEP_S, 6)
        e = held_pen_error_mm(t)
        table[t] = (float(e.mean()), float(standard_error(e)))
    ok = []
    for t, (mm, se) in table.items():
        nxt = table.get(round(t + STEP_S, 6))
        clearly_longer = nxt is not None and nxt[0] + N_SE * nxt[1] <= TOL_MM
        if mm - N_SE * se <= TOL_MM and not clearly_longer:
            ok.append(t)
    return ok, table


@records("predicted_ms")
def check_hold_limit(predicted_ms, longest_period_s, pen_error_by_period) -> Verdict:
    """Exercise 3: ``pen_error_by_period`` = {period [s]: the mean over the 45 trials of the held
    pen's RMS distance [mm]} as the student measured it; ``longest_period_s``, the longest multiple
    of 20 ms whose held pen stays within the strict score's 2 mm; ``predicted_ms``, the student's
    guess of it [ms] before measuring (right within ``GUESS_MS``). 1 point for the guess, 1 for
    the measurement (the table and the longest hold)."""
    pts = POINTS["hold_limit"]
    if predicted_ms is None:
        return not_done("predict the longest period [ms] before you measure (predicted_limit_ms)", pts)
    guess, bad = student_number(predicted_ms, "predicted_limit_ms", "a period in ms", pts)
    if bad is not None:
        return bad
    if not pen_error_by_period:
        return not_done("measure the held pen's distance for each period you try (pen_error_by_period)", pts)
    try:
        mine = {round(float(t), 6): float(v) for t, v in dict(pen_error_by_period).items()}
    except (TypeError, ValueError):
        return Verdict(False, "not quite: pen_error_by_period must map periods [s] to distances [mm]", pts)
    if longest_period_s is None:
        return not_done("give the longest period whose held pen stays within 2 mm (longest_hold_s)", pts)
    ok, table = hold_limit_table()
    measured = _hold_limit_measured(longest_period_s, mine, ok, table, pts)
    hint = (
        "the held pen's lag grows in proportion to the period: scale your 100 ms figure up to 2 mm "
        f"(a guess within {GUESS_MS:g} ms counts)"
    )
    predicted_right = min(abs(guess - t * 1e3) for t in ok) <= GUESS_MS + 1e-9
    outcome = f"your {guess:g} ms lies within {GUESS_MS:g} ms of the longest hold"
    return predicted_and_measured(measured, predicted_right, outcome, hint)


def _hold_limit_measured(longest_period_s, mine: dict, ok: list, table: dict, pts: float) -> Verdict:
    """The verdict on exercise 3's measurement alone: the student's table, then their longest hold."""
    for t, v in sorted(mine.items()):
        k = t / STEP_S
        if not t > 0 or abs(k - round(k)) > 1e-6:
            return Verdict(False, f"not quite: {t:g} s is not a multiple of 20 ms (the data's period) in s", pts)
        ref = table.get(t)
        if ref is None:
            e = held_pen_error_mm(t)
            ref = (float(e.mean()), float(standard_error(e)))
        if not abs(v - ref[0]) <= N_SE * ref[1] + 1e-6:
            hint = "the mean over the 45 trials of your exercise-2 figure, at each period"
            if abs(v / 1e3 - ref[0]) <= N_SE * ref[1] + 1e-6:
                hint = "give the distance in mm, not in um"
            return Verdict(False, f"not quite: at {t * 1e3:g} ms you have {v:.3f} mm. Hint: {hint}", pts)
    answer, bad = student_number(longest_period_s, "longest_hold_s", "a period in s", pts)
    if bad is not None:
        return bad
    answer = round(answer, 6)
    if answer > 1.0:
        return Verdict(False, f"not quite: {answer:g} s is long: give the period in s, not in ms", pts)
    if answer not in mine:
        return Verdict(False, f"not quite: you did not measure {answer * 1e3:g} ms: add it to your periods", pts)
    nxt = round(answer + STEP_S, 6)
    if answer in ok and nxt not in mine:
        return Verdict(
            False, f"not quite: measure {nxt * 1e3:g} ms too, to see whether a longer period still fits", pts
        )
    if answer not in ok:
        mm, se = table.get(answer, (float("nan"), 0.0))
        hint = (
            "its held pen lies more than 2 mm away: try shorter"
            if mm - N_SE * se > TOL_MM
            else "a longer one stays within 2 mm"
        )
        return Verdict(False, f"not quite: {answer * 1e3:g} ms. Hint: {hint}", pts)
    show = "; ".join(f"{t * 1e3:g} ms: {table[t][0]:.2f} mm" for t in sorted(table) if abs(t - answer) <= 0.04 + 1e-9)
    return Verdict(True, f"{answer * 1e3:g} ms ({show})", pts)


# -- exercise 4: writing at a height the models never see ----------------------------------------


def letter_passes(demo) -> bool:
    """Whether a demonstration's letter passes the strict score (``metrics.score_run``, the canonical A)."""
    run = score_run(demo.ink_xy_mm, demo.t_s[demo.ink_mask], LETTER_A.strokes_mm, demo.duration_s)
    return bool(run.letters[0].success)


@records("prediction")
def check_unseen_height(prediction, trials, passed, height_mm: float = UNSEEN_HEIGHT_MM) -> Verdict:
    """Exercise 3: ``trials``, the student's own demonstrations collected at ``height_mm`` (at
    least 3); ``passed``, whether each letter passes the strict score; ``prediction``, how many
    pass (one of ``CHOICES_25``), given before they were collected."""
    pts = POINTS["unseen_height"]
    what = f"how many letters pass at {height_mm:g} mm"
    if (bad := prediction_verdict(prediction, CHOICES_25, what, pts)) is not None:
        return bad
    if trials is None or passed is None:
        return not_done(f"collect your trials at {height_mm:g} mm and score each (passed)", pts)
    demos = list(trials)
    if len(demos) < 3 or not all(hasattr(d, "paper_height_mm") and hasattr(d, "ink_mask") for d in demos):
        return Verdict(False, "not quite: trials must hold at least 3 demonstrations (collect(...))", pts)
    heights = sorted({float(d.paper_height_mm) for d in demos})
    if heights != [float(height_mm)]:
        return Verdict(False, f"not quite: your trials are at {heights} mm; collect them at {height_mm:g} mm", pts)
    if any(d.duration_s < 14.9 for d in demos):
        return Verdict(False, "not quite: collect whole letters: duration_s=15.0 (one letter is 15 s)", pts)
    try:
        mine = [bool(p) for p in passed]
    except TypeError:
        return Verdict(False, "not quite: passed must hold one True/False per trial", pts)
    right = [letter_passes(d) for d in demos]
    n = sum(right)
    outcome = "all" if n == len(right) else ("none" if n == 0 else "some")
    if mine == right:
        measured = Verdict(True, f"your scores of the {len(right)} letters at {height_mm:g} mm", pts)
    else:
        wrong = [i for i, (a, b) in enumerate(zip(mine, right, strict=True)) if a != b]
        measured = Verdict(
            False,
            f"not quite: your passed is wrong for trial(s) {wrong}. Hint: "
            "score_run(d.ink_xy_mm, d.t_s[d.ink_mask], LETTER_A.strokes_mm, d.duration_s).letters[0].success",
            pts,
        )
    return predicted_and_measured(
        measured,
        prediction == outcome,
        f"{n} of your {len(right)} letters pass the strict score: the operator writes at any height; "
        "only the models must generalise",
        "the operator finds the paper by feel, at any height; the height is unseen only by the models",
    )
