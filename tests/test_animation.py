"""Videos of recorded runs: frames rendered from joint angles, a valid MP4, an embedded video."""

import re

import imageio_ffmpeg
import numpy as np
import pytest

from lettersim._io import NotWritableError
from lettersim.animation import animate_frames, render_angles, render_run, write_mp4
from lettersim.autonomy import Trial
from lettersim.operator import LETTER_A
from lettersim.operator.teleop import start_pose


def _frames(n=7, h=32, w=48):
    """n frames, each a different flat colour, with a moving bright square."""
    frames = np.zeros((n, h, w, 3), dtype=np.uint8)
    for i in range(n):
        frames[i] = (20 * i, 100, 200 - 20 * i)
        frames[i, 4:12, 2 + 4 * i : 10 + 4 * i] = 255
    return frames


def _probe(path):
    """(frames, (width, height), fps) as ffmpeg reads the file back."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    n = sum(1 for _ in reader)
    return n, tuple(meta["size"]), meta["fps"]


def test_write_mp4_is_a_valid_video_of_the_frames(tmp_path):
    path = write_mp4(_frames(), tmp_path / "sub" / "clip.mp4", fps=10)
    assert path == tmp_path / "sub" / "clip.mp4"
    head = path.read_bytes()[:12]
    assert head[4:8] == b"ftyp"  # an ISO base media (MP4) file
    n, size, fps = _probe(path)
    assert (n, size, fps) == (7, (48, 32), 10.0)
    assert not list(path.parent.glob(".*.tmp*"))  # the temporary file was renamed, none left over


def test_write_mp4_bad_input_errors(tmp_path):
    good = _frames()
    for bad, match in (
        (good.astype(float), "uint8"),
        (good[0], "uint8"),
        (good[:0], "uint8"),
        (good[..., :2], "uint8"),
        (_frames(h=33), "even width and height"),
    ):
        with pytest.raises(ValueError, match=match):
            write_mp4(bad, tmp_path / "x.mp4")
    for fps in (0, 61, float("nan"), "10"):
        with pytest.raises(ValueError, match="fps"):
            write_mp4(good, tmp_path / "x.mp4", fps=fps)
    with pytest.raises(ValueError, match="quality"):
        write_mp4(good, tmp_path / "x.mp4", quality=60)
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(NotWritableError, match=re.escape(str(tmp_path / "file"))):  # names the path
        write_mp4(good, tmp_path / "file" / "x.mp4")
    assert not (tmp_path / "x.mp4").exists()


def test_animate_frames_embeds_the_mp4():
    video = animate_frames(_frames(), fps=5)
    html = video._repr_html_()
    assert "data:video/mp4;base64," in html and "<video" in html


def _trial(n=25, height_mm=40.0):
    """A synthetic 20 ms Trial: joint 1 swings by 0.3 rad, ink along a line from the 10th tick."""
    theta0 = start_pose([height_mm])[0]
    theta = np.tile(theta0, (n, 1))
    theta[:, 0] += np.linspace(0.0, 0.3, n)
    slave = np.concatenate([theta, np.zeros((n, 6))], axis=1)
    k = np.arange(200, n * 20)
    ink_xy = np.stack([np.linspace(-10, 10, len(k)), np.zeros(len(k))], axis=1)
    return Trial(
        height_mm, ink_xy, np.ones(len(k)), k * 1e-3, LETTER_A.strokes_mm,
        np.arange(n) * 0.02, slave, slave.copy(), np.zeros(n),
    )  # fmt: skip


def test_render_run_follows_the_recorded_angles():
    trial = _trial()
    frames = render_run(trial, fps=10, height=64, width=80)
    assert frames.shape == (5, 64, 80, 3) and frames.dtype == np.uint8  # 0.5 s at 10 frames/s
    assert frames.std() > 5  # a picture, not a blank frame
    assert np.abs(frames[0].astype(int) - frames[-1]).mean() > 1  # the arm moved
    short = render_run(trial, fps=10, height=64, width=80, duration_s=0.2)
    assert len(short) == 2
    np.testing.assert_array_equal(short[0], frames[0])  # replayed, not simulated: the same pose, the same picture


def test_render_angles_draws_the_ink_laid_so_far():
    trial = _trial(n=50)
    kw = dict(fps=5, height=120, width=160, view="paper")
    inked = render_angles(trial.slave, 0.02, 40.0, ink_t_s=trial.ink_t_s, ink_xy_mm=trial.ink_xy_mm, **kw)
    dry = render_angles(trial.slave, 0.02, 40.0, **kw)
    assert np.array_equal(inked[0], dry[0])  # no ink before 0.2 s
    blue = [((f[..., 2].astype(int) - f[..., 0] > 40) & (f[..., 0] < 80)).sum() for f in (inked[-1], dry[-1])]
    assert blue[0] > blue[1] + 10  # a 20 mm line of 0.8 mm radius


def test_render_bad_input():
    trial = _trial()
    with pytest.raises(ValueError, match=r"theta_s must have shape \(T, 3\)"):
        render_angles(np.zeros(10), 0.02, 40.0)
    with pytest.raises(ValueError, match=r"theta_m must have shape \(25, 3\)"):
        render_angles(trial.slave, 0.02, 40.0, theta_m=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        render_angles(np.full((4, 3), np.nan), 0.02, 40.0)
    with pytest.raises(ValueError, match="period_s"):
        render_angles(trial.slave, 0.0, 40.0)
    with pytest.raises(ValueError, match="both ink_t_s and ink_xy_mm"):
        render_angles(trial.slave, 0.02, 40.0, ink_t_s=trial.ink_t_s)
    with pytest.raises(ValueError, match="ink_xy_mm must have shape"):
        render_angles(trial.slave, 0.02, 40.0, ink_t_s=trial.ink_t_s, ink_xy_mm=trial.ink_xy_mm[:5])
    with pytest.raises(ValueError, match="fps"):
        render_angles(trial.slave, 0.02, 40.0, fps=0.5)
    with pytest.raises(ValueError, match="more than"):
        render_angles(np.zeros((100_000, 3)), 0.02, 40.0, fps=60)
    with pytest.raises(TypeError, match="Trial or a data.Demo"):
        render_run(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="duration_s"):
        render_run(trial, duration_s=-1.0)
