"""The device model (``DeviceConfig``): the ideal preset is today's pair, the touch preset's dry
friction, torque step and one-sample delay do what they say, and the Control targets of
tests/test_bilateral.py measured on the touch preset (docs/device.md: which hold, which fail, why)."""

import numpy as np
import pytest

from lettersim.metrics import teleop_report
from lettersim.operator import teleoperate
from lettersim.operator.teleop import Teleop
from lettersim.params import DEVICE_PRESETS, TRUE_MASTER, TRUE_SLAVE, DeviceConfig, as_device, tip_z_m
from lettersim.sim.touch import PairLayout, build_pair_model, pair_xml
from lettersim.sim.world import TouchPairWorld

TOUCH = DEVICE_PRESETS["touch"]
HEIGHTS = [10.0, 40.0, 70.0]


def test_the_ideal_preset_is_the_default_device_and_adds_nothing():
    ideal = DEVICE_PRESETS["ideal"]
    assert ideal == DeviceConfig() and ideal.ideal and not TOUCH.ideal
    arm = (1e-3, 1e-3, 1e-3)
    assert pair_xml(TRUE_MASTER, TRUE_SLAVE, arm, arm, PairLayout(), 40.0, ideal) == pair_xml(
        TRUE_MASTER, TRUE_SLAVE, arm, arm, PairLayout(), 40.0
    )
    assert not build_pair_model(device=ideal).dof_frictionloss.any()
    assert np.allclose(build_pair_model(device=TOUCH).dof_frictionloss, np.tile(TOUCH.tau_static_nm, 2))


def test_an_ideal_teleoperation_is_bit_for_bit_the_default_one():
    a = teleoperate([40.0], 1.0, seed=0, progress=False)[0]
    b = teleoperate([40.0], 1.0, seed=0, progress=False, device="ideal")[0]
    assert np.array_equal(a.theta_s, b.theta_s) and np.array_equal(a.tau_cmd_m, b.tau_cmd_m)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"tau_coulomb_nm": (0.01, -0.01, 0.0)}, ["tau_coulomb_nm[1]", "N m", "[0.0, 0.1]"]),
        ({"tau_coulomb_nm": (0.02,) * 3, "tau_static_nm": (0.01,) * 3}, ["tau_static_nm[0]", "N m", "[0.02, 0.2]"]),
        ({"torque_resolution_nm": (0.0, 0.0, 1.0)}, ["torque_resolution_nm[2]", "N m", "[0.0, 0.05]"]),
        ({"delay_steps": 2}, ["delay_steps", "control periods", "0 or 1"]),
    ],
)
def test_bad_device_values_are_clear_errors(kwargs, words):
    with pytest.raises(ValueError) as err:
        DeviceConfig(**kwargs)
    for w in words:
        assert w in str(err.value)
    with pytest.raises(ValueError, match="allowed: a DeviceConfig or one of"):
        as_device("phantom")


def _push_yaw(device: DeviceConfig, tau1_nm: float, duration_s: float) -> np.ndarray:
    """Both arms' joint-1 (yaw, no gravity) angle (K, 2) [rad] under a constant motor torque; joints 2-3 held by PD."""
    world = TouchPairWorld(1, 40.0, device=device)
    q0 = world.qpos()[0, np.r_[world._qm, world._qs]]
    out = []
    for _ in range(int(round(duration_s / world.dt_s))):
        q = world.qpos()[0, np.r_[world._qm, world._qs]]
        dq = world._qvel[0, world._d6]
        tau = -20.0 * (q - q0) - 0.5 * dq  # a stiff hold of joints 2 and 3 against gravity
        tau[[0, 3]] = tau1_nm
        world.step6(tau[None])
        out.append(q[[0, 3]])
    return np.array(out)


def test_dry_friction_holds_below_static_and_slides_at_coulomb():
    tau_c, tau_s = TOUCH.tau_coulomb_nm[0], TOUCH.tau_static_nm[0]
    held = _push_yaw(TOUCH, 0.5 * (tau_c + tau_s), 0.5)
    assert np.abs(held[-1] - held[0]).max() < 2e-3  # MuJoCo's soft friction creeps a little, no more
    ideal = _push_yaw(DeviceConfig(), 0.5 * (tau_c + tau_s), 0.5)
    assert np.abs(ideal[-1] - ideal[0]).min() > 0.1  # the same torque on the ideal arm turns it far
    # above breakaway the sliding joint feels Coulomb friction, not static: J a = tau - tau_c - D v
    tau = 1.5 * tau_s
    q = _push_yaw(TOUCH, tau, 0.3)
    t = np.arange(1, len(q) + 1) * 1e-3
    for arm, params in enumerate((TRUE_MASTER, TRUE_SLAVE)):
        j, d = params.j[0], params.d_nms_rad
        tc = j / d  # the viscous time constant [s]
        moved = (tau - tau_c) / d * (t - tc * (1 - np.exp(-t / tc)))  # from rest, after one delayed step
        got = q[:, arm] - q[0, arm]
        assert abs(got[-1] / moved[-1] - 1) < 0.1, (arm, got[-1], moved[-1])
        static = (tau - tau_s) / d * (t - tc * (1 - np.exp(-t / tc)))
        assert got[-1] > 1.3 * static[-1]  # sliding at the static level would turn it 40 % less


