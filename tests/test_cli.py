import json
import subprocess
import sys

import pytest

from lettersim.__main__ import main


def test_bench_sim_prints_one_json_line(capsys):
    assert main(["bench", "sim", "--json", "--worlds", "3", "--steps", "50"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["worlds"] == 3
    for key in ("world_steps_per_s", "raw_mj_step_per_s", "ratio_to_raw"):
        assert result[key] > 0
    assert result["pen_force_n"] == pytest.approx(1.0, rel=0.1)  # the workload writes


def test_bench_bad_input_is_a_clear_error(capsys):
    assert main(["bench", "sim", "--worlds", "0"]) == 2
    assert "n_worlds" in capsys.readouterr().err


def test_reproduce_writes_summary_and_figures(tmp_path):
    out = tmp_path / "results"
    proc = subprocess.run(
        [sys.executable, "-m", "lettersim", "reproduce", "--fast", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    slave = summary["stages"]["foundation"]["effective_params_1e-3"]["slave"]
    assert slave["gc1_nm"]["model"] == pytest.approx(139.0, rel=0.01)
    head = json.loads((out / "headline.json").read_text())
    assert head["fast"] is True and set(head["models"]) == set(head["plain"]) == {"CONV", "MD", "PLT"}
    for png in ("touch_pair.png", "workspace.png"):
        assert (out / png).stat().st_size > 10_000
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_reproduce_retrain_trains_all_three_into_out(tmp_path, monkeypatch):
    from lettersim import reproduce as rep
    from lettersim.models import load_checkpoint

    monkeypatch.setattr(rep, "RETRAIN_FAST_EPOCHS", 2)
    paths = rep.checkpoint_paths(tmp_path, fast=True, retrain=True)
    assert set(paths) == {"conv", "md", "plt"}
    for name, path in paths.items():
        assert path.parent == tmp_path / "models" and path.with_suffix(".json").exists()
        assert load_checkpoint(path, expect=name).train_config.epochs == 2
