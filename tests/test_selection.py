"""Weights chosen by closed-loop rollouts: the kept snapshots, the choice, and what the checkpoint holds."""

from dataclasses import dataclass

import numpy as np
import pytest
import torch

from lettersim.models import load_checkpoint
from lettersim.models.recipe import train_and_save
from lettersim.paths import data_path
from lettersim.studies.selection import FIRST_SELECTION_SEED, Selection

DATA = data_path("demos")


@dataclass(frozen=True)
class PickFirst:
    """A stand-in for ``Selection`` that chooses the first kept weights and records how many it saw."""

    every: int = 2
    rule: str = "the first"

    def choose(self, candidates):
        assert [u for u, _ in candidates] == [2, 4]
        return 0, {"seen": len(candidates)}


def test_the_checkpoint_holds_the_chosen_weights(tmp_path):
    recipe = {"batch_windows": 8, "window_len": 50}
    chosen = train_and_save(
        "plt", DATA, tmp_path / "a.pt", epochs=4, seed=3, progress=False, recipe=recipe, select=PickFirst()
    )
    plain = train_and_save("plt", DATA, tmp_path / "b.pt", epochs=2, seed=3, progress=False, recipe=recipe)
    train_and_save("plt", DATA, tmp_path / "c.pt", epochs=4, seed=3, progress=False, recipe=recipe)
    assert chosen["selected"] == {"rule": "the first", "every": 2, "updates": 2, "seen": 2}
    assert "selected" not in plain
    a, b, c = (load_checkpoint(tmp_path / f"{n}.pt").model.state_dict() for n in "abc")
    # the first kept weights are those of a training stopped there: the same updates on the same windows
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_selection_scores_every_candidate_on_its_own_seeds_and_takes_the_best(monkeypatch):
    calls = []

    @dataclass
    class Score:
        letters_ok: int
        n_letters: int
        f1: float

    def fake_evaluate(model, heights, seeds, duration_s, progress, first_seed, whole_run):
        assert whole_run is False  # the choice reads the strict score only
        calls.append((tuple(heights), seeds, duration_s, first_seed))
        return [Score(*model) for _ in heights]

    monkeypatch.setattr("lettersim.studies.selection.evaluate_model", fake_evaluate)
    sel = Selection(every=100, selection_seeds=2)
    index, info = sel.choose([(100, (1, 1, 0.9)), (200, (1, 1, 0.95)), (300, (0, 1, 0.99))])
    assert index == 1  # most successes, then the higher F1
    assert [r["successes"] for r in info["candidates"]] == [3, 3, 0]
    assert calls[0] == ((10.0, 40.0, 70.0), 2, 15.0, FIRST_SELECTION_SEED)
    assert FIRST_SELECTION_SEED >= 5  # the protocol's evaluation seeds are 0-4


def test_selection_refuses_an_unlearned_height_and_bad_sizes():
    with pytest.raises(ValueError, match="trained heights only"):
        Selection(heights_mm=(10.0, 25.0))
    with pytest.raises(ValueError, match="every"):
        Selection(every=0)


def test_a_real_choice_on_a_tiny_training(tmp_path):
    sel = Selection(every=2, selection_seeds=1, heights_mm=(40.0,))
    s = train_and_save(
        "plt",
        DATA,
        tmp_path / "s.pt",
        epochs=4,
        seed=0,
        progress=False,
        recipe={"batch_windows": 8, "window_len": 50},
        select=sel,
    )
    rows = s["selected"]["candidates"]
    assert [r["updates"] for r in rows] == [2, 4] and all(r["n"] == 1 for r in rows)
    assert s["selected"]["updates"] in (2, 4) and np.isfinite([r["f1"] for r in rows]).all()
