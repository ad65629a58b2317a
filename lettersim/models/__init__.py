"""The paper's networks (Table III) and their training: CONV, MD and PLT; ACT and AR.

- ``MultiRateLSTM`` (``multirate``): one LSTM every 20 ms behind per-group sample-and-hold
  inputs; CONV holds nothing, PLT holds the angle (and velocity) for 400 ms.
- ``MDModel`` (``md``): RNN_LOW on the 400 ms low band plus RNN_HIGH on the 20 ms high band.
- ``fit`` / ``TrainConfig`` / ``History`` (``train``): the paper's mini-batches, 2000 epochs, Adam.
- ``save_checkpoint`` / ``load_checkpoint`` (``checkpoint``).
- ``ACTModel`` (``act``): an action-chunking transformer (ACT, Bi-ACT) on the same nine inputs,
  with temporal ensembling in the closed loop; ``ARModel`` (``ar``): an autoregressive LSTM
  after Sasagawa et al. 2021 (its own predictions fed back).
- ``Ensemble`` (``ensemble``): several trainings of one model writing as one, the mean of their outputs.
- ``model.stepper()``: the stateful one-step form for the closed loop.
"""

from lettersim.models.act import ACTConfig, ACTModel, ACTStepper, ensemble_weights, temporal_ensemble
from lettersim.models.ar import ARConfig, ARModel, ARStepper
from lettersim.models.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from lettersim.models.ensemble import (
    QUICK_RECIPE_WINDOWS,
    RECIPE_MEMBER_EPOCHS,
    RECIPE_MEMBERS,
    Ensemble,
    EnsembleStepper,
)
from lettersim.models.md import MDConfig, MDModel, MDStepper, combine_low
from lettersim.models.multirate import MultiRateConfig, MultiRateLSTM, MultiRateStepper
from lettersim.models.net import CellNet, LSTMNet, SeqModel, slave_master_arrays, with_clock
from lettersim.models.train import (
    CLOCK_MODELS,
    LR_SCHEDULES,
    MODELS,
    PAPER_MODELS,
    History,
    TrainConfig,
    build_model,
    config_key,
    evaluate,
    fit,
    split_trials,
)

__all__ = [
    "ACTConfig",
    "ACTModel",
    "ACTStepper",
    "ARConfig",
    "ARModel",
    "ARStepper",
    "CLOCK_MODELS",
    "Ensemble",
    "EnsembleStepper",
    "MODELS",
    "PAPER_MODELS",
    "QUICK_RECIPE_WINDOWS",
    "RECIPE_MEMBERS",
    "RECIPE_MEMBER_EPOCHS",
    "CellNet",
    "Checkpoint",
    "CheckpointError",
    "History",
    "LSTMNet",
    "MDConfig",
    "MDModel",
    "MDStepper",
    "MultiRateConfig",
    "MultiRateLSTM",
    "MultiRateStepper",
    "SeqModel",
    "TrainConfig",
    "LR_SCHEDULES",
    "config_key",
    "build_model",
    "combine_low",
    "ensemble_weights",
    "evaluate",
    "fit",
    "load_checkpoint",
    "save_checkpoint",
    "slave_master_arrays",
    "split_trials",
    "temporal_ensemble",
    "with_clock",
]
