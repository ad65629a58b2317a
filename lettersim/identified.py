"""The identified-parameters file: write it where told, read the shipped ``data/identified_params.json``.

The controllers' DOB and RFOB use the *identified* arm parameters, as on the real device.
``lettersim.sysid`` produces them; every other layer reads them through this module, so
nothing below the experiments reaches into the identification code.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import fields
from pathlib import Path

import numpy as np

from lettersim._io import atomic_write_text
from lettersim.params import TRUE_MASTER, TRUE_SLAVE, ArmParams
from lettersim.paths import data_dir

__all__ = [
    "DATASHEET_FIELDS",
    "FORMAT",
    "VERSION",
    "default_path",
    "identified_or_nominal",
    "load_identified",
    "save_identified",
]

FORMAT = "lettersim.identified_params"
VERSION = 1
# what identification does not touch: kinematics, ranges and motor limits (data sheet)
DATASHEET_FIELDS = ("upper_arm_m", "forearm_m", "stylus_m", "theta_min_rad", "theta_max_rad", "tau_max_nm")


def default_path() -> Path:
    """``identified_params.json`` in the data folder (``lettersim.data_dir()``)."""
    return data_dir() / "identified_params.json"


def save_identified(master: ArmParams, slave: ArmParams, path: Path | str, **provenance) -> Path:
    """Write the identified parameters as JSON to ``path`` (temp file + rename: never half-written).

    There is no default: the shipped file (``default_path()``) is replaced only when named.
    """
    path = Path(path)
    doc = {"format": FORMAT, "version": VERSION, "master": master.as_dict(), "slave": slave.as_dict()}
    doc["provenance"] = provenance
    atomic_write_text(path, json.dumps(doc, indent=1, sort_keys=False) + "\n")
    return path


def load_identified(path: Path | str | None = None) -> tuple[ArmParams, ArmParams]:
    """(master, slave) from ``data/identified_params.json`` (or ``path``).

    Raises ``FileNotFoundError`` if it is missing and ``ValueError`` naming the problem if it
    is corrupted or was written for other arms (kinematics, ranges or motor limits differ).
    """
    path = Path(path) if path is not None else default_path()
    regen = f"regenerate it with: python -m lettersim sysid --out {path} --overwrite"
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not a readable JSON file ({err}); {regen}") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{path}: 'format' is not {FORMAT!r}: this is not an identified-parameters file; {regen}")
    if doc.get("version") != VERSION:
        raise ValueError(f"{path}: version {doc.get('version')!r}, this lettersim reads version {VERSION}; {regen}")
    names = {f.name for f in fields(ArmParams)}
    out = []
    for arm, ref in (("master", TRUE_MASTER), ("slave", TRUE_SLAVE)):
        d = doc.get(arm)
        if not isinstance(d, dict) or set(d) != names:
            got = sorted(d) if isinstance(d, dict) else type(d).__name__
            raise ValueError(
                f"{path}: '{arm}' must hold exactly the ArmParams fields {sorted(names)}; got {got}; {regen}"
            )
        try:
            params = ArmParams.from_dict(d)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path}: '{arm}' is invalid: {err}; {regen}") from err
        for name in DATASHEET_FIELDS:
            if not np.allclose(getattr(params, name), getattr(ref, name), rtol=0, atol=1e-12):
                raise ValueError(
                    f"{path}: '{arm}'.{name} = {getattr(params, name)} differs from this package's arm "
                    f"({getattr(ref, name)}): the file was identified on other arms; {regen}"
                )
        out.append(params)
    return out[0], out[1]


def identified_or_nominal(path: Path | str | None = None) -> tuple[ArmParams, ArmParams]:
    """The identified (master, slave) if the file exists, else the model's design values, with a warning."""
    try:
        return load_identified(path)
    except FileNotFoundError as err:  # the file, or (lettersim.paths.DataNotFound) the data folder
        where = err.filename or err
        warnings.warn(
            f"{where} not found: using the nominal parameters TRUE_MASTER / TRUE_SLAVE; "
            "run `python -m lettersim sysid --out data/identified_params.json` to identify them",
            stacklevel=2,
        )
        return TRUE_MASTER, TRUE_SLAVE
