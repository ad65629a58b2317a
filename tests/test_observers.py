import numpy as np
import pytest

from lettersim.control import ArmEstimator, DisturbanceObserver, PseudoDerivative, friction_gravity
from lettersim.control.observers import tip_force_estimate
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, Gains, Timing
from lettersim.sim import TouchPairWorld


def test_dob_recovers_a_known_step_disturbance():
    """A double integrator J ddq = tau - d with d a step: the DOB estimate converges to d."""
    dt, g = 1e-3, 40.0
    params = TRUE_SLAVE
    j = params.j
    dob = DisturbanceObserver(params, g, dt, n=1)
    pd = PseudoDerivative(g, dt, (1, 3))
    q, dq = np.zeros((1, 3)), np.zeros((1, 3))
    pd.reset(q, q)
    dob.reset(np.zeros((1, 3)), np.zeros((1, 3)))
    d = np.array([[0.05, -0.12, 0.03]])
    tau = np.zeros((1, 3))
    for k in range(3000):
        dist = d if k >= 100 else 0 * d
        est = dob.step(tau, pd.step(q))
        tau = -50 * j * q - 10 * j * dq + est  # PD plus DOB compensation keeps it near 0
        dq = dq + (tau - dist) / j * dt
        q = q + dq * dt
    np.testing.assert_allclose(est, d, rtol=0.02)
    assert np.abs(q).max() < 1e-4  # and the compensated plant came back to rest at 0


def test_rfob_reads_a_known_hand_force_on_the_master():
    """Hold both arms in place (PD + DOB) and push the master's tip with a known force."""
    world = TouchPairWorld(1, 40.0)
    est = ArmEstimator([TRUE_MASTER, TRUE_SLAVE], Gains(), Timing(), n=1)
    theta0 = world.encoders()
    est.reset(theta0, friction_gravity(theta0, 0 * theta0, [TRUE_MASTER, TRUE_SLAVE]))
    j = np.tile(TRUE_SLAVE.j, 2)
    push = np.array([[0.0, 0.3, 0.4]])  # N, world frame
    force = []
    for k in range(1500):
        st = est.sense(world.encoders())
        tau = est.actuate(j * (121 * (theta0 - st.theta) - 22 * st.dtheta))  # Table I gains
        world.step6(tau, push if 300 <= k < 1000 else None)
        force.append(tip_force_estimate(st.theta[:, :3], st.tau_res[:, :3], TRUE_MASTER)[0])
    force = np.array(force)
    np.testing.assert_allclose(force[900:1000].mean(0), push[0], atol=0.02)  # steady push
    np.testing.assert_allclose(force[1400:].mean(0), 0.0, atol=0.02)  # released
    np.testing.assert_allclose(force[200:300].mean(0), 0.0, atol=0.02)  # before


def test_friction_gravity_stacks_arms():
    rng = np.random.default_rng(2)
    th, dth = rng.normal(size=(5, 6)), rng.normal(size=(5, 6))
    both = friction_gravity(th, dth, [TRUE_MASTER, TRUE_SLAVE])
    np.testing.assert_allclose(both[:, :3], friction_gravity(th[:, :3], dth[:, :3], TRUE_MASTER))
    np.testing.assert_allclose(both[:, 3:], friction_gravity(th[:, 3:], dth[:, 3:], TRUE_SLAVE))
    assert both[0, 1] == pytest.approx(TRUE_MASTER.gc1_nm * np.cos(th[0, 1]) + TRUE_MASTER.gc2_nm * np.sin(th[0, 2]))
