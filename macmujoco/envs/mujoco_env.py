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

Faults (every MuJoCo env): a robot that has tipped over (base tilted more than 30
degrees), has left the arena (centre beyond the walls) or whose arm lost its grasp of
the tool it carried ends its macro-action FAILED with that reason (``env.reason(agent)``; class code
``infos[agent]["mac_reason"]`` 5, 6 or 7) (``"tipped over (...)"``, ``"left the arena (...)"``, ``"lost grasp: ..."``; see
:data:`macmujoco.status.FAULTS`), instead of a stall's "blocked". What follows is
decided by the physical state, not by a latch: while the robot stays tipped or
outside, each later macro-action of it ends FAILED with the same reason in its first
control period (so in the tick it is chosen; the agent is ready again next tick and
every choice fails at once), and the episode goes on (the team may still finish
without it; rewards and horizon unchanged). A robot that rights itself or is put back
inside acts again. A lost grasp ends only that macro-action; the tool lies where it fell.

Instability (every MuJoCo env): a tick whose physics raises
:class:`~macmujoco.errors.SimulationInstabilityError` (a MuJoCo warning or non-finite
state; about 1 in 1000 random-policy Warehouse episodes, when a dropped tool hits the
floor) does not escape ``step``: the simulation is put back to the state at the tick's
start (so ``render`` and ``state()`` stay finite), every running macro-action ends
FAILED with the reason ``"simulation unstable: <the error's message>"``
(``env.reason(agent)``; ``mac_reason`` code 8), and the episode ends truncated (reward 0,
every agent truncated, not terminated; the observations those of the tick's start) with
``infos[agent]["unstable"]`` True (a key only that step has), and a
``RuntimeWarning``. This changes the returns of those episodes only (the alternative, the
error, stopped a training run, and a bitwise-reproducible ``--resume`` met it again);
every other episode is bitwise unchanged.

Domain randomisation (every MuJoCo env): ``randomize=`` (off by default) takes the named
ranges of :mod:`macmujoco.sim.randomize` (``"default"``: +-20% masses, friction and
actuator strength, small sensor noise and start-pose jitter; or e.g.
``"mass:0.8-1.2,friction:0.8-1.2"`` or a dict). Each ``reset`` draws them from its own
generator seeded by the episode's seed (``reset(seed=s)``: the same draw for the same
``s``, bit for bit; ``reset()`` without a seed continues that generator), applies the
physical ones to the compiled model (nominal values restored first), sets the sensors'
noise and jitters the mobile robots' start poses. The draw is :attr:`MujocoMacroEnv.randomization`
and ``infos[agent]["randomization"]`` of the reset (absent when off). Off, the model is
never touched: episodes are bitwise those of an env without the option.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from macmujoco.checks import check_choice, check_int_range
from macmujoco.envs.base import MacroEnv
from macmujoco.errors import SimulationInstabilityError
from macmujoco.render.overlay import agent_labels, draw_overlay
from macmujoco.sim.randomize import Randomization, Randomizer, parse_randomization
from macmujoco.sim.simulation import SimState
from macmujoco.status import Status

#: mixed into the episode's seed for the randomisation's generator (a stream of its own)
_RANDOMIZE_STREAM = 0x52414E44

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
                 frame_every: int = 1, randomize: Any = None,
                 mask_running: bool = False) -> None:
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         mask_running=mask_running)
        #: the randomisation ranges (None: off)
        self.randomize: Randomization | None = parse_randomization(randomize)
        #: the last reset's draw (None while off or before the first reset)
        self.randomization: dict[str, Any] | None = None
        self._randomizer: Randomizer | None = None
        self._rand_rng: np.random.Generator | None = None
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
        warnings.warn(msg, UserWarning, stacklevel=3)

    def _use_simulation(self, sim: Simulation) -> Simulation:
        """Make ``sim`` this env's world (call once, from ``__init__``); returns it."""
        self.sim = sim
        if self._frame_callback is not None:
            sim.control_hooks.append(self._frame_hook)
        if self.randomize is not None:
            self._randomizer = Randomizer(sim, self.randomize)
        return sim

    # ------------------------------------------------------------------ ticks
    def reset(self, seed: int | None = None, options: dict | None = None):
        self._frame_count = 0
        obs, infos = super().reset(seed=seed, options=options)
        if self.randomization is not None:
            for info in infos.values():
                info["randomization"] = self.randomization
        return obs, infos

    def _before_world_reset(self, seed: int | None) -> None:
        if self._randomizer is None:
            return
        if seed is not None:
            self._rand_rng = np.random.default_rng((int(seed), _RANDOMIZE_STREAM))
        elif self._rand_rng is None:
            self._rand_rng = np.random.default_rng()
        self.randomization = self._randomizer.draw(self._rand_rng)

    def _after_world_reset(self) -> None:
        if self._randomizer is not None:
            self._randomizer.apply_after_reset()

    def step(self, actions: dict[str, int]):
        self._frame_count = 0  # frame_every counts the control updates of each tick
        start = self.sim.get_state()
        try:
            return super().step(actions)
        except SimulationInstabilityError as exc:
            return self._end_unstable(start, exc)

    def _end_unstable(self, start: SimState, exc: SimulationInstabilityError):
        """End the episode truncated after an unstable tick (see the module docstring)."""
        self.sim.set_state(start)
        message = str(exc)
        warnings.warn(f"{type(self).__name__}: {message}; the episode ends truncated",
                      RuntimeWarning, stacklevel=3)
        agents = list(self.possible_agents)
        for i in range(self.n_agents):
            self._report(i, Status.FAILED, f"simulation unstable: {message}")
        self.tick += 1
        self._over = True
        self.agents = []
        infos = self._infos()
        for info in infos.values():
            info["unstable"] = True
        return (dict(zip(agents, self._obs)), dict.fromkeys(agents, 0.0),
                dict.fromkeys(agents, False), dict.fromkeys(agents, True), infos)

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
