"""The Explorer (notebook 07): the sampling-period panel, the sweep's heat map."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lettersim.params import SUCCESS_F1
from lettersim.plotting.common import axes_or_new
from lettersim.plotting.spectra import band_split_view
from lettersim.plotting.training import held_inputs
from lettersim.plotting.world import ink

__all__ = ["ink_against_letter", "period_panel", "sweep_heatmap", "sweep_success_beside"]


def period_panel(
    t_s,
    raw,
    held,
    low,
    high,
    labels,
    periods_s=None,
    cutoff_rad_s: float | None = None,
    split_rows=(0, 2),
    axes=None,
):
    """What a multi-rate model sees of one joint (held streams) and MD's band split.

    t_s (T,) [s]; raw, held (C, T): the slave's signals and their sample-and-hold streams, one
    row per channel (e.g. θ2 [rad], θ̇2 [rad/s], τ2 [N m]); labels (C,): axis labels with units;
    periods_s (C,): the hold periods [s], for the titles. low, high (B, T): the bands of the rows
    ``split_rows`` (B indices into raw; default θ and τ) at ``cutoff_rad_s`` [rad/s].
    Draws C + B rows, top to bottom; returns the axes.
    """
    t = np.asarray(t_s, dtype=float)
    raw, held = np.atleast_2d(np.asarray(raw, dtype=float)), np.atleast_2d(np.asarray(held, dtype=float))
    low, high = np.atleast_2d(np.asarray(low, dtype=float)), np.atleast_2d(np.asarray(high, dtype=float))
    labels, split_rows = list(labels), list(split_rows)
    n_ch = len(raw)
    if t.ndim != 1 or raw.shape != (n_ch, len(t)) or held.shape != raw.shape:
        raise ValueError(
            f"t_s {t.shape}, raw {raw.shape}, held {held.shape}: expected (T,), (C, T) and (C, T) with the same T"
        )
    if len(labels) != n_ch:
        raise ValueError(f"labels has {len(labels)} entries; expected one per row of raw ({n_ch})")
    if low.shape != (len(split_rows), len(t)) or high.shape != low.shape:
        raise ValueError(
            f"low {low.shape}, high {high.shape}: expected ({len(split_rows)}, {len(t)}), one per split row"
        )
    if any(not 0 <= r < n_ch for r in split_rows):
        raise ValueError(f"split_rows = {tuple(split_rows)} is out of range; allowed: 0 .. {n_ch - 1}")
    if periods_s is not None and len(periods_s) != n_ch:
        raise ValueError(f"periods_s has {len(periods_s)} entries; expected one per row of raw ({n_ch})")
    if cutoff_rad_s is not None and not (np.isfinite(cutoff_rad_s) and cutoff_rad_s > 0):
        raise ValueError(f"cutoff_rad_s = {cutoff_rad_s!r} rad/s must be positive")
    n_rows = n_ch + len(split_rows)
    if axes is None:
        _, axes = plt.subplots(n_rows, 1, figsize=(9, 1.75 * n_rows + 0.5), sharex=True, layout="constrained")
    axes = np.atleast_1d(axes)
    if len(axes) != n_rows:
        raise ValueError(
            f"axes has {len(axes)} axes; expected {n_rows} ({n_ch} held streams, {len(split_rows)} splits)"
        )
    for c in range(n_ch):
        p = None if periods_s is None else float(periods_s[c])
        title = labels[c] if p is None else f"{labels[c]}: held every {p * 1e3:.0f} ms"
        # hold boundaries only where they are few enough to read (>= 100 ms apart)
        held_inputs(t, raw[c], held[c], labels[c], period_s=p if p and p >= 0.1 else None, ax=axes[c], title=title)
    for i, r in enumerate(split_rows):
        ax = axes[n_ch + i]
        at = "" if cutoff_rad_s is None else f" at g_LOW = {cutoff_rad_s:.2f} rad/s"
        band_split_view(t, raw[r], low[i], high[i], title=f"{labels[r]}: MD's band split{at}", ax=ax)
        ax.set_ylabel(labels[r])
        ax.title.set_fontsize(9)
    for ax in axes[:-1]:
        ax.set_xlabel("")
    axes[-1].set_xlabel("time [s]")
    return axes


def ink_against_letter(ink_xy_mm: np.ndarray, strokes_mm: np.ndarray, ax=None, title: str | None = None):
    """Ink (K, 2) on the sheet with the letter's strokes (S, 2, 2) dashed over it, both in paper mm."""
    strokes = np.asarray(strokes_mm, dtype=float)
    if strokes.ndim != 3 or strokes.shape[1:] != (2, 2):
        raise ValueError(f"strokes_mm has shape {strokes.shape}; expected (S, 2, 2) in mm")
    ax = ink(np.asarray(ink_xy_mm, dtype=float).reshape(-1, 2), ax=ax, title=title)
    for i, (a, b) in enumerate(strokes):
        ax.plot([a[0], b[0]], [a[1], b[1]], "--", color="tab:red", lw=0.9, label="the letter" if i == 0 else None)
    ax.legend(fontsize=7, loc="lower right")
    return ax


