"""The README's headline figures are the shipped results file's, and reproduce writes that file."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from lettersim.paths import data_path
from lettersim.studies.results import BEGIN, END, headline, load_results, readme_mismatch, readme_section, update_readme

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = data_path("results", "headline.json")
SWEEP = data_path("sweep", "summary.json")


def test_readme_agrees_with_the_shipped_results():
    problem = readme_mismatch(ROOT / "README.md", SHIPPED, SWEEP)
    assert problem is None, f"{problem}: run `python tools/readme_results.py results/headline.json` after reproduce"


def test_the_shipped_results_come_from_a_full_run():
    head = json.loads(SHIPPED.read_text())
    assert head["fast"] is False and head["sweep"]["seeds"] == 5 and head["sweep"]["duration_s"] == 45.0
    assert set(head["models"]) == set(head["plain"]) == {"CONV", "MD", "PLT"}
    assert len(head["models"]["PLT"]) == 7  # 10-100 mm


def test_a_changed_figure_is_noticed(tmp_path):
    readme = tmp_path / "README.md"
    shutil.copy(ROOT / "README.md", readme)
    changed = tmp_path / "headline.json"
    shutil.copy(SHIPPED, changed)
    shutil.copy(SHIPPED.with_name("claims.json"), tmp_path / "claims.json")
    bench = json.loads(SHIPPED.with_name("benchmark.json").read_text())
    bench["groups"]["plt"]["trained"]["rate"] = 0.123  # the README shows the benchmark beside the claims
    (tmp_path / "benchmark.json").write_text(json.dumps(bench))
    problem = readme_mismatch(readme, changed, SWEEP)
    assert problem is not None and "12%" in problem
    assert update_readme(readme, changed, SWEEP) is True
    assert readme_mismatch(readme, changed, SWEEP) is None
    assert update_readme(readme, changed, SWEEP) is False  # nothing left to change
    text = readme.read_text()
    assert text.count(BEGIN) == 1 and text.count(END) == 1 and text.endswith((ROOT / "README.md").read_text()[-200:])


def test_readme_without_markers_is_a_clear_error(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="needs exactly one"):
        readme_mismatch(readme, SHIPPED, SWEEP)


def test_the_tool_refuses_a_fast_run(tmp_path):
    head = json.loads(SHIPPED.read_text())
    head["fast"] = True
    fast = tmp_path / "headline.json"
    fast.write_text(json.dumps(head))
    proc = subprocess.run(
        [sys.executable, "tools/readme_results.py", str(fast)], cwd=ROOT, capture_output=True, text=True
    )
    assert proc.returncode == 2 and "comes from a --fast run" in proc.stderr


def test_section_text_from_known_figures():
    head = json.loads(SHIPPED.read_text())
    head["models"] = {"PLT": {"85": {"f1_mean": 0.5, "f1_std": 0.1, "success_rate": 0.2, "letters": 15,
                                     "f1_whole_mean": 0.7, "success_rate_whole": 0.4}}}  # fmt: skip
    text = readme_section(head)
    assert "| PLT | 0.50 (20%; before: 40%) |" in text


def test_headline_of_a_reproduce_summary():
    """Every figure from a small handmade summary, written out by hand: each comes from its own source."""

    def row(f1: float, f1_whole: float, rate: float, whole: float) -> dict:
        """A summary's row: the README's six figures, and two it leaves out (force, poses outside)."""
        figures = {"f1_mean": f1, "f1_std": 0.05, "success_rate": rate, "letters": 3, "f1_whole_mean": f1_whole}
        return figures | {"success_rate_whole": whole, "force_mean_n": 1.2, "theta_outside": 0.1}

    plt, plain, act = row(0.91, 0.92, 2 / 3, 1.0), row(0.42, 0.43, 0.0, 1 / 3), row(0.77, 0.78, 1 / 3, 2 / 3)
    change = {"from_mm": 55.0, "to_mm": 40.0, "seeds": 5, "seeds_writing_in_both": 4, "at_s": 7.0}
    change |= {"dtheta2_rad": {"mean": 0.012, "std": 0.003}, "dtau2_nm": {"mean": -0.034, "std": 0.01}}
    change |= {"tau2_writing_nm": {"mean": 0.21, "std": 0.02}}
    summary = {
        "fast": False,
        "stages": {
            "autonomy": {
                "sweep": {"heights_mm": [40.0], "seeds": 5, "duration_s": 45.0},
                "per_model": {"PLT": {"40": plt}},
                "per_model_plain": {"PLT": {"40": plain}},
                "per_model_successors": {"ACT": {"40": act}},
                "height_change_plt": change,
            }
        },
    }
    assert headline(summary) == {
        "fast": False,
        "sweep": {"heights_mm": [40.0], "seeds": 5, "duration_s": 45.0},
        "models": {
            "PLT": {
                "40": {
                    "f1_mean": 0.91,
                    "f1_std": 0.05,
                    "success_rate": 2 / 3,
                    "letters": 3,
                    "f1_whole_mean": 0.92,
                    "success_rate_whole": 1.0,
                }
            }
        },
        "plain": {
            "PLT": {
                "40": {
                    "f1_mean": 0.42,
                    "f1_std": 0.05,
                    "success_rate": 0.0,
                    "letters": 3,
                    "f1_whole_mean": 0.43,
                    "success_rate_whole": 1 / 3,
                }
            }
        },
        "successors": {
            "ACT": {
                "40": {
                    "f1_mean": 0.77,
                    "f1_std": 0.05,
                    "success_rate": 1 / 3,
                    "letters": 3,
                    "f1_whole_mean": 0.78,
                    "success_rate_whole": 2 / 3,
                }
            }
        },
        "height_change_plt": {
            "from_mm": 55.0,
            "to_mm": 40.0,
            "seeds_writing_in_both": 4,
            "seeds": 5,
            "dtheta2_rad": 0.012,
            "dtau2_nm": -0.034,
            "tau2_writing_nm": 0.21,
        },
    }


def test_a_changed_claim_is_noticed(tmp_path):
    """With claims.json beside the headline, the README shows the claims, and a changed verdict shows."""
    readme = tmp_path / "README.md"
    shutil.copy(ROOT / "README.md", readme)
    head = tmp_path / "headline.json"
    shutil.copy(SHIPPED, head)
    claim = {"id": "C3", "claim": "PLT writes at 85 mm", "measured": "PLT 85 mm 40 % [30 %, 52 %]",
             "value": 0.4, "interval": [0.3, 0.52], "n_training_seeds": 5, "n_eval_seeds": 5,
             "verdict": "partly", "reason": "writes at 25, 55 of 25, 55, 85 mm"}  # fmt: skip
    (tmp_path / "claims.json").write_text(json.dumps({"claims": [claim], "missing": []}))
    update_readme(readme, head, SWEEP)
    assert "| C3: PLT writes at 85 mm | PLT 85 mm 40 % [30 %, 52 %] | **partly** (writes at 25" in readme.read_text()
    assert readme_mismatch(readme, head, SWEEP) is None
    claim["verdict"] = "reproduced"
    (tmp_path / "claims.json").write_text(json.dumps({"claims": [claim], "missing": []}))
    problem = readme_mismatch(readme, head, SWEEP)
    assert problem is not None and "**reproduced**" in problem


def test_the_sweep_line_names_its_score_and_gives_shares_when_strict():
    from lettersim.studies.results import _sweep_lines

    sw = {"tau_periods_s": [0.02, 0.2], "theta_periods_s": [0.02, 0.4], "seeds": [0, 1], "heights_mm": [25.0, 55.0]}
    sw |= {"f1_mean": [[0.71, 0.5], [0.78, 0.6]], "f1_std": [[0.1, 0.1], [0.2, 0.1]]}
    sw |= {"success_rate": [[0.25, 0.0], [0.5, 0.0]], "score": "strict"}
    (line,) = _sweep_lines(sw)
    assert "give 0.71 (25%) / 0.78 (50%)," in line and "the strict score; in brackets" in line
    old = {k: v for k, v in sw.items() if k != "score"}  # cells made before the strict score
    (line,) = _sweep_lines(old)
    assert "give 0.71 / 0.78," in line and "before the strict score" in line


def test_the_shipped_benchmark_is_a_full_run_of_five_models_and_a_changed_figure_shows(tmp_path):
    bench = json.loads(SHIPPED.with_name("benchmark.json").read_text())
    assert bench["fast"] is False and list(bench["groups"]) == ["conv", "md", "plt", "act", "ar"]
    assert set(bench["protocol"]["n_training_seeds"].values()) == {5}
    assert bench["protocol"]["protocol"]["eval_seeds"] == 5 and len(bench["protocol"]["protocol"]["heights_mm"]) == 7
    for name in ("headline.json", "claims.json"):
        shutil.copy(SHIPPED.with_name(name), tmp_path / name)
    bench["groups"]["act"]["trained"]["rate"] = 0.123
    (tmp_path / "benchmark.json").write_text(json.dumps(bench))
    problem = readme_mismatch(ROOT / "README.md", tmp_path / "headline.json", SWEEP)
    assert problem is not None and "| ACT | 12% [" in problem


def test_the_every_seed_line_comes_from_the_clock_s_protocol_file(tmp_path):
    for name in ("headline.json", "claims.json", "benchmark.json"):
        shutil.copy(SHIPPED.with_name(name), tmp_path / name)
    per = {"10": [15] * 5, "40": [15] * 5, "70": [12] * 5, "25": [6] * 5, "55": [15, 15, 15, 15, 0], "85": [3] * 5}
    models = {"plt-t": {h: {"per_training_seed": [{"successes": k, "n": 15} for k in v]} for h, v in per.items()}}
    (tmp_path / "every_seed").mkdir()
    (tmp_path / "every_seed" / "clock_protocol.json").write_text(json.dumps({"protocol": {}, "models": models}))
    text = readme_section(*load_results(tmp_path / "headline.json", SWEEP))
    line = next(x for x in text.splitlines() if x.startswith("Every training seed"))
    # trained: (15 + 15 + 12) x 5 = 210 of 225; the worst seed 42/45; between: 30/75 and 60/75; 85 mm: 15/75
    assert "writes 93% [" in line and "at the trained heights (every seed >= 93%)" in line
    assert "; 40% / 80% at 25 / 55 mm (goal 85%: not met), 20% at 85 mm." in line
    assert "against PLT's 34% [28%, 40%] (seeds 0%-100%)" in line  # the shipped claims' PLT


def test_the_ensemble_s_figures_join_the_every_seed_line_when_its_file_is_there(tmp_path):
    for name in ("headline.json", "claims.json", "benchmark.json"):
        shutil.copy(SHIPPED.with_name(name), tmp_path / name)
    (tmp_path / "every_seed").mkdir()

    def write(name, key, per):
        models = {key: {h: {"per_training_seed": [{"successes": k, "n": 15} for k in v]} for h, v in per.items()}}
        (tmp_path / "every_seed" / name).write_text(json.dumps({"protocol": {}, "models": models}))

    write("clock_protocol.json", "plt-t", {h: [15] * 5 for h in ("10", "40", "70", "25", "55", "85")})
    line = lambda: next(  # noqa: E731
        x
        for x in readme_section(*load_results(tmp_path / "headline.json", SWEEP)).splitlines()
        if x.startswith("Every training seed")
    )
    assert "ensemble" not in line()
    # 4 ensembles; trained (15 + 15 + 14) x 4 = 176 of 180; 25 mm 60/60; 55 mm 50/60; 85 mm 3/60
    per = {"10": [15] * 4, "40": [15] * 4, "70": [14] * 4, "25": [15] * 4, "55": [15, 15, 10, 10], "85": [3, 0, 0, 0]}
    write("clock700_ensemble_protocol.json", "plt-t x3", per)
    got = line()
    assert "3 PLT-T trainings of 700 updates as one (2100 updates; 4 of disjoint seeds): 98% [" in got
    assert "(every ensemble >= 98%), 100% / 83% at 25 / 55 mm (goal 85%: not met), 5% at 85 mm;" in got
    assert got.endswith("; the goal at 10-70 mm not met.")


def test_the_recipe_sweep_line_gives_each_tau_column_and_names_the_cells_apart_from_plt():
    from types import SimpleNamespace

    from lettersim.studies.results import _recipe_sweep_line

    def row(theta_s, tau_s, rate, f1, p):
        return {"periods_s": (theta_s, tau_s), "pooled": SimpleNamespace(rate=rate), "f1_per_seed": f1, "p": p}

    rows = [
        row(0.02, 0.02, 0.62, [0.88, 0.90], 1.0),
        row(0.4, 0.02, 0.67, [0.85, 0.95], None),  # PLT's cell: no test against itself
        row(2.0, 0.02, 0.24, [0.70, 0.80], 0.0079),
        row(0.02, 0.2, 0.51, [0.80, 0.82], 0.3),
        row(0.4, 0.2, 0.55, [0.80, 0.84], 0.6),
        row(2.0, 0.2, 0.13, [0.76, 0.77], 0.001),
    ]
    line = _recipe_sweep_line(rows)
    assert "θ held 20/400/2000 ms write 62%/67%/24% (τ 20 ms) and 51%/55%/13% (τ 200 ms) of the letters" in line
    assert "F1 spread over seeds 0.01–0.05" in line
    assert line.endswith("unlike PLT's cell (p < 0.05): 2000/20 ms, 2000/200 ms.")
    rows[2]["p"] = rows[5]["p"] = 0.2
    assert _recipe_sweep_line(rows).endswith("(p < 0.05): none.")


def test_the_recipe_sweep_line_is_there_only_with_its_folder(tmp_path):
    for name in ("headline.json", "claims.json", "benchmark.json"):
        shutil.copy(SHIPPED.with_name(name), tmp_path / name)
    (tmp_path / "every_seed").mkdir()
    shutil.copy(SHIPPED.with_name("every_seed") / "clock_protocol.json", tmp_path / "every_seed")
    text = readme_section(*load_results(tmp_path / "headline.json", SWEEP))
    assert "Under the every-seed recipe" not in text
    shutil.copytree(SHIPPED.with_name("every_seed") / "sweep_ens700", tmp_path / "every_seed" / "sweep_ens700")
    text = readme_section(*load_results(tmp_path / "headline.json", SWEEP))
    assert sum(x.startswith("Under the every-seed recipe") for x in text.splitlines()) == 1
