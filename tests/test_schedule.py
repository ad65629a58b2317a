"""TrainConfig's step-size schedule: its values, that fit applies them, its errors."""

import math

import pytest
import torch

from lettersim.models import TrainConfig, build_model, config_key
from lettersim.models import train as training
from lettersim.models.net import slave_master_arrays


def test_constant_and_cosine_step_sizes():
    assert [TrainConfig(epochs=5, lr=2e-3).lr_at(e) for e in range(5)] == [2e-3] * 5
    cfg = TrainConfig(epochs=12, lr=4e-3, lr_schedule="cosine", warmup=2)
    assert cfg.lr_at(0) == pytest.approx(2e-3) and cfg.lr_at(1) == pytest.approx(4e-3)  # linear warm-up
    assert cfg.lr_at(2) == pytest.approx(4e-3)  # the cosine's top
    assert cfg.lr_at(7) == pytest.approx(2e-3)  # half-way through the 10 decay updates
    assert cfg.lr_at(11) == pytest.approx(4e-3 * 0.5 * (1 + math.cos(math.pi * 9 / 10)))
    assert all(cfg.lr_at(e) > cfg.lr_at(e + 1) for e in range(2, 11))


def test_the_trainer_steps_with_the_scheduled_size(small):
    """Each update's Adam step size is lr_at of its index (a schedule the trainer ignored would keep lr)."""
    cfg = TrainConfig(epochs=5, batch_windows=4, window_len=50, lr=1e-2, lr_schedule="cosine", warmup=2, chunks=1)
    model = build_model("plt")
    x, y = slave_master_arrays(small)
    model.normaliser = model.fit_normaliser(x, y)
    streams = model.prepare(x, y)
    seen = []
    with training.training_threads():
        trainer = training.Trainer(model, streams, cfg)
        for _ in range(cfg.epochs):
            trainer.step(torch.zeros(4, dtype=torch.long), torch.zeros(4, dtype=torch.long))
            seen.append(trainer.opt.param_groups[0]["lr"])
        trainer.close()
    assert seen == [cfg.lr_at(e) for e in range(5)] and seen[0] < seen[1] > seen[4]


def test_config_key_leaves_later_fields_out_only_at_their_old_values():
    assert "lr_schedule" not in config_key(TrainConfig()) and "warmup" not in config_key(TrainConfig())
    key = config_key(TrainConfig(lr_schedule="cosine", warmup=5))
    assert key["lr_schedule"] == "cosine" and key["warmup"] == 5


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"lr_schedule": "linear"}, r"lr_schedule = 'linear' is not known; allowed: constant, cosine"),
        ({"lr_schedule": "cosine", "epochs": 10, "warmup": 10}, r"warmup = 10 is out of range; allowed: .*\[0, 9\]"),
        ({"warmup": 3}, r"warmup = 3 updates needs lr_schedule 'cosine'"),
    ],
)
def test_bad_schedules_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        TrainConfig(**kw)


def test_train_takes_the_recipe_flags_and_refuses_a_bad_one(tmp_path, capsys):
    import json

    from lettersim.__main__ import main
    from lettersim.models import load_checkpoint

    out = tmp_path / "plt.pt"
    argv = ["train", "--model", "plt", "--out", str(out), "--epochs", "3", "--json"]
    assert main([*argv, "--lr", "3e-3", "--lr-schedule", "cosine", "--warmup", "1", "--window-len", "200"]) == 0
    summary = json.loads(capsys.readouterr().out)
    want = {"lr": 3e-3, "lr_schedule": "cosine", "warmup": 1, "window_len": 200, "epochs": 3}
    assert {k: summary["train_config"][k] for k in want} == want
    assert load_checkpoint(out, expect="plt").train_config.lr_schedule == "cosine"
    assert main([*argv, "--lr-schedule", "linear"]) == 2
    assert "lr_schedule = 'linear' is not known; allowed: constant, cosine" in capsys.readouterr().err
