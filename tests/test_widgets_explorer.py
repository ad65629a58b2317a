"""The Explorer panels (sampling periods, train and try) and the sweep heat map, driven without a browser."""

from __future__ import annotations

import html
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from lettersim import plotting, widgets  # noqa: E402
from lettersim.data import Dataset  # noqa: E402
from lettersim.experiments import SUCCESS_F1  # noqa: E402
from lettersim.metrics import score_run  # noqa: E402
from lettersim.operator import LETTER_A  # noqa: E402
from lettersim.params import MODEL_PERIOD_MS  # noqa: E402
from lettersim.paths import data_path  # noqa: E402

DEMOS_20MS = data_path("demos", "demos_20ms")


@pytest.fixture(scope="module")
def dataset() -> Dataset:
    return Dataset.load(DEMOS_20MS)


@pytest.fixture(scope="module")
def small(dataset) -> Dataset:
    """Six trials: two per trained height (one trains, one validates)."""
    demos = [d for h in sorted(set(dataset.heights_mm.tolist())) for d in dataset.at_height(h)[:2]]
    return Dataset(tuple(demos), dataset.meta)


@pytest.fixture(scope="module")
def panel(dataset):
    return widgets.sampling_period_panel(dataset, trial=0)


def _held_theta(panel) -> np.ndarray:
    return np.asarray(panel.figure.axes[0].lines[1].get_ydata())


# ---------------------------------------------------------------- sampling_period_panel
def test_panel_defaults_are_plt_and_md(panel):
    assert (panel.theta_ms.value, panel.dtheta_ms.value, panel.tau_ms.value) == (400, 400, 20)
    assert panel.cutoff_rad_s.value == pytest.approx(math.pi / 0.4)
    assert "lettersim-periods" in panel.label._dom_classes
    assert panel.label.value == (
        "θ period 400 ms · θ̇ period 400 ms · τ period 20 ms · g_LOW 7.85 rad/s (st_d 400 ms) — that is the PLT model"
    )
    assert all(not s.continuous_update for s in (panel.theta_ms, panel.dtheta_ms, panel.tau_ms, panel.cutoff_rad_s))
    assert len(panel.figure.axes) == 5


def test_period_sliders_span_the_allowed_range_in_model_periods(panel):
    lo, hi = widgets.PERIOD_RANGE_MS
    for s in (panel.theta_ms, panel.dtheta_ms, panel.tau_ms):
        assert (s.min, s.max, s.step) == (lo, hi, MODEL_PERIOD_MS)
        assert s.style.description_width == "initial"
    assert [s.description for s in (panel.theta_ms, panel.dtheta_ms, panel.tau_ms)] == [
        "θ period [ms]",
        "θ̇ period [ms]",
        "τ period [ms]",
    ]


def test_moving_a_slider_updates_label_and_figure(panel, dataset):
    before_text, before_held = panel.label.value, _held_theta(panel)
    panel.theta_ms.value = 200
    assert panel.label.value != before_text
    assert panel.label.value.startswith("θ period 200 ms")
    assert "neither CONV nor PLT" in panel.label.value
    held = _held_theta(panel)
    assert not np.array_equal(held, before_held)
    # what MultiRateLSTM.hold gives: x[k - k % 10] for 200 ms; and the same as the model's own hold
    from lettersim.models import MultiRateConfig, MultiRateLSTM

    x = np.concatenate([dataset[0].theta_s, dataset[0].dtheta_s, dataset[0].tau_res_s], axis=1)[None]  # (1, T, 9)
    model = MultiRateLSTM(MultiRateConfig(theta_period_s=0.2, dtheta_period_s=0.4, tau_period_s=0.02))
    np.testing.assert_allclose(held, model.hold(x)[0, :, 1])
    k = np.arange(len(held))
    np.testing.assert_allclose(held, dataset[0].theta_s[k - k % 10, 1])


def test_conv_is_named_and_cutoff_moves_the_split(panel):
    for s in (panel.theta_ms, panel.dtheta_ms, panel.tau_ms):
        s.value = 20
    assert panel.label.value.endswith("that is the CONV model (every input every 20 ms)")
    low_before = np.asarray(panel.figure.axes[3].lines[1].get_ydata())
    panel.cutoff_rad_s.value = 2.0
    assert "g_LOW 2.00 rad/s (st_d 1571 ms)" in panel.label.value
    assert not np.allclose(np.asarray(panel.figure.axes[3].lines[1].get_ydata()), low_before)
    panel.theta_ms.value, panel.dtheta_ms.value = 400, 400
    assert panel.label.value.endswith("that is the PLT model")


