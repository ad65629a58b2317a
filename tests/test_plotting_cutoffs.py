"""The cut-off exercises' figures: the student's data beside the notebook's, the compared part shaded."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from lettersim import plotting  # noqa: E402

T_S = np.arange(200) * 0.01
YOURS = np.stack([np.sin(T_S), np.cos(T_S)], axis=1)
NOTEBOOKS = np.stack([0.5 * np.sin(T_S), 2.0 + np.cos(T_S)], axis=1)


def _span_x(ax) -> list[tuple[float, float]]:
    """The x extent of each shaded span on ``ax`` (axvspan: a rectangle in data x)."""
    spans = [p for p in ax.patches if isinstance(p, Rectangle)]
    return [tuple(sorted(p.get_path().transformed(p.get_patch_transform()).vertices[:, 0][[0, 1]])) for p in spans]


def _shaded_x(ax) -> np.ndarray:
    """The x of every vertex of the filled (fill_between) regions on ``ax``."""
    polys = [c for c in ax.collections if isinstance(c, PolyCollection)]
    return np.concatenate([p.vertices[:, 0] for c in polys for p in c.get_paths()]) if polys else np.zeros(0)


def test_traces_beside_draws_both_runs_per_column_and_shades_the_window():
    axes = plotting.traces_beside(T_S, YOURS, NOTEBOOKS, window=(0.5, 1.2), ylabel="x_{j}")
    assert len(axes) == 2
    for j, ax in enumerate(axes):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["yours"].get_ydata(), YOURS[:, j])
        np.testing.assert_array_equal(lines["the notebook's"].get_ydata(), NOTEBOOKS[:, j])
        np.testing.assert_array_equal(lines["yours"].get_xdata(), T_S)
        np.testing.assert_allclose(_span_x(ax), [(0.5, 1.2)])
        assert ax.get_ylabel() == f"x_{j + 1}"
    plt.close("all")


def test_traces_beside_shades_a_mask_where_it_is_true():
    mask = (T_S > 0.3) & (T_S < 0.8)
    (ax,) = plotting.traces_beside(T_S, YOURS[:, 0], NOTEBOOKS[:, 0], window=mask)
    x = _shaded_x(ax)
    assert x.size and x.min() >= 0.3 - 1e-9 and x.max() <= 0.8 + 1e-9
    assert {round(v, 6) for v in x} >= {round(T_S[mask][0], 6), round(T_S[mask][-1], 6)}
    plt.close("all")


def test_traces_beside_without_yours_draws_the_notebooks_and_says_so():
    (ax,) = plotting.traces_beside(T_S, None, NOTEBOOKS[:, 1])
    assert [ln.get_label() for ln in ax.get_lines()] == ["the notebook's"]
    assert "not run yet" in ax.get_title()
    plt.close("all")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"yours": YOURS[:10]}, r"yours has shape \(10, 2\); expected \(200,\)"),
        ({"yours": YOURS[:, :1]}, "yours has 1 columns, the notebook's 2"),
        ({"window": np.ones(5, bool)}, r"window has shape \(5,\)"),
    ],
)
def test_traces_beside_rejects_bad_input(kwargs, match):
    args = {"t_s": T_S, "yours": YOURS, "notebooks": NOTEBOOKS, **kwargs}
    with pytest.raises(ValueError, match=match):
        plotting.traces_beside(**args)
    plt.close("all")


def test_spectra_beside_draws_both_spectra_and_shades_below_each_cutoff():
    w = np.linspace(0.0, 100.0, 101)
    mine, ref = 1.0 / (1.0 + w), 2.0 / (1.0 + w**2)
    ax = plotting.spectra_beside(w, mine, ref, 7.5, 20.0)
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_array_equal(lines["yours"].get_ydata(), mine[1:])
    np.testing.assert_array_equal(lines["the notebook's"].get_ydata(), ref[1:])
    np.testing.assert_array_equal(lines["yours"].get_xdata(), w[1:])
    assert sorted(hi for _, hi in _span_x(ax)) == pytest.approx([7.5, 20.0])
    assert all(lo == pytest.approx(1.0) for lo, _ in _span_x(ax))
    plt.close("all")


def test_spectra_beside_rejects_a_cutoff_at_or_below_zero():
    w = np.linspace(0.0, 10.0, 11)
    with pytest.raises(ValueError, match=r"yours_cutoff_rad_s = -1.0 rad/s; expected a cut-off above 0"):
        plotting.spectra_beside(w, w, w, -1.0, 5.0)
    plt.close("all")


def test_traces_beside_draws_the_truth_and_one_label_per_column():
    truth = np.stack([T_S, -T_S], axis=1)
    labels = ["a [N]", r"$\tau^{res}_{m,2}$ [N m]"]  # taken as they are: braces are LaTeX's
    axes = plotting.traces_beside(T_S, YOURS, NOTEBOOKS, truth=truth, ylabel=labels)
    for j, ax in enumerate(axes):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["true"].get_ydata(), truth[:, j])
    assert [ax.get_ylabel() for ax in axes] == labels
    with pytest.raises(ValueError, match="ylabel has 3 labels; expected 1 or 2"):
        plotting.traces_beside(T_S, YOURS, NOTEBOOKS, ylabel=["a", "b", "c"])
    plt.close("all")
