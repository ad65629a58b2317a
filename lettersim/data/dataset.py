"""A dataset of demonstrations, stored as compressed ``.npz`` plus a JSON sidecar.

The sidecar holds what a student needs to trust the numbers: the lettersim version, the
seed, the heights, the gains, the controller's arm parameters, the control period, and the
channel names with units; it also holds the SHA-256 of the ``.npz``, so that a truncated,
corrupted or swapped file is caught on loading with an error that names the file.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lettersim._io import atomic_write
from lettersim.data.demo import CHANNELS, Demo

__all__ = ["Dataset", "DatasetError"]

FORMAT = "lettersim-dataset-1"


class DatasetError(ValueError):
    """A dataset file is missing, truncated, corrupted or does not match its sidecar."""


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes (read in 1 MiB blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True, eq=False)
class Dataset:
    """Demonstrations of equal length and period, with metadata (JSON-serialisable dict)."""

    demos: tuple[Demo, ...]
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        demos = tuple(self.demos)
        if not demos:
            raise ValueError("a Dataset needs at least one Demo")
        n, period = len(demos[0]), demos[0].period_s
        for i, d in enumerate(demos):
            if len(d) != n or d.period_s != period:
                raise ValueError(
                    f"demo {i} has {len(d)} samples at {d.period_s} s; demo 0 has {n} at {period} s (all must match)"
                )
        object.__setattr__(self, "demos", demos)

    def __len__(self) -> int:
        return len(self.demos)

    def __getitem__(self, i) -> Demo:
        return self.demos[i]

    def __iter__(self):
        return iter(self.demos)

    @property
    def period_s(self) -> float:
        return self.demos[0].period_s

    @property
    def heights_mm(self) -> np.ndarray:
        return np.array([d.paper_height_mm for d in self.demos])

    def at_height(self, height_mm: float) -> list[Demo]:
        return [d for d in self.demos if abs(d.paper_height_mm - height_mm) < 1e-9]

    def stack(self, name: str) -> np.ndarray:
        """One channel of every demo, shape (n_demos, T, ...)."""
        if name not in CHANNELS:
            raise KeyError(f"unknown channel {name!r}; channels: {sorted(CHANNELS)}")
        return np.stack([getattr(d, name) for d in self.demos])

    # ----------------------------------------------------------------- files
    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write ``path.npz`` and ``path.json`` atomically (float32 arrays). Returns both paths."""
        base = Path(path).with_suffix("")
        npz, sidecar = base.with_suffix(".npz"), base.with_suffix(".json")
        arrays = {name: self.stack(name).astype(np.float32) for name in CHANNELS}
        arrays["paper_height_mm"] = self.heights_mm
        arrays["reference_strokes_mm"] = np.stack([d.reference_strokes_mm for d in self.demos])

        def write_npz(tmp: str) -> None:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **arrays)

        atomic_write(npz, write_npz)
        meta = {
            "format": FORMAT,
            **self.meta,
            "n_demos": len(self),
            "n_samples": len(self.demos[0]),
            "period_s": self.period_s,
            "channels": CHANNELS,
            "demo_meta": [d.meta for d in self.demos],
            "npz_file": npz.name,
            "npz_sha256": file_sha256(npz),
        }
        atomic_write(sidecar, lambda tmp: Path(tmp).write_text(json.dumps(meta, indent=1)))
        return npz, sidecar

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        """Read a dataset written by ``save``; raise ``DatasetError`` naming the file if anything is off."""
        base = Path(path).with_suffix("")
        npz, sidecar = base.with_suffix(".npz"), base.with_suffix(".json")
        for p in (npz, sidecar):
            if not p.exists():
                raise DatasetError(f"{p}: no such file (make it with `python -m lettersim collect`)")
        try:
            meta = json.loads(sidecar.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise DatasetError(f"{sidecar}: not valid JSON ({err}); the sidecar is corrupted") from err
        if meta.get("format") != FORMAT:
            raise DatasetError(f"{sidecar}: format {meta.get('format')!r}, expected {FORMAT!r}")
        if file_sha256(npz) != meta.get("npz_sha256"):
            raise DatasetError(
                f"{npz}: its SHA-256 does not match {sidecar.name}: the file is truncated, corrupted or "
                "from another dataset; collect it again"
            )
        try:
            with np.load(npz) as z:
                arrays = {k: z[k] for k in z.files}
        except (zipfile.BadZipFile, ValueError, OSError, EOFError) as err:
            raise DatasetError(f"{npz}: cannot be read ({err})") from err
        n, t = meta["n_demos"], meta["n_samples"]
        for name in CHANNELS:
            if name not in arrays or arrays[name].shape[:2] != (n, t):
                got = arrays[name].shape if name in arrays else "missing"
                raise DatasetError(f"{npz}: channel {name!r} is {got}, the sidecar says ({n}, {t}, ...)")
        demo_meta = meta.get("demo_meta", [{}] * n)
        demos = tuple(
            Demo(
                period_s=float(meta["period_s"]),
                paper_height_mm=float(arrays["paper_height_mm"][i]),
                reference_strokes_mm=arrays["reference_strokes_mm"][i],
                meta=demo_meta[i],
                **{name: arrays[name][i].astype(float) for name in CHANNELS},
            )
            for i in range(n)
        )
        keep = {k: v for k, v in meta.items() if k not in ("demo_meta", "channels", "npz_file", "npz_sha256", "format")}
        return cls(demos, keep)
