"""Sampling-period sweep: how well does a multi-rate LSTM write alone, per (theta, tau) hold period?

A *cell* is one pair (theta_period_s, tau_period_s): a ``MultiRateLSTM`` that holds the angle
and velocity for ``theta_period_s`` and the torque for ``tau_period_s`` (CONV is 20 ms / 20 ms,
PLT 400 ms / 20 ms, Sec. IV-D-2) is trained on ``demos_20ms`` and then writes alone at the
unlearned heights; its score is the strict letter score (``metrics.score_run``: each 15 s letter
on its own, every stroke, in order): per height the letters' mean F1 and the share of letters
that succeed, and their means over the heights. (Cells made before the strict score hold the
whole run's registered F1 and no ``score`` key; a rerun redoes them.) A cell is trained once per
seed in ``seeds`` (initial weights, mini-batches, encoder noise); every cell uses the same seeds,
so cells differ only in their periods, and the spread over seeds says how far one training run
can be trusted (notebook 06: a second seed of one recipe can land on the other side of the
threshold).

Cells run through an existing engine, never a home-made pool:

- ``backend="joblib"``: ``joblib.Parallel`` (loky processes) on this machine, ``n_jobs`` at once.
- ``backend="dask"``: a ``dask.distributed`` cluster. Pass a ``Client``, a scheduler address,
  or nothing (a ``LocalCluster`` of ``n_jobs`` one-thread workers is started and closed).
- ``backend="serial"``: one after the other in this process (debugging, notebooks).

Each cell runs with one torch thread, so the backends give the same numbers bit for bit.
Results go to ``out_dir/cell_<theta_ms>_<tau_ms>_seed<k>.json`` atomically as each cell finishes (the
process that called ``run_sweep`` writes them: Dask workers need no shared disk). A rerun skips
the cells already done with the same configuration (periods, heights, epochs, duration, seed,
model and training configs, dataset hash, control parameters), so an interrupted sweep resumes
and a grown grid only trains its new cells; a corrupted cell file is redone with a warning.
Ctrl-C stops the pool or cluster (the running cells are lost, the finished ones stay on disk) and
raises ``SweepInterrupted``; ``python -m lettersim study sweep`` then prints one line and exits 130.
``out_dir/summary.json`` holds the grid of *every* cell in ``out_dir`` made with this configuration
(heights, epochs, duration, dataset, control parameters), not only of the cells asked for now: a
run of one cell adds it to the grid, never shrinks the grid to it (a cell not yet run is null).
``load_sweep`` returns it as arrays for a heat map.

A real cluster::

    dask scheduler                                   # on host, listens on tcp://host:8786
    PYTHONPATH=/path/to/repo dask worker tcp://host:8786 --nworkers 8 --nthreads 1   # per node
    python -m lettersim study sweep --backend dask --scheduler tcp://host:8786 --out results/sweep

Workers need only the same lettersim, torch and dask versions importable: the dataset and the
identified control parameters are loaded once here and sent to them. Give each worker process
one thread (``--nthreads 1``): torch's thread settings are per process, and every cell already
uses two (its mini-batch is trained in ``TrainConfig.chunks`` = 2 parts at once).
"""

from __future__ import annotations

import json
import threading
import time
import warnings
from collections.abc import Iterator
from contextlib import closing, contextmanager
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
from tqdm import tqdm as tqdm_std  # tqdm.auto's classes inherit its lock
from tqdm.auto import tqdm

from lettersim._io import atomic_write_text, refuse_shipped, writable_dir
from lettersim.checks import check_range, check_size, period_steps
from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.experiments import train_and_write, write_and_score
from lettersim.identified import identified_or_nominal
from lettersim.models import Ensemble, MultiRateConfig, MultiRateLSTM, TrainConfig, config_key, fit
from lettersim.models.recipe import DATASET_NAME
from lettersim.params import INTERPOLATED_MM, LONG_PERIOD_S, MODEL_PERIOD_S, SUCCESS_F1
from lettersim.paths import data_path
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM

