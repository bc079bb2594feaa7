"""The base of every MuJoCo-backed environment: a :class:`~macmujoco.envs.base.MacroEnv`
whose world is a :class:`~macmujoco.sim.simulation.Simulation`.

It sits between :class:`MacroEnv` and each domain's env as Gymnasium's
``mujoco_env.MujocoEnv`` sits between ``gym.Env`` and each env, and holds once what
every MuJoCo env needs besides its task: the simulation and its clocks, the checks of
the render options, the offscreen renderer, the standard overlay (each agent's
macro-action and status, the tick and the return), the video frame hook and
:meth:`close`.

A subclass calls ``super().__init__(...)`` with the render options, builds its scene
and hands the simulation to :meth:`MujocoMacroEnv._use_simulation`, then implements
the :class:`MacroEnv` hooks as any env; :meth:`_decorate` may draw more on each frame.

Render options (every MuJoCo env takes them): ``render_size`` (width, height px),
``camera`` (one of :attr:`cameras`), ``overlay`` (draw the standard overlay on rendered
frames), ``frame_callback`` (called as ``frame_callback(env)`` every ``frame_every``
control updates inside a tick: smooth videos; ``env.sim.control_hooks`` is there for
other tools).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from macmujoco.checks import check_choice, check_int_range
from macmujoco.envs.base import MacroEnv
from macmujoco.render.overlay import agent_labels, draw_overlay

if TYPE_CHECKING:
    from macmujoco.render.renderer import OffscreenRenderer
    from macmujoco.sim.simulation import Simulation


def check_render_size(size: Any) -> tuple[int, int]:
    """``size`` as (width, height) pixels, else a ValueError naming ``render_size``."""
    from macmujoco.render.renderer import check_size  # the renderer: only when rendering

    try:
        w, h = size
    except (TypeError, ValueError):
        raise ValueError(f"render_size={size!r} must be (width, height) in pixels") from None
    return check_size(w, h)


class MujocoMacroEnv(MacroEnv):
    """A :class:`MacroEnv` on a MuJoCo simulation (see the module docstring)."""

    #: cameras of the scene that ``camera=`` may name
    cameras: ClassVar[tuple[str, ...]] = ("overview", "perspective")
    #: the physics timesteps (s) this domain's scene was validated at, (lowest, highest):
    #: its tests and scripted policies' results hold there (issue 15). Outside it the
    #: constructor raises a ValueError naming the range, unless it is given
    #: ``allow_unvalidated_timestep=True`` (then a warning).
    validated_timesteps: ClassVar[tuple[float, float]] = (0.01, 0.01)
    backend = "mujoco"
    sim: Simulation

    def __init__(self, *, actions: str = "macro", horizon: int = 100,
                 render_mode: str | None = None,
                 render_size: tuple[int, int] = (640, 480), camera: str = "overview",
                 overlay: bool = False, frame_callback: Callable[[Any], None] | None = None,
                 frame_every: int = 1) -> None:
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode)
        check_choice("camera", camera, self.cameras)
        if frame_callback is not None and not callable(frame_callback):
            raise ValueError(f"frame_callback={frame_callback!r} must be callable(env) or None")
        self.frame_every = check_int_range("frame_every", frame_every, 1, 10**6)
        self.render_size = check_render_size(render_size)
        self.camera = camera
        self.overlay = bool(overlay)
        self._frame_callback = frame_callback
        self._frame_count = 0
        self._renderer: OffscreenRenderer | None = None

    @classmethod
    def check_timestep(cls, physics_timestep: float, allow_unvalidated: bool = False) -> None:
        """ValueError (a ``UserWarning`` when ``allow_unvalidated``) when
        ``physics_timestep`` (s) lies outside :attr:`validated_timesteps`."""
        lo, hi = cls.validated_timesteps
        if isinstance(physics_timestep, (int, float)) and not isinstance(physics_timestep, bool) \
                and lo * (1 - 1e-9) <= physics_timestep <= hi * (1 + 1e-9):
            return
        span = f"{lo:g} s" if lo == hi else f"[{lo:g}, {hi:g}] s"
        msg = (f"physics_timestep={physics_timestep!r} is outside the timesteps {cls.__name__} "
               f"was validated at ({span}); pass allow_unvalidated_timestep=True to run it "
               f"anyway")
        if not allow_unvalidated:
            raise ValueError(msg)
        import warnings
        warnings.warn(msg, UserWarning, stacklevel=3)

    def _use_simulation(self, sim: Simulation) -> Simulation:
        """Make ``sim`` this env's world (call once, from ``__init__``); returns it."""
        self.sim = sim
        if self._frame_callback is not None:
            sim.control_hooks.append(self._frame_hook)
        return sim

    # ------------------------------------------------------------------ ticks
    def reset(self, seed: int | None = None, options: dict | None = None):
        self._frame_count = 0
        return super().reset(seed=seed, options=options)

    def step(self, actions: dict[str, int]):
        self._frame_count = 0  # frame_every counts the control updates of each tick
        return super().step(actions)

    def _frame_hook(self, sim: Simulation) -> None:
        self._frame_count += 1
        if self._frame_count % self.frame_every == 0:
            self._frame_callback(self)

    # ----------------------------------------------------------------- render
    def _render_frame(self) -> np.ndarray:
        if self._renderer is None:
            from macmujoco.render.renderer import OffscreenRenderer  # only when rendering

            w, h = self.render_size
            self._renderer = OffscreenRenderer(self.sim.model, w, h, camera=self.camera)
        frame = self._renderer.render(self.sim.data)  # a new array
        if self.overlay:
            frame = draw_overlay(frame, agent_labels(self, self._infos()), tick=self.tick,
                         episode_return=self.episode_return, copy=False)
        return self._decorate(frame)

    def _decorate(self, frame: np.ndarray) -> np.ndarray:
        """Draw what the domain adds to every rendered frame (in place); returns it."""
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
