"""The paper's successors (notebook 08): one chunk against the truth, the error over a chunk's horizon."""

from __future__ import annotations

import numpy as np

from lettersim.params import MODEL_PERIOD_S
from lettersim.plotting.common import axes_or_new

__all__ = ["chunk_vs_truth", "horizon_error"]


def chunk_vs_truth(
    t_s, truth, chunks_at: dict, period_s: float = MODEL_PERIOD_S, ylabel: str = "", ax=None, title: str | None = None
):
    """The master's trace (t_s (T,), truth (T,)) and chunks drawn where they were made.

    chunks_at: {tick t: the chunk's values (k,)}; element j of the chunk made at t is the master
    at t + 1 + j, so each chunk is drawn from t_s[t] + period_s on."""
    ax = axes_or_new(ax, (9, 3.2))
    ax.plot(t_s, truth, color="0.7", lw=2.6, label="the master (the demonstration)")
    for i, (t, chunk) in enumerate(sorted(chunks_at.items())):
        chunk = np.asarray(chunk)
        ts = t_s[t] + period_s * (1 + np.arange(len(chunk)))
        ax.plot(
            ts,
            chunk,
            color="tab:purple",
            lw=1.3,
            label="a chunk: the next k steps, predicted at once" if i == 0 else None,
        )
        ax.plot(t_s[t], truth[t], "o", color="tab:purple", ms=3)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="upper right", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def horizon_error(steps_ahead_s, rmse, copy_rmse: float | None = None, unit: str = "mrad", scale: float = 1e3, ax=None):
    """The chunk's error against how far ahead its element predicts (steps_ahead_s (k,), rmse (k,) in
    SI units, drawn times ``scale`` in ``unit``); ``copy_rmse``: copying the slave's last sample, one step ahead."""
    ax = axes_or_new(ax, (6, 3.2))
    ax.plot(
        np.asarray(steps_ahead_s) * 1e3, np.asarray(rmse) * scale, "o-", ms=2.5, color="tab:purple", label="ACT's chunk"
    )
    if copy_rmse is not None:
        ax.axhline(copy_rmse * scale, color="0.4", ls="--", lw=1.0, label="copy the slave (20 ms ahead)")
    ax.set_xlabel("how far ahead [ms]")
    ax.set_ylabel(f"theta error [{unit}]")
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right", fontsize=8)
    return ax
