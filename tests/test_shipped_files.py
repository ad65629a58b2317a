"""Nothing shipped is lost: a command replaces a file of the data folder, or one git tracks, only with --overwrite."""

import subprocess
from pathlib import Path

import pytest

from lettersim.__main__ import main
from lettersim._io import ShippedFileError, atomic_write_text, keep_shipped, refuse_shipped, shipped
from lettersim.paths import data_path

DEMOS = str(data_path("demos"))


class Reached(Exception):
    """The long work began: the check let the command through."""


def _reached(*args, **kwargs):
    raise Reached


def _track(repo: Path, *files: str) -> None:
    """``repo`` a git repository that tracks ``files`` (made with the text "shipped")."""
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    for name in files:
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        (repo / name).write_text("shipped")
    subprocess.run(["git", "-C", str(repo), "add", *files], check=True)


def test_a_file_of_the_data_folder_or_tracked_by_git_is_shipped(tmp_path, monkeypatch):
    data = tmp_path / "data"
    (data / "demos").mkdir(parents=True)
    (data / "demos" / "demos_20ms.npz").write_text("x")
    monkeypatch.setenv("LETTERSIM_DATA", str(data))
    assert shipped(data / "demos" / "demos_20ms.npz") == f"is shipped data in {data.resolve()}"
    assert shipped(data / "demos" / "new.npz") is None  # a new file in the data folder may be written
    _track(tmp_path / "repo", "kept.json")
    (tmp_path / "repo" / "made_here.json").write_text("{}")
    assert shipped(tmp_path / "repo" / "kept.json") == "is tracked by git"
    assert shipped(tmp_path / "repo" / "made_here.json") is None and shipped(tmp_path / "loose.json") is None
    with pytest.raises(ShippedFileError, match=r"kept.json is tracked by git; give --overwrite to replace it$"):
        refuse_shipped([tmp_path / "repo" / "made_here.json", tmp_path / "repo" / "kept.json"], overwrite=False)
    refuse_shipped([tmp_path / "repo" / "kept.json"], overwrite=True)
    refuse_shipped([tmp_path / "repo" / "kept.json"])  # None: outside keep_shipped() the library writes freely


def test_inside_keep_shipped_an_atomic_write_refuses_and_leaves_the_file(tmp_path):
    _track(tmp_path, "a.json")
    with keep_shipped(), pytest.raises(ShippedFileError, match="a.json is tracked by git"):
        atomic_write_text(tmp_path / "a.json", "lost")
    assert (tmp_path / "a.json").read_text() == "shipped" and not list(tmp_path.glob(".a.json.*"))
    with keep_shipped():
        atomic_write_text(tmp_path / "b.json", "new")  # a new file is no loss
    with keep_shipped(False):
        atomic_write_text(tmp_path / "a.json", "asked for")
    assert (tmp_path / "a.json").read_text() == "asked for"


# argv (run in a repository that tracks `file`), the file it would replace, the work that must not start
SWEEP = ["study", "sweep", "--backend", "serial", "--data", DEMOS, "--theta-periods-ms", "20", "--tau-periods-ms", "20"]
NOTEBOOK = str(Path(__file__).resolve().parents[1] / "notebooks" / "01_system_identification.ipynb")
REPLACERS = {
    "sysid": (["sysid"], "results/identified_params.json", "lettersim.cli.library.run_sysid"),
    "collect": (["collect", "--trials", "1"], "results/demos/demos_1ms.json", "lettersim.cli.library.collect"),
    "collect --period-ms 5": (
        ["collect", "--period-ms", "5"],
        "results/demos/demos_5ms.npz",
        "lettersim.cli.library.collect",
    ),
    "train --seeds": (
        ["train", "--seeds", "0", "--models", "plt"],
        "results/models/seeds/plt_seed0.pt",
        "lettersim.studies.protocol.train_and_save",
    ),
    "train": (["train", "--model", "plt", "--out", "m/plt.pt"], "m/plt.json", "lettersim.cli.library.train_and_save"),
    "evaluate --protocol": (
        ["evaluate", "--protocol"],
        "results/protocol.json",
        "lettersim.cli.library.evaluate_seeds",
    ),
    "study claims": (["study", "claims"], "results/claims.json", "lettersim.cli.study.measure_claims"),
    "study benchmark": (["study", "benchmark"], "results/benchmark.json", "lettersim.cli.study.measure_benchmark"),
    "study conditions": (
        ["study", "conditions"],
        "results/conditions/conditions.md",
        "lettersim.cli.study.run_conditions",
    ),
    "study sweep": (SWEEP, "results/sweep/summary.json", "lettersim.studies.sweep.run_cell"),
    "study sweep, a cell": (SWEEP, "results/sweep/cell_20_20_seed0.json", "lettersim.studies.sweep.run_cell"),
    "study extrapolation": (
        ["study", "extrapolation"],
        "results/conditions/extrapolation.png",
        "lettersim.cli.study.measure_extrapolation",
    ),
    "study extrapolation --pen": (
        ["study", "extrapolation", "--pen", "m.pt"],
        "results/conditions/pen_heights.json",
        "lettersim.cli.study.pen_heights",
    ),
    "reproduce": (["reproduce"], "results/headline.json", "lettersim.cli.library.reproduce"),
    "course student": (
        ["course", "student", NOTEBOOK, "--out", "nb"],
        "nb/01_system_identification.ipynb",
        "lettersim.course.notebooks._write_notebook",
    ),
}


