"""Every figure of lettersim. Each function takes ``ax=None`` and returns the axes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["image", "ink", "ink_vs_plan", "params_vs_table", "sync_traces", "torque_traces", "workspace_ranges"]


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