__all__ = [
    "BACKENDS",
    "SweepConfig",
    "SweepGrid",
    "SweepInterrupted",
    "cell_path",
    "load_sweep",
    "run_cell",
    "run_sweep",
]

BACKENDS = ("joblib", "dask", "serial")
MAX_PERIOD_S = 10.0  # not in the paper: longer holds than 10 s leave a 15 s letter almost open loop
MAX_ENSEMBLE = 16  # members of one cell's ensemble at most
SUMMARY_NAME = "summary.json"
SCORE = "strict"  # metrics.score_run: each letter on its own, every stroke, in order
LEGACY_SCORE = "whole-run registered F1 (before the strict score; not yet re-scored)"
# MultiRateConfig fields added after cells were made: left out of a cell's config while at their
# default, so that a cell made before them still matches (as models.config_key does for training)
LATER_MODEL_FIELDS = {k: getattr(MultiRateConfig(), k) for k in ("clock", "letter_s")}


def _distinct(name: str, values, item, what: str, example: str, unit: str = "") -> tuple:
    """A non-empty tuple of distinct ``item(f"{name}[i]", v)`` from a sequence, or a ValueError naming ``name``."""
    if isinstance(values, str | bytes) or not hasattr(values, "__iter__"):
        raise ValueError(f"{name} = {values!r} must be a sequence of {what}, e.g. {example}")
    out = tuple(item(f"{name}[{i}]", v) for i, v in enumerate(values))
    if not out:
        raise ValueError(f"{name} is empty; give at least one value{f' in {unit}' if unit else ''}, e.g. {example}")
    if len(set(out)) != len(out):
        raise ValueError(f"{name} = {out}{f' {unit}' if unit else ''} has repeated values; give each once")
    return out


def _floats(name: str, values, unit: str) -> tuple[float, ...]:
    """A non-empty tuple of distinct floats from a sequence, or a ValueError naming ``name``."""

    def number(label: str, v) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise ValueError(f"{label} = {v!r} must be a number in {unit}")
        return float(round(float(v), 9))  # 0.06000000000000001 (from 60 * 1e-3) -> 0.06

    return _distinct(name, values, number, f"numbers in {unit}", "(0.02, 0.4)", unit)


def _seeds(name: str, values) -> tuple[int, ...]:
    """A non-empty tuple of distinct whole-number seeds, or a ValueError naming ``name``."""

    def seed(label: str, v) -> int:
        check_size(label, v, 0, 2**63 - 1)
        return int(v)

    return _distinct(name, values, seed, "whole numbers", "(0, 1, 2)")


