"""The shipped dataset is what `python -m lettersim collect` makes: regenerate one trial and compare."""

import numpy as np
import pytest

from lettersim.data import CHANNELS, Dataset
from lettersim.operator import teleoperate
from lettersim.params import ArmParams, Gains
from lettersim.paths import data_path

SHIPPED = data_path("demos", "demos_20ms")


@pytest.fixture(scope="module")
def shipped():
    return Dataset.load(SHIPPED)


def test_the_shipped_dataset_is_the_paper_s(shipped):
    assert len(shipped) == 45 and shipped.period_s == pytest.approx(0.02)
    assert sorted(set(shipped.heights_mm.tolist())) == [10.0, 40.0, 70.0]
    assert all(len(shipped.at_height(h)) == 15 for h in (10.0, 40.0, 70.0))
    assert len(shipped[0]) == 750  # 15 s every 20 ms, as in Sec. IV-C
    assert all(d.meta["letter"]["legible"] for d in shipped)
    assert SHIPPED.with_suffix(".npz").stat().st_size < 25e6


@pytest.mark.parametrize("trial", [17])
def test_one_trial_regenerates_bit_for_bit(shipped, trial):
    meta = shipped.meta
    params = meta["control_params"]
    master, slave = ArmParams.from_dict(params["master"]), ArmParams.from_dict(params["slave"])
    d = shipped[trial]
    again = teleoperate(
        [d.paper_height_mm],
        meta["duration_s"],
        seed=meta["seed"],
        trial_ids=[d.meta["trial_id"]],
        gains=Gains(**meta["gains"]),
        control_master=master,
        control_slave=slave,
        progress=False,
    )[0].resample(shipped.period_s)
    for name in CHANNELS:
        np.testing.assert_array_equal(
            getattr(again, name).astype(np.float32), getattr(d, name).astype(np.float32), name
        )
    np.testing.assert_array_equal(again.reference_strokes_mm, d.reference_strokes_mm)
