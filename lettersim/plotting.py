"""Every figure of lettersim. Each function takes ``ax=None`` and returns the axes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = [
    "band_split_view",
    "energy_bars",
    "image",
    "ink",
    "ink_vs_plan",
    "letters_overlay",
    "params_vs_table",
    "spectra",
    "sync_traces",
    "torque_traces",
    "workspace_ranges",
]


def _axes(ax, figsize=(6, 4)):
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def image(img: np.ndarray, title: str | None = None, ax=None):
    """Show a rendered RGB picture without axes."""
    ax = _axes(ax, (6, 4.5))
    ax.imshow(img)
    ax.set_axis_off()
    if title:
        ax.set_title(title)
    return ax


def workspace_ranges(ws, ax=None):
    """Range of each joint angle needed to cover the sheet, against paper height, with limits."""
    ax = _axes(ax, (7, 4))
    colors = ["tab:blue", "tab:orange", "tab:green"]
    for j in range(3):
        th = np.where(ws.reachable[..., None], ws.theta_rad, np.nan)[..., j]
        lo, hi = np.nanmin(th, axis=1), np.nanmax(th, axis=1)
        ax.fill_between(ws.heights_mm, lo, hi, color=colors[j], alpha=0.35, label=rf"$\theta_{j + 1}$ over the sheet")
        ax.axhline(ws.params.theta_min_rad[j], color=colors[j], ls="--", lw=0.8)
        ax.axhline(ws.params.theta_max_rad[j], color=colors[j], ls="--", lw=0.8)
    ax.set_xlabel("paper height [mm]")
    ax.set_ylabel("joint angle [rad]")
    ax.set_title("Angles needed to write anywhere on the sheet (dashed: joint limits)")
    ax.legend(loc="upper left", fontsize=8)
    return ax


def params_vs_table(rows: dict[str, tuple[float, float]], ax=None, title: str = "Model vs Table II"):
    """Bar chart of ratios model / paper for each parameter name: {name: (model, paper)}."""
    ax = _axes(ax, (7, 3.5))
    names = list(rows)
    ratio = [rows[n][0] / rows[n][1] for n in names]
    ax.bar(names, ratio, color=["tab:blue" if abs(r - 1) <= 0.2 else "tab:red" for r in ratio])
    ax.axhspan(0.8, 1.2, color="0.9", zorder=0, label="within 20% of Table II")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_ylim(0.5, 1.5)
    ax.set_ylabel("model / paper")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    ax.tick_params(axis="x", rotation=45)
    return ax


def ink_vs_plan(demo, ax=None, title: str | None = None):
    """The ink a demonstration left (blue) over the strokes the operator planned (red)."""
    ax = ink(demo.ink_xy_mm, ax=ax, title=title or f"paper at {demo.paper_height_mm:.0f} mm")
    for (x0, y0), (x1, y1) in demo.reference_strokes_mm:
        ax.plot([x0, x1], [y0, y1], color="tab:red", lw=0.8, alpha=0.8)
    return ax


def _contact_shading(ax, demo) -> None:
    # 20 ms average: the sliding pen micro-bounces, which would stripe the shading
    c = np.convolve(demo.f_contact_n, np.ones(20) / 20, mode="same") > 0.05
    ax.fill_between(demo.t_s, 0, 1, where=c, color="0.9", transform=ax.get_xaxis_transform(), lw=0)


def sync_traces(demo, axes=None):
    """theta_m and theta_s per joint against time (grey: pen on the paper)."""
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    for j, ax in enumerate(axes):
        _contact_shading(ax, demo)
        ax.plot(demo.t_s, demo.theta_m[:, j], label=r"$\theta_m$", lw=1.2)
        ax.plot(demo.t_s, demo.theta_s[:, j], "--", label=r"$\theta_s$", lw=1.2)
        ax.set_ylabel(rf"$\theta_{j + 1}$ [rad]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return axes


def torque_traces(demo, axes=None):
    """tau_res_m against -tau_res_s per joint (action and reaction), grey: pen on the paper."""
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    for j, ax in enumerate(axes):
        _contact_shading(ax, demo)
        ax.plot(demo.t_s, demo.tau_res_m[:, j], label=r"$\tau^{res}_m$", lw=1.0)
        ax.plot(demo.t_s, -demo.tau_res_s[:, j], "--", label=r"$-\tau^{res}_s$", lw=1.0)
        ax.set_ylabel(rf"$\tau_{j + 1}$ [N m]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return axes


def ink(ink_xy_mm: np.ndarray, half_mm: float = 45.0, ax=None, title: str | None = None, **style):
    """Ink on the 90 mm sheet, in paper coordinates [mm]."""
    ax = _axes(ax, (4, 4))
    ax.add_patch(plt.Rectangle((-half_mm, -half_mm), 2 * half_mm, 2 * half_mm, fc="0.98", ec="0.6"))
    if len(ink_xy_mm):
        ax.plot(ink_xy_mm[:, 0], ink_xy_mm[:, 1], ".", ms=1.5, color=style.pop("color", "navy"), **style)
    ax.set_xlim(-half_mm - 3, half_mm + 3)
    ax.set_ylim(-half_mm - 3, half_mm + 3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    if title:
        ax.set_title(title)
    return ax


def letters_overlay(dataset, heights_mm=None, axes=None):
    """All letters of a dataset overlaid on the sheet, one panel per height (the paper's Fig. 10)."""
    heights = sorted(set(dataset.heights_mm.tolist())) if heights_mm is None else list(heights_mm)
    if axes is None:
        _, axes = plt.subplots(1, len(heights), figsize=(4 * len(heights), 4), squeeze=False)
        axes = axes[0]
    for ax, h in zip(axes, heights, strict=True):
        demos = dataset.at_height(h)
        ink(np.zeros((0, 2)), ax=ax, title=f"{h:.0f} mm: {len(demos)} letters")
        for d in demos:
            xy = d.ink_xy_mm
            ax.plot(xy[:, 0], xy[:, 1], ".", ms=0.8, alpha=0.5)
    return axes


def spectra(spec_theta, spec_dtheta, spec_tau, joint: int = 0, cutoff_rad_s: float | None = None, axes=None):
    """Fig. 5: PSD of theta, dtheta and tau of one joint, with the LPF_LOW cut-off marked."""
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(13, 3.5))
    for ax, spec, name, unit in zip(
        axes,
        (spec_theta, spec_dtheta, spec_tau),
        (r"$\theta$", r"$\dot\theta$", r"$\tau$"),
        ("rad", "rad/s", "N m"),
        strict=True,
    ):
        w = spec.omega_rad_s
        ax.loglog(w[1:], spec.power[joint, 1:], lw=1.2)
        if cutoff_rad_s:
            ax.axvline(cutoff_rad_s, color="tab:red", ls="--", lw=1, label=f"{cutoff_rad_s:.2f} rad/s")
            ax.legend(fontsize=8, loc="lower left")
        ax.set_xlabel("angular frequency [rad/s]")
        ax.set_ylabel(f"PSD [{unit}$^2$/(rad/s)]")
        ax.set_title(f"spectrum of {name}$_{joint + 1}$")
    return axes


def energy_bars(table: dict, cutoff_rad_s: float, ax=None):
    """Share of energy below the cut-off: {signal name: (3,) per joint}."""
    ax = _axes(ax, (7, 3.5))
    names = list(table)
    width = 0.25
    for j in range(3):
        ax.bar(np.arange(len(names)) + (j - 1) * width, [table[n][j] for n in names], width, label=f"joint {j + 1}")
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(f"energy below {cutoff_rad_s:.2f} rad/s")
    ax.legend(fontsize=8, loc="lower right")
    return ax


def band_split_view(t_s, x, low, high, title: str = "", ax=None):
    """A signal, its low band and its high band (which sum back to the signal)."""
    ax = _axes(ax, (9, 3.5))
    ax.plot(t_s, x, color="0.6", lw=2.5, label="signal")
    ax.plot(t_s, low, color="tab:blue", lw=1.2, label="low band")
    ax.plot(t_s, high, color="tab:orange", lw=1.0, label="high band")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title)
    return ax
