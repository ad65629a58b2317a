"""No module reaches into another module's private names: ``obj._name`` only where this file defines ``_name``.

Reaches into other packages' private names that have no public path are listed with the reason;
tests/test_world.py checks that MuJoCo's still exist.
"""

import ast
from pathlib import Path

import lettersim

PACKAGE = Path(lettersim.__file__).parent
# (file, private name): why there is no public path
THIRD_PARTY = {
    ("sim/world.py", "_b"): "mujoco.batch.Batch's C object: its step without the per-call argument checks",
    ("sim/world.py", "_check"): "mujoco.batch.Batch's error report naming the worlds that failed a step",
    ("cli/reference.py", "_actions"): "argparse lists a parser's arguments nowhere else",
    ("cli/reference.py", "_HelpAction"): "argparse's class of -h, to leave it out of the reference",
    ("cli/reference.py", "_SubParsersAction"): "argparse's class of a subcommand list",
}


def _defined_here(tree: ast.AST) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
    return names


def private_reaches(package: Path) -> list[str]:
    found = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).as_posix()
        tree = ast.parse(path.read_text())
        mine = _defined_here(tree)
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")):
                continue
            if node.attr in mine or (rel, node.attr) in THIRD_PARTY:
                continue
            found.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_module_reaches_another_module_s_private_names():
    found = private_reaches(PACKAGE)
    assert not found, "use or add a public name:\n" + "\n".join(found)


def test_the_check_sees_a_reach(tmp_path):
    (tmp_path / "a.py").write_text("class A:\n    def __init__(self):\n        self._x = 1\n")
    (tmp_path / "b.py").write_text("def f(a):\n    return a._x, a.y\n")
    assert private_reaches(tmp_path) == ["b.py:2: a._x"]
