"""python -m lettersim export --format lerobot: the shipped demonstrations in LeRobot's v3.0 layout.

Read back with pyarrow against the published v3.0 schema (huggingface/lerobot,
``src/lerobot/datasets/utils.py``: path templates, DEFAULT_FEATURES, info.json keys, the
episodes table's columns) and, where LeRobot itself is importable, with its own
``LeRobotDataset``. LeRobot is a test-only extra: its releases here pin torch < 2.11, the
course pins 2.13, so it is usually absent and that check is skipped with the reason.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.data import Dataset
from lettersim.data.export import LEROBOT_FEATURES, TASK
from lettersim.paths import data_path

pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is needed to read parquet: pip install pyarrow")

INFO_KEYS = {  # LeRobot's create_empty_dataset_info
    "codebase_version",
    "robot_type",
    "total_episodes",
    "total_frames",
    "total_tasks",
    "chunks_size",
    "data_files_size_in_mb",
    "video_files_size_in_mb",
    "fps",
    "splits",
    "data_path",
    "video_path",
    "features",
}
DEFAULT_FEATURES = {"timestamp": "float32", "frame_index": "int64", "episode_index": "int64"}
DEFAULT_FEATURES |= {"index": "int64", "task_index": "int64"}
EPISODE_COLUMNS = {
    "episode_index",
    "tasks",
    "length",
    "data/chunk_index",
    "data/file_index",
    "dataset_from_index",
    "dataset_to_index",
    "meta/episodes/chunk_index",
    "meta/episodes/file_index",
}
STATS = {"min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"}


@pytest.fixture(scope="module")
def shipped():
    return Dataset.load(data_path("demos", "demos_20ms"))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "lerobot"
    assert main(["export", "--format", "lerobot", "--out", str(out)]) == 0
    return out


def test_layout_and_info(exported, shipped):
    files = sorted(p.relative_to(exported).as_posix() for p in exported.rglob("*") if p.is_file())
    assert files == [
        "data/chunk-000/file-000.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "meta/info.json",
        "meta/stats.json",
        "meta/tasks.parquet",
    ]
    info = json.loads((exported / "meta" / "info.json").read_text())
    assert set(info) == INFO_KEYS
    assert info["codebase_version"] == "v3.0"
    assert info["fps"] == 50 == round(1 / shipped.period_s)
    assert info["total_episodes"] == len(shipped) == 45
    assert info["total_frames"] == sum(len(d) for d in shipped)
    assert info["splits"] == {"train": "0:45"}
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    for name, dtype in DEFAULT_FEATURES.items():
        assert info["features"][name] == {"dtype": dtype, "shape": [1], "names": None}
    for name, (_, names) in LEROBOT_FEATURES.items():
        ft = info["features"][name]
        assert ft["dtype"] == "float32" and ft["shape"] == [len(names)] and len(ft["names"]) == len(names)


def test_frames_hold_both_arms_the_paper_and_the_pen(exported, shipped):
    info = json.loads((exported / "meta" / "info.json").read_text())
    table = pq.read_table(exported / info["data_path"].format(chunk_index=0, file_index=0))
    assert set(table.column_names) == set(info["features"])
    assert table.num_rows == info["total_frames"]
    for name, ft in info["features"].items():  # LeRobot: shape (1,) a plain value, (n,) a list of n
        typ = table.schema.field(name).type
        if ft["shape"] == [1]:
            assert str(typ) == {"float32": "float", "int64": "int64"}[ft["dtype"]], name
        else:
            assert typ.list_size == ft["shape"][0] and str(typ.value_type) == "float", name

    ep = table.filter(table["episode_index"].to_numpy() == 7)
    demo = shipped[7]

    state = np.asarray(np.stack(ep["observation.state"].to_pylist()))
    action = np.asarray(np.stack(ep["action"].to_pylist()))
    np.testing.assert_allclose(state, np.hstack([demo.theta_s, demo.dtheta_s, demo.tau_res_s]), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(action, np.hstack([demo.theta_m, demo.dtheta_m, demo.tau_res_m]), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ep["observation.paper_height"].to_numpy(), demo.paper_height_mm)
    np.testing.assert_allclose(np.stack(ep["observation.pen_position"].to_pylist()), demo.pen_xy_mm, atol=1e-4)
    np.testing.assert_allclose(ep["observation.pen_force"].to_numpy(), demo.f_contact_n, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ep["timestamp"].to_numpy(), demo.t_s, atol=1e-5)
    assert ep["frame_index"].to_pylist() == list(range(len(demo)))
    assert ep["index"].to_pylist() == list(range(7 * len(demo), 8 * len(demo)))
    assert set(ep["task_index"].to_pylist()) == {0}


def test_episodes_tasks_and_stats(exported, shipped):
    episodes = pq.read_table(exported / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    assert EPISODE_COLUMNS <= set(episodes.column_names)
    assert episodes["episode_index"].to_pylist() == list(range(len(shipped)))
    assert episodes["tasks"].to_pylist() == [[TASK]] * len(shipped)
    n = len(shipped[0])
    assert episodes["dataset_from_index"].to_pylist() == [i * n for i in range(len(shipped))]
    assert episodes["dataset_to_index"].to_pylist() == [(i + 1) * n for i in range(len(shipped))]
    assert episodes["stats/observation.paper_height/mean"].to_pylist()[0] == pytest.approx([shipped[0].paper_height_mm])

    tasks = pq.read_table(exported / "meta" / "tasks.parquet")
    assert tasks["task_index"].to_pylist() == [0]
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["__index_level_0__"]
    assert tasks["__index_level_0__"].to_pylist() == [TASK]  # pandas reads it as LeRobot's task-indexed frame

    stats = json.loads((exported / "meta" / "stats.json").read_text())
    info = json.loads((exported / "meta" / "info.json").read_text())
    assert set(stats) == set(info["features"])
    for name, ft in info["features"].items():
        assert set(stats[name]) == STATS
        assert all(len(stats[name][k]) == ft["shape"][0] for k in STATS - {"count"})
    theta_s = shipped.stack("theta_s").reshape(-1, 3)
    np.testing.assert_allclose(stats["observation.state"]["mean"][:3], theta_s.mean(0), atol=1e-6)
    assert stats["observation.state"]["count"] == [info["total_frames"]]


def test_refuses_a_folder_in_use(tmp_path, shipped, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["export", "--format", "lerobot", "--out", str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err


@pytest.mark.parametrize("existing", [False, True])
def test_an_interrupted_export_leaves_nothing_and_a_rerun_works(existing, tmp_path, monkeypatch, capsys):
    """The writer raises half-way (the frames and episodes written, the tasks not): no folder, no temporary."""
    from lettersim.data import export

    out = tmp_path / "lerobot"
    if existing:
        out.mkdir()  # an empty folder given as --out stays, empty
    real = export._tasks_table

    def half_way(pa):
        assert list(tmp_path.glob(".lerobot.*/data/chunk-000/*.parquet")), "the frames are written first"
        raise KeyboardInterrupt

    monkeypatch.setattr(export, "_tasks_table", half_way)
    assert main(["export", "--format", "lerobot", "--out", str(out)]) == 130
    assert sorted(p.name for p in tmp_path.iterdir()) == (["lerobot"] if existing else [])
    assert not existing or list(out.iterdir()) == []
    monkeypatch.setattr(export, "_tasks_table", real)
    capsys.readouterr()
    assert main(["export", "--format", "lerobot", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lerobot"]
    assert (out / "meta" / "info.json").is_file() and (out / "meta" / "tasks.parquet").is_file()
    assert oct(out.stat().st_mode & 0o777) == "0o755"


HOLD = """
import sys, time
import lettersim.data.export as export
from lettersim.data import Dataset
from lettersim.paths import data_path
export._tasks_table = lambda pa: time.sleep(600)  # held after the frames and episodes, before the tasks
export.export_lerobot(Dataset.load(data_path("demos", "demos_20ms")), sys.argv[1])
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_an_export_killed_half_way_leaves_nothing_once_rerun(sig, tmp_path, capsys):
    """A real process stopped by a signal: SIGTERM removes its temporary folder at once; after SIGKILL
    the rerun removes it (a temporary folder of a live process stays), and the rerun is whole."""
    out = tmp_path / "lerobot"
    child = subprocess.Popen([sys.executable, "-c", HOLD, str(out)])
    try:
        deadline = time.monotonic() + 300
        while not list(tmp_path.glob(".lerobot.*/meta/episodes/chunk-000/*.parquet")):
            assert child.poll() is None and time.monotonic() < deadline, "the export never reached its episodes"
            time.sleep(0.05)
        child.send_signal(sig)
        rc = child.wait(timeout=60)
    finally:
        child.kill()
    if sig == signal.SIGTERM:
        assert rc == 128 + signal.SIGTERM and list(tmp_path.iterdir()) == []
    else:
        assert rc == -signal.SIGKILL and [p.name.split(".")[2] for p in tmp_path.iterdir()] == [str(child.pid)]
    live = tmp_path / f".lerobot.{os.getpid()}.busy.tmp"  # another export, still running
    live.mkdir()
    assert main(["export", "--format", "lerobot", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, "lerobot"])
    assert (out / "meta" / "tasks.parquet").is_file()


