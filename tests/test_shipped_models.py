"""The shipped checkpoints are what `python -m lettersim train` makes from the shipped dataset.

data/models/NAME.pt: the recipe with input noise (sigma 0.3); data/models/plain/NAME.pt: the
paper's recipe as written (no noise), kept to show why the noise is there (notebook 06).
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.experiments import evaluate_model
from lettersim.models import build_model, fit, load_checkpoint
from lettersim.paths import data_path

DATASET = data_path("demos", "demos_20ms")
MODELS = data_path("models")


@pytest.fixture(scope="module")
def shipped():
    return Dataset.load(DATASET)


CHECKPOINTS = [("conv", ""), ("md", ""), ("plt", ""), ("conv", "plain/"), ("md", "plain/"), ("plt", "plain/")]


@pytest.mark.parametrize("name, folder", CHECKPOINTS)
def test_shipped_checkpoint_is_a_full_default_training(name, folder):
    ck = load_checkpoint(MODELS / f"{folder}{name}.pt", expect=name)
    assert ck.train_config.epochs == 2000 and ck.train_config.seed == 0
    assert ck.train_config.input_noise == (0.0 if folder else 0.3) and ck.train_config.burn_in == 0
    assert len(ck.history.train_loss) == 2000
    noise = " --input-noise 0" if folder else ""
    retrain = f"python -m lettersim train --model {name} --data data/demos --out data/models/{folder}{name}.pt{noise}"
    assert ck.meta["dataset"]["npz_sha256"] == file_sha256(DATASET.with_suffix(".npz")), (
        f"the shipped dataset changed since data/models/{name}.pt was trained: run `{retrain}`"
    )
    summary = json.loads((MODELS / f"{folder}{name}.json").read_text())
    assert summary["final_val_loss"] == pytest.approx(ck.history.final_val_loss)


# A trained height where each shipped model writes (the README's table): PLT and CONV at 40 mm, MD
# at 70 mm (it writes at 10 and 70 mm, not at 40).
WRITES_AT_MM = {"conv": 40.0, "md": 70.0, "plt": 40.0}


@pytest.mark.parametrize("name, folder", CHECKPOINTS)
def test_shipped_models_do_what_they_are_for(name, folder):
    """With input noise each model writes one letter alone at a trained height (strict: every
    stroke, in order, F1 >= 0.8); the paper's plain recipe, at the same height, does not."""
    h = WRITES_AT_MM[name]
    (score,) = evaluate_model(MODELS / f"{folder}{name}.pt", [h], seeds=1, duration_s=15.0, progress=False)
    if folder:
        assert score.letters_ok == 0, score.letters
    else:
        assert score.letters_ok == 1, score.letters


@pytest.mark.parametrize("name, folder", CHECKPOINTS)
def test_shipped_history_is_what_this_code_trains(shipped, name, folder):
    """The first 10 epochs again, from the same seeds (noise included): the stored losses come back."""
    ck = load_checkpoint(MODELS / f"{folder}{name}.pt", expect=name)
    again = fit(
        build_model(name, seed=ck.train_config.seed), shipped, replace(ck.train_config, epochs=10), progress=False
    )
    np.testing.assert_allclose(again.train_loss, ck.history.train_loss[:10], rtol=1e-4)
    np.testing.assert_allclose(again.val_loss[0], ck.history.val_loss[0], rtol=1e-4)  # before training


SUCCESSORS = ("act", "ar")  # models/act.py, ar.py: trained by their own defaults (docs/act.md)


@pytest.mark.parametrize("name", SUCCESSORS)
def test_shipped_successor_is_its_default_training(shipped, name):
    """data/models/{act,ar}.pt: `train --model NAME` with the model's own recipe (its window, no
    input noise, AR's 800 updates) on the shipped dataset; its first 5 updates come back."""
    ck = load_checkpoint(MODELS / f"{name}.pt", expect=name)
    net = build_model(name, seed=0)
    want = {"seed": 0, **net.train_config_changes()}
    assert {k: getattr(ck.train_config, k) for k in want} == want
    assert len(ck.history.train_loss) == ck.train_config.epochs
    assert ck.meta["dataset"]["npz_sha256"] == file_sha256(DATASET.with_suffix(".npz")), (
        f"the shipped dataset changed since data/models/{name}.pt was trained: "
        f"run `python -m lettersim train --model {name} --data data/demos --out data/models/{name}.pt`"
    )
    summary = json.loads((MODELS / f"{name}.json").read_text())
    assert summary["final_val_loss"] == pytest.approx(ck.history.final_val_loss)
    again = fit(net, shipped, replace(ck.train_config, epochs=5), progress=False)
    np.testing.assert_allclose(again.train_loss, ck.history.train_loss[:5], rtol=1e-4)


def test_shipped_checkpoints_are_small():
    # the paper's three models x (shipped, plain, five seeds), the two successors x (shipped, five
    # seeds), the clock variants x fifteen seeds (the ensembles' members) and the every-seed recipe's
    # 45 trainings (data/models/recipe, 8.6 MB): about 28.8 MB, ACT's checkpoints 1 MB each (a
    # transformer of 0.25 M float32 weights), the clock variants 0.15-0.32 MB each
    assert sum(p.stat().st_size for p in MODELS.rglob("*.pt")) < 29.5e6
