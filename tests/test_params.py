import pytest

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
    with pytest.raises(ValueError) as err:
        make()
    for word in words:
        assert word in str(err.value)


def test_arm_params_round_trip():
    assert ArmParams.from_dict(TRUE_SLAVE.as_dict()) == TRUE_SLAVE