def test_a_period_off_the_grid_shows_a_message(dataset):
    p = widgets.sampling_period_panel(dataset, trial=1)
    fig = p.figure
    p.tau_ms.value = 30  # only code can do this: the slider steps by 20 ms
    assert "tau_ms = 30 ms is not allowed" in p.label.value
    assert p.figure is fig  # the last valid figure stays


@pytest.mark.parametrize("cutoff", [0.0, -1.0, math.pi / 0.02, 200.0, float("nan")])
def test_bad_cutoff_is_rejected(dataset, cutoff):
    with pytest.raises(ValueError, match="cutoff_rad_s"):
        widgets.period_settings_text(400, 400, 20, cutoff)
    with pytest.raises(ValueError, match="allowed"):
        widgets.sampling_period_panel(dataset, cutoff_rad_s=cutoff)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"trial": 45}, "trial = 45"), ({"theta_ms": 10}, "theta_ms = 10 ms"), ({"joint": 3}, "joint = 3")],
)
def test_bad_panel_arguments(dataset, kwargs, match):
    with pytest.raises(ValueError, match=match):
        widgets.sampling_period_panel(dataset, **kwargs)


def test_band_split_explorer_still_works(dataset):
    from lettersim.data import g_low_rad_s

    panel = widgets.band_split_explorer(dataset[0])
    (cutoff, period), label = panel.children[0].children, panel.children[1]
    assert cutoff.value == pytest.approx(g_low_rad_s(0.4)) and period.value == 400
    assert label.value.startswith("Nyquist of 400 ms: 7.85 rad/s")  # pi / 0.4 s
    period.value = 200
    assert label.value.startswith("Nyquist of 200 ms: 15.71 rad/s")  # redrawn on the slider's change
    plt.close("all")


def test_band_split_explorer_names_the_datas_period_and_the_channel_in_the_papers_notation(dataset):
    plt.close("all")
    widgets.band_split_explorer(dataset[0], channel="tau_res_s", joint=1)
    top, bottom = plt.gcf().axes
    assert top.get_title() == r"$\tau^{res}_{s,2}$ split at 7.85 rad/s"
    labels = [t.get_text() for t in bottom.get_legend().get_texts()]
    assert labels[0] == f"{dataset[0].period_s * 1e3:g} ms (the data)" and labels[0] != "1 ms"
    plt.close("all")


def test_channel_labels_in_the_papers_notation():
    assert plotting.channel_label("theta_s", 0) == r"$\theta_{s,1}$ [rad]"
    assert plotting.channel_label("dtheta_m") == r"$\dot\theta_{m}$ [rad/s]"
    with pytest.raises(ValueError, match="channel 'J1_kg_m2'"):
        plotting.channel_label("J1_kg_m2")


def test_period_panel_checks_shapes():
    t = np.arange(10) * 0.02
    raw = np.zeros((3, 10))
    with pytest.raises(ValueError, match="low"):
        plotting.period_panel(t, raw, raw, np.zeros((1, 10)), np.zeros((1, 10)), ["a", "b", "c"])
    with pytest.raises(ValueError, match="labels"):
        plotting.period_panel(t, raw, raw, raw[:2], raw[:2], ["a", "b"])


# ---------------------------------------------------------------- train_and_try
def test_train_and_try_trains_writes_and_scores(small):
    p = widgets.train_and_try(small, heights_mm=(25.0,))
    assert p.epochs.value == 30  # LETTERSIM_FAST=1 (conftest)
    p.epochs.value = 2
    result = p.run()
    assert result is p.result and result.height_mm == 25.0
    assert result.model.name == "PLT" and len(result.history.train_loss) == 2
    assert result.trial.paper_height_mm == 25.0 and len(result.trial.ink_xy_mm) > 0
    # the score is its own letter's, and two updates make a scribble, not an A
    want = score_run(result.trial.ink_xy_mm, result.trial.ink_t_s, LETTER_A.strokes_mm, 15.0).letters[0]
    assert result.score == want and result.score.success is False
    assert result.score.f1 < SUCCESS_F1
    assert f"registered F1 {result.score.f1:.2f}" in p.status.value
    assert p.progress.value == p.progress.max and p.progress.bar_style == "success"
    (ax,) = p.figure.axes  # the figure shows that ink
    assert ax.get_title() == f"PLT at 25 mm: F1 {result.score.f1:.2f}, not written"
    assert html.escape("not written: " + "; ".join(result.score.reasons)) in p.status.value
    np.testing.assert_array_equal(ax.lines[0].get_xydata(), result.trial.ink_xy_mm)
    assert not p.button.disabled
    plt.close("all")


