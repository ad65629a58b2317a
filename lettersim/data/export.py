"""Export a Dataset to the LeRobot dataset format v3.0, for tools outside lettersim.

The layout is LeRobot's (``CODEBASE_VERSION = "v3.0"``, huggingface/lerobot
``src/lerobot/datasets/utils.py``)::

    OUT/meta/info.json                               fps, features (dtype, shape, names), path templates
    OUT/meta/stats.json                              min, max, mean, std, count, q01..q99 per feature
    OUT/meta/tasks.parquet                           task_index, indexed by the task's text
    OUT/meta/episodes/chunk-000/file-000.parquet     one row per episode: length, tasks, frame range, stats
    OUT/data/chunk-000/file-000.parquet              one row per frame, every episode

One demonstration is one episode, one sample (every ``period_s``) one frame, so ``fps`` is
``1 / period_s`` (50 for the shipped 20 ms dataset). Features, float32 as LeRobot stores them:

- ``observation.state`` (9): the slave's θ [rad], θ̇ [rad/s], τ^res [N m], what the models read
  (names such as ``theta_s1_rad``, ``dtheta_s1_rad_s``, ``tau_res_s1_nm`` carry the units);
- ``action`` (9): the master's θ, θ̇, τ^res, what the models predict;
- ``observation.paper_height`` (1) [mm], ``observation.pen_position`` (2) [mm on the paper],
  ``observation.pen_force`` (1) [N] (the true pen force; evaluation only, as in ``Demo``);

plus LeRobot's own ``timestamp`` [s], ``frame_index``, ``episode_index``, ``index``, ``task_index``.
Needs ``pyarrow`` (``pip install lettersim[export]``); LeRobot itself is not needed.
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from lettersim._io import NotWritableError
from lettersim.data.dataset import Dataset

__all__ = ["CODEBASE_VERSION", "LEROBOT_FEATURES", "TASK", "export_lerobot"]

CODEBASE_VERSION = "v3.0"
TASK = "write the letter A on the paper"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)  # LeRobot's DEFAULT_QUANTILES


def _joint_names(arm: str) -> list[str]:
    units = {"theta": "rad", "dtheta": "rad_s", "tau_res": "nm"}
    return [f"{q}_{arm}{j}_{unit}" for q, unit in units.items() for j in (1, 2, 3)]


# feature -> (Demo channels concatenated in order, names with units)
LEROBOT_FEATURES = {
    "observation.state": (("theta_s", "dtheta_s", "tau_res_s"), _joint_names("s")),
    "action": (("theta_m", "dtheta_m", "tau_res_m"), _joint_names("m")),
    "observation.paper_height": (("paper_height_mm",), ["height_mm"]),
    "observation.pen_position": (("pen_xy_mm",), ["x_mm", "y_mm"]),
    "observation.pen_force": (("f_contact_n",), ["force_n"]),
}
_INDEX_FEATURES = {  # LeRobot's DEFAULT_FEATURES
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as err:
        raise ImportError("the LeRobot export writes parquet: pip install pyarrow (or lettersim[export])") from err
    return pa, pq


def _frames(dataset: Dataset) -> dict[str, np.ndarray]:
    """Every column of the data table, episodes one after another: (n_frames, dim) or (n_frames,)."""
    cols: dict[str, list[np.ndarray]] = {name: [] for name in (*LEROBOT_FEATURES, *_INDEX_FEATURES)}
    start = 0
    for ep, demo in enumerate(dataset):
        n = len(demo)
        for name, (channels, _) in LEROBOT_FEATURES.items():
            parts = []
            for ch in channels:
                a = np.full(n, demo.paper_height_mm) if ch == "paper_height_mm" else np.asarray(getattr(demo, ch))
                parts.append(a.reshape(n, -1))
            cols[name].append(np.concatenate(parts, axis=1).astype(np.float32))
        k = np.arange(n)
        cols["timestamp"].append((k * demo.period_s).astype(np.float32))
        cols["frame_index"].append(k)
        cols["episode_index"].append(np.full(n, ep))
        cols["index"].append(start + k)
        cols["task_index"].append(np.zeros(n, dtype=np.int64))
        start += n
    return {name: np.concatenate(parts).astype(_INDEX_FEATURES.get(name, "float32")) for name, parts in cols.items()}


def _stats(x: np.ndarray) -> dict[str, list]:
    """LeRobot's per-feature statistics over frames (axis 0), each a list of the feature's length."""
    x2 = x.reshape(len(x), -1).astype(np.float64)
    out = {
        "min": x2.min(0),
        "max": x2.max(0),
        "mean": x2.mean(0),
        "std": x2.std(0),
        "count": np.array([len(x2)]),
    }
    for q in QUANTILES:
        out[f"q{round(q * 100):02d}"] = np.quantile(x2, q, axis=0)
    return {k: v.tolist() for k, v in out.items()}


def _column(pa, x: np.ndarray):
    if x.ndim == 1 or x.shape[1] == 1:  # LeRobot stores a feature of shape (1,) as a plain value
        return pa.array(x.reshape(-1))
    flat = pa.array(x.reshape(-1))
    return pa.FixedSizeListArray.from_arrays(flat, x.shape[1])  # LeRobot: Sequence(length=dim)


def _info(dataset: Dataset, fps: int, n_frames: int) -> dict:
    features = {}
    for name, (_, names) in LEROBOT_FEATURES.items():
        features[name] = {"dtype": "float32", "shape": [len(names)], "names": names}
    for name, dtype in _INDEX_FEATURES.items():
        features[name] = {"dtype": dtype, "shape": [1], "names": None}
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "lettersim_touch_pair",
        "total_episodes": len(dataset),
        "total_frames": n_frames,
        "total_tasks": 1,
        "chunks_size": 1000,  # LeRobot's defaults: files per chunk, MB per file
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": fps,
        "splits": {"train": f"0:{len(dataset)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features,
    }


def _tasks_table(pa):
    """``meta/tasks.parquet`` as pandas writes LeRobot's DataFrame({"task_index"}, index=tasks)."""
    pandas_meta = {
        "index_columns": ["__index_level_0__"],
        "column_indexes": [],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64"},
            {"name": None, "field_name": "__index_level_0__", "pandas_type": "unicode", "numpy_type": "object"},
        ],
    }
    for col in pandas_meta["columns"]:
        col["metadata"] = None
    table = pa.table({"task_index": pa.array([0], pa.int64()), "__index_level_0__": pa.array([TASK], pa.string())})
    return table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)})