@dataclass(frozen=True)
class SweepConfig:
    """The grid of hold periods, where each cell's model writes, and how long it trains."""

    theta_periods_s: tuple[float, ...] = (
        MODEL_PERIOD_S,
        0.2,
        LONG_PERIOD_S,
    )  # theta (and dtheta) hold [s]: CONV's 20 ms .. PLT's 400 ms
    tau_periods_s: tuple[float, ...] = (MODEL_PERIOD_S, 0.1)  # tau_res hold [s]: Sec. IV-D-2 keeps force at 20 ms
    heights_mm: tuple[float, ...] = INTERPOLATED_MM  # the unlearned heights
    epochs: int = 2000  # Sec. IV-C: 2000 mini-batch updates
    duration_s: float = 45.0  # three 15 s letters, as in experiments.evaluate_model
    seeds: tuple[int, ...] = (0,)  # one training run per seed: weights, validation split, batches, noise
    clock: bool = False  # not in the paper: every cell's model also sees the time since the letter began
    # not in the paper: trainings per cell and seed, writing as one (models.Ensemble, the mean of their
    # outputs); seed k's members are trained with seeds k*ensemble ... k*ensemble + ensemble - 1, disjoint
    # as the protocol's ensembles (0-2, 3-5, ...). 1: one training, the seed's own
    ensemble: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.clock, bool):
            raise ValueError(f"clock = {self.clock!r} must be True or False")
        check_size("ensemble", self.ensemble, 1, MAX_ENSEMBLE)
        for name, unit in (("theta_periods_s", "s"), ("tau_periods_s", "s"), ("heights_mm", "mm")):
            object.__setattr__(self, name, _floats(name, getattr(self, name), unit))
        for name in ("theta_periods_s", "tau_periods_s"):
            for i, p in enumerate(getattr(self, name)):
                period_steps(f"{name}[{i}]", p, MODEL_PERIOD_S, MAX_PERIOD_S)
        for i, h in enumerate(self.heights_mm):
            check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
        check_size("epochs", self.epochs, 1, 10_000_000)
        if isinstance(self.duration_s, bool) or not isinstance(self.duration_s, int | float):
            raise ValueError(f"duration_s = {self.duration_s!r} must be a number in s; allowed: [0.02, 600] s")
        check_range("duration_s", self.duration_s, MODEL_PERIOD_S, 600.0, "s")
        object.__setattr__(self, "seeds", _seeds("seeds", self.seeds))

    def member_seeds(self, seed: int) -> tuple[int, ...]:
        """The training seeds of seed ``seed``'s models: (seed,) alone, or its ensemble's members."""
        if self.ensemble == 1:
            return (seed,)
        return tuple(range(seed * self.ensemble, (seed + 1) * self.ensemble))

    @property
    def cells(self) -> list[tuple[float, float, int]]:
        """Every (theta_period_s, tau_period_s, seed), theta-major: row i of the grid is theta_periods_s[i]."""
        return [(th, tau, k) for th in self.theta_periods_s for tau in self.tau_periods_s for k in self.seeds]


