"""the protocol: every comparison of models over training seeds x evaluation seeds.

One training run is one draw of the weights; a model's success at a height is a claim about
the recipe only when it holds over several of them. So:

- ``train_seeds``: each model trained once per training seed (the recipe of ``TrainConfig``,
  changed only in its seed), written to ``results/models/seeds/{model}_seed{k}.pt`` (+ ``.json``;
  the shipped ones are ``data/models/seeds/``), resumably (a checkpoint whose summary shows the
  same recipe and dataset is kept).
- ``evaluate_seeds``: each of those checkpoints writes alone at every height x evaluation seed
  (``experiments.evaluate_model``, one batch per checkpoint); each checkpoint's letters are
  cached under its own hash, so an interrupted run resumes and a new height is the only work.
- ``ProtocolResult``: per model and height the letters that succeed, pooled over training seeds
  with a Wilson 95 % interval and per training seed (``metrics.success_rate``); ``compare`` tests a
  difference between two models on their per-training-seed rates (``metrics.permutation_test``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from lettersim._io import atomic_write_text, refuse_shipped, writable_dir
from lettersim.checks import check_range, check_size
from lettersim.data.dataset import file_sha256
from lettersim.experiments import evaluate_model
from lettersim.machine import in_worker_processes
from lettersim.metrics import SuccessRate, permutation_test, success_rate
from lettersim.models import MODELS, Ensemble, TrainConfig, build_model, config_key, load_checkpoint
from lettersim.models.recipe import DATASET_NAME, train_and_save
from lettersim.params import ABOVE_MM, DEVICE_PRESETS, INTERPOLATED_MM
from lettersim.paths import data_dir, data_path
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM

__all__ = [
    "FAST_PROTOCOL",
    "PROTOCOL_HEIGHTS_MM",
    "TRAINING_SEEDS",
    "Protocol",
    "ProtocolResult",
    "ensembles",
    "evaluate_seeds",
    "pooled_stored",
    "seed_checkpoint",
    "seed_checkpoints",
    "seed_config",
    "store_letters",
    "train_seeds",
    "unit_training",
]

TRAINING_SEEDS = (0, 1, 2, 3, 4)  # at least five training seeds per model: one training is one draw of the weights
PROTOCOL_HEIGHTS_MM = (10.0, 25.0, 40.0, 55.0, 70.0, 85.0, 100.0)  # Figs. 8 and 10: trained, between, above
SEEDS_FOLDER = ("models", "seeds")
# CI's sizes: the unlearned heights and 100 mm, one evaluation seed, one letter
FAST_PROTOCOL = {"heights_mm": (*INTERPOLATED_MM, ABOVE_MM), "eval_seeds": 1, "duration_s": 15.0}


def seed_checkpoint(model: str, seed: int, folder: str | Path | None = None) -> Path:
    """Where training seed ``seed`` of ``model`` lives in ``folder`` (default: the shipped ``data/models/seeds/``,
    read by ``seed_checkpoints``; ``train_seeds`` writes under ``results/`` unless told)."""
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not one of {', '.join(MODELS)}")
    check_size("seed", seed, 0, 2**31 - 1)
    base = Path(folder) if folder is not None else data_dir().joinpath(*SEEDS_FOLDER)
    return base / f"{model}_seed{seed}.pt"


def seed_checkpoints(models: Sequence[str] = ("conv", "md", "plt"), seeds=TRAINING_SEEDS, folder=None) -> dict:
    """{model: [checkpoint per training seed]}, each checked to exist (the error names the command)."""
    out = {}
    for m in models:
        paths = [seed_checkpoint(m, s, folder) for s in seeds]
        missing = [p for p in paths if not p.exists()]
        if missing:
            raise FileNotFoundError(
                f"{len(missing)} of {len(paths)} training seeds of {m} are missing (first: {missing[0]}); make them "
                f"with `python -m lettersim train --models {m} --seeds {' '.join(map(str, seeds))} "
                f"--out {missing[0].parent}`"
            )
        out[m] = paths
    return out


def _same_recipe(summary_path: Path, cfg: TrainConfig, dataset_sha: str, base: TrainConfig, select=None) -> bool:
    """Whether the summary there shows a training with ``cfg`` on the dataset ``dataset_sha`` (and,
    with ``select``, its weights chosen by that ``Selection``; without, the last weights kept).

    Summaries written before they recorded the whole ``train_config`` show epochs, seed and input
    noise only; they were trained with the model's recipe (``base``) otherwise.
    """
    try:
        info = json.loads(summary_path.read_text())
    except (OSError, ValueError):
        return False
    if info.get("dataset", {}).get("npz_sha256") != dataset_sha:
        return False
    chosen = info.get("selected")
    if (select is None) != (chosen is None):
        return False
    if select is not None and {k: chosen.get(k) for k in select.key()} != select.key():
        return False
    if "train_config" in info:
        return info["train_config"] == config_key(cfg)
    shown = {"epochs": info.get("epochs"), "seed": info.get("seed"), "input_noise": info.get("input_noise")}
    try:
        return config_key(cfg) == config_key(replace(base, **shown))
    except (TypeError, ValueError):  # a summary with missing or bad figures
        return False


def _base_config(model: str, seed: int, epochs: int | None, input_noise: float | None) -> TrainConfig:
    changes = build_model(model).train_config_changes() | {"seed": int(seed)}  # ACT's window, AR's epochs: as train
    changes |= {"epochs": epochs} if epochs is not None else {}
    changes |= {"input_noise": input_noise} if input_noise is not None else {}
    return TrainConfig(**changes)


def seed_config(
    model: str, seed: int, epochs: int | None = None, input_noise: float | None = None, recipe: dict | None = None
) -> TrainConfig:
    """The training configuration ``train_seeds`` uses for training seed ``seed`` of ``model``."""
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not one of {', '.join(MODELS)}")
    return replace(_base_config(model, seed, epochs, input_noise), **(recipe or {}))


def train_seeds(
    models: Sequence[str] = ("conv", "md", "plt"),
    seeds: Sequence[int] = TRAINING_SEEDS,
    out: str | Path | None = None,
    data: str | Path | None = None,
    epochs: int | None = None,
    input_noise: float | None = None,
    progress: bool = True,
    recipe: dict | None = None,
    select=None,
) -> list[dict]:
    """Train every model once per seed into ``out`` (default ``results/models/seeds/``); return the summaries.

    select: a ``studies.selection.Selection`` to choose each training's weights by rollouts (None: the last).

    recipe: other ``TrainConfig`` fields to change (a candidate recipe). A checkpoint
    already there whose summary shows the same training configuration and dataset is kept (its
    summary returned with ``"kept": True``): an interrupted run resumes.
    """
    for m in models:
        if m not in MODELS:
            raise ValueError(f"model = {m!r} is not one of {', '.join(MODELS)}")
    if not seeds:
        raise ValueError("seeds is empty: give at least one training seed, e.g. 0 1 2 3 4")
    out = Path(out) if out is not None else Path("results").joinpath(*SEEDS_FOLDER)
    data = Path(data) if data is not None else data_path("demos")
    sha = file_sha256((data / DATASET_NAME).with_suffix(".npz"))
    jobs = []  # (model, seed, checkpoint, kept): planned before any training
    for m, s in ((m, int(s)) for m in models for s in seeds):
        path = seed_checkpoint(m, s, out)
        base = _base_config(m, s, epochs, input_noise)
        cfg = replace(base, **(recipe or {}))
        jobs.append((m, s, path, path.exists() and _same_recipe(path.with_suffix(".json"), cfg, sha, base, select)))
    refuse_shipped(f for _, _, path, kept in jobs if not kept for f in (path, path.with_suffix(".json")))
    writable_dir(out)
    summaries = []
    for m, s, path, kept in tqdm(jobs, desc="training seeds", disable=not progress):
        if kept:
            summaries.append(json.loads(path.with_suffix(".json").read_text()) | {"kept": True})
            continue
        summaries.append(
            train_and_save(m, data, path, epochs, s, input_noise, progress=False, recipe=recipe, select=select)
        )
    return summaries


def pooled_stored(rows: dict, heights_mm: Sequence[float]) -> SuccessRate:
    """Letters that succeed over ``heights_mm``, pooled and per training seed, from one model's entry
    of a stored ``ProtocolResult.to_dict()["models"]`` (each seed's counts summed over the heights;
    ``KeyError`` where a height was not evaluated)."""
    cells = [rows[f"{h:g}"]["per_training_seed"] for h in heights_mm]
    return success_rate(
        [(sum(c[k]["successes"] for c in cells), sum(c[k]["n"] for c in cells)) for k in range(len(cells[0]))]
    )


@dataclass(frozen=True)
class Protocol:
    """How each checkpoint is evaluated: heights x evaluation seeds, runs of ``duration_s``."""

    heights_mm: tuple = PROTOCOL_HEIGHTS_MM
    eval_seeds: int = 5  # at least five evaluation seeds (encoder noise, start offset)
    duration_s: float = 45.0  # three 15 s letters, as long as a demonstration trial
    device: str = "ideal"  # the simulated hardware that writes: a name of params.DEVICE_PRESETS

    def __post_init__(self) -> None:
        object.__setattr__(self, "heights_mm", tuple(float(h) for h in self.heights_mm))
        if self.device not in DEVICE_PRESETS:
            raise ValueError(f"device = {self.device!r} is not a device preset; allowed: {', '.join(DEVICE_PRESETS)}")
        if not self.heights_mm:
            raise ValueError("heights_mm is empty: give at least one paper height in mm")
        for i, h in enumerate(self.heights_mm):
            check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
        check_size("eval_seeds", self.eval_seeds, 1, 1000)
        check_range("duration_s", self.duration_s, 1.0, 600.0, "s")

    @classmethod
    def sized(cls, fast: bool) -> Protocol:
        """The protocol a study runs: the full one, or with ``fast`` CI's sizes (``FAST_PROTOCOL``)."""
        return cls(**FAST_PROTOCOL) if fast else cls()


