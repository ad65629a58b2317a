import json
from dataclasses import asdict

import numpy as np
import pytest

import lettersim
from lettersim import spectrum
from lettersim.collect import collect
from lettersim.data import Dataset, DatasetError, MinMax, band_split, g_low_rad_s, resample
from lettersim.data.demo import CHANNELS
from lettersim.operator import HumanConfig
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, Gains


@pytest.fixture(scope="module")
def small():
    return collect([10.0, 70.0], trials=1, duration_s=0.6, control_params=(TRUE_MASTER, TRUE_SLAVE), progress=False)


def test_dataset_round_trip(small, tmp_path):
    npz, sidecar = small.save(tmp_path / "d")
    back = Dataset.load(tmp_path / "d")
    assert len(back) == 2 and back.period_s == 1e-3
    np.testing.assert_array_equal(back.heights_mm, [10.0, 70.0])
    np.testing.assert_allclose(back[1].theta_s, small[1].theta_s, rtol=1e-6, atol=1e-7)  # float32 on disk
    meta = json.loads(sidecar.read_text())
    assert meta["lettersim_version"] == lettersim.__version__ and meta["seed"] == 0
    assert meta["heights_mm"] == [10.0, 70.0] and meta["trials_per_height"] == 1 and meta["duration_s"] == 0.6
    assert meta["gains"] == json.loads(json.dumps(Gains().__dict__)) and meta["control_period_s"] == 1e-3
    assert meta["control_params"] == {"master": TRUE_MASTER.as_dict(), "slave": TRUE_SLAVE.as_dict()}
    assert meta["channels"] == CHANNELS and meta["n_demos"] == 2 and meta["npz_file"] == "d.npz"
    assert meta["operator"] == {"preset": "today", "config": asdict(HumanConfig())}  # who wrote it
    assert meta["channels"]["tau_res_s"] == "N m"
    assert not list(tmp_path.glob(".*tmp"))  # atomic writes leave nothing behind


def test_corrupted_truncated_and_mismatched_files_are_named(small, tmp_path):
    npz, sidecar = small.save(tmp_path / "d")
    raw = npz.read_bytes()
    npz.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DatasetError, match=r"d\.npz.*truncated, corrupted"):
        Dataset.load(tmp_path / "d")
    npz.write_bytes(raw[:100] + bytes([raw[100] ^ 0xFF]) + raw[101:])
    with pytest.raises(DatasetError, match=r"d\.npz"):
        Dataset.load(tmp_path / "d")
    other, _ = Dataset(small.demos[:1], {}).save(tmp_path / "other")
    npz.write_bytes(other.read_bytes())  # a valid npz, but not the one the sidecar describes
    with pytest.raises(DatasetError, match="SHA-256"):
        Dataset.load(tmp_path / "d")
    sidecar.write_text("{not json")
    with pytest.raises(DatasetError, match=r"d\.json.*not valid JSON"):
        Dataset.load(tmp_path / "d")
    with pytest.raises(DatasetError, match="no such file"):
        Dataset.load(tmp_path / "missing")


def test_resampling_keeps_a_sine_below_nyquist():
    t = np.arange(15000) * 1e-3
    x = np.sin(2 * np.pi * 2.0 * t)  # 2 Hz, well below the 25 Hz Nyquist of 20 ms
    y = resample(x, 1e-3, 20e-3)
    assert len(y) == 750
    ty = np.arange(750) * 20e-3
    np.testing.assert_allclose(y[20:-20], np.sin(2 * np.pi * 2.0 * ty[20:-20]), atol=0.01)


def test_resampling_removes_what_would_alias():
    t = np.arange(15000) * 1e-3
    y = resample(np.sin(2 * np.pi * 40.0 * t), 1e-3, 20e-3)  # 40 Hz > 25 Hz Nyquist
    assert np.abs(y[20:-20]).max() < 0.05


@pytest.mark.parametrize("zero_phase", [False, True])
def test_band_split_sums_back_and_separates(zero_phase):
    t = np.arange(20000) * 1e-3
    slow, fast = np.sin(0.5 * t), 0.3 * np.sin(60.0 * t)
    g = g_low_rad_s(0.4)
    low, high = band_split(slow + fast, 1e-3, g, zero_phase=zero_phase)
    np.testing.assert_allclose(low + high, slow + fast, atol=1e-12)
    # what a first-order g / (s + g) must leave: |1 - H| of the slow sine plus |H| of the fast
    h = (lambda w: g / (1j * w + g)) if not zero_phase else (lambda w: g**2 / (w**2 + g**2))
    bound = abs(1 - h(0.5)) + 0.3 * abs(h(60.0))
    mid = slice(3000, -3000)  # away from the start-up (causal) and both ends (zero-phase)
    assert np.abs(low[mid] - slow[mid]).max() < 1.05 * bound
    assert np.abs(high[mid] - fast[mid]).max() < 1.05 * bound


def test_g_low_of_the_paper():
    assert g_low_rad_s(0.4) == pytest.approx(7.85, abs=0.01)
    with pytest.raises(ValueError, match="rad/s"):
        band_split(np.zeros(10), 0.4, 10.0)  # above Nyquist for a 400 ms period


def test_minmax_is_fitted_on_training_data_only():
    train = np.array([[0.0, 10.0], [2.0, 30.0]])
    mm = MinMax.fit(train)
    np.testing.assert_allclose(mm(train), [[0, 0], [1, 1]])
    np.testing.assert_allclose(mm([[4.0, 50.0]]), [[2.0, 2.0]])  # test data may leave [0, 1]
    np.testing.assert_allclose(mm.inverse(mm(train)), train)
    back = MinMax.from_dict(mm.to_dict())
    assert np.array_equal(back.lo, mm.lo) and np.array_equal(back.hi, mm.hi)
    with pytest.raises(ValueError, match="NaN"):
        MinMax.fit(np.array([[np.nan, 1.0]]))


def test_spectrum_energy_and_suggested_period():
    t = np.arange(30000) * 1e-3
    slow = np.sin(1.0 * t)[:, None]
    fast = np.sin(100.0 * t)[:, None]
    assert spectrum.energy_below(slow, 1e-3, 7.85)[0] > 0.95
    assert spectrum.energy_below(fast, 1e-3, 7.85)[0] < 0.05
    # a 100 rad/s sine needs pi / T > 100 rad/s: T < 31 ms
    assert spectrum.suggest_period(fast, 1e-3)[0] < 0.032
    assert spectrum.suggest_period(slow, 1e-3)[0] > 0.3


def test_collect_alias_for_notebook_03():
    import lettersim.collect
    import lettersim.data.collect

    assert lettersim.data.collect.collect is lettersim.collect.collect
