"""The goal's figures per candidate: pooled from per-seed counts, the goal's thresholds, the table."""

import json

import pytest

from lettersim.studies.every_seed import goal_rows, goal_table, heights_table, sweep_rows, sweep_table, training_text


def _protocol(tmp_path, per_height):
    """per_height[h]: successes per training seed, of 15 letters each."""
    models = {
        "plt": {
            f"{h:g}": {"per_training_seed": [{"successes": s, "n": 15} for s in succ]} for h, succ in per_height.items()
        }
    }
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"protocol": {}, "models": models}))
    return path


def test_every_seed_at_the_trained_heights_and_between_meets_the_goal(tmp_path):
    good = {10: [15] * 5, 40: [15] * 5, 70: [14] * 5, 25: [13] * 5, 55: [13] * 5, 85: [0] * 5}
    (row,) = goal_rows(_protocol(tmp_path, good), "x")
    assert row["trained"].successes == 220 and row["trained"].n == 225
    assert row["seeds"] == pytest.approx([44 / 45] * 5)
    assert row["met"] and row["at"][25.0].rate == pytest.approx(65 / 75)
    assert "| x | PLT | 98% [" in goal_table([row]) and "**met**" in goal_table([row])


def test_the_table_gives_a_units_updates_and_its_median_seconds(tmp_path):
    path = _protocol(tmp_path, {10: [15] * 3, 40: [15] * 3, 70: [15] * 3})
    (bare,) = goal_rows(path, "x")
    assert bare["training"] is None and goal_table([bare]).endswith("| not met | - |")
    got = json.loads(path.read_text())
    got["training"] = {"plt": [{"updates": 2100, "windows": "32x300", "wall_s": w} for w in (300.0, 500.0, 350.0)]}
    path.write_text(json.dumps(got))
    (row,) = goal_rows(path, "x")
    assert goal_table([row]).endswith("| 2100 updates of 32x300, 350 s |")
    assert training_text([{"updates": 700, "windows": "100x300", "wall_s": 90.0}, None]) == "-"


@pytest.mark.parametrize(
    "change",
    [
        {25: [12] * 5},  # 80 % at 25 mm: below 85 %
        {10: [15, 15, 15, 15, 0], 40: [15, 15, 15, 15, 15]},  # one seed at 10 mm fails: that seed 67 % ... pooled 93 %
        {10: [8] * 5, 40: [15] * 5},  # 84 % pooled at the trained heights
    ],
)
def test_each_threshold_can_fail_the_goal(tmp_path, change):
    per = {10: [15] * 5, 40: [15] * 5, 70: [15] * 5, 25: [14] * 5, 55: [14] * 5} | change
    if change.get(10) == [15, 15, 15, 15, 0]:
        per[40] = [15, 15, 15, 15, 3]  # seed 4: 18/45 = 40 % < 60 %, pooled 93 % with lower bound 89 %
    (row,) = goal_rows(_protocol(tmp_path, per), "x")
    assert not row["met"]


def test_the_page_s_tables_are_the_shipped_results():
    from pathlib import Path

    from lettersim.paths import data_dir
    from lettersim.studies.every_seed import update_page

    page = Path(__file__).resolve().parent.parent / "docs" / "every_seed.md"
    assert update_page(page, data_dir(), write=False) is None, "run python tools/every_seed_tables.py"


def test_a_changed_result_shows_on_the_page(tmp_path):
    import shutil
    from pathlib import Path

    from lettersim.paths import data_dir
    from lettersim.studies.every_seed import update_page

    root = tmp_path / "data"
    shutil.copytree(data_dir() / "results", root / "results", ignore=shutil.ignore_patterns("conditions"))
    claims = json.loads((root / "results" / "claims.json").read_text())
    claims["protocol"]["models"]["plt"]["10"]["per_training_seed"][1]["successes"] = 15  # the failing seed 1 writes
    (root / "results" / "claims.json").write_text(json.dumps(claims))
    page = tmp_path / "page.md"
    shutil.copy(Path(__file__).resolve().parent.parent / "docs" / "every_seed.md", page)
    assert update_page(page, root) is not None and "100% / 33% / 7%" in page.read_text()


def test_the_claims_table_names_who_stood_where():
    from lettersim.studies.every_seed import claims_table

    asked = {
        "models": {"conv": "conv-t", "md": "md-t", "plt": "plt-t"},
        "claims": [
            {"id": "C3", "claim": "PLT writes", "measured": "PLT 25 mm 90%", "verdict": "partly", "reason": "r"}
        ],
    }
    text = claims_table(asked)
    assert text.startswith("Models: CONV-T for CONV, MD-T for MD, PLT-T for PLT.")
    assert "| C3: PLT writes | PLT 25 mm 90% | **partly** (r) |" in text


def test_an_ensemble_s_key_keeps_its_count_in_the_table(tmp_path):
    from lettersim.studies.every_seed import model_label

    assert (model_label("plt-t"), model_label("plt-t x3"), model_label("md")) == ("PLT-T", "PLT-T x3", "MD")
    path = _protocol(tmp_path, {10: [15] * 5, 40: [15] * 5, 70: [15] * 5})
    data = json.loads(path.read_text())
    data["models"] = {"plt-t x3": data["models"]["plt"]}
    path.write_text(json.dumps(data))
    assert "| e | PLT-T x3 | 100% [" in goal_table(goal_rows(path, "e"))


