"""The machine a run is on: how many CPUs this process may use, and work spread over them."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

__all__ = ["available_cpus", "in_worker_processes"]

T = TypeVar("T")


def available_cpus() -> int:
    """CPUs this process may run on (its affinity where the platform has one), at least 1."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def in_worker_processes(calls: Sequence[Callable[..., T]], jobs: int) -> Iterator[T]:
    """``call(nthread=1)`` of every call (a ``functools.partial`` of a module-level function, so that it
    pickles) in ``min(jobs, len(calls))`` worker processes (joblib's loky); a generator of the results in
    the order of ``calls``.

    Each worker runs one torch thread and the call's one MuJoCo batch thread (``nthread=1``): the processes
    are the parallelism, and two workers that each start two threads on two cores wait for each other. The
    results are the same as the calls' in this process whenever a call's result does not depend on its
    thread count (the closed loop's runs do not: a world's run is a function of its own seeds)."""
    if not calls:
        return iter(())
    from joblib import Parallel, delayed

    run = Parallel(n_jobs=max(1, min(jobs, len(calls))), backend="loky", return_as="generator", batch_size=1)
    return run(delayed(_on_one_thread)(call) for call in calls)


def _on_one_thread(call: Callable[..., T]) -> T:
    import torch

    torch.set_num_threads(1)
    return call(nthread=1)
