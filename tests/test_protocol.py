"""Training seeds and their evaluation: resumable, cached by checkpoint hash, counted right."""

import json

import numpy as np
import pytest

from lettersim.experiments import evaluate_model, evaluate_models
from lettersim.studies import protocol as protocol_module
from lettersim.studies.protocol import (
    Protocol,
    evaluate_seeds,
    seed_checkpoint,
    seed_checkpoints,
    store_letters,
    train_seeds,
    unit_training,
)

TINY = Protocol((40.0,), eval_seeds=2, duration_s=15.0)


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    out = tmp_path_factory.mktemp("seeds")
    first = train_seeds(("plt",), (0, 1), out, epochs=3, progress=False)
    return out, first


def test_train_seeds_writes_each_seed_and_resumes(seeds):
    out, first = seeds
    assert [s["seed"] for s in first] == [0, 1] and not any(s.get("kept") for s in first)
    assert seed_checkpoint("plt", 1, out).exists() and seed_checkpoint("plt", 1, out).with_suffix(".json").exists()
    again = train_seeds(("plt",), (0, 1), out, epochs=3, progress=False)
    assert [s.get("kept") for s in again] == [True, True]
    # a different recipe is not the same checkpoint: it is trained again
    other = tmp = out / "other"
    train_seeds(("plt",), (0,), tmp, epochs=3, progress=False)
    redo = train_seeds(("plt",), (0,), other, epochs=4, progress=False)
    assert (
        not redo[0].get("kept")
        and json.loads(seed_checkpoint("plt", 0, other).with_suffix(".json").read_text())["epochs"] == 4
    )


def test_a_result_says_what_each_units_training_cost(seeds, tmp_path):
    out, first = seeds
    ckpts = seed_checkpoints(("plt",), (0, 1), out)
    walls = [s["wall_s"] for s in first]
    alone = unit_training(ckpts["plt"][1])
    assert alone["updates"] == 3 and alone["wall_s"] == pytest.approx(walls[1], abs=0.06)
    assert alone["windows"] == "100x300"  # the recipe's windows x samples of an update
    pair = unit_training(tuple(ckpts["plt"]))
    assert pair["updates"] == 6 and pair["wall_s"] == pytest.approx(sum(walls), abs=0.11)
    r = evaluate_seeds({"plt": ckpts["plt"][:1], "plt x2": [tuple(ckpts["plt"])]}, TINY, cache=tmp_path, progress=False)
    assert r.to_dict()["training"] == {"plt": [unit_training(ckpts["plt"][0])], "plt x2": [pair]}


def test_missing_seeds_name_the_command(seeds):
    out, _ = seeds
    with pytest.raises(
        FileNotFoundError, match=r"1 of 3 training seeds of plt .*python -m lettersim train --models plt --seeds 0 1 2"
    ):
        seed_checkpoints(("plt",), (0, 1, 2), out)
    with pytest.raises(ValueError, match="model = 'lstm' is not one of"):
        seed_checkpoint("lstm", 0, out)


def test_evaluate_seeds_counts_letters_and_caches(seeds, tmp_path):
    out, _ = seeds
    ckpts = seed_checkpoints(("plt",), (0, 1), out)
    r = evaluate_seeds(ckpts, TINY, cache=tmp_path, progress=False)
    direct = evaluate_model(ckpts["plt"][1], [40.0], 2, 15.0, progress=False)
    assert r.letters["plt"][40.0][1] == [[s.letters_ok, s.n_letters, round(float(s.f1), 4)] for s in direct]
    rate = r.rate("plt", 40.0)
    assert rate.n == sum(s.n_letters for s in direct) * 2
    assert len(rate.per_seed) == 2
    cached = json.loads((tmp_path / "plt_seed1.json").read_text())
    assert cached["heights"]["40"] == r.letters["plt"][40.0][1]
    # a cached checkpoint is not evaluated again: a planted count comes back as stored
    cached["heights"]["40"][0][0] = 99
    (tmp_path / "plt_seed1.json").write_text(json.dumps(cached))
    assert evaluate_seeds(ckpts, TINY, cache=tmp_path, progress=False).letters["plt"][40.0][1][0][0] == 99
    # another protocol (more eval seeds) does not reuse it
    more = evaluate_seeds(ckpts, Protocol((40.0,), 3, 15.0), cache=tmp_path, progress=False)
    assert len(more.letters["plt"][40.0][1]) == 3 and more.letters["plt"][40.0][1][0][0] != 99
    with pytest.raises(KeyError, match="height 55 mm was not evaluated"):
        r.rate("plt", 55)


