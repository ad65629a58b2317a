"""Models and training (notebook 05): losses, held inputs, one-step predictions."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lettersim.plotting.common import axes_or_new

__all__ = [
    "held_inputs",
    "loss_curves",
    "low_combination",
    "md_inputs",
    "one_step_predictions",
    "recipe_tradeoff",
    "training_losses",
]


def loss_curves(history, ax=None, label: str | None = None, color=None):
    """Training loss per epoch (thin) and validation loss (markers) of a ``models.History``."""
    ax = axes_or_new(ax, (7, 3.5))
    label = label or history.model
    (line,) = ax.semilogy(history.epochs, history.train_loss, lw=0.6, alpha=0.45, color=color)
    ax.semilogy(
        history.val_epochs, history.val_loss, "o-", ms=2.5, lw=1.3, color=line.get_color(), label=f"{label}: validation"
    )
    line.set_label(f"{label}: training mini-batch")
    ax.set_xlabel("epoch (one mini-batch update)")
    ax.set_ylabel("loss (normalised MSE)")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def held_inputs(t_s, x, held, ylabel: str, period_s: float | None = None, ax=None, title: str | None = None):
    """A signal and what a multi-rate input sees of it (sample-and-hold), hold boundaries dotted."""
    ax = axes_or_new(ax, (9, 2.8))
    ax.plot(t_s, x, color="0.6", lw=2.2, label="slave signal (every 20 ms)")
    ax.step(t_s, held, where="post", color="tab:red", lw=1.1, label="what the network sees")
    if period_s:
        for t in np.arange(t_s[0], t_s[-1] + 1e-9, period_s):
            ax.axvline(t, color="0.85", lw=0.6, ls=":", zorder=0)
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8, loc="upper right")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def md_inputs(t_s, x, low, high, t_low, low_samples, ylabel: str, ax=None, title: str | None = None):
    """MD's view of a signal: the low band (its 400 ms samples: RNN_LOW's input) and the high band."""
    ax = axes_or_new(ax, (9, 3))
    ax.plot(t_s, x, color="0.6", lw=2.2, label="signal")
    ax.plot(t_s, low, color="tab:blue", lw=1.0, label="low band")
    ax.plot(t_low, low_samples, "o", ms=3.5, color="tab:blue", label="low band every 400 ms (RNN_LOW)")
    ax.plot(t_s, high, color="tab:orange", lw=1.0, label="high band every 20 ms (RNN_HIGH)")
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=7, loc="best", ncol=2)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def low_combination(t_s, low, hold, interp, ylabel: str, ax=None):
    """The low band at 20 ms and its reconstructions from 400 ms samples: hold vs interpolation."""
    ax = axes_or_new(ax, (9, 2.8))
    ax.plot(t_s, low, color="0.6", lw=2.2, label="low band")
    ax.plot(t_s, hold, color="tab:red", lw=1.0, label="hold")
    ax.plot(t_s, interp, color="tab:green", lw=1.0, ls="--", label="causal interpolation")
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def one_step_predictions(t_s, target, predictions: dict, joint: int = 1, axes=None, baseline=None):
    """Master's theta, dtheta, tau of one joint against each model's one-step predictions (T, 9).

    ``baseline`` (T, 9), optional: the copy-the-slave prediction (theta_s, dtheta_s, -tau_s at step
    k for the master at k + 1), drawn dashed in black: what every model must beat.
    """
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True, layout="constrained")
    for row, (ax, name, unit) in enumerate(
        zip(axes, (r"\theta", r"\dot\theta", r"\tau"), ("rad", "rad/s", "N m"), strict=True)
    ):
        col = 3 * row + joint
        ax.plot(t_s, target[:, col], color="0.6", lw=2.4, label="master (target)")
        if baseline is not None:
            ax.plot(t_s, baseline[:, col], "k--", lw=0.9, label="copy the slave")
        for label, pred in predictions.items():
            ax.plot(t_s, pred[:, col], lw=0.9, label=label)
        ax.set_ylabel(rf"${name}_{joint + 1}$ [{unit}]")
    n = len(predictions) + 1 + (baseline is not None)
    axes[0].legend(fontsize=8, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=n, frameon=False)
    axes[0].figure.suptitle("one-step (20 ms ahead) predictions of the master", fontsize=10)
    axes[-1].set_xlabel("time [s]")
    return axes


def training_losses(curves: dict, ax=None):
    """Mini-batch losses per update of several training runs, {label: (E,) losses}, on one log axis."""
    ax = axes_or_new(ax, (7, 3.5))
    styles = ["-", "--", ":", "-."]
    for i, (label, loss) in enumerate(curves.items()):
        loss = np.asarray(loss, dtype=float)
        ax.semilogy(np.arange(1, len(loss) + 1), loss, styles[i % len(styles)], lw=1.6 - 0.4 * (i % 2), label=label)
    ax.set_xlabel("epoch (one mini-batch update)")
    ax.set_ylabel("loss (normalised MSE)")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def _short(recipe: dict) -> str:
    names = {
        "epochs": "{} updates",
        "lr": "lr {:g}",
        "lr_schedule": "{}",
        "warmup": "warm-up {}",
        "batch_windows": "{} windows",
        "window_len": "x {}",
    }
    return ", ".join(names.get(k, k + " {}").format(v) for k, v in recipe.items())


def recipe_tradeoff(
    checks: list[dict], samples: list[int], model: str = "plt", shipped_samples: int | None = None, ax=None
):
    """Each candidate recipe's pooled success (Wilson 95 % bars, a dot per training seed)
    against what one training costs (``samples`` per check, millions of samples processed), beside
    the shipped recipe's (grey: its interval as a band, and its point at ``shipped_samples``); the
    labels give each change and the measured seconds per training."""
    if not checks or len(checks) != len(samples):
        raise ValueError(f"checks ({len(checks)}) and samples ({len(samples)}) must be the same non-zero length")
    ax = axes_or_new(ax, (9, 4.5))
    ship = checks[0]["models"][model]["shipped"]
    ax.axhspan(*ship["wilson95"], color="0.9", zorder=0, label=f"shipped recipe: {ship['rate']:.0%}, 95 % interval")
    points = [
        (n / 1e6, c["models"][model]["candidate"], c["models"][model], _short(c["recipe"]))
        for c, n in zip(checks, samples, strict=True)
    ]
    if shipped_samples is not None:
        points.append((shipped_samples / 1e6, ship, None, "shipped"))
    seen: dict = {}
    for x, rate, r, label in points:
        k = seen[round(x)] = seen.get(round(x), -1) + 1
        x += 1.5 * k  # side by side where two recipes cost the same
        colour = "0.45" if r is None else ("tab:green" if r["reaches"] else "tab:red")
        lo, hi = rate["wilson95"]
        ax.errorbar(x, rate["rate"], yerr=[[rate["rate"] - lo], [hi - rate["rate"]]], fmt="o", color=colour, capsize=3)
        ax.plot(np.full(len(rate["per_training_seed"]), x), rate["per_training_seed"], ".", color=colour, alpha=0.4)
        text = label if r is None else f"{label}: {r['mean_training_s']:.0f} s"
        ax.annotate(
            text, (x, rate["rate"]), textcoords="offset points", xytext=(6, 0), fontsize=7, rotation=20, va="bottom"
        )
    ax.plot([], [], "o", color="tab:green", label="reaches the shipped recipe")
    ax.plot([], [], "o", color="tab:red", label="does not")
    ax.set(xlabel="one training's cost [million samples processed]", ylabel="letters that succeed, 10-70 mm")
    ax.set_ylim(-0.04, 1.1)
    ax.set_xlim(0, max(x for x, *_ in points) * 1.25)
    ax.legend(fontsize=8, loc="upper left")
    return ax