def ensembles(paths: Sequence[str | Path], size: int, cyclic: bool = False) -> list[tuple[Path, ...]]:
    """Ensembles of ``size`` of ``paths``, each one "training seed" of the protocol.

    Disjoint (default): paths 0 .. size - 1, then size .. 2 size - 1, ...: independent draws, as the
    protocol's training seeds are (``len(paths)`` a multiple of ``size``). ``cyclic``: ensemble i holds
    paths i .. i + size - 1 (mod n), n ensembles from n trainings; they share members, so their spread
    over ensembles understates a fresh draw's.
    """
    paths = [Path(p) for p in paths]
    if len(paths) < 2:
        raise ValueError(f"an ensemble needs at least 2 training seeds; got {len(paths)}")
    check_size("size", size, 2, len(paths))
    if not cyclic:
        if len(paths) % size:
            raise ValueError(
                f"{len(paths)} training seeds do not split into ensembles of size = {size}; give a multiple of {size}"
            )
        return [tuple(paths[i : i + size]) for i in range(0, len(paths), size)]
    if size == len(paths):
        return [tuple(paths)]
    return [tuple(paths[(i + j) % len(paths)] for j in range(size)) for i in range(len(paths))]


def _unit_label(unit: Path | tuple[Path, ...]) -> str:
    """A checkpoint's path, or an ensemble's members joined by " + "."""
    return " + ".join(map(str, unit)) if isinstance(unit, tuple) else str(unit)


