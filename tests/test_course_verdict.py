"""lettersim.course.verdict: a prediction and a measurement scored apart."""

import numpy as np
import pytest

from lettersim.course.verdict import Verdict, predicted_and_measured

RIGHT, WRONG = Verdict(True, "your run", 3.0), Verdict(False, "not quite: your run. Hint: look again", 3.0)


@pytest.mark.parametrize(
    ("measured", "guessed", "points"),
    [(RIGHT, True, 3.0), (RIGHT, False, 2.0), (WRONG, True, 1.0), (WRONG, False, 0.0)],
)
def test_each_part_earns_its_own_points(measured, guessed, points):
    v = predicted_and_measured(measured, guessed, "it grows", "think again", "figures", prediction_points=1.0)
    assert v.points == points and v.passed == (points == 3.0)
    assert ("it grows" in v.message) == guessed and ("figures" in v.message) == (points == 3.0)


def test_without_prediction_points_each_part_is_half():
    assert predicted_and_measured(RIGHT, False, "it grows", "think again").points == 1.5


@pytest.mark.parametrize("bad", [0.0, 3.0, -1.0])
def test_prediction_points_must_leave_the_measurement_some(bad):
    with pytest.raises(ValueError, match=rf"prediction_points = {bad:g}; allowed: \(0, 3\)"):
        predicted_and_measured(RIGHT, True, "it grows", "think again", prediction_points=bad)


def test_finite_number_and_array_take_only_finite_numbers():
    from lettersim.course.verdict import finite_array, finite_number

    assert finite_number(0.5) == 0.5 and finite_number(2) == 2.0
    assert [finite_number(v) for v in (True, "0.5", None, float("nan"), float("inf"), [1.0])] == [None] * 6
    assert finite_array([[0.1], [0.2], [0.3]]).tolist() == [0.1, 0.2, 0.3]
    assert finite_array([0.1, 0.2]) is None and finite_array([0.1, float("nan"), 0.3]) is None
    assert finite_array("abc") is None and finite_array([1.0, 2.0], n=2).tolist() == [1.0, 2.0]


def test_float_arrays_takes_exactly_n_arrays_of_numbers():
    from lettersim.course.verdict import float_arrays

    low, high = float_arrays(([1, 2], np.zeros(3, dtype=int)), 2)
    assert low.tolist() == [1.0, 2.0] and high.dtype == float and high.shape == (3,)
    assert [len(float_arrays(np.zeros((k, 4)), k)) for k in (1, 2)] == [1, 2]  # a stacked array's rows
    for bad in ((1, 2, 3), ([1.0],), 5, ("a", "b"), ([1, [2]], [3])):
        assert float_arrays(bad, 2) is None, bad