def test_the_claims_table_of_ensembles_says_which_seeds_make_a_unit():
    from lettersim.studies.every_seed import claims_table

    asked = {
        "models": {"conv": "conv-t", "md": "md-t", "plt": "plt-t"},
        "training_seeds": [0, 1, 2, 3, 4, 5],
        "ensemble": 3,
        "claims": [],
    }
    text = claims_table(asked)
    assert text.startswith(
        "Models: CONV-T x3 for CONV, MD-T x3 for MD, PLT-T x3 for PLT. "
        "Each unit is the mean of 3 trainings (seeds 0-2, 3-5)."
    )


def _sweep_folder(tmp_path, success: dict) -> None:
    """A sweep folder: {(theta_ms, tau_ms): [per seed: per height share of 3 letters]} at 25 and 55 mm."""
    thetas = sorted({k[0] for k in success})
    cells = []
    for th in thetas:
        names = [f"cell_{th}_20_seed{k}.json" for k in range(len(success[(th, 20)]))]
        for name, shares in zip(names, success[(th, 20)], strict=True):
            (tmp_path / name).write_text(json.dumps({"success": shares, "f1_mean": 0.5 + 0.1 * sum(shares)}))
        cells.append([names])
    summary = {"theta_periods_s": [t / 1e3 for t in thetas], "tau_periods_s": [0.02], "heights_mm": [25.0, 55.0]}
    summary |= {"cells": cells, "config": {"duration_s": 45.0}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))


def test_the_sweep_table_pools_each_cells_letters_and_tests_it_against_plts_cell(tmp_path):
    never, always = [[0.0, 0.0]] * 5, [[1.0, 1.0]] * 5
    _sweep_folder(tmp_path, {(20, 20): never, (400, 20): always, (2000, 20): [[1.0, 2 / 3]] + [[1.0, 1.0]] * 4})
    rows = sweep_rows(tmp_path)
    assert [r["periods_s"] for r in rows] == [(0.02, 0.02), (0.4, 0.02), (2.0, 0.02)]
    conv, plt, long = rows
    assert (conv["pooled"].successes, conv["pooled"].n, plt["pooled"].successes, long["pooled"].successes) == (
        0, 30, 30, 29
    )  # fmt: skip
    assert long["per_seed"][0] == pytest.approx(5 / 6) and long["heights"][55.0].successes == 14
    assert plt["p"] is None and conv["p"] == pytest.approx(2 / 252) and long["p"] == 1.0  # 5 seeds against 5
    table = sweep_table(rows).splitlines()
    assert table[0].count("|") == table[1].count("|") == table[2].count("|") == 8  # 7 columns: two heights
    assert table[2].startswith("| 20 / 20 | 0% [0%, 11%] | 0% / 0% / 0% / 0% / 0% | 0% [0%, 20%] |")
    assert table[3].endswith("| 0.70 ± 0.00 | - |") and table[4].endswith(" | 1.00 |")


def test_the_sweeps_beside_draw_each_common_cells_pooled_share(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from lettersim.plotting import sweep_success_beside

    _sweep_folder(tmp_path, {(20, 20): [[0.0, 1 / 3]] * 5, (400, 20): [[1.0, 1.0]] * 5})
    rows = sweep_rows(tmp_path)
    ax = sweep_success_beside({"all": rows, "PLT's cell only": rows[1:]})
    bars = ax.patches
    assert [round(b.get_height(), 3) for b in bars] == [1.0, 1.0]  # only the cell both have
    assert [t.get_text() for t in ax.get_xticklabels()] == ["θ 400 / τ 20 ms"]
    ax = sweep_success_beside({"all": rows})
    assert [round(b.get_height(), 3) for b in ax.patches] == [round(1 / 6, 3), 1.0]
    with pytest.raises(ValueError, match="no cell in common"):
        sweep_success_beside({"a": rows[:1], "b": rows[1:]})


def test_the_heights_table_pools_each_height_over_the_seeds(tmp_path):
    path = _protocol(tmp_path, {10: [15] * 5, 85: [15, 0, 0, 0, 0], 100: [0] * 5})
    table = heights_table(json.loads(path.read_text())).splitlines()
    assert table[0] == "| model | 10 mm | 85 mm | 100 mm |"
    assert table[2] == "| PLT | 100% [95%, 100%] | 20% [13%, 30%] | 0% [0%, 5%] |"


def _repo_unit(label: str):
    """A protocol file's unit label as the repository's files, or None where a member lies outside data/models."""
    from pathlib import Path

    from lettersim.paths import data_dir

    paths = []
    for member in label.split(" + "):
        if "data/models/" not in member:
            return None
        paths.append(data_dir() / "models" / member.split("data/models/", 1)[1])
    return tuple(paths) if len(paths) > 1 else Path(paths[0])


def test_the_shipped_results_record_their_units_trainings_as_the_checkpoints_hold_them():
    from lettersim.paths import data_dir
    from lettersim.studies.every_seed import PROTOCOL_FILES
    from lettersim.studies.protocol import unit_training

    checked = 0
    for _, parts in PROTOCOL_FILES:
        got = json.loads(data_dir().joinpath(*parts).read_text())
        got = got.get("protocol", got) if "models" not in got else got
        assert set(got["training"]) == set(got["checkpoints"]), parts
        for model, labels in got["checkpoints"].items():
            assert len(got["training"][model]) == len(labels), (parts, model)
            for label, stored in zip(labels, got["training"][model], strict=True):
                unit = _repo_unit(label)
                if unit is not None:
                    assert unit_training(unit) == stored, (parts, label)
                    checked += 1
    assert checked >= 60  # the shipped, clock and recipe trainings' units
