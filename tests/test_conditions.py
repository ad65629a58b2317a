"""The conditions: demonstrations per device and operator, seeds per input noise, Q1-Q4 by fixed rules."""

import json

import pytest

from lettersim.__main__ import main
from lettersim.data import Dataset
from lettersim.paths import data_path
from lettersim.studies.conditions import (
    CONDITIONS,
    Q3_HEIGHTS_MM,
    answer,
    answers_markdown,
    condition_demos,
    run_conditions,
)
from lettersim.studies.protocol import Protocol, ProtocolResult

HEIGHTS = (10.0, 25.0, 40.0, 55.0, 70.0, *Q3_HEIGHTS_MM[1:])


def _result(ok: dict) -> ProtocolResult:
    """Two training seeds x one evaluation seed of 10 letters; ``ok[model](height)`` letters succeed."""
    letters = {m: {h: [[[f(h), 10, 0.9]] for _ in range(2)] for h in HEIGHTS} for m, f in ok.items()}
    return ProtocolResult(Protocol(HEIGHTS, 1, 15.0), {m: ["a.pt", "b.pt"] for m in ok}, letters)


def _summary(model: str, ratio: float) -> dict:
    groups = ("theta", "dtheta", "tau")
    return {
        "model": model,
        "one_step_rmse_val": dict.fromkeys(groups, ratio),
        "copy_slave_rmse_val": dict.fromkeys(groups, 1.0),
    }


def test_the_answers_follow_the_claims_rules():
    """PLT writes up to 80 mm (10 of 10), CONV writes nothing; without noise neither writes."""
    noisy = _result({"conv": lambda h: 0, "plt": lambda h: 10 if h <= 80 else 3})
    plain = _result({"conv": lambda h: 0, "plt": lambda h: 0})
    summaries = {"touch-today": {n: [_summary("CONV", 1.2)] * 2 + [_summary("PLT", 0.9)] * 2 for n in (0.0, 0.3)}}
    a = answer({"touch-today": {0.0: plain, 0.3: noisy}}, summaries, {"touch-today": [0.004, 0.006]}, ("conv", "plt"))
    t = a["touch-today"]
    assert t["Q1"] == {"conv": {"10": False, "40": False, "70": False}, "plt": {"10": False, "40": False, "70": False}}
    q2 = t["noise 0.3"]["Q2"]
    assert q2["25"]["conv_fails"] and q2["25"]["plt_writes"] and q2["55"]["plt_writes"] and not q2["85"]["plt_writes"]
    assert q2["25"]["p"] == pytest.approx(1 / 3, abs=1e-4)  # two seeds against two: 2 of 6 relabelings
    assert t["noise 0.3"]["Q3"] == {"conv": None, "plt": 80.0} and t["noise 0"]["Q3"] == {"conv": None, "plt": None}
    q4 = t["Q4"]["plt"]
    assert q4["noise 0.3"] == pytest.approx(53 / 60, abs=1e-4) and q4["noise 0"] == 0.0  # 10-70 mm 10 of 10; 85 mm 3
    assert t["noise 0.3"]["one_step_vs_copy"]["plt"] == [{"theta": 0.9, "dtheta": 0.9, "tau": 0.9}] * 2
    assert t["lead_sync_free_max_mrad"] == 5.0
    table = {
        "noises": [0.0, 0.3],
        "answers": a,
        "success": {"touch-today": {"0": plain.to_dict()["models"], "0.3": noisy.to_dict()["models"]}},
    }
    head, rule, zero, noisy_row = answers_markdown(table).splitlines()
    assert head.startswith("| condition | noise |") and rule == "|" + "---|" * 10
    cells = [c.strip() for c in noisy_row.strip("|").split("|")]
    assert cells[:4] == ["touch-today", "0.3", "5", ""]  # Q1 on the plain row only
    assert cells[4] == "25: ✓✓ (0.33); 55: ✓✓ (0.33); 85: ✓✗ (0.33)" and cells[5] == "CONV -; PLT 80"
    assert cells[6] == "30% [15%, 52%] ✗"  # the goal: 85 mm, 3 of 10 per seed (Wilson of 6/20: 14.5-51.9 %)
    assert cells[7] == "CONV 0% [0%, 4%] p 1.00; PLT 100% [96%, 100%] p 0.33"  # 100 letters: Wilson 96.3 %
    assert cells[8] == "CONV 0.90; PLT 0.90" and cells[9] == "CONV 1.20; PLT 0.90"  # the fake letters' F1 0.9
    assert "CONV ✗✗✗; PLT ✗✗✗" in zero and "PLT 0% [0%, 4%] |" in zero
    with pytest.raises(ValueError, match="no answers"):
        answers_markdown({})


