"""The sampling-period sweep at tiny sizes: 2 x 1 cells, 2 epochs, one height, 1 s of writing."""

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lettersim.__main__ import main
from lettersim.data import Dataset
from lettersim.experiments import SUCCESS_F1, write_and_score
from lettersim.identified import identified_or_nominal
from lettersim.models import Ensemble, MultiRateConfig, MultiRateLSTM, TrainConfig, fit
from lettersim.models.recipe import DATASET_NAME
from lettersim.paths import data_path
from lettersim.studies import sweep
from lettersim.studies.sweep import SweepConfig, cell_path, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]  # the checkout: the CLI runs from it

DATA = data_path("demos")
TINY = SweepConfig(theta_periods_s=(0.02, 0.4), tau_periods_s=(0.02,), heights_mm=(55.0,), epochs=2, duration_s=1.0)
CELLS = ["cell_20_20_seed0.json", "cell_400_20_seed0.json"]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return out, run_sweep(TINY, out, backend="serial", data=DATA, progress=False)


def _copy(serial, tmp_path) -> Path:
    out = tmp_path / "sweep"
    shutil.copytree(serial[0], out)
    return out


def _fake_cell(calls: list):
    def run_cell(cfg, theta_period_s, tau_period_s, dataset, control=None, seed=0):
        calls.append((theta_period_s, tau_period_s, seed))
        record = {"theta_period_s": theta_period_s, "tau_period_s": tau_period_s, "seed": seed}
        record["heights_mm"] = list(cfg.heights_mm)
        return record | {"f1": [0.5] * len(cfg.heights_mm), "f1_mean": 0.5, "train_wall_s": 0.0}

    return run_cell


def test_each_cell_is_written_atomically_with_its_config(serial):
    out, summary = serial
    assert sorted(p.name for p in out.iterdir()) == CELLS + ["summary.json"]  # no leftover temporaries
    cell = json.loads(cell_path(out, 0.4, 0.02).read_text())
    assert (cell["theta_period_s"], cell["tau_period_s"], cell["heights_mm"]) == (0.4, 0.02, [55.0])
    assert cell["seed"] == 0 and cell["config"]["seed"] == 0 and cell["config"]["train_config"]["seed"] == 0
    assert len(cell["f1"]) == 1 and cell["f1_mean"] == cell["f1"][0] and cell["train_wall_s"] > 0
    # two updates and 0.6 s of writing make a scribble, not an A: the success criterion must say so
    assert cell["f1_mean"] < SUCCESS_F1 and summary["success_rate"] == [[0.0], [0.0]]
    assert cell["config"]["epochs"] == 2 and cell["config"]["model_config"]["dtheta_period_s"] == 0.4
    assert cell["model"] == "PLT"
    assert summary["computed"] == CELLS and summary["skipped"] == []
    grid = load_sweep(out)
    np.testing.assert_array_equal(grid.theta_periods_s, [0.02, 0.4])
    np.testing.assert_array_equal(grid.tau_periods_s, [0.02])
    assert grid.f1.shape == (2, 1) and grid.f1_seeds.shape == (2, 1, 1)
    np.testing.assert_array_equal(grid.f1, summary["f1_mean"])
    cells = [json.loads(cell_path(out, th, 0.02).read_text())["f1_mean"] for th in (0.02, 0.4)]
    np.testing.assert_array_equal(grid.f1_seeds[:, 0, 0], cells)  # summary.json holds what the cell files hold
    assert summary["f1_std"] == [[0.0], [0.0]] and np.shape(summary["f1"]) == (2, 1, 1, 1)


def test_load_sweep_without_summary_assembles_the_cells(serial, tmp_path):
    out = _copy(serial, tmp_path)
    (out / "summary.json").unlink()
    cell_path(out, 0.02, 0.02).unlink()
    theta, tau, f1, f1_seeds = load_sweep(out)
    np.testing.assert_array_equal(theta, [0.4])
    assert f1.shape == (1, 1) and f1[0, 0] == serial[1]["f1_mean"][1][0]


