import ast
from pathlib import Path

import pytest
from support import assert_error_names

import lettersim
from lettersim.params import PAPER_MASTER, PAPER_SLAVE, TRUE_MASTER, TRUE_SLAVE, ArmParams, EncoderConfig, Gains, Timing


def test_paper_defaults():
    g = Gains()
    assert (g.kp, g.kd, g.kf, g.g_pd_rad_s, g.g_dob_rad_s, g.g_rfob_rad_s) == (121.0, 22.0, 1.0, 40.0, 40.0, 40.0)
    t = Timing()
    assert (t.control_period_s, t.model_period_s, t.long_period_s) == (1e-3, 20e-3, 400e-3)
    assert PAPER_MASTER.j_kg_m2 == (4.20e-3, 5.58e-3, 1.51e-3)
    assert PAPER_SLAVE.gc3_nm == pytest.approx(136e-3)


@pytest.mark.parametrize("true, paper", [(TRUE_MASTER, PAPER_MASTER), (TRUE_SLAVE, PAPER_SLAVE)])
def test_true_params_within_20_percent_of_table_ii(true, paper):
    for name in ("d_nms_rad", "gc1_nm", "gc2_nm", "gc3_nm"):
        assert abs(getattr(true, name) / getattr(paper, name) - 1) <= 0.20, name
    for j_true, j_paper in zip(true.j_kg_m2, paper.j_kg_m2, strict=True):
        assert abs(j_true / j_paper - 1) <= 0.20


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: Gains(kp=-1), ["kp", "1/s^2", "(0, inf)"]),
        (lambda: Gains(g_dob_rad_s=0), ["g_dob_rad_s", "rad/s"]),
        (lambda: Timing(model_period_s=0.0205), ["model_period_s", "multiple"]),
        (lambda: Timing(control_period_s=1.0), ["control_period_s", "s", "[0.0001, 0.01]"]),
        (lambda: EncoderConfig(noise_std_rad=-1), ["noise_std_rad", "rad"]),
        (lambda: PAPER_MASTER.with_(d_nms_rad=float("nan")), ["D", "N m s/rad"]),
        (lambda: PAPER_MASTER.with_(theta_min_rad=(0, 2.0, 0)), ["joint 2", "theta_min_rad"]),
        (lambda: PAPER_MASTER.with_(j_kg_m2=(1, 2)), ["3 values"]),
    ],
)
def test_bad_configs_name_value_unit_and_range(make, words):
    assert_error_names(make, words)


def test_arm_params_round_trip():
    assert ArmParams.from_dict(TRUE_SLAVE.as_dict()) == TRUE_SLAVE


# A literal 0.02 or 0.4 that is not the model or the long period (a torque, a tolerance, a line width, ...):
# (file, a piece of its line). Every other one is a period that must come from lettersim.params.
NOT_A_PERIOD = {
    ("autonomy.py", "WARMUP_S = 0.4"),
    ("course/nb01_sysid.py", "J_TOLERANCE = 0.02"),
    ("course/nb02_bilateral.py", ">= 0.1, 0.02, 0.0"),
    ("course/nb02_bilateral.py", "rng.normal(0, 0.02"),
    ("course/nb04_spectrum.py", "np.pi * 0.4 * t"),
    ("models/act.py", "0.02 * torch.randn"),
    ("plotting/training.py", "alpha=0.4"),
    ("plotting/training.py", "0.4 * (i % 2)"),
    ("sysid/experiments.py", "settle_s: float = 0.4"),
    ("sysid/multidecimation.py", "low_amp_nm: float = 0.02"),
    ("sysid/peer.py", "0.02 <= self.chunk_s"),
    ("widgets.py", "step=0.02"),
}
PERIOD_VALUES = {0.02, 0.4}  # MODEL_PERIOD_S, LONG_PERIOD_S, however they are spelled (20e-3, 0.020, ...)
HEIGHT_TUPLES = {(10.0, 40.0, 70.0), (25.0, 55.0, 85.0)}  # TRAINED_HEIGHTS_MM, INTERPOLATED_MM


def literal_periods(package: Path) -> list[str]:
    """``file:line`` of every float literal equal to a period, or tuple equal to the trained or
    unlearned heights, in the package outside params.py and not in ``NOT_A_PERIOD``."""
    found = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).as_posix()
        if rel == "params.py":
            continue
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            hit = isinstance(node, ast.Constant) and isinstance(node.value, float) and node.value in PERIOD_VALUES
            if isinstance(node, ast.Tuple) and all(isinstance(e, ast.Constant) for e in node.elts):
                hit = tuple(float(e.value) for e in node.elts if isinstance(e.value, int | float)) in HEIGHT_TUPLES
            line = lines[node.lineno - 1] if hasattr(node, "lineno") else ""
            if hit and not any(rel == f and piece in line for f, piece in NOT_A_PERIOD):
                found.append(f"{rel}:{node.lineno}: {line.strip()}")
    return found


def test_the_periods_and_heights_have_one_home():
    package = Path(lettersim.__file__).parent
    found = literal_periods(package)
    assert not found, "use lettersim.params (MODEL_PERIOD_S, LONG_PERIOD_S, TRAINED_HEIGHTS_MM, INTERPOLATED_MM):\n" + (
        "\n".join(found)
    )


def test_the_period_check_sees_a_literal(tmp_path):
    (tmp_path / "mod.py").write_text("PERIOD = 20e-3\nHOLD = (25.0, 55.0, 85.0)\nOK = 0.03\n")
    assert [f.split(":")[1] for f in literal_periods(tmp_path)] == ["1", "2"]
