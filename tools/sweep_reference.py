"""The reference sweep cell that ``tests/test_sweep.py`` recomputes bit for bit.

``python -m tools.sweep_reference`` (in the repository root) reruns it and rewrites
``tests/data/sweep_cell.json``. Do that only when a change of the numbers is meant (a new training
recipe, a new control law, a new letter score, a new shipped dataset), and say so in the commit:
the test exists to show every other change.

The cell is tiny (PLT's periods, 3 updates, one height, 1.5 s of writing: seconds of wall time), run
through ``run_sweep`` (serial backend, one torch thread, as every backend) and so ``run_cell``; the
closed-loop trial is caught on its way out of ``run_autonomous`` and fingerprinted whole (SHA-256 of
its logs), with a few readable numbers beside the hashes so that a failure says what moved.
Floats are stored as JSON writes them (shortest repr: exact).

Bit for bit holds on one platform only: oneDNN's LSTM kernels, NumPy's SIMD loops and numba's
compiled loop follow the CPU they run on, so an AVX-512 machine and an earlier one differ in the
last bits (seen: the policy's output by 3e-9 after 1.5 s, the same ink, the same score; forcing
ONEDNN_MAX_CPU_ISA=AVX2 here removed part of it). The file therefore keeps one reference per
platform (``platform_key``: the machine, NumPy's SIMD extensions, torch's CPU capability, numba's
host CPU); the test compares bit for bit with this platform's, and on a platform it has none for,
within ``RTOL``/``ATOL`` of each one it has (over thirty times the spread seen between platforms),
with a warning to add one. Rerunning this command adds or replaces this platform's reference and
keeps the others (``--only-this`` drops them: do that when the numbers are meant to change, then
add the other platforms again).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "data" / "sweep_cell.json"
COMMAND = "python -m tools.sweep_reference"
RTOL, ATOL = 1e-6, 1e-7  # another platform's reference: within these of every readable number
LEGACY_PLATFORM = "made before references were kept per platform (an earlier session's machine, not recorded)"


def platform_key() -> str:
    """What decides the last bits here: the machine, NumPy's SIMD extensions, torch's CPU capability
    (oneDNN's kernels follow the CPU too: ONEDNN_MAX_CPU_ISA moves the weights' last bits), numba's
    target CPU (its name stands for the CPU family)."""
    import platform

    import llvmlite.binding as llvm
    import torch
    from numpy._core._multiarray_umath import __cpu_features__

    dispatch = ("AVX512F", "AVX512_SKX", "AVX512_ICL", "AVX512_SPR", "AVX2", "FMA3", "ASIMD", "SVE")
    found = "+".join(f for f in dispatch if __cpu_features__.get(f))
    aten = torch.backends.cpu.get_cpu_capability()
    return f"{platform.machine()} numpy:{found} torch:{aten} numba:{llvm.get_host_cpu_name()}"


def config():
    from lettersim.studies.sweep import SweepConfig

    return SweepConfig(
        theta_periods_s=(0.4,), tau_periods_s=(0.02,), heights_mm=(55.0,), epochs=3, duration_s=1.5, seeds=(0,)
    )


def _sha256(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def fingerprint(data: str | Path = ROOT / "data" / "demos") -> dict:
    """Run the reference cell through ``run_sweep`` and return what it computed, as JSON gives it back."""
    import lettersim.experiments as experiments
    from lettersim.studies.sweep import cell_path, run_sweep

    cfg = config()
    trials = []
    real = experiments.run_autonomous

    def spy(*args, **kwargs):  # run_cell writes through experiments.train_and_write, which calls it
        out = real(*args, **kwargs)
        trials.extend(out)
        return out

    experiments.run_autonomous = spy
    try:
        with tempfile.TemporaryDirectory() as tmp:
            summary = run_sweep(cfg, tmp, backend="serial", data=data, progress=False)
            cell = json.loads(cell_path(tmp, *cfg.cells[0]).read_text())
    finally:
        experiments.run_autonomous = real
    (trial,) = trials
    result = {
        "command": COMMAND,
        "sweep_config": asdict(cfg),
        "dataset_npz_sha256": summary["dataset"]["npz_sha256"],
        "training": {"final_train_loss": cell["final_train_loss"], "model": cell["model"]},
        "trial": {
            "ticks": len(trial.t_s),
            "ink_samples": len(trial.ink_xy_mm),
            "slave_last": trial.slave[-1].tolist(),  # theta, dtheta, tau_res at the last tick
            "reference_last": trial.reference[-1].tolist(),  # what the policy returned there
            "contact_force_max_n": float(np.max(trial.contact_force_n)),
            "sha256": {
                name: _sha256(getattr(trial, name))
                for name in ("slave", "reference", "contact_force_n", "ink_xy_mm", "ink_force_n")
            },
        },
        "score": {"f1": cell["f1"], "f1_mean": cell["f1_mean"], "success_rate": summary["success_rate"]},
    }
    return json.loads(json.dumps(result))


PARTS = ("training", "trial", "score")


def load_references() -> tuple[dict, dict]:
    """The stored file's common part and its references by platform (the old one-reference form read as one)."""
    stored = json.loads(REFERENCE.read_text())
    if "platforms" in stored:
        return {k: v for k, v in stored.items() if k != "platforms"}, stored["platforms"]
    return {k: v for k, v in stored.items() if k not in PARTS}, {LEGACY_PLATFORM: {k: stored[k] for k in PARTS}}


def close_to(got, ref, path: str = "") -> list[str]:
    """Where ``got`` and ``ref`` (JSON values) differ by more than RTOL/ATOL; hashes are not compared."""
    if isinstance(ref, dict):
        return [w for k in ref if k != "sha256" for w in close_to(got.get(k), ref[k], f"{path}.{k}")]
    if isinstance(ref, list) and isinstance(got, list) and len(got) == len(ref):
        return [w for i, (g, r) in enumerate(zip(got, ref, strict=True)) for w in close_to(g, r, f"{path}[{i}]")]
    if isinstance(ref, float) and isinstance(got, int | float):
        return [] if abs(got - ref) <= ATOL + RTOL * abs(ref) else [f"{path}: {got!r} against {ref!r}"]
    return [] if got == ref else [f"{path}: {got!r} against {ref!r}"]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    result = fingerprint()
    common = {k: v for k, v in result.items() if k not in PARTS}
    platforms = {}
    if REFERENCE.exists() and "--only-this" not in argv:
        stored_common, platforms = load_references()
        if stored_common != common:  # another cell or dataset: the old references are of something else
            platforms = {}
    key = platform_key()
    platforms[key] = {k: result[k] for k in PARTS}
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    REFERENCE.write_text(json.dumps(common | {"platforms": platforms}, indent=1) + "\n")
    loss, f1 = result["training"]["final_train_loss"], result["score"]["f1"]
    print(f"wrote {REFERENCE} for {key} ({len(platforms)} platforms): final training loss {loss}, F1 {f1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
