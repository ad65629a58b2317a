"""The simulated hardware: the Touch pair's MJCF model and a batched world."""

from lettersim.params import INK_THRESHOLD_N
from lettersim.sim.kinematics import forward_kinematics, inverse_kinematics, tip_jacobian
from lettersim.sim.touch import (
    ARMS,
    PAPER_HALF_MM,
    PAPER_HEIGHT_RANGE_MM,
    GravityFit,
    PairLayout,
    build_pair_model,
    device_to_joint,
    effective_params,
    joint_to_device,
    nominal_theta,
)
from lettersim.sim.workspace import Workspace, workspace
from lettersim.sim.world import Ink, SimulationDiverged, TouchPairWorld

__all__ = [
    "ARMS",
    "INK_THRESHOLD_N",
    "PAPER_HALF_MM",
    "PAPER_HEIGHT_RANGE_MM",
    "GravityFit",
    "Ink",
    "PairLayout",
    "SimulationDiverged",
    "TouchPairWorld",
    "build_pair_model",
    "device_to_joint",
    "effective_params",
    "forward_kinematics",
    "inverse_kinematics",
    "joint_to_device",
    "nominal_theta",
    "tip_jacobian",
    "Workspace",
    "workspace",
]
