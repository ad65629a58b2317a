import numpy as np
import pytest

from lettersim.render import render_world
from lettersim.sim import TouchPairWorld


@pytest.fixture(scope="module")
def inked_world():
    world = TouchPairWorld(1, 40.0)
    zero = np.zeros((1, 3))
    for _ in range(400):  # the slave falls onto the paper and leaves a mark
        world.step(zero, zero)
    assert len(world.ink(0)) > 0
    return world


def test_render_views(inked_world):
    for view in ("pair", "slave", "paper"):
        img = render_world(inked_world, view=view, height=120, width=160)
        assert img.shape == (120, 160, 3) and img.dtype == np.uint8
        assert img.std() > 5  # a real picture, not a blank frame


def test_ink_is_drawn_on_the_paper_the_right_way_up():
    world = TouchPairWorld(1, 40.0)
    zero = np.zeros((1, 3))
    for _ in range(600):
        world.step(zero, zero)
    blank = render_world(world, view="paper", height=200, width=200)
    # a synthetic stroke along paper x at y = +25 mm (the far half of the sheet)
    log = world._log_chunks[0]
    xs = np.linspace(-30e-3, 30e-3, 500)
    cx, cy = world.layout.paper_center
    log[1:501, 0, 0] = 1.0
    log[1:501, 0, 1] = cx + 25e-3
    log[1:501, 0, 2] = cy - xs
    ink = world.ink(0)
    np.testing.assert_allclose(ink.xy_mm[:500, 1], 25.0, atol=1e-3)
    img = render_world(world, view="paper", height=200, width=200)
    ink_px = (img[..., 2].astype(int) - img[..., 0] > 40) & (img[..., 0] < 80)
    assert ink_px.sum() > 5 * ((blank[..., 2].astype(int) - blank[..., 0] > 40) & (blank[..., 0] < 80)).sum() + 50
    rows, cols = np.nonzero(ink_px)
    assert rows.mean() < 100  # far side of the sheet is up in the picture
    assert cols.max() - cols.min() > 40  # a line, not a dot


def test_render_bad_input(inked_world):
    with pytest.raises(ValueError, match="view"):
        render_world(inked_world, view="top")
    with pytest.raises(ValueError, match=r"px"):
        render_world(inked_world, height=5)
