"""The Control issue's targets, measured on a full 15 s letter at 10, 40 and 70 mm."""

import numpy as np
import pytest

from lettersim.control import BilateralController, ControlDiverged, tip_force_estimate
from lettersim.metrics import letter_score, writing_force
from lettersim.operator import teleoperate
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, Gains

HEIGHTS = [10.0, 40.0, 70.0]


@pytest.fixture(scope="module")
def demos():
    return teleoperate(HEIGHTS, 15.0, seed=0, progress=False)


def contact_windows(d, edge_ms: int = 50):
    """Samples in contact and at least ``edge_ms`` from a landing or a lift."""
    c = d.f_contact_n > 1e-6
    inner = np.convolve(~c, np.ones(2 * edge_ms + 1), "same") == 0
    return c & inner


@pytest.mark.parametrize("i", range(3))
def test_position_sync_in_free_motion(demos, i):
    d = demos[i]
    e = d.theta_m - d.theta_s
    near_contact = np.convolve(d.f_contact_n > 1e-6, np.ones(601), "same") > 0  # within 0.3 s
    rms = np.sqrt((e[~near_contact] ** 2).mean(axis=0))
    assert (~near_contact).sum() > 3000
    assert (rms < 0.01).all(), rms


@pytest.mark.parametrize("i", range(3))
def test_action_and_reaction_in_contact(demos, i):
    d = demos[i]
    c = contact_windows(d)
    total = np.sqrt(((d.tau_res_m + d.tau_res_s)[c] ** 2).mean())
    assert total < 0.10 * np.sqrt((d.tau_res_s[c] ** 2).mean())


@pytest.mark.parametrize("i", range(3))
def test_the_slave_writes_a_legible_a(demos, i):
    d = demos[i]
    score = letter_score(d.ink_xy_mm, d.reference_strokes_mm)
    assert score.coverage >= 0.95 and score.precision >= 0.95, score


@pytest.mark.parametrize("i", range(3))
def test_writing_force_between_half_and_two_newtons(demos, i):
    force = writing_force(demos[i].f_contact_n)
    assert force.contact_s > 4.0  # three strokes of writing
    assert 0.5 <= force.mean_n <= 2.0, force
    # the force builds up over ~0.5 s after each landing (see the note on the Control issue)
    assert force.in_band >= 0.9, force


@pytest.mark.parametrize("i", range(3))
def test_rfob_estimates_the_pen_force(demos, i):
    d = demos[i]
    fz = tip_force_estimate(d.theta_s, d.tau_res_s, TRUE_SLAVE)[:, 2]
    assert np.corrcoef(fz, d.f_contact_n)[0, 1] >= 0.9


def test_without_the_force_channel_action_and_reaction_fail():
    d = teleoperate([40.0], 6.0, seed=0, progress=False, gains=Gains(kf=0.0))[0]
    c = contact_windows(d)
    total = np.sqrt(((d.tau_res_m + d.tau_res_s)[c] ** 2).mean())
    assert total > 0.3 * np.sqrt((d.tau_res_s[c] ** 2).mean())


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
    with pytest.raises(ValueError) as err:
        gains()
    for w in words:
        assert w in str(err.value)


def test_cutoff_above_nyquist_is_a_clear_error():
    with pytest.raises(ValueError, match=r"g_rfob_rad_s = 4000.0 rad/s .* allowed: \(0, 3142\) rad/s"):
        BilateralController(TRUE_MASTER, TRUE_SLAVE, Gains(g_rfob_rad_s=4000.0))


def test_same_seed_same_demo_other_seed_other_demo():
    a, b = (teleoperate([40.0], 1.5, seed=3, progress=False)[0] for _ in range(2))
    c = teleoperate([40.0], 1.5, seed=4, progress=False)[0]
    assert np.array_equal(a.theta_s, b.theta_s) and not np.array_equal(a.theta_s, c.theta_s)