def test_train_and_try_trains_the_every_seed_recipe_and_writes_as_one(small, monkeypatch):
    from lettersim import experiments
    from lettersim.models import QUICK_RECIPE_WINDOWS, RECIPE_MEMBERS, Ensemble

    cfgs = []
    fit = experiments.fit
    monkeypatch.setattr(experiments, "fit", lambda m, d, c, **kw: cfgs.append(c) or fit(m, d, c, **kw))
    p = widgets.train_and_try(small, heights_mm=(25.0,), seed=1)
    p.recipe.value = "every seed"
    assert p.epochs.value == 30  # LETTERSIM_FAST=1: the recipe's 700 updates each otherwise
    p.epochs.value = 2
    result = p.run()
    assert isinstance(result.model, Ensemble) and result.model.name == f"PLT-T x{RECIPE_MEMBERS}"
    assert all(m.config.clock for m in result.model.members)
    # seed 1's members: seeds 3, 4, 5 (disjoint from seed 0's), each with the recipe's windows and the updates asked
    assert [c.seed for c in cfgs] == [3, 4, 5] and {c.batch_windows for c in cfgs} == {QUICK_RECIPE_WINDOWS}
    assert [len(h.train_loss) for h in result.history] == [2] * RECIPE_MEMBERS
    want = score_run(result.trial.ink_xy_mm, result.trial.ink_t_s, LETTER_A.strokes_mm, 15.0).letters[0]
    assert result.score == want and f"PLT-T x{RECIPE_MEMBERS}, 2 epochs, paper at 25 mm" in p.status.value
    p.recipe.value = "paper"
    assert p.run().model.name == "PLT"
    plt.close("all")


def test_train_and_try_shows_errors_in_the_panel(small):
    p = widgets.train_and_try(small, heights_mm=(25.0,))
    p.epochs.value = 0
    assert p.run() is None
    assert "epochs = 0" in p.status.value and p.progress.bar_style == "danger"
    p.epochs.value, p.theta_ms.value = 2, 30  # off the 20 ms grid
    assert p.run() is None
    assert "theta_period_s = 0.03 s must be a whole multiple" in p.status.value
    assert not p.button.disabled and p.result is None


def test_train_and_try_rejects_bad_heights(small):
    with pytest.raises(ValueError, match="heights_mm"):
        widgets.train_and_try(small, heights_mm=(500.0,))


