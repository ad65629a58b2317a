"""Offscreen pictures of a world: both arms, the paper and the ink on it.

Uses ``MUJOCO_GL`` (chosen per OS unless set: on Linux ``egl``, or ``osmesa`` where only that is
installed; ``cgl`` on macOS; ``glfw`` on Windows; see ``lettersim._gl``). Shadows and reflections
are off: a CPU renderer is several times faster without them.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from lettersim._gl import GLUnavailable, install_hint, require_backend
from lettersim.params import INK_THRESHOLD_N
from lettersim.sim.world import TouchPairWorld

__all__ = ["RenderError", "render_world"]


class RenderError(RuntimeError):
    """Offscreen rendering is not available; the message says what to install."""


def _renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    try:
        require_backend()
        return mujoco.Renderer(model, height=height, width=width, max_geom=12000)
    except GLUnavailable as err:
        raise RenderError(str(err)) from err
    except Exception as err:  # the GL stack raises many kinds of errors
        raise RenderError(f"MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} failed: {err}. {install_hint()}") from err


def _camera(view: str, world: TouchPairWorld) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cx, cy = world.layout.paper_center
    if view == "pair":
        cam.lookat[:] = (0.08, 0.0, 0.07)
        cam.distance, cam.azimuth, cam.elevation = 0.85, 200.0, -25.0
    elif view == "slave":
        cam.lookat[:] = (cx - 0.05, cy, 0.08)
        cam.distance, cam.azimuth, cam.elevation = 0.45, 210.0, -30.0
    elif view == "paper":
        cam.lookat[:] = (cx, cy, float(world.heights_mm[0]) * 1e-3)
        cam.distance, cam.azimuth, cam.elevation = 0.22, 0.0, -89.9  # image up = paper +y
    else:
        raise ValueError(f"view = {view!r}; allowed: 'pair', 'slave', 'paper'")
    return cam


def _add_ink(scene: mujoco.MjvScene, world: TouchPairWorld, index: int, max_segments: int = 6000) -> None:
    log = world.pen_log(index)
    if len(log) == 0:
        return
    down = log[:, 0] > INK_THRESHOLD_N
    step = max(1, int(np.ceil(down.sum() / max_segments)))
    pts = log[:, 1:4].copy()
    pts[:, 2] = world.heights_mm[index] * 1e-3 + 2e-4  # lay the ink on the paper's surface
    ks = np.flatnonzero(down[:-step] & down[step:])[::step]
    for k in ks:
        if scene.ngeom >= scene.maxgeom:
            break
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), np.zeros(4))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 8e-4, pts[k], pts[k + step])
        g.rgba[:] = (0.05, 0.1, 0.55, 1.0)
        scene.ngeom += 1


def render_world(
    world: TouchPairWorld, index: int = 0, view: str = "pair", height: int = 360, width: int = 480
) -> np.ndarray:
    """An RGB picture of world ``index``, shape (height, width, 3), uint8.

    ``view``: ``"pair"`` (both arms), ``"slave"`` (the writing arm) or ``"paper"`` (from above).
    """
    if not 0 <= index < world.n:
        raise ValueError(f"index = {index} must lie in [0, {world.n - 1}]")
    if not (16 <= height <= 2048 and 16 <= width <= 2048):
        raise ValueError(f"height, width = {height}, {width} px; allowed: [16, 2048] px each")
    model = world.model
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = world.mjdata(index)
    renderer = _renderer(model, height, width)
    try:
        renderer.update_scene(data, camera=_camera(view, world))
        scene = renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        _add_ink(scene, world, index)
        return renderer.render().copy()
    finally:
        renderer.close()