def test_rerun_skips_finished_cells(serial, tmp_path, monkeypatch):
    out = _copy(serial, tmp_path)
    mtimes = {p.name: p.stat().st_mtime_ns for p in out.glob("cell_*.json")}
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    summary = run_sweep(TINY, out, backend="serial", data=DATA, progress=False)
    assert calls == [] and summary["computed"] == [] and summary["skipped"] == CELLS
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("cell_*.json")} == mtimes
    assert summary["f1_mean"] == serial[1]["f1_mean"]


def test_a_grown_grid_trains_only_its_new_cells(serial, tmp_path, monkeypatch):
    out = _copy(serial, tmp_path)
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    grown = replace(TINY, tau_periods_s=(0.02, 0.1))
    summary = run_sweep(grown, out, backend="serial", data=DATA, progress=False)
    assert sorted(calls) == [(0.02, 0.1, 0), (0.4, 0.1, 0)] and summary["skipped"] == CELLS
    assert np.shape(summary["f1_mean"]) == (2, 2)


def test_more_seeds_train_only_the_new_seeds_and_give_the_spread(serial, tmp_path, monkeypatch):
    out = _copy(serial, tmp_path)
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    summary = run_sweep(replace(TINY, seeds=(0, 3)), out, backend="serial", data=DATA, progress=False)
    assert sorted(calls) == [(0.02, 0.02, 3), (0.4, 0.02, 3)] and summary["skipped"] == CELLS
    assert (out / "cell_400_20_seed3.json").exists()
    first = np.array(serial[1]["f1_mean"])[:, 0]
    np.testing.assert_allclose(np.array(summary["f1_mean"])[:, 0], (first + 0.5) / 2)  # the fake scores 0.5
    np.testing.assert_allclose(np.array(summary["f1_std"])[:, 0], np.abs(first - 0.5) / 2)
    assert np.shape(summary["f1_seeds"]) == (2, 1, 2) and np.shape(summary["success_rate"]) == (2, 1)
    grid = load_sweep(out)
    np.testing.assert_allclose(grid.f1_seeds[:, 0, 1], 0.5)
    (out / "summary.json").unlink()
    (out / "cell_400_20_seed3.json").unlink()  # a cell with one seed of two done is not yet a result
    partial = load_sweep(out)
    assert np.isnan(partial.f1[1, 0]) and partial.f1[0, 0] == grid.f1[0, 0]
    assert partial.f1_seeds[1, 0, 0] == first[1] and np.isnan(partial.f1_seeds[1, 0, 1])


def test_the_summary_holds_every_cell_of_the_folder_not_only_those_asked_for(serial, tmp_path, monkeypatch):
    out = _copy(serial, tmp_path)
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    one = run_sweep(replace(TINY, theta_periods_s=(0.4,)), out, backend="serial", data=DATA, progress=False)
    assert calls == [] and one["skipped"] == ["cell_400_20_seed0.json"]
    for key in ("theta_periods_s", "tau_periods_s", "seeds", "f1_mean", "f1_std", "f1", "success_rate", "cells"):
        assert one[key] == serial[1][key], key
    assert json.loads((out / "summary.json").read_text())["f1_mean"] == serial[1]["f1_mean"]
    # a second seed of one cell: the other cell's mean is null until it has that seed too
    two = run_sweep(replace(TINY, theta_periods_s=(0.4,), seeds=(1,)), out, backend="serial", data=DATA, progress=False)
    [[first]], [[second]] = serial[1]["f1_seeds"]  # (theta, tau, seed)
    assert calls == [(0.4, 0.02, 1)] and two["seeds"] == [0, 1] and two["computed"] == ["cell_400_20_seed1.json"]
    assert two["f1_mean"][0] == [None] and two["f1_seeds"][0] == [[first, None]]
    assert two["f1_mean"][1][0] == pytest.approx((second + 0.5) / 2)  # the fake scores 0.5
    assert np.isnan(load_sweep(out).f1[0, 0]) and load_sweep(out).f1[1, 0] == pytest.approx((second + 0.5) / 2)


