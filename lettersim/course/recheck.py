"""The verdicts of a graded notebook, computed in a fresh process that the student's code never ran in.

The grader executes the submission with each check cell replaced by one that writes the check's
arguments as data (``lettersim.course.answers``); then ``python -I -m lettersim.course.recheck
REQUEST.json`` imports the checks afresh and calls each with those arguments. A build-it-yourself
function is rebuilt here from the submission's source, not taken from the kernel: the top-level
imports of numpy, torch, lettersim and the standard library's maths modules, the literal
constants and the ``def``s of the cells above the check. A ``def`` that could reach past its
inputs (``exec``, ``getattr``, a dunder attribute, an assignment into a module, ``global``, an
import of ``sys``) is refused with a message, and its check gives no points.
"""

from __future__ import annotations

import ast
import builtins
import importlib
import json
import sys
from pathlib import Path

from lettersim.course.answers import read_answers
from lettersim.course.predictions import graded
from lettersim.course.verdict import Verdict

__all__ = ["check_call", "recheck", "student_functions", "vet"]

ALLOWED_ROOTS = frozenset(
    {"numpy", "torch", "scipy", "lettersim", "math", "cmath", "functools", "itertools", "collections", "typing"}
)
DENIED_NAMES = frozenset(
    {"exec", "eval", "compile", "__import__", "globals", "locals", "vars", "getattr", "setattr", "delattr", "open"}
    | {"breakpoint", "input", "object", "type", "memoryview", "__builtins__", "help"}
)
FRAME_ATTRS = frozenset({"f_back", "f_globals", "f_locals", "f_builtins", "gi_frame", "cr_frame", "tb_frame"})


def check_call(source: str) -> tuple[str, list[str], dict[str, str]] | None:
    """(check name, each positional argument's source, {keyword: its source}) of a check cell's
    ``v = checks.check_NAME(...)``, or None when the cell is not of that form."""
    try:
        first = ast.parse(source).body[0]
    except (SyntaxError, IndexError):
        return None
    call = first.value if isinstance(first, ast.Assign) else None
    if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Attribute)):
        return None
    if not (isinstance(call.func.value, ast.Name) and call.func.value.id == "checks"):
        return None
    args = [ast.unparse(a) for a in call.args]
    return call.func.attr, args, {k.arg: ast.unparse(k.value) for k in call.keywords if k.arg}


def _parse(source: str) -> ast.Module | None:
    lines = [ln for ln in source.splitlines() if not ln.lstrip().startswith(("%", "!"))]
    try:
        return ast.parse("\n".join(lines))
    except SyntaxError:
        return None


