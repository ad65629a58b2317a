"""Checks of notebook 08's exercises (temporal ensembling built; the chunk's error over its horizon;
the ensembling weight).

Every expected answer is computed here at check time from the shipped ACT checkpoint
(``data/models/act.pt``) on its held-out demonstrations (the trials its training left out), and
measured figures tie within their spread: two standard errors over blocks of those trials (each
held-out trial cut into ``N_BLOCKS`` consecutive parts). A missing answer gives ``not done yet``
and no points, never an error.
"""

from __future__ import annotations

import functools

import numpy as np

from lettersim.course.predictions import records
from lettersim.course.shipped import demos
from lettersim.course.verdict import (
    Verdict,
    block_means,
    compare_within_spread,
    finite_number,
    not_done,
    own_code_verdict,
    predicted_and_measured,
    prediction_verdict,
    standard_error,
)
from lettersim.models.act import temporal_ensemble
from lettersim.models.checkpoint import load_checkpoint
from lettersim.models.net import slave_master_arrays
from lettersim.paths import data_path

__all__ = [
    "CHOICES",
    "ENSEMBLE_CASES",
    "M_BASE",
    "M_OLD",
    "POINTS",
    "check_ensemble",
    "check_ensemble_weight",
    "check_horizon",
    "ensemble_beside",
    "held_out",
    "horizon_rmse",
    "shipped_act",
    "weight_rmse",
]

POINTS = {"ensemble": 3.0, "horizon": 2.0, "ensemble_weight": 2.0}  # per exercise, as in the notebook's metadata
CHOICES = ("larger", "same", "smaller")
M_BASE = 0.01  # ACT's m (Zhao et al. 2023): w_i = exp(-m i), i = 0 the oldest chunk
M_OLD = 0.1  # exercise 3: older chunks weigh more (the newest exp(-0.1 * 49) = 0.7 % of the oldest at k = 50)
N_BLOCKS = 5  # blocks per held-out trial: the spread of a figure
N_SE = 2.0  # a tie: within this many standard errors over blocks
FLOOR = 1e-6  # rad: a figure this close to the check's own is right whatever the spread
ENSEMBLE_CASES = ((2, 9, 4, 3, 0.01), (1, 3, 6, 2, 0.5), (3, 7, 1, 9, 0.2), (2, 12, 5, 1, 0.0))  # N, T, k, F, m


@functools.lru_cache(maxsize=1)
def shipped_act():
    """The shipped ACT (``data/models/act.pt``): the model, with its normaliser and held-out trials."""
    return load_checkpoint(data_path("models", "act.pt"), expect="act")