def _cached(unit: Path | tuple[Path, ...], protocol: Protocol, cache: Path | None) -> tuple:
    """(cache file or None, its key, {height: letters} stored under that key, diverged runs) of one unit."""
    if isinstance(unit, tuple):
        sha = hashlib.sha256(" ".join(file_sha256(p) for p in unit).encode()).hexdigest()
        stem = "ensemble_" + "+".join(p.stem for p in unit)
    else:
        sha, stem = file_sha256(unit), unit.stem
    key = {"checkpoint_sha256": sha, "eval_seeds": protocol.eval_seeds, "duration_s": protocol.duration_s}
    if protocol.device != "ideal":  # the ideal device's key as before, so caches made before stay valid
        key["device"] = protocol.device
    file = cache / f"{stem}.json" if cache is not None else None
    stored, diverged = {}, {}
    if file is not None and file.exists():
        try:
            got = json.loads(file.read_text())
            if got.get("key") == key:
                stored, diverged = got["heights"], got.get("diverged")
        except (OSError, ValueError, KeyError):
            stored, diverged = {}, {}
    return file, key, stored, diverged


def _has_work(unit: Path | tuple[Path, ...], protocol: Protocol, cache: Path | None) -> bool:
    stored = _cached(unit, protocol, cache)[2]
    return any(f"{h:g}" not in stored for h in protocol.heights_mm)


