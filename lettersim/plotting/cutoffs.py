"""A cut-off or period exercise's figure: the student's run beside the notebook's, the compared part shaded."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["spectra_beside", "traces_beside"]

YOURS, NOTEBOOKS = "tab:orange", "tab:blue"


def _columns(values, name: str, rows: int) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    a = a[:, None] if a.ndim == 1 else a
    if a.ndim != 2 or len(a) != rows:
        raise ValueError(f"{name} has shape {np.shape(values)}; expected ({rows},) or ({rows}, C), one row per time")
    return a


def _shade(ax, t_s: np.ndarray, window, color: str = "0.88", label: str | None = None) -> None:
    """Shade ``window`` on ``ax``: (start, end) [s] or a boolean mask over ``t_s``."""
    if window is None:
        return
    if isinstance(window, tuple) and len(window) == 2:
        ax.axvspan(float(window[0]), float(window[1]), color=color, lw=0, zorder=0, label=label)
        return
    mask = np.asarray(window, dtype=bool)
    if mask.shape != t_s.shape:
        raise ValueError(f"window has shape {mask.shape}; expected (start_s, end_s) or a mask of shape {t_s.shape}")
    ax.fill_between(t_s, 0, 1, where=mask, color=color, transform=ax.get_xaxis_transform(), lw=0, zorder=0, label=label)


def traces_beside(
    t_s,
    yours,
    notebooks,
    window=None,
    labels: tuple[str, str] = ("yours", "the notebook's"),
    ylabel: str | Sequence[str] = "",
    window_label: str = "compared",
    truth=None,
    axes=None,
    title: str | None = None,
):
    """The student's trace (dashed) beside the notebook's (solid) against time, one panel per column.

    ``yours``, ``notebooks``: (T,) or (T, C); ``yours`` None (not run yet) draws the notebook's alone
    and says so. ``window``: what the check compares, shaded: (start_s, end_s) or a (T,) mask.
    ``ylabel``: one label, or one per column; ``truth``: (T,) or (T, C), drawn in grey beneath.
    """
    t_s = np.asarray(t_s, dtype=float).reshape(-1)
    ref = _columns(notebooks, "notebooks", len(t_s))
    mine = None if yours is None else _columns(yours, "yours", len(t_s))
    true = None if truth is None else _columns(truth, "truth", len(t_s))
    if true is not None and true.shape[1] != ref.shape[1]:
        raise ValueError(f"truth has {true.shape[1]} columns, the notebook's {ref.shape[1]}: give the same channels")
    # one label: a template for each joint ("{j}": 1, 2, ...); a label per column: taken as it is
    ylabels = [ylabel.format(j=j + 1) for j in range(ref.shape[1])] if isinstance(ylabel, str) else list(ylabel)
    if len(ylabels) != ref.shape[1]:
        raise ValueError(f"ylabel has {len(ylabels)} labels; expected 1 or {ref.shape[1]}, one per column")
    if mine is not None and mine.shape[1] != ref.shape[1]:
        raise ValueError(f"yours has {mine.shape[1]} columns, the notebook's {ref.shape[1]}: give the same channels")
    if axes is None:
        _, axes = plt.subplots(ref.shape[1], 1, figsize=(9, 1.2 + 1.6 * ref.shape[1]), sharex=True, squeeze=False)
        axes = axes[:, 0]
    if len(axes) != ref.shape[1]:
        raise ValueError(f"axes has {len(axes)} axes; expected {ref.shape[1]}, one per column")
    for j, ax in enumerate(axes):
        _shade(ax, t_s, window, label=window_label if j == 0 else None)
        if true is not None:
            ax.plot(t_s, true[:, j], color="0.7", lw=2.5, label="true")
        ax.plot(t_s, ref[:, j], color=NOTEBOOKS, lw=1.2, label=labels[1])
        if mine is not None:
            ax.plot(t_s, mine[:, j], "--", color=YOURS, lw=1.2, label=labels[0])
        ax.set_ylabel(ylabels[j])
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    note = "" if mine is not None else f" ({labels[0]}: not run yet)"
    axes[0].set_title((title or "") + note, fontsize=9)
    return axes


def spectra_beside(
    omega_rad_s,
    yours,
    notebooks,
    yours_cutoff_rad_s: float | None,
    notebooks_cutoff_rad_s: float,
    labels: tuple[str, str] = ("yours", "the notebook's"),
    ylabel: str = "PSD",
    ax=None,
    title: str | None = None,
):
    """Two power spectra (F,) against angular frequency, log-log, the band below each cut-off
    shaded: the student's (orange, with ``yours``) beside the notebook's (blue). ``yours`` may be
    the same spectrum as ``notebooks`` (one signal, two cut-offs); None or a None cut-off: not run yet."""
    w = np.asarray(omega_rad_s, dtype=float).reshape(-1)
    ref = np.asarray(notebooks, dtype=float)
    if ref.shape != w.shape:
        raise ValueError(f"notebooks has shape {ref.shape}; expected {w.shape}, one power per frequency")
    if yours is not None and np.shape(yours) != w.shape:
        raise ValueError(f"yours has shape {np.shape(yours)}; expected {w.shape}, one power per frequency")
    for name, g in (("notebooks_cutoff_rad_s", notebooks_cutoff_rad_s), ("yours_cutoff_rad_s", yours_cutoff_rad_s)):
        if g is not None and not (np.isfinite(g) and g > 0):
            raise ValueError(f"{name} = {g!r} rad/s; expected a cut-off above 0 rad/s")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.6))
    lo = w[w > 0].min()
    below = f"{labels[1]}: below {notebooks_cutoff_rad_s:.3g} rad/s"
    ax.axvspan(lo, notebooks_cutoff_rad_s, color=NOTEBOOKS, alpha=0.12, lw=0, label=below)
    ax.loglog(w[w > 0], ref[w > 0], color=NOTEBOOKS, lw=1.2, label=labels[1])
    mine = yours is not None and yours_cutoff_rad_s is not None
    if mine:
        below = f"{labels[0]}: below {yours_cutoff_rad_s:.3g} rad/s"
        ax.axvspan(lo, yours_cutoff_rad_s, color=YOURS, alpha=0.18, lw=0, label=below)
        ax.loglog(w[w > 0], np.asarray(yours, dtype=float)[w > 0], "--", color=YOURS, lw=1.2, label=labels[0])
    ax.set_xlabel("angular frequency [rad/s]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title((title or "") + ("" if mine else f" ({labels[0]}: not run yet)"), fontsize=9)
    return ax
