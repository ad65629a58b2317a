"""Experiments with the trained models writing alone: evaluation over heights and seeds.

One world per (height, seed); the seed sets the encoder noise and a small random offset of
the start pose (±2 mm), so that seeds are real repetitions. A run lasts 45 s: three 15 s letters,
as long as the demonstrations' trials, meant to land in the same place. Each letter is judged on
its own by the strict score (``metrics.score_run``: registered within the operator's own range,
precision by covered cells, every stroke covered, the strokes in Fig. 9's order); a letter is a
success when it meets all of ``metrics.Criteria`` (F1 >= ``SUCCESS_F1`` among them; the 45
human letters all do), and a height's success rate is the share of its letters that succeed.

- ``train_and_write``: train one model, let it write alone at some heights, judge each run
  (``write_and_score``: the writing and the judging of a trained model or ensemble).
- ``height_sweep``: models x heights x seeds, one batch per model.
- ``height_change``: the paper's Fig. 11, the paper moved mid-letter, measured against the same
  run without the move.
"""

from __future__ import annotations

import time
import warnings
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path

import numpy as np

from lettersim.autonomy import run_autonomous, run_without_diverged
from lettersim.checks import check_range, check_size
from lettersim.data.dataset import file_sha256
from lettersim.machine import in_worker_processes
from lettersim.metrics import (
    Criteria,
    check_ink,
    check_strokes,
    letter_score,
    n_strokes,
    registered_letter_score,
    score_run,
    share_outside,
    writing_force,
)
from lettersim.models import Ensemble, SeqModel, fit, load_checkpoint
from lettersim.operator.letters import LETTER_A
from lettersim.operator.teleop import start_pose
from lettersim.params import MODEL_PERIOD_S, SUCCESS_F1, TRAINED_HEIGHTS_MM, DeviceConfig, Gains, Timing
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM

__all__ = [
    "SUCCESS_F1",
    "HeightChange",
    "ScoredFile",
    "TrialScore",
    "Written",
    "check_evaluation",
    "evaluate_model",
    "evaluate_models",
    "height_change",
    "height_change_once",
    "height_changes_at_once",
    "height_sweep",
    "load_scored",
    "score_files",
    "start_jitter_mm",
    "start_pose",
    "summarise",
    "table_markdown",
    "train_and_write",
    "world_ids",
    "write_and_score",
]


_LETTER_KEYS = ("success", "f1", "stroke_coverage", "order", "reasons")  # what TrialScore.letters keeps of each


@dataclass(frozen=True)
class TrialScore:
    """One run scored: the strict per-letter figures (means over its letters) and the older ones."""

    model: str
    height_mm: float
    seed: int
    f1: float  # strict: mean over the run's letters of each letter's registered F1
    coverage: float  # strict, mean over letters
    precision: float  # strict (covered cells), mean over letters
    letters_ok: int  # letters that succeed (metrics.Criteria)
    n_letters: int
    f1_whole: float  # the whole run's ink as one letter, registered, by samples (the score before Trust)
    f1_unregistered: float  # the same against the canonical A as it stands
    force_mean_n: float
    strokes: int
    theta_outside: float = 0.0  # share of ticks with a slave angle outside the training range (+-5 %)
    letters: tuple = ()  # per letter: success, f1, stroke_coverage, order, reasons
    diverged_at_s: float | None = None  # the model drove the slave loop unstable then: the run stopped

    @property
    def success_rate(self) -> float:
        """The share of this run's letters that succeed."""
        return self.letters_ok / self.n_letters


@dataclass(frozen=True, eq=False)
class Written:
    """One model trained, then writing alone: one Trial and its strict score per paper height."""

    model: object  # the trained models.SeqModel
    history: object  # models.History of its training
    trials: list  # autonomy.Trial per height
    runs: list  # metrics.RunScore per height (metrics.score_run: every letter of the run judged)
    write_wall_s: float  # wall time of the writing and the scoring [s]