ROOT = Path(__file__).resolve().parents[1]
LEROBOT_PYTHON = Path(os.environ.get("LETTERSIM_LEROBOT_PYTHON", ROOT / ".venv-lerobot" / "bin" / "python"))
MAKE_LEROBOT_ENV = "python3.12 -m venv .venv-lerobot && .venv-lerobot/bin/pip install -r requirements-lerobot.txt"


def _lerobot_read(root: Path, indices: list[int], tmp_path: Path) -> dict:
    """LeRobot's view of the dataset at ``root`` (tests/lerobot_read.py, in the LeRobot environment)."""
    if not LEROBOT_PYTHON.exists():
        why = f"{LEROBOT_PYTHON} is missing (LeRobot's own environment; make it with: {MAKE_LEROBOT_ENV})"
        if os.environ.get("CI"):  # .ci/run makes it: there, its absence is a failure
            pytest.fail(why)
        pytest.skip(why)
    env = os.environ | {"HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")}  # nothing fetched, no cache in ~
    script = [str(LEROBOT_PYTHON), str(ROOT / "tests" / "lerobot_read.py"), str(root), *map(str, indices)]
    done = subprocess.run(script, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, f"LeRobot could not read the export:\n{done.stderr[-3000:]}"
    return json.loads(done.stdout.splitlines()[-1])


def test_lerobot_reads_it(exported, shipped, tmp_path):
    """LeRobot's ``LeRobotDataset`` opens the export: every frame, the episodes, the rate, the values."""
    first = len(shipped[0])
    last = sum(len(d) for d in shipped) - 1
    seen = _lerobot_read(exported, [first + 1, last], tmp_path)
    assert seen["lerobot"].startswith("0.7.") and seen["len"] == last + 1
    assert seen["num_episodes"] == len(shipped) and seen["fps"] == 50
    assert set(LEROBOT_FEATURES) <= set(seen["features"])
    one, end = seen["frames"]
    assert (one["episode_index"], one["frame_index"], one["index"]) == (1, 1, first + 1)
    np.testing.assert_allclose(one["action"][:3], shipped[1].theta_m[1], atol=1e-6)
    np.testing.assert_allclose(one["observation.state"][:3], shipped[1].theta_s[1], atol=1e-6)
    assert one["task"] == TASK and one["timestamp"] == pytest.approx(1 / 50)
    assert (end["episode_index"], end["frame_index"]) == (len(shipped) - 1, len(shipped[-1]) - 1)
    np.testing.assert_allclose(end["action"][:3], shipped[-1].theta_m[-1], atol=1e-6)
