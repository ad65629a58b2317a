"""A student's answers as data: what a check cell passes to its check, written by the student's
kernel and read back by the grader, which computes the verdict in a process of its own.

The kernel side (``write_answers``) runs in the student's kernel, so what it writes is untrusted:
``decode`` only ever builds plain values, numpy arrays (``allow_pickle=False``), torch tensors,
and instances of lettersim's own dataclasses and models (from their fields and config, with the
grader's classes); it never unpickles and never runs code the student wrote. A function becomes
``{"t": "function"}``: the grader takes its source from the submission file, not from the kernel.
Anything else becomes an ``Opaque`` placeholder that says what it was.
"""

from __future__ import annotations

import base64
import dataclasses
import importlib
import io
import json
from pathlib import Path, PurePath

import numpy as np

from lettersim._io import atomic_write_text

__all__ = ["Opaque", "decode", "encode", "read_answers", "write_answers"]

MAX_DEPTH = 12  # nesting deeper than this is not an answer a check reads


class Opaque:
    """An object of the student's that the grader does not rebuild; reading it raises a clear error."""

    def __init__(self, type_name: str):
        object.__setattr__(self, "type_name", type_name)

    def __getattr__(self, name: str):
        raise AttributeError(f"the grader does not read a {self.type_name}'s {name!r}: give the check plain values")

    def __repr__(self) -> str:
        return f"<{self.type_name}, not read by the grader>"


def _qualname(obj) -> str:
    cls = type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


def _array(a: np.ndarray) -> dict:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(a), allow_pickle=False)
    return {"t": "array", "npy": base64.b64encode(buf.getvalue()).decode("ascii")}


def encode(value, depth: int = 0):
    """``value`` as JSON-able data (run in the student's kernel)."""
    if depth > MAX_DEPTH:
        return {"t": "opaque", "type": "nesting too deep"}
    if isinstance(value, np.generic):  # before float: np.float64 is a float whose repr names numpy
        return encode(value.item(), depth)
    if value is None or isinstance(value, bool | int | float | str):
        return {"t": "float", "v": repr(value)} if isinstance(value, float) else {"t": "plain", "v": value}
    if isinstance(value, np.ndarray):
        return _array(value) if value.dtype != object else {"t": "opaque", "type": "object array"}
    if isinstance(value, PurePath):
        return {"t": "path", "v": str(value)}
    if isinstance(value, list | tuple):
        return {"t": type(value).__name__, "v": [encode(v, depth + 1) for v in value]}
    if isinstance(value, dict):
        return {"t": "dict", "v": [[encode(k, depth + 1), encode(v, depth + 1)] for k, v in value.items()]}
    name = _qualname(value)
    if name.startswith("torch.") and type(value).__name__ in ("Tensor", "Parameter"):
        return {"t": "tensor", "v": _array(value.detach().cpu().numpy())}
    if name.startswith("lettersim.") and dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: encode(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value)}
        return {"t": "dataclass", "type": name, "fields": fields}
    config = getattr(value, "config", None)
    if name.startswith("lettersim.") and dataclasses.is_dataclass(config) and not isinstance(config, type):
        return {"t": "model", "type": name, "config": encode(config, depth + 1)}
    if callable(value):
        return {"t": "function"}
    return {"t": "opaque", "type": name}


def _lettersim_class(name: str) -> type:
    """The grader's own class ``name`` ("lettersim.<module>.<Class>"), or ValueError."""
    module, _, cls = name.rpartition(".")
    if not module.startswith("lettersim.") or not cls.isidentifier():
        raise ValueError(f"{name!r} is not one of lettersim's classes")
    found = getattr(importlib.import_module(module), cls, None)
    if not isinstance(found, type):
        raise ValueError(f"{name!r} is not one of lettersim's classes")
    return found


def decode(data, functions: dict | None = None, name: str = ""):
    """The value ``encode`` wrote, rebuilt in the grader's process; a function is looked up by the
    argument's ``name`` in ``functions`` (the student's, built from the submission's source)."""
    t = data.get("t") if isinstance(data, dict) else None
    if t == "plain" and (data["v"] is None or isinstance(data["v"], bool | int | str)):
        return data["v"]
    if t == "float":
        return float(data["v"])
    if t == "array":
        return np.load(io.BytesIO(base64.b64decode(data["npy"])), allow_pickle=False)
    if t == "tensor":
        import torch

        return torch.from_numpy(decode(data["v"]).copy())
    if t == "path":
        return Path(str(data["v"]))
    if t in ("list", "tuple"):
        items = [decode(v, functions) for v in data["v"]]
        return items if t == "list" else tuple(items)
    if t == "dict":
        out = {}
        for k, v in data["v"]:
            key = decode(k)
            out[key if not isinstance(key, list) else tuple(key)] = decode(v, functions)
        return out
    if t == "dataclass":
        cls = _lettersim_class(data["type"])
        if not dataclasses.is_dataclass(cls):
            raise ValueError(f"{data['type']!r} is not a dataclass")
        obj = object.__new__(cls)
        for f in dataclasses.fields(cls):
            if f.name in data["fields"]:
                object.__setattr__(obj, f.name, decode(data["fields"][f.name], functions))
        return obj
    if t == "model":
        return _lettersim_class(data["type"])(decode(data["config"]))
    if t == "function":
        return (functions or {}).get(name)
    if t == "opaque":
        return Opaque(str(data.get("type", "object")))
    raise ValueError(f"not an answer the grader reads: {str(data)[:80]}")


def write_answers(path: str | Path, args: list, kwargs: dict) -> None:
    """Write a check call's arguments to ``path`` (in the student's kernel, at the check cell)."""
    payload = {"args": [encode(a) for a in args], "kwargs": {k: encode(v) for k, v in kwargs.items()}}
    atomic_write_text(path, json.dumps(payload))


def read_answers(path: str | Path, names: list[str], functions: dict | None = None) -> tuple[list, dict]:
    """The (args, kwargs) ``write_answers`` wrote, decoded; ``names``: each positional argument's
    source in the check cell (a function argument is found by it)."""
    payload = json.loads(Path(path).read_text())
    args = [decode(a, functions, n) for a, n in zip(payload["args"], names, strict=True)]
    kwargs = {str(k): decode(v, functions, str(k)) for k, v in payload["kwargs"].items()}
    return args, kwargs
