"""Choose MuJoCo's offscreen OpenGL backend, per operating system, before mujoco is imported.

MuJoCo reads ``MUJOCO_GL`` once, at import, and accepts per OS (``mujoco/rendering/classic/
gl_context.py`` of mujoco 4.0): Linux ``egl``, ``osmesa``, ``glx``/``glfw``; macOS ``cgl``
(offscreen through Apple's OpenGL framework, no window) or ``glfw``; Windows ``glfw`` (``wgl``
is accepted and also goes through GLFW). We keep a value the user set; otherwise we take

- Linux: EGL (Mesa's llvmpipe on a CPU machine) when its libraries are present, else OSMesa;
- macOS: CGL when the OpenGL framework is found, else GLFW;
- Windows: GLFW (a hidden window on the desktop's OpenGL driver).

On Linux with neither library, ``MUJOCO_GL`` stays unset (importing lettersim and simulating
need no OpenGL) and ``require_backend`` raises ``GLUnavailable`` naming what to install.
"""

from __future__ import annotations

import ctypes.util
import glob
import os
import sys

__all__ = ["GLUnavailable", "choose_backend", "install_hint", "require_backend"]


class GLUnavailable(RuntimeError):
    """No offscreen OpenGL backend was found; the message says what to install."""


_LINUX_HINT = (
    "Offscreen rendering on Linux needs EGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri libopengl0 libgbm1) or OSMesa (apt-get install libosmesa6); lettersim picks "
    "whichever is installed, or set MUJOCO_GL before importing lettersim."
)
_HINTS = {
    "linux": _LINUX_HINT,
    "darwin": "Offscreen rendering on macOS uses Apple's OpenGL framework (MUJOCO_GL=cgl) or GLFW "
    "(MUJOCO_GL=glfw; pip install glfw).",
    "win32": "Offscreen rendering on Windows uses GLFW (MUJOCO_GL=glfw; pip install glfw) and the "
    "graphics card's OpenGL driver (update the driver if a context cannot be made).",
}


def _system() -> str:
    return "linux" if sys.platform.startswith("linux") else sys.platform


def install_hint(system: str | None = None) -> str:
    """What to install for offscreen rendering on ``system`` (default: this one)."""
    return _HINTS.get(system or _system(), _LINUX_HINT)


def _egl_available() -> bool:
    vendors = glob.glob("/usr/share/glvnd/egl_vendor.d/*.json") + glob.glob("/etc/glvnd/egl_vendor.d/*.json")
    return ctypes.util.find_library("EGL") is not None and bool(vendors)


def _osmesa_available() -> bool:
    return ctypes.util.find_library("OSMesa") is not None


def _pick(system: str) -> str | None:
    """The backend for ``system`` from the libraries found, or None when there is none."""
    if system == "darwin":
        return "cgl" if ctypes.util.find_library("OpenGL") is not None else "glfw"
    if system == "win32":
        return "glfw"
    if _egl_available():
        return "egl"
    if _osmesa_available():
        return "osmesa"
    return None


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` if unset and return the backend in use ("" when none was found)."""
    if "MUJOCO_GL" not in os.environ:
        backend = _pick(_system())
        if backend is not None:
            os.environ["MUJOCO_GL"] = backend
    return os.environ.get("MUJOCO_GL", "")


def require_backend() -> str:
    """The backend in use; raises ``GLUnavailable`` with what to install when there is none."""
    backend = os.environ.get("MUJOCO_GL", "")
    if backend == "" and _pick(_system()) is None:
        raise GLUnavailable(f"no offscreen OpenGL backend found (MUJOCO_GL is unset). {install_hint()}")
    return backend