def train_and_write(
    model,
    dataset,
    train_cfg,
    heights_mm,
    duration_s: float = 45.0,
    *,
    seed: int = 0,
    control=None,
    progress: bool = False,
    on_trained: Callable | None = None,
) -> Written:
    """Train ``model`` on ``dataset`` (``fit``), then let it write alone at ``heights_mm`` (``write_and_score``).

    ``model`` may also be a list of models (one model, other seeds) with a list of ``train_cfg``, one each:
    each is trained, then they write as one (``models.Ensemble``), and ``history`` is the list of theirs.
    progress: bars for training and writing. on_trained(model, history): called between training
    and writing (a panel's progress line).
    """
    if isinstance(model, list | tuple):
        history = [fit(m, dataset, c, progress=progress) for m, c in zip(model, train_cfg, strict=True)]
        model = Ensemble(model)
    else:
        history = fit(model, dataset, train_cfg, progress=progress)
    if on_trained is not None:
        on_trained(model, history)
    trials, runs, wall_s = write_and_score(model, heights_mm, duration_s, seed=seed, control=control, progress=progress)
    return Written(model, history, trials, runs, wall_s)


def write_and_score(
    model, heights_mm, duration_s: float = 45.0, *, seed: int = 0, control=None, progress: bool = False
) -> tuple[list, list, float]:
    """Let a trained model (a ``SeqModel`` or an ``Ensemble``) write alone at ``heights_mm``; judge each run.

    The writing starts where the demonstrations start (``run_autonomous``'s default pose, over the
    letter A's first stroke) with ``seed``'s sensor noise; each run is judged by the strict score,
    ``metrics.score_run``, against the letter A. control: (master, slave) ArmParams for the DOB/RFOB
    (default: the identified ones). Returns (autonomy.Trial per height,
    metrics.RunScore per height, the wall time of writing and scoring [s]).
    """
    t0 = time.perf_counter()
    master, slave = control if control is not None else (None, None)
    trials = run_autonomous(
        model.stepper(),
        heights_mm,
        duration_s,
        seed=seed,
        control_master=master,
        control_slave=slave,
        progress=progress,
    )
    runs = [score_run(tr.ink_xy_mm, tr.ink_t_s, tr.reference_strokes_mm, duration_s) for tr in trials]
    return trials, runs, time.perf_counter() - t0


def check_evaluation(heights_mm, seeds: int, duration_s: float, timing: Timing = Timing()) -> None:
    """Raise ``ValueError`` on a bad argument of ``evaluate_model`` before any folder or simulation."""
    for i, h in enumerate(float(h) for h in np.atleast_1d(heights_mm)):
        check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise ValueError(f"seeds = {seeds!r} must be an integer >= 1")
    check_range("duration_s", duration_s, timing.model_period_s, 600.0, "s")  # as run_autonomous


