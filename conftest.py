"""How many pytest-xdist workers ``-n auto`` (pyproject's addopts) starts: none for a run of one file.

``--dist loadfile`` keeps each file on one worker, so a run of one file (a test module, a
notebook, or test ids inside one file) cannot use a second worker and would only pay for starting
it (torch and lettersim imported again): it runs in this process. Any other run gets xdist's own
count, the physical cores (two on CI) or ``PYTEST_XDIST_AUTO_NUM_WORKERS``; ``-n 0`` is one
process always. Here, beside pyproject.toml, so that it is loaded for any path under the checkout.
"""

from pathlib import Path

import pytest


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    files = {Path(config.invocation_params.dir, arg.split("::")[0]) for arg in config.args}
    if len(files) == 1 and files.pop().is_file():
        return 0
    return None  # xdist's own count
