"""The batched world: contact, ink, height changes, batch equivalence and bad input."""

import mujoco
import numpy as np
import pytest
from support import assert_error_names

from lettersim.control.observers import friction_gravity
from lettersim.params import EncoderConfig
from lettersim.sim import SimulationDiverged, TouchPairWorld, tip_jacobian
from lettersim.sim.touch import PEN_RADIUS_M


def press(world: TouchPairWorld, force_n: float, steps: int) -> None:
    """Hold both arms against gravity and push the pen down with ``force_n`` (true state)."""
    for _ in range(steps):
        theta_m, theta_s = world.theta_true()
        dtheta_m, dtheta_s = world.dtheta_true()
        push = np.einsum("nij,i->nj", tip_jacobian(theta_s, world.slave), [0.0, 0.0, -force_n])
        push[:, 1] += push[:, 2]
        tau_s = friction_gravity(theta_s, 0 * theta_s, world.slave) + push - 0.02 * dtheta_s
        tau_m = friction_gravity(theta_m, 0 * theta_m, world.master) - 0.02 * dtheta_m
        world.step(tau_m, tau_s)


def test_pen_pressed_with_1n_writes_where_it_stands():
    world = TouchPairWorld(1, 40.0)
    press(world, 1.0, 1500)
    force = world.contact_force_n()[0]
    assert force == pytest.approx(1.0, rel=0.05)
    tip = world.pen_tip_m()[0]
    penetration_mm = (40.0e-3 - (tip[2] - PEN_RADIUS_M)) * 1e3
    assert 0 <= penetration_mm < 0.5
    ink = world.ink(0)
    assert len(ink) > 500
    # the last ink lies under the pen, in paper coordinates
    np.testing.assert_allclose(ink.xy_mm[-1], world.paper_xy_mm(tip), atol=0.05)
    assert ink.force_n[-1] == pytest.approx(force, rel=0.05)


def test_no_ink_in_free_air():
    world = TouchPairWorld(1, 40.0)
    press(world, 0.0, 300)  # hovering 15 mm above the paper
    assert len(world.ink(0)) == 0
    assert world.contact_force_n()[0] == 0.0


def test_paper_height_changes_mid_run():
    world = TouchPairWorld(2, [55.0, 55.0])
    press(world, 1.0, 1000)
    z_before = world.pen_tip_m()[:, 2].copy()
    world.set_paper_height(40.0, ids=[1])
    np.testing.assert_allclose(world.heights_mm, [55.0, 40.0])
    press(world, 1.0, 1500)
    z_after = world.pen_tip_m()[:, 2]
    assert z_after[0] == pytest.approx(z_before[0], abs=2e-4)  # world 0 did not move
    assert (z_before[1] - z_after[1]) * 1e3 == pytest.approx(15.0, abs=0.5)  # the pen followed the paper down
    assert world.contact_force_n()[1] == pytest.approx(1.0, rel=0.05)


