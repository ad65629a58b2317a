"""Work spread over worker processes: in order, one thread each, nothing run for no calls."""

import os
from functools import partial

import pytest

from lettersim.machine import in_worker_processes


def _where(k: int, nthread: int) -> tuple[int, int, int, int]:
    import torch

    return k, nthread, torch.get_num_threads(), os.getpid()


def _fails(k: int, nthread: int) -> int:
    raise ValueError(f"call {k} failed")


def test_calls_run_in_other_processes_on_one_thread_in_order():
    got = list(in_worker_processes([partial(_where, k) for k in range(5)], jobs=2))
    assert [g[0] for g in got] == [0, 1, 2, 3, 4]
    assert {g[1] for g in got} == {1}  # the MuJoCo batch thread
    assert {g[2] for g in got} == {1}  # torch's threads
    assert os.getpid() not in {g[3] for g in got}
    assert 1 <= len({g[3] for g in got}) <= 2


def test_no_calls_give_no_results_and_a_failing_call_raises_its_error():
    assert list(in_worker_processes([], jobs=4)) == []
    with pytest.raises(ValueError, match="call 1 failed"):
        list(in_worker_processes([partial(_where, 0), partial(_fails, 1)], jobs=2))
