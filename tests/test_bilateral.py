"""Bilateral control on a full 15 s letter at 10, 40 and 70 mm, against these criteria:

- free motion: |theta_m - theta_s| below 0.01 rad RMS on every joint;
- action and reaction: RMS(tau_res_m + tau_res_s) / RMS(tau_res_s) < 0.10 while writing;
- the slave's letter: coverage and precision of the reference both >= 0.95;
- writing force: mean between 0.5 and 2 N, inside that band >= 90 % of the writing time;
- the RFOB's force estimate correlates >= 0.9 with the pen force.
"""

import numpy as np
import pytest
from support import assert_error_names

from lettersim.control import BilateralController, ControlDiverged, common_inertia, four_channel_law
from lettersim.metrics import teleop_report
from lettersim.operator import teleoperate
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, Gains

HEIGHTS = [10.0, 40.0, 70.0]


@pytest.fixture(scope="module")
def reports():
    return [teleop_report(d, TRUE_SLAVE) for d in teleoperate(HEIGHTS, 15.0, seed=0, progress=False)]


@pytest.mark.parametrize("i", range(3))
def test_position_sync_in_free_motion(reports, i):
    assert (reports[i].sync_free_rms_rad < 0.01).all(), reports[i].sync_free_rms_rad


@pytest.mark.parametrize("i", range(3))
def test_action_and_reaction_in_contact(reports, i):
    assert reports[i].action_reaction < 0.10


@pytest.mark.parametrize("i", range(3))
def test_the_slave_writes_a_legible_a(reports, i):
    score = reports[i].letter
    assert score.coverage >= 0.95 and score.precision >= 0.95, score


@pytest.mark.parametrize("i", range(3))
def test_writing_force_between_half_and_two_newtons(reports, i):
    force = reports[i].force
    assert force.contact_s > 3.0  # three strokes of writing
    assert 0.5 <= force.mean_n <= 2.0, force
    assert force.in_band >= 0.9, force


@pytest.mark.parametrize("i", range(3))
def test_rfob_estimates_the_pen_force(reports, i):
    assert reports[i].rfob_force_corr >= 0.9


def test_without_the_force_channel_action_and_reaction_fail():
    d = teleoperate([40.0], 6.0, seed=0, progress=False, gains=Gains(kf=0.0))[0]
    assert teleop_report(d, TRUE_SLAVE).action_reaction > 0.3


def test_an_unstable_gain_stops_with_an_error_naming_it():
    with pytest.raises(ControlDiverged, match=r"Kf = 5\.0"):
        teleoperate([40.0], 4.0, seed=0, progress=False, gains=Gains(kf=5.0))


@pytest.mark.parametrize(
    "gains, words",
    [
        (lambda: Gains(kp=0.0), ["kp", "1/s^2"]),
        (lambda: Gains(kd=-1.0), ["kd", "1/s"]),
        (lambda: Gains(g_dob_rad_s=-40.0), ["g_dob_rad_s", "rad/s"]),
    ],
)
def test_bad_gains_are_clear_errors(gains, words):
    assert_error_names(gains, words)


def test_cutoff_above_nyquist_is_a_clear_error():
    with pytest.raises(ValueError, match=r"g_rfob_rad_s = 4000.0 rad/s .* allowed: \(0, 3142\) rad/s"):
        BilateralController(TRUE_MASTER, TRUE_SLAVE, Gains(g_rfob_rad_s=4000.0))


def test_same_seed_same_demo_other_seed_other_demo():
    a, b = (teleoperate([40.0], 1.5, seed=3, progress=False)[0] for _ in range(2))
    c = teleoperate([40.0], 1.5, seed=4, progress=False)[0]
    assert np.array_equal(a.theta_s, b.theta_s) and not np.array_equal(a.theta_s, c.theta_s)


def test_four_channel_law_is_what_the_controller_applies():
    """``four_channel_law`` (the course's reference for eqs. 3-4) gives the controller's tau_ref."""
    rng = np.random.default_rng(3)
    gains = Gains(kp=90.0, kd=15.0, kf=0.7)
    ctl = BilateralController(TRUE_MASTER, TRUE_SLAVE, gains, n=4)
    theta0 = rng.normal(0, 0.2, (4, 6))
    ctl.reset(theta0[:, :3], theta0[:, 3:], np.zeros((4, 3)), np.zeros((4, 3)))
    theta1 = theta0 + rng.normal(0, 1e-3, (4, 6))
    tau_cmd, st = ctl.step6(theta1)
    ref_m, ref_s = four_channel_law(
        st.theta[:, :3], st.theta[:, 3:], st.dtheta[:, :3], st.dtheta[:, 3:],
        st.tau_res[:, :3], st.tau_res[:, 3:], common_inertia(TRUE_MASTER, TRUE_SLAVE), gains,
    )  # fmt: skip
    tau_ref = tau_cmd - ctl.est.dob.tau_dis  # the torques stay far below the motor limits here
    np.testing.assert_allclose(tau_ref, np.concatenate([ref_m, ref_s], axis=1), rtol=1e-12, atol=1e-15)
    assert np.abs(ref_s).max() > 1e-4  # a law that returned zeros would not pass