def torque_program(n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    t = k * 1e-3
    phase = np.arange(n)[:, None] + np.arange(3)[None, :]
    return 0.05 * np.sin(3 * t + phase), 0.15 + 0.05 * np.cos(2 * t + phase)


def test_world_i_of_a_batch_is_bit_identical_to_it_run_alone():
    heights = [10.0, 40.0, 70.0]
    batch = TouchPairWorld(3, heights, seed=7)
    alone = [TouchPairWorld(1, [h], seed=7, world_ids=[i]) for i, h in enumerate(heights)]
    raw_model = batch.model
    raw = [batch.mjdata(i) for i in range(3)]
    for k in range(400):
        tm, ts = torque_program(3, k)
        enc = batch.read_encoders()
        batch.step(tm, ts)
        for i, w in enumerate(alone):
            enc_i = w.read_encoders()
            assert np.array_equal(enc[0][i], enc_i[0][0]) and np.array_equal(enc[1][i], enc_i[1][0])
            w.step(tm[i : i + 1], ts[i : i + 1])
            raw[i].ctrl[:] = np.concatenate([tm[i], ts[i], np.zeros(3)])
            mujoco.mj_step(raw_model, raw[i])
    for i, w in enumerate(alone):
        qb = np.concatenate(batch.theta_true())[[i, 3 + i]]
        assert np.array_equal(qb, np.concatenate(w.theta_true()))
        assert np.array_equal(batch.qpos()[i], raw[i].qpos)  # and to plain mj_step on one MjData
    assert not np.array_equal(batch.qpos()[0], batch.qpos()[1])  # the worlds really differ


def test_encoders_are_quantised_and_noisy():
    enc = EncoderConfig()
    world = TouchPairWorld(1, 40.0, encoder=enc)
    samples = np.array([world.read_encoders()[1][0] for _ in range(2000)])
    counts = samples / enc.resolution_rad
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert samples[:, 1].std() > 0.3 * enc.noise_std_rad  # noise on by default
    quiet = TouchPairWorld(1, 40.0, encoder=EncoderConfig(noise_std_rad=0.0, resolution_rad=0.0))
    np.testing.assert_array_equal(quiet.read_encoders()[1], quiet.theta_true()[1])


def test_same_seed_same_noise_other_seed_other_noise():
    a, b, c = (TouchPairWorld(2, 40.0, seed=s) for s in (1, 1, 2))
    ra, rb, rc = (np.array([w.read_encoders()[1] for _ in range(50)]) for w in (a, b, c))
    assert np.array_equal(ra, rb) and not np.array_equal(ra, rc)


def test_torques_saturate_at_the_motor_limits():
    world = TouchPairWorld(1, 40.0)
    world.step(np.full((1, 3), 10.0), np.full((1, 3), -10.0))
    tau_max = list(world.master.tau_max_nm) + [-t for t in world.slave.tau_max_nm]
    np.testing.assert_allclose(world.ctrl()[0, :6], tau_max)


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: TouchPairWorld(1, 120.0), ["heights_mm[0]", "120.0", "mm", "[0.0, 110.0]"]),
        (lambda: TouchPairWorld(2, [10.0, -5.0]), ["heights_mm[1]", "mm"]),
        (lambda: TouchPairWorld(2, [10.0, 20.0, 30.0]), ["shape (2,)"]),
        (lambda: TouchPairWorld(0), ["n_worlds", ">= 1"]),
        (lambda: TouchPairWorld(1).reset(40.0, theta0=np.zeros(3)), ["theta0", "(1, 3)", "rad"]),
        (lambda: TouchPairWorld(1).step(np.zeros(3), np.zeros((1, 3))), ["(1, 3)", "N m"]),
        (lambda: TouchPairWorld(1).set_paper_height(111.0), ["mm", "[0.0, 110.0]"]),
        (
            lambda: TouchPairWorld(1).reset(40.0, theta0=np.array([[0.0, 0.5, 3.0]])),
            ["theta0[0, 2]", "rad", "[-0.81, 1.25]"],
        ),
    ],
)
def test_bad_input_is_a_clear_error(make, words):
    assert_error_names(make, words)


def test_nan_torque_names_the_world_and_time():
    world = TouchPairWorld(2, 40.0)
    tau = np.zeros((2, 3))
    world.step(tau, tau)
    tau[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"world 1: non-finite torque command or hand force at t = 0.001 s"):
        world.step(np.zeros((2, 3)), tau)


def test_divergence_stops_with_the_world_and_time():
    world = TouchPairWorld(3, 40.0)
    zero = np.zeros((3, 3))
    kick = np.zeros((3, 3))
    kick[2] = [0.0, 0.0, 5000.0]  # an absurd hand force on world 2's master
    with pytest.raises(SimulationDiverged, match=r"world 2 diverged at t = 0\.\d+ s") as err:
        for _ in range(100):
            world.step(zero, zero, f_hand_m=kick)
    assert err.value.world == 2 and f"t = {err.value.t_s:.3f} s" in str(err.value)  # evaluate_model reads them


def test_batch_threads_stay_within_the_worlds_and_the_cpus(monkeypatch):
    import os

    from lettersim.sim.world import batch_threads

    for n in (1, 2, 21):
        assert 1 <= batch_threads(n) <= n
    monkeypatch.setattr(os, "getloadavg", lambda: (50.0, 50.0, 50.0))
    assert batch_threads(21) == 1  # every CPU busy with other work: one thread


def test_mujoco_batch_still_has_the_private_step_the_world_uses():
    """TouchPairWorld steps through mujoco.batch.Batch's C object (``_b.step``) and reports failures with
    ``_check``: no public name skips the per-call checks. A MuJoCo release without them fails here."""
    import mujoco

    from lettersim.sim import TouchPairWorld

    world = TouchPairWorld(n_worlds=1)
    batch = mujoco.batch.Batch(world.model, 1, nthread=1, persistent=True)
    assert callable(batch._b.step) and callable(batch._check)
    assert batch._b.step(None, 1, 0) == 0  # a healthy step: no world failed
