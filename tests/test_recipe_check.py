"""The check of a candidate recipe: trained per seed, scored beside the shipped recipe by a fixed rule."""

import json

import pytest

from lettersim.__main__ import main
from lettersim.studies.protocol import Protocol
from lettersim.studies.recipes import check_recipe, recipe_tag

TINY = Protocol((40.0,), eval_seeds=1, duration_s=15.0)


def _claims(tmp_path, successes: list[int], eval_seeds: int = 1):
    """A claims.json whose protocol holds the shipped PLT seeds' letters at 40 mm: one letter per seed."""
    per_seed = [{"successes": s, "n": 1, "rate": float(s), "wilson95": [0.0, 1.0]} for s in successes]
    protocol = {"protocol": {"heights_mm": [40.0], "eval_seeds": eval_seeds, "duration_s": 15.0}}
    path = tmp_path / "claims.json"
    path.write_text(json.dumps({"protocol": protocol | {"models": {"plt": {"40": {"per_training_seed": per_seed}}}}}))
    return path


@pytest.fixture(scope="module")
def candidate(tmp_path_factory):
    """Two seeds of a 3-update cosine recipe: they do not write (no letter succeeds)."""
    tmp = tmp_path_factory.mktemp("recipes")
    recipe = {"lr_schedule": "cosine", "warmup": 1}
    claims = _claims(tmp, [1, 1])
    result = check_recipe(recipe, 3, ("plt",), (0, 1), tmp / "out", TINY, claims=claims, progress=False)
    return tmp, recipe, result


def test_a_recipe_that_writes_less_than_the_shipped_one_does_not_reach_it(candidate):
    tmp, recipe, r = candidate
    assert r["tag"] == "epochs3_lr_schedulecosine_warmup1" == recipe_tag(3, recipe)
    plt = r["models"]["plt"]
    assert plt["candidate"]["successes"] == 0 and plt["candidate"]["n"] == 2  # one 15 s letter per seed
    assert plt["shipped"]["rate"] == 1.0 and plt["shipped"]["per_training_seed"] == [1.0, 1.0]
    assert plt["p"] == pytest.approx(2 / 6, abs=1e-4)  # 2 of the 6 relabelings of [0, 0 | 1, 1]
    assert plt["reaches"] is False and plt["mean_training_s"] > 0
    stored = json.loads((tmp / "out" / r["tag"] / "recipe_check.json").read_text())
    assert stored == r


def test_the_rule_reaches_when_the_shipped_share_is_no_higher(candidate):
    """The same trained seeds (resumed, not retrained) beside a shipped recipe that wrote nothing."""
    tmp, recipe, _ = candidate
    claims = _claims(tmp, [0, 0])
    r = check_recipe(recipe, 3, ("plt",), (0, 1), tmp / "out", TINY, claims=claims, progress=False)
    assert r["models"]["plt"]["reaches"] is True and r["models"]["plt"]["p"] == 1.0


def test_a_claims_file_of_another_protocol_is_not_the_baseline(candidate, tmp_path):
    """Made with 5 evaluation seeds, not 1: the shipped seeds are evaluated instead (here the candidate's own)."""
    tmp, recipe, r = candidate
    claims = _claims(tmp_path, [1, 1], eval_seeds=5)
    again = check_recipe(
        recipe,
        3,
        ("plt",),
        (0, 1),
        tmp / "out",
        TINY,
        shipped_seeds=tmp / "out" / r["tag"],
        claims=claims,
        progress=False,
    )
    plt = again["models"]["plt"]
    assert plt["shipped"]["from"] == "the shipped seeds, evaluated" and plt["shipped"]["n"] == 2
    assert plt["candidate"] == {k: v for k, v in plt["shipped"].items() if k != "from"}
    assert plt["p"] == 1.0 and plt["reaches"] is True


def test_a_recipe_on_other_demonstrations_is_named_by_their_folder(tmp_path):
    import shutil

    from lettersim.paths import data_path

    other = tmp_path / "pushed"
    other.mkdir()
    for f in data_path("demos").glob("demos_20ms.*"):
        shutil.copy(f, other / f.name)
    claims = _claims(tmp_path, [1])
    r = check_recipe({}, 2, ("plt",), (0,), tmp_path / "out", TINY, data=other, claims=claims, progress=False)
    assert r["tag"] == "pushed_epochs2" and r["data"] == {"folder": str(other)}
    assert (tmp_path / "out" / "pushed_epochs2" / "recipe_check.json").exists()
    shipped = check_recipe({}, 2, ("plt",), (0,), tmp_path / "out", TINY, claims=claims, progress=False)
    assert shipped["tag"] == "epochs2" and shipped["data"] is None


def test_the_command_names_a_bad_recipe(capsys, tmp_path):
    assert main(["study", "recipe", "--out", str(tmp_path), "--lr-schedule", "step"]) == 2
    assert "lr_schedule = 'step' is not known" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # refused before any folder or training


def test_the_shipped_checks_are_what_the_command_writes_and_load_by_cost():
    from lettersim.studies.recipes import load_checks, recipe_samples

    checks = load_checks()
    assert len(checks) >= 5
    costs = [recipe_samples(c["recipe"]) for c in checks]
    assert costs == sorted(costs) and recipe_samples({}) == 2000 * 100 * 300  # the shipped recipe's
    assert recipe_samples({"epochs": 600, "window_len": 150, "batch_windows": 32}) == 600 * 32 * 150
    for c in checks:  # each is a recipe_check.json of today's rule and protocol, named by its tag
        epochs = c["recipe"].get("epochs")
        rest = {k: v for k, v in c["recipe"].items() if k != "epochs"}
        assert c["tag"] == recipe_tag(epochs, rest)
        assert c["protocol"] == {"heights_mm": [10.0, 25.0, 40.0, 55.0, 70.0], "eval_seeds": 5}
        plt = c["models"]["plt"]
        assert plt["candidate"]["n"] == plt["shipped"]["n"] == 375
        assert plt["reaches"] == (
            plt["candidate"]["rate"] >= plt["shipped"]["rate"] - 0.05
            and (plt["candidate"]["rate"] >= plt["shipped"]["rate"] or plt["p"] >= 0.05)
        )


def test_load_checks_names_the_command_when_there_are_none(tmp_path):
    from lettersim.studies.recipes import load_checks

    with pytest.raises(FileNotFoundError, match="python -m lettersim study recipe"):
        load_checks(tmp_path)


def test_the_tradeoff_figure_draws_every_check_and_the_shipped_point():
    import matplotlib

    matplotlib.use("Agg")
    from lettersim import plotting
    from lettersim.studies.recipes import load_checks, recipe_samples

    checks = load_checks()
    ax = plotting.recipe_tradeoff(checks, [recipe_samples(c["recipe"]) for c in checks], shipped_samples=6e7)
    assert len(ax.containers) == len(checks) + 1  # an error bar per check and the shipped one
    assert [t.get_text() for t in ax.texts][-1] == "shipped"
    with pytest.raises(ValueError, match="same non-zero length"):
        plotting.recipe_tradeoff(checks, [1])