# ---------------------------------------------------------------- sweep_heatmap
def test_sweep_heatmap_annotates_cells_and_nan():
    f1 = np.array([[0.91, np.nan], [0.42, 0.05], [np.nan, 0.8]])  # (n_theta=3, n_tau=2)
    ax = plotting.sweep_heatmap([0.02, 0.2, 0.4], [0.02, 0.1], f1)
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == sorted(["0.91", "–", "0.42", "0.05", "–", "0.80"])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["20", "100"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["20", "200", "400"]
    assert len(ax.patches) == 2  # boxed: 0.91 and 0.80 reach success_f1 = 0.8
    assert len(ax.figure.axes) == 2  # the colour bar
    plt.close("all")


def test_sweep_heatmap_shows_the_spread_over_seeds():
    f1_seeds = np.array([[[0.9, 0.7, 0.85]], [[0.3, 0.5, np.nan]]])  # (n_theta=2, n_tau=1, n_seeds=3)
    f1 = f1_seeds.mean(axis=2)  # the second cell is not finished: NaN
    ax = plotting.sweep_heatmap([0.02, 0.4], [0.02], f1, f1_seeds)
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == ["0.82 ± 0.08\n2/3 seeds ≥ 0.8", "–"]
    assert "over 3 training seeds" in ax.get_title()
    ax = plotting.sweep_heatmap([0.02, 0.4], [0.02], f1, f1_seeds, units=("ensembles of three", "ensembles"))
    assert "0.82 ± 0.08\n2/3 ensembles ≥ 0.8" in [t.get_text() for t in ax.texts]
    assert "over 3 ensembles of three" in ax.get_title()
    with pytest.raises(ValueError, match="units = 'ensembles': expected two names"):
        plotting.sweep_heatmap([0.02, 0.4], [0.02], f1, f1_seeds, units="ensembles")
    with pytest.raises(ValueError, match=r"f1_seeds has shape \(2, 3\)"):
        plotting.sweep_heatmap([0.02, 0.4], [0.02], f1, f1_seeds[:, 0])
    plt.close("all")


def test_sweep_heatmap_shows_a_load_sweep_result(tmp_path):
    import json

    from lettersim.studies.sweep import cell_path, load_sweep

    for th, tau, f1 in ((0.02, 0.02, 0.5), (0.4, 0.02, 0.7), (0.4, 0.1, 0.2)):
        cfg = {"heights_mm": [25.0], "epochs": 2, "model_config": {}, "train_config": {"seed": 0}}
        record = {"theta_period_s": th, "tau_period_s": tau, "seed": 0, "f1_mean": f1, "config": cfg}
        cell_path(tmp_path, th, tau).write_text(json.dumps(record))
    grid = load_sweep(tmp_path)
    ax = plotting.sweep_heatmap(*grid)
    assert "–" in [t.get_text() for t in ax.texts]  # the (20 ms, 100 ms) cell has not run
    plt.close("all")


@pytest.mark.parametrize(
    ("theta", "tau", "f1", "match"),
    [
        ([0.02, 0.4], [0.02], np.zeros((1, 2)), r"f1 has shape \(1, 2\); expected \(n_theta, n_tau\) = \(2, 1\)"),
        ([], [0.02], np.zeros((0, 1)), "non-empty 1-D"),
        ([0.02], [0.02], [[1.5]], r"outside \[0, 1\]"),
        ([0.0], [0.02], [[0.5]], "positive"),
    ],
)
def test_sweep_heatmap_rejects_bad_input(theta, tau, f1, match):
    with pytest.raises(ValueError, match=match):
        plotting.sweep_heatmap(theta, tau, f1)


def test_sweep_heatmap_rejects_bad_success_f1():
    with pytest.raises(ValueError, match="success_f1"):
        plotting.sweep_heatmap([0.02], [0.02], [[0.5]], success_f1=1.5)


@pytest.fixture(scope="module")
def torque(dataset):
    return np.stack([d.tau_res_s for d in dataset][:6]), dataset.period_s


def test_hold_period_slider_says_the_share_below_pi_over_t(torque):
    from lettersim.spectrum import energy_below

    x, period_s = torque
    panel = widgets.hold_period_slider(x, period_s, joint=1, period_ms=400)
    for ms in (400, 100, 20):
        panel.period_ms.value = ms
        kept = energy_below(x, period_s, math.pi / (ms * 1e-3))[1]
        assert panel.kept == pytest.approx(kept) and f"T = {ms} ms" in panel.label.value
        assert f"{kept:.2%}" in panel.label.value
        ax = panel.figure.axes[0]
        spans = sorted(p.get_path().transformed(p.get_patch_transform()).vertices[:, 0].max() for p in ax.patches)
        assert spans == pytest.approx(sorted([math.pi / (ms * 1e-3), math.pi / period_s]))
    plt.close("all")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"period_ms": 410}, r"period_ms = 410; allowed: multiples of 20 ms in \[20, 1000\]"),
        ({"joint": 3}, "joint = 3 is out of range"),
        ({"energy": 1.5}, "energy"),
    ],
)
def test_hold_period_slider_rejects_bad_arguments(torque, kwargs, match):
    with pytest.raises(ValueError, match=match):
        widgets.hold_period_slider(*torque, **kwargs)
    with pytest.raises(ValueError, match=r"x has shape \(3,\); expected \(trials, samples, 3 joints\)"):
        widgets.hold_period_slider(np.zeros(3), torque[1])


def _cell_text(notebook: str, cell_id: str) -> str:
    """A notebook cell's source, its whitespace runs as single spaces."""
    import json
    from pathlib import Path

    nb = json.loads((Path(__file__).resolve().parent.parent / "notebooks" / notebook).read_text())
    (text,) = ["".join(c["source"]) for c in nb["cells"] if c.get("id") == cell_id]
    return " ".join(text.split())


def test_notebook_07_names_the_every_seed_recipe_the_panel_trains():
    from lettersim.models import QUICK_RECIPE_WINDOWS, RECIPE_MEMBER_EPOCHS, RECIPE_MEMBERS

    text = _cell_text("07_sampling_period_explorer.ipynb", "c11")
    assert f"{QUICK_RECIPE_WINDOWS} windows an update instead of 100" in text
    assert f"{RECIPE_MEMBER_EPOCHS} updates each" in text
    quoted = text.split('The recipe "')[1].split('"')[0]  # the name the text gives the dropdown's choice
    assert widgets.TRY_RECIPES["every seed"].startswith(quoted + ":")
    assert {3: "three"}[RECIPE_MEMBERS] + " clock models" in text
    for notebook, cell_id in (("05_training_md_vs_plt.ipynb", "seed10"), ("06_height_experiments.ipynb", "rec00")):
        assert f"{QUICK_RECIPE_WINDOWS} windows an update instead of 100" in _cell_text(notebook, cell_id)
