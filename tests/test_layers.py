"""The package's layers: no module imports from a layer above its own, nothing lazily imports sysid.

Imports of lettersim modules sit at the top of each module; only the figures and the renderer
(optional matplotlib and OpenGL) may be imported inside a function.

Data flows one way (DESIGN.md, "Data flows one way"): the true parameters and the checkers feed
the simulation; the controllers run on it; identification and the operator drive the pair; the
demonstrations they log become datasets; models learn from those; autonomy runs a model on the
slave and the metrics score what it wrote; the experiments, the sweep and the reproduction
drive all of that; figures and panels show it; the command line calls it. A module may import
its own layer and the layers below, never one above. The identified parameters reach the
layers above sysid through ``lettersim.identified`` (layer 0), never through ``lettersim.sysid``.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "lettersim"

# lowest first; a module's layer is that of its longest matching prefix
LAYERS = [
    # 0: configuration, checkers, files and names that everything may use
    ("lettersim._version", "lettersim._io", "lettersim._gl", "lettersim.paths", "lettersim.checks"),
    ("lettersim.params", "lettersim.identified"),
    ("lettersim.sim",),  # MJCF world: master, slave, paper
    ("lettersim.control",),  # filters, DOB, RFOB, the bilateral law
    ("lettersim.sysid",),  # excitation and identification of the arms
    ("lettersim.data", "lettersim.spectrum"),  # Demo, Dataset, resampling, band split, windows
    ("lettersim.operator",),  # the hand that writes through the master; logs Demos
    ("lettersim.models",),  # CONV / MD / PLT, training, checkpoints
    ("lettersim.metrics", "lettersim.autonomy"),  # a policy on the slave; what it wrote, scored
    # drivers: collect demonstrations, run experiments and sweeps, reproduce the paper
    (
        "lettersim.collect",
        "lettersim.experiments",
        "lettersim.sweep",
        "lettersim.reproduce",
        "lettersim.results",
        "lettersim.bench",
        "lettersim.course",  # the notebooks' exercises, graded
        "lettersim.protocol",  # training seeds x evaluation seeds (Science)
        "lettersim.claims",  # the paper's claims measured under that protocol
        "lettersim.benchmark",  # all five models under that protocol (Successors)
        "lettersim.recipe_check",  # a shorter training recipe under that protocol (Science §5)
        "lettersim.conditions",  # the protocol per device x operator x input noise (Science §4)
        "lettersim.extrapolation",  # how far each height lies from the trained poses (Science §4's goal)
    ),
    # figures, images, videos, panels
    ("lettersim.plotting", "lettersim.render", "lettersim.animation", "lettersim.widgets"),
    ("lettersim.__main__", "lettersim"),  # the command line and the package's re-exports
]

# Results may offer a ``.plot()`` or an image that imports the figures or the renderer lazily
# (matplotlib and an OpenGL context are optional).
LAZY_FROM_ANY_LAYER = ("lettersim.plotting", "lettersim.render")
# Old import paths kept for notebooks: they re-export a module that moved up.
COMPAT_ALIASES = {"lettersim.data.collect": "lettersim.collect"}


def layer_of(module: str) -> int:
    best, layer = -1, None
    for i, names in enumerate(LAYERS):
        for name in names:
            # the package's own name stands for its __init__ only: a new module must be placed in a layer
            inside = module.startswith(name + ".") and name != "lettersim"
            if (module == name or inside) and len(name) > best:
                best, layer = len(name), i
    if layer is None:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS")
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
            found.append(f"{where}: {me} (layer {mine}) imports {target} (layer {theirs}), a higher layer")
        in_sysid = me == "lettersim.sysid" or me.startswith("lettersim.sysid.")
        if not at_top and not in_sysid and (target == "lettersim.sysid" or target.startswith("lettersim.sysid.")):
            found.append(f"{where}: {me} imports {target} inside a function; pass identified parameters in")
        elif not at_top and target not in LAZY_FROM_ANY_LAYER:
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
    assert any("imports lettersim.models (layer 7), a higher layer" in f for f in found), found
    assert any("imports lettersim.sysid inside a function" in f for f in found), found
    assert not violations(PACKAGE / "control" / "bilateral.py")
