"""The rollout bench: a shipped policy writing alone, timed against raw mj_step, at a tiny size."""

import json
import math
import os

import pytest

from lettersim.__main__ import main
from lettersim.bench import BENCHES, bench_rollout


@pytest.fixture(scope="module")
def tiny():
    return bench_rollout(n_worlds=3, steps=200, repeats=2, start_s=0.1, sweep_sim_s=0.5, sweep_repeats=1)


def test_rollout_reports_positive_rates_for_its_worlds(tiny):
    assert BENCHES["rollout"] is bench_rollout
    assert tiny["bench"] == "rollout"
    assert tiny["worlds"] == 3
    assert tiny["steps"] == 200
    assert tiny["start_s"] == pytest.approx(0.1)
    for key in (
        "world_steps_per_s",
        "raw_mj_step_per_s",
        "ratio_to_raw",
        "ratio_to_raw_one_thread",
        "sweep_estimate_s",
    ):
        assert math.isfinite(tiny[key]) and tiny[key] > 0, key
    assert tiny["batch_threads"] in (1, 2, 3) and tiny["batch_threads"] <= (os.cpu_count() or 1)
    # timed from 0.1 to 0.3 s: inside the 0.4 s warm-up the slave holds its start pose 15 mm above the paper
    assert tiny["pen_on_paper_share"] == 0.0
    assert set(tiny["sweep_batch_s"]) == {"conv", "md", "plt"}
    assert all(t > 0 for t in tiny["sweep_batch_s"].values())
    assert "35 worlds" in tiny["sweep_estimate_basis"]
    json.dumps(tiny)  # one JSON line


def test_rollout_timed_from_1_s_has_every_pen_on_the_paper(monkeypatch):
    from lettersim import bench

    monkeypatch.setattr(bench, "SWEEP_MODELS", ())  # only the rollout, not the sweep estimate
    r = bench_rollout(n_worlds=3, steps=200, repeats=1, start_s=1.0, sweep_sim_s=0.5, sweep_repeats=1)
    assert r["pen_on_paper_share"] >= 0.9 and r["sweep_batch_s"] == {}  # "by 1 s the pens are on the paper"


def test_rollout_steps_round_up_to_whole_policy_ticks():
    r = bench_rollout(n_worlds=1, steps=30, repeats=1, start_s=0.02, sweep_sim_s=0.5, sweep_repeats=1)
    assert r["steps"] == 40 and r["worlds"] == 1


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n_worlds": 0}, "n_worlds, steps, repeats, sweep_repeats = 0, 1000, 5, 2; each must be >= 1"),
        ({"steps": 0}, "= 21, 0, 5, 2; each must be >= 1"),
        ({"repeats": 0}, "= 21, 1000, 0, 2; each must be >= 1"),
        ({"start_s": -1.0}, r"start_s = -1.0 s is out of range; allowed: \[0.0, 60.0\] s"),
        ({"sweep_sim_s": 0.1}, r"sweep_sim_s = 0.1 s is out of range; allowed: \[0.5, 45.0\] s"),
        ({"sweep_sim_s": 60.0}, "sweep_sim_s = 60.0 s is out of range"),
    ],
)
def test_rollout_bad_input_is_a_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        bench_rollout(**kwargs)


def test_rollout_cli_rejects_a_missing_checkpoint_and_model_for_other_benches(tmp_path, capsys):
    assert main(["bench", "rollout", "--json", "--model", str(tmp_path / "none.pt")]) == 2
    assert "none.pt" in capsys.readouterr().err
    assert main(["bench", "sim", "--model", "data/models/plt.pt"]) == 2
    assert "rollout" in capsys.readouterr().err