def test_the_runs_whose_loop_diverged_are_kept_beside_the_letters(seeds, tmp_path, monkeypatch):
    """A run stopped by a diverging loop (made to here, at 55 mm, evaluation seed 1, 2.5 s in) is in
    the cache and the result; a cache from before they were kept says None, not "none diverged"."""
    import dataclasses

    import lettersim.studies.protocol as protocol

    out, _ = seeds
    ckpts = {"plt": seed_checkpoints(("plt",), (0,), out)["plt"]}

    def diverging(path, heights, *args, **kwargs):
        scores = evaluate_model(path, heights, *args, **kwargs)
        return [dataclasses.replace(s, diverged_at_s=2.5) if (s.height_mm, s.seed) == (55.0, 1) else s for s in scores]

    monkeypatch.setattr(protocol, "evaluate_model", diverging)
    two = Protocol((40.0, 55.0), 2, 15.0)
    r = evaluate_seeds(ckpts, two, cache=tmp_path, progress=False)
    assert r.diverged == {"plt": [{"55": [[1, 2.5]]}]}
    cached = json.loads((tmp_path / "plt_seed0.json").read_text())
    assert cached["diverged"] == {"55": [[1, 2.5]]}
    assert evaluate_seeds(ckpts, two, cache=tmp_path, progress=False).diverged == r.diverged  # from the cache
    del cached["diverged"]
    (tmp_path / "plt_seed0.json").write_text(json.dumps(cached))
    assert evaluate_seeds(ckpts, two, cache=tmp_path, progress=False).diverged == {"plt": [None]}


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"heights_mm": (200.0,)}, r"heights_mm\[0\] = 200.0 mm is out of range"),
        ({"eval_seeds": 0}, "eval_seeds = 0 is out of range"),
        ({"duration_s": 0.5}, "duration_s = 0.5 s"),
        ({"heights_mm": ()}, "heights_mm is empty"),
    ],
)
def test_protocol_rejects_bad_values(kw, match):
    with pytest.raises(ValueError, match=match):
        Protocol(**kw)


def test_a_study_runs_the_full_protocol_or_ci_sizes():
    assert Protocol.sized(False) == Protocol() and Protocol().eval_seeds == 5 and Protocol().duration_s == 45.0
    fast = Protocol.sized(True)
    assert (fast.heights_mm, fast.eval_seeds, fast.duration_s) == ((25.0, 55.0, 85.0, 100.0), 1, 15.0)


def test_an_act_seed_resumes_with_its_own_recipe(tmp_path):
    """ACT trains with its own input noise, 0.1, not the LSTMs' 0.3 (its train_config_changes): the resume
    check must use that recipe."""
    first = train_seeds(("act",), (0,), tmp_path, epochs=2, progress=False)
    assert first[0]["input_noise"] == 0.1
    again = train_seeds(("act",), (0,), tmp_path, epochs=2, progress=False)
    assert again[0].get("kept") is True
    with pytest.raises(ValueError, match="model = 'gpt'"):
        train_seeds(("gpt",), (0,), tmp_path, epochs=2, progress=False)


