"""The offscreen OpenGL backend is chosen per operating system unless MUJOCO_GL is set."""

import ctypes.util

import pytest

from lettersim import _gl


@pytest.fixture
def system(monkeypatch):
    """Pretend to be on another OS with the given shared libraries installed."""
    monkeypatch.setenv("MUJOCO_GL", "unset-by-the-test")  # records the real value, restored after the test
    monkeypatch.delenv("MUJOCO_GL")

    def pretend(platform: str, libraries=(), egl_vendor: bool = True):
        monkeypatch.setattr(_gl.sys, "platform", platform)
        monkeypatch.setattr(ctypes.util, "find_library", lambda name: f"lib{name}.so" if name in libraries else None)
        monkeypatch.setattr(
            _gl.glob, "glob", lambda pattern: ["/usr/share/glvnd/egl_vendor.d/50_mesa.json"] * egl_vendor
        )

    return pretend


@pytest.mark.parametrize(
    ("platform", "libraries", "expected"),
    [
        ("linux", ("EGL", "OSMesa"), "egl"),
        ("linux", ("OSMesa",), "osmesa"),
        ("darwin", ("OpenGL",), "cgl"),
        ("darwin", (), "glfw"),
        ("win32", (), "glfw"),
    ],
)
def test_backend_per_os(system, monkeypatch, platform, libraries, expected):
    system(platform, libraries)
    assert _gl.choose_backend() == expected
    assert _gl.os.environ["MUJOCO_GL"] == expected
    assert _gl.require_backend() == expected


def test_egl_library_without_a_vendor_file_falls_back_to_osmesa(system):
    system("linux", ("EGL", "OSMesa"), egl_vendor=False)
    assert _gl.choose_backend() == "osmesa"


def test_the_users_choice_is_kept(system, monkeypatch):
    system("darwin", ("OpenGL",))
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    assert _gl.choose_backend() == "glfw"


def test_nothing_found_on_linux_names_what_to_install(system):
    system("linux", ())
    assert _gl.choose_backend() == ""
    assert "MUJOCO_GL" not in _gl.os.environ  # importing lettersim still works; only rendering needs GL
    with pytest.raises(_gl.GLUnavailable) as err:
        _gl.require_backend()
    msg = str(err.value)
    assert "apt-get install libegl1" in msg and "libosmesa6" in msg


def test_render_error_names_what_to_install(system):
    from lettersim.render import RenderError, _renderer

    system("linux", ())
    with pytest.raises(RenderError, match="libosmesa6"):
        _renderer(None, 10, 10)


@pytest.mark.parametrize(("platform", "words"), [("darwin", "cgl"), ("win32", "pip install glfw")])
def test_hints_per_os(platform, words):
    assert words in _gl.install_hint(platform)
