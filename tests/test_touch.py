"""The MuJoCo model realises the parameters it was built from, in the paper's structure."""

import mujoco
import numpy as np
import pytest

from lettersim.params import PAPER_MASTER, PAPER_SLAVE, TRUE_MASTER, TRUE_SLAVE
from lettersim.sim.touch import PairLayout, build_pair_model, device_to_joint, effective_params, joint_to_device


@pytest.fixture(scope="module")
def model():
    return build_pair_model()


@pytest.mark.parametrize(
    "arm, true, paper", [("master", TRUE_MASTER, PAPER_MASTER), ("slave", TRUE_SLAVE, PAPER_SLAVE)]
)
def test_effective_params_match_design_and_table_ii(model, arm, true, paper):
    fit = effective_params(model, arm)
    # eqs. 6-7 describe MuJoCo's gravity torques over random poses to within 1%
    assert fit.rel_residual < 0.01
    got = fit.params
    for name in ("d_nms_rad", "gc1_nm", "gc2_nm", "gc3_nm"):
        assert getattr(got, name) == pytest.approx(getattr(true, name), rel=0.01), name
        assert getattr(got, name) > 0, f"{name} must be non-zero so identification has something to find"
        assert abs(getattr(got, name) / getattr(paper, name) - 1) <= 0.20, name
    np.testing.assert_allclose(got.j_kg_m2, true.j_kg_m2, rtol=0.01)
    np.testing.assert_allclose(got.j_kg_m2, paper.j_kg_m2, rtol=0.20)


def test_master_and_slave_differ_as_in_table_ii(model):
    m, s = effective_params(model, "master").params, effective_params(model, "slave").params
    assert s.j_kg_m2[0] > m.j_kg_m2[0] and s.j_kg_m2[1] < m.j_kg_m2[1] and s.j_kg_m2[2] > m.j_kg_m2[2]
    assert s.d_nms_rad > m.d_nms_rad and s.gc1_nm > m.gc1_nm and s.gc3_nm > m.gc3_nm


def test_a_wrong_model_is_detected():
    # the check above can fail: a heavier forearm moves gc2/gc3 away from the design
    model = build_pair_model()
    body = model.body("slave_fore").id
    model.body_mass[body] *= 1.3
    fit = effective_params(model, "slave")
    assert fit.params.gc3_nm == pytest.approx(TRUE_SLAVE.gc3_nm * 1.3, rel=1e-6)


def test_device_angles_are_the_forearms_own_angle(model):
    theta = np.array([0.1, 0.6, 0.3])
    np.testing.assert_allclose(joint_to_device(device_to_joint(theta)), theta)
    data = mujoco.MjData(model)
    qadr = [model.joint(f"slave_j{j}").qposadr[0] for j in (1, 2, 3)]
    data.qpos[qadr] = device_to_joint(theta)
    mujoco.mj_forward(model, data)
    fore = data.xmat[model.body("slave_fore").id].reshape(3, 3)
    down = fore @ np.array([0.0, 0.0, -1.0])  # the forearm's axis in the world
    # angle from hanging straight down, in the arm's vertical plane
    horizontal = np.hypot(down[0], down[1])
    assert np.arctan2(horizontal, -down[2]) == pytest.approx(theta[2], abs=1e-9)


def test_layout_rejects_a_paper_out_of_reach():
    with pytest.raises(ValueError, match=r"out of reach.*\[0.10, 0.20\] m"):
        PairLayout(paper_forward_m=0.3)