def evaluate_model(
    model_path,
    heights_mm,
    seeds: int = 5,
    duration_s: float = 45.0,
    save_trials: str | Path | None = None,
    progress: bool = True,
    return_trials: bool = False,
    *,
    gains: Gains = Gains(),
    timing: Timing = Timing(),
    device: DeviceConfig | str = DeviceConfig(),
    first_seed: int = 0,
    whole_run: bool = True,
    nthread: int | None = None,
):
    """Let a checkpoint (a path, a trained model or a models.Ensemble) write alone at every height x seed
    (one batch); score each letter.

    The evaluation seeds are ``first_seed`` .. ``first_seed + seeds - 1`` (each sets the encoder noise
    and the start pose's offset); a choice made on some seeds is checked on others by another range.

    gains, timing: the slave controller's (Table I's cut-offs, the 1 kHz control period) and the
    model's period (20 ms), as ``run_autonomous`` takes them; the defaults are the paper's.
    device: the simulated hardware (``DeviceConfig`` or a preset's name; ``run_autonomous``).
    whole_run: also the older whole-run scores (``TrialScore.f1_whole``, ``f1_unregistered``; one more
    registration per run, about as long as the strict score's); False leaves them NaN, for callers that
    read the strict score only (the protocol, the checkpoint selection).
    nthread: MuJoCo's threads for the batch (None: ``sim.world.batch_threads``, the idle CPUs; a
    worker process of a parallel evaluation takes 1). The letters do not depend on it.
    Returns the scores, or (scores, trials) with ``return_trials``. Where the model drives the slave
    loop unstable (``ControlDiverged``, ``SimulationDiverged``), that run stops: its letters fail,
    its score says when (``diverged_at_s``), its trial is None, and a warning names it.
    """
    check_evaluation(heights_mm, seeds, duration_s, timing)
    heights = [float(h) for h in np.atleast_1d(heights_mm)]
    check_size("first_seed", first_seed, 0, 2**31 - 1)
    model = model_path if isinstance(model_path, SeqModel | Ensemble) else load_checkpoint(model_path).model
    name = model.name if hasattr(model, "name") else Path(model_path).stem
    grid_h = np.repeat(heights, seeds)
    grid_s = np.tile(first_seed + np.arange(seeds), len(heights))
    theta0 = start_pose(grid_h, jitter_mm=start_jitter_mm(grid_s))

    # A model can drive the slave loop unstable in a world: that run stops there, its letters fail,
    # and the batch is run again without it (a world's run is the same in any batch).
    def run(alive: list[int]) -> list:
        return run_autonomous(
            model.stepper(),
            grid_h[alive],
            duration_s,
            theta0=theta0[alive],
            reference_strokes_mm=LETTER_A.strokes_mm,
            seed=0,
            world_ids=world_ids(grid_h[alive], grid_s[alive]),
            gains=gains,
            timing=timing,
            progress=progress,
            device=device,
            nthread=nthread,
        )

    def warn(i: int, t_s: float) -> None:
        warnings.warn(
            f"{name}: the slave loop diverged at {grid_h[i]:g} mm, evaluation seed {grid_s[i]}, t = {t_s:.2f} s"
            " (the model's command drove it unstable); that run's letters count as failed",
            stacklevel=4,
        )

    trials, diverged = run_without_diverged(run, len(grid_h), warn)
    lo, hi = theta_range(model)
    scores = [
        _diverged_score(str(name), h, s, diverged[i], duration_s)
        if i in diverged
        else score_trial(trials[i], str(name), s, lo, hi, whole_run=whole_run)
        for i, (h, s) in enumerate(zip(grid_h, grid_s, strict=True))
    ]
    if save_trials is not None:
        for i, tr in trials.items():
            tr.save(Path(save_trials) / f"{name}_{scores[i].height_mm:g}mm_seed{scores[i].seed}")
    if return_trials:
        return scores, [trials.get(i) for i in range(len(grid_h))]  # None where the loop diverged
    return scores


def _diverged_score(model: str, height_mm: float, seed: int, t_s: float, duration_s: float) -> TrialScore:
    """A run stopped at ``t_s`` because the slave loop diverged: every letter it was to write fails."""
    run = score_run(np.empty((0, 2)), np.empty(0), LETTER_A.strokes_mm, duration_s)
    why = f"the slave loop diverged at t = {t_s:.2f} s"
    letters = tuple({k: d[k] for k in _LETTER_KEYS} | {"reasons": [why]} for d in (v.to_dict() for v in run.letters))
    return TrialScore(
        model, float(height_mm), int(seed), 0.0, 0.0, 0.0, 0, run.n_letters, 0.0, 0.0, 0.0, 0, 0.0, letters, float(t_s)
    )


def start_jitter_mm(seeds) -> np.ndarray:
    """The start pose's offset (N, 3) [mm, the arm's x forward, y left, z 0] of each evaluation seed:
    uniform in +-2 mm, the same for a seed at every height and in any batch."""
    return np.stack([np.random.default_rng([int(s), 99]).uniform(-2.0, 2.0, 3) * [1, 1, 0] for s in seeds])


def world_ids(heights_mm, seeds) -> list[int]:
    """One encoder-noise stream per (height, seed), whatever else shares the batch: a run's
    result is then the same alone as beside any other heights (``run_autonomous``)."""
    return [int(round(float(h) * 1000)) * 10_000 + int(k) for h, k in zip(heights_mm, seeds, strict=True)]