def test_a_seed_resumes_only_with_the_same_schedule_and_window(tmp_path):
    """Candidate recipes: another schedule, warm-up or window is another checkpoint;
    a summary from before the whole train_config was recorded (the shipped seeds) still resumes
    the default recipe, and only it."""
    cosine = {"lr_schedule": "cosine", "warmup": 1}
    first = train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False, recipe=cosine)
    info = json.loads(seed_checkpoint("plt", 0, tmp_path).with_suffix(".json").read_text())
    assert info["train_config"]["lr_schedule"] == "cosine" and info["train_config"]["warmup"] == 1
    assert "--lr-schedule cosine --warmup 1" in info["command"] and not first[0].get("kept")
    assert train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False, recipe=cosine)[0].get("kept") is True
    window = {"window_len": 200}
    assert not train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False, recipe=window)[0].get("kept")
    # the default recipe: its record leaves the later fields out, as records made before them do
    plain = train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False)
    assert not plain[0].get("kept")
    path = seed_checkpoint("plt", 0, tmp_path).with_suffix(".json")
    info = json.loads(path.read_text())
    assert "lr_schedule" not in info["train_config"] and "warmup" not in info["train_config"]
    del info["train_config"]  # as the shipped seeds' summaries: epochs, seed and input noise only
    path.write_text(json.dumps(info))
    assert train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False)[0].get("kept") is True
    assert not train_seeds(("plt",), (0,), tmp_path, epochs=3, progress=False, recipe=cosine)[0].get("kept")


def test_the_protocol_writes_on_the_device_it_names(seeds, tmp_path):
    """The conditions: the touch device's letters are its own (another cache entry, the
    same numbers as evaluate_model on that device); the ideal device keeps the key it had."""
    out, _ = seeds
    ckpts = seed_checkpoints(("plt",), (0,), out)
    touch = Protocol((40.0,), eval_seeds=1, duration_s=15.0, device="touch")
    r = evaluate_seeds(ckpts, touch, cache=tmp_path, progress=False)
    direct = evaluate_model(ckpts["plt"][0], [40.0], 1, 15.0, progress=False, device="touch")
    assert r.letters["plt"][40.0][0] == [[s.letters_ok, s.n_letters, round(float(s.f1), 4)] for s in direct]
    assert json.loads((tmp_path / "plt_seed0.json").read_text())["key"]["device"] == "touch"
    ideal = evaluate_seeds(ckpts, Protocol((40.0,), 1, 15.0), cache=tmp_path, progress=False)
    assert "device" not in json.loads((tmp_path / "plt_seed0.json").read_text())["key"]
    assert ideal.letters["plt"][40.0][0][0][2] != r.letters["plt"][40.0][0][0][2]  # friction moves the letter
    with pytest.raises(ValueError, match="device = 'phantom' is not a device preset; allowed: ideal, touch"):
        Protocol(device="phantom")


def test_pooled_sums_each_seeds_letters_over_the_heights():
    from lettersim.studies.protocol import ProtocolResult

    # seed 0: 3/5 + 1/5 letters at 10 and 40 mm; seed 1: 0/5 + 5/5 (two evaluation seeds each)
    letters = {
        "plt": {
            10.0: [[[2, 3, 0.9], [1, 2, 0.9]], [[0, 3, 0.5], [0, 2, 0.5]]],
            40.0: [[[1, 3, 0.9], [0, 2, 0.9]], [[3, 3, 1.0], [2, 2, 1.0]]],
        }
    }
    res = ProtocolResult(Protocol((10.0, 40.0), 2, 15.0), {"plt": ["a", "b"]}, letters)
    both = res.pooled("plt", (10.0, 40.0))
    assert (both.successes, both.n) == (9, 20)
    assert [(k, n) for k, n, *_ in both.per_seed] == [(4, 10), (5, 10)]
    one = res.pooled("plt", (40.0,))
    assert (one.successes, one.n) == (6, 10) and one.to_dict() == res.rate("plt", 40.0).to_dict()
    with pytest.raises(ValueError, match="heights_mm is empty"):
        res.pooled("plt", ())
    with pytest.raises(KeyError, match="25.0 mm was not evaluated"):
        res.pooled("plt", (10.0, 25.0))