class SweepGrid(NamedTuple):
    """A sweep as arrays for a heat map: axes [s], the F1 averaged over heights and seeds, and per
    seed; NaN where a cell has not run. ``plotting.sweep_heatmap(*grid)`` draws it."""

    theta_periods_s: np.ndarray  # (n_theta,)
    tau_periods_s: np.ndarray  # (n_tau,)
    f1: np.ndarray  # (n_theta, n_tau): mean over heights and seeds
    f1_seeds: np.ndarray  # (n_theta, n_tau, n_seeds): mean over heights, per training seed


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during ``run_sweep``, after the workers were stopped: ``done`` of ``total`` cells are in ``out_dir``.

    A KeyboardInterrupt still (so whatever stops on Ctrl-C stops here too); a rerun resumes.
    """

    def __init__(self, done: int, total: int, out_dir: Path) -> None:
        super().__init__(f"interrupted: {done} cells done, run again to resume")
        self.done, self.total, self.out_dir = done, total, out_dir


def cell_path(out_dir: str | Path, theta_period_s: float, tau_period_s: float, seed: int = 0) -> Path:
    """``out_dir/cell_<theta_ms>_<tau_ms>_seed<k>.json``, e.g. cell_400_20_seed0.json for PLT."""
    return Path(out_dir) / f"cell_{round(theta_period_s * 1e3)}_{round(tau_period_s * 1e3)}_seed{seed}.json"


def _model_and_train_configs(cfg: SweepConfig, theta_period_s: float, tau_period_s: float, seed: int):
    theta, tau = theta_period_s, tau_period_s
    model_cfg = MultiRateConfig(theta_period_s=theta, dtheta_period_s=theta, tau_period_s=tau, clock=cfg.clock)
    return model_cfg, TrainConfig(epochs=cfg.epochs, seed=seed)


def run_cell(
    cfg: SweepConfig, theta_period_s: float, tau_period_s: float, dataset, control=None, seed: int = 0
) -> dict:
    """Train one multi-rate LSTM on ``dataset`` (20 ms) with ``seed`` and let it write alone at ``cfg.heights_mm``.

    control: (master, slave) ArmParams for the DOB/RFOB (default: the identified ones, as
    ``run_autonomous``). The seed sets the initial weights, the mini-batches, the input noise and
    the writing's sensor noise. With ``cfg.ensemble`` > 1 the cell trains ``cfg.member_seeds(seed)``
    one after the other and they write as one (``models.Ensemble``) with ``seed``'s sensor noise.
    Returns the periods [s], the seed, the per-height and mean F1, the wall times [s] (the members'
    trainings summed), the final training loss (the members' mean) and the model's name. Runs with
    the caller's torch threads.
    """
    model_cfg, train_cfg = _model_and_train_configs(cfg, theta_period_s, tau_period_s, seed)
    if cfg.ensemble == 1:
        model = MultiRateLSTM(model_cfg, seed=seed)
        done = train_and_write(model, dataset, train_cfg, cfg.heights_mm, cfg.duration_s, seed=seed, control=control)
        histories, runs, write_wall_s = [done.history], done.runs, done.write_wall_s
    else:
        members, histories = [], []
        for k in cfg.member_seeds(seed):
            member = MultiRateLSTM(model_cfg, seed=k)
            histories.append(fit(member, dataset, replace(train_cfg, seed=k)))
            members.append(member)
        model = Ensemble(members)
        _, runs, write_wall_s = write_and_score(model, cfg.heights_mm, cfg.duration_s, seed=seed, control=control)
    f1 = [run.f1_mean for run in runs]
    success = [run.success_rate for run in runs]
    return {
        "score": SCORE,
        "theta_period_s": theta_period_s,
        "tau_period_s": tau_period_s,
        "seed": seed,
        "heights_mm": list(cfg.heights_mm),
        "f1": f1,
        "f1_mean": float(np.mean(f1)),
        "success": success,
        "success_mean": float(np.mean(success)),
        "train_wall_s": round(float(sum(h.wall_s for h in histories)), 3),
        "eval_wall_s": round(write_wall_s, 3),
        "final_train_loss": float(np.mean([h.final_train_loss for h in histories])),
        "model": model.name,
        **({"member_seeds": list(cfg.member_seeds(seed))} if cfg.ensemble > 1 else {}),
    }


@contextmanager
def _one_torch_thread() -> Iterator[None]:
    saved = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(saved)


def _cell_task(cfg: SweepConfig, theta_period_s: float, tau_period_s: float, seed: int, dataset, control) -> dict:
    """What a worker runs: one cell with one torch thread (the same numbers on every backend)."""
    with _one_torch_thread():
        return run_cell(cfg, theta_period_s, tau_period_s, dataset, control, seed=seed)


def _worker_cell_task(*args) -> dict:
    """``_cell_task`` in a loky worker, with a thread lock for tqdm instead of its multiprocessing one.

    tqdm makes a process-shared semaphore on first use (even disabled); a worker killed on Ctrl-C
    cannot unregister it, and the resource tracker then warns of a leaked semaphore at exit.
    """
    if "_lock" not in vars(tqdm_std):
        tqdm_std.set_lock(threading.RLock())
    return _cell_task(*args)


def _cell_config(cfg: SweepConfig, cell: tuple[float, float, int], dataset_sha256: str, control) -> dict:
    """Everything a cell's numbers depend on, as JSON would give it back (tuples as lists)."""
    theta_period_s, tau_period_s, seed = cell
    model_cfg, train_cfg = _model_and_train_configs(cfg, theta_period_s, tau_period_s, seed)
    spec = {
        "theta_period_s": theta_period_s,
        "tau_period_s": tau_period_s,
        "heights_mm": cfg.heights_mm,
        "epochs": cfg.epochs,
        "duration_s": cfg.duration_s,
        "seed": seed,
        "model_config": {
            k: v for k, v in asdict(model_cfg).items() if not (k in LATER_MODEL_FIELDS and v == LATER_MODEL_FIELDS[k])
        },
        "train_config": config_key(train_cfg),  # fields added since a cell was made do not redo it
        "dataset_npz_sha256": dataset_sha256,
        "score": SCORE,
        "control_params": {"master": asdict(control[0]), "slave": asdict(control[1])},
    }
    if cfg.ensemble > 1:  # absent at 1, so that cells made before ensembles still match
        spec["ensemble"] = cfg.ensemble
    return json.loads(json.dumps(spec))


def _finished(path: Path, spec: dict) -> dict | None:
    """The cell's record if ``path`` holds a finished cell made with ``spec``; None (and why) otherwise."""
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text())
        if not isinstance(record, dict) or not isinstance(record.get("f1"), list) or "f1_mean" not in record:
            raise ValueError("not a cell record")
    except (ValueError, UnicodeDecodeError) as err:
        warnings.warn(f"{path} is corrupted ({err}); redoing the cell", stacklevel=3)
        return None
    if record.get("config") != spec:
        warnings.warn(f"{path} was made with another configuration; redoing the cell", stacklevel=3)
        return None
    return record