def theta_range(model) -> tuple[np.ndarray, np.ndarray]:
    """The slave angles' (3,) min and max [rad] in the model's training data (its normaliser)."""
    norm = model.normaliser
    mm = norm["x"] if "x" in norm else norm["x_low"]  # MD: the low band of theta is theta, slowly
    return np.asarray(mm.lo[:3]), np.asarray(mm.hi[:3])


def score_trial(
    trial,
    model: str,
    seed: int,
    theta_lo=None,
    theta_hi=None,
    criteria: Criteria = Criteria(),
    *,
    whole_run: bool = True,
) -> TrialScore:
    """The strict per-letter score, the older whole-run scores, writing force and strokes of one
    autonomous run; with the training range of the angles, the share of ticks outside it by more
    than 5 %. ``whole_run=False``: the whole-run scores are left NaN (not computed)."""
    dt = float(trial.t_s[1] - trial.t_s[0]) if len(trial.t_s) > 1 else MODEL_PERIOD_S
    run = score_run(trial.ink_xy_mm, trial.ink_t_s, trial.reference_strokes_mm, len(trial.t_s) * dt, criteria)
    f1_whole = f1_raw = float("nan")
    if whole_run:
        f1_whole = registered_letter_score(trial.ink_xy_mm, trial.reference_strokes_mm)[0].f1
        f1_raw = letter_score(trial.ink_xy_mm, trial.reference_strokes_mm).f1
    edge = min(0.1, 0.25 * len(trial.t_s) * dt)
    force = writing_force(trial.contact_force_n, dt, window_s=MODEL_PERIOD_S, edge_s=edge)
    letters = tuple({k: d[k] for k in _LETTER_KEYS} for d in (v.to_dict() for v in run.letters))
    return TrialScore(
        model,
        float(trial.paper_height_mm),
        int(seed),
        run.f1_mean,
        float(np.mean([v.coverage for v in run.letters])),
        float(np.mean([v.precision for v in run.letters])),
        run.n_success,
        run.n_letters,
        f1_whole,
        f1_raw,
        force.mean_n,
        _strokes(trial),
        _outside(trial.slave[:, :3], theta_lo, theta_hi),
        letters,
    )


SCORE_KEYS = ("ink_xy_mm", "ink_t_s", "reference_strokes_mm")
MAX_RUN_S = 600.0  # the longest run the protocol writes (Protocol.duration_s): later ink times are not seconds
_NPZ_EXPECTED = (
    "expected an .npz archive of a saved trial (Trial.save, or numpy.savez with " + ", ".join(SCORE_KEYS) + ")"
)


@dataclass(frozen=True, eq=False)
class ScoredFile:
    """What the strict score reads from one saved trial: ink [mm], its times [s], the letter [mm], the run [s]."""

    ink_xy_mm: np.ndarray  # (K, 2)
    ink_t_s: np.ndarray  # (K,)
    reference_strokes_mm: np.ndarray  # (S, 2, 2)
    duration_s: float | None  # None: as far as the ink's last time reaches


def _numeric(f: Path, z, key: str) -> np.ndarray:
    """Array ``key`` of the open archive ``z`` as floats; ``ValueError`` naming the file and what is wrong."""
    try:
        x = z[key]
    except ValueError as err:  # numpy refuses an object array without allow_pickle, which is never given
        raise ValueError(f"{f}: {key} holds pickled Python objects; expected a numeric array") from err
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        raise ValueError(
            f"{f}: {key} cannot be read, the archive is truncated or damaged ({err}); save it again"
        ) from err
    if x.dtype.kind not in "biuf":
        raise ValueError(f"{f}: {key} holds {x.dtype} values; expected a numeric array")
    return x.astype(float)