def test_evaluating_in_worker_processes_gives_the_same_letters(seeds, tmp_path):
    out, _ = seeds
    ckpts = seed_checkpoints(("plt",), (0, 1), out)
    short = Protocol((25.0, 55.0), eval_seeds=1, duration_s=4.0)
    alone = evaluate_seeds(ckpts, short, cache=tmp_path / "one", progress=False)
    two = evaluate_seeds(ckpts, short, cache=tmp_path / "two", progress=False, jobs=2)
    assert two.letters == alone.letters and two.diverged == alone.diverged
    f1 = [[seed[0][2] for seed in alone.letters["plt"][h]] for h in short.heights_mm]
    assert any(a != b for a, b in f1), "the two seeds write alike: a swap of units would go unseen"
    # the workers' cache is read back: nothing is evaluated again (a planted count comes back)
    file = tmp_path / "two" / "plt_seed0.json"
    cached = json.loads(file.read_text())
    cached["heights"]["55"][0][0] = 99
    file.write_text(json.dumps(cached))
    again = evaluate_seeds(ckpts, short, cache=tmp_path / "two", progress=False, jobs=2)
    assert again.letters["plt"][55.0][0][0][0] == 99
    with pytest.raises(ValueError, match="jobs = 0"):
        evaluate_seeds(ckpts, short, progress=False, jobs=0)


def test_letters_scored_elsewhere_fill_the_cache_as_the_protocol_would(seeds, tmp_path, monkeypatch):
    out, _ = seeds
    unit = seed_checkpoint("plt", 0, out)
    short = Protocol((25.0, 55.0), eval_seeds=2, duration_s=4.0)
    own = evaluate_seeds({"plt": [unit]}, short, cache=tmp_path / "own", progress=False)
    # a height sweep of the same bytes: one height more, the protocol's seeds, the same run length
    scores = evaluate_model(unit, [25.0, 55.0, 70.0], 2, 4.0, progress=False)
    assert store_letters(unit, short, scores, tmp_path / "shared", 4.0) == [25.0, 55.0]
    stored = json.loads((tmp_path / "shared" / unit.name.replace(".pt", ".json")).read_text())
    assert stored == json.loads((tmp_path / "own" / unit.name.replace(".pt", ".json")).read_text())

    def no_more(*args, **kwargs):
        raise AssertionError("the protocol wrote letters the cache holds")

    monkeypatch.setattr(protocol_module, "evaluate_model", no_more)
    assert evaluate_seeds({"plt": [unit]}, short, cache=tmp_path / "shared", progress=False).letters == own.letters
    # other sizes are other letters: nothing is stored
    assert store_letters(unit, short, scores, tmp_path / "long", 15.0) == []
    assert store_letters(unit, Protocol((25.0,), eval_seeds=3, duration_s=4.0), scores, tmp_path / "three", 4.0) == []
    assert not (tmp_path / "long" / "plt_seed0.json").exists()


def test_models_evaluated_in_worker_processes_write_the_same_letters(seeds):
    out, _ = seeds
    models = {"a": seed_checkpoint("plt", 0, out), "b": seed_checkpoint("plt", 1, out)}
    alone = evaluate_models(models, [25.0], 1, 4.0, progress=False)
    two = evaluate_models(models, [25.0], 1, 4.0, progress=False, jobs=2)
    assert list(two) == ["a", "b"]
    for name in models:
        assert two[name][0] == alone[name][0]
        (t1,), (t2,) = alone[name][1], two[name][1]
        assert np.array_equal(t1.ink_xy_mm, t2.ink_xy_mm) and np.array_equal(t1.slave, t2.slave)
    assert alone["a"][0][0].f1 != alone["b"][0][0].f1, "the two seeds write alike: a swap would go unseen"
