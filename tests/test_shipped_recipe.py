"""data/models/recipe: the every-seed recipe's trainings (docs/every_seed.md), RECIPE_MEMBER_EPOCHS-update
clock trainings of CONV-T, MD-T and PLT-T, seeds 0-14 (five ensembles of RECIPE_MEMBERS each), made by
`python -m lettersim train --models plt-t --epochs 700 --seeds 0 ... 14` on the shipped dataset; the
recipe's shipped protocol and claims files were measured on these files."""

import json
from dataclasses import asdict, replace
from types import SimpleNamespace

import numpy as np
import pytest

from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.experiments import evaluate_model
from lettersim.models import RECIPE_MEMBER_EPOCHS, RECIPE_MEMBERS, Ensemble, build_model, fit, load_checkpoint
from lettersim.paths import data_path
from lettersim.studies.every_seed import RECIPE_DIR, RECIPE_SEEDS

DATASET = data_path("demos", "demos_20ms")
RECIPE = data_path(*RECIPE_DIR)
MODELS = ("conv-t", "md-t", "plt-t")
SEEDS = RECIPE_SEEDS
# the recipe's results measured on these files, and the models each one names
RESULTS = {
    "clock700_protocol.json": ("plt-t",),
    "clock700_ensemble_protocol.json": (f"plt-t x{RECIPE_MEMBERS}",),
    "clock700_cm_protocol.json": ("conv-t", "md-t"),
    "clock700_cm_ensemble_protocol.json": (f"conv-t x{RECIPE_MEMBERS}", f"md-t x{RECIPE_MEMBERS}"),
    "clock700_ensemble_claims.json": MODELS,  # its protocol's: ensembles of RECIPE_MEMBERS, named by model
    "other_heights_protocol.json": (f"plt-t x{RECIPE_MEMBERS}", f"conv-t x{RECIPE_MEMBERS}"),
}


@pytest.mark.parametrize("name", MODELS)
def test_every_member_is_a_recipe_training_of_the_shipped_dataset(name):
    sha = file_sha256(DATASET.with_suffix(".npz"))
    for k in SEEDS:
        ck = load_checkpoint(RECIPE / f"{name}_seed{k}.pt", expect=name)
        assert ck.model.config.clock, f"{name}_seed{k}: not a clock model"
        assert (ck.train_config.epochs, ck.train_config.seed) == (RECIPE_MEMBER_EPOCHS, k)
        assert ck.train_config.input_noise == 0.3 and len(ck.history.train_loss) == RECIPE_MEMBER_EPOCHS
        assert ck.meta["dataset"]["npz_sha256"] == sha, (
            f"the shipped dataset changed since {name}_seed{k} was trained: run `python -m lettersim train "
            f"--models {name} --epochs {RECIPE_MEMBER_EPOCHS} --seeds {k} --out data/models/recipe`"
        )
        summary = json.loads((RECIPE / f"{name}_seed{k}.json").read_text())
        assert summary["final_val_loss"] == pytest.approx(ck.history.final_val_loss)


@pytest.mark.parametrize("name", MODELS)
def test_a_members_history_is_what_this_code_trains(name):
    """Seed 1's first 5 updates again, from the same seed (noise included): the stored losses come back."""
    ck = load_checkpoint(RECIPE / f"{name}_seed1.pt", expect=name)
    again = fit(build_model(name, seed=1), Dataset.load(DATASET), replace(ck.train_config, epochs=5), progress=False)
    np.testing.assert_allclose(again.train_loss, ck.history.train_loss[:5], rtol=1e-4)


@pytest.mark.parametrize("name", RESULTS)
def test_the_recipes_results_name_these_files(name):
    result = json.loads(data_path("results", "every_seed", name).read_text())
    result = result.get("protocol", result) if name.endswith("_claims.json") else result
    assert tuple(result["models"]) == RESULTS[name]
    for units in result["checkpoints"].values():
        for unit in units:
            for path in unit.split(" + "):
                assert path.startswith("data/models/recipe/") and data_path(*path.split("/")[1:]).exists(), path


def test_the_first_ensemble_writes_at_an_unlearned_height():
    """PLT-T seeds 0-2 as one write a letter alone at 55 mm, as the protocol measured (15 of 15)."""
    members = [load_checkpoint(RECIPE / f"plt-t_seed{k}.pt").model for k in range(RECIPE_MEMBERS)]
    (score,) = evaluate_model(Ensemble(members), [55.0], seeds=1, duration_s=15.0, progress=False)
    assert score.letters_ok == 1, score.letters


def test_the_goal_measured_in_full_is_the_shipped_protocols(monkeypatch):
    """``measure_goal`` (``reproduce --every-seed``) asks what the shipped ensemble protocols answer: the
    same ensembles of these files, the same protocol."""
    from lettersim.studies import every_seed

    asked = {}

    def stand_in(units, protocol, **kw):
        asked.update(units=units, p=protocol)
        return SimpleNamespace(to_dict=dict)

    monkeypatch.setattr(every_seed, "evaluate_seeds", stand_in)
    assert every_seed.measure_goal() == {}
    for name in ("clock700_ensemble_protocol.json", "clock700_cm_ensemble_protocol.json"):
        shipped = json.loads(data_path("results", "every_seed", name).read_text())
        assert shipped["protocol"] == json.loads(json.dumps(asdict(asked["p"])))
        for model, units in shipped["checkpoints"].items():
            got = [" + ".join(f"data/models/recipe/{p.name}" for p in unit) for unit in asked["units"][model]]
            assert got == units
