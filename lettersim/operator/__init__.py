"""The human operator: stroke plans, a hand model, and teleoperation."""

from lettersim.operator.human import HUMAN_PRESETS, HumanConfig, Operator, TrialVariation, human_config
from lettersim.operator.letters import LETTER_A, Letter, letter_a
from lettersim.operator.teleop import Disturbance, Teleop, start_pose, teleoperate

__all__ = [
    "Disturbance",
    "HUMAN_PRESETS",
    "LETTER_A",
    "HumanConfig",
    "Letter",
    "Operator",
    "Teleop",
    "TrialVariation",
    "human_config",
    "letter_a",
    "start_pose",
    "teleoperate",
]
