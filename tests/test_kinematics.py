import numpy as np
import pytest

from lettersim.params import TRUE_SLAVE
from lettersim.sim.kinematics import forward_kinematics, inverse_kinematics, tip_jacobian

L1, LF = TRUE_SLAVE.upper_arm_m, TRUE_SLAVE.forearm_m + TRUE_SLAVE.stylus_m


def test_known_poses():
    # upper arm horizontal, forearm hanging: tip straight below the elbow
    np.testing.assert_allclose(forward_kinematics([0, 0, 0], TRUE_SLAVE), [L1, 0, -LF], atol=1e-12)
    # upper arm straight up, forearm horizontal forward
    np.testing.assert_allclose(forward_kinematics([0, np.pi / 2, np.pi / 2], TRUE_SLAVE), [LF, 0, L1], atol=1e-12)
    # base turned 90 degrees: the same arm now reaches along +y
    np.testing.assert_allclose(forward_kinematics([np.pi / 2, 0, 0], TRUE_SLAVE), [0, L1, -LF], atol=1e-12)


def test_ik_inverts_fk_over_the_workspace():
    rng = np.random.default_rng(1)
    theta = rng.uniform([-0.5, 0.2, -0.3], [0.5, 1.2, 1.0], size=(200, 3))
    tip = forward_kinematics(theta, TRUE_SLAVE)
    np.testing.assert_allclose(inverse_kinematics(tip, TRUE_SLAVE, check_limits=False), theta, atol=1e-9)


def test_jacobian_matches_finite_differences():
    theta = np.array([0.2, 0.7, 0.4])
    eps = 1e-7
    num = np.stack(
        [
            (forward_kinematics(theta + eps * e, TRUE_SLAVE) - forward_kinematics(theta - eps * e, TRUE_SLAVE))
            / (2 * eps)
            for e in np.eye(3)
        ],
        axis=1,
    )
    np.testing.assert_allclose(tip_jacobian(theta, TRUE_SLAVE), num, atol=1e-8)


def test_ik_errors_name_the_point_and_range():
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics(np.array([0.5, 0, 0]), TRUE_SLAVE)
    with pytest.raises(ValueError, match=r"theta2 = .* rad, outside the joint range"):
        inverse_kinematics(np.array([0.05, 0.0, -0.25]), TRUE_SLAVE)