def _put(stored: dict, diverged: dict | None, scores, heights_mm) -> None:
    """The letters of ``scores`` (TrialScores) at ``heights_mm`` into ``stored`` (and their diverged runs)."""
    for h in heights_mm:
        rows = sorted((s for s in scores if s.height_mm == h), key=lambda s: s.seed)
        stored[f"{h:g}"] = [[s.letters_ok, s.n_letters, round(float(s.f1), 4)] for s in rows]
        runs = [[s.seed, round(s.diverged_at_s, 3)] for s in rows if s.diverged_at_s is not None]
        if runs and diverged is not None:
            diverged[f"{h:g}"] = runs


def _write_cached(file: Path, unit, key: dict, stored: dict, diverged: dict | None) -> None:
    got = {"checkpoint": _unit_label(unit), "key": key, "heights": stored}
    atomic_write_text(file, json.dumps(got | ({} if diverged is None else {"diverged": diverged})) + "\n")


def store_letters(unit: str | Path, protocol: Protocol, scores, cache: str | Path, duration_s: float) -> list[float]:
    """Put a checkpoint's letters that were scored elsewhere into the protocol's cache, so that
    ``evaluate_seeds`` does not write them again; returns the heights stored [mm].

    ``scores``: ``experiments.evaluate_model``'s TrialScores of ``unit`` (the same checkpoint bytes)
    for runs of ``duration_s`` on the ideal device, evaluation seeds from 0. Only the protocol's
    heights where the scores hold exactly its evaluation seeds 0 .. eval_seeds - 1 are stored; other
    sizes store nothing (the protocol's letters are a function of the checkpoint, the height, the
    seed and the run's length alone, so these are the letters it would write itself).
    """
    if duration_s != protocol.duration_s or protocol.device != "ideal":
        return []
    want = list(range(protocol.eval_seeds))
    heights = [h for h in protocol.heights_mm if sorted(s.seed for s in scores if s.height_mm == h) == want]
    if not heights:
        return []
    file, key, stored, diverged = _cached(Path(unit), protocol, writable_dir(cache))
    _put(stored, diverged, scores, heights)
    _write_cached(file, Path(unit), key, stored, diverged)
    return heights


