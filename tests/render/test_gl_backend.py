"""Headless OpenGL backend selection (macmujoco._gl) and the renderer's backend checks.

Selection happens at import time, so each case runs in a fresh interpreter with a
controlled environment.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from macmujoco import _gl

_GL_VARS = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")
_SCENE = "<mujoco><worldbody><geom type='box' size='.1 .1 .1' rgba='1 0 0 1'/></worldbody></mujoco>"
_RENDER = (
    "from macmujoco.render import OffscreenRenderer\n"
    f"m = mujoco.MjModel.from_xml_string({_SCENE!r})\n"
    "d = mujoco.MjData(m)\n"
    "mujoco.mj_forward(m, d)\n"
    "with OffscreenRenderer(m, 32, 24) as r:\n"
    "    f = r.render(d)\n"
    "print('frame', f.shape, f.dtype, int(f[..., 0].max()) > 50)\n"
)


def _run(code: str, **env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if k not in _GL_VARS}
    clean.update(env)
    return subprocess.run([sys.executable, "-c", code], env=clean, capture_output=True,
                          text=True, timeout=60)


def test_headless_default_is_egl():
    out = _run("import os, macmujoco\n"
               "print(os.environ['MUJOCO_GL'], os.environ['PYOPENGL_PLATFORM'], "
               "macmujoco._gl.chosen)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["egl", "egl", "egl"]


def test_user_choice_is_respected():
    out = _run("import os, macmujoco\nprint(os.environ['MUJOCO_GL'], macmujoco._gl.chosen)",
               MUJOCO_GL="osmesa")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["osmesa", "None"]


def test_display_keeps_mujoco_default():
    out = _run("import os, macmujoco\nprint(os.environ.get('MUJOCO_GL'), macmujoco._gl.chosen)",
               DISPLAY=":0")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["None", "None"]


def test_render_headless_in_clean_process():
    out = _run("import macmujoco, mujoco\n" + _RENDER)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["frame", "(24,", "32,", "3)", "uint8", "True"]


def test_mujoco_imported_first_is_recovered():
    # `import mujoco` before macmujoco binds MuJoCo to GLFW (no display here); the
    # renderer switches it to the EGL backend macmujoco selected.
    out = _run("import mujoco\nimport macmujoco\n" + _RENDER)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == "True", out.stdout


def test_mujoco_imported_first_unrecoverable_gives_clear_error():
    code = (
        "import mujoco\nimport macmujoco\nimport macmujoco.render.renderer as R\n"
        "def fail(*a):\n    raise ImportError('simulated')\n"
        "R._rebind_headless = fail\n" + _RENDER
    )
    out = _run(code)
    assert out.returncode != 0
    assert "RuntimeError" in out.stderr and "imported before `macmujoco`" in out.stderr
    assert "MUJOCO_GL=egl" in out.stderr and "simulated" in out.stderr


def test_no_library_gives_install_hint(monkeypatch):
    for var in _GL_VARS:
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(_gl, "_loadable", lambda *names: False)
    monkeypatch.setattr(_gl, "chosen", None)
    monkeypatch.setattr(_gl, "problem", None)
    assert _gl.select_backend() is None
    assert "MUJOCO_GL" not in os.environ
    with pytest.raises(RuntimeError, match="apt-get install libegl1.*libosmesa6"):
        _gl.require_backend()
    from macmujoco.render.renderer import check_backend

    with pytest.raises(RuntimeError, match="Offscreen rendering is unavailable"):
        check_backend()


def test_osmesa_fallback_when_no_egl(monkeypatch):
    for var in _GL_VARS:
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(_gl, "_loadable", lambda *names: "OSMesa" in names)
    monkeypatch.setattr(_gl, "chosen", None)
    monkeypatch.setattr(_gl, "problem", None)
    assert _gl.select_backend() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa" and os.environ["PYOPENGL_PLATFORM"] == "osmesa"