@pytest.mark.parametrize("command", sorted(REPLACERS))
def test_a_command_refuses_to_replace_a_shipped_file_before_any_work(command, tmp_path, monkeypatch, capsys):
    """Each default output is under results/ (the refusal names it); --overwrite lets the command through."""
    argv, file, work = REPLACERS[command]
    _track(tmp_path, file)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(work, _reached)
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err == f"error: {file} is tracked by git; give --overwrite to replace it\n"
    assert captured.out == "" and (tmp_path / file).read_text() == "shipped"
    with pytest.raises(Reached):
        main([*argv, "--overwrite"])


def test_defaults_write_under_results_not_the_data_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in data_path("demos").iterdir())
    args = ["collect", "--heights-mm", "40", "--trials", "1", "--duration-s", "1", "--period-ms", "0", "--json"]
    assert main(args) == 0
    capsys.readouterr()
    assert sorted(p.name for p in (tmp_path / "results" / "demos").iterdir()) == ["demos_1ms.json", "demos_1ms.npz"]
    assert sorted(p.name for p in data_path("demos").iterdir()) == before


def _defaults_of_writers():
    """(function, parameter, default) for every output-like parameter with a path default in the library."""
    import importlib
    import inspect
    import pkgutil

    import lettersim

    names = ("out", "out_dir", "root", "folder", "path", "cache", "dest")
    for info in pkgutil.walk_packages(lettersim.__path__, "lettersim."):
        if info.name.startswith(("lettersim.course", "lettersim.__main__")):
            continue
        module = importlib.import_module(info.name)
        for fname, fn in inspect.getmembers(module, inspect.isfunction):
            if fn.__module__ != info.name:
                continue
            for p in inspect.signature(fn).parameters.values():
                if p.name in names and isinstance(p.default, str | Path):
                    yield f"{info.name}.{fname}", p.name, Path(p.default)


def test_no_library_default_output_is_in_the_data_folder():
    found = list(_defaults_of_writers())
    assert {f for f, _, _ in found} >= {
        "lettersim.studies.reproduce.reproduce",
        "lettersim.studies.recipes.check_recipe",
    }
    for fn, name, default in found:
        assert not default.is_absolute() and default.parts[0] == "results", f"{fn}({name}={str(default)!r})"


def test_save_identified_writes_only_where_told(tmp_path, monkeypatch):
    from lettersim.identified import save_identified
    from lettersim.params import TRUE_MASTER, TRUE_SLAVE

    monkeypatch.setenv("LETTERSIM_DATA", str(tmp_path / "data"))
    (tmp_path / "data").mkdir()
    with pytest.raises(TypeError, match="path"):
        save_identified(TRUE_MASTER, TRUE_SLAVE)  # no default: the shipped file is replaced only when named
    assert not list((tmp_path / "data").iterdir())
    assert save_identified(TRUE_MASTER, TRUE_SLAVE, tmp_path / "p.json").is_file()


def test_train_seeds_by_default_writes_under_results(tmp_path, monkeypatch):
    from lettersim.studies import protocol

    written = []
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(protocol, "train_and_save", lambda m, data, path, *a, **k: written.append(Path(path)) or {})
    protocol.train_seeds(["plt"], [0], progress=False)
    assert written == [Path("results/models/seeds/plt_seed0.pt")]
