"""The package's layers, read from docs/design.md: no module imports from a layer above its own.

Imports of lettersim modules sit at the top of each module; only the figures and the renderer
(optional matplotlib and OpenGL) may be imported inside a function, and the command line imports
each command's module inside the command (a fast ``--help``). The identified parameters reach the
layers above sysid through ``lettersim.identified``, never lazily through ``lettersim.sysid``.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "lettersim"
DESIGN = ROOT / "docs" / "design.md"


def read_layers(text: str) -> list[tuple[str, tuple[str, ...]]]:
    """(layer name, module prefixes) per row of the table between the layer markers, lowest first."""
    block = text.split("<!-- layers")[1].split("<!-- /layers -->")[0]
    rows = [line for line in block.splitlines() if line.startswith("| ") and not line.startswith("| layer ")]
    out = []
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        out.append((cells[0], tuple(re.findall(r"`([\w.]+)`", cells[1]))))
    return out


LAYERS = read_layers(DESIGN.read_text())
# Results may offer a ``.plot()`` or an image that imports the figures or the renderer lazily
# (matplotlib and an OpenGL context are optional).
LAZY_FROM_ANY_LAYER = ("lettersim.plotting", "lettersim.render")
LAZY_IMPORTERS = ("lettersim.__main__",)  # the CLI imports a command's module when it runs it
# Old import paths kept for notebooks: they re-export a module that moved up.
COMPAT_ALIASES = {"lettersim.data.collect": "lettersim.collect"}


def layer_of(module: str) -> int:
    best, layer = -1, None
    for i, (_, names) in enumerate(LAYERS):
        for name in names:
            # the package's own name stands for its __init__ only: a new module must be placed in a layer
            inside = module.startswith(name + ".") and name != "lettersim"
            if (module == name or inside) and len(name) > best:
                best, layer = len(name), i
    if layer is None:
        raise AssertionError(f"{module} is in no layer: add it to the table in docs/design.md")
    return layer


def module_name(path: Path, package: Path = PACKAGE) -> str:
    parts = path.relative_to(package.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, package: Path = PACKAGE):
    """(imported module, line, at module level?) for every lettersim import in a file."""
    tree = ast.parse(path.read_text(), str(path))
    top = {id(node) for node in tree.body}
    for node in tree.body:  # imports under a module-level `if` / `try` count as module-level
        if isinstance(node, (ast.If, ast.Try)):
            top |= {id(n) for n in ast.walk(node)}
    me = module_name(path, package)
    here = me if path.name == "__init__.py" else me.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = here.split(".")[: len(here.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # `from lettersim import plotting` imports the submodule lettersim.plotting
            names = [f"{base}.{a.name}" for a in node.names] if base == "lettersim" else [base]
        else:
            continue
        for name in names:
            if name == "lettersim" or name.startswith("lettersim."):
                yield name, node.lineno, id(node) in top


def violations(path: Path, package: Path = PACKAGE) -> list[str]:
    me = module_name(path, package)
    mine = layer_of(me)
    found = []
    for target, line, at_top in imports(path, package):
        if target == "lettersim":  # the package itself: always imported first, re-exports only
            continue
        try:
            theirs = layer_of(target)
        except AssertionError:  # `from lettersim import name`: name may be an attribute
            theirs = layer_of(target.rpartition(".")[0])
        where = f"{path.relative_to(package.parent)}:{line}"
        allowed = (not at_top and target in LAZY_FROM_ANY_LAYER) or COMPAT_ALIASES.get(me) == target
        if theirs > mine and not allowed:
            found.append(
                f"{where}: {me} (layer {LAYERS[mine][0]}) imports {target} (layer {LAYERS[theirs][0]}), a higher layer"
            )
        in_sysid = me == "lettersim.sysid" or me.startswith("lettersim.sysid.")
        if not at_top and not in_sysid and (target == "lettersim.sysid" or target.startswith("lettersim.sysid.")):
            found.append(f"{where}: {me} imports {target} inside a function; pass identified parameters in")
        elif not at_top and target not in LAZY_FROM_ANY_LAYER and me not in LAZY_IMPORTERS:
            found.append(f"{where}: {me} imports {target} inside a function; import it at the top of the module")
    return found


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_import_reaches_a_higher_layer(path):
    found = violations(path)
    assert not found, "\n".join(found)


def test_the_checker_sees_a_bad_import(tmp_path):
    """The break-once check: a control module that imported the models, or lazily sysid, is reported."""
    text = (PACKAGE / "control" / "bilateral.py").read_text()
    text += "\n\ndef _bad():\n    from lettersim.sysid import load_identified\n"
    text += "\n\nfrom lettersim.models import MODELS\n"
    copy = tmp_path / "lettersim" / "control" / "bilateral.py"
    copy.parent.mkdir(parents=True)
    copy.write_text(text)
    found = violations(copy, tmp_path / "lettersim")
    assert any("(layer control) imports lettersim.models (layer models), a higher layer" in f for f in found), found
    assert any("imports lettersim.sysid inside a function" in f for f in found), found
    assert not violations(PACKAGE / "control" / "bilateral.py")


def test_the_design_page_names_every_layer_once():
    names = [name for name, _ in LAYERS]
    prefixes = [p for _, ps in LAYERS for p in ps]
    assert len(names) == len(set(names)) and len(prefixes) == len(set(prefixes))
    assert names[0] == "base" and names[-1] == "command line"
    # the library sits below the studies, the studies below the course
    assert layer_of("lettersim.models") < layer_of("lettersim.studies.protocol") < layer_of("lettersim.course")


def test_a_study_imported_by_the_library_is_reported(tmp_path):
    text = (PACKAGE / "experiments.py").read_text() + "\n\nfrom lettersim.studies.protocol import Protocol\n"
    copy = tmp_path / "lettersim" / "experiments.py"
    copy.parent.mkdir(parents=True)
    copy.write_text(text)
    found = violations(copy, tmp_path / "lettersim")
    assert any("(layer drivers) imports lettersim.studies.protocol (layer protocol)" in f for f in found), found
