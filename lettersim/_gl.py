"""Choose MuJoCo's offscreen OpenGL backend before mujoco is first imported.

MuJoCo reads ``MUJOCO_GL`` once, at import. We keep a value the user set; otherwise we take
EGL (Mesa's llvmpipe on a CPU machine) when its libraries are present, and OSMesa when only
that is, so that rendering works headless without the user having to know the difference.
"""

from __future__ import annotations

import ctypes.util
import glob
import os

__all__ = ["choose_backend"]


def _egl_available() -> bool:
    vendors = glob.glob("/usr/share/glvnd/egl_vendor.d/*.json") + glob.glob("/etc/glvnd/egl_vendor.d/*.json")
    return ctypes.util.find_library("EGL") is not None and bool(vendors)


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` if unset and return the backend in use."""
    if "MUJOCO_GL" not in os.environ:
        if not _egl_available() and ctypes.util.find_library("OSMesa") is not None:
            os.environ["MUJOCO_GL"] = "osmesa"
        else:
            os.environ["MUJOCO_GL"] = "egl"
    return os.environ["MUJOCO_GL"]