def load_scored(path: str | Path) -> ScoredFile:
    """Read one saved trial for the strict score, or raise ``ValueError``: ``PATH: what is wrong; what is expected``.

    Refused: a file that is no .npz archive (a .npy array, text), a truncated or damaged archive,
    pickled objects (never loaded), a missing array, a wrong shape, NaN or infinite values, a
    ``duration_s`` that is not one positive number, ``t_s`` that is not 1-D; ink times that look like
    milliseconds (beyond the run's end, or more letters than a run holds) and ink that looks like cm
    (a tenth of the letter's size in both x and y).
    """
    f = Path(path)
    try:
        with open(f, "rb") as fh:
            head = fh.read(6)
    except OSError as err:
        raise ValueError(f"{f}: cannot be read ({err.strerror or err}); {_NPZ_EXPECTED}") from err
    if head == b"\x93NUMPY":
        raise ValueError(f"{f}: a single .npy array, not an .npz archive; {_NPZ_EXPECTED}")
    if not zipfile.is_zipfile(f):
        what = "a truncated or damaged zip archive" if head.startswith(b"PK") else "not a zip archive"
        raise ValueError(f"{f}: {what}; {_NPZ_EXPECTED}")
    try:
        with np.load(f, allow_pickle=False) as z:
            missing = [k for k in SCORE_KEYS if k not in z.files]
            if missing:
                raise ValueError(f"{f}: lacks {', '.join(missing)}; a scored file holds {', '.join(SCORE_KEYS)}")
            arrays = {k: _numeric(f, z, k) for k in (*SCORE_KEYS, "duration_s", "t_s") if k in z.files}
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        raise ValueError(f"{f}: a truncated or damaged zip archive ({err}); {_NPZ_EXPECTED}") from err
    try:
        ink, t = check_ink(arrays["ink_xy_mm"], arrays["ink_t_s"])
        strokes = check_strokes(arrays["reference_strokes_mm"], "reference_strokes_mm")
    except ValueError as err:
        raise ValueError(f"{f}: {err}") from err
    duration = None
    ticks = arrays.get("t_s")
    if ticks is not None and (ticks.ndim != 1 or not np.isfinite(ticks).all()):
        raise ValueError(f"{f}: t_s has shape {ticks.shape}; expected (T,): the finite model ticks in s")
    if "duration_s" in arrays:
        d = arrays["duration_s"]
        if d.shape != () or not np.isfinite(d) or d <= 0:
            raise ValueError(
                f"{f}: duration_s is {d.tolist()!r} (shape {d.shape}); expected one positive run length in s"
            )
        duration = float(d)
    elif ticks is not None and len(ticks) > 1:
        duration = len(ticks) * float(ticks[1] - ticks[0])
    _check_units(f, ink, t, strokes, duration)
    return ScoredFile(ink, t, strokes, duration)


def _check_units(f: Path, ink: np.ndarray, t: np.ndarray, strokes: np.ndarray, duration: float | None) -> None:
    """ms for s and cm for mm: each gives a plausible-looking but wrong score, so each is refused."""
    last = float(t.max()) if len(t) else 0.0
    end = MAX_RUN_S if duration is None else duration + 1.0  # a second of slack past the run's end
    if last > end:
        where = "more letters than a run holds" if duration is None else f"beyond the run's {duration:g} s"
        raise ValueError(f"{f}: ink_t_s reaches {last:g}, {where}: times look like ms; give s")
    if len(ink) > 1:
        ratio = np.ptp(ink, axis=0) / np.maximum(np.ptp(strokes.reshape(-1, 2), axis=0), 1e-9)
        if (ratio > 0.07).all() and (ratio < 0.14).all():
            raise ValueError(
                f"{f}: the ink spans {np.ptp(ink, axis=0).max():.3g} mm, a tenth of the letter's "
                f"{np.ptp(strokes.reshape(-1, 2), axis=0).max():.3g} mm: units look like cm; give mm"
            )


def score_files(path: str | Path, criteria: Criteria = Criteria()) -> dict:
    """The strict score of saved runs: one ``.npz`` or every ``.npz`` in a folder (sorted by name).

    A file needs ``ink_xy_mm`` (K, 2) [mm], ``ink_t_s`` (K,) [s from the run's start] and
    ``reference_strokes_mm`` (S, 2, 2) [mm]; the run's length comes from ``duration_s`` or the
    20 ms ticks ``t_s`` if present (a ``Trial.save`` file has them), else from the ink's last time.
    Each is read by ``load_scored``: a bad file is a ``ValueError`` naming it and what is wrong.
    Returns {"files": [{file, success_rate, n_letters, f1_mean, letters: [...]}, ...],
    "success_rate": over all letters}.
    """
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.npz"))
        if not files:
            raise ValueError(f"{path} holds no .npz files to score")
    elif path.exists():
        files = [path]
    else:
        raise ValueError(f"{path} does not exist: give a saved trial (.npz) or a folder of them")
    records, ok, total = [], 0, 0
    for f in files:
        got = load_scored(f)
        try:
            run = score_run(got.ink_xy_mm, got.ink_t_s, got.reference_strokes_mm, got.duration_s, criteria)
        except ValueError as err:
            raise ValueError(f"{f}: {err}") from err
        records.append({"file": str(f), **run.to_dict()})
        ok, total = ok + run.n_success, total + run.n_letters
    return {"files": records, "success_rate": round(ok / total, 4), "n_letters": total}


