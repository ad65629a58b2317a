"""``python -m lettersim train``: train CONV, MD, PLT, ACT or AR on a dataset folder, write the checkpoint.

Next to ``OUT.pt`` goes ``OUT.json``: the command, the seeds, the wall time, the final losses
and the one-step errors on the held-out trials, so a shipped checkpoint says how it was made.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import torch

from lettersim._io import atomic_write_text
from lettersim._version import __version__
from lettersim.data import Dataset
from lettersim.data.dataset import file_sha256
from lettersim.models.checkpoint import save_checkpoint
from lettersim.models.train import TrainConfig, build_model, config_key, evaluate, fit

__all__ = ["DATASET_NAME", "train_and_save"]

DATASET_NAME = "demos_20ms"  # the dataset file inside --data, at the model period


def cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), else the platform's word for it: floats, and so the
    collected demonstrations, can differ between CPUs, and a training's summary says which it ran on."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def train_and_save(
    model: str,
    data: str | Path,
    out: str | Path,
    epochs: int | None = None,
    seed: int = 0,
    input_noise: float | None = None,
    progress: bool = True,
    recipe: dict | None = None,
    select=None,
) -> dict:
    """Train ``model`` (a name of ``MODELS``) on ``data``/demos_20ms, save ``out`` (+ ``.json``); return the summary.

    recipe: other ``TrainConfig`` fields to change (e.g. ``{"lr": 3e-3, "lr_schedule": "cosine"}``).
    select: a ``Selection`` (``every``: updates between kept weights; ``choose(snapshots) -> (index, info)``
    picks one of the kept ``(updates, model)`` pairs): the checkpoint holds the chosen weights and its
    summary says which (``selected``); None keeps the last weights, as the paper does.
    """
    data, out = Path(data), Path(out)
    dataset_path = data / DATASET_NAME
    dataset = Dataset.load(dataset_path)
    net = build_model(model, seed=seed)
    changes = {**net.train_config_changes(), "seed": seed}
    if epochs is not None:
        changes["epochs"] = epochs
    if input_noise is not None:
        changes["input_noise"] = input_noise
    changes |= recipe or {}
    cfg = TrainConfig(**changes)
    extra = "".join(f" --{k.replace('_', '-')} {v}" for k, v in (recipe or {}).items())
    snapshots: list[tuple[int, dict]] = []

    def keep(updates: int, m) -> None:
        snapshots.append((updates, {k: v.detach().clone() for k, v in m.state_dict().items()}))

    every = select.every if select is not None else 0
    history = fit(net, dataset, cfg, progress=progress, snapshot_every=every, on_snapshot=keep)
    chosen = None
    if select is not None:
        candidates = []
        for updates, state in snapshots:
            m = build_model(model, seed=seed)
            m.load_state_dict(state)
            m.normaliser = net.normaliser
            candidates.append((updates, m.eval()))
        index, info = select.choose(candidates)
        net.load_state_dict(snapshots[index][1])
        chosen = {"rule": select.rule, "every": every, "updates": snapshots[index][0]} | info
    errors = evaluate(net, dataset, history.val_trials)
    summary = {
        "model": net.name,
        "command": f"python -m lettersim train --model {model} --data {data} --out {out} "
        f"--epochs {cfg.epochs} --seed {seed} --input-noise {cfg.input_noise:g}{extra}",
        "epochs": cfg.epochs,
        "seed": seed,
        "input_noise": cfg.input_noise,
        "train_config": config_key(cfg),
        "wall_s": round(history.wall_s, 1),
        "ms_per_epoch": round(1e3 * history.wall_s / cfg.epochs, 1),
        "final_train_loss": history.final_train_loss,
        "final_val_loss": history.final_val_loss,
        "val_trials": list(history.val_trials),
        "one_step_rmse_val": errors["rmse"],
        "copy_slave_rmse_val": errors["copy_rmse"],
        "units": errors["units"],
        "dataset": {"path": str(dataset_path), "npz_sha256": file_sha256(dataset_path.with_suffix(".npz"))},
        "torch_version": str(torch.__version__),
        "threads": torch.get_num_threads(),
        "machine": platform.processor() or platform.machine(),
        "cpu": cpu_model(),
    }
    if chosen is not None:
        summary["selected"] = chosen
    save_checkpoint(out, net, cfg, history, meta={"dataset": summary["dataset"], "command": summary["command"]})
    summary["lettersim_version"] = __version__
    atomic_write_text(out.with_suffix(".json"), json.dumps(summary, indent=1) + "\n")
    return summary
