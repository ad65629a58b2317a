"""Checkpoints: weights, normaliser, model and training configs, History, lettersim version.

One ``torch.save`` file, written to a temporary file in the same folder and renamed (a reader
never sees half a checkpoint). ``load_checkpoint`` reads it with ``weights_only=True`` and
raises ``CheckpointError`` naming the file when it is missing, unreadable, of another format,
from another lettersim version, of another model than expected, or its weights do not fit its
config.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import torch

from lettersim._io import atomic_write
from lettersim._version import __version__
from lettersim.data.preprocess import MinMax
from lettersim.models.act import ACTConfig, ACTModel
from lettersim.models.ar import ARConfig, ARModel
from lettersim.models.md import MDConfig, MDModel
from lettersim.models.multirate import MultiRateConfig, MultiRateLSTM
from lettersim.models.net import SeqModel
from lettersim.models.train import History, TrainConfig, config_dict

__all__ = ["Checkpoint", "CheckpointError", "load_checkpoint", "save_checkpoint"]

FORMAT = "lettersim-checkpoint-1"
KINDS = {
    "multirate": (MultiRateLSTM, MultiRateConfig),
    "md": (MDModel, MDConfig),
    "act": (ACTModel, ACTConfig),
    "ar": (ARModel, ARConfig),
}


class CheckpointError(ValueError):
    """A checkpoint is missing, unreadable, or does not match this lettersim or what was expected."""


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """A trained model with how it was made."""

    model: SeqModel
    train_config: TrainConfig | None = None
    history: History | None = None
    meta: dict = field(default_factory=dict)


def _version() -> str:
    return __version__


def save_checkpoint(
    path: str | Path,
    model: SeqModel,
    train_config: TrainConfig | None = None,
    history: History | None = None,
    meta: dict | None = None,
) -> Path:
    """Write ``model`` (trained: it needs its normaliser) and its provenance to ``path`` atomically."""
    if model.normaliser is None:
        raise ValueError(f"{model.name} has no normaliser: train it with fit() before saving it")
    payload = {
        "format": FORMAT,
        "lettersim_version": _version(),
        "torch_version": str(torch.__version__),
        "kind": model.kind,
        "name": model.name,
        "model_config": config_dict(model.config),
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "normaliser": {k: mm.to_dict() for k, mm in model.normaliser.items()},
        "train_config": None if train_config is None else config_dict(train_config),
        "history": None if history is None else history.to_dict(),
        "meta": dict(meta or {}),
    }
    path = Path(path)
    atomic_write(path, lambda tmp: torch.save(payload, tmp))
    return path


def load_checkpoint(path: str | Path, expect: str | None = None) -> Checkpoint:
    """Read a checkpoint written by ``save_checkpoint``; ``expect`` (a name of ``MODELS``) checks the model."""
    path = Path(path)
    retrain = "make it with `python -m lettersim train --model {conv,md,plt,act,ar} --data data/demos --out ...`"
    if not path.exists():
        raise CheckpointError(f"{path}: no such file ({retrain})")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # foreign bytes fail the unpickler in many ways (KeyError, IndexError, ...)
        first = (str(err).strip().splitlines() or [""])[0]  # torch's weights-only refusal runs to a page of advice
        raise CheckpointError(
            f"{path}: cannot be read as a checkpoint ({type(err).__name__}: {first}); expected a file written by "
            "`python -m lettersim train`"
        ) from err
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        got = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{path}: format {got!r}, expected {FORMAT!r}")
    if payload.get("lettersim_version") != _version():
        raise CheckpointError(
            f"{path}: written by lettersim {payload.get('lettersim_version')}, this is lettersim {_version()}; "
            f"train it again ({retrain})"
        )
    kind = payload.get("kind")
    if kind not in KINDS:
        raise CheckpointError(f"{path}: unknown model kind {kind!r}; known: {', '.join(KINDS)}")
    cls, config_cls = KINDS[kind]
    try:
        model = cls(config_cls(**payload["model_config"]))
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{path}: its model config does not fit this lettersim ({err})") from err
    if expect is not None and model.name.lower() != str(expect).lower():
        raise CheckpointError(f"{path} holds a {model.name} model, expected {str(expect).upper()}")
    try:
        model.load_state_dict(payload["state_dict"], strict=True)
    except (KeyError, TypeError, RuntimeError) as err:
        raise CheckpointError(f"{path}: its weights do not fit its {model.name} config: {err}") from err
    try:
        model.normaliser = {k: MinMax.from_dict(v) for k, v in payload["normaliser"].items()}
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{path}: its normaliser is malformed ({err})") from err
    expected = set(model.normaliser_keys)
    if set(model.normaliser) != expected or any(len(mm.lo) != 9 for mm in model.normaliser.values()):
        raise CheckpointError(
            f"{path}: its normaliser has {sorted(model.normaliser)}, a {model.name} needs {sorted(expected)}"
        )
    model.eval()
    tc = payload.get("train_config")
    hist = payload.get("history")
    return Checkpoint(
        model=model,
        train_config=None if tc is None else TrainConfig(**tc),
        history=None if hist is None else History.from_dict(hist),
        meta=dict(payload.get("meta") or {}),
    )
