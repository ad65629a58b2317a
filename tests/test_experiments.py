import json
from pathlib import Path

import numpy as np
import pytest

from lettersim.__main__ import main
from lettersim.data import Dataset
from lettersim.experiments import SUCCESS_F1, TrialScore, evaluate_model, start_pose, summarise
from lettersim.metrics import n_strokes
from lettersim.operator import LETTER_A
from lettersim.params import TRUE_SLAVE
from lettersim.sim.kinematics import forward_kinematics
from lettersim.sim.touch import PEN_RADIUS_M, SHOULDER_HEIGHT_M

ROOT = Path(__file__).resolve().parents[1]


def test_start_pose_hovers_over_the_first_stroke():
    theta = start_pose([25.0, 85.0])
    tip = forward_kinematics(theta, TRUE_SLAVE)
    np.testing.assert_allclose((tip[:, 2] + SHOULDER_HEIGHT_M - PEN_RADIUS_M) * 1e3, [40.0, 100.0], atol=1e-9)
    np.testing.assert_allclose(-tip[:, 1] * 1e3, LETTER_A.home_mm[0], atol=1e-9)


def test_n_strokes_counts_pen_downs():
    f = np.zeros(1000)
    f[100:300] = 1.0  # a 200 ms stroke
    f[400:420] = 1.0  # a 20 ms touch: not a stroke
    f[600:900] = 1.0
    assert n_strokes(f, 1e-3) == 2


def test_success_threshold_is_calibrated_on_the_demonstrations():
    ds = Dataset.load(ROOT / "data" / "demos" / "demos_20ms")
    f1 = [2 * m["coverage"] * m["precision"] / (m["coverage"] + m["precision"]) for m in (d.meta["letter"] for d in ds)]
    assert min(f1) >= 0.97 > SUCCESS_F1  # every human letter clears the bar with room to spare


def test_summarise():
    rows = [TrialScore("plt", 25.0, s, f1, 1.0, 1.0, 1.0, 3) for s, f1 in enumerate([0.9, 0.5, 0.85, 0.1])]
    out = summarise(rows)["25"]
    assert out["success_rate"] == 0.5 and out["f1_mean"] == pytest.approx(0.5875)


def test_evaluate_runs_a_checkpoint_and_saves_trials(tmp_path):
    scores = evaluate_model(
        ROOT / "data" / "models" / "plt.pt", [40.0], seeds=2, duration_s=1.0, save_trials=tmp_path, progress=False
    )
    assert [s.seed for s in scores] == [0, 1] and all(0.0 <= s.f1 <= 1.0 for s in scores)
    saved = sorted(tmp_path.glob("*.npz"))
    assert len(saved) == 2
    with np.load(saved[0]) as z:
        assert {"ink_xy_mm", "ink_force_n", "paper_height_mm", "reference_strokes_mm"} <= set(z.files)


def test_evaluate_cli_prints_one_json_line(capsys):
    args = [
        "evaluate",
        "--model",
        str(ROOT / "data" / "models" / "conv.pt"),
        "--heights-mm",
        "25",
        "--seeds",
        "1",
        "--duration-s",
        "0.5",
        "--json",
    ]
    assert main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and "25" in json.loads(lines[0])["per_height"]


@pytest.mark.parametrize(
    "kwargs, match",
    [({"heights_mm": [120.0]}, r"heights_mm\[0\] = 120.0 mm"), ({"heights_mm": [40.0], "seeds": 0}, "seeds = 0")],
)
def test_evaluate_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        evaluate_model(ROOT / "data" / "models" / "plt.pt", duration_s=0.5, progress=False, **kwargs)
