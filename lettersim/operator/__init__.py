"""The human operator: stroke plans, a hand model, and teleoperation."""

from lettersim.operator.human import HumanConfig, Operator, TrialVariation
from lettersim.operator.letters import LETTER_A, Letter, letter_a
from lettersim.operator.teleop import Teleop, start_pose, teleoperate

__all__ = [
    "LETTER_A",
    "HumanConfig",
    "Letter",
    "Operator",
    "Teleop",
    "TrialVariation",
    "letter_a",
    "start_pose",
    "teleoperate",
]