def test_a_condition_runs_through_and_resumes(tmp_path, capsys):
    """touch with today's operator watching the ink, one PLT seed per noise, tiny sizes (2 s of writing)."""
    kw = dict(
        names=("touch-today",),
        noises=(0.0, 0.3),
        root=tmp_path,
        models=("plt",),
        seeds=(0,),
        epochs=2,
        eval_seeds=1,
        trials=2,
        eval_duration_s=2.0,
        progress=False,
    )
    table = run_conditions(**kw)
    assert json.loads((tmp_path / "conditions.json").read_text()) == json.loads(json.dumps(table))
    demos = tmp_path / "touch-today" / "demos"
    spec = json.loads((demos / "condition.json").read_text())
    assert spec["device"] == "touch" and spec["operator"]["contact_by"] == "sight" and spec["trials"] == 2
    assert (
        len(Dataset.load(demos / "demos_20ms")) == 6
        and len(json.loads((demos / "lead.json").read_text())["sync_free_max_rad"]) == 6
    )
    t = table["answers"]["touch-today"]
    assert (
        set(t) == {"Q1", "noise 0", "noise 0.3", "Q4", "lead_sync_free_max_mrad"} and t["lead_sync_free_max_mrad"] > 0
    )
    assert set(t["Q4"]) == {"plt"} and len(t["noise 0"]["one_step_vs_copy"]["plt"]) == 1
    assert "Q2" not in t["noise 0.3"] and set(t["noise 0.3"]["Q3"]) == {"plt"}  # Q2 needs CONV beside PLT
    assert set(table["success"]["touch-today"]["0.3"]["plt"]) == {f"{h:g}" for h in HEIGHTS}
    stamp = (demos / "condition.json").stat().st_mtime_ns
    again = run_conditions(**kw)  # nothing collected, trained or evaluated again
    assert (demos / "condition.json").stat().st_mtime_ns == stamp and again["answers"] == table["answers"]
    # Another machine: only the shipped records are there; the table is made from them alone.
    records = sorted(tmp_path.glob("touch-today/noise*/records/*.json"))
    assert [str(p.relative_to(tmp_path)) for p in records] == [
        "touch-today/noise0/records/plt_seed0.json",
        "touch-today/noise0.3/records/plt_seed0.json",
    ]
    other = tmp_path / "other"
    for p in records:
        (other / p.parent.relative_to(tmp_path)).mkdir(parents=True)
        (other / p.relative_to(tmp_path)).write_bytes(p.read_bytes())
    flags = "--models plt --seeds 0 --epochs 2 --eval-seeds 1 --trials 2 --duration-s 2 --json"
    status = ["study", "conditions", "--conditions", "touch-today", "--out", str(other), "--status", *flags.split()]
    assert main(status) == 0  # which seeds have a record: read only, nothing run or written
    assert json.loads(capsys.readouterr().out) == {"touch-today": {"0": {"plt": [0]}, "0.3": {"plt": [0]}}}
    assert main([*status[:-1], "--eval-seeds", "2"]) == 0  # another protocol's records are not this one's
    printed = capsys.readouterr().out
    assert "touch-today   noise 0.3  PLT 0/1" in printed and "2 training seeds to go" in printed
    assert len(list(other.rglob("*.json"))) == len(records)
    run_other = ["study", "conditions", "--conditions", "touch-today", "--noises", "0", "0.3", "--out", str(other)]
    assert main([*run_other, *flags.split(), "--no-table"]) == 0  # a queue's job: records, no table
    assert json.loads(capsys.readouterr().out) == {"records": 2} and not list(other.glob("conditions.*"))
    assert (
        main(
            [
                "study",
                "conditions",
                "--conditions",
                "touch-today",
                "--noises",
                "0",
                "0.3",
                "--out",
                str(other),
                *flags.split(),
            ]
        )
        == 0
    )
    shipped = json.loads(capsys.readouterr().out)
    assert shipped["answers"] == table["answers"] and shipped["success"] == table["success"]
    files = sorted(str(q.relative_to(other)) for q in other.rglob("*") if q.is_file())
    assert files == sorted(
        ["conditions.json", "conditions.md", "conditions.png", *(str(p.relative_to(tmp_path)) for p in records)]
    )
    assert (other / "conditions.md").read_text() == answers_markdown(table)
    assert len(table["demonstration_sets"]["touch-today"]) == 1 and "more than one" not in answers_markdown(table)
    # A seed trained on demonstrations re-collected on another CPU (other floats): the table says so.
    moved = other / "touch-today" / "noise0" / "records" / "plt_seed0.json"
    moved.write_text(json.dumps(json.loads(moved.read_text()) | {"dataset_npz_sha256": "0" * 64}))
    mixed = run_conditions(**(kw | {"root": other}))
    assert mixed["answers"] == table["answers"] and len(mixed["demonstration_sets"]["touch-today"]) == 2
    assert "demonstrations (re-collected on another machine, whose floats differ): touch-today 2." in (
        answers_markdown(mixed)
    )
    # A record made under another protocol is not this run's: that seed is done again.
    more = run_conditions(**(kw | {"root": other, "noises": (0.3,), "eval_seeds": 2}))
    assert more["success"]["touch-today"]["0.3"]["plt"]["10"] != table["success"]["touch-today"]["0.3"]["plt"]["10"]
    assert (other / "touch-today" / "noise0.3" / "plt_seed0.pt").exists()
    assert more["demonstration_sets"] == table["demonstration_sets"]  # collected again here: the same floats
    redone = json.loads((other / "touch-today" / "noise0.3" / "records" / "plt_seed0.json").read_text())
    assert redone["spec"]["protocol"]["eval_seeds"] == 2 and len(redone["letters"]["10"]) == 2
    with pytest.raises(ValueError, match="condition = 'moon' is not known; allowed: " + ", ".join(CONDITIONS)):
        condition_demos("moon", tmp_path)
    with pytest.raises(ValueError, match=r"trials = 0 is out of range; allowed: whole numbers in \[1, 1000\]"):
        run_conditions(root=tmp_path / "none", trials=0, status=True)  # --status says so too, not "120 to go"
    with pytest.raises(ValueError, match="trials = 0 is out of range"):
        run_conditions(("ideal-today",), root=tmp_path / "none", trials=0, progress=False)
    assert not (tmp_path / "none" / "ideal-today").exists()  # refused before any folder is made


