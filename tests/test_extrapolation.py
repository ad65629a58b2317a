"""How much of a letter lies outside the trained poses, per condition and height."""

import json

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.metrics import excursion, outside_per_joint, pen_lift_mm, pose_range, share_outside
from lettersim.paths import data_path
from lettersim.studies.conditions import CONDITIONS, GOAL_HEIGHT_MM, protocol_heights
from lettersim.studies.extrapolation import WIDER_EVAL_MM, WIDER_TRAINED_MM, measure_extrapolation, wider_range_check

SHIPPED = data_path("results") / "conditions"


def test_a_pose_counts_as_outside_beyond_the_margin_only():
    lo, hi = np.zeros(2), np.array([1.0, 2.0])
    theta = np.array([[0.5, 1.0], [1.04, 1.0], [1.06, 1.0], [0.5, -0.2], [-0.1, 2.5]])
    assert outside_per_joint(theta, lo, hi).tolist() == [0.4, 0.4]  # 1.04 is within 5 % of a span of 1
    assert share_outside(theta, lo, hi) == 0.6
    assert excursion(theta, lo, hi) == pytest.approx([0.1, 0.25])
    assert excursion(theta[:1], lo, hi) == pytest.approx([-0.5, -0.5])  # inside: how far from the edge
    got_lo, got_hi = pose_range(theta[None])
    assert got_lo.tolist() == [-0.1, -0.2] and got_hi.tolist() == [1.06, 2.5]
    with pytest.raises(ValueError, match=r"hi > lo"):
        share_outside(theta, hi, lo)
    with pytest.raises(ValueError, match=r"\(T, J\)"):
        share_outside(theta[0], lo, hi)


def test_a_higher_paper_needs_poses_the_training_never_saw(tmp_path, capsys):
    """ideal-today, one short demonstration per trained height, one letter at 70 and at 100 mm."""
    kw = dict(heights_mm=(70.0, 100.0), trials=1, duration_s=5.0, demo_trials=1, progress=False)
    got = measure_extrapolation(["ideal-today"], tmp_path, **kw)
    assert json.loads((tmp_path / "extrapolation.json").read_text()) == got
    c = got["conditions"]["ideal-today"]
    assert c["device"] == "ideal" and all(a < b for a, b in zip(c["theta_lo_rad"], c["theta_hi_rad"], strict=True))
    at70, at100 = c["heights"]["70"], c["heights"]["100"]
    assert at70["outside"] < 0.05 and at100["outside"] > 0.5 and max(at100["excursion"]) > 0.2
    assert at100["outside"] >= max(at100["per_joint"])  # any joint: at least the worst one alone
    flags = ["--conditions", "ideal-today", "--heights-mm", "70", "100", "--trials", "1", "--duration-s", "5"]
    assert main(["study", "extrapolation", *flags, "--demo-trials", "1", "--out", str(tmp_path)]) == 0
    assert "ideal-today: letter outside the trained poses at 70 0%, 100 " in capsys.readouterr().out
    assert (tmp_path / "extrapolation.png").stat().st_size > 0
    assert main(["study", "extrapolation", *flags[:2], "--heights-mm", "150", "--out", str(tmp_path)]) == 2
    assert "heights_mm[0] = 150" in capsys.readouterr().err
    with pytest.raises(ValueError, match="trials = 0"):
        measure_extrapolation(["ideal-today"], tmp_path, **(kw | {"trials": 0}))


def test_the_shipped_measure_covers_every_condition_and_height():
    """data/results/conditions/extrapolation.json: made by `python -m lettersim study extrapolation --out
    data/results/conditions`; every condition of the table, the protocol's heights, three letters each."""
    got = json.loads((SHIPPED / "extrapolation.json").read_text())
    table = json.loads((SHIPPED / "conditions.json").read_text())
    assert set(got["conditions"]) == set(CONDITIONS) >= set(table["conditions"])
    assert got["heights_mm"] == list(protocol_heights()) and got["trials"] == 3 and got["duration_s"] == 15.0
    for c in got["conditions"].values():
        trained = [c["heights"][f"{h:g}"]["outside"] for h in (10, 40, 70)]
        assert max(trained) < 0.05 and c["heights"][f"{GOAL_HEIGHT_MM:g}"]["outside"] > 0.1