def _strokes(trial) -> int:
    """Pen-downs of at least 0.1 s from the 1 kHz ink (the 20 ms force samples alias the pen's
    ~150 Hz micro-bounce into false lifts)."""
    ms = np.round(np.asarray(trial.ink_t_s) * 1e3).astype(int)
    f = np.zeros(int(round(trial.t_s[-1] * 1e3)) + 21 if len(trial.t_s) else 1)
    f[ms[ms < len(f)]] = np.asarray(trial.ink_force_n)[ms < len(f)]
    return n_strokes(f, 1e-3, window_s=MODEL_PERIOD_S)


def _outside(theta: np.ndarray, lo, hi) -> float:
    return 0.0 if lo is None or hi is None else share_outside(theta, lo, hi)


def summarise(scores: list[TrialScore]) -> dict:
    """Per height: the letters' strict F1 mean and its std over runs, the success rate (the share
    of all letters that succeed), the same by the score before Trust (the whole run's registered
    F1 >= SUCCESS_F1: ``*_whole``), mean writing force."""
    out = {}
    for h in sorted({s.height_mm for s in scores}):
        rows = [s for s in scores if s.height_mm == h]
        f1 = np.array([r.f1 for r in rows])
        whole = np.array([r.f1_whole for r in rows])
        out[f"{h:g}"] = {
            "f1_mean": round(float(f1.mean()), 4),
            "f1_std": round(float(f1.std()), 4),
            "success_rate": round(sum(r.letters_ok for r in rows) / sum(r.n_letters for r in rows), 3),
            "letters": sum(r.n_letters for r in rows),
            "f1_whole_mean": round(float(whole.mean()), 4),
            "success_rate_whole": round(float((whole >= SUCCESS_F1).mean()), 3),
            "force_mean_n": round(float(np.mean([r.force_mean_n for r in rows])), 3),
            "theta_outside": round(float(np.mean([r.theta_outside for r in rows])), 3),
            "trials": [asdict(r) for r in rows],
        }
    return out


def height_sweep(
    models: dict[str, str | Path],
    heights_mm=(10, 25, 40, 55, 70, 85, 100),
    seeds: int = 5,
    duration_s: float = 45.0,
    progress: bool = True,
    jobs: int = 1,
) -> tuple[dict[str, dict], dict[str, list]]:
    """Every model (name -> checkpoint) at every height x seed: (summaries, trials) per model name.

    ``jobs``: models evaluated at once in that many worker processes (``evaluate_models``)."""
    runs = evaluate_models(models, heights_mm, seeds, duration_s, progress=progress, jobs=jobs)
    return {name: summarise(scores) for name, (scores, _) in runs.items()}, {n: t for n, (_, t) in runs.items()}


def evaluate_models(
    models: dict[str, str | Path],
    heights_mm,
    seeds: int = 5,
    duration_s: float = 45.0,
    progress: bool = True,
    jobs: int = 1,
) -> dict[str, tuple[list[TrialScore], list]]:
    """``evaluate_model`` of every model (name -> checkpoint) with its trials: {name: (scores, trials)}.

    ``jobs`` > 1: the models in that many worker processes (joblib's loky), each with one torch
    thread and one MuJoCo batch thread, as the processes are the parallelism; the scores and trials
    are the same as one at a time, bit for bit (a world's run is a function of its own seeds).
    """
    if not models:
        raise ValueError("models is empty: give {name: checkpoint path}")
    check_size("jobs", jobs, 1, 256)
    check_evaluation(heights_mm, seeds, duration_s)
    if jobs == 1 or len(models) == 1:
        return {
            name: evaluate_model(path, heights_mm, seeds, duration_s, progress=progress, return_trials=True)
            for name, path in models.items()
        }
    calls = [
        partial(evaluate_model, path, heights_mm, seeds, duration_s, progress=False, return_trials=True)
        for path in models.values()
    ]
    return dict(zip(models, in_worker_processes(calls, jobs), strict=True))


