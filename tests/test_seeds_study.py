"""Each training seed's one-step fit beside its letters (studies.seeds), on handmade files and the shipped ones."""

import json

import pytest

from lettersim.models import load_checkpoint
from lettersim.paths import data_path
from lettersim.studies.seeds import WRITING_HEIGHTS_MM, seed_table


def _write(tmp_path, per_seed_successes):
    seeds_dir = tmp_path / "seeds"
    seeds_dir.mkdir()
    for k, loss in enumerate((0.002, 0.001)):
        summary = {
            "final_val_loss": loss,
            "one_step_rmse_val": {"theta": 0.02 * (k + 1)},
            "copy_slave_rmse_val": {"theta": 0.01},
        }
        (seeds_dir / f"plt_seed{k}.json").write_text(json.dumps(summary))
    heights = {
        f"{h:g}": {"per_training_seed": [{"successes": s, "n": 15} for s in per_seed_successes]}
        for h in WRITING_HEIGHTS_MM
    }
    claims = tmp_path / "claims.json"
    claims.write_text(json.dumps({"protocol": {"models": {"plt": heights}}}))
    return seeds_dir, claims


def test_seed_table_from_handmade_files(tmp_path):
    seeds_dir, claims = _write(tmp_path, [15, 3])
    rows = seed_table(("plt",), (0, 1), seeds_dir, claims)
    assert [(r["seed"], r["successes"], r["n"]) for r in rows] == [(0, 75, 75), (1, 15, 75)]
    assert [r["success"] for r in rows] == [1.0, 0.2]
    assert [r["val_loss"] for r in rows] == [0.002, 0.001]
    assert [r["one_step_vs_copy"] for r in rows] == pytest.approx([2.0, 4.0])


def test_the_shipped_seeds_write_by_the_draw_and_the_clock_models_load():
    rows = {r["seed"]: r for r in seed_table(("plt",))}
    assert rows[0]["successes"] == 75 and rows[1]["successes"] == 0  # the notebook's two letters
    for k in range(5):
        ckpt = load_checkpoint(data_path("models", "clock", f"plt-t_seed{k}.pt"), expect="plt-t")
        assert ckpt.model.config.clock and ckpt.train_config.seed == k
