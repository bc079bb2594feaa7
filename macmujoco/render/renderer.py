"""Headless offscreen rendering of any ``mujoco.MjModel`` / ``MjData``.

:class:`OffscreenRenderer` wraps one ``mujoco.Renderer`` (one OpenGL context, created
once and reused for every frame) and returns RGB frames as ``uint8`` arrays of shape
(height, width, 3) from a named camera of the model or from the free camera.

By default the scene is set up for fast software rendering (Mesa llvmpipe through EGL
or OSMesa): no multisample anti-aliasing, coarser tessellation of round primitives,
and shadows, reflections, the skybox, haze and fog turned off. Pass ``fast=False`` to keep the model's visual settings.

The OpenGL backend is chosen by :mod:`macmujoco._gl` when ``macmujoco`` is imported
(EGL, then OSMesa, when ``MUJOCO_GL`` is unset and there is no display). If that failed,
or if ``mujoco`` was imported before ``macmujoco`` and therefore bound itself to the
default (windowed) backend, creating a renderer raises a ``RuntimeError`` that says what
to do.
"""

from __future__ import annotations

import os
import sys
from types import EllipsisType
from typing import Any

import mujoco
import numpy as np

from macmujoco import _gl

#: The largest width or height accepted, in pixels (an 8K frame).
MAX_SIZE = 8192

#: Scene render flags switched off by ``fast=True`` (costly with software OpenGL).
FAST_OFF_FLAGS = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
    mujoco.mjtRndFlag.mjRND_HAZE,
    mujoco.mjtRndFlag.mjRND_FOG,
)

#: Tessellation of spheres/cylinders/capsules with ``fast=True`` (MuJoCo's default: 28, 16).
FAST_SLICES, FAST_STACKS = 16, 8

_HEADLESS = ("egl", "osmesa")


def camera_names(model: mujoco.MjModel) -> list[str]:
    """Names of the model's cameras, in id order (unnamed cameras appear as ``"#<id>"``)."""
    out = []
    for i in range(model.ncam):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i)
        out.append(name if name else f"#{i}")
    return out


def resolve_camera(model: mujoco.MjModel, camera: str | int | None) -> int:
    """Return the camera id for ``camera`` (a name, an id, or None / -1 = free camera).

    Raises a ValueError naming the bad camera and listing the valid names.
    """
    if camera is None:
        return -1
    valid = camera_names(model)
    if isinstance(camera, (int, np.integer)) and not isinstance(camera, bool):
        if -1 <= int(camera) < model.ncam:
            return int(camera)
        raise ValueError(
            f"camera id {int(camera)} is out of range; allowed: -1 (free camera) or "
            f"0..{model.ncam - 1} {valid}"
        )
    if isinstance(camera, str):
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id >= 0:
            return int(cam_id)
        if camera.startswith("#") and camera[1:].isdigit() and int(camera[1:]) < model.ncam:
            return int(camera[1:])
        raise ValueError(
            f"unknown camera {camera!r}; the model's cameras are {valid} "
            "(or None for the free camera)"
        )
    raise ValueError(
        f"camera={camera!r} must be a camera name, an integer id or None; cameras: {valid}"
    )


def check_size(width: Any, height: Any) -> tuple[int, int]:
    """Validate a frame size in pixels; return ``(width, height)`` as ints."""
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise ValueError(f"{name}={v!r} must be an integer number of pixels in [1, {MAX_SIZE}]")
        if not 1 <= v <= MAX_SIZE:
            raise ValueError(f"{name}={v!r} is out of range; allowed: [1, {MAX_SIZE}] pixels")
    return int(width), int(height)


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``"WxH"`` (e.g. ``"320x240"``) into ``(width, height)`` pixels."""
    parts = str(text).lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise ValueError(f"size {text!r} must look like WIDTHxHEIGHT, e.g. 320x240")
    return check_size(int(parts[0]), int(parts[1]))


def _rebind_headless(gl_module: Any, backend: str) -> None:
    """Point MuJoCo's offscreen renderer at the headless ``backend`` (egl or osmesa)."""
    if "OpenGL" in sys.modules:
        platform = os.environ.get("PYOPENGL_PLATFORM", "")
        if platform.lower() != backend:
            raise ImportError(f"PyOpenGL was already imported for platform {platform!r}")
    if backend == "egl":
        from mujoco.egl import GLContext
    else:
        from mujoco.osmesa import GLContext
    gl_module.GLContext = GLContext
    gl_module._MUJOCO_GL = backend