def table_markdown(summaries: dict[str, dict], f1: bool = True) -> str:
    """Models x heights: F1 mean ± std and success rate, as a Markdown table (trained heights marked).

    f1=False: the success rates alone. They are what a run on another CPU gives again: the closed
    loop amplifies the last bits in which CPUs differ (NumPy's and oneDNN's kernels), which moves a
    run's F1 by about 0.01 but leaves a letter's verdict where it is unless it lies at the threshold.
    """
    heights = sorted({float(h) for s in summaries.values() for h in s}, key=float)
    head = " | ".join(f"{h:g} mm{' (trained)' if h in TRAINED_HEIGHTS_MM else ''}" for h in heights)
    lines = [f"| model | {head} |", "|---" * (len(heights) + 1) + "|"]
    for name, s in summaries.items():
        cells = []
        for h in heights:
            row = s.get(f"{h:g}")
            if row is None:
                cells.append("–")
            else:
                rate = f"{row['success_rate']:.0%}"
                cells.append(f"{row['f1_mean']:.2f} ± {row['f1_std']:.2f} ({rate})" if f1 else rate)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True, eq=False)
class HeightChange:
    """The paper moved from ``from_mm`` to ``to_mm`` at ``at_s``: the run and the same run unmoved.

    Per seed (arrays (seeds,)), over the ``window_s`` after the change and only at the ticks when
    *both* runs have the pen on the paper (> 0.3 N): the mean difference (moved - unmoved) of the
    slave's theta2 [rad] and tau_res2 [N m], and how long that was [s]; and the mean pen force
    [N] of each run over its own writing ticks in the window. ``tau2_writing_nm``: the unmoved
    run's mean |tau_res2| while writing, for scale.
    """

    from_mm: float
    to_mm: float
    at_s: float
    window_s: float
    moved: list  # Trials
    unmoved: list
    dtheta2_rad: np.ndarray
    dtau2_nm: np.ndarray
    both_writing_s: np.ndarray
    force_moved_n: np.ndarray
    force_unmoved_n: np.ndarray
    tau2_writing_nm: np.ndarray

    def to_dict(self) -> dict:
        """Means and spreads over the seeds whose two runs wrote together for at least 0.2 s."""
        ok = self.both_writing_s >= 0.2

        def stat(x: np.ndarray) -> dict:
            x = x[ok]
            if not len(x):
                return {"mean": None, "std": None}
            return {"mean": round(float(np.mean(x)), 4), "std": round(float(np.std(x)), 4)}

        return {
            "from_mm": self.from_mm,
            "to_mm": self.to_mm,
            "at_s": self.at_s,
            "window_s": self.window_s,
            "seeds": len(self.moved),
            "seeds_writing_in_both": int(ok.sum()),
            "dtheta2_rad": stat(self.dtheta2_rad),
            "dtau2_nm": stat(self.dtau2_nm),
            "both_writing_s": stat(self.both_writing_s),
            "force_moved_n": stat(self.force_moved_n),
            "force_unmoved_n": stat(self.force_unmoved_n),
            "tau2_writing_nm": stat(self.tau2_writing_nm),
        }