def test_a_cell_made_with_another_config_is_redone(serial, tmp_path, monkeypatch):
    out = _copy(serial, tmp_path)
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    with pytest.warns(UserWarning, match="another configuration"):
        run_sweep(replace(TINY, epochs=3), out, backend="serial", data=DATA, progress=False)
    assert len(calls) == 2


def test_a_corrupted_cell_is_redone_with_a_warning(serial, tmp_path):
    out = _copy(serial, tmp_path)
    cell_path(out, 0.4, 0.02).write_text('{"theta_period_s": 0.4, "f1"')  # cut off mid-write
    with pytest.warns(UserWarning, match="corrupted"):
        summary = run_sweep(TINY, out, backend="serial", data=DATA, progress=False)
    assert summary["computed"] == ["cell_400_20_seed0.json"] and summary["skipped"] == ["cell_20_20_seed0.json"]
    assert summary["f1"] == serial[1]["f1"]  # the same seed gives the same cell again


def test_joblib_gives_the_serial_numbers(serial, tmp_path):
    summary = run_sweep(TINY, tmp_path, backend="joblib", n_jobs=2, data=DATA, progress=False)
    assert summary["f1"] == serial[1]["f1"]
    assert sorted(p.name for p in tmp_path.iterdir()) == CELLS + ["summary.json"]


def test_dask_at_a_scheduler_address_gives_the_serial_numbers(serial, tmp_path):
    from dask.distributed import LocalCluster

    kw = dict(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1")
    with LocalCluster(dashboard_address=None, **kw) as cluster:
        summary = run_sweep(TINY, tmp_path, backend="dask", client=cluster.scheduler_address, data=DATA, progress=False)
    assert summary["f1"] == serial[1]["f1"]
    assert summary["backend"] == "dask"


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"theta_periods_s": (0.03,)}, r"theta_periods_s\[0\] = 0.03 s must be a whole multiple of the 0.02 s"),
        ({"tau_periods_s": ()}, "tau_periods_s is empty"),
        ({"tau_periods_s": 0.02}, "tau_periods_s = 0.02 must be a sequence"),
        ({"theta_periods_s": (0.4, 0.4)}, "repeated"),
        ({"theta_periods_s": (20.0,)}, r"up to 10 s"),
        ({"heights_mm": (55.0, 200.0)}, r"heights_mm\[1\] = 200.0 mm is out of range; allowed: \[0.0, 110.0\] mm"),
        ({"heights_mm": ("55",)}, r"heights_mm\[0\] = '55' must be a number in mm"),
        ({"epochs": 0}, r"epochs = 0 is out of range; allowed: whole numbers in \[1, "),
        ({"duration_s": 0.0}, r"duration_s = 0.0 s is out of range; allowed: \[0.02, 600.0\] s"),
        ({"seeds": (-1,)}, r"seeds\[0\] = -1 is out of range"),
        ({"seeds": ()}, "seeds is empty"),
        ({"seeds": (0, 0)}, r"seeds = \(0, 0\) has repeated values"),
        ({"seeds": 1}, "seeds = 1 must be a sequence of whole numbers"),
        ({"ensemble": 0}, r"ensemble = 0 is out of range; allowed: whole numbers in \[1, 16\]"),
        ({"ensemble": 2.5}, r"ensemble = 2.5"),
    ],
)
def test_bad_config_is_a_clear_error(changes, match):
    with pytest.raises(ValueError, match=match):
        replace(TINY, **changes)


def test_bad_run_arguments_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="backend = 'ray' is not known; allowed: joblib, dask, serial"):
        run_sweep(TINY, tmp_path, backend="ray")
    with pytest.raises(ValueError, match="n_jobs = 0 is out of range"):
        run_sweep(TINY, tmp_path, n_jobs=0)
    with pytest.raises(ValueError, match="applies to backend 'dask' only"):
        run_sweep(TINY, tmp_path, backend="joblib", client="tcp://127.0.0.1:8786")


