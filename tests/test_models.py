"""Models and training: CONV, PLT, MD (Table III), fit, checkpoints, the one-step form."""

import json

import numpy as np
import pytest
import torch

from lettersim.__main__ import main
from lettersim.data import band_split, g_low_rad_s
from lettersim.data.windows import fixed_windows, gather, hold_index, sample_windows
from lettersim.models import (
    CLOCK_MODELS,
    MODELS,
    QUICK_RECIPE_WINDOWS,
    CheckpointError,
    MDConfig,
    MDModel,
    MultiRateConfig,
    MultiRateLSTM,
    TrainConfig,
    build_model,
    combine_low,
    evaluate,
    fit,
    load_checkpoint,
    save_checkpoint,
    slave_master_arrays,
    split_trials,
)
from lettersim.models import checkpoint as checkpoint_module
from lettersim.paths import data_path

SHIPPED = data_path("demos", "demos_20ms")
TINY = TrainConfig(epochs=40, batch_windows=20, window_len=100, lr=1e-2, val_every=10)


@pytest.fixture(scope="module")
def trained(small):
    """A tiny training of each model, with its History."""
    out = {}
    for name in ("conv", "plt", "md"):
        model = build_model(name, seed=0)
        out[name] = (model, fit(model, small, TINY, progress=False))
    return out


def test_table_iii_shapes(small):
    x, y = slave_master_arrays(small)
    assert x.shape == y.shape == (6, 750, 9)
    for name in ("conv", "plt", "md"):
        model = build_model(name)
        nets = [model.net] if name != "md" else [model.rnn_low, model.rnn_high]
        for net in nets:
            assert (net.lstm.input_size, net.lstm.hidden_size, net.lstm.num_layers) == (9, 50, 2)
            assert (net.head.in_features, net.head.out_features) == (50, 9)
        model.normaliser = model.fit_normaliser(x, y)
        streams = model.prepare(x, y)
        assert model.stream_steps(streams) == 749  # the last sample is only a target
        trial, start = sample_windows(torch.Generator().manual_seed(0), 6, 749, batch=5, length=300)
        loss = model.window_loss(streams, trial, start, 300)
        assert loss.shape == () and loss.item() > 0
        assert model.predict(x[:2]).shape == (2, 750, 9)
    md = build_model("md")
    md.normaliser = md.fit_normaliser(x, y)
    streams = md.prepare(x, y)
    assert streams["x_high"].shape == (6, 749, 9) and streams["x_low"].shape == (6, 37, 9)  # 38 boundaries
    high, low = md(streams["x_high"][:, :300], streams["x_low"][:, :15])
    assert high.shape == (6, 300, 9) and low.shape == (6, 15, 9)


def test_sampler_draws_the_paper_s_windows():
    gen = torch.Generator().manual_seed(3)
    trial, start = sample_windows(gen, 45, 749, batch=100, length=300)
    assert trial.shape == start.shape == (100,)
    assert 0 <= trial.min() and trial.max() < 45 and 0 <= start.min() and start.max() <= 449
    x = torch.arange(45 * 749, dtype=torch.float32).reshape(45, 749, 1)
    w = gather(x, trial, start, 300)
    assert w.shape == (100, 300, 1)
    np.testing.assert_array_equal(w[7, :, 0], x[trial[7], start[7] : start[7] + 300, 0])
    vt, vs = fixed_windows(3, 749, 300)
    assert len(vt) == 30 and vs.max() == 449 and vs.min() == 0


