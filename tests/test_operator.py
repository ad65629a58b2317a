import numpy as np
import pytest

from lettersim.operator import LETTER_A, HumanConfig, Teleop, letter_a
from lettersim.sim.touch import PEN_RADIUS_M, SHOULDER_HEIGHT_M


def test_letter_a_stroke_order_of_fig_9():
    s = LETTER_A.strokes_mm
    apex, left, right = s[0, 0], s[0, 1], s[1, 1]
    assert np.array_equal(s[1, 0], apex)  # both legs start at the apex
    assert apex[1] > left[1] and left[0] < apex[0] < right[0]  # upper middle, lower left, lower right
    assert s[2, 0, 0] < s[2, 1, 0] and s[2, 0, 1] == s[2, 1, 1]  # crossbar left to right
    assert np.array_equal(LETTER_A.home_mm, apex)  # starts and ends above the first stroke's start
    assert np.abs(s).max() <= 45.0  # on the 90 mm sheet


def test_letter_fits_in_15_s():
    ls = LETTER_A
    timed = ls.settle_s + sum(ls.write_s) + sum(ls.move_s) + 3 * ls.lift_s
    descents = 15.0 / HumanConfig().descend_mm_s + 2 * HumanConfig().hover_mm / HumanConfig().descend_mm_s
    assert 1.08 * (timed + descents) < ls.duration_s


def test_bad_letters_are_clear_errors():
    with pytest.raises(ValueError, match=r"shape \(S, 2, 2\)"):
        type(LETTER_A)("X", np.zeros((2, 2)), (1.0,), (1.0,))
    with pytest.raises(ValueError, match="pressure_n"):
        HumanConfig(pressure_n=10.0)


@pytest.mark.parametrize("height", [10.0, 70.0])
def test_the_operator_finds_the_paper_by_touch(height):
    tele = Teleop([height], seed=1)
    for _ in range(4000):
        tele.step()
    op = tele.operator
    assert op.z_found[0]
    found_mm = (op.z_paper[0] + SHOULDER_HEIGHT_M - PEN_RADIUS_M) * 1e3
    # the master sinks a little past the paper before the force is felt (soft bilateral link)
    assert found_mm == pytest.approx(height, abs=3.0)


def test_trials_vary_like_a_person_but_replay_from_a_seed():
    a = Teleop([40.0] * 5, seed=2).operator
    b = Teleop([40.0] * 5, seed=2).operator
    c = Teleop([40.0] * 5, seed=3).operator
    assert np.array_equal(a.strokes_mm, b.strokes_mm) and not np.array_equal(a.strokes_mm, c.strokes_mm)
    size = np.ptp(a.strokes_mm[..., 1], axis=(1, 2))
    assert size.std() > 0.5  # letter heights differ by about a millimetre or more
    assert np.ptp(a.var.pressure_n) > 0.1


def test_a_smaller_letter_can_be_planned():
    small = letter_a(30.0, 24.0)
    assert small.planned_length_mm() < LETTER_A.planned_length_mm()