def test_the_command_reaches_the_motors_quantised_and_one_step_late():
    world = TouchPairWorld(2, 40.0, device=TOUCH)
    res = TOUCH.torque_resolution_nm[0]
    a = np.full((2, 6), 0.123456e-1)
    b = np.full((2, 6), -0.0571e-1)
    world.step6(a)
    assert not world.ctrl()[:, :6].any()  # the amplifier still outputs what it had: nothing
    world.step6(b)
    np.testing.assert_array_equal(world.ctrl()[:, :6], np.rint(a / res) * res)
    assert np.abs(world.ctrl()[:, :6] - a).max() > 1e-6  # rounded to the step, not passed through
    world.step6(np.full((2, 6), 5.0))  # beyond the motor limits
    np.testing.assert_array_equal(world.ctrl()[:, :6], np.rint(b / res) * res)
    world.step6(np.zeros((2, 6)))
    assert np.allclose(world.ctrl()[0, :6], np.tile(TRUE_MASTER.tau_max_nm, 2), atol=res)


# ---------------------------------------------------------------- Control targets under touch
@pytest.fixture(scope="module")
def reports():
    """Seed 0, both devices, the same operators: {device: [report per height]}."""
    return {
        dev: [teleop_report(d, TRUE_SLAVE) for d in teleoperate(HEIGHTS, 15.0, seed=0, progress=False, device=dev)]
        for dev in ("ideal", "touch")
    }


def test_under_touch_action_and_reaction_still_hold(reports):
    assert all(r.action_reaction < 0.10 for r in reports["touch"]), [r.action_reaction for r in reports["touch"]]


def test_under_touch_the_master_leads_the_slave_by_more(reports):
    """Free-motion sync error, the master's lead: dry friction more than doubles it on every height."""
    for ideal, touch in zip(reports["ideal"], reports["touch"], strict=True):
        assert touch.sync_free_rms_rad.max() > 1.5 * ideal.sync_free_rms_rad.max()
        assert ideal.sync_free_rms_rad.max() < 0.005


def test_under_touch_the_letter_fails_at_10_mm_because_the_operator_feels_the_friction_as_paper(reports):
    """The failure, pinned: at 10 mm the slave writes a third of the A (coverage 0.36 on seed 0, as in
    docs/device.md); its cause: on the way down the operator feels the dry friction as the paper's
    push (the hand's 0.3 N contact threshold) and writes in the air above it."""
    score = reports["touch"][0].letter
    assert score.coverage < 0.95 and reports["ideal"][0].letter.coverage >= 0.95
    above = {}
    for dev in ("ideal", "touch"):
        tele = Teleop([10.0], seed=0, device=dev)
        worst = -np.inf
        for k in range(15000):
            tele.step()
            op = tele.operator
            if k % 50 == 0 and op.z_found[0]:
                worst = max(worst, (op.z_paper[0] - tip_z_m(10.0)) * 1e3)
        above[dev] = worst
    assert above["ideal"] < 1.0 and above["touch"] > 5.0, above  # the remembered paper [mm above the real one]


def test_an_operator_who_watches_the_ink_finds_the_paper_under_touch(reports):
    """contact_by="sight" (the ink seen 0.2 s late, not the felt push): under touch at 10 mm the pen
    is on the paper over 3 s (feel: about 1 s), the remembered paper lies within 5 mm of the real one (seed 0: 2.6 mm),
    the letter covers far more (seed 0: 0.78 against feel's 0.36) and the master's lead falls back
    under 10 mrad; docs/device.md has seeds 0-2 at every height."""
    from dataclasses import replace

    from lettersim.operator import HUMAN_PRESETS

    sight = replace(HUMAN_PRESETS["today"], contact_by="sight")
    tele = Teleop([10.0], seed=0, device="touch", human=sight)
    worst = 0.0
    for k in range(15000):
        tele.step()
        if k % 50 == 0 and tele.operator.z_found[0]:
            worst = max(worst, abs(tele.operator.z_paper[0] - tip_z_m(10.0)) * 1e3)
    assert worst < 5.0, worst  # the eye's 0.2 s at the 20 mm/s descent: up to 4 mm deep (feel: 13-30 mm high)
    (demo,) = teleoperate([10.0], 15.0, seed=0, progress=False, device="touch", human=sight)
    r = teleop_report(demo, TRUE_SLAVE)
    felt = reports["touch"][0]
    assert r.force.contact_s > 3.0 > felt.force.contact_s
    assert r.letter.coverage > felt.letter.coverage + 0.3
    assert r.sync_free_rms_rad.max() < 0.010 < felt.sync_free_rms_rad.max() + 0.001
    with pytest.raises(ValueError, match="contact_by = 'touch' is not known; allowed: feel, sight"):
        replace(sight, contact_by="touch")


def test_least_squares_without_a_coulomb_term_takes_it_as_viscous_friction():
    """On the touch device the friction fit's slope through +-v absorbs the Coulomb step:
    D_hat = D + F_c sum|v| / sum v^2 over the runs' cruise speeds (the same number of samples each)."""
    from lettersim import sysid

    recs = sysid.run_campaign(seed=0, device="touch")
    with pytest.raises(ValueError, match="the model explains only"):
        sysid.identify_pair(recs)  # the inertia fits' 90 % check refuses them
    ident = sysid.identify_pair(recs, min_inertia_r2=0.0)
    truth = sysid.true_params()
    v = np.asarray(sysid.FrictionExperiment().speeds_rad_s)
    for arm in ("master", "slave"):
        d = truth[arm].d_nms_rad
        expected = d + TOUCH.tau_coulomb_nm[0] * v.sum() / (v**2).sum()
        assert ident.arm(arm).d_nms_rad == pytest.approx(expected, rel=0.05), arm