def sweep_heatmap(
    theta_periods_s,
    tau_periods_s,
    f1,
    f1_seeds=None,
    ax=None,
    success_f1: float = SUCCESS_F1,
    units: tuple[str, str] = ("training seeds", "seeds"),
):
    """Mean F1 per (θ hold, τ hold) cell of a sampling-period sweep (``sweep.load_sweep``).

    theta_periods_s (n_theta,) [s]: rows; tau_periods_s (n_tau,) [s]: columns; f1 (n_theta, n_tau)
    in [0, 1], NaN where a cell has not run yet (drawn grey, marked "–"). f1_seeds
    (n_theta, n_tau, n_seeds), optional: the per-seed means; with two or more seeds each cell
    also shows the spread over seeds and how many seeds reach ``success_f1``. Cells whose mean
    F1 >= ``success_f1`` are boxed. ``units``: what one entry of the last axis of ``f1_seeds`` is, for
    the title and for the cells (a sweep's seed may be an ensemble of trainings). Axes in ms, a colour
    bar beside. Returns the axes.
    """
    theta = np.asarray(theta_periods_s, dtype=float)
    tau = np.asarray(tau_periods_s, dtype=float)
    f1 = np.asarray(f1, dtype=float)
    seeds = None if f1_seeds is None else np.asarray(f1_seeds, dtype=float)
    if seeds is not None and (seeds.ndim != 3 or seeds.shape[:2] != f1.shape):
        raise ValueError(f"f1_seeds has shape {seeds.shape}; expected (n_theta, n_tau, n_seeds) with {f1.shape} first")
    if theta.ndim != 1 or tau.ndim != 1 or not len(theta) or not len(tau):
        raise ValueError(
            f"theta_periods_s {theta.shape} and tau_periods_s {tau.shape} must be non-empty 1-D arrays in s"
        )
    if f1.shape != (len(theta), len(tau)):
        raise ValueError(f"f1 has shape {f1.shape}; expected (n_theta, n_tau) = ({len(theta)}, {len(tau)})")
    if not (np.isfinite(theta).all() and np.isfinite(tau).all() and (theta > 0).all() and (tau > 0).all()):
        raise ValueError(f"periods must be positive and finite [s]; got theta {theta} and tau {tau}")
    done = f1[np.isfinite(f1)]
    if np.isinf(f1).any() or ((done < 0) | (done > 1)).any():
        raise ValueError(f"f1 holds values outside [0, 1] (NaN is allowed for cells not run): {f1}")
    if not (np.isfinite(success_f1) and 0.0 <= success_f1 <= 1.0):
        raise ValueError(f"success_f1 = {success_f1!r} is out of range; allowed: [0, 1]")
    if len(units) != 2 or not all(isinstance(u, str) and u for u in units):
        raise ValueError(f"units = {units!r}: expected two names, for the title and for the cells")
    over = f" over {seeds.shape[2]} {units[0]}" if seeds is not None and seeds.shape[2] > 1 else ""
    ax = axes_or_new(ax, ((1.1 if not over else 1.7) * len(tau) + 3, 0.8 * len(theta) + 1.8))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.88")
    im = ax.imshow(np.ma.masked_invalid(f1), cmap=cmap, vmin=0.0, vmax=1.0, origin="lower", aspect="auto")
    for i in range(len(theta)):
        for j in range(len(tau)):
            v = f1[i, j]
            text, color = ("–", "0.3") if np.isnan(v) else (f"{v:.2f}", "k" if v > 0.6 else "w")
            if seeds is not None and seeds.shape[2] > 1 and not np.isnan(v):
                ok = int((seeds[i, j] >= success_f1).sum())
                text += f" ± {np.std(seeds[i, j]):.2f}\n{ok}/{seeds.shape[2]} {units[1]} ≥ {success_f1:g}"
            ax.text(j, i, text, ha="center", va="center", fontsize=8 if "\n" in text else 9, color=color)
            if v >= success_f1:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="tab:red", lw=2))
    ax.set_xticks(np.arange(len(tau)), [f"{p * 1e3:.0f}" for p in tau])
    ax.set_yticks(np.arange(len(theta)), [f"{p * 1e3:.0f}" for p in theta])
    ax.set_xlabel(r"$\tau^{res}$ hold period [ms]")
    ax.set_ylabel(r"$\theta$, $\dot\theta$ hold period [ms]")
    n_left = int(np.isnan(f1).sum())
    left = f" ({n_left} of {f1.size} cells still to run)" if n_left else ""
    ax.set_title(f"mean F1 writing alone{over}; boxed: F1 >= {success_f1:g}{left}", fontsize=9)
    bar = ax.figure.colorbar(im, ax=ax)
    bar.set_label("mean F1")
    bar.ax.axhline(success_f1, color="tab:red", lw=1.5)
    return ax


