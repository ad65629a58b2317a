"""Where the shipped data lives: ``data_dir()`` and ``data_path(*parts)``.

The data (demonstrations, checkpoints, identified parameters, the sweep) is not inside the
package: it is the repository's ``data/`` folder. It is found, in this order, at
``LETTERSIM_DATA`` if that is set, else at ``data/`` beside the package folder in a checkout
(running from the repository or after ``pip install -e .``). Nothing depends on the working
directory. This module imports nothing from lettersim, so every module may use it.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ENV_VAR", "MAKERS", "DataNotFound", "data_dir", "data_path"]

ENV_VAR = "LETTERSIM_DATA"
CHECKOUT_DATA = Path(__file__).resolve().parent.parent / "data"  # <repo>/data beside <repo>/lettersim

# The command that makes each shipped file or folder (the README's Data table), by first part.
MAKERS = {
    "identified_params.json": "python -m lettersim sysid --out data/identified_params.json",
    "demos": "python -m lettersim collect --out data/demos",
    "models": "python -m lettersim train --model {conv,md,plt} --data data/demos --out data/models/NAME.pt",
    "sweep": "python -m lettersim study sweep --out data/sweep  (the full command is in the README's Data table)",
}
_PLAIN = "python -m lettersim train --model NAME --data data/demos --out data/models/plain/NAME.pt --input-noise 0"


class DataNotFound(FileNotFoundError):
    """The data folder, or a file in it, is not where lettersim looked."""


def data_dir() -> Path:
    """The folder holding the shipped data: ``$LETTERSIM_DATA``, else the checkout's ``data/``.

    Raises ``DataNotFound`` naming where it looked when neither exists.
    """
    env = os.environ.get(ENV_VAR)
    if env:
        path = Path(env).expanduser()
        if path.is_dir():
            return path.resolve()
        raise DataNotFound(
            f"{ENV_VAR}={env} is not a folder: point {ENV_VAR} at a copy of the lettersim repository's data/ folder"
        )
    if CHECKOUT_DATA.is_dir():
        return CHECKOUT_DATA
    raise DataNotFound(
        f"lettersim's data folder was not found: {ENV_VAR} is not set and there is no {CHECKOUT_DATA} "
        f"(this lettersim is installed outside a checkout). Set {ENV_VAR} to a copy of the repository's "
        "data/ folder, e.g. export LETTERSIM_DATA=/path/to/lettersim/data"
    )


def _maker(parts: tuple[str, ...]) -> str:
    if parts[:2] == ("models", "plain"):
        return _PLAIN
    if parts[:2] == ("models", "seeds"):
        return (
            "python -m lettersim train --seeds 0 1 2 3 4 --out data/models/seeds  "
            "(every model x training seeds 0-4, resumable)"
        )
    return MAKERS.get(parts[0], "see the Data table in the README") if parts else "see the README"


def data_path(*parts: str) -> Path:
    """A shipped file or folder by name, e.g. ``data_path("demos", "demos_20ms.npz")``.

    A stem whose files carry suffixes (``data_path("demos", "demos_20ms")`` for the ``.npz`` and
    its ``.json`` sidecar, as ``Dataset.load`` takes it) counts as present when one of them is.
    Raises ``DataNotFound`` naming the path looked at and the command that makes it.
    """
    path = data_dir().joinpath(*parts)
    if not path.exists() and not any(path.parent.glob(f"{path.name}.*")):
        raise DataNotFound(f"{path} does not exist; make it with `{_maker(parts)}`")
    return path
