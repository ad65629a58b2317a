"""ipywidgets panels. Every panel calls library functions and draws with ``plotting``.

- ``band_split_explorer``: the LPF_LOW cut-off and a resampling period over one channel.
- ``sampling_period_panel``: the per-group hold periods and g_LOW over one demonstration: what
  CONV, PLT (or anything between) and MD would see of it.
- ``hold_period_slider``: a hold period over a channel's spectrum: what survives below pi / T.
- ``train_and_try``: train a multi-rate LSTM with chosen hold periods, then let it write alone (the
  paper's recipe, or the every-seed recipe's three clock trainings as one).

Panels are ``ipywidgets.VBox`` es that carry their controls as attributes (``panel.theta_ms``,
``panel.label``, ...), so a test or a notebook cell can drive them; callbacks run synchronously.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, replace

import numpy as np

import lettersim
from lettersim import plotting
from lettersim.checks import check_cutoff, check_range
from lettersim.data.preprocess import band_split, g_low_rad_s, resample, subsample
from lettersim.data.windows import hold_index
from lettersim.experiments import train_and_write
from lettersim.models import (
    QUICK_RECIPE_WINDOWS,
    RECIPE_MEMBER_EPOCHS,
    RECIPE_MEMBERS,
    MultiRateConfig,
    MultiRateLSTM,
    TrainConfig,
)
from lettersim.operator import LETTER_A
from lettersim.params import INTERPOLATED_MM, LONG_PERIOD_S, MODEL_PERIOD_MS
from lettersim.sim import SimulationDiverged
from lettersim.sim.touch import PAPER_HEIGHT_RANGE_MM
from lettersim.spectrum import psd

__all__ = [
    "TryResult",
    "band_split_explorer",
    "hold_period_slider",
    "period_settings_text",
    "sampling_period_panel",
    "train_and_try",
]

PERIOD_RANGE_MS = (20, 1000)  # the sliders' range [ms], in 20 ms steps
PLT_PERIODS_MS = (400, 400, 20)  # Sec. IV-D-2: position (theta, dtheta) every 400 ms, force every 20 ms
CONV_PERIODS_MS = (20, 20, 20)  # Sec. V-B: every input every 20 ms
MD_CUTOFF_RAD_S = g_low_rad_s(LONG_PERIOD_S)  # eq. 10: pi / st_d with st_d = 400 ms: 7.85 rad/s
# train_and_try's recipes: the paper's one training, or the every-seed recipe (docs/every_seed.md): RECIPE_MEMBERS
# clock trainings (the tenth input, a departure from the paper's nine) of QUICK_RECIPE_WINDOWS windows, as one
TRY_RECIPES = {
    "paper": "the paper's: one training, nine inputs",
    "every seed": f"every seed writes: {RECIPE_MEMBERS} clock trainings as one",
}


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
    cutoff = w.FloatLogSlider(
        value=g_low_rad_s(LONG_PERIOD_S), base=10, min=-0.5, max=1.8, step=0.02, description="cut-off"
    )
    period = w.IntSlider(value=400, min=20, max=1000, step=20, description="period ms")
    label = w.Label()
    out = w.Output()

    def draw(*_):
        with out:
            out.clear_output(wait=True)
            fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True, layout="constrained")
            low, high = band_split(x, demo.period_s, cutoff.value)
            title = f"{plotting.channel_label(channel, joint, unit=False)} split at {cutoff.value:.2f} rad/s"
            plotting.band_split_view(t, x, low, high, title, ax=axes[0])
            p = period.value * 1e-3
            ts = np.arange(0, len(x)) * demo.period_s
            axes[1].plot(ts, x, color="0.7", lw=2.5, label=f"{demo.period_s * 1e3:g} ms (the data)")
            aa = resample(x, demo.period_s, p)
            axes[1].step(np.arange(len(aa)) * p, aa, where="post", label=f"{period.value} ms, anti-aliased")
            raw = subsample(x, demo.period_s, p)
            axes[1].step(
                np.arange(len(raw)) * p, raw, where="post", ls="--", label=f"{period.value} ms, every k-th sample"
            )
            axes[1].legend(fontsize=8, loc="upper right")
            axes[1].set_xlabel("time [s]")
            label.value = (
                f"Nyquist of {period.value} ms: {np.pi / p:.2f} rad/s (eq. 10's cut-off for st_d = {period.value} ms); "
                f"the top panel splits at the cut-off slider's {cutoff.value:.2f} rad/s"
            )
            plt.show()

    cutoff.observe(draw, "value")
    period.observe(draw, "value")
    draw()
    panel = w.VBox([w.HBox([cutoff, period]), label, out])
    display(panel)
    return panel


# ---------------------------------------------------------------- sampling periods (Explorer)
def _check_period_ms(name: str, period_ms) -> int:
    """A hold period [ms] as an int, or a ValueError naming the allowed values."""
    lo, hi = PERIOD_RANGE_MS
    ok = isinstance(period_ms, int | float | np.integer | np.floating) and not isinstance(period_ms, bool)
    ok = ok and math.isfinite(period_ms) and lo <= period_ms <= hi and float(period_ms) % MODEL_PERIOD_MS == 0
    if not ok:
        raise ValueError(
            f"{name} = {period_ms!r} ms is not allowed; allowed: {lo}, {lo + MODEL_PERIOD_MS}, ... {hi} ms "
            f"(whole multiples of the {MODEL_PERIOD_MS} ms model period)"
        )
    return int(period_ms)


def _model_name(periods_ms: tuple[int, int, int]) -> str | None:
    return {CONV_PERIODS_MS: "CONV", PLT_PERIODS_MS: "PLT"}.get(tuple(periods_ms))


def period_settings_text(theta_ms: int, dtheta_ms: int, tau_ms: int, cutoff_rad_s: float) -> str:
    """The settings in words, naming the paper's model they make (CONV: all 20 ms; PLT: 400, 400, 20 ms).

    theta_ms, dtheta_ms, tau_ms: hold periods [ms] (20 .. 1000, multiples of 20); cutoff_rad_s:
    MD's g_LOW [rad/s] in (0, pi / 20 ms), with its st_d = pi / g_LOW (eq. 10).
    """
    periods = tuple(
        _check_period_ms(n, v) for n, v in (("theta_ms", theta_ms), ("dtheta_ms", dtheta_ms), ("tau_ms", tau_ms))
    )
    check_cutoff("cutoff_rad_s", cutoff_rad_s, MODEL_PERIOD_MS * 1e-3)
    st_d_ms = math.pi / cutoff_rad_s * 1e3
    text = (
        f"θ period {periods[0]} ms · θ̇ period {periods[1]} ms · τ period {periods[2]} ms · "
        f"g_LOW {cutoff_rad_s:.2f} rad/s (st_d {st_d_ms:.0f} ms)"
    )
    name = _model_name(periods)
    if name == "CONV":
        return text + " — that is the CONV model (every input every 20 ms)"
    if name == "PLT":
        return text + " — that is the PLT model"
    return text + " — neither CONV nor PLT: a multi-rate LSTM of your own"


def _period_sliders(theta_ms: int, dtheta_ms: int, tau_ms: int):
    """Three IntSliders [ms] for the theta, dtheta and tau hold periods (20 ms steps)."""
    import ipywidgets as w

    lo, hi = PERIOD_RANGE_MS
    # the settings the three sliders share: the allowed range, the model period's step, update on release
    common = {"min": lo, "max": hi, "step": MODEL_PERIOD_MS, "continuous_update": False}
    common["style"] = {"description_width": "initial"}
    return tuple(
        w.IntSlider(value=_check_period_ms(name, v), description=desc, **common)
        for name, v, desc in (
            ("theta_ms", theta_ms, "θ period [ms]"),
            ("dtheta_ms", dtheta_ms, "θ̇ period [ms]"),
            ("tau_ms", tau_ms, "τ period [ms]"),
        )
    )


def _check_dataset_20ms(dataset) -> None:
    if abs(dataset.period_s - MODEL_PERIOD_MS * 1e-3) > 1e-9:
        raise ValueError(
            f"the dataset is sampled every {dataset.period_s * 1e3:g} ms; the models run every {MODEL_PERIOD_MS} ms: "
            'load Dataset.load(lettersim.data_path("demos", "demos_20ms"))'
        )


def _show(out, fig) -> None:
    """Replace what ``out`` shows by ``fig`` (then closed, so that pyplot does not show it twice)."""
    import matplotlib.pyplot as plt
    from IPython import get_ipython
    from IPython.display import display

    if get_ipython() is not None:  # outside IPython there is nothing to show it in
        with out:
            out.clear_output(wait=True)
            display(fig)
    plt.close(fig)


def sampling_period_panel(
    dataset,
    trial: int = 0,
    *,
    joint: int = 1,
    theta_ms: int = PLT_PERIODS_MS[0],
    dtheta_ms: int = PLT_PERIODS_MS[1],
    tau_ms: int = PLT_PERIODS_MS[2],
    cutoff_rad_s: float = MD_CUTOFF_RAD_S,
):
    """Sliders for the hold periods of θ, θ̇, τ [ms] and MD's g_LOW [rad/s] over one trial of a 20 ms dataset.

    Shows the held θ, θ̇, τ of ``joint`` (0-based; 1 is θ2) against the slave's raw signals, and
    the band split of θ and τ at g_LOW (``band_split``, causal, as MD uses it). Defaults: PLT's
    periods (400, 400, 20 ms) and g_LOW = pi / 0.4 s = 7.85 rad/s (eq. 10). Returns a VBox with
    attributes ``theta_ms``, ``dtheta_ms``, ``tau_ms``, ``cutoff_rad_s`` (the sliders), ``label``
    (an HTML of class "lettersim-periods" stating the settings), ``out`` and ``figure`` (the
    last drawn matplotlib figure). Every change redraws at once.
    """
    import ipywidgets as w
    import matplotlib.pyplot as plt

    _check_dataset_20ms(dataset)
    if isinstance(trial, bool) or not isinstance(trial, int | np.integer) or not 0 <= trial < len(dataset):
        raise ValueError(f"trial = {trial!r} is out of range; allowed: 0 .. {len(dataset) - 1}")
    if joint not in (0, 1, 2):
        raise ValueError(f"joint = {joint!r} is out of range; allowed: 0, 1, 2 (0-based: 1 is θ2)")
    period_settings_text(theta_ms, dtheta_ms, tau_ms, cutoff_rad_s)  # validates them all
    demo = dataset[int(trial)]
    t = demo.t_s  # (T,) [s]
    raw = np.stack([np.asarray(getattr(demo, c))[:, joint] for c in ("theta_s", "dtheta_s", "tau_res_s")])  # (3, T)
    j = joint + 1
    labels = (rf"$\theta_{j}$ [rad]", rf"$\dot\theta_{j}$ [rad/s]", rf"$\tau^{{res}}_{j}$ [N m]")

    sliders = _period_sliders(theta_ms, dtheta_ms, tau_ms)
    nyquist = math.pi / (MODEL_PERIOD_MS * 1e-3)  # 157.08 rad/s
    cutoff = w.FloatLogSlider(
        value=cutoff_rad_s,
        base=10,
        min=min(-1.0, math.floor(math.log10(cutoff_rad_s))),
        max=math.log10(0.99 * nyquist),
        step=0.01,
        description="g_LOW [rad/s]",
        readout_format=".2f",
        continuous_update=False,
        style={"description_width": "initial"},
    )
    label = w.HTML()
    label.add_class("lettersim-periods")
    out = w.Output()
    panel = w.VBox([w.HBox(list(sliders)), cutoff, label, out])
    panel.theta_ms, panel.dtheta_ms, panel.tau_ms = sliders
    panel.cutoff_rad_s, panel.label, panel.out, panel.figure = cutoff, label, out, None

    def draw(*_) -> None:
        periods = [s.value for s in sliders]
        try:
            label.value = html.escape(period_settings_text(*periods, cutoff.value))
        except ValueError as err:
            label.value = f'<span style="color:#b00">{html.escape(str(err))}</span>'
            return
        held = np.stack([raw[c, hold_index(raw.shape[1], p // MODEL_PERIOD_MS)] for c, p in enumerate(periods)])
        low, high = band_split(raw[[0, 2]], demo.period_s, cutoff.value, axis=1)  # (2, T) each
        fig, axes = plt.subplots(5, 1, figsize=(9, 9.5), sharex=True, layout="constrained")
        periods_s = [p * 1e-3 for p in periods]
        plotting.period_panel(t, raw, held, low, high, labels, periods_s, cutoff.value, split_rows=(0, 2), axes=axes)
        fig.suptitle(f"trial {trial}: paper at {demo.paper_height_mm:g} mm", fontsize=10)
        panel.figure = fig
        _show(out, fig)

    for control in (*sliders, cutoff):
        control.observe(draw, "value")
    draw()
    return panel


# ---------------------------------------------------------------- a hold period and what survives it
def hold_period_slider(x, period_s: float, joint: int = 1, period_ms: int = 400, energy: float = 0.99):
    """A slider for a hold period T [ms] (multiples of the data's period) over ``x`` (trials, T, 3):
    joint ``joint``'s spectrum (Welch over the trials) with the band below pi / T shaded, and a
    label saying the share of the energy kept below it (``spectrum.energy_below``) against
    ``energy``. Returns a VBox with attributes ``period_ms`` (the slider), ``label`` (an HTML of
    class "lettersim-hold"), ``out``, ``figure`` (the last drawn) and ``kept`` (the last share)."""
    import ipywidgets as w
    import matplotlib.pyplot as plt

    x = np.asarray(x, dtype=float)
    if x.ndim != 3 or x.shape[-1] != 3:
        raise ValueError(f"x has shape {x.shape}; expected (trials, samples, 3 joints)")
    if joint not in (0, 1, 2):
        raise ValueError(f"joint = {joint!r} is out of range; allowed: 0, 1, 2 (0-based: 1 is joint 2)")
    check_range("energy", energy, 0.5, 1.0, "(a share)")
    step = int(round(period_s * 1e3))
    if step < 1 or abs(step - period_s * 1e3) > 1e-6:
        raise ValueError(f"period_s = {period_s!r} s; expected a whole number of ms, at least 1 ms")
    lo, hi = max(step, PERIOD_RANGE_MS[0]), PERIOD_RANGE_MS[1]
    if not (isinstance(period_ms, int | np.integer) and lo <= period_ms <= hi and period_ms % step == 0):
        raise ValueError(f"period_ms = {period_ms!r}; allowed: multiples of {step} ms in [{lo}, {hi}]")
    spec = psd(x, period_s)
    slider = w.IntSlider(value=int(period_ms), min=lo, max=hi, step=step, description="T [ms]", continuous_update=False)
    label = w.HTML()
    label.add_class("lettersim-hold")
    out = w.Output()
    panel = w.VBox([slider, label, out])
    panel.period_ms, panel.label, panel.out, panel.figure, panel.kept = slider, label, out, None, None

    def draw(*_) -> None:
        cut = math.pi / (slider.value * 1e-3)
        kept = float(spec.energy_below(cut)[joint])
        verdict = "keeps" if kept >= energy else "does not keep"
        label.value = html.escape(
            f"T = {slider.value} ms: below pi / T = {cut:.2f} rad/s lies {kept:.2%} of joint {joint + 1}'s energy "
            f"({verdict} {energy:.0%})"
        )
        fig, ax = plt.subplots(figsize=(8, 3.4), layout="constrained")
        p = spec.power[joint]
        nyquist = math.pi / period_s
        labels = (f"T = {slider.value} ms", f"{step} ms (the data)")
        plotting.spectra_beside(spec.omega_rad_s, p, p, cut, nyquist, labels=labels, ax=ax, title=f"joint {joint + 1}")
        panel.figure, panel.kept = fig, kept
        _show(out, fig)

    slider.observe(draw, "value")
    draw()
    return panel


# ---------------------------------------------------------------- train and try (Explorer)
@dataclass(frozen=True, eq=False)
class TryResult:
    """One train-and-try run: the model, its training losses, its letter and the letter's score."""

    model: object  # the trained MultiRateLSTM, or the every-seed recipe's models.Ensemble of them
    history: object  # models.History (the every-seed recipe: a list, one per member)
    trial: object  # autonomy.Trial: the ink [mm] and the 20 ms logs
    score: object  # metrics.LetterVerdict of the first letter (the strict score)
    height_mm: float


def train_and_try(dataset, heights_mm=INTERPOLATED_MM, *, duration_s: float = 15.0, seed: int = 0):
    """A panel: choose hold periods [ms], a recipe, a paper height [mm] and epochs; train, then write alone.

    "Train and try" (or ``panel.run()``) trains a ``MultiRateLSTM`` with the chosen periods on
    ``dataset`` (20 ms), lets it write one letter (``duration_s``, 15 s) at the chosen height and
    shows the ink over the letter and its registered F1. The recipe "every seed" trains RECIPE_MEMBERS
    clock models instead (the tenth input; seed ``seed``'s members, QUICK_RECIPE_WINDOWS windows an update,
    ``epochs`` each) and lets them write as one. Errors (an invalid period, too few
    epochs) appear as a message in the panel. Returns a VBox with attributes ``theta_ms``,
    ``dtheta_ms``, ``tau_ms``, ``recipe``, ``height_mm``, ``epochs``, ``button``, ``progress``, ``status``,
    ``out``, ``figure``, ``result`` (the last ``TryResult``) and ``run``.
    """
    import ipywidgets as w

    _check_dataset_20ms(dataset)
    heights = [float(h) for h in np.atleast_1d(np.asarray(heights_mm, dtype=float))]
    if not heights:
        raise ValueError("heights_mm is empty; give at least one paper height in mm")
    for i, h in enumerate(heights):
        check_range(f"heights_mm[{i}]", h, *PAPER_HEIGHT_RANGE_MM, "mm")
    check_range("duration_s", duration_s, MODEL_PERIOD_MS * 1e-3, 600.0, "s")

    sliders = _period_sliders(*PLT_PERIODS_MS)
    height = w.Dropdown(options=[(f"{h:g} mm", h) for h in heights], value=heights[0], description="paper height")
    recipe = w.Dropdown(options=[(v, k) for k, v in TRY_RECIPES.items()], value="paper", description="recipe")
    full_epochs = {"paper": 300, "every seed": RECIPE_MEMBER_EPOCHS}  # each member's, for the every-seed recipe

    def epochs_for(key: str) -> int:
        return 30 if lettersim.FAST else full_epochs[key]

    epochs = w.IntText(value=epochs_for(recipe.value), description="epochs", style={"description_width": "initial"})
    recipe.observe(lambda ch: setattr(epochs, "value", epochs_for(ch.new)), names="value")
    button = w.Button(description="Train and try", button_style="primary", icon="play")
    progress = w.IntProgress(value=0, min=0, max=3, description="", bar_style="")
    status = w.HTML("Choose the periods, a height and the epochs, then train.")
    status.add_class("lettersim-try-status")
    out = w.Output()
    rows = [w.HBox(list(sliders)), w.HBox([recipe, height, epochs, button]), w.HBox([progress, status]), out]
    panel = w.VBox(rows)
    panel.theta_ms, panel.dtheta_ms, panel.tau_ms = sliders
    panel.height_mm, panel.epochs, panel.button, panel.progress = height, epochs, button, progress
    panel.recipe = recipe
    panel.status, panel.out, panel.figure, panel.result = status, out, None, None

    def stage(value: int, text: str) -> None:
        progress.value = value
        status.value = html.escape(text)

    def run() -> TryResult | None:
        """Train, write and score with the panel's settings; returns the result (None on an error)."""
        import matplotlib.pyplot as plt
        from IPython import get_ipython

        button.disabled = True
        progress.bar_style = "info"
        try:
            periods_s = [s.value * 1e-3 for s in sliders]
            cfg = MultiRateConfig(theta_period_s=periods_s[0], dtheta_period_s=periods_s[1], tau_period_s=periods_s[2])
            train_cfg = TrainConfig(epochs=epochs.value, seed=seed)
            model = MultiRateLSTM(cfg, seed=seed)
            what = f"{model.name} for {train_cfg.epochs} epochs"
            if recipe.value == "every seed":  # seed k's members: seeds k * RECIPE_MEMBERS ..., as the sweep's
                seeds = range(seed * RECIPE_MEMBERS, (seed + 1) * RECIPE_MEMBERS)
                model = [MultiRateLSTM(replace(cfg, clock=True), seed=k) for k in seeds]
                train_cfg = [replace(train_cfg, seed=k, batch_windows=QUICK_RECIPE_WINDOWS) for k in seeds]
                what = f"{RECIPE_MEMBERS} x {model[0].name} for {epochs.value} epochs of {QUICK_RECIPE_WINDOWS} windows"
            h = float(height.value)
            stage(0, f"training {what} on {len(dataset)} demonstrations …")
            live = get_ipython() is not None  # in a notebook: tqdm's bars, epoch by epoch, in the output

            def trained(_model, history) -> None:
                wall_s = sum(x.wall_s for x in history) if isinstance(history, list) else history.wall_s
                stage(1, f"trained in {wall_s:.1f} s; writing alone for {duration_s:g} s at {h:g} mm …")

            with out:
                out.clear_output()
                done = train_and_write(
                    model, dataset, train_cfg, [h], duration_s, seed=seed, progress=live, on_trained=trained
                )
            stage(2, "scoring the letter …")
            model, history, (trial,) = done.model, done.history, done.trials
            score = done.runs[0].letters[0]
            reg = score.registration
        except (ValueError, SimulationDiverged) as err:
            progress.bar_style = "danger"
            status.value = f'<span style="color:#b00">Could not train and try: {html.escape(str(err))}</span>'
            return None
        except Exception as err:
            progress.bar_style = "danger"
            status.value = f'<span style="color:#b00">Unexpected {type(err).__name__}: {html.escape(str(err))}</span>'
            raise
        finally:
            button.disabled = False
        fig, ax = plt.subplots(figsize=(4.5, 4.5), layout="constrained")
        plotting.ink_against_letter(
            trial.ink_xy_mm,
            reg.apply(LETTER_A.strokes_mm),
            ax=ax,
            title=f"{model.name} at {h:g} mm: F1 {score.f1:.2f}, {'written' if score.success else 'not written'}",
        )
        panel.figure = fig
        _show(out, fig)
        progress.bar_style = "success"
        stage(
            3,
            f"{model.name}, {epochs.value} epochs, paper at {h:g} mm: registered F1 {score.f1:.2f} "
            f"(coverage {score.coverage:.2f}, precision {score.precision:.2f}; the demonstrations score about 1): "
            + ("written: every stroke, in order" if score.success else "not written: " + "; ".join(score.reasons)),
        )
        panel.result = TryResult(model, history, trial, score, h)
        return panel.result

    panel.run = run
    button.on_click(lambda _: run())
    return panel