def sweep_success_beside(recipes: dict, ax=None):
    """Letters that succeed per sweep cell under several recipes, side by side.

    recipes: {label: ``studies.every_seed.sweep_rows`` of that recipe's sweep}; the cells drawn are
    those every recipe has. Each bar is a cell's pooled share with its Wilson 95 % interval; the
    dots are the share of each seed (a seed: one training, or one ensemble). Returns the axes."""
    if not recipes:
        raise ValueError("recipes is empty: give {label: sweep_rows(...)} for at least one sweep")
    by_cell = [{r["periods_s"]: r for r in rows} for rows in recipes.values()]
    cells = [c for c in by_cell[0] if all(c in b for b in by_cell[1:])]
    if not cells:
        raise ValueError("the recipes' sweeps have no cell in common")
    ax = axes_or_new(ax, (1.6 * len(cells) * len(recipes) + 2, 3.6))
    width = 0.8 / len(recipes)
    for k, (label, rows) in enumerate(zip(recipes, by_cell, strict=True)):
        x = np.arange(len(cells)) + (k - (len(recipes) - 1) / 2) * width
        rates = np.array([rows[c]["pooled"].rate for c in cells])
        err = np.array(
            [
                [rows[c]["pooled"].rate - rows[c]["pooled"].lo, rows[c]["pooled"].hi - rows[c]["pooled"].rate]
                for c in cells
            ]
        ).T
        ax.bar(x, rates, width * 0.9, yerr=err, capsize=3, label=label, alpha=0.8)
        for xi, c in zip(x, cells, strict=True):
            seeds = rows[c]["per_seed"]
            ax.plot(np.full(len(seeds), xi), seeds, "o", ms=3, color="k", alpha=0.6, zorder=3)
    ax.set_xticks(np.arange(len(cells)), [f"θ {th * 1e3:.0f} / τ {tau * 1e3:.0f} ms" for th, tau in cells])
    heights = ", ".join(f"{h:g}" for h in next(iter(by_cell[0].values()))["heights"])
    ax.set_ylabel(f"letters that succeed\n({heights} mm pooled)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8, title="bars: Wilson 95 %; dots: each seed", title_fontsize=8)
    return ax