def check_backend() -> None:
    """Make sure offscreen rendering can work, or raise a RuntimeError saying what to do.

    * No headless OpenGL library: the install hint of :mod:`macmujoco._gl`.
    * ``mujoco`` imported before ``macmujoco`` while ``MUJOCO_GL`` was unset and there is
      no display: MuJoCo then bound itself to GLFW, which needs a window system. The
      renderer is re-pointed at the backend macmujoco chose (EGL/OSMesa) when that is
      still possible (PyOpenGL not yet loaded for another platform); otherwise the error
      says to import macmujoco first or to set ``MUJOCO_GL``.
    """
    _gl.require_backend()
    gl_module = sys.modules.get("mujoco.rendering.classic.gl_context")
    if gl_module is None:
        return
    bound = getattr(gl_module, "_MUJOCO_GL", "")
    wanted = os.environ.get("MUJOCO_GL", "").lower().strip()
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if bound not in ("", "glfw") or has_display or wanted == bound:
        return
    if wanted in _HEADLESS:
        try:
            _rebind_headless(gl_module, wanted)
            return
        except (ImportError, OSError, AttributeError) as exc:
            reason = f" (switching to {wanted} failed: {exc})"
    else:
        reason = ""
    raise RuntimeError(
        "Offscreen rendering is unavailable: `mujoco` was imported before `macmujoco` "
        "while MUJOCO_GL was unset and there is no display, so MuJoCo bound itself to "
        f"GLFW (a window system){reason}. Import macmujoco before mujoco, or set "
        f"MUJOCO_GL={wanted if wanted in _HEADLESS else 'egl'} in the environment before "
        "starting Python."
    )


class OffscreenRenderer:
    """Renders RGB frames of one model at a fixed size; reuse it for every frame.

    Args:
        model: the compiled model. Its offscreen framebuffer size
            (``model.vis.global_.offwidth/offheight``) is enlarged to ``width`` x
            ``height`` when smaller, only while the OpenGL context is created; the model
            is left unchanged.
        width, height: frame size in pixels.
        camera: default camera: a name, an id, or None for the free camera.
        fast: no multisample anti-aliasing (``offsamples=0``: 2-4x cheaper frames with
            software OpenGL), round primitives with at most ``FAST_SLICES`` slices and
            ``FAST_STACKS`` stacks (about 30% cheaper), no shadows, reflections, skybox,
            haze or fog. These settings are read when the OpenGL context is made; the
            model itself is left unchanged.
        rangefinders: draw rangefinder rays (off by default: clutter in videos).
        max_geom: capacity of the scene (geoms drawn per frame).
    """

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240, *,
                 camera: str | int | None = None, fast: bool = True,
                 rangefinders: bool = False, max_geom: int = 10000) -> None:
        self.width, self.height = check_size(width, height)
        self.model = model
        self.camera_id = resolve_camera(model, camera)
        check_backend()
        vis, quality = model.vis.global_, model.vis.quality
        saved = (int(vis.offwidth), int(vis.offheight), int(quality.offsamples),
                 int(quality.numslices), int(quality.numstacks))
        vis.offwidth = max(saved[0], self.width)
        vis.offheight = max(saved[1], self.height)
        if fast:
            quality.offsamples = 0
            quality.numslices = min(saved[3], FAST_SLICES)
            quality.numstacks = min(saved[4], FAST_STACKS)
        try:
            self._renderer = mujoco.Renderer(model, height=self.height, width=self.width,
                                             max_geom=max_geom)
        except Exception as exc:  # the GL library is present but no context can be made
            backend = os.environ.get("MUJOCO_GL", "<unset>")
            hint = ("" if backend.lower() in _HEADLESS else
                    " Without a display, set MUJOCO_GL=egl (or osmesa) before importing mujoco.")
            raise RuntimeError(
                f"could not create an OpenGL context for offscreen rendering with "
                f"MUJOCO_GL={backend}: {exc}.{hint} System packages: Debian/Ubuntu "
                "`apt-get install libegl1 libgl1` (EGL) or `apt-get install libosmesa6` "
                "(OSMesa)."
            ) from exc
        finally:  # these fields are read only when the context is made: leave the model as it was
            (vis.offwidth, vis.offheight, quality.offsamples, quality.numslices,
             quality.numstacks) = saved
        self._free = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(model, self._free)
        self._fixed = mujoco.MjvCamera()
        self._fixed.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.option = mujoco.MjvOption()
        self.option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = int(bool(rangefinders))
        if fast:
            flags = self._renderer.scene.flags
            for flag in FAST_OFF_FLAGS:
                flags[flag] = 0
        self._closed = False

    @property
    def scene(self) -> mujoco.MjvScene:
        """The ``MjvScene`` (set ``scene.flags`` or add geoms between update and render)."""
        return self._renderer.scene

    def _mjv_camera(self, cam_id: int) -> mujoco.MjvCamera:
        if cam_id == -1:
            return self._free
        self._fixed.fixedcamid = cam_id
        return self._fixed

    def render(self, data: mujoco.MjData, camera: str | int | None | EllipsisType = ...,
               *, out: np.ndarray | None = None) -> np.ndarray:
        """Render ``data`` and return a new ``uint8`` array (height, width, 3).

        ``data`` must be forward-computed (after ``mj_forward`` or ``mj_step``): frames
        show the body poses in ``data.xpos``/``xmat``, not ``qpos``.

        ``camera`` overrides the default camera for this frame (a name, an id, or None
        for the free camera). ``out``: optional preallocated C-contiguous uint8 array
        of that shape to fill and return instead of a new array.
        """
        if self._closed:
            raise RuntimeError("render() called after close()")
        cam_id = self.camera_id if camera is ... else resolve_camera(self.model, camera)
        self._renderer.update_scene(data, self._mjv_camera(cam_id), self.option)
        return self._renderer.render(out=out)

    def close(self) -> None:
        """Free the OpenGL context (idempotent)."""
        if not self._closed:
            self._renderer.close()
            self._closed = True

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        if not getattr(self, "_closed", True):
            self.close()