def height_change(
    model_path: str | Path,
    from_mm: float = 55.0,
    to_mm: float = 40.0,
    at_s: float = 7.0,
    seeds: int = 5,
    duration_s: float = 15.0,
    window_s: float = 4.0,
    progress: bool = True,
    nthread: int | None = None,
) -> HeightChange:
    """Fig. 11: write at ``from_mm``, move the paper to ``to_mm`` at ``at_s``; compare with no move.

    Both runs share the seed (encoder noise and start offset), so until ``at_s`` they are the
    same run; after it, their difference is the model's answer to the move. nthread: MuJoCo's batch
    threads (None: the idle CPUs; the runs do not depend on it).
    """
    for name, v in (("from_mm", from_mm), ("to_mm", to_mm)):
        check_range(name, v, *PAPER_HEIGHT_RANGE_MM, "mm")
    check_range("window_s", window_s, 0.1, 30.0, "s")
    check_range("at_s", at_s, 0.5, duration_s - window_s, "s")
    if not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise ValueError(f"seeds = {seeds!r} must be an integer >= 1")
    ckpt = load_checkpoint(model_path)
    heights = np.full(seeds, float(from_mm))
    jitter = np.stack([np.random.default_rng([int(s), 99]).uniform(-2.0, 2.0, 3) * [1, 1, 0] for s in range(seeds)])
    kw = dict(theta0=start_pose(heights, jitter_mm=jitter), reference_strokes_mm=LETTER_A.strokes_mm, seed=0)
    kw["world_ids"] = world_ids(heights, range(seeds))
    kw["nthread"] = nthread
    moved = run_autonomous(
        ckpt.model.stepper(), heights, duration_s, height_change=(at_s, to_mm), progress=progress, **kw
    )
    unmoved = run_autonomous(ckpt.model.stepper(), heights, duration_s, progress=progress, **kw)
    t = moved[0].t_s
    dt = float(t[1] - t[0])
    after = (t >= at_s) & (t < at_s + window_s)
    rows = []
    for m, u in zip(moved, unmoved, strict=True):
        wm, wu = m.contact_force_n > 0.3, u.contact_force_n > 0.3
        both = after & wm & wu
        n = int(both.sum())
        rows.append(
            (
                float(np.mean(m.slave[both, 1] - u.slave[both, 1])) if n else 0.0,
                float(np.mean(m.slave[both, 7] - u.slave[both, 7])) if n else 0.0,
                n * dt,
                float(m.contact_force_n[after & wm].mean()) if (after & wm).any() else 0.0,
                float(u.contact_force_n[after & wu].mean()) if (after & wu).any() else 0.0,
                float(np.abs(u.slave[wu, 7]).mean()) if wu.any() else 0.0,
            )
        )
    cols = [np.array(c) for c in zip(*rows, strict=True)]
    return HeightChange(float(from_mm), float(to_mm), float(at_s), float(window_s), moved, unmoved, *cols)


_HEIGHT_CHANGES: dict = {}  # (checkpoint sha256, seeds) -> HeightChange, for this process


def height_change_once(model_path: str | Path, seeds: int, progress: bool = False) -> HeightChange:
    """``height_change`` with its defaults (55 -> 40 mm at 7 s) and ``seeds`` evaluation seeds, run once
    per process for the same checkpoint bytes and ``seeds``: a run is a function of those alone, so the
    studies that read the same checkpoint's height change (claim C5, the benchmark) share its runs."""
    key = (file_sha256(Path(model_path)), int(seeds))
    if key not in _HEIGHT_CHANGES:
        _HEIGHT_CHANGES[key] = height_change(model_path, seeds=seeds, progress=progress)
    return _HEIGHT_CHANGES[key]


def height_changes_at_once(model_paths, seeds: int, jobs: int = 1) -> None:
    """Run ``height_change_once`` of every checkpoint not yet run in this process, ``jobs`` at a time in
    worker processes (one torch and one MuJoCo thread each); later ``height_change_once`` calls read them.
    The runs are the same as in this process, bit for bit (a run is a function of the checkpoint and the seeds)."""
    check_size("jobs", jobs, 1, 256)
    todo = {}
    for p in model_paths:
        key = (file_sha256(Path(p)), int(seeds))
        if key not in _HEIGHT_CHANGES:
            todo.setdefault(key, Path(p))
    if jobs == 1 or len(todo) < 2:
        return
    calls = [partial(height_change, p, seeds=seeds, progress=False) for p in todo.values()]
    _HEIGHT_CHANGES.update(zip(todo, in_worker_processes(calls, jobs), strict=True))
