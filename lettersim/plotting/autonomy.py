"""Writing alone (notebook 06): the ink grid, the F1 sweep, the height change, envelopes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lettersim.params import MODEL_PERIOD_S, SUCCESS_F1, TRAINED_HEIGHTS_MM
from lettersim.plotting.common import axes_or_new, check_joint, height_title, pen_shading, two_axes
from lettersim.plotting.world import ink

__all__ = ["closed_loop_envelope", "height_change", "ink_grid", "sweep_f1"]


def ink_grid(trials: dict[str, list], heights_mm=None, seed: int = 0, axes=None, trained_mm=TRAINED_HEIGHTS_MM):
    """Figs. 8 and 10: the ink of each model (row) at each paper height (column) over the letter.

    trials: {model name: [Trial, ...]}; the ``seed``-th trial (in list order) of each model and
    height is drawn, ink (K, 2) [mm] in navy over its reference strokes in grey, on the 90 mm
    sheet. heights_mm: the columns (default: every height found). Returns the (rows, columns)
    axes.
    """
    if not trials:
        raise ValueError("trials is empty; expected {model name: [Trial, ...]} with at least one model")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} must be an integer >= 0 (the index among a model's trials at a height)")
    found = sorted({float(t.paper_height_mm) for ts in trials.values() for t in ts})
    heights = found if heights_mm is None else [float(h) for h in np.atleast_1d(heights_mm)]
    if not heights:
        raise ValueError("no paper heights: every model's trial list is empty and heights_mm is None")
    shape = (len(trials), len(heights))
    if axes is None:
        _, axes = plt.subplots(*shape, figsize=(2.6 * shape[1], 2.7 * shape[0]), squeeze=False)
    axes = np.asarray(axes)
    if axes.size != shape[0] * shape[1]:
        raise ValueError(f"axes has {axes.size} axes; expected {shape[0]} x {shape[1]} (models x heights)")
    axes = axes.reshape(shape)
    for r, (name, ts) in enumerate(trials.items()):
        for c, h in enumerate(heights):
            ax = axes[r, c]
            at = [t for t in ts if abs(float(t.paper_height_mm) - h) < 1e-6]
            ink(np.zeros((0, 2)), ax=ax)
            if seed < len(at):
                for (x0, y0), (x1, y1) in np.asarray(at[seed].reference_strokes_mm):
                    ax.plot([x0, x1], [y0, y1], color="0.78", lw=3, solid_capstyle="round", zorder=1.5)
                xy = np.asarray(at[seed].ink_xy_mm).reshape(-1, 2)
                ax.plot(xy[:, 0], xy[:, 1], ".", ms=1.2, color="navy", zorder=2)
            else:
                ax.text(0, 0, "no trial", ha="center", va="center", color="0.5", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_xlabel("x [mm]" if r == shape[0] - 1 else "")
            ax.set_ylabel(f"{name}\ny [mm]" if c == 0 else "")
            if r == 0:
                ax.set_title(height_title(h, trained_mm), fontsize=9)
    return axes


def sweep_f1(summaries: dict[str, dict], success_f1: float = SUCCESS_F1, ax=None, trained_mm=TRAINED_HEIGHTS_MM):
    """F1 mean +- std against paper height per model, from ``experiments.summarise`` outputs.

    summaries: {model name: {"10": {"f1_mean": ..., "f1_std": ...}, ...}}. Grey bands: the
    trained heights; dashed: the success threshold ``success_f1``.
    """
    if not summaries:
        raise ValueError("summaries is empty; expected {model name: experiments.summarise(scores)}")
    if not (np.isfinite(success_f1) and 0.0 <= success_f1 <= 1.0):
        raise ValueError(f"success_f1 = {success_f1!r} is out of range; allowed: [0, 1]")
    ax = axes_or_new(ax, (7, 3.6))
    for i, h in enumerate(trained_mm):
        ax.axvspan(h - 2.5, h + 2.5, color="0.9", zorder=0, label="trained heights" if i == 0 else None)
    for name, summary in summaries.items():
        if not summary:
            raise ValueError(f"summaries[{name!r}] is empty: no heights to plot")
        try:
            rows = sorted((float(h), row["f1_mean"], row["f1_std"]) for h, row in summary.items())
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(
                f"summaries[{name!r}] must map height strings like '25' to rows with f1_mean and f1_std: {err!r}"
            ) from err
        h, mean, std = np.array(rows).T
        ax.errorbar(h, mean, yerr=std, fmt="o-", ms=4, lw=1.3, capsize=3, label=name)
    ax.axhline(success_f1, color="k", ls="--", lw=0.9, label=f"success: F1 >= {success_f1:g}")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("paper height [mm]")
    ax.set_ylabel("F1 of the letter (mean +- std)")
    ax.legend(fontsize=8, loc="best")
    return ax


def height_change(
    trial,
    change_t_s: float | None = None,
    joint: int = 1,
    window_s=(5.0, 5.0),
    axes=None,
    *,
    unmoved=None,
    compare_s: tuple[float, float] | None = None,
    seed: int = 0,
):
    """Fig. 11: the slave's theta [rad] and tau_res [N m] of one joint around a sudden height change.

    trial: an ``experiments.HeightChange`` (its run number ``seed``, the same run unmoved, the
    change time and the compared window are taken from it), or a ``Trial`` (20 ms logs, slave
    (T, 9)) with change_t_s, when the paper moved [s], and optionally ``unmoved`` (the same run
    without the move) and ``compare_s`` (start, end) [s]. window_s: (before, after) the change
    [s]; joint: 0-based (1 is theta_2). Grey: the moved run's pen on the paper; orange: the
    compared window, darker where both pens are on the paper (the ticks the difference is
    measured over). Overlaying the unmoved run shows what the change alone did: a pen lifting
    changes the torque in both runs alike. Returns the two axes.
    """
    check_joint(joint)
    title = f"$\\theta_{joint + 1}$ and $\\tau^{{res}}_{joint + 1}$ around the height change"
    if hasattr(trial, "moved") and hasattr(trial, "unmoved"):  # an experiments.HeightChange
        result = trial
        if not 0 <= seed < len(result.moved):
            raise ValueError(f"seed = {seed!r} is out of range; allowed: 0 .. {len(result.moved) - 1}")
        trial, unmoved = result.moved[seed], result.unmoved[seed]
        change_t_s = result.at_s if change_t_s is None else change_t_s
        compare_s = (result.at_s, result.at_s + result.window_s) if compare_s is None else compare_s
        title = f"paper {result.from_mm:g} → {result.to_mm:g} mm at {result.at_s:g} s: " + title
    if change_t_s is None:
        raise ValueError("change_t_s: give when the paper moved [s] (or pass an experiments.HeightChange)")
    before, after = (float(w) for w in window_s)
    if not (before >= 0 and after >= 0 and before + after > 0):
        raise ValueError(f"window_s = {tuple(window_s)!r} s: both must be >= 0 and not both 0")
    t = np.asarray(trial.t_s)
    if not (np.isfinite(change_t_s) and t[0] <= change_t_s <= t[-1]):
        raise ValueError(f"change_t_s = {change_t_s!r} s is out of range; allowed: [{t[0]:g}, {t[-1]:g}] s")
    if unmoved is not None and np.shape(unmoved.slave) != np.shape(trial.slave):
        raise ValueError(f"unmoved.slave has shape {np.shape(unmoved.slave)}; the run's is {np.shape(trial.slave)}")
    keep = (t >= change_t_s - before) & (t <= change_t_s + after)
    axes = two_axes(axes)
    slave = np.asarray(trial.slave)
    f_moved = np.asarray(trial.contact_force_n)
    for ax, col, label in zip(
        axes, (joint, 6 + joint), (rf"$\theta_{joint + 1}$ [rad]", rf"$\tau^{{res}}_{joint + 1}$ [N m]"), strict=True
    ):
        pen_shading(ax, t[keep], f_moved[keep])
        ax.plot(t[keep], slave[keep, col], color="tab:blue", lw=1.2, label="paper moved")
        ax.axvline(change_t_s, color="tab:red", ls="--", lw=1, label=f"height change at {change_t_s:g} s")
        if unmoved is not None:
            ax.plot(t[keep], np.asarray(unmoved.slave)[keep, col], color="0.35", ls=":", lw=1.4, label="unmoved run")
        if compare_s is not None:
            lo, hi = (float(c) for c in compare_s)
            ax.axvspan(lo, hi, color="tab:orange", alpha=0.08, lw=0, zorder=0)
            if unmoved is not None:
                both = keep & (t >= lo) & (t < hi) & (f_moved > 0.3) & (np.asarray(unmoved.contact_force_n) > 0.3)
                ax.fill_between(
                    t[keep], 0, 1, where=both[keep], color="tab:orange", alpha=0.3, lw=0,
                    transform=ax.get_xaxis_transform(), zorder=0, label="compared: both pens on the paper",
                )  # fmt: skip
        ax.set_ylabel(label)
    axes[0].set_title(title + " (grey: pen on the paper)", fontsize=9)
    axes[0].legend(fontsize=7, loc="best", ncol=2)
    axes[-1].set_xlabel("time $t$ [s]")
    return axes


def closed_loop_envelope(trial, demos, joint: int = 1, axes=None):
    """The closed loop's slave theta [rad] and tau_res [N m] of one joint in the demonstrations' band.

    demos: Demos at the trial's period (20 ms), theta_s and tau_res_s (T, 3); grey band: their
    min-max over the first T samples (T: the shortest demo), dashed: their mean. The trial is
    drawn over the same T samples. Returns the two axes.
    """
    check_joint(joint)
    demos = list(demos)
    if not demos:
        raise ValueError("demos is empty; expected at least one demonstration")
    t_trial = np.asarray(trial.t_s)
    dt = float(t_trial[1] - t_trial[0]) if len(t_trial) > 1 else MODEL_PERIOD_S
    for i, d in enumerate(demos):
        period = getattr(d, "period_s", None)
        if period is not None and abs(period - dt) > 1e-9:
            raise ValueError(
                f"demos[{i}].period_s = {period!r} s, the trial's period is {dt:g} s: resample the demos to it"
            )
    n = min(len(d.theta_s) for d in demos)
    t = t_trial[0] + np.arange(n) * dt
    k = min(n, len(t_trial))
    axes = two_axes(axes)
    slave = np.asarray(trial.slave)
    for ax, field, col, label in zip(
        axes,
        ("theta_s", "tau_res_s"),
        (joint, 6 + joint),
        (rf"$\theta_{joint + 1}$ [rad]", rf"$\tau^{{res}}_{joint + 1}$ [N m]"),
        strict=True,
    ):
        x = np.stack([np.asarray(getattr(d, field))[:n, joint] for d in demos])  # (D, T)
        ax.fill_between(t, x.min(axis=0), x.max(axis=0), color="0.85", lw=0, label=f"{len(demos)} demos: min-max")
        ax.plot(t, x.mean(axis=0), color="0.35", ls="--", lw=1, label="demos: mean")
        ax.plot(t_trial[:k], slave[:k, col], color="tab:red", lw=1.1, label="closed loop")
        ax.set_ylabel(label)
    axes[0].set_title(f"θ{joint + 1}: closed loop against the demonstrations", fontsize=9)
    axes[0].legend(fontsize=8, loc="upper right", ncol=3)
    axes[-1].set_xlabel("time [s]")
    return axes
