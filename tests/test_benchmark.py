"""The successors' benchmark: height groups, verdicts by the claims' rules, p against PLT, the table, the CLI."""

import json

import pytest

from lettersim.__main__ import main
from lettersim.studies.benchmark import against_plt, benchmark_table, group_rates, measure_benchmark, verdict
from lettersim.studies.protocol import Protocol, ProtocolResult, train_seeds


def _result() -> ProtocolResult:
    """Two models x five training seeds x (10, 55, 85 mm), one evaluation seed of 3 letters each:
    PLT writes 3/3 everywhere; ACT 3/3 at 10 mm, 0/6 at 55 mm, and at 85 mm only its seed 0 writes."""
    seeds = range(5)
    letters = {
        "plt": {h: [[[3, 3, 0.95]] for _ in seeds] for h in (10.0, 55.0, 85.0)},
        "act": {
            10.0: [[[3, 3, 0.95]] for _ in seeds],
            55.0: [[[0, 6, 0.4]] for _ in seeds],  # 30 letters: enough to fail
            85.0: [[[3 if s == 0 else 0, 3, 0.6]] for s in seeds],
        },
    }
    return ProtocolResult(Protocol((10.0, 55.0, 85.0), 1, 15.0), {m: list("abcde") for m in letters}, letters)


def test_groups_pool_the_protocols_heights_and_judge_them_by_the_claims_rules():
    rows = group_rates(_result(), ("plt", "act"))
    assert set(rows["act"]) == {"trained", "between", "85 mm"}  # no 100 mm in this protocol
    assert rows["act"]["trained"]["heights_mm"] == [10.0]  # 40 and 70 mm were not evaluated
    assert (rows["act"]["trained"]["successes"], rows["act"]["trained"]["n"]) == (15, 15)
    assert [rows["act"][g]["verdict"] for g in ("trained", "between", "85 mm")] == ["writes", "fails", "neither"]
    assert rows["plt"]["85 mm"]["verdict"] == "writes" and "p_vs_plt" not in rows["plt"]["85 mm"]
    # 0/5 seeds against 5/5: the smallest exact p of five against five, 2/252
    assert rows["act"]["between"]["p_vs_plt"] == pytest.approx(2 / 252, abs=1e-4)
    assert rows["act"]["trained"]["p_vs_plt"] == 1.0


def test_against_plt_says_better_or_worse_only_where_the_test_finds_it():
    lines = against_plt({"groups": group_rates(_result(), ("plt", "act"))})
    assert lines == [
        "ACT against PLT, trained: 100% against 100%, p = 1.000: no difference",
        "ACT against PLT, between: 0% against 100%, p = 0.008: worse",
        "ACT against PLT, 85 mm: 20% against 100%, p = 0.048: worse",
    ]
    with pytest.raises(ValueError, match="no PLT to compare with"):
        against_plt({"groups": group_rates(_result(), ("act",))})


def test_verdict_edges():
    assert verdict(0.8, 0.6, 0.9) == "writes"
    assert verdict(0.8, 0.59, 0.9) == "neither"  # too few letters for the lower bound
    assert verdict(0.79, 0.7, 0.9) == "neither"
    assert verdict(0.0, 0.0, 0.199) == "fails" and verdict(0.0, 0.0, 0.2) == "neither"


def test_the_table_has_a_row_per_model_and_a_cell_per_group():
    bench = {
        "groups": group_rates(_result(), ("plt", "act")),
        "height_change": {
            m: {"seeds_writing_through": k, "seeds": 5, "dtau2_rel": {"mean": tau}}
            for m, k, tau in (("plt", 5, 0.04), ("act", 0, None))
        },
    }
    lines = benchmark_table(bench)
    assert lines[0] == "| model | trained | between | 85 mm | height change: seeds writing through | τ2 change |"
    writes = "100% [80%, 100%] writes"
    assert lines[2] == f"| PLT | {writes} | {writes} | {writes} | 5 of 5 | 4% |"
    assert lines[3].startswith("| ACT | 100% [80%, 100%] writes; p = 1.000 | 0% [0%, 11%] fails; p = 0.008 |")
    assert lines[3].endswith("| 0 of 5 | – |")


def test_measure_benchmark_end_to_end_on_tiny_seeds(tmp_path, monkeypatch):
    """Five 2-update seeds of PLT and ACT under a one-height protocol: every figure is there, and
    the letters go to the protocol's cache, one file per checkpoint."""
    train_seeds(("plt", "act"), range(5), tmp_path / "seeds", epochs=2, progress=False)
    tiny = {"heights_mm": (40.0,), "eval_seeds": 1, "duration_s": 5.0}
    monkeypatch.setattr("lettersim.studies.protocol.FAST_PROTOCOL", tiny)
    bench = measure_benchmark(True, tmp_path / "seeds", tmp_path / "cache", ("plt", "act"))
    assert set(bench["groups"]["act"]) == {"trained"} and bench["groups"]["act"]["trained"]["n"] > 0
    assert bench["protocol"]["n_training_seeds"] == {"plt": 5, "act": 5}
    change = bench["height_change"]["act"]
    assert change["seeds"] == 5 and 0 <= change["seeds_writing_through"] <= 5
    assert sorted(p.name for p in (tmp_path / "cache").iterdir())[:2] == ["act_seed0.json", "act_seed1.json"]
    json.dumps(bench, allow_nan=False)  # it goes to a file as it is: no NaN where a figure has too few seeds


def test_cli_names_the_missing_seeds_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert (
        main(["study", "benchmark", "--out", str(out), "--seeds-dir", str(tmp_path / "none"), "--fast", "--json"]) == 2
    )
    err = capsys.readouterr().err
    assert (
        "training seeds of conv are missing" in err
        and "python -m lettersim train --models conv --seeds 0 1 2 3 4" in err
    )
    assert not out.exists()
