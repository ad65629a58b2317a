"""Training seeds side by side (notebook 05): a writing seed's letter against a failing one's, and
what the one-step loss says about them."""

from __future__ import annotations

import numpy as np

from lettersim.params import LETTER_S
from lettersim.plotting.common import axes_or_new
from lettersim.plotting.world import ink

__all__ = ["ink_in_time", "loss_vs_success"]

STROKES = ("1 left leg", "2 right leg", "3 crossbar")


def ink_in_time(trial, score, letter: int = 0, letter_s: float = LETTER_S, ax=None, title: str | None = None):
    """One letter's ink coloured by when it was laid (dark: early), with its strokes' coverage.

    trial: a ``Trial`` (``ink_xy_mm``, ``ink_t_s``); score: its ``TrialScore`` (per-letter
    ``stroke_coverage``); letter: which 15 s letter of the run."""
    t0, t1 = letter * letter_s, (letter + 1) * letter_s
    keep = (trial.ink_t_s >= t0) & (trial.ink_t_s < t1)
    ax = ink(np.zeros((0, 2)), ax=ax)
    xy = trial.ink_xy_mm[keep]
    if len(xy):
        dots = ax.scatter(xy[:, 0], xy[:, 1], c=trial.ink_t_s[keep] - t0, s=2, cmap="viridis", vmin=0, vmax=letter_s)
        ax.figure.colorbar(dots, ax=ax, label="time in the letter [s]", shrink=0.8)
    cov = score.letters[letter]["stroke_coverage"]
    lines = ", ".join(f"{name} {c:.0%}" for name, c in zip(STROKES, cov, strict=True))
    ax.set_title((title + "\n" if title else "") + f"covered: {lines}", fontsize=8)
    return ax


def loss_vs_success(rows: list[dict], ax=None, key: str = "val_loss", label: str = "final validation loss"):
    """Each training seed (``studies.seeds.seed_table`` rows) at its one-step figure (x) and its
    share of letters that succeed at 10-70 mm (y), one colour per model."""
    ax = axes_or_new(ax, (6, 4))
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = [r for r in rows if r["model"] == model]
        ax.plot([r[key] for r in mine], [r["success"] for r in mine], "o", ms=7, label=model.upper())
        for r in mine:
            ax.annotate(str(r["seed"]), (r[key], r["success"]), xytext=(4, 3), textcoords="offset points", fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel(label)
    ax.set_ylabel("letters that succeed, 10-70 mm")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(title="seed number beside each dot", fontsize=8)
    return ax
