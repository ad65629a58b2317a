"""lettersim.course.answers: a check's arguments written as data in the kernel and read back by the grader."""

import numpy as np

from lettersim.course.answers import read_answers, write_answers


def test_numpy_scalars_come_back_as_plain_numbers(tmp_path):
    lost = {np.float64(0.02): np.float64(0.001), round(np.float64(0.34), 2): 0.0098}  # as a notebook makes them
    path = tmp_path / "answers.json"
    write_answers(path, [lost, np.int64(3), np.float32(0.5)], {"g": np.float64(7.5)})
    (got_lost, n, half), kwargs = read_answers(path, ["lost", "n", "half"])
    assert got_lost == {0.02: 0.001, 0.34: 0.0098} and all(type(k) is float for k in got_lost)
    assert (n, half, kwargs) == (3, 0.5, {"g": 7.5}) and type(n) is int


def test_arrays_and_nesting_come_back_as_written(tmp_path):
    shares = {"theta_s": np.array([0.9, 0.8, 0.7]), "tau_res_s": [0.1, (0.2, None)]}
    path = tmp_path / "answers.json"
    write_answers(path, [shares], {})
    (got,), _ = read_answers(path, ["shares"])
    np.testing.assert_array_equal(got["theta_s"], shares["theta_s"])
    assert got["tau_res_s"] == [0.1, (0.2, None)]
