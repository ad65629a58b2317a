"""ACT (models/act.py, act_numpy.py): shapes, the stepper against the training forward pass,
temporal ensembling, batch invariance, checkpoints, configs, a tiny training."""

import numpy as np
import pytest
import torch

from lettersim.__main__ import main
from lettersim.models import (
    ACTConfig,
    ACTModel,
    TrainConfig,
    build_model,
    ensemble_weights,
    fit,
    load_checkpoint,
    save_checkpoint,
    slave_master_arrays,
    temporal_ensemble,
)

SMALL_ACT = ACTConfig(
    history_steps=4, chunk_steps=3, d_model=16, n_heads=2, dim_feedforward=32, latent_dim=4, clock_token=False
)
TINY = TrainConfig(epochs=30, batch_windows=16, lr=3e-3, val_every=10)


@pytest.fixture(scope="module")
def trained(small):
    """A tiny training of a small ACT with its CVAE (True), without (False), and with the clock token."""
    out = {}
    for key, changes in ((True, {}), (False, {"use_vae": False}), ("clock", {"clock_token": True})):
        model = ACTModel(ACTConfig(**{**SMALL_ACT.__dict__, **changes}), seed=0)
        cfg = TrainConfig(**{**TINY.__dict__, **model.train_config_changes()})
        out[key] = (model, fit(model, small, cfg, progress=False))
    return out