def export_lerobot(dataset: Dataset, out_dir: str | Path) -> Path:
    """Write ``dataset`` to ``out_dir`` in the LeRobot v3.0 layout (see the module docstring); return it.

    ``out_dir`` must be empty or absent. Everything is written into a temporary folder beside it,
    renamed onto ``out_dir`` when complete: an export stopped by Ctrl-C or SIGTERM leaves nothing, one
    killed outright leaves its temporary folder, which the next export to ``out_dir`` removes.
    Raises ``ValueError`` when 1 / period_s is not a whole number of frames per second (LeRobot
    stores fps as an integer).
    """
    pa, pq = _pyarrow()
    out = Path(out_dir)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"{out} is {'a file' if out.is_file() else 'not empty'}: export into a new folder")
    fps = round(1.0 / dataset.period_s)
    if abs(fps * dataset.period_s - 1.0) > 1e-9:
        raise ValueError(f"period_s = {dataset.period_s} s is not 1/fps for a whole fps; resample the dataset first")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(out)
        tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.{os.getpid()}.", suffix=".tmp"))
    except OSError as err:
        raise NotWritableError(err.errno, err.strerror or str(err), str(out)) from err
    try:
        with _terminate_as_exit():
            _write_lerobot(pa, pq, dataset, fps, tmp)
            tmp.chmod(0o755)  # mkdtemp makes it private; the export is for reading
            os.replace(tmp, out)  # onto an empty folder too: the export appears whole or not at all
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _remove_stale(out: Path) -> None:
    """Remove the temporary folders beside ``out`` left by exports whose process is gone (SIGKILL,
    power loss): each is named ``.<out>.<pid>.<random>.tmp``; one of a live process stays."""
    for tmp in out.parent.glob(f".{glob.escape(out.name)}.*.tmp"):
        pid = tmp.name[len(out.name) + 2 :].split(".")[0]
        if tmp.is_dir() and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(tmp, ignore_errors=True)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextmanager
def _terminate_as_exit() -> Iterator[None]:
    """Inside it SIGTERM raises ``SystemExit(143)``, so the temporary folder is removed as on Ctrl-C
    (main thread only: elsewhere signals cannot be handled)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise SystemExit(128 + signal.SIGTERM)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _write_lerobot(pa, pq, dataset: Dataset, fps: int, out: Path) -> None:
    """Every file of the LeRobot layout into the (new, empty) folder ``out``."""
    frames = _frames(dataset)
    n_frames = len(frames["index"])
    data_file = out / DATA_PATH.format(chunk_index=0, file_index=0)
    data_file.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table({name: _column(pa, x) for name, x in frames.items()}), data_file, compression="snappy")

    episodes: dict[str, list] = {
        "episode_index": [],
        "tasks": [],
        "length": [],
        "data/chunk_index": [],
        "data/file_index": [],
        "dataset_from_index": [],
        "dataset_to_index": [],
        "meta/episodes/chunk_index": [],
        "meta/episodes/file_index": [],
    }
    start = 0
    for ep, demo in enumerate(dataset):
        n = len(demo)
        row = {
            "episode_index": ep,
            "tasks": [TASK],
            "length": n,
            "data/chunk_index": 0,
            "data/file_index": 0,
            "dataset_from_index": start,
            "dataset_to_index": start + n,
            "meta/episodes/chunk_index": 0,
            "meta/episodes/file_index": 0,
        }
        for name, x in frames.items():
            for stat, value in _stats(x[start : start + n]).items():
                row[f"stats/{name}/{stat}"] = value
        for key, value in row.items():
            episodes.setdefault(key, []).append(value)
        start += n
    ep_file = out / EPISODES_PATH.format(chunk_index=0, file_index=0)
    ep_file.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(episodes), ep_file)
    pq.write_table(_tasks_table(pa), out / "meta" / "tasks.parquet")

    stats = {name: _stats(x) for name, x in frames.items()}
    (out / "meta" / "stats.json").write_text(json.dumps(stats, indent=1) + "\n")
    (out / "meta" / "info.json").write_text(json.dumps(_info(dataset, fps, n_frames), indent=1) + "\n")
