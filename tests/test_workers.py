"""The checkout's conftest.py: ``-n auto`` starts no xdist worker for a run of one file, xdist's count otherwise."""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("root_conftest", ROOT / "conftest.py")
root_conftest = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(root_conftest)


def _workers(*args: str, cwd: Path = ROOT):
    config = SimpleNamespace(args=list(args), invocation_params=SimpleNamespace(dir=cwd))
    return root_conftest.pytest_xdist_auto_num_workers(config)


@pytest.mark.parametrize(
    "args",
    [
        ("tests/test_io.py",),
        ("tests/test_io.py::a_test", "tests/test_io.py"),
        ("notebooks/00_the_touch_pair.ipynb::Cell 0",),
        (str(ROOT / "tests" / "test_io.py"),),
    ],
)
def test_one_file_runs_in_this_process(args):
    assert _workers(*args) == 0


def test_one_file_named_from_its_folder_runs_in_this_process():
    assert _workers("test_io.py", cwd=ROOT / "tests") == 0


@pytest.mark.parametrize(
    "args",
    [
        (str(ROOT / "tests"), str(ROOT / "notebooks")),  # no arguments: the testpaths
        ("tests",),
        ("tests/test_io.py", "tests/test_checks.py"),
        ("tests/test_io.py", "notebooks/00_the_touch_pair.ipynb"),
    ],
)
def test_a_folder_or_several_files_get_xdists_count(args):
    assert _workers(*args) is None