def test_cli_prints_one_json_line(serial, tmp_path, capsys):
    out = _copy(serial, tmp_path)  # the CLI's millisecond periods give the very same config: nothing to redo
    argv = ["study", "sweep", "--out", str(out), "--data", str(DATA), "--theta-periods-ms", "20", "400"]
    argv += ["--tau-periods-ms", "20", "--epochs", "2", "--heights-mm", "55", "--duration-s", "1", "--json"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["skipped"] == CELLS and result["f1_mean"] == serial[1]["f1_mean"]
    assert result["backend"] == "joblib"


def test_cli_bad_input_is_a_clear_error(tmp_path, capsys):
    assert main(["study", "sweep", "--out", str(tmp_path), "--theta-periods-ms", "30"]) == 2
    assert "theta_periods_s[0] = 0.03 s" in capsys.readouterr().err
    assert main(["study", "sweep", "--out", str(tmp_path), "--backend", "joblib", "--scheduler", "tcp://h:8786"]) == 2
    assert "--scheduler applies to --backend dask only" in capsys.readouterr().err


def test_a_reference_cell_recomputes_bit_for_bit():
    """A tiny cell (PLT's periods, 3 updates, 1.5 s of writing at 55 mm) through run_sweep and
    run_cell: training, closed loop and score equal this platform's reference in
    tests/data/sweep_cell.json to the last bit, so any change in them shows. On a platform without
    one (NumPy's SIMD kernels and numba's target CPU set the last bits), within RTOL/ATOL of every
    stored one, with a warning. Meant a change? Regenerate: python -m tools.sweep_reference"""
    import warnings

    from tools.sweep_reference import REFERENCE, close_to, fingerprint, load_references, platform_key

    common, platforms = load_references()
    got = fingerprint(DATA)
    assert got["dataset_npz_sha256"] == common["dataset_npz_sha256"], "the shipped dataset changed"
    assert got["sweep_config"] == common["sweep_config"]
    key = platform_key()
    if key in platforms:
        for part in ("training", "trial", "score"):  # the first that differs says where
            assert got[part] == platforms[key][part], f"{part} differs from {REFERENCE.name}: {common['command']}?"
        return
    for name, ref in platforms.items():
        far = close_to({p: got[p] for p in ref}, ref)
        assert not far, f"beyond another platform's last bits from {name!r}: {far[:3]}; {common['command']}?"
    warnings.warn(
        f"no reference for {key!r} in {REFERENCE.name}: compared within tolerance; add it: {common['command']}",
        stacklevel=1,
    )


@pytest.mark.parametrize(
    "folder, epochs, clock, ensemble",
    [(("sweep",), 2000, False, 1), (("results", "every_seed", "sweep_ens700"), 700, True, 3)],
    ids=["data/sweep", "the every-seed recipe's"],
)
def test_the_shipped_sweep_matches_this_codes_configuration_and_its_cells(folder, epochs, clock, ensemble):
    """data/sweep and the every-seed recipe's (docs/every_seed.md): made by their commands on the
    shipped dataset, scored strictly. A rerun
    finds every cell done, so every part of every cell's configuration (periods, epochs, model and
    training configs, the score, dataset hash, control parameters) is the one this code would use,
    and summary.json is what its cells give. It retrains nothing: that the numbers are this code's
    is test_a_reference_cell_recomputes_bit_for_bit's job."""
    import tempfile

    from lettersim.data.dataset import file_sha256
    from lettersim.studies.sweep import SCORE

    shipped = data_path(*folder)
    summary = json.loads((shipped / "summary.json").read_text())
    assert summary["dataset"]["npz_sha256"] == file_sha256(data_path("demos", "demos_20ms.npz")), (
        "the shipped dataset changed since data/sweep was made: rerun the sweep command in the README"
    )
    cfg = SweepConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in summary["config"].items()})
    assert (cfg.epochs, cfg.clock, cfg.ensemble, cfg.duration_s) == (epochs, clock, ensemble, 45.0)
    grid = load_sweep(shipped)
    assert np.isfinite(grid.f1).all() and grid.f1.shape == (len(cfg.theta_periods_s), len(cfg.tau_periods_s))
    cells = sorted(shipped.glob("cell_*.json"))
    assert len(cells) == len(cfg.cells)
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "sweep"
        shutil.copytree(shipped, copy)
        for path in copy.glob("cell_*.json"):
            assert json.loads(path.read_text())["config"]["score"] == SCORE, f"{path.name}: not the strict score"
        again = run_sweep(cfg, copy, backend="serial", data=DATA, progress=False)
    assert again["computed"] == [] and len(again["skipped"]) == len(cfg.cells)
    for key in ("f1", "f1_mean", "f1_std", "f1_seeds", "success_rate", "success_f1", "cells"):
        assert again[key] == summary[key], f"data/sweep/summary.json's {key} is not what its cell files give"
    assert again["score"] == summary["score"] == SCORE


