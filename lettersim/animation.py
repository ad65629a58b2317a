"""Short videos of the arms: recorded joint angles rendered frame by frame, written as MP4.

Three steps, each usable alone:

- ``render_angles(theta_s, period_s, height_mm, ...)`` -> frames (F, H, W, 3) uint8: a world at
  ``height_mm`` posed at recorded device angles (slave, and optionally master) every
  ``1 / fps`` seconds, with the ink laid so far drawn on the paper. ``render_run(run, ...)`` does
  the same for an ``autonomy.Trial`` (the slave writing alone) or a ``data.Demo``
  (teleoperation: both arms).
- ``write_mp4(frames, path, fps)`` writes an H.264 MP4 atomically, with the ffmpeg that
  ``imageio-ffmpeg`` ships (no system ffmpeg needed).
- ``animate_frames(frames, fps)`` -> an ``IPython.display.Video`` embedded in the notebook;
  ``animate_run(run, ...)`` renders and embeds in one call.

The pose is replayed, not simulated: each frame is a ``mujoco.mj_forward`` of the recorded
angles (the 20 ms logs of a Trial, a Demo at its own period), so a video costs only its
rendering (``render`` module: offscreen OpenGL, ``MUJOCO_GL``).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from lettersim._io import atomic_write
from lettersim.params import INK_THRESHOLD_N, MODEL_PERIOD_S
from lettersim.render import RenderError, _camera, _renderer
from lettersim.sim import TouchPairWorld, device_to_joint

__all__ = ["animate_frames", "animate_run", "render_angles", "render_run", "write_mp4"]

MAX_FRAMES = 3000  # a guard against rendering a whole sweep by mistake (two minutes at 25 fps)
INK_RGBA = (0.05, 0.1, 0.55, 1.0)


def _check_fps(fps) -> float:
    if not (isinstance(fps, (int, float, np.integer, np.floating)) and np.isfinite(fps) and 1 <= fps <= 60):
        raise ValueError(f"fps = {fps!r} frames/s; allowed: [1, 60] frames/s")
    return float(fps)


def _angles(name: str, theta, n: int | None = None) -> np.ndarray:
    a = np.asarray(theta, dtype=float)
    if a.ndim != 2 or a.shape[1] < 3 or (n is not None and len(a) != n):
        want = f"({n}, 3)" if n is not None else "(T, 3)"
        raise ValueError(f"{name} must have shape {want} in rad (theta_1..theta_3 per sample), got {a.shape}")
    if not np.isfinite(a[:, :3]).all():
        raise ValueError(f"{name} holds non-finite angles")
    return a[:, :3]


def _add_ink(scene: mujoco.MjvScene, world: TouchPairWorld, xy_mm: np.ndarray, height_mm: float) -> None:
    """Draw the pen's path ``xy_mm`` (K, 2) [paper mm] as capsules on the paper's surface."""
    cx, cy = world.layout.paper_center
    pts = np.stack([cx + xy_mm[:, 1] * 1e-3, cy - xy_mm[:, 0] * 1e-3, np.full(len(xy_mm), height_mm * 1e-3 + 2e-4)], 1)
    gap = np.linalg.norm(np.diff(pts, axis=0), axis=1) < 3e-3  # a lift of the pen leaves no line
    for k in np.flatnonzero(gap):
        if scene.ngeom >= scene.maxgeom:
            break
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), np.zeros(4))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 8e-4, pts[k], pts[k + 1])
        g.rgba[:] = INK_RGBA
        scene.ngeom += 1


def render_angles(
    theta_s,
    period_s: float,
    height_mm: float,
    *,
    theta_m=None,
    ink_t_s=None,
    ink_xy_mm=None,
    fps: float = 12.5,
    view: str = "slave",
    height: int = 240,
    width: int = 320,
    ink_step_mm: float = 0.5,
) -> np.ndarray:
    """Frames (F, H, W, 3) uint8 of the arms at recorded angles, one every ``1 / fps`` s.

    theta_s (T, >=3): the slave's device angles [rad] every ``period_s`` [s] (extra columns, such
    as a Trial's dtheta and tau_res, are ignored); theta_m (T, >=3): the master's, or None to
    keep it at the slave's first pose (idle, as while the slave writes alone). ink_t_s (K,) [s]
    and ink_xy_mm (K, 2) [paper mm]: where and when ink was laid; frame f shows the ink laid up
    to its time (points closer than ``ink_step_mm`` are merged). view: ``render_world``'s
    ("pair", "slave", "paper"). Raises ValueError on bad shapes or ranges, ``RenderError``
    without an offscreen OpenGL backend.
    """
    fps = _check_fps(fps)
    theta_s = _angles("theta_s", theta_s)
    n = len(theta_s)
    theta_m = theta_s[:1].repeat(n, 0) if theta_m is None else _angles("theta_m", theta_m, n)
    if not (np.isfinite(period_s) and 1e-4 <= period_s <= 1.0):
        raise ValueError(f"period_s = {period_s!r} s; allowed: [0.0001, 1] s")
    if (ink_t_s is None) != (ink_xy_mm is None):
        raise ValueError("give both ink_t_s and ink_xy_mm, or neither")
    ink_t = np.zeros(0) if ink_t_s is None else np.asarray(ink_t_s, dtype=float).reshape(-1)
    ink_xy = np.zeros((0, 2)) if ink_xy_mm is None else np.asarray(ink_xy_mm, dtype=float)
    if ink_xy.shape != (len(ink_t), 2):
        raise ValueError(f"ink_xy_mm must have shape ({len(ink_t)}, 2) [mm] to match ink_t_s, got {ink_xy.shape}")
    times = np.arange(0.0, n * period_s - 1e-9, 1.0 / fps)
    if len(times) > MAX_FRAMES:
        raise ValueError(f"{len(times)} frames at {fps:g} frames/s: more than {MAX_FRAMES}; cut the run or lower fps")
    keep = _thin(ink_xy, ink_step_mm)
    ink_t, ink_xy = ink_t[keep], ink_xy[keep]
    world = TouchPairWorld(1, float(height_mm), record_ink=False)
    model = world.model
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.quality.offsamples = 0  # no multisampling: a CPU renderer is twice as fast without it
    data = world.mjdata(0)
    qm = [model.joint(f"master_j{j + 1}").qposadr[0] for j in range(3)]
    qs = [model.joint(f"slave_j{j + 1}").qposadr[0] for j in range(3)]
    cam = _camera(view, world)
    renderer = _renderer(model, height, width)
    frames = np.empty((len(times), height, width, 3), dtype=np.uint8)
    try:
        for f, t in enumerate(times):
            k = min(int(round(t / period_s)), n - 1)
            data.qpos[qm] = device_to_joint(theta_m[k])
            data.qpos[qs] = device_to_joint(theta_s[k])
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            scene = renderer.scene
            scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            _add_ink(scene, world, ink_xy[ink_t <= t], float(height_mm))
            frames[f] = renderer.render()
    finally:
        renderer.close()
    return frames


def _thin(xy: np.ndarray, step_mm: float) -> np.ndarray:
    """Indices of ``xy`` (K, 2) keeping a point once the path has moved ``step_mm`` from the last kept."""
    if len(xy) == 0:
        return np.zeros(0, dtype=int)
    keep, last = [0], xy[0]
    for k in range(1, len(xy)):
        if np.abs(xy[k] - last).max() >= step_mm:
            keep.append(k)
            last = xy[k]
    return np.asarray(keep)


def render_run(run, *, duration_s: float | None = None, **kw) -> np.ndarray:
    """Frames of a recorded run: an ``autonomy.Trial`` (slave writing alone; the master idle) or a
    ``data.Demo`` (teleoperation: master and slave). duration_s: only the first seconds.
    Other keywords go to ``render_angles`` (fps, view, height, width)."""
    if hasattr(run, "slave") and hasattr(run, "ink_t_s"):  # autonomy.Trial: 20 ms logs, 1 kHz ink
        t = np.asarray(run.t_s)
        period = float(t[1] - t[0]) if len(t) > 1 else MODEL_PERIOD_S
        theta_s, theta_m, ink_t, ink_xy = np.asarray(run.slave)[:, :3], None, run.ink_t_s, run.ink_xy_mm
    elif hasattr(run, "theta_s") and hasattr(run, "pen_xy_mm"):  # data.Demo
        period, theta_s, theta_m = float(run.period_s), run.theta_s, run.theta_m
        ink = np.asarray(run.f_contact_n) > INK_THRESHOLD_N
        ink_t, ink_xy = np.flatnonzero(ink) * period, np.asarray(run.pen_xy_mm)[ink]
    else:
        raise TypeError(f"run must be an autonomy.Trial or a data.Demo, got {type(run).__name__}")
    if duration_s is not None:
        if not (np.isfinite(duration_s) and duration_s > 0):
            raise ValueError(f"duration_s = {duration_s!r} s must be positive")
        n = max(1, int(round(duration_s / period)))
        theta_s = theta_s[:n]
        theta_m = None if theta_m is None else theta_m[:n]
    return render_angles(
        theta_s, period, float(run.paper_height_mm), theta_m=theta_m, ink_t_s=ink_t, ink_xy_mm=ink_xy, **kw
    )


def _frames(frames) -> np.ndarray:
    a = np.asarray(frames)
    if a.ndim != 4 or a.shape[-1] != 3 or len(a) == 0 or a.dtype != np.uint8:
        raise ValueError(f"frames must be uint8 (F >= 1, H, W, 3) RGB images, got {a.dtype} {a.shape}")
    if a.shape[1] % 2 or a.shape[2] % 2:
        raise ValueError(f"frame size {a.shape[2]}x{a.shape[1]} px: H.264 needs even width and height")
    return a


def write_mp4(frames, path: str | Path, fps: float = 12.5, quality: int = 23) -> Path:
    """Write ``frames`` (F, H, W, 3) uint8 as an H.264 MP4 at ``fps`` to ``path``, atomically.

    quality: x264's constant rate factor (18 sharp and large, 28 small and soft). Uses the
    ffmpeg binary of ``imageio-ffmpeg``. Returns the path.
    """
    frames, fps = _frames(frames), _check_fps(fps)
    if not (isinstance(quality, (int, np.integer)) and 0 <= quality <= 51):
        raise ValueError(f"quality = {quality!r}; allowed: integers in [0, 51] (x264 CRF)")
    try:
        import imageio_ffmpeg
    except ImportError as err:  # a dependency, but say what to do
        raise RenderError("writing MP4 needs imageio-ffmpeg: pip install 'imageio-ffmpeg>=0.5'") from err
    h, w = frames.shape[1:3]

    def write(tmp: str) -> None:
        gen = imageio_ffmpeg.write_frames(
            tmp,
            (w, h),
            fps=fps,
            codec="libx264",
            pix_fmt_out="yuv420p",
            output_params=["-crf", str(int(quality)), "-movflags", "+faststart", "-f", "mp4"],
            macro_block_size=2,
            ffmpeg_log_level="error",
        )
        gen.send(None)
        for frame in frames:
            gen.send(np.ascontiguousarray(frame))
        gen.close()

    return atomic_write(path, write, suffix=".mp4")


def animate_frames(frames, fps: float = 12.5, *, width: int | None = None, quality: int = 23):
    """An ``IPython.display.Video`` of ``frames`` (F, H, W, 3) uint8, the MP4 embedded in the notebook
    (no file beside it). width: the player's width [px] (default the frames')."""
    import tempfile

    from IPython.display import Video

    frames = _frames(frames)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_mp4(frames, Path(tmp) / "run.mp4", fps, quality)
        data = path.read_bytes()
    return Video(
        data, embed=True, mimetype="video/mp4", width=width or frames.shape[2], html_attributes="controls loop"
    )


def animate_run(run, *, fps: float = 12.5, duration_s: float | None = None, quality: int = 23, **kw):
    """Render a Trial or a Demo (``render_run``) and embed it as a video (``animate_frames``)."""
    return animate_frames(render_run(run, fps=fps, duration_s=duration_s, **kw), fps, quality=quality)