@functools.lru_cache(maxsize=1)
def held_out() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, chunks): the slave (n, T, 9) and master (n, T, 9) of the trials the shipped ACT was
    not trained on, and its chunks over them (n, T, k, 9), normalised."""
    ck = shipped_act()
    x, y = slave_master_arrays(demos())
    val = list(ck.history.val_trials)
    return x[val], y[val], ck.model.chunks(x[val])


def _blocks(sq_err: np.ndarray) -> np.ndarray:
    """Squared errors (n, T') -> the RMSE of each of N_BLOCKS consecutive blocks of each trial, (n * N_BLOCKS,)."""
    return np.sqrt(np.concatenate([block_means(e, N_BLOCKS) for e in sq_err]))


def _theta_rmse(pred_norm: np.ndarray, truth: np.ndarray) -> tuple[float, np.ndarray]:
    """Normalised master predictions (n, T', 9) against the master's theta (n, T', 3) [rad]: (RMSE
    over the held-out trials [rad], per block [rad])."""
    pred = shipped_act().model.normaliser["y"].inverse(pred_norm)[..., :3]
    sq = ((pred - truth) ** 2).mean(axis=-1)  # (n, T')
    return float(np.sqrt(sq.mean())), _blocks(sq)


def horizon_rmse(step: int) -> tuple[float, np.ndarray]:
    """The chunk's theta error ``step`` model periods ahead (0: the next 20 ms): (RMSE over the
    held-out trials [rad], per block [rad]). Element j of the chunk made at t is the master at t + 1 + j."""
    x, y, chunks = held_out()
    k = chunks.shape[2]
    if not 0 <= step < k:
        raise ValueError(f"step = {step} is out of range; allowed: 0 .. {k - 1} (the chunk's k = {k} steps)")
    return _theta_rmse(chunks[:, : x.shape[1] - 1 - step, step], y[:, 1 + step :, :3])


def weight_rmse(coeff: float) -> tuple[float, np.ndarray]:
    """The executed (temporally ensembled, weight ``coeff``) theta error against the master's next
    sample over the held-out trials: (RMSE [rad], per block [rad])."""
    _, y, chunks = held_out()
    return _theta_rmse(temporal_ensemble(chunks.astype(float), coeff)[:, :-1], y[:, 1:, :3])


def _near(value: float, ref: float, blocks: np.ndarray) -> bool:
    return abs(value - ref) <= max(N_SE * standard_error(blocks), FLOOR)


# -- exercise 1: temporal ensembling, built ---------------------------------------------------------


def _inputs(n: int, t: int, k: int, f: int) -> np.ndarray:
    return np.random.default_rng([n, t, k, f]).standard_normal((n, t, k, f))


def check_ensemble(fn) -> Verdict:
    """Exercise 1: ``fn(chunks, coeff)`` (N, T, k, F) -> (N, T, F) against ``temporal_ensemble`` on
    ``ENSEMBLE_CASES`` (a chunk longer than the trial, k = 1, m = 0 among them), to 1e-9."""
    pts = POINTS["ensemble"]
    name, write = "my_temporal_ensemble", "my_temporal_ensemble(chunks, coeff)"
    if (bad := own_code_verdict(fn, name, (temporal_ensemble,), "write the mean yourself", pts, write)) is not None:
        return bad
    for n, t, k, f, m in ENSEMBLE_CASES:
        chunks = _inputs(n, t, k, f)
        want = temporal_ensemble(chunks, m)
        try:
            got = fn(chunks.copy(), m)
        except NotImplementedError:
            return not_done("write my_temporal_ensemble(chunks, coeff)", pts)
        except Exception as err:  # the student's code: any error is a hint, not a crash
            return Verdict(
                False, f"not quite: with chunks of shape {chunks.shape} it raised {type(err).__name__}: {err}", pts
            )
        if got is None:
            return not_done("my_temporal_ensemble returns None: return the ensemble (N, T, F)", pts)
        got = np.asarray(got, dtype=float)
        if got.shape != want.shape:
            return Verdict(False, f"not quite: shape {got.shape} for chunks {chunks.shape}; expected {want.shape}", pts)
        if not np.allclose(got, want, rtol=0, atol=1e-9):
            hint = "row t averages chunk[t - j, j] over j = 0 .. min(t, k - 1): every chunk that predicted step t + 1"
            if np.allclose(got[:, 0], want[:, 0], atol=1e-9) and not np.allclose(got[:, -1], want[:, -1], atol=1e-9):
                hint = "the first row is right, later ones not: " + hint
            if m and np.allclose(got, temporal_ensemble(chunks, -m), rtol=0, atol=1e-9):  # newest weighted 1
                hint = (
                    "the weights are reversed: ACT gives the oldest chunk (largest j) weight 1, each newer exp(-m) less"
                )
            return Verdict(False, f"not quite for N, T, k, F = {n, t, k, f}, m = {m}. Hint: {hint}", pts)
    return Verdict(True, f"correct: your ensemble equals the library's on {len(ENSEMBLE_CASES)} cases", pts)


def ensemble_beside(fn, case: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For a figure: (t index, the library's ensemble, yours) of ``ENSEMBLE_CASES[case]`` (world 0, feature 0)."""
    n, t, k, f, m = ENSEMBLE_CASES[case]
    chunks = _inputs(n, t, k, f)
    out = None if fn is None else fn(chunks.copy(), m)
    yours = np.full(t, np.nan) if out is None else np.asarray(out, dtype=float)[0, :, 0]
    return np.arange(t), temporal_ensemble(chunks, m)[0, :, 0], yours


# -- exercise 2: the chunk's error over its horizon ----------------------------------------------


@records("prediction")
def check_horizon(prediction, theta_rmse_first, theta_rmse_last) -> Verdict:
    """Exercise 2: the shipped ACT's theta error at the chunk's first step (20 ms ahead) and its last
    (k steps ahead) over the held-out trials [rad], and the prediction whether the last is
    "larger", "same" or "smaller" than the first (a tie: within two standard errors over blocks)."""
    pts = POINTS["horizon"]
    if (bad := prediction_verdict(prediction, CHOICES, "the last step's error against the first's", pts)) is not None:
        return bad
    first, last = finite_number(theta_rmse_first), finite_number(theta_rmse_last)
    if theta_rmse_first is None or theta_rmse_last is None:
        return not_done("compute theta_rmse_first and theta_rmse_last [rad]", pts)
    if first is None or last is None:
        return Verdict(False, "not quite: both errors must be finite numbers in rad", pts)
    k = held_out()[2].shape[2]
    (ref_first, b_first), (ref_last, b_last) = horizon_rmse(0), horizon_rmse(k - 1)
    errors = f"theta error {ref_first * 1e3:.1f} mrad 20 ms ahead, {ref_last * 1e3:.1f} mrad {k * 20} ms ahead"
    measured = Verdict(True, errors, pts)
    for name, got, ref, blocks, step in (
        ("first", first, ref_first, b_first, 0),
        ("last", last, ref_last, b_last, k - 1),
    ):
        if not _near(got, ref, blocks):
            hint = f"element {step} of the chunk made at tick t is the master at t + 1 + {step}; theta: features 0-2"
            if _near(got * 1e-3, ref, blocks):
                hint = "give it in rad, not mrad"
            elif step and _near(got, horizon_rmse(step - 1)[0], blocks):
                hint = f"that is element {step - 1}: the last of k = {k} is element {k - 1}"
            measured = Verdict(False, f"not quite: theta_rmse_{name} = {got:.5g} rad. Hint: {hint}", pts)
            break
    outcome = compare_within_spread(b_last, b_first, N_SE)
    return predicted_and_measured(
        measured,
        prediction == outcome,
        f"the last against the first: {outcome} (two standard errors over {len(b_first)} blocks)",
        "how far ahead can the slave's last 200 ms and the clock say where the master will be?",
    )


# -- exercise 3: the ensembling weight -----------------------------------------------------------


@records("prediction")
def check_ensemble_weight(prediction, theta_rmse_old) -> Verdict:
    """Exercise 3: the executed theta error over the held-out trials with m = ``M_OLD`` [rad], and the
    prediction whether it is "larger", "same" or "smaller" than with ACT's m = ``M_BASE``, a point each."""
    pts = POINTS["ensemble_weight"]
    what = f"the error with m = {M_OLD:g} against m = {M_BASE:g}"
    if (bad := prediction_verdict(prediction, CHOICES, what, pts)) is not None:
        return bad
    if theta_rmse_old is None:
        return not_done(f"compute theta_rmse_old [rad], the ensemble's error with m = {M_OLD:g}", pts)
    got = finite_number(theta_rmse_old)
    if got is None:
        return Verdict(False, f"not quite: theta_rmse_old must be a finite number in rad, got {theta_rmse_old!r}", pts)
    (ref, blocks), (base, b_base) = weight_rmse(M_OLD), weight_rmse(M_BASE)
    if not _near(got, ref, blocks):
        hint = "temporal_ensemble(chunks, 0.1), to rad by the master's normaliser, against the master a step later"
        if _near(got, base, b_base):
            hint = f"that is the error with m = {M_BASE:g}; the exercise asks for m = {M_OLD:g}"
        elif _near(got * 1e-3, ref, blocks):
            hint = "give it in rad, not mrad"
        measured = Verdict(False, f"not quite: theta_rmse_old = {got:.5g} rad. Hint: {hint}", pts)
    else:
        measured = Verdict(True, f"executed theta error {ref * 1e3:.2f} mrad with m = {M_OLD:g}", pts)
    outcome = compare_within_spread(blocks, b_base, N_SE)
    detail = f"{base * 1e3:.2f} mrad with m = {M_BASE:g}; two standard errors over {len(blocks)} blocks"
    hint = "a larger m trusts the oldest chunks, made up to 1 s before the step they predict"
    said = f"against m = {M_BASE:g} the error is " + ("the same" if outcome == "same" else outcome)
    return predicted_and_measured(measured, prediction == outcome, said, hint, detail)
