"""A world's closed-loop run is bit for bit the same alone and in a batch (the numbers of
``evaluate_model`` must not depend on which heights share its batch)."""

import numpy as np
import pytest
import torch
from support import write_a

from lettersim.models import CellNet, LSTMNet, load_checkpoint
from lettersim.paths import data_path

MODELS = data_path("models")
DURATION_S = 2.5  # the pen lands at about 0.6-0.7 s (MD, PLT at 40 mm): 1.8 s of writing on the paper


def test_cellnet_rows_do_not_depend_on_the_batch():
    torch.manual_seed(0)
    cell = CellNet(LSTMNet())
    x = np.random.default_rng(0).uniform(0.0, 1.0, (30, 5, 9)).astype(np.float32)  # (T, n, 9)
    outs = {}
    for n in (1, 2, 5):
        cell.reset(n)
        outs[n] = np.stack([cell.step(xk[:n]) for xk in x])  # (T, n, 9)
    assert np.array_equal(outs[1], outs[5][:, :1]) and np.array_equal(outs[2], outs[5][:, :2])


def _write(model, heights_mm, world_ids, device="ideal"):
    return write_a(model.stepper(), heights_mm, DURATION_S, world_ids=world_ids, device=device)


@pytest.mark.parametrize("name, device", [("plt", "ideal"), ("md", "ideal"), ("plt", "touch")])
def test_a_world_writes_the_same_alone_and_beside_two_others(name, device):
    model = load_checkpoint(MODELS / f"{name}.pt").model
    alone = _write(model, [40.0], world_ids=[1], device=device)[0]
    batch = _write(model, [25.0, 40.0, 85.0], world_ids=None, device=device)[1]  # world id 1 there too
    # the compared span holds writing, not only free air: the pen on the paper, ink laid
    assert (alone.contact_force_n > 0.0).sum() >= 50 and len(alone.ink_t_s) >= 500
    assert alone.ink_t_s[-1] > DURATION_S - 0.5
    for key in ("slave", "reference", "contact_force_n", "ink_xy_mm", "ink_force_n", "ink_t_s"):
        assert np.array_equal(getattr(alone, key), getattr(batch, key)), key


def test_evaluate_scores_a_height_the_same_whatever_shares_its_batch():
    """evaluate_model: a (height, seed) run has its own noise stream and start offset, so its
    scores are the same evaluated alone as beside other heights."""
    from lettersim.experiments import evaluate_model

    alone = evaluate_model(MODELS / "plt.pt", [40.0], seeds=2, duration_s=DURATION_S, progress=False)
    beside = evaluate_model(MODELS / "plt.pt", [25.0, 40.0, 85.0], seeds=2, duration_s=DURATION_S, progress=False)
    assert [s for s in beside if s.height_mm == 40.0] == alone
    assert alone[0] != alone[1]  # the seeds are real repetitions


def test_a_run_that_diverges_fails_its_letters_and_leaves_the_others_as_they_are(monkeypatch):
    """evaluate_model: where the loop diverges (here made to, at 85 mm, 1 s in) that run stops and its
    letters fail; the batch runs again without it, so every other run scores as it does alone."""
    import lettersim.experiments as ex
    from lettersim.control import ControlDiverged

    real = ex.run_autonomous

    def diverging_at_85(policy, heights, *args, **kwargs):
        at = np.flatnonzero(np.asarray(heights) == 85.0)
        if len(at):
            raise ControlDiverged("slave loop diverged (made to)", int(at[0]), 1.0)
        return real(policy, heights, *args, **kwargs)

    alone = ex.evaluate_model(MODELS / "plt.pt", [40.0], seeds=2, duration_s=DURATION_S, progress=False)
    monkeypatch.setattr(ex, "run_autonomous", diverging_at_85)
    with pytest.warns(UserWarning, match="diverged at 85 mm, evaluation seed [01], t = 1.00 s") as caught:
        scores, trials = ex.evaluate_model(
            MODELS / "plt.pt", [40.0, 85.0], seeds=2, duration_s=DURATION_S, progress=False, return_trials=True
        )
    assert len(caught) == 2 and [s.height_mm for s in scores] == [40.0, 40.0, 85.0, 85.0]
    assert scores[:2] == alone and all(s.diverged_at_s is None for s in alone)
    for s in scores[2:]:
        assert (s.letters_ok, s.f1, s.diverged_at_s) == (0, 0.0, 1.0) and s.n_letters == alone[0].n_letters
        assert s.letters[0]["reasons"] == ["the slave loop diverged at t = 1.00 s"] and not s.letters[0]["success"]
    assert trials[2] is None and trials[3] is None
    # the runs that wrote are returned whole: their ink scores as the runs alone did
    assert [t.paper_height_mm for t in trials[:2]] == [40.0, 40.0]
    assert [ex.score_trial(t, s.model, s.seed).f1 for t, s in zip(trials[:2], alone, strict=True)] == [
        s.f1 for s in alone
    ]