def test_the_reason_is_tested_by_training_on_a_wider_range(tmp_path, capsys):
    """--wider: two short demonstrations at 10/40/100 mm, one PLT seed of 2 updates, 2 s runs. 85 mm's
    letter lies inside that range; the evaluation covers the check's heights; a rerun trains nothing."""
    flags = "--wider --conditions ideal-today --seeds 0 --epochs 2 --eval-seeds 1 --demo-trials 2 --duration-s 2"
    assert main(["study", "extrapolation", *flags.split(), "--out", str(tmp_path), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    folder = tmp_path / "ideal-today" / "wider"
    assert json.loads((folder / "wider.json").read_text()) == got and got["trained_mm"] == list(WIDER_TRAINED_MM)
    assert got["outside_at_goal"]["outside"] < 0.05  # the same operator's 85 mm letter: inside 10-100 mm's poses
    assert set(got["result"]["models"]["plt"]) == {f"{h:g}" for h in WIDER_EVAL_MM}
    assert got["result"]["n_training_seeds"] == {"plt": 1} and got["result"]["protocol"]["device"] == "ideal"
    assert got["result"]["checkpoints"] == {"plt": ["ideal-today/wider/plt_seed0.pt"]}  # relative to --out
    stamp = (folder / "plt_seed0.pt").stat().st_mtime_ns
    assert main(["study", "extrapolation", *flags.split(), "--out", str(tmp_path)]) == 0
    assert "ideal-today, PLT trained at 10/40/100 mm: 10 mm " in capsys.readouterr().out
    assert (folder / "plt_seed0.pt").stat().st_mtime_ns == stamp
    with pytest.raises(ValueError, match=r"trained_mm\[2\] = 150"):
        wider_range_check(tmp_path, trained_mm=(10.0, 40.0, 150.0))
    with pytest.raises(ValueError, match="condition = 'moon' is not known"):
        wider_range_check(tmp_path, "moon")


def test_the_shipped_wider_check_is_the_full_protocol():
    """data/results/conditions/ideal-today/wider/wider.json: `python -m lettersim study extrapolation --wider --out
    data/results/conditions` (notebook 06 prints it beside the 10/40/70 mm training)."""
    got = json.loads((SHIPPED / "ideal-today" / "wider" / "wider.json").read_text())
    protocol = got["result"]["protocol"]
    assert got["trained_mm"] == list(WIDER_TRAINED_MM) and got["input_noise"] == 0.3
    assert got["result"]["n_training_seeds"] == {"plt": 5} and protocol["eval_seeds"] == 5
    assert protocol["heights_mm"] == list(WIDER_EVAL_MM) and protocol["duration_s"] == 45.0
    assert got["outside_at_goal"]["outside"] < 0.05  # 85 mm inside the training range: the test's premise


def test_the_pen_lift_is_the_tips_height_above_the_paper():
    from lettersim.params import TRUE_SLAVE, height_at_tip_mm, tip_z_m
    from lettersim.sim.kinematics import inverse_kinematics

    assert height_at_tip_mm(tip_z_m(85.0)) == pytest.approx(85.0)
    tips = np.array([[0.16, 0.0, tip_z_m(40.0 + lift)] for lift in (0.0, 5.0, 12.0)])
    theta = inverse_kinematics(tips, TRUE_SLAVE)
    np.testing.assert_allclose(pen_lift_mm(theta, 40.0), [0.0, 5.0, 12.0], atol=1e-9)
    np.testing.assert_allclose(pen_lift_mm(theta, 30.0), [10.0, 15.0, 22.0], atol=1e-9)


def test_the_pen_heights_of_a_model_beside_the_demonstrations(tmp_path, capsys):
    plt = str(data_path("models", "plt.pt"))
    argv = ["study", "extrapolation", "--pen", plt, "--heights-mm", "40", "--duration-s", "3", "--out", str(tmp_path)]
    assert main([*argv, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got == json.loads((tmp_path / "pen_heights.json").read_text()) and got["heights_mm"] == [40.0]
    (record,) = got["records"]
    assert record["model"] == "PLT" and list(record["written"]) == ["40"] and list(record["demonstrations"]) == [
        "10", "40", "70"
    ]  # fmt: skip
    # the operator hovers about 6 mm above the paper between strokes, on it about half the time
    assert all(4.0 < d["pen_up_mm"] < 8.0 and 0.4 < d["contact"] < 0.7 for d in record["demonstrations"].values())
    assert 70.0 < record["highest_tip_as_paper_mm"] < 85.0  # the 70 mm letters' hover is the highest pen-up pose
    assert main([*argv, "--data", str(tmp_path / "none"), "--json"]) == 2  # --data reaches the demonstrations
    assert "none" in capsys.readouterr().err
    assert main(argv) == 0  # without --json: the docs' table of the same file
    assert "| the person (demonstrations) | " in capsys.readouterr().out