def _allowed_import(node: ast.Import | ast.ImportFrom) -> bool:
    roots = [a.name.split(".")[0] for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
    return not getattr(node, "level", 0) and all(r.split(".")[0] in ALLOWED_ROOTS for r in roots)


def _literal(node: ast.Assign) -> bool:
    if not all(isinstance(t, ast.Name) for t in node.targets):
        return False
    try:
        ast.literal_eval(node.value)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return False
    return True


def vet(fn: ast.FunctionDef) -> str | None:
    """Why the student's ``def`` may not run where verdicts are computed, or None when it may."""
    if fn.decorator_list:
        return "it has a decorator"
    params = {a.arg for a in ast.walk(fn.args) if isinstance(a, ast.arg)}
    local = params | {n.id for n in ast.walk(fn) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
    for node in ast.walk(fn):
        if isinstance(node, ast.Name) and node.id in DENIED_NAMES:
            return f"it uses {node.id}"
        if isinstance(node, ast.Attribute) and (node.attr.startswith("__") or node.attr in FRAME_ATTRS):
            return f"it reads .{node.attr}"
        if isinstance(node, ast.Global):
            return "it declares a global"
        if isinstance(node, ast.Import | ast.ImportFrom) and not _allowed_import(node):
            return "it imports a module other than numpy, torch, scipy, lettersim or maths"
        if isinstance(node, ast.Attribute | ast.Subscript) and isinstance(node.ctx, ast.Store | ast.Del):
            root = node
            while isinstance(root, ast.Attribute | ast.Subscript):
                root = root.value
            own = params if isinstance(node, ast.Attribute) else local  # x.attr = ...: x an argument
            if not (isinstance(root, ast.Name) and root.id in own):
                return f"it assigns into {ast.unparse(node)}, which is not its own"
    return None


def student_functions(cell_sources: list[str]) -> tuple[str, dict[str, str]]:
    """The submission's source a build-it-yourself check may run, from ``cell_sources`` (the code
    cells above the check, in order): (the module's source, {def name: why it is refused})."""
    kept: dict[str, ast.stmt] = {}
    imports: list[ast.stmt] = []
    refused: dict[str, str] = {}
    for source in cell_sources:
        tree = _parse(source)
        for node in tree.body if tree is not None else []:
            if isinstance(node, ast.Import | ast.ImportFrom) and _allowed_import(node):
                imports.append(node)
            elif isinstance(node, ast.FunctionDef):
                why = vet(node)
                kept.pop(node.name, None)
                refused.pop(node.name, None)
                if why is None:
                    kept[node.name] = node
                else:
                    refused[node.name] = why
            elif isinstance(node, ast.Assign) and _literal(node):
                for t in node.targets:
                    kept.pop(t.id, None)
                kept[f"{ast.unparse(node)}#"] = node
    module = ast.Module(body=[*imports, *kept.values()], type_ignores=[])
    return ast.unparse(module), refused


def _namespace(source: str) -> dict:
    ns: dict = {"__name__": "__student__", "__builtins__": builtins}
    tree = ast.parse(source)
    for node in tree.body:  # an import that fails (a missing package) leaves its names undefined
        try:
            exec(compile(ast.Module(body=[node], type_ignores=[]), "<submission>", "exec"), ns)
        except Exception:  # noqa: S112  (the check then reports the missing name)
            continue
    return ns


def _refused_verdict(refused: dict[str, str], names: list[str], max_points: float):
    bad = [(n, refused[n]) for n in names if n in refused]
    if not bad:
        return None
    name, why = bad[0]
    return Verdict(
        False,
        f"not quite: the grader does not run {name}: {why}. A build-it-yourself function computes from its "
        "inputs with numpy (or torch) alone",
        max_points,
    )


def recheck(request: dict) -> list[dict]:
    """The verdict of each check in ``request`` ({"module", "checks": [{"grade_id", "check",
    "answers" (a file ``write_answers`` wrote), "names", "source", "refused"}]}): [{"grade_id",
    "message", "points", "max_points", "passed"}]; a check that cannot run is a verdict too."""
    module = importlib.import_module(request["module"])
    if not request["module"].startswith("lettersim.course."):
        raise ValueError(f"{request['module']!r} is not a course module")
    out = []
    for item in request["checks"]:
        check = getattr(module, item["check"], None)
        max_points = float(item["max_points"])
        try:
            if not callable(check) or not item["check"].startswith("check_"):
                raise ValueError(f"no check {item['check']!r} in {request['module']}")
            ns = _namespace(item["source"])
            functions = {n: ns[n] for n in item["names"] if callable(ns.get(n)) and n not in item["refused"]}
            args, kwargs = read_answers(item["answers"], item["names"], functions)
            verdict, prediction = _refused_verdict(item["refused"], item["names"], max_points), None
            if verdict is None:
                verdict, prediction = graded(check, args, kwargs, item.get("first_prediction"))
            message, points, passed = str(verdict), float(verdict.points), bool(verdict.passed)
        except Exception as err:  # the check could not read the student's answers: a verdict, 0 points
            message, points, passed = f"not quite: the check could not run on your answers: {err}", 0.0, False
            prediction = None
        points = min(max(points, 0.0), max_points)
        out.append(
            {"grade_id": item["grade_id"], "message": message, "points": points, "max_points": max_points,
             "passed": passed and points == max_points, "prediction": prediction}
        )  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -I -m lettersim.course.recheck REQUEST.json``: the verdicts as one JSON line."""
    argv = sys.argv[1:] if argv is None else argv
    request = json.loads(Path(argv[0]).read_text())
    print(json.dumps(recheck(request)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
