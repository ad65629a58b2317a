"""The reference sweep cell that ``tests/test_sweep.py`` recomputes bit for bit.

``python -m tools.sweep_reference`` (in the repository root) reruns it and rewrites
``tests/data/sweep_cell.json``. Do that only when a change of the numbers is meant (a new training
recipe, a new control law, a new letter score, a new shipped dataset), and say so in the commit:
the test exists to show every other change.

The cell is tiny (PLT's periods, 3 updates, one height, 1.5 s of writing: seconds of wall time), run
through ``run_sweep`` (serial backend, one torch thread, as every backend) and so ``run_cell``; the
closed-loop trial is caught on its way out of ``run_autonomous`` and fingerprinted whole (SHA-256 of
its logs), with a few readable numbers beside the hashes so that a failure says what moved.
Floats are stored as JSON writes them (shortest repr: exact). Same machine type, same pinned torch.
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


def config():
    from lettersim.sweep import SweepConfig

    return SweepConfig(
        theta_periods_s=(0.4,), tau_periods_s=(0.02,), heights_mm=(55.0,), epochs=3, duration_s=1.5, seeds=(0,)
    )


def _sha256(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def fingerprint(data: str | Path = ROOT / "data" / "demos") -> dict:
    """Run the reference cell through ``run_sweep`` and return what it computed, as JSON gives it back."""
    import lettersim.experiments as experiments
    from lettersim.sweep import cell_path, run_sweep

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


def main() -> int:
    result = fingerprint()
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    REFERENCE.write_text(json.dumps(result, indent=1) + "\n")
    loss, f1 = result["training"]["final_train_loss"], result["score"]["f1"]
    print(f"wrote {REFERENCE}: final training loss {loss}, F1 {f1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
