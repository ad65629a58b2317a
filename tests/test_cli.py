import json
import subprocess
import sys
from pathlib import Path

import pytest

from lettersim.__main__ import main
from lettersim.paths import data_dir, data_path
from lettersim.studies.benchmark import BENCHMARK_MODELS
from lettersim.studies.protocol import TRAINING_SEEDS, seed_checkpoint


def test_bench_sim_prints_one_json_line(capsys):
    assert main(["bench", "sim", "--json", "--worlds", "3", "--steps", "50"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["worlds"] == 3
    for key in ("world_steps_per_s", "raw_mj_step_per_s", "ratio_to_raw"):
        assert result[key] > 0
    assert result["pen_force_n"] == pytest.approx(1.0, rel=0.1)  # the workload writes


def test_bench_bad_input_is_a_clear_error(capsys):
    assert main(["bench", "sim", "--worlds", "0"]) == 2
    assert "n_worlds" in capsys.readouterr().err


def test_reproduce_writes_summary_and_figures(tmp_path):
    out = tmp_path / "results"
    proc = subprocess.run(
        [sys.executable, "-m", "lettersim", "reproduce", "--fast", "--every-seed", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    # the every-seed recipe's first ensemble (FAST): every letter at the trained heights and between them
    goal = summary["stages"]["every_seed"]["plt-t x3"]
    assert goal["per_ensemble"] == [1.0] and goal["at_mm"] == {"25": 1.0, "55": 1.0}
    assert json.loads((out / "every_seed.json").read_text())["n_training_seeds"] == {"plt-t x3": 1}
    slave = summary["stages"]["foundation"]["effective_params_1e-3"]["slave"]
    assert slave["gc1_nm"]["model"] == pytest.approx(139.0, rel=0.01)
    head = json.loads((out / "headline.json").read_text())
    assert head["fast"] is True and set(head["models"]) == set(head["plain"]) == {"CONV", "MD", "PLT"}
    successors = {"ACT", "AR"} & {n.upper() for n in ("act", "ar") if (data_dir() / "models" / f"{n}.pt").exists()}
    assert set(head["successors"]) == successors
    table = (out / "table.md").read_text().splitlines()
    assert [row.split("|")[1].strip() for row in table[2:]] == ["CONV", "MD", "PLT", *sorted(successors)]
    for png in ("touch_pair.png", "workspace.png"):
        assert (out / png).stat().st_size > 10_000
    claims = json.loads((out / "claims.json").read_text())
    seeds = (data_dir() / "models" / "seeds").is_dir()
    want = {"C1", "C2", "C3", "C4", "C5", "C6"} if seeds else {"C4", "C6"}
    assert {c["id"] for c in claims["claims"]} == want, claims["missing"]
    assert bool(claims["missing"]) is not seeds
    for c in claims["claims"]:
        assert c["verdict"] in ("reproduced", "partly", "not reproduced") and len(c["interval"]) == 2, c
    assert summary["stages"]["claims"]["verdicts"] == {c["id"]: c["verdict"] for c in claims["claims"]}
    five = all(seed_checkpoint(m, k).exists() for m in BENCHMARK_MODELS for k in TRAINING_SEEDS)
    if five:  # the successors' benchmark: every model's seeds, the claims' FAST protocol
        bench = json.loads((out / "benchmark.json").read_text())
        assert bench["fast"] is True and set(bench["groups"]) == set(BENCHMARK_MODELS)
        verdicts = {m: {g: r["verdict"] for g, r in rows.items()} for m, rows in bench["groups"].items()}
        assert summary["stages"]["benchmark"]["verdicts"] == verdicts
    else:
        assert "training seeds of" in summary["stages"]["benchmark"]["missing"]
        assert not (out / "benchmark.json").exists()
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_reproduce_retrain_trains_all_three_into_out(tmp_path, monkeypatch):
    from lettersim.models import load_checkpoint
    from lettersim.studies import reproduce as rep

    monkeypatch.setattr(rep, "RETRAIN_FAST_EPOCHS", 2)
    paths = rep.checkpoint_paths(tmp_path, fast=True, retrain=True)
    assert set(paths) == {"conv", "md", "plt"}
    for name, path in paths.items():
        assert path.parent == tmp_path / "models" and path.with_suffix(".json").exists()
        assert load_checkpoint(path, expect=name).train_config.epochs == 2


def _must_not_run(*args, **kwargs):
    raise AssertionError("the long work started before the output folder was checked")


# (argv after the subcommand, with {out} for the impossible path; the long work that must not start,
# patched where the command looks it up)
WRITERS = {
    "collect": (["collect", "--out", "{out}", "--trials", "1"], "lettersim.cli.library.collect"),
    "sweep": (["study", "sweep", "--out", "{out}", "--backend", "serial"], "lettersim.studies.sweep.run_cell"),
    "train": (["train", "--model", "plt", "--out", "{out}/plt.pt"], "lettersim.cli.library.train_and_save"),
    "evaluate": (
        ["evaluate", "--model", "data/models/plt.pt", "--save-trials", "{out}"],
        "lettersim.cli.library.evaluate_model",
    ),
    "reproduce": (["reproduce", "--out", "{out}"], "lettersim.cli.library.reproduce"),
    "sysid": (["sysid", "--out", "{out}/params.json"], "lettersim.cli.library.run_sysid"),
    "train --seeds": (
        ["train", "--seeds", "0", "--out", "{out}", "--models", "plt"],
        "lettersim.studies.protocol.train_and_save",
    ),
    "evaluate --protocol": (
        ["evaluate", "--protocol", "--out", "{out}/protocol.json"],
        "lettersim.cli.library.evaluate_seeds",
    ),
    "study claims": (["study", "claims", "--out", "{out}/claims.json", "--fast"], "lettersim.cli.study.measure_claims"),
    "study benchmark": (
        ["study", "benchmark", "--out", "{out}/benchmark.json", "--fast"],
        "lettersim.cli.study.measure_benchmark",
    ),
}


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_an_unwritable_output_is_one_line_before_any_work(command, tmp_path, monkeypatch, capsys):
    # tests run as root, for whom chmod 0o500 stops nothing: a folder under a regular file cannot be made
    (tmp_path / "file.txt").write_text("not a folder")
    out = tmp_path / "file.txt" / "out"
    args, work = WRITERS[command]
    monkeypatch.setattr(work, _must_not_run)
    assert main([a.format(out=out) for a in args]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"error: cannot write {out}: Not a directory\n" and captured.out == ""


def test_collect_into_a_read_only_folder_is_one_line_and_exit_2(tmp_path):
    """The real command, in its own process: a read-only folder, as a non-root user sees it
    (tempfile.mkstemp is made to fail there with EACCES, since root may write into a 0o555 folder)."""
    script = (
        "import errno, os, sys, tempfile\n"
        "real = tempfile.mkstemp\n"
        "def mkstemp(*a, dir=None, **k):\n"
        "    if str(dir).startswith(sys.argv[1]):\n"
        "        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dir))\n"
        "    return real(*a, dir=dir, **k)\n"
        "tempfile.mkstemp = mkstemp\n"
        "from lettersim.__main__ import main\n"
        "sys.exit(main(['collect', '--out', sys.argv[1], '--trials', '1', '--duration-s', '2']))\n"
    )
    out = tmp_path / "readonly"
    out.mkdir()
    proc = subprocess.run([sys.executable, "-c", script, str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == f"error: cannot write {out}: Permission denied\n"  # one line, no traceback
    assert list(out.iterdir()) == []


def test_an_os_error_while_writing_names_the_file(tmp_path, monkeypatch, capsys):
    """A write that fails after the check (the disk fills up) is one line naming the file, exit 2."""
    import errno
    import os

    from lettersim.data import Dataset

    def full_disk(self, path):
        from lettersim._io import atomic_write

        def write(tmp):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), tmp)

        atomic_write(Path(path).with_suffix(".npz"), write)

    monkeypatch.setattr(Dataset, "save", full_disk)
    args = ["collect", "--out", str(tmp_path), "--heights-mm", "40", "--trials", "1", "--duration-s", "1", "--json"]
    assert main(args) == 2
    captured = capsys.readouterr()
    assert captured.err == f"error: cannot write {tmp_path / 'demos_1ms.npz'}: No space left on device\n"
    assert captured.out == "" and list(tmp_path.iterdir()) == []  # the temporary file is gone too


def test_a_file_that_cannot_be_read_is_one_line(monkeypatch, capsys):
    import errno
    import os

    def missing(*args, **kwargs):
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), "/x/y.pt")

    monkeypatch.setattr("lettersim.cli.library.evaluate_model", missing)
    assert main(["evaluate", "--model", "/x/y.pt"]) == 2
    assert capsys.readouterr().err == "error: /x/y.pt: No such file or directory\n"


def test_ctrl_c_in_a_command_is_one_line_and_exit_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("lettersim.cli.library.evaluate_model", interrupted)
    try:
        code = main(["evaluate", "--model", "data/models/plt.pt"])
    except KeyboardInterrupt:  # escaping, it would stop pytest itself
        pytest.fail("Ctrl-C escaped main() as a traceback")
    assert code == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_seeds_trains_then_keeps_and_protocol_names_missing_seeds(tmp_path, capsys):
    argv = ["train", "--models", "plt", "--seeds", "0", "--out", str(tmp_path), "--epochs", "2", "--json"]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    assert [(r["model"], r["seed"], r["epochs"], r["kept"]) for r in first["checkpoints"]] == [("PLT", 0, 2, None)]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["checkpoints"][0]["kept"] is True
    assert (
        main(
            [
                "evaluate",
                "--protocol",
                "--out",
                str(tmp_path / "p.json"),
                "--models",
                "plt",
                "--seeds",
                "0",
                "1",
                "--seeds-dir",
                str(tmp_path),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert (
        err.startswith("error: 1 of 2 training seeds of plt are missing")
        and "lettersim train --models plt --seeds 0 1" in err
    )


BAD_COLLECT = {  # flags, the one line after "error: "
    "a period below 1 ms": (
        ["--period-ms", "0.3"],
        "period = 0.3 ms cannot be resampled from the 1 ms control period; allowed: 1 ms or longer (e.g. 20), "
        "up to the trial's 15 s",
    ),
    "no trials": (["--trials", "0"], "trials = 0 must be an integer >= 1"),
    "a height off the paper": (
        ["--heights-mm", "40", "500"],
        "heights_mm[1] = 500.0 mm is out of range; allowed: [0.0, 110.0] mm",
    ),
    "a duration of 0": (["--duration-s", "0"], "duration_s = 0.0 s is out of range; allowed: [0.1, 120.0] s"),
}


@pytest.mark.parametrize("case", list(BAD_COLLECT))
def test_collect_refuses_bad_arguments_before_any_folder_or_simulation(case, tmp_path, monkeypatch, capsys):
    flags, why = BAD_COLLECT[case]
    monkeypatch.setattr("lettersim.cli.library.collect", _must_not_run)
    assert main(["collect", "--out", str(tmp_path / "c2" / "deep"), *flags]) == 2
    assert capsys.readouterr().err == f"error: {why}\n"
    assert list(tmp_path.iterdir()) == []  # not even the folder


PLT = str(data_path("models", "plt.pt"))
BAD_ARGUMENTS = {  # a command whose --out is tmp/x/deep, one bad argument, the one line after "error: "
    "evaluate --eval-seeds 0": (
        ["evaluate", "--model", PLT, "--save-trials", "{out}", "--eval-seeds", "0"],
        "seeds = 0 must be an integer >= 1",
    ),
    "evaluate --duration-s 0": (
        ["evaluate", "--model", PLT, "--save-trials", "{out}", "--duration-s", "0"],
        "duration_s = 0.0 s is out of range; allowed: [0.02, 600.0] s",
    ),
    "evaluate a missing checkpoint": (
        ["evaluate", "--model", "{out}.pt", "--save-trials", "{out}"],
        "{out}.pt: no such file (make it with `python -m lettersim train --model {conv,md,plt,act,ar} --data "
        "data/demos --out ...`)",
    ),
    "evaluate --protocol --eval-seeds 0": (
        ["evaluate", "--protocol", "--out", "{out}/p.json", "--eval-seeds", "0"],
        "eval_seeds = 0 is out of range; allowed: whole numbers in [1, 1000]",
    ),
    "train --epochs 0": (
        ["train", "--model", "plt", "--out", "{out}/plt.pt", "--epochs", "0"],
        "epochs = 0 is out of range; allowed: whole numbers in [1, 10000000]",
    ),
    "train --lr -1": (["train", "--model", "plt", "--out", "{out}/plt.pt", "--lr", "-1"], "lr = -1.0 is out of range"),
    "sysid --seed -1": (["sysid", "--out", "{out}/p.json", "--seed", "-1"], "seed = -1 must be a non-negative integer"),
}


@pytest.mark.parametrize("case", list(BAD_ARGUMENTS))
def test_a_bad_argument_is_refused_before_any_folder(case, tmp_path, capsys):
    argv, why = BAD_ARGUMENTS[case]
    out = tmp_path / "x" / "deep"
    assert main([a.replace("{out}", str(out)) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {why.replace('{out}', str(out))}") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_collect_with_the_varied_operator_records_it_in_the_sidecar(tmp_path, capsys):
    from dataclasses import asdict

    from lettersim.operator import HUMAN_PRESETS

    operator = _collect_operator(tmp_path, capsys, "--operator", "varied", refused="sloppy")
    assert operator == {"preset": "varied", "config": asdict(HUMAN_PRESETS["varied"])}


def test_collect_with_the_operator_who_watches_the_ink_records_it(tmp_path, capsys):
    operator = _collect_operator(tmp_path, capsys, "--contact-by", "sight", refused="smell")
    assert operator["preset"] is None  # today's preset with another way to find the paper
    assert operator["config"]["contact_by"] == "sight" and operator["config"]["sight_delay_s"] == 0.2


def _collect_operator(tmp_path, capsys, flag: str, value: str, refused: str) -> dict:
    """The sidecar's operator after ``collect`` of one 1 s letter at 40 mm with ``flag value``; that
    ``flag refused`` is an invalid choice (exit 2) is checked on the way."""
    args = ["collect", "--out", str(tmp_path), "--heights-mm", "40", "--trials", "1", "--duration-s", "1"]
    assert main([*args, "--period-ms", "0", flag, value, "--json"]) == 0
    meta = json.loads((tmp_path / "demos_1ms.json").read_text())
    with pytest.raises(SystemExit) as bad:
        main([*args, flag, refused])
    assert bad.value.code == 2 and f"invalid choice: '{refused}'" in capsys.readouterr().err
    return meta["operator"]


def test_collect_and_evaluate_take_the_device(tmp_path, capsys):
    """``--device touch`` reaches the simulation: the dataset's sidecar and evaluate's JSON name it."""
    args = ["collect", "--out", str(tmp_path), "--heights-mm", "40", "--trials", "1", "--duration-s", "2"]
    assert main([*args, "--device", "touch", "--period-ms", "0", "--json"]) == 0
    meta = json.loads((tmp_path / "demos_1ms.json").read_text())
    assert meta["device"]["delay_steps"] == 1 and meta["device"]["tau_static_nm"] == [0.015] * 3
    capsys.readouterr()
    model = str(Path(__file__).parents[1] / "data" / "models" / "plt.pt")
    ev = ["evaluate", "--model", model, "--heights-mm", "40", "--seeds", "1", "--duration-s", "0.5", "--json"]
    assert main([*ev, "--device", "touch"]) == 0
    assert json.loads(capsys.readouterr().out)["device"] == "touch"
    with pytest.raises(SystemExit) as bad:  # argparse's choices: ideal or touch
        main([*ev, "--device", "phantom"])
    err = capsys.readouterr().err
    assert bad.value.code == 2 and "invalid choice: 'phantom'" in err and "'touch'" in err


def test_help_lists_ten_commands_without_importing_torch_or_the_studies():
    code = (
        "import sys, contextlib, io\n"
        "from lettersim.__main__ import main\n"
        "buf = io.StringIO()\n"
        "with contextlib.redirect_stdout(buf):\n"
        "    rc = main(['--help'])\n"
        "print(rc, 'torch' in sys.modules, any(m.startswith('lettersim.studies') for m in sys.modules))\n"
        "print(buf.getvalue())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    first, _, text = out.partition("\n")
    assert first == "0 False False"
    from lettersim.__main__ import COMMANDS

    assert len(COMMANDS) <= 10
    listed = [line.split()[0] for line in text.splitlines() if line.startswith("    ") and not line.startswith("     ")]
    assert listed == list(COMMANDS)


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("seeds", "train --seeds"),
        ("protocol", "evaluate --protocol"),
        ("claims", "study claims"),
        ("recipe-check", "study recipe"),
        ("sweep", "study sweep"),
    ],
)
def test_old_command_names_still_parse_and_say_what_replaces_them(old, new, tmp_path, capsys):
    # an unwritable --out stops every one of them before any work, so the alias is seen end to end
    (tmp_path / "f").write_text("")
    assert main([old, "--out", str(tmp_path / "f" / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"note: `{old}` is now `{new}`; the old name works for this release\n")
    assert "error: cannot write" in err


def test_unknown_command_is_one_line(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["frobnicate"])
    assert stop.value.code == 2
    assert "unknown command 'frobnicate'; choose from sysid, collect, train" in capsys.readouterr().err


def test_the_command_reference_is_made_from_the_parser_and_current():
    from lettersim.__main__ import build_parser
    from lettersim.cli.common import HELP
    from lettersim.cli.reference import cli_reference

    made = cli_reference(build_parser(), HELP)
    page = Path(__file__).resolve().parent.parent / "docs" / "cli.md"
    assert page.read_text() == made, "docs/cli.md is stale: run python tools/cli_reference.py"
    for name in ("## `study`", "### `study recipe`", "`--protocol`", "`--seeds`"):
        assert name in made


def test_the_readme_is_short_and_has_one_line_per_command():
    from lettersim.__main__ import COMMANDS

    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    assert len(text.split()) <= 1500
    table = text.split("## Commands")[1]
    rows = [line.split("`")[1] for line in table.splitlines() if line.startswith("| `")]
    assert rows == list(COMMANDS)
    for line in ("pip install -r requirements.txt", "python -m lettersim reproduce", "jupyter lab notebooks/"):
        assert line in text
    assert "```bash\npython -m pytest\n```" in text


def test_reproduce_refuses_a_bad_jobs_count_before_any_stage(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reproduce", "--fast", "--jobs", "0", "--out", str(out)]) == 2
    assert "jobs = 0" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())