def _evaluate_one(
    unit: Path | tuple[Path, ...], protocol: Protocol, cache: Path | None, nthread: int | None = None
) -> tuple[dict, dict | None]:
    """{height: [(letters_ok, n_letters, f1) per eval seed]} of one checkpoint (or an ensemble of
    checkpoints, a tuple), from the cache if it has them, and the runs whose slave loop diverged,
    {height: [[eval seed, t_s], ...]} (None: a cache made before they were kept holds some of the heights)."""
    file, key, stored, diverged = _cached(unit, protocol, cache)
    todo = [h for h in protocol.heights_mm if f"{h:g}" not in stored]
    if todo:
        strict_only = {"whole_run": False}  # the cache keeps nothing of the whole-run scores
        model = Ensemble.load(unit) if isinstance(unit, tuple) else unit  # loaded only when there is work
        scores = evaluate_model(
            model,
            todo,
            protocol.eval_seeds,
            protocol.duration_s,
            progress=False,
            device=protocol.device,
            nthread=nthread,
            **strict_only,
        )
        _put(stored, diverged, scores, todo)
        if file is not None:
            _write_cached(file, unit, key, stored, diverged)
    heights = [f"{h:g}" for h in protocol.heights_mm]
    return {h: stored[f"{h:g}"] for h in protocol.heights_mm}, (
        None if diverged is None else {h: diverged[h] for h in heights if h in diverged}
    )


@dataclass(frozen=True, eq=False)
class ProtocolResult:
    """Letters per model, height and training seed: ``letters[model][height]`` is a list over
    training seeds of lists over evaluation seeds of (letters_ok, n_letters, f1)."""

    protocol: Protocol
    checkpoints: dict  # model -> [path (or tuple of paths: an ensemble) per training seed]
    letters: dict = field(repr=False)
    # model -> per training seed the runs whose slave loop diverged, {height "40": [[eval seed, t_s]]}
    # (their letters fail; None where an older cache did not keep them)
    diverged: dict = field(default_factory=dict, repr=False)
    # model -> per training seed {"updates", "windows", "wall_s"} of its training (unit_training)
    training: dict = field(default_factory=dict, repr=False)

    def rate(self, model: str, height_mm: float) -> SuccessRate:
        """Letters that succeed at ``height_mm``, pooled over the training seeds and per seed."""
        rows = self._rows(model, height_mm)
        return success_rate([(sum(r[0] for r in seed), sum(r[1] for r in seed)) for seed in rows])

    def pooled(self, model: str, heights_mm: Sequence[float]) -> SuccessRate:
        """Letters that succeed over all of ``heights_mm``, pooled and per training seed (each seed's
        letters at those heights summed)."""
        if not len(heights_mm):
            raise ValueError("heights_mm is empty: give at least one evaluated height [mm]")
        per = [self.rate(model, h).per_seed for h in heights_mm]
        return success_rate([(sum(p[k][0] for p in per), sum(p[k][1] for p in per)) for k in range(len(per[0]))])

    def f1(self, model: str, height_mm: float) -> np.ndarray:
        """The mean letter F1 per training seed, (n_training_seeds,)."""
        return np.array([np.mean([r[2] for r in seed]) for seed in self._rows(model, height_mm)])

    def seed_rates(self, model: str, height_mm: float) -> np.ndarray:
        """Success rate per training seed, (n_training_seeds,)."""
        return np.array([p[2] for p in self.rate(model, height_mm).per_seed])

    def compare(self, a: str, b: str, height_mm: float) -> float:
        """p-value (two-sided) that ``a`` and ``b`` succeed equally often at ``height_mm``,
        their training seeds the units (``metrics.permutation_test``)."""
        return permutation_test(self.seed_rates(a, height_mm), self.seed_rates(b, height_mm))

    def _rows(self, model: str, height_mm: float) -> list:
        if model not in self.letters:
            raise KeyError(f"model {model!r} was not evaluated; evaluated: {', '.join(self.letters)}")
        key = float(height_mm)
        if key not in self.letters[model]:
            raise KeyError(f"height {height_mm} mm was not evaluated; evaluated: {list(self.protocol.heights_mm)} mm")
        return self.letters[model][key]

    def to_dict(self) -> dict:
        return {
            "protocol": asdict(self.protocol),
            "n_training_seeds": {m: len(p) for m, p in self.checkpoints.items()},
            "checkpoints": {m: [_unit_label(p) for p in ps] for m, ps in self.checkpoints.items()},
            **({"training": self.training} if self.training else {}),
            "models": {
                m: {
                    f"{h:g}": self.rate(m, h).to_dict() | {"f1_per_training_seed": np.round(self.f1(m, h), 4).tolist()}
                    for h in self.protocol.heights_mm
                }
                for m in self.letters
            },
        }


