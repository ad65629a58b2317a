"""the protocol on the page (notebook 06): success with Wilson intervals, the claims' verdicts."""

from __future__ import annotations

import textwrap

import numpy as np

from lettersim.params import TRAINED_HEIGHTS_MM
from lettersim.plotting.common import axes_or_new

__all__ = ["claims_table", "conditions_success", "extrapolation", "protocol_success"]

VERDICT_COLOURS = {"reproduced": "#c7e9c0", "partly": "#fdd0a2", "not reproduced": "#fcbba1"}


def protocol_success(protocol: dict, ax=None, trained_mm=TRAINED_HEIGHTS_MM, writes: float = 0.8):
    """Each model's pooled success rate against paper height, with its Wilson 95 % interval (bars)
    and each training seed's rate (dots), from ``ProtocolResult.to_dict()`` (``results/claims.json``'s
    ``protocol``). Grey bands: the trained heights; dashed: the "writes" line."""
    models = protocol.get("models") if isinstance(protocol, dict) else None
    if not models:
        raise ValueError("protocol has no models: expected ProtocolResult.to_dict() (claims.json's 'protocol')")
    ax = axes_or_new(ax, (7.5, 3.8))
    for i, h in enumerate(trained_mm):
        ax.axvspan(h - 2.5, h + 2.5, color="0.9", zorder=0, label="trained heights" if i == 0 else None)
    offsets = np.linspace(-1.5, 1.5, len(models))
    for off, (name, rows) in zip(offsets, models.items(), strict=True):
        hs = np.array(sorted(float(h) for h in rows))
        rec = [rows[f"{h:g}"] for h in hs]
        rate = np.array([r["rate"] for r in rec])
        lo = np.array([r["wilson95"][0] for r in rec])
        hi = np.array([r["wilson95"][1] for r in rec])
        line = ax.errorbar(hs + off, rate, yerr=[rate - lo, hi - rate], fmt="o-", capsize=3, label=name.upper())
        for h, r in zip(hs, rec, strict=True):
            seeds = [p["rate"] for p in r["per_training_seed"]]
            ax.plot(np.full(len(seeds), h + off), seeds, ".", color=line[0].get_color(), alpha=0.35, ms=5)
    ax.axhline(writes, ls="--", color="0.4", lw=1, label=f"writes ({writes:.0%})")
    n = protocol.get("n_training_seeds", {})
    seeds = ", ".join(f"{m} {k}" for m, k in n.items())
    ax.set(xlabel="paper height [mm]", ylabel="letters that succeed", ylim=(-0.04, 1.04))
    ax.set_title(f"Success over training seeds ({seeds}), Wilson 95 % bars, dots per seed", fontsize=10)
    ax.legend(fontsize=8, ncol=2, loc="lower left")
    return ax


def claims_table(claims: list[dict], ax=None, width: int = 70):
    """The paper's claims, one row each: id, the claim, the measured figure, the verdict (coloured)."""
    if not claims:
        raise ValueError("claims is empty: expected claims.json's 'claims' list")
    rows = [[c["id"], textwrap.fill(c["claim"], 40), textwrap.fill(c["measured"], width), c["verdict"]] for c in claims]
    lines = [1] + [max(str(t).count("\n") + 1 for t in row) for row in rows]  # header, then each row
    ax = axes_or_new(ax, (13, 0.3 + 0.2 * sum(lines)))
    ax.axis("off")
    table = ax.table(
        cellText=rows,
        colLabels=["", "claim (paper)", "measured", "verdict"],
        cellLoc="left",
        colWidths=[0.04, 0.3, 0.52, 0.12],
        bbox=[0, 0, 1, 1],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    for (r, c), cell in table.get_celld().items():
        cell.set_height(lines[r] / sum(lines))
        if r > 0 and c == 3:
            cell.set_facecolor(VERDICT_COLOURS.get(rows[r - 1][3], "white"))
    return ax


def conditions_success(table: dict, axes=None):
    """The conditions on one page: a panel per condition (columns) and input noise (rows), each model's
    success against height with Wilson 95 % bars and dots per training seed (``protocol_success``),
    from ``conditions.json``. Returns the axes, (n_noises, n_conditions)."""
    import matplotlib.pyplot as plt

    success = table.get("success") if isinstance(table, dict) else None
    if not success:
        raise ValueError("table has no success: expected conditions.json (run_conditions' result)")
    names, noises = list(success), [f"{n:g}" for n in table["noises"]]
    if axes is None:
        _, axes = plt.subplots(len(noises), len(names), figsize=(3.6 * len(names), 3.0 * len(noises)), squeeze=False)
        axes[0, 0].figure.set_layout_engine("constrained")
    for j, name in enumerate(names):
        for i, noise in enumerate(noises):
            ax = axes[i, j]
            protocol_success({"models": success[name][noise]}, ax)
            ax.set_title(f"{name}, input noise {noise}", fontsize=9)
            if (i, j) != (0, 0):
                ax.get_legend().remove()
            else:  # above the data, which lie low where a model fails
                ax.legend(fontsize=7, ncol=2, loc="upper right")
            if i < len(noises) - 1:
                ax.set_xlabel("")
            if j > 0:
                ax.set_ylabel("")
    return axes


def extrapolation(extrap: dict, conditions: dict | None = None, axes=None, writes: float = 0.8):
    """The extrapolation goal: left, per condition the share of the operator's letter whose slave angles lie
    outside the training demonstrations' range against paper height (``extrapolation.json``); right,
    with ``conditions.json``, each model's success at every height, condition and noise against that
    share (a dot each). Returns the axes (2,)."""
    import matplotlib.pyplot as plt

    per = extrap.get("conditions") if isinstance(extrap, dict) else None
    if not per:
        raise ValueError("extrap has no conditions: expected extrapolation.json (measure_extrapolation's result)")
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    left, right = axes
    for i, h in enumerate(TRAINED_HEIGHTS_MM):
        left.axvspan(h - 2.5, h + 2.5, color="0.9", zorder=0, label="trained heights" if i == 0 else None)
    for name, c in per.items():
        hs = sorted(float(h) for h in c["heights"])
        left.plot(hs, [c["heights"][f"{h:g}"]["outside"] for h in hs], "o-", ms=3, label=name)
    left.set(xlabel="paper height [mm]", ylabel="letter outside the trained poses", ylim=(-0.03, 1.03))
    left.legend(fontsize=7)
    success = (conditions or {}).get("success", {})
    for j, model in enumerate(conditions["models"] if success else ()):
        xs, ys = [], []
        for name in per:
            for by_model in success.get(name, {}).values():
                for h, row in by_model[model].items():
                    if h in per[name]["heights"]:
                        xs.append(per[name]["heights"][h]["outside"])
                        ys.append(row["rate"])
        right.scatter(xs, ys, s=12, alpha=0.6, color=f"C{j}", label=model.upper())
    right.axhline(writes, color="0.4", ls="--", lw=1, label=f"writes ({writes:.0%})")
    right.set(xlabel="letter outside the trained poses", ylabel="letters that succeed", ylim=(-0.03, 1.03))
    right.legend(fontsize=7)
    if not success:
        right.set_title("no conditions.json: success not shown", fontsize=9)
    return axes
