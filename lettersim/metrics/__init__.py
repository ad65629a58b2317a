"""How well a letter was written and how the pair behaved: letter scores, writing force, teleoperation.

- ``strict``: the course's success criterion, each 15 s letter on its own (every stroke, in order).
- ``letter``: the whole-ink scores (coverage, precision, F1; registered or not).
- ``force``: the pen force while writing, pen-downs.
- ``teleop``: one demonstration's sync, action-reaction and RFOB figures.
- ``pose``: how much of a run's pose lies outside the training data's range.
- ``stats``: success rates with Wilson intervals, pooled and per training seed; a permutation test.
"""

from lettersim.metrics.force import WritingForce, n_strokes, writing_force
from lettersim.metrics.letter import (
    LetterScore,
    Registration,
    letter_score,
    point_to_segments_mm,
    register_letter,
    registered_letter_score,
    stroke_samples,
)
from lettersim.metrics.pose import excursion, outside_per_joint, pen_lift_mm, pose_range, share_outside
from lettersim.metrics.stats import SuccessRate, permutation_test, success_rate, t_interval, wilson_interval
from lettersim.metrics.strict import (
    Criteria,
    LetterVerdict,
    RunScore,
    check_ink,
    check_strokes,
    ink_cells,
    letters_in_run,
    score_letter,
    score_run,
)
from lettersim.metrics.teleop import TeleopReport, teleop_report

__all__ = [
    "Criteria",
    "LetterScore",
    "LetterVerdict",
    "Registration",
    "RunScore",
    "SuccessRate",
    "TeleopReport",
    "WritingForce",
    "check_ink",
    "check_strokes",
    "excursion",
    "ink_cells",
    "letters_in_run",
    "letter_score",
    "n_strokes",
    "outside_per_joint",
    "permutation_test",
    "point_to_segments_mm",
    "pen_lift_mm",
    "pose_range",
    "register_letter",
    "registered_letter_score",
    "score_letter",
    "score_run",
    "share_outside",
    "stroke_samples",
    "success_rate",
    "t_interval",
    "teleop_report",
    "wilson_interval",
    "writing_force",
]