def _write_cell(out_dir: Path, record: dict, spec: dict) -> Path:
    path = cell_path(out_dir, *_key(record))
    return atomic_write_text(path, json.dumps({**record, "config": spec}, indent=1) + "\n")


def _key(record: dict) -> tuple[float, float, int]:
    return record["theta_period_s"], record["tau_period_s"], record["seed"]


def _run_joblib(todo, cfg, dataset, control, n_jobs) -> Iterator[dict]:
    from joblib import Parallel, delayed

    # On Ctrl-C (or an early close) joblib aborts: it shuts the loky pool down, killing the running cells
    # batch_size=1: one cell per task, so that joblib's automatic batching never makes a finished
    # cell wait for a batch-mate before it is written
    parallel = Parallel(n_jobs=n_jobs, backend="loky", return_as="generator_unordered", batch_size=1)
    yield from parallel(delayed(_worker_cell_task)(cfg, *cell, dataset, control) for cell in todo)


def _run_dask(todo, cfg, dataset, control, n_jobs, client) -> Iterator[dict]:
    from dask.distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    if client is None:
        own_cluster = LocalCluster(n_workers=n_jobs, threads_per_worker=1, dashboard_address=None)
        client = own_client = Client(own_cluster)
    elif isinstance(client, str):
        client = own_client = Client(client)
    elif not isinstance(client, Client):
        raise ValueError(f"client = {client!r} must be a dask.distributed.Client, a scheduler address or None")
    futures = []
    try:
        data = client.scatter(dataset, broadcast=True)  # one copy per worker, not one per task (8 MB)
        futures = [client.submit(_cell_task, cfg, *cell, data, control, pure=False) for cell in todo]
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.cancel([f for f in futures if not f.done()])
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def run_sweep(
    cfg: SweepConfig,
    out_dir: str | Path,
    backend: str = "joblib",
    n_jobs: int = 2,
    client=None,
    data: str | Path | None = None,
    progress: bool = True,
) -> dict:
    """Run every cell of ``cfg`` not already in ``out_dir``; write each cell, then ``summary.json``.

    backend: "joblib" (``n_jobs`` loky processes), "dask" (``client``: a Client, a scheduler
    address such as "tcp://host:8786", or None for a local cluster of ``n_jobs`` workers) or
    "serial". data: the folder holding ``demos_20ms`` (None: the shipped one). Returns the summary: the axes [s], the
    mean F1 over heights and seeds (n_theta, n_tau) and its spread over seeds, the mean F1 per
    seed (n_theta, n_tau, n_seeds), the per-height F1 (n_theta, n_tau, n_seeds, n_heights), the
    share of letters with F1 >= 0.8, the training wall times [s], which cells were computed and
    which skipped.
    """
    if not isinstance(cfg, SweepConfig):
        raise ValueError(f"cfg = {cfg!r} must be a SweepConfig")
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r} is not known; allowed: {', '.join(BACKENDS)}")
    check_size("n_jobs", n_jobs, 1, 4096)
    if client is not None and backend != "dask":
        raise ValueError(f"client = {client!r} applies to backend 'dask' only, not to {backend!r}")
    t0 = time.perf_counter()
    out_dir = writable_dir(out_dir)  # a read-only folder fails now, not after the first cell's training
    dataset_path = (Path(data) if data is not None else data_path("demos")) / DATASET_NAME
    dataset = Dataset.load(dataset_path)
    sha = file_sha256(dataset_path.with_suffix(".npz"))
    control = identified_or_nominal()
    specs = {cell: _cell_config(cfg, cell, sha, control) for cell in cfg.cells}
    records = {}
    for cell, spec in specs.items():
        record = _finished(cell_path(out_dir, *cell), spec)
        if record is not None:
            records[cell] = record
    todo = [cell for cell in cfg.cells if cell not in records]
    skipped = [cell_path("", *c).name for c in cfg.cells if c in records]
    refuse_shipped([out_dir / SUMMARY_NAME, *(cell_path(out_dir, *c) for c in todo)])  # before any training
    if not todo:
        results = (r for r in ())  # nothing to do: no pool, no cluster
    elif backend == "serial":
        results = (_cell_task(cfg, *cell, dataset, control) for cell in todo)
    elif backend == "joblib":
        results = _run_joblib(todo, cfg, dataset, control, n_jobs)
    else:
        results = _run_dask(todo, cfg, dataset, control, n_jobs, client)
    try:
        with closing(results), tqdm(total=len(todo), desc="sweep cells", unit="cell", disable=not progress) as bar:
            for record in results:  # as each cell finishes, in any order
                cell = _key(record)
                _write_cell(out_dir, record, specs[cell])  # atomic: Ctrl-C leaves the cell whole or absent
                records[cell] = record
                bar.update()
    except KeyboardInterrupt as err:  # closing() has stopped the pool or cluster by now
        raise SweepInterrupted(len(records), len(cfg.cells), out_dir) from err
    every = _folder_records(out_dir, cfg, sha, control) | records
    grid_cfg = replace(
        cfg,
        theta_periods_s=tuple(sorted({c[0] for c in every})),
        tau_periods_s=tuple(sorted({c[1] for c in every})),
        seeds=tuple(sorted({c[2] for c in every})),
    )
    summary = _summary(grid_cfg, every, backend, sha, dataset_path)
    summary["computed"] = [cell_path("", *c).name for c in todo]
    summary["skipped"] = skipped
    summary["wall_s"] = round(time.perf_counter() - t0, 2)
    atomic_write_text(out_dir / SUMMARY_NAME, json.dumps(summary, indent=1) + "\n")
    return summary