def test_ctrl_c_stops_the_pool_and_says_how_far_it_got(tmp_path):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) once a cell of four is
    written, two loky workers busy: exit 130, one line that counts the cells on disk, those intact,
    no traceback, no leaked semaphore (a killed worker's tqdm lock used to leave one each)."""
    import os
    import re
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "sweep"
    argv = [sys.executable, "-m", "lettersim", "study", "sweep", "--out", str(out), "--data", str(DATA), "--jobs", "2"]
    argv += ["--theta-periods-ms", "20", "400", "--tau-periods-ms", "20", "--seeds", "0", "1", "--epochs", "30"]
    argv += ["--heights-mm", "55", "--duration-s", "1", "--json"]
    # SIGINT as a terminal's process has it: an ignored SIGINT is inherited across exec, and Python
    # then installs no KeyboardInterrupt handler; something earlier in a full pytest run leaves it
    # ignored in this process (seen: the sweep ran to its end and exited 0)
    proc = subprocess.Popen(
        argv,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("cell_*.json")) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    done = sorted(out.iterdir())  # cells only: no temporaries, no summary (the sweep is not finished)
    assert 1 <= len(done) < 4 and all(re.fullmatch(r"cell_(20|400)_20_seed[01]\.json", p.name) for p in done)
    assert all(json.loads(p.read_text())["config"]["epochs"] == 30 for p in done)
    assert stderr.strip() == f"interrupted: {len(done)} cells done, run again to resume"  # no traceback, no leak
    assert stdout == ""


def test_another_platforms_reference_is_matched_within_its_tolerance_only():
    """close_to: the check on a CPU without its own reference passes rounding-level spread and
    nothing more (ATOL 1e-7 beside the 3e-9 seen between an AVX-512 and an earlier machine)."""
    from tools.sweep_reference import ATOL, RTOL, close_to

    ref = {"trial": {"ink_samples": 1021, "slave_last": [0.5, -0.04541606568], "sha256": {"slave": "ab"}}}
    near = {"trial": {"ink_samples": 1021, "slave_last": [0.5, -0.04541606521], "sha256": {"slave": "cd"}}}
    assert close_to(near, ref) == []  # other last bits, other hashes: the same cell
    far = {"trial": {"ink_samples": 1021, "slave_last": [0.5, -0.0454 + 10 * ATOL], "sha256": {"slave": "ab"}}}
    assert close_to(far, ref) == [".trial.slave_last[1]: -0.045399 against -0.04541606568"]
    other_ink = {"trial": {"ink_samples": 1020, "slave_last": [0.5 * (1 + 0.5 * RTOL), -0.04541606568]}}
    assert close_to(other_ink, ref) == [".trial.ink_samples: 1020 against 1021"]


def test_a_clock_sweep_trains_clock_models_and_never_reuses_plain_cells(serial, tmp_path):
    out = _copy(serial, tmp_path)
    clock = replace(TINY, theta_periods_s=(0.4,), clock=True)
    with pytest.warns(UserWarning, match="another configuration"):  # the plain PLT cell is not a PLT-T cell
        summary = run_sweep(clock, out, backend="serial", data=DATA, progress=False)
    cell = json.loads(cell_path(out, 0.4, 0.02).read_text())
    assert cell["model"] == "PLT-T" and cell["config"]["model_config"]["clock"] is True
    assert summary["computed"] == ["cell_400_20_seed0.json"] and summary["config"]["clock"] is True
    assert "clock" not in json.loads(cell_path(out, 0.02, 0.02).read_text())["config"]["model_config"]
    assert summary["theta_periods_s"] == [0.4]  # the plain CONV cell is not part of the clock's grid
    with pytest.raises(ValueError, match="clock = 1 must be True or False"):
        replace(TINY, clock=1)


def test_cli_clock_flag_reaches_the_cells(serial, tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    argv = ["study", "sweep", "--out", str(tmp_path), "--data", str(DATA), "--theta-periods-ms", "400"]
    argv += ["--tau-periods-ms", "20", "--epochs", "2", "--heights-mm", "55", "--duration-s", "1", "--json", "--clock"]
    assert main([*argv, "--backend", "serial"]) == 0
    assert json.loads(capsys.readouterr().out)["config"]["clock"] is True and calls == [(0.4, 0.02, 0)]


def test_an_ensemble_cell_is_its_members_trained_with_their_own_seeds_writing_as_one(tmp_path):
    cfg = replace(TINY, theta_periods_s=(0.4,), ensemble=2, seeds=(1,))
    assert cfg.member_seeds(1) == (2, 3) and TINY.member_seeds(1) == (1,)
    summary = run_sweep(cfg, tmp_path, backend="serial", data=DATA, progress=False)
    record = json.loads(cell_path(tmp_path, 0.4, 0.02, seed=1).read_text())
    assert summary["computed"] == ["cell_400_20_seed1.json"] and summary["seeds"] == [1]
    assert record["member_seeds"] == [2, 3] and record["model"] == "PLT x2" and record["config"]["ensemble"] == 2
    # the same by hand: seeds 2 and 3 trained, their mean writing with seed 1's sensor noise
    dataset, control = Dataset.load(DATA / DATASET_NAME), identified_or_nominal()
    saved = torch.get_num_threads()
    torch.set_num_threads(1)  # as the sweep's cells run
    try:
        members = []
        for k in (2, 3):
            members.append(MultiRateLSTM(MultiRateConfig(theta_period_s=0.4, dtheta_period_s=0.4), seed=k))
            fit(members[-1], dataset, TrainConfig(epochs=2, seed=k))
        _, runs, _ = write_and_score(Ensemble(members), (55.0,), 1.0, seed=1, control=control)
    finally:
        torch.set_num_threads(saved)
    assert record["f1"] == [run.f1_mean for run in runs] and record["success"] == [run.success_rate for run in runs]


def test_an_ensemble_sweep_never_reuses_single_training_cells(serial, tmp_path, monkeypatch, capsys):
    out = _copy(serial, tmp_path)
    calls = []
    monkeypatch.setattr(sweep, "run_cell", _fake_cell(calls))
    with pytest.warns(UserWarning, match="another configuration"):  # one training is not an ensemble of three
        run_sweep(replace(TINY, ensemble=3), out, backend="serial", data=DATA, progress=False)
    assert sorted(calls) == [(0.02, 0.02, 0), (0.4, 0.02, 0)]
    assert json.loads(cell_path(out, 0.4, 0.02).read_text())["config"]["ensemble"] == 3
    seen, fake = [], _fake_cell([])
    monkeypatch.setattr(sweep, "run_cell", lambda cfg, *a, **k: seen.append(cfg.ensemble) or fake(cfg, *a, **k))
    argv = ["study", "sweep", "--out", str(tmp_path / "cli"), "--data", str(DATA), "--theta-periods-ms", "400"]
    argv += ["--tau-periods-ms", "20", "--epochs", "2", "--heights-mm", "55", "--duration-s", "1", "--json"]
    assert main([*argv, "--backend", "serial", "--ensemble", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["config"]["ensemble"] == 2 and seen == [2]
    assert main([*argv, "--ensemble", "0"]) == 2
    assert "ensemble = 0 is out of range" in capsys.readouterr().err