def _run(stepper, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feed whole trials x (n, T, 9) tick by tick; the outputs (n, T, 9) and chunks (n, T, k, 9)."""
    stepper.reset(x.shape[0])
    outs, chunks = [], []
    for t in range(x.shape[1]):
        outs.append(stepper.step(x[:, t, 0:3], x[:, t, 3:6], x[:, t, 6:9]))
        chunks.append(stepper.last_chunk.copy())
    return np.stack(outs, 1), np.stack(chunks, 1)


def test_the_clock_token_reads_the_time_since_the_letter_began():
    model = ACTModel(ACTConfig(**{**SMALL_ACT.__dict__, "clock_token": True}))
    assert model.config.n_tokens == 1 + 1 + 4 and model.enc_pos.shape == (6, 16)
    x = torch.zeros(2, 4, 9)
    a, b = model(x, None, torch.tensor([0.0, 0.0])), model(x, None, torch.tensor([0.0, 7.5]))
    assert torch.equal(a[0], b[0]) and not torch.allclose(a[1], b[1])
    data = np.random.default_rng(0).standard_normal((1, 12, 9))
    model.normaliser = model.fit_normaliser(data, data)
    step = model.stepper()
    step.reset(1)
    for t in range(12):
        step.cell_step(data[:, t])
    # the 12th chunk is that of the 12th window at 11 model periods
    np.testing.assert_allclose(step.last_chunk, model.chunks(data)[:, 11], atol=1e-5)
    hist = torch.from_numpy(model.normaliser["x"](data[:, 8:12]).astype(np.float32))
    with torch.no_grad():
        want = model(hist, None, torch.tensor([11 * 0.02])).numpy()
        other = model(hist, None, torch.tensor([0.0])).numpy()
    np.testing.assert_allclose(step.last_chunk, want, atol=1e-5)
    assert np.abs(want - other).max() > 1e-4


def test_a_chunk_from_the_last_sample_starts_there_and_the_stepper_agrees():
    """from_last_sample: at the start the skip is the identity, so a decoder that outputs zeros gives
    the slave's last sample in every chunk step; the NumPy stepper runs the same skip."""
    assert SMALL_ACT.from_last_sample  # the default
    model = ACTModel(SMALL_ACT, seed=0)
    plain = ACTModel(ACTConfig(**{**SMALL_ACT.__dict__, "from_last_sample": False}), seed=0)
    x = torch.randn(3, 4, 9)
    with torch.no_grad():
        np.testing.assert_allclose((model(x) - plain(x)).numpy(), x[:, -1:].expand(-1, 3, -1).numpy(), atol=1e-6)
        model.skip.weight.mul_(0.5)  # a trained skip, not the identity
    data = np.random.default_rng(1).standard_normal((2, 10, 9))
    model.normaliser = model.fit_normaliser(data, data)
    _, chunks = _run(model.stepper(), data)
    np.testing.assert_allclose(chunks[:, -1], model.chunks(data)[:, 9], atol=1e-5)
    with pytest.raises(ValueError, match="from_last_sample = 1 must be True or False"):
        ACTConfig(from_last_sample=1)


def test_shapes_and_windows(small):
    model = ACTModel(SMALL_ACT)
    assert model(torch.zeros(5, 4, 9)).shape == (5, 3, 9)
    assert model(torch.zeros(5, 4, 9), torch.ones(5, 4)).shape == (5, 3, 9)
    mu, log_var = model.posterior(torch.zeros(5, 9), torch.zeros(5, 3, 9))
    assert mu.shape == log_var.shape == (5, 4)
    x, y = slave_master_arrays(small)
    model.normaliser = model.fit_normaliser(x, y)
    s = model.prepare(x, y)
    t = x.shape[1] - 1
    assert s["x"].shape == s["y"].shape == (6, 3 + t + 2, 9) and s["pad"].shape == (6, 3 + t + 2)
    assert model.train_config_changes() == {"window_len": 6, "input_noise": 0.1}
    # a window's inputs end at the sample whose next master is the chunk's first target
    trial, start = torch.tensor([1]), torch.tensor([100])
    norm = model.normaliser
    np.testing.assert_allclose(s["x"][1, 100 + 3].numpy(), norm["x"](x[1, 100]), atol=1e-6)
    np.testing.assert_allclose(s["y"][1, 100 + 3].numpy(), norm["y"](y[1, 101]), atol=1e-6)
    # the history before the trial's start is its first sample
    np.testing.assert_array_equal(s["x"][:, 0], s["x"][:, 3])
    assert not s["pad"][:, : 3 + t].any() and s["pad"][:, 3 + t :].all()
    assert model.chunks(x[:2, :20]).shape == (2, 20, 3, 9)
    assert np.isfinite(model.window_loss(s, trial, start, 6).item())


def test_padded_targets_are_left_out_of_the_loss(small):
    model = ACTModel(ACTConfig(**{**SMALL_ACT.__dict__, "use_vae": False}))
    x, y = slave_master_arrays(small)
    model.normaliser = model.fit_normaliser(x, y)
    s = model.prepare(x, y)
    last = torch.tensor([x.shape[1] - 2])  # the last sample: only its first target is real
    base = model.window_loss(s, torch.tensor([0]), last, 6).item()
    moved = dict(s, y=s["y"].clone())
    moved["y"][0, -2:] += 5.0  # the two padded targets
    assert model.window_loss(moved, torch.tensor([0]), last, 6).item() == base
    moved["y"][0, -3] += 5.0  # the real one
    assert model.window_loss(moved, torch.tensor([0]), last, 6).item() > base + 1.0


def test_ensemble_weights_and_whole_trial_ensemble_by_hand():
    m = 0.3
    np.testing.assert_allclose(ensemble_weights(3, m), [1.0, np.exp(-0.3), np.exp(-0.6)], rtol=1e-15)
    # chunk made at tick s predicts value 10 s + j for its element j (steps s + 1 + j)
    t_len, k = 5, 3
    chunks = np.array([[[[10.0 * s + j] for j in range(k)] for s in range(t_len)]])  # (1, T, k, 1)
    out = temporal_ensemble(chunks, m)[0, :, 0]
    assert out[0] == 0.0  # only chunk 0, element 0
    w = np.exp(-m)
    assert out[1] == pytest.approx((1 * 1.0 + w * 10.0) / (1 + w))  # chunk 0 (oldest) element 1, chunk 1 element 0
    hand = (1 * 2.0 + w * 11.0 + w * w * 20.0) / (1 + w + w * w)  # chunks 0, 1, 2: oldest weighted most
    assert out[2] == pytest.approx(hand) and out[4] == pytest.approx(
        (1 * 22.0 + w * 31.0 + w * w * 40.0) / (1 + w + w * w)
    )


def test_stepper_ensembles_its_chunks_as_by_hand():
    model = ACTModel(SMALL_ACT)
    x = np.random.default_rng(0).standard_normal((2, 8, 9))
    model.normaliser = model.fit_normaliser(x, x)
    step = model.stepper()
    step.reset(2)
    chunks = []
    for t in range(6):
        out = step.cell_step(x[:, t])
        chunks.append(step.last_chunk.astype(float))
        ages = range(min(t, 2), -1, -1)  # j, oldest first
        w = [np.exp(-0.01 * i) for i in range(len(ages))]
        hand = sum(wi * chunks[t - j][:, j] for wi, j in zip(w, ages, strict=True)) / sum(w)
        np.testing.assert_allclose(out, model.normaliser["y"].inverse(hand), rtol=1e-12)


@pytest.mark.parametrize("key", [True, False, "clock"])
def test_stepper_equals_the_training_forward_pass(trained, small, key):
    model, hist = trained[key]
    x, _ = slave_master_arrays(small)
    xv = x[list(hist.val_trials[:2]), :200]
    out, chunks = _run(model.stepper(), xv)
    np.testing.assert_allclose(chunks, model.chunks(xv), rtol=0, atol=1e-5)  # float32 rounding
    full = model.predict(xv)
    scale = np.ptp(full, axis=(0, 1))
    assert np.max(np.abs(out - full) / scale) < 1e-5


@pytest.mark.parametrize("key", [True, "clock"])
def test_a_world_is_the_same_alone_and_in_a_batch(trained, small, key):
    model, _ = trained[key]
    x, _ = slave_master_arrays(small)
    step = model.stepper()
    alone, _ = _run(step, x[3:4, :60])
    batch, _ = _run(step, x[:, :60])
    pair, _ = _run(step, x[2:4, :60])
    assert np.array_equal(alone[0], batch[3]) and np.array_equal(alone[0], pair[1])


def test_checkpoint_round_trip_is_bit_identical(trained, small, tmp_path):
    model, hist = trained[True]
    path = save_checkpoint(tmp_path / "act.pt", model, None, hist)
    ck = load_checkpoint(path, expect="act")
    assert ck.model.config == model.config
    for key, v in model.state_dict().items():
        assert torch.equal(ck.model.state_dict()[key], v)
    x, _ = slave_master_arrays(small)
    a, _ = _run(model.stepper(), x[:2, :40])
    b, _ = _run(ck.model.stepper(), x[:2, :40])
    assert np.array_equal(a, b)


def test_tiny_training_cuts_the_loss_with_and_without_cvae(trained):
    for key in (True, False, "clock"):
        hist = trained[key][1]
        assert hist.val_loss[-1] < 0.7 * hist.val_loss[0]
    assert trained[True][0].name == "ACT" and trained[False][0].name == "ACT (no CVAE)"


def test_same_seed_same_weights(small):
    cfg = TrainConfig(**{**TINY.__dict__, "epochs": 3, "val_per_height": 0, "window_len": 6})
    weights = []
    for _ in range(2):
        model = ACTModel(SMALL_ACT, seed=1)
        fit(model, small, cfg, progress=False)
        weights.append(model.state_dict())
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("history_steps", 0, r"history_steps = 0 is out of range; allowed: whole numbers in \[1, 500\]"),
        ("chunk_steps", 2.5, r"chunk_steps = 2\.5 is out of range"),
        ("n_heads", 3, r"d_model = 64 must be a multiple of n_heads = 3"),
        ("kl_weight", -1.0, r"kl_weight = -1\.0 \(dimensionless\) is out of range; allowed: \[0\.0, 1000\.0\]"),
        ("dropout", 1.0, r"dropout = 1\.0 \(probability\) is out of range; allowed: \[0\.0, 0\.9\]"),
        ("temporal_ensemble_coeff", float("nan"), r"temporal_ensemble_coeff = nan per chunk step is out of range"),
        ("model_period_s", 0.0, r"model_period_s = 0\.0 s is out of range; allowed: \[0\.001, 1\.0\] s"),
        ("use_vae", 1, r"use_vae = 1 must be True or False"),
        ("clock_token", "yes", r"clock_token = 'yes' must be True or False"),
        ("letter_s", 0.0, r"letter_s = 0\.0 s is out of range; allowed: \[0\.1, 600\.0\] s"),
    ],
)
def test_bad_config_values_are_rejected_with_their_range(field, value, match):
    with pytest.raises(ValueError, match=match):
        ACTConfig(**{field: value})


def test_cli_trains_and_the_checkpoint_loads_by_itself(small, tmp_path, capsys):
    small.save(tmp_path / "demos" / "demos_20ms")
    out = tmp_path / "act.pt"
    argv = ["train", "--model", "act", "--data", str(tmp_path / "demos"), "--out", str(out), "--epochs", "2", "--json"]
    assert main(argv) == 0
    capsys.readouterr()
    ck = load_checkpoint(out)
    assert isinstance(ck.model, ACTModel) and ck.train_config.window_len == 59  # H + k - 1 of the defaults
    assert ck.train_config.input_noise == 0.1 and ck.model.config.clock_token and ck.model.config.from_last_sample
    assert build_model("act").config == ACTConfig()