def evaluate_seeds(
    checkpoints: Mapping[str, Sequence],
    protocol: Protocol = Protocol(),
    cache: str | Path | None = None,
    progress: bool = True,
    jobs: int = 1,
) -> ProtocolResult:
    """Every checkpoint (model -> one per training seed) at every height x evaluation seed.

    A training seed may also be a tuple of checkpoints: their ``models.Ensemble`` writes
    (``ensembles`` makes them). cache: a folder for each checkpoint's letters (keyed by the
    checkpoint's hash, or its members', and the protocol), so that a rerun only evaluates what is
    new. About 50 s per checkpoint for the full protocol (7 heights x 5 seeds x 45 s) on one core.
    ``jobs``: checkpoints evaluated at once in that many worker processes (joblib's loky), each
    with one torch thread; the letters are the same as with ``jobs=1``, bit for bit.
    """
    if not checkpoints:
        raise ValueError("checkpoints is empty: give {model: [checkpoint per training seed]}")
    check_size("jobs", jobs, 1, 256)
    cache = writable_dir(cache) if cache is not None else None
    units = {m: [tuple(map(Path, u)) if isinstance(u, tuple) else Path(u) for u in us] for m, us in checkpoints.items()}
    todo = [(m, u) for m, us in units.items() for u in us]
    for m, u in todo:
        for p in u if isinstance(u, tuple) else (u,):
            if not p.exists():
                raise FileNotFoundError(f"{p} does not exist (a training seed of {m})")
    done = {}
    pending = [(m, u) for m, u in todo if _has_work(u, protocol, cache)] if jobs > 1 else []
    if len(pending) > 1:
        got = in_worker_processes([partial(_evaluate_one, u, protocol, cache) for _, u in pending], jobs)
        bar = tqdm(got, total=len(pending), desc=f"evaluating training seeds ({jobs} at once)", disable=not progress)
        done.update(zip(pending, bar, strict=True))
    for m, u in tqdm([j for j in todo if j not in done], desc="evaluating training seeds", disable=not progress):
        done[(m, u)] = _evaluate_one(u, protocol, cache)
    letters = {m: {h: [done[(m, u)][0][h] for u in us] for h in protocol.heights_mm} for m, us in units.items()}
    diverged = {m: [done[(m, u)][1] for u in us] for m, us in units.items()}
    training = {m: [unit_training(u) for u in us] for m, us in units.items()}
    return ProtocolResult(protocol, units, letters, diverged, training)


def unit_training(unit: Path | tuple[Path, ...]) -> dict | None:
    """What a unit's training cost, from its checkpoints: {"updates": mini-batch updates, "windows": windows x
    samples of an update, "wall_s": seconds as measured where it was trained}, an ensemble's members summed
    (their windows joined by "/" where they differ); None if a member holds no history or recipe."""
    updates, wall_s, windows = 0, 0.0, []
    for path in unit if isinstance(unit, tuple) else (unit,):
        ck = load_checkpoint(path)
        if ck.history is None or ck.train_config is None:
            return None
        updates, wall_s = updates + len(ck.history.train_loss), wall_s + ck.history.wall_s
        windows.append(f"{ck.train_config.batch_windows}x{ck.train_config.window_len}")
    return {"updates": updates, "windows": "/".join(dict.fromkeys(windows)), "wall_s": round(wall_s, 1)}