def test_the_shipped_table_is_made_from_the_shipped_records(tmp_path):
    """data/results/conditions: conditions.json, .md again from its records alone (nothing trained or evaluated)."""
    shipped = data_path("results") / "conditions"
    table = json.loads((shipped / "conditions.json").read_text())
    for p in shipped.glob("*/noise*/records/*.json"):
        (tmp_path / p.parent.relative_to(shipped)).mkdir(parents=True, exist_ok=True)
        (tmp_path / p.relative_to(shipped)).write_bytes(p.read_bytes())
    n = len(list(tmp_path.rglob("*.json")))
    again = run_conditions(
        table["conditions"],
        table["noises"],
        tmp_path,
        table["models"],
        range(table["n_training_seeds"]),
        progress=False,
    )
    assert again == table and (shipped / "conditions.md").read_text() == answers_markdown(table)
    assert len(list(tmp_path.rglob("*.json"))) == n + 1 and not list(tmp_path.rglob("*.pt"))  # + conditions.json
    assert table["n_training_seeds"] == 5 and table["n_eval_seeds"] == 5  # the protocol: 5 x 5 seeds
    # One seed of one model asked for: its record is there, and the table is still every record's
    one = run_conditions(("touch-today",), (0.3,), tmp_path, ("plt",), (2,), progress=False)
    assert one == table and json.loads((tmp_path / "conditions.json").read_text()) == table


def test_a_table_of_records_that_miss_a_model_somewhere_is_refused(tmp_path):
    """PLT's records under two conditions, CONV's under one: no table compares them, and it says so."""
    shipped = data_path("results") / "conditions"
    for cond, model in (("ideal-today", "plt"), ("ideal-today", "conv"), ("touch-today", "plt")):
        p = shipped / cond / "noise0.3" / "records" / f"{model}_seed0.json"
        (tmp_path / p.parent.relative_to(shipped)).mkdir(parents=True, exist_ok=True)
        (tmp_path / p.relative_to(shipped)).write_bytes(p.read_bytes())
    with pytest.raises(ValueError, match=f"no table: {tmp_path} holds records of 3 training seeds but none of conv "):
        run_conditions(("touch-today",), (0.3,), tmp_path, ("plt",), (0,), progress=False)
    assert not (tmp_path / "conditions.json").exists()
    assert run_conditions(("touch-today",), (0.3,), tmp_path, ("plt",), (0,), progress=False, write_table=False) is None