def _folder_records(out_dir: Path, cfg: SweepConfig, sha: str, control) -> dict:
    """Every cell file in ``out_dir`` made with ``cfg``'s heights, epochs and duration on dataset ``sha``
    with ``control``, whatever its periods and seed: {(theta_period_s, tau_period_s, seed): record}."""
    found = {}
    for path in sorted(out_dir.glob("cell_*_seed*.json")):
        try:
            record = json.loads(path.read_text())
            cell = (float(record["theta_period_s"]), float(record["tau_period_s"]), int(record["seed"]))
            spec = _cell_config(cfg, cell, sha, control)
        except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
            continue  # not a cell of this sweep (run_sweep warns about the ones it was asked for)
        if record.get("config") == spec and isinstance(record.get("f1"), list) and "f1_mean" in record:
            found[cell] = record
    return found


def _summary(cfg: SweepConfig, records: dict, backend: str, sha: str, dataset_path: Path) -> dict:
    """The grid of ``cfg``'s periods x seeds from ``records``; a cell with a seed not in them is None."""

    def grid(fn, per_seed: bool = False) -> list:
        def cell(th: float, tau: float):
            rs = [records.get((th, tau, k)) for k in cfg.seeds]
            if per_seed:
                return [None if r is None else fn(r) for r in rs]
            return None if None in rs else fn(rs)

        return [[cell(th, tau) for tau in cfg.tau_periods_s] for th in cfg.theta_periods_s]

    def success(rs: list) -> float:
        if all("success" in r for r in rs):  # strict: the share of letters that succeed
            return round(float(np.mean([r["success"] for r in rs])), 3)
        return round(float((np.array([r["f1"] for r in rs]) >= SUCCESS_F1).mean()), 3)  # before the strict score

    strict = all(r.get("score") == SCORE for r in records.values())

    return {
        "theta_periods_s": list(cfg.theta_periods_s),
        "tau_periods_s": list(cfg.tau_periods_s),
        "seeds": list(cfg.seeds),
        "heights_mm": list(cfg.heights_mm),
        "f1_mean": grid(lambda rs: float(np.mean([r["f1_mean"] for r in rs]))),  # (n_theta, n_tau)
        "f1_std": grid(lambda rs: float(np.std([r["f1_mean"] for r in rs]))),  # over seeds
        "f1_seeds": grid(lambda r: r["f1_mean"], per_seed=True),  # (n_theta, n_tau, n_seeds)
        "f1": grid(lambda r: r["f1"], per_seed=True),  # (n_theta, n_tau, n_seeds, n_heights)
        "score": SCORE if strict else LEGACY_SCORE,
        "success_f1": SUCCESS_F1,
        "success_rate": grid(success),  # strict: share of letters that succeed; before: of runs with F1 >= success_f1
        "train_wall_s": grid(lambda r: r["train_wall_s"], per_seed=True),
        "cells": grid(lambda r: cell_path("", *_key(r)).name, per_seed=True),
        "config": asdict(cfg),
        "dataset": {"path": str(dataset_path), "npz_sha256": sha},
        "backend": backend,
    }


