"""The first prediction of each exercise, recorded, so that re-running a check with a new answer
does not take it back.

A check that scores a prediction apart (``predicted_and_measured``) is wrapped by
``records("its prediction's argument")``. In the student's kernel (an IPython kernel), the first
time the check judges the prediction, the prediction's hash goes into ``RECORD_FILE`` in the
kernel's folder (beside the notebook), keyed by the check module and the exercise, and the check
cell shows it in an output whose metadata holds it (``{"lettersim": {"first_prediction":
{"exercise", "sha256"}}}``), which the saved notebook keeps. Every later run of the check (the
cell run again, the kernel restarted, the notebook reopened) finds the first hash there and shows
it again; a prediction that differs from it earns no points for the prediction, and the verdict
says so and nothing about what the check finds (``verdict.prediction_changed``). A check that
stops before judging the prediction (it is missing, not one of the choices, the measurement not
done yet) records nothing.

The grader reads the first hash from the submission's check cell (``first_prediction``) and
computes the verdict in its own process with it (``graded``): the prediction graded must hash to
it. A submission without a record (the check cell never ran, or its outputs were cleared) is
graded as it is, and its record says "no record". A student who deletes the record file or edits
the notebook's JSON can forge a first prediction; running the cell again with a new one cannot.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import sys
from pathlib import Path

from lettersim._io import atomic_write_text
from lettersim.course.answers import encode
from lettersim.course.verdict import prediction_changed

__all__ = [
    "FIRST",
    "CHANGED",
    "NO_RECORD",
    "RECORD_FILE",
    "first_prediction",
    "graded",
    "prediction_hash",
    "records",
]

RECORD_FILE = ".lettersim_predictions.json"  # in the kernel's folder: {"<module>/<exercise>": sha256}
FIRST, CHANGED, NO_RECORD = "first", "changed after its first check", "no record of its first check"
_SHOWN = "first prediction recorded: {short} (a changed prediction earns no points for it)"


def _canonical(data):
    """``encode``'s data with every dict's items in one order and whole numbers as floats (neither a
    dict's order nor 3 against 3.0 is the answer)."""
    if isinstance(data, dict) and data.get("t") == "dict":
        items = [[_canonical(k), _canonical(v)] for k, v in data["v"]]
        return {"t": "dict", "v": sorted(items, key=lambda kv: json.dumps(kv[0], sort_keys=True))}
    if isinstance(data, dict) and data.get("t") in ("list", "tuple"):
        return {"t": data["t"], "v": [_canonical(v) for v in data["v"]]}
    if isinstance(data, dict) and data.get("t") == "plain" and type(data["v"]) is int:  # 3 and 3.0: one number
        return {"t": "float", "v": repr(float(data["v"]))}
    return data


def prediction_hash(key: str, value) -> str:
    """The sha256 (hex) of exercise ``key``'s prediction ``value``, the same in the student's kernel
    and in the grader's process (it hashes ``answers.encode``'s data, which the grader decodes)."""
    text = json.dumps([key, _canonical(encode(value))], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _key(check) -> str:
    return f"{check.__module__.rpartition('.')[2]}/{check.__name__.removeprefix('check_')}"


def _in_kernel() -> bool:
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return getattr(shell, "kernel", None) is not None


def _read(path: Path) -> dict:
    try:
        records = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return records if isinstance(records, dict) else {}


def _show(exercise: str, first: str) -> None:
    from IPython.display import display

    data = {"text/plain": _SHOWN.format(short=first[:12])}
    display(data, raw=True, metadata={"lettersim": {"first_prediction": {"exercise": exercise, "sha256": first}}})


def _in_students_kernel(check, bound: dict, arg: str, args, kwargs):
    """The check as the student's kernel runs it: the first judged prediction recorded and shown."""
    key, exercise = _key(check), check.__name__.removeprefix("check_")
    path = Path.cwd() / RECORD_FILE
    first = _read(path).get(key)
    now = prediction_hash(key, bound.get(arg))
    with prediction_changed(first if first is not None and first != now else None):
        verdict = check(*args, **kwargs)
    if first is None and verdict.prediction_points > 0:
        try:
            atomic_write_text(path, json.dumps({**_read(path), key: now}, indent=1, sort_keys=True))
            first = now
        except OSError:  # a folder the kernel cannot write: the prediction goes unrecorded
            pass
    if first is not None:
        _show(exercise, first)
    return verdict


def records(arg: str):
    """Wrap a check whose argument ``arg`` is the student's prediction: in an IPython kernel the first
    prediction it judges is recorded (see the module); elsewhere (the grader, tests) it runs as it is."""

    def wrap(check):
        signature = inspect.signature(check)
        if arg not in signature.parameters:
            raise ValueError(f"{check.__name__} has no argument {arg!r}")

        @functools.wraps(check)
        def recorded(*args, **kwargs):
            if not _in_kernel():
                return check(*args, **kwargs)
            bound = signature.bind_partial(*args, **kwargs).arguments
            return _in_students_kernel(check, bound, arg, args, kwargs)

        recorded.prediction_arg = arg
        return recorded

    return wrap


def first_prediction(cell) -> tuple[str, str] | None:
    """(exercise, first hash) that a check cell's outputs show, or None."""
    for output in cell.get("outputs", []):
        meta = output.get("metadata", {}).get("lettersim", {}) if isinstance(output.get("metadata"), dict) else {}
        found = meta.get("first_prediction") if isinstance(meta, dict) else None
        if isinstance(found, dict) and isinstance(found.get("sha256"), str) and isinstance(found.get("exercise"), str):
            return found["exercise"], found["sha256"]
    return None


def graded(check, args: list, kwargs: dict, first: str | None):
    """(the verdict of ``check`` on the answers, what the record says: ``FIRST``, ``CHANGED``,
    ``NO_RECORD``, or None when the check judged no prediction), in the grader's process; ``first``:
    the hash the submission's check cell shows, or None."""
    arg = getattr(check, "prediction_arg", None)
    if arg is None:
        return check(*args, **kwargs), None
    key = _key(getattr(check, "__wrapped__", check))
    now = prediction_hash(key, inspect.signature(check).bind(*args, **kwargs).arguments.get(arg))
    with prediction_changed(first if first is not None and first != now else None):
        verdict = check(*args, **kwargs)
    if verdict.prediction_points <= 0:
        return verdict, None
    return verdict, FIRST if first == now else (NO_RECORD if first is None else CHANGED)
