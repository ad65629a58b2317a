"""How many pytest-xdist workers ``-n auto`` (pyproject's addopts) starts: none for a run of one file.

``--dist loadfile`` keeps each file on one worker, so a run of one file (a test module, a
notebook, or test ids inside one file) cannot use a second worker and would only pay for starting
it (torch and lettersim imported again): it runs in this process. Any other run gets xdist's own
count, the physical cores (two on CI) or ``PYTEST_XDIST_AUTO_NUM_WORKERS``; ``-n 0`` is one
process always. Here, beside pyproject.toml, so that it is loaded for any path under the checkout.
"""

import os
from pathlib import Path

import pytest

# Under pytest-xdist every worker is one process of the run's parallelism: a worker (and every kernel or
# subprocess it starts, which inherit the environment) that also ran a thread per core would wait for the
# other workers' threads. One OpenMP thread each; no result depends on it (training runs on one torch thread
# always, and a world's closed-loop run is bit for bit the same at any thread count).
if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) > 1:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    torch.set_num_threads(1)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    files = {Path(config.invocation_params.dir, arg.split("::")[0]) for arg in config.args}
    if len(files) == 1 and files.pop().is_file():
        return 0
    return None  # xdist's own count