def load_sweep(out_dir: str | Path) -> SweepGrid:
    """The sweep in ``out_dir`` as axes [s], mean F1 (n_theta, n_tau) and F1 per seed (n_theta, n_tau, n_seeds).

    Reads ``summary.json``; without one (a sweep still running or interrupted) assembles the
    grid from the cell files there, NaN where a cell is missing.
    """
    out_dir = Path(out_dir)
    summary = out_dir / SUMMARY_NAME
    if summary.exists():
        s = json.loads(summary.read_text())
        return SweepGrid(
            np.array(s["theta_periods_s"]),
            np.array(s["tau_periods_s"]),
            np.array(s["f1_mean"], float),
            np.array(s["f1_seeds"], float),
        )
    records, configs = [], set()
    for path in sorted(out_dir.glob("cell_*.json")):
        try:
            r = json.loads(path.read_text())
            cell_cfg = {k: v for k, v in r["config"].items() if k not in ("theta_period_s", "tau_period_s", "seed")}
            cell_cfg.pop("model_config")
            cell_cfg["train_config"].pop("seed")
            configs.add(json.dumps(cell_cfg, sort_keys=True))
            records.append((float(r["theta_period_s"]), float(r["tau_period_s"]), int(r["seed"]), float(r["f1_mean"])))
        except (ValueError, KeyError, TypeError, AttributeError, UnicodeDecodeError) as err:
            warnings.warn(f"{path} is corrupted ({err}); left out", stacklevel=2)
    if not records:
        raise FileNotFoundError(f"{out_dir} holds neither {SUMMARY_NAME} nor any cell_*.json: run run_sweep first")
    if len(configs) > 1:
        raise ValueError(f"the cell files in {out_dir} come from {len(configs)} different sweeps; rerun run_sweep")
    thetas = np.array(sorted({r[0] for r in records}))
    taus = np.array(sorted({r[1] for r in records}))
    seeds = sorted({r[2] for r in records})
    f1_seeds = np.full((len(thetas), len(taus), len(seeds)), np.nan)
    for th, tau, seed, value in records:
        f1_seeds[np.searchsorted(thetas, th), np.searchsorted(taus, tau), seeds.index(seed)] = value
    return SweepGrid(thetas, taus, f1_seeds.mean(axis=2), f1_seeds)  # NaN until every seed of a cell is done
