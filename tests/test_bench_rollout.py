"""The rollout bench: a shipped policy writing alone, timed against raw mj_step, at a tiny size."""

import json
import math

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
    for key in ("world_steps_per_s", "raw_mj_step_per_s", "ratio_to_raw", "sweep_estimate_s"):
        assert math.isfinite(tiny[key]) and tiny[key] > 0, key
    assert 0.0 <= tiny["pen_on_paper_share"] <= 1.0
    assert set(tiny["sweep_batch_s"]) == {"conv", "md", "plt"}
    assert all(t > 0 for t in tiny["sweep_batch_s"].values())
    assert "35 worlds" in tiny["sweep_estimate_basis"]
    json.dumps(tiny)  # one JSON line


def test_rollout_steps_round_up_to_whole_policy_ticks():
    r = bench_rollout(n_worlds=1, steps=30, repeats=1, start_s=0.02, sweep_sim_s=0.5, sweep_repeats=1)
    assert r["steps"] == 40 and r["worlds"] == 1


@pytest.mark.parametrize(
    "kwargs",
    [{"n_worlds": 0}, {"steps": 0}, {"repeats": 0}, {"start_s": -1.0}, {"sweep_sim_s": 0.1}, {"sweep_sim_s": 60.0}],
)
def test_rollout_bad_input_is_a_clear_error(kwargs):
    with pytest.raises(ValueError):
        bench_rollout(**kwargs)


def test_rollout_cli_rejects_a_missing_checkpoint_and_model_for_other_benches(tmp_path, capsys):
    assert main(["bench", "rollout", "--json", "--model", str(tmp_path / "none.pt")]) == 2
    assert "none.pt" in capsys.readouterr().err
    assert main(["bench", "sim", "--model", "data/models/plt.pt"]) == 2
    assert "rollout" in capsys.readouterr().err
