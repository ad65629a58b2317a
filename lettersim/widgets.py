"""ipywidgets panels. Every panel calls library functions and draws with ``plotting``."""

from __future__ import annotations

import numpy as np

from lettersim import plotting
from lettersim.data.preprocess import band_split, g_low_rad_s, resample, subsample

__all__ = ["band_split_explorer"]


def band_split_explorer(demo, channel: str = "theta_s", joint: int = 0):
    """Sliders for the LPF_LOW cut-off and a sampling period over one channel of a demo.

    Top: the signal split into low and high bands at the cut-off (the MD model's inputs).
    Bottom: the signal resampled at the chosen period, with and without anti-aliasing.
    """
    import ipywidgets as w
    import matplotlib.pyplot as plt
    from IPython.display import display

    x = np.asarray(getattr(demo, channel))[:, joint]
    t = demo.t_s
    cutoff = w.FloatLogSlider(value=g_low_rad_s(0.4), base=10, min=-0.5, max=1.8, step=0.02, description="cut-off")
    period = w.IntSlider(value=400, min=20, max=1000, step=20, description="period ms")
    label = w.Label()
    out = w.Output()

    def draw(*_):
        with out:
            out.clear_output(wait=True)
            fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
            low, high = band_split(x, demo.period_s, cutoff.value)
            plotting.band_split_view(t, x, low, high, f"{channel}[{joint + 1}] at {cutoff.value:.2f} rad/s", ax=axes[0])
            p = period.value * 1e-3
            ts = np.arange(0, len(x)) * demo.period_s
            axes[1].plot(ts, x, color="0.7", lw=2.5, label="1 ms")
            aa = resample(x, demo.period_s, p)
            axes[1].step(np.arange(len(aa)) * p, aa, where="post", label=f"{period.value} ms, anti-aliased")
            raw = subsample(x, demo.period_s, p)
            axes[1].step(
                np.arange(len(raw)) * p, raw, where="post", ls="--", label=f"{period.value} ms, every k-th sample"
            )
            axes[1].legend(fontsize=8, loc="upper right")
            axes[1].set_xlabel("time [s]")
            label.value = f"Nyquist of {period.value} ms: {np.pi / p:.2f} rad/s = eq. 10's cut-off for that period"
            plt.show()

    cutoff.observe(draw, "value")
    period.observe(draw, "value")
    draw()
    panel = w.VBox([w.HBox([cutoff, period]), label, out])
    display(panel)
    return panel
