"""Every figure of lettersim, one module per figure family; each function takes ``ax=None`` and returns the axes.

Compute code never imports matplotlib: results offer ``.plot()`` or the notebooks call these.
"""

from __future__ import annotations

from lettersim.plotting.autonomy import closed_loop_envelope, height_change, ink_grid, sweep_f1
from lettersim.plotting.claims import claims_table, conditions_success, extrapolation, protocol_success
from lettersim.plotting.common import channel_label
from lettersim.plotting.cutoffs import spectra_beside, traces_beside
from lettersim.plotting.explorer import ink_against_letter, period_panel, sweep_heatmap, sweep_success_beside
from lettersim.plotting.seeds import ink_in_time, loss_vs_success
from lettersim.plotting.spectra import band_split_view, energy_bars, spectra
from lettersim.plotting.successors import chunk_vs_truth, horizon_error
from lettersim.plotting.sysid import md_bands, md_sweep, sysid_errors, sysid_fit, sysid_recording, sysid_residuals
from lettersim.plotting.training import (
    held_inputs,
    loss_curves,
    low_combination,
    md_inputs,
    one_step_predictions,
    recipe_tradeoff,
    training_losses,
)
from lettersim.plotting.world import (
    image,
    ink,
    ink_vs_plan,
    letters_overlay,
    params_vs_table,
    sync_traces,
    torque_traces,
    workspace_ranges,
    yours_vs_library,
)

__all__ = [
    "ink_in_time",
    "loss_vs_success",
    "band_split_view",
    "channel_label",
    "chunk_vs_truth",
    "claims_table",
    "closed_loop_envelope",
    "conditions_success",
    "energy_bars",
    "extrapolation",
    "height_change",
    "held_inputs",
    "horizon_error",
    "image",
    "ink",
    "ink_against_letter",
    "ink_grid",
    "ink_vs_plan",
    "letters_overlay",
    "loss_curves",
    "low_combination",
    "md_bands",
    "md_inputs",
    "md_sweep",
    "one_step_predictions",
    "recipe_tradeoff",
    "params_vs_table",
    "period_panel",
    "protocol_success",
    "spectra",
    "spectra_beside",
    "sweep_f1",
    "sweep_heatmap",
    "sweep_success_beside",
    "sync_traces",
    "sysid_errors",
    "sysid_fit",
    "sysid_recording",
    "sysid_residuals",
    "torque_traces",
    "traces_beside",
    "training_losses",
    "workspace_ranges",
    "yours_vs_library",
]