def test_plt_held_inputs_change_only_at_400_ms_boundaries():
    model = MultiRateLSTM(MultiRateConfig())  # PLT: theta and dtheta every 400 ms, tau every 20 ms
    assert model.config.periods_steps == (20, 20, 1) and model.name == "PLT"
    x = np.random.default_rng(0).standard_normal((2, 130, 9))
    held = model.hold(x)
    k = np.arange(130)
    changes = np.flatnonzero(np.any(held[:, 1:, :6] != held[:, :-1, :6], axis=(0, 2))) + 1
    np.testing.assert_array_equal(changes, k[(k % 20 == 0) & (k > 0)])
    np.testing.assert_array_equal(held[:, :, :6], x[:, 20 * (k // 20), :6])  # the latest boundary <= k
    np.testing.assert_array_equal(held[:, :, 6:], x[:, :, 6:])
    np.testing.assert_array_equal(hold_index(45, 20)[[0, 19, 20, 39, 40, 44]], [0, 0, 20, 20, 40, 40])
    conv = MultiRateLSTM(MultiRateConfig.conv())
    assert conv.name == "CONV" and np.array_equal(conv.hold(x), x)


def test_plt_ignores_angles_between_boundaries_but_not_torques(trained, small):
    model, _ = trained["plt"]
    x, _ = slave_master_arrays(small)
    x = x[:1]
    base = model.predict(x)
    bumped = x.copy()
    bumped[:, 25, 0:6] += 0.1  # theta, dtheta at 500 ms: between the 400 and 800 ms boundaries
    np.testing.assert_array_equal(model.predict(bumped), base)
    bumped = x.copy()
    bumped[:, 25, 6] += 0.05  # tau_1 at 500 ms
    diff = np.abs(model.predict(bumped) - base).max(axis=(0, 2))
    assert diff[:25].max() == 0 and diff[25] > 0  # causal, and tau is seen at once


def test_md_bands_sum_back_to_the_input(small):
    model = MDModel()
    assert model.config.g_low_rad_s == pytest.approx(g_low_rad_s(0.4)) == pytest.approx(7.854, abs=1e-3)
    x, _ = slave_master_arrays(small)
    low, high = model.split(x)
    np.testing.assert_allclose(low + high, x, rtol=0, atol=1e-12)
    ref_low, _ = band_split(x[0], 0.02, g_low_rad_s(0.4), zero_phase=False)  # causal Tustin LPF
    np.testing.assert_allclose(low[0], ref_low, atol=1e-12)
    np.testing.assert_array_equal(model.low_stream(low)[:, 3], low[:, 60])  # 400 ms boundaries
    later = x.copy()
    later[:, 100:] += 1.0
    np.testing.assert_array_equal(model.split(later)[0][:, :100], low[:, :100])  # causal split
    t = np.arange(750) * 0.02
    slow, fast = np.sin(1.0 * t), 0.1 * np.sin(60.0 * t)  # 1 rad/s and 60 rad/s around g_LOW = 7.85
    lo_slow, lo_fast = band_split(slow, 0.02, g_low_rad_s(0.4))[0], band_split(fast, 0.02, g_low_rad_s(0.4))[0]
    assert np.std(lo_slow[100:] - slow[100:]) < 0.2 * np.std(slow)  # first order: |1 - G(1j)| = 0.13
    assert np.std(lo_fast[100:]) < 0.2 * np.std(fast)  # |G(60j)| = 0.13


def test_low_band_combination_hold_and_interpolation():
    r, n = 20, 100
    ramp = np.arange(n + r + 1, dtype=float)[None, :, None] * np.ones((1, 1, 9))  # the low band, step by step
    p = ramp[:, r::r]  # a perfect RNN_LOW: output j predicts the value at step r (j + 1)
    interp = combine_low(p, n, r, "interp")
    hold = combine_low(p, n, r, "hold")
    truth = ramp[:, 1 : n + 1]  # row k predicts step k + 1
    np.testing.assert_allclose(interp[:, r:], truth[:, r:], atol=1e-12)  # exact after the first period
    assert np.abs(hold - truth).max() == r - 1  # the hold is a staircase up to one period of slope
    np.testing.assert_array_equal(hold[:, r - 1], interp[:, r - 1])  # both reach p[j] at the boundary


def test_tiny_training_cuts_the_loss(trained):
    for name, (_, hist) in trained.items():
        assert len(hist.train_loss) == 40 and hist.val_epochs[0] == 0 and hist.val_epochs[-1] == 40
        assert hist.final_train_loss < 0.25 * hist.train_loss[0], name
        assert hist.val_loss[-1] < 0.25 * hist.val_loss[0], name
        assert len(hist.val_trials) == 3  # one per height


def test_validation_split_is_one_per_height_and_seeded(small):
    train, val = split_trials(small.heights_mm, 1, seed=0)
    assert sorted(small.heights_mm[val].tolist()) == [10.0, 40.0, 70.0]
    assert len(train) == 3 and not set(train) & set(val)
    assert any(not np.array_equal(split_trials(small.heights_mm, 1, seed=s)[1], val) for s in range(1, 6))
    with pytest.raises(ValueError, match="leaves no training trial"):
        split_trials(small.heights_mm, 2)


def test_same_seed_same_weights(small):
    cfg = TrainConfig(epochs=3, batch_windows=8, window_len=50, val_every=2)
    a, b, c = build_model("md", seed=1), build_model("md", seed=1), build_model("md", seed=2)
    ha, hb = fit(a, small, cfg, progress=False), fit(b, small, cfg, progress=False)
    fit(c, small, TrainConfig(epochs=3, batch_windows=8, window_len=50, seed=1), progress=False)
    sa, sb, sc = a.state_dict(), b.state_dict(), c.state_dict()
    for name, pa in sa.items():
        pb, pc = sb[name], sc[name]
        assert torch.equal(pa, pb), name
        assert not torch.equal(pa, pc), name
    np.testing.assert_array_equal(ha.train_loss, hb.train_loss)


def test_chunks_run_the_same_update_as_one_piece(small):
    """Splitting a mini-batch over threads changes only float rounding, not the update."""
    one, two = build_model("plt"), build_model("plt")
    fit(one, small, TrainConfig(epochs=2, batch_windows=8, window_len=50, chunks=1), progress=False)
    fit(two, small, TrainConfig(epochs=2, batch_windows=8, window_len=50, chunks=2), progress=False)
    for pa, pb in zip(one.parameters(), two.parameters(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("name", ["conv", "plt", "md"])
def test_stepper_reproduces_the_sequence_forward(trained, small, name):
    model, hist = trained[name]
    x, _ = slave_master_arrays(small)
    xv = x[list(hist.val_trials[:2])]  # held-out trials
    full = model.predict(xv)  # (2, 750, 9)
    step = model.stepper()
    step.reset(2)
    out = np.stack([step.step(xv[:, k, 0:3], xv[:, k, 3:6], xv[:, k, 6:9]) for k in range(750)], axis=1)
    scale = np.ptp(full, axis=(0, 1))  # per channel
    assert np.max(np.abs(out - full) / scale) < 1e-5
    step.reset(2)  # reset starts the trial again
    np.testing.assert_allclose(step.cell_step(xv[:, 0]), full[:, 0], rtol=0, atol=1e-5 * scale.max())
    with pytest.raises(ValueError, match=r"expected \(2, 9\)"):
        step.cell_step(xv[:1, 0])


def test_checkpoint_round_trip_and_mismatches(trained, small, tmp_path):
    model, hist = trained["md"]
    path = save_checkpoint(tmp_path / "md.pt", model, TINY, hist, meta={"note": "tiny"})
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically
    ck = load_checkpoint(path, expect="md")
    assert ck.train_config == TINY and ck.model.config == model.config and ck.meta == {"note": "tiny"}
    np.testing.assert_array_equal(ck.history.val_loss, hist.val_loss)
    for key, mm in model.normaliser.items():
        np.testing.assert_array_equal(ck.model.normaliser[key].lo, mm.lo)
    x, _ = slave_master_arrays(small)
    np.testing.assert_array_equal(ck.model.predict(x[:1]), model.predict(x[:1]))
    with pytest.raises(CheckpointError, match="holds a MD model, expected PLT"):
        load_checkpoint(path, expect="plt")
    with pytest.raises(CheckpointError, match="no such file"):
        load_checkpoint(tmp_path / "missing.pt")
    raw = path.read_bytes()
    (tmp_path / "cut.pt").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(CheckpointError, match=r"cut\.pt: cannot be read"):
        load_checkpoint(tmp_path / "cut.pt")
    payload = torch.load(path, weights_only=True)
    bad = dict(payload, lettersim_version="0.0.1")
    torch.save(bad, tmp_path / "old.pt")
    with pytest.raises(CheckpointError, match=r"written by lettersim 0\.0\.1.*train it again"):
        load_checkpoint(tmp_path / "old.pt")
    bad = dict(payload, model_config=dict(payload["model_config"], hidden_size=20))
    torch.save(bad, tmp_path / "shape.pt")
    with pytest.raises(CheckpointError, match="weights do not fit its MD config"):
        load_checkpoint(tmp_path / "shape.pt")
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="format 'something-else'"):
        load_checkpoint(tmp_path / "other.pt")
    with pytest.raises(ValueError, match="no normaliser"):
        save_checkpoint(tmp_path / "fresh.pt", build_model("plt"))
    assert checkpoint_module.FORMAT in payload["format"]


@pytest.mark.parametrize("content", [b"junk", b"junk\n", b"\x80\x02}q\x00.", b"", b'{"a": 1}'])
def test_a_file_that_is_no_checkpoint_is_one_line_naming_it(content, tmp_path, capsys):
    from lettersim.__main__ import main

    path = tmp_path / "model.pt"
    path.write_bytes(content)
    with pytest.raises(CheckpointError, match=r"model\.pt: cannot be read as a checkpoint \(.*\); expected a file"):
        load_checkpoint(path)
    assert main(["evaluate", "--model", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: cannot be read as a checkpoint (") and err.count("\n") == 1
    assert err.endswith("; expected a file written by `python -m lettersim train`\n")


def test_bad_configs_are_clear_errors(small):
    with pytest.raises(ValueError, match=r"theta_period_s = 0\.03 s must be a whole multiple of the 0\.02 s model"):
        MultiRateConfig(theta_period_s=0.03)
    with pytest.raises(ValueError, match="tau_period_s = 0"):
        MultiRateConfig(tau_period_s=0)
    with pytest.raises(ValueError, match=r"long_period_s = 0\.45 s must be a whole multiple"):
        MDConfig(long_period_s=0.45)
    with pytest.raises(ValueError, match=r"cutoff_rad_s = 10\.0 rad/s is out of range; allowed: \(0, 7\.854\] rad/s"):
        MDConfig(cutoff_rad_s=10.0)
    with pytest.raises(ValueError, match="cutoff_rad_s = -1"):
        MDConfig(cutoff_rad_s=-1.0)
    with pytest.raises(ValueError, match="combine = 'cubic'"):
        MDConfig(combine="cubic")
    with pytest.raises(ValueError, match="hidden_size = 0"):
        MultiRateConfig(hidden_size=0)
    with pytest.raises(ValueError, match="epochs = 0"):
        TrainConfig(epochs=0)
    with pytest.raises(ValueError, match="model = 'rnn'"):
        build_model("rnn")
    with pytest.raises(ValueError, match=r"window_len = 800 samples is out of range; allowed: \[1, 749\]"):
        fit(build_model("conv"), small, TrainConfig(epochs=1, window_len=800), progress=False)
    model = MultiRateLSTM(MultiRateConfig.conv(model_period_s=0.04))
    with pytest.raises(ValueError, match="sampled every 0.02 s"):
        fit(model, small, TrainConfig(epochs=1), progress=False)
    with pytest.raises(ValueError, match="no normaliser"):
        build_model("plt").stepper()
    assert MultiRateConfig(theta_period_s=0.2, dtheta_period_s=0.06).periods_steps == (10, 3, 1)  # any multiple


def test_cli_train_writes_checkpoint_and_summary(small, tmp_path, capsys):
    small.save(tmp_path / "demos" / "demos_20ms")
    out = tmp_path / "models" / "md.pt"
    argv = ["train", "--model", "md", "--data", str(tmp_path / "demos"), "--out", str(out), "--epochs", "2", "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["model"] == "MD" and summary["epochs"] == 2 and summary["seed"] == 0
    assert set(summary["one_step_rmse_val"]) == {"theta", "dtheta", "tau"}
    assert json.loads(out.with_suffix(".json").read_text())["final_val_loss"] == summary["final_val_loss"]
    ck = load_checkpoint(out, expect="md")
    assert ck.train_config.epochs == 2 and len(ck.history.train_loss) == 2
    assert main(["train", "--model", "plt", "--data", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert "no such file" in capsys.readouterr().err


def test_bench_train_prints_one_json_line(capsys):
    assert main(["bench", "train", "--json", "--steps", "1", "--worlds", "3"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["batch"] == "100x300"
    for key in ("plain_lstm_ms", "conv_ms", "md_ms", "plt_ms", "act_ms", "ar_ms"):
        assert result[key] > 0
    assert set(result["ratio_to_plain_lstm"]) == set(result["training_s"]) == set(MODELS)
    assert result["windows"]["act"] == "100x59" and result["windows"]["plt"] == "100x300"
    assert result["training_s"]["ar"] == pytest.approx(800 * result["ar_ms"] / 1e3, abs=0.1)  # AR: 800 updates
    # to the recipe's end: the updates and 101 validation passes (every 20 of 2000 updates, and after the last)
    assert result["epochs"]["plt"] == 2000
    assert all(result["recipe_end_s"][m] > result["training_s"][m] for m in MODELS)
    # the every-seed recipe: three 700-update trainings of each clock model
    assert result["ensemble_recipe"] == "3 x 700 updates" and set(result["ensemble_recipe_s"]) == set(CLOCK_MODELS)
    # the printed ms are rounded to 0.1 ms and the figures made from the unrounded ones: allow exactly that
    # rounding (half a printed unit of each ms, carried through) and half a unit of the figure's own
    half_ms = 0.05
    got_s = result["ensemble_recipe_s"]["plt-t"]
    assert got_s == pytest.approx(2100 * result["plt-t_ms"] / 1e3, abs=2100 * half_ms / 1e3 + 0.05)
    ratio = 2100 * result["md-t_ms"] / (2000 * result["plt_ms"])
    off = ratio * (half_ms / result["md-t_ms"] + half_ms / result["plt_ms"]) + 5e-4
    assert result["ensemble_recipe_to_plt_2000"]["md-t"] == pytest.approx(ratio, abs=off)
    # the quick recipe: the same three trainings with QUICK_RECIPE_WINDOWS windows an update, validation included
    assert result["quick_recipe"] == f"3 x 700 updates of {QUICK_RECIPE_WINDOWS}x300"
    assert result["quick_windows"] == {m: f"{QUICK_RECIPE_WINDOWS}x300" for m in CLOCK_MODELS}
    quick_ms = result["plt-t_quick_ms"]
    # its updates, and on top of them 3 x 36 validation passes (every 20 of 700 updates, and after the last)
    assert 2100 * (quick_ms - half_ms) / 1e3 < result["quick_recipe_s"]["plt-t"] < 1.5 * 2100 * quick_ms / 1e3
    step = result["quick_step_to_recipe_step"]["plt-t"]
    assert step == pytest.approx(quick_ms / result["plt-t_ms"], abs=quick_ms / result["plt-t_ms"] * 0.01 + 5e-4)


class _Oracle:
    """A stand-in model whose one-step prediction is known: the master's next sample, or the copy."""

    def __init__(self, dataset, how: str):
        self.x, self.y, self.how = *slave_master_arrays(dataset), how

    def predict(self, x):  # (N, T, 9) -> (N, T, 9); row k predicts y[:, k + 1]
        idx = [i for i in range(len(self.x)) if np.array_equal(self.x[i], x[0])][0]
        if self.how == "copy":  # the slave at k as the master at k + 1, torque negated
            return x * np.array([1.0] * 6 + [-1.0] * 3)
        return np.concatenate([self.y[idx : idx + len(x), 1:], self.y[idx : idx + len(x), -1:]], axis=1)


def test_evaluate_reports_errors_in_units(trained, small):
    model, hist = trained["plt"]
    ev = evaluate(model, small, hist.val_trials)
    assert ev["units"] == {"theta": "rad", "dtheta": "rad/s", "tau": "N m"}
    # known answers: the master's own next sample scores 0, the copy of the slave scores copy_rmse
    perfect = evaluate(_Oracle(small, "next"), small, [2, 3])
    assert perfect["rmse"] == {"theta": 0.0, "dtheta": 0.0, "tau": 0.0}
    copy = evaluate(_Oracle(small, "copy"), small, [2, 3])
    assert copy["rmse"] == copy["copy_rmse"] and min(copy["copy_rmse"].values()) > 0
    # the tiny training halves the error of the same network untrained, in every group
    untrained = build_model("plt", seed=0)
    untrained.normaliser = model.normaliser
    before = evaluate(untrained, small, hist.val_trials)["rmse"]
    assert all(ev["rmse"][g] < 0.5 * before[g] for g in before), (ev["rmse"], before)


def _streams(model, small):
    x, y = slave_master_arrays(small)
    model.normaliser = model.fit_normaliser(x, y)
    return model.prepare(x, y)


@pytest.mark.parametrize("name", ["plt", "md"])
def test_input_noise_perturbs_the_inputs_only_and_is_seeded(small, name):
    from lettersim.models.train import Trainer

    model = build_model(name)
    streams = _streams(model, small)
    cfg = TrainConfig(epochs=1, input_noise=0.3)
    a, b = Trainer(model, streams, cfg), Trainer(model, streams, cfg)
    try:
        na, nb = a.noisy_streams(), b.noisy_streams()
        for key, clean in streams.items():
            if key.startswith("x"):
                assert float((na[key] - clean).std()) == pytest.approx(0.3, rel=0.05), key
                assert torch.equal(na[key], nb[key]), key  # the same seed, the same noise
            else:
                assert na[key] is clean, key  # targets stay clean
        assert not torch.equal(a.noisy_streams()[model.main_stream], na[model.main_stream])  # fresh every step
        quiet = Trainer(model, streams, TrainConfig(epochs=1, input_noise=0.0))
        assert quiet.noisy_streams() is streams
    finally:
        for t in (a, b):
            t.close()


@pytest.mark.parametrize("name", ["conv", "md"])
def test_burn_in_leaves_the_first_steps_of_each_window_out(small, name):
    model = build_model(name)
    streams = _streams(model, small)
    trial, start = torch.tensor([0, 1]), torch.tensor([0, 40])
    full = model.window_loss(streams, trial, start, 100)
    assert torch.equal(model.window_loss(streams, trial, start, 100, 0), full)
    assert not torch.equal(model.window_loss(streams, trial, start, 100, 60), full)


def test_noise_and_burn_in_bad_values_are_clear_errors():
    with pytest.raises(ValueError, match=r"input_noise = -0.1 is out of range; allowed: \[0, 2\]"):
        TrainConfig(input_noise=-0.1)
    with pytest.raises(ValueError, match="burn_in = 300"):
        TrainConfig(burn_in=300)


@pytest.mark.parametrize("name", ["conv-t", "plt-t", "md-t"])
def test_clock_models_take_the_time_since_the_letter_began(small, name):
    from lettersim.models.train import Trainer

    model = build_model(name, seed=0)
    assert model.name == name.upper()
    fit(model, small, TrainConfig(epochs=3, batch_windows=8, window_len=100, val_every=1), progress=False)
    x, _ = slave_master_arrays(small)
    streams = model.prepare(x, x)
    clock = streams[model.main_stream][0, :, -1].numpy()
    assert streams[model.main_stream].shape[-1] == 10
    # row k is k model periods since the trial's start, in letters of 15 s
    np.testing.assert_allclose(clock[:4], np.arange(4) * 0.02 / 15.0, atol=1e-7)
    assert clock[-1] == pytest.approx((x.shape[1] - 2) * 0.02 / 15.0, rel=1e-6)
    trainer = Trainer(model, streams, TrainConfig(epochs=1, input_noise=0.3))
    try:
        noisy = trainer.noisy_streams()[model.main_stream]
    finally:
        trainer.close()
    assert torch.equal(noisy[..., -1], streams[model.main_stream][..., -1])  # the clock is never noised
    assert float((noisy[..., :9] - streams[model.main_stream][..., :9]).std()) == pytest.approx(0.3, rel=0.05)
    # online, the stepper's clock counts the steps since reset: the same outputs as the whole sequence
    full = model.predict(x[:2])
    step = model.stepper()
    step.reset(2)
    out = np.stack([step.cell_step(x[:2, k]) for k in range(x.shape[1])], axis=1)
    assert np.max(np.abs(out - full) / np.ptp(full, axis=(0, 1))) < 1e-5
    # and the clock matters: the same slave samples at another time give another output
    later = model.stepper()
    later.reset(2)
    later.k = 300
    assert np.abs(later.cell_step(x[:2, 0]) - out[:, 0]).max() > 1e-4


def test_the_step_clock_is_the_sequence_clock_one_row_at_a_time():
    from lettersim.models import MDConfig, MultiRateConfig, with_clock
    from lettersim.models.clock import StepClock
    from lettersim.models.net import check_step_input

    x = np.random.default_rng(0).normal(size=(3, 40, 9))
    for config in (MultiRateConfig(clock=True, letter_s=1.5), MDConfig(clock=True, letter_s=1.5)):
        whole, clock = with_clock(x, config.model_period_s, config.letter_s), StepClock(config)
        rows = np.stack([clock.append(x[:, k], k) for k in range(x.shape[1])], axis=1)
        assert rows.shape == (3, 40, 10) and np.array_equal(rows[..., :9], x)
        np.testing.assert_allclose(rows[..., 9], whole[..., 9], rtol=1e-14, atol=0)
        assert rows[0, 30, 9] == pytest.approx(30 * 0.02 / 1.5)
    first = x[:, 0]
    assert StepClock(MultiRateConfig()).append(first, 7) is first  # no clock: the input as it is
    with pytest.raises(ValueError, match="call reset"):
        check_step_input(x[:, 0], 0)
    with pytest.raises(ValueError, match=r"shape \(3, 8\); expected \(3, 9\) after reset\(3\)"):
        check_step_input(x[:, 0, :8], 3)


def test_clock_model_checkpoint_round_trip(small, tmp_path):
    from lettersim.models import load_checkpoint, save_checkpoint

    model = build_model("plt-t", seed=1)
    fit(model, small, TrainConfig(epochs=2, batch_windows=8, window_len=100, val_every=1), progress=False)
    path = save_checkpoint(tmp_path / "plt-t.pt", model)
    back = load_checkpoint(path, expect="plt-t").model
    assert back.config.clock and back.name == "PLT-T"
    x, _ = slave_master_arrays(small)
    np.testing.assert_array_equal(back.predict(x[:1]), model.predict(x[:1]))
    assert not load_checkpoint(path).model.config == build_model("plt").config
