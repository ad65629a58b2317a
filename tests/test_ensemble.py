"""models.Ensemble: several trainings writing as one (the mean of their outputs), and the protocol's ensembles."""

import json

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.experiments import evaluate_model
from lettersim.models import Ensemble, load_checkpoint
from lettersim.paths import data_path
from lettersim.studies.protocol import Protocol, ensembles, evaluate_seeds

CLOCK = data_path("models", "clock")
PLT_T = [CLOCK / f"plt-t_seed{k}.pt" for k in range(3)]


@pytest.fixture(scope="module")
def members():
    return [load_checkpoint(p).model for p in PLT_T]


def test_the_ensemble_commands_the_mean_of_its_members(members):
    rng = np.random.default_rng(3)
    ens, singles = Ensemble(members).stepper(), [m.stepper() for m in members]
    ens.reset(4)
    for s in singles:
        s.reset(4)
    for _ in range(30):  # past PLT's first 400 ms hold, so that every group is fed more than once
        th, dth, tau = (rng.normal(0, 0.2, (4, 3)) for _ in range(3))
        want = np.mean([s.step(th, dth, tau) for s in singles], axis=0)
        np.testing.assert_allclose(ens.step(th, dth, tau), want, rtol=1e-12, atol=1e-12)
    assert Ensemble(members).name == "PLT-T x3"


def test_an_ensemble_of_one_model_twice_writes_as_that_model(members):
    one = evaluate_model(members[0], [55.0], seeds=1, duration_s=2.0, progress=False, return_trials=True)[1][0]
    two = evaluate_model(Ensemble(members[:1] * 2), [55.0], seeds=1, duration_s=2.0, progress=False)
    again = evaluate_model(Ensemble(members[:1] * 2), [55.0], 1, 2.0, progress=False, return_trials=True)[1][0]
    np.testing.assert_array_equal(again.reference, one.reference)  # (a + a) / 2 is a, to the bit
    np.testing.assert_array_equal(again.slave, one.slave)
    assert two[0].f1 == evaluate_model(members[0], [55.0], seeds=1, duration_s=2.0, progress=False)[0].f1


def test_ensembles_are_disjoint_draws_or_cyclic():
    paths = [f"m_seed{k}.pt" for k in range(6)]
    assert [[p.name for p in e] for e in ensembles(paths, 3)] == [
        ["m_seed0.pt", "m_seed1.pt", "m_seed2.pt"],
        ["m_seed3.pt", "m_seed4.pt", "m_seed5.pt"],
    ]
    five = paths[:5]
    got = ensembles(five, 3, cyclic=True)
    assert [p.name for p in got[1]] == ["m_seed1.pt", "m_seed2.pt", "m_seed3.pt"]
    assert [p.name for p in got[4]] == ["m_seed4.pt", "m_seed0.pt", "m_seed1.pt"]
    assert all(sum(p.name == f"m_seed{k}.pt" for e in got for p in e) == 3 for k in range(5))
    assert len(ensembles(five, 5, cyclic=True)) == 1  # all of them: one ensemble, not five copies
    with pytest.raises(ValueError, match="5 training seeds do not split into ensembles of size = 3"):
        ensembles(five, 3)
    with pytest.raises(ValueError, match="size = 6 is out of range"):
        ensembles(five, 6, cyclic=True)
    with pytest.raises(ValueError, match="size = 1 is out of range"):
        ensembles(five, 1)


def test_bad_ensembles_are_clear_errors(members):
    with pytest.raises(ValueError, match="at least 2 members; got 1"):
        Ensemble(members[:1])
    conv = load_checkpoint(CLOCK / "conv-t_seed0.pt").model
    with pytest.raises(ValueError, match="one model trained with other seeds; got CONV-T, PLT-T"):
        Ensemble([members[0], conv])


def test_the_protocol_evaluates_an_ensemble_as_one_training_seed(members, tmp_path, monkeypatch):
    protocol = Protocol(heights_mm=(55.0,), eval_seeds=1, duration_s=2.0)
    unit = tuple(PLT_T[:2])
    result = evaluate_seeds({"plt-t x2": [unit]}, protocol, cache=tmp_path, progress=False)
    direct = evaluate_model(Ensemble(members[:2]), [55.0], seeds=1, duration_s=2.0, progress=False)[0]
    assert result.letters["plt-t x2"][55.0] == [[[direct.letters_ok, direct.n_letters, round(float(direct.f1), 4)]]]
    cached = json.loads((tmp_path / "ensemble_plt-t_seed0+plt-t_seed1.json").read_text())
    assert cached["checkpoint"] == f"{PLT_T[0]} + {PLT_T[1]}"
    assert result.to_dict()["checkpoints"]["plt-t x2"] == [cached["checkpoint"]]

    def no_load(paths):
        raise AssertionError("a cached ensemble is not loaded")

    monkeypatch.setattr(Ensemble, "load", staticmethod(no_load))
    again = evaluate_seeds({"plt-t x2": [unit]}, protocol, cache=tmp_path, progress=False)
    assert again.letters == result.letters
    single = evaluate_seeds({"plt-t": [PLT_T[0]]}, protocol, cache=tmp_path, progress=False)
    assert (
        cached["key"]["checkpoint_sha256"]
        != json.loads((tmp_path / "plt-t_seed0.json").read_text())["key"]["checkpoint_sha256"]
    )  # an ensemble's cache is never read as a member's
    assert single.letters["plt-t"][55.0][0][0][2] == pytest.approx(
        evaluate_model(members[0], [55.0], 1, 2.0, progress=False)[0].f1, abs=1e-4
    )


def test_cli_protocol_ensemble(tmp_path, capsys):
    out = tmp_path / "ens.json"
    base = ["evaluate", "--protocol", "--models", "plt-t", "--seeds-dir", str(CLOCK), "--seeds", "0", "1", "2"]
    base += ["--heights-mm", "55", "--eval-seeds", "1", "--duration-s", "1"]
    assert main([*base, "--ensemble", "3", "--out", str(out), "--json"]) == 0
    got = json.loads(out.read_text())
    assert got["n_training_seeds"] == {"plt-t x3": 1} and " + " in got["checkpoints"]["plt-t x3"][0]
    capsys.readouterr()
    bad = [*base, "--out", str(tmp_path / "bad.json")]
    assert main([*bad, "--ensemble", "2"]) == 2
    assert "3 training seeds do not split into ensembles of size = 2" in capsys.readouterr().err
    assert main([*bad, "--ensemble", "4", "--cyclic"]) == 2
    assert "size = 4 is out of range" in capsys.readouterr().err and not (tmp_path / "bad.json").exists()
    assert main([*bad, "--cyclic"]) == 2 and "--cyclic goes with --ensemble" in capsys.readouterr().err
