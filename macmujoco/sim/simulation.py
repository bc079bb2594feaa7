"""The simulation core: three clocks, controller loop, determinism, save/restore, checks.

Clocks (seconds of simulated time):

``physics_timestep``
    one ``mj_step`` (default 0.01 s: the contact time constant is 0.02 s, and the
    wheel servos are integrated implicitly, so 10 ms is stable; it doubles the
    real-time factor of 5 ms, see ``python -m eval.bench.sim``);
``control_period``
    controllers are updated at this rate; a whole multiple of the timestep (default
    0.1 s = 10 Hz, 10 physics steps per update, a usual TurtleBot command rate);
``decision_tick``
    one MacDec-POMDP time-step; a whole multiple of the control period (default 1.0 s).

Between control updates the physics runs in C: ``mj_step2`` (finish the step begun at
the last update, with the new commands), ``mj_step(model, data, nstep=k-1)``, then
``mj_step1`` (positions, velocities, contacts and sensors of the new state). So at every
control update the derived data (``xpos``, contacts, ``sensordata``) describe the
current ``qpos``/``qvel`` exactly, the cost is exactly ``k`` physics steps, and there is
no Python per physics step. Sensors are read only at control updates and feed nothing
back into the dynamics, so when every sensor is a position or velocity one (no
acceleration-stage sensor, no delay, history, interval or noise), they are switched off
(``mjDSBL_SENSOR``) for the ``mj_step2`` and the ``k - 1`` steps in between and computed
by the ``mj_step1``: the state is bitwise the same, the ``sensordata`` at every control
update too, and the rangefinders' ray casts run once per control period instead of
every physics step (:meth:`Simulation.advance`). After ``set_state`` the same invariant is restored by
``mj_forward``, which is why save/restore is bitwise exact even for controllers that
read sensors and contacts. After every such call MuJoCo's warning counters and
the finiteness of ``qacc`` are checked; any problem raises
:class:`~macmujoco.errors.SimulationInstabilityError` with the tick, the time and what.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Protocol

import mujoco
import numpy as np

from macmujoco.errors import SimulationInstabilityError
from macmujoco.sim.geometry import quat_from_yaw, yaw_from_quat
from macmujoco.sim.names import ModelIndex
from macmujoco.sim.sensing import NO_NOISE, SensorNoise

#: default clocks (s), see the module docstring.
DEFAULT_CLOCKS = {"physics_timestep": 0.01, "control_period": 0.1, "decision_tick": 1.0}
#: the state saved by get_state: everything mj_step depends on (bitwise restore).
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
_WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING.value)]


#: a robot entity class as the simulation sees it: called as ``robot(sim, prefix)`` it
#: returns the robot's handle (:class:`~macmujoco.sim.robots.RobotHandle`), which
#: binds the robot's part of the compiled model (the simulation imports no robot).
RobotFactory = Callable[["Simulation", str], Any]


class Steppable(Protocol):
    """What :meth:`Simulation.run_tick` drives (a :class:`~macmujoco.controllers.base.Controller`)."""

    @property
    def done(self) -> bool: ...

    @property
    def outcome(self) -> object: ...

    def update(self, sim: Simulation) -> object: ...

    def poll(self, sim: Simulation) -> object: ...


def _multiple(big: float, small: float) -> int | None:
    """``big / small`` when it is a whole number (within 1e-9 relative), else None."""
    k = round(big / small)
    if k >= 1 and abs(k * small - big) <= 1e-9 * max(big, 1e-12):
        return int(k)
    return None


class SimState:
    """A saved simulation state (see :meth:`Simulation.get_state`)."""

    __slots__ = ("physics", "tick", "extra")

    def __init__(self, physics: np.ndarray, tick: int, extra: dict) -> None:
        self.physics, self.tick, self.extra = physics, tick, extra


class Simulation:
    """A compiled MuJoCo world with robots, clocks and checks.

    Parameters
    ----------
    model: the compiled ``mujoco.MjModel`` (its ``opt.timestep`` is overwritten).
    physics_timestep, control_period, decision_tick: the clocks (s); see the module doc.
    robots: prefix -> robot entity class (``{"tb0": TurtleBot}``); each is given its
        handles into this simulation, in :attr:`robots`.
    bounds: arena interior (x_min, y_min, x_max, y_max) in metres, used to validate goals.

    Raises ValueError when a clock is not positive or not a whole multiple of the
    faster one.
    """

    def __init__(self, model: mujoco.MjModel, *, physics_timestep: float = DEFAULT_CLOCKS["physics_timestep"],
                 control_period: float = DEFAULT_CLOCKS["control_period"],
                 decision_tick: float = DEFAULT_CLOCKS["decision_tick"],
                 robots: Mapping[str, RobotFactory] | None = None,
                 bounds: tuple[float, float, float, float] | None = None) -> None:
        k, n = check_clocks(physics_timestep, control_period, decision_tick)
        self.physics_timestep = float(physics_timestep)
        self.control_period = float(control_period)
        self.decision_tick = float(decision_tick)
        #: physics steps per control update, control updates per decision tick.
        self.substeps = k
        self.controls_per_tick = n
        self.model = model
        model.opt.timestep = self.physics_timestep
        self.data = mujoco.MjData(model)
        self.index = ModelIndex(model)
        self.bounds = bounds
        self.tick = 0
        #: callables run after every control update's physics (e.g. a domain's event checks).
        self.control_hooks: list[Callable[[Simulation], None]] = []
        self._warn = self.data.warning.number  # live view of the warning counters
        self._no_warn = bytes(self._warn.nbytes)
        self._qacc = self.data.qacc
        self.robots: dict[str, Any] = {}
        for prefix, robot in (robots or {}).items():
            self.robots[prefix] = robot(self, prefix)
        self.wall_geoms = frozenset(
            self.index.id("geom", n) for n in ("wall_south", "wall_north", "wall_west", "wall_east")
            if self.index.has("geom", n))
        self.rng = np.random.default_rng(0)
        #: the noise of the modelled sensors (:mod:`macmujoco.sim.sensing`; none by
        #: default); an env's domain randomisation sets it at reset
        self.noise: SensorNoise = NO_NOISE
        self._opt = model.opt
        #: whether the physics steps between control updates skip the sensors (module doc)
        self._skip_sensors = _sensors_skippable(model)
        self._state_size = mujoco.mj_stateSize(model, STATE_SPEC)
        mujoco.mj_forward(model, self.data)
        self._initial = self.get_state()

    # ---------------------------------------------------------------- access
    @property
    def time(self) -> float:
        """Simulated time (s) since reset."""
        return float(self.data.time)

    def robot(self, prefix: str) -> Any:
        """The handle of robot ``prefix`` (``"tb0"``)."""
        try:
            return self.robots[prefix]
        except KeyError:
            raise KeyError(f"unknown robot {prefix!r}; robots in this scene: {sorted(self.robots)}") from None

    def body_pose(self, body: str | int) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of a body (name or id) from the last forward pass."""
        b = self.index.id("body", body) if isinstance(body, str) else body
        x, y, _ = self.data.xpos[b].tolist()
        w, qx, qy, qz = self.data.xquat[b].tolist()
        return x, y, yaw_from_quat(w, qx, qy, qz)

    def set_free_pose(self, frame: str, x: float, y: float, yaw: float, z: float = 0.0) -> None:
        """Place the free-jointed entity ``frame`` (its prefix, e.g. ``"box0"``) at rest."""
        b = self.index.id("body", f"{frame}/")
        j = int(self.model.body_jntadr[b])
        if j < 0 or self.model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"{frame!r} has no free joint")
        a, v = int(self.model.jnt_qposadr[j]), int(self.model.jnt_dofadr[j])
        self.data.qpos[a:a + 7] = (x, y, z, *quat_from_yaw(yaw))
        self.data.qvel[v:v + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_robot_pose(self, prefix: str, x: float, y: float, yaw: float) -> None:
        """Place robot ``prefix`` at (x m, y m, yaw rad) at rest and recompute derived state."""
        self.robot(prefix).set_pose(x, y, yaw)
        mujoco.mj_forward(self.model, self.data)

    def geom_ids(self, prefix: str) -> frozenset[int]:
        """Ids of all geoms whose name starts with ``prefix`` (e.g. ``"box0/"``)."""
        names = self.index.names("geom", prefix)
        if not names:
            raise KeyError(f"no geom names start with {prefix!r}")
        return frozenset(self.index.id("geom", n) for n in names)

    def in_bounds(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies inside the arena shrunk by ``margin`` (m); True without bounds."""
        if self.bounds is None:
            return True
        x0, y0, x1, y1 = self.bounds
        return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin

    def forward(self) -> None:
        """Recompute positions, contacts and sensors from the current qpos/qvel."""
        mujoco.mj_forward(self.model, self.data)

    # --------------------------------------------------------------- stepping
    def advance(self) -> None:
        """The physics of one control period, without checks or hooks: ``mj_step2``
        (finishing the step begun at the last update, with the current commands),
        ``mj_step(nstep=substeps - 1)``, ``mj_step1``; sensors only in the last call
        when that is exact (see the module docstring)."""
        m, d, k = self.model, self.data, self.substeps - 1
        if not self._skip_sensors:
            mujoco.mj_step2(m, d)
            if k:
                mujoco.mj_step(m, d, k)
            mujoco.mj_step1(m, d)
            return
        opt = self._opt
        flags = opt.disableflags
        opt.disableflags = flags | _DSBL_SENSOR
        try:
            mujoco.mj_step2(m, d)
            if k:
                mujoco.mj_step(m, d, k)
        finally:
            opt.disableflags = flags
        mujoco.mj_step1(m, d)

    def reset(self, seed: int | None = None) -> np.random.Generator:
        """Return to the initial state (bitwise) and tick 0; reseed :attr:`rng`.

        Returns the new ``rng`` (``np.random.default_rng(seed)``) for scene randomisation.
        """
        self.set_state(self._initial)
        self.data.warning.number[:] = 0
        self.data.warning.lastinfo[:] = 0
        self.data.ctrl[:] = 0.0
        self.tick = 0
        self.rng = np.random.default_rng(seed)
        return self.rng

    def mark_initial_state(self) -> None:
        """Make the current state (e.g. after placing robots and objects) the one
        :meth:`reset` returns to."""
        self.forward()
        self._initial = self.get_state()

    def step_control(self) -> None:
        """Advance the physics by one control period (``substeps`` mj_steps) and check it."""
        t0 = self.data.time
        self.advance()
        if self._warn.tobytes() != self._no_warn or not math.isfinite(self._qacc.dot(self._qacc)):
            self._raise_instability(t0)
        for hook in self.control_hooks:
            hook(self)

    def run_tick(self, controllers: Sequence[Steppable] = ()) -> list:
        """Advance one decision tick with ``controllers`` in the loop; returns each
        controller's outcome at the tick's end (:class:`~macmujoco.status.Outcome`).

        Every control period each running controller reads the state and writes its
        robot's commands, then the physics advances. At the end of the tick every
        controller still running checks its termination once more on the final state,
        so one that finished exactly at the tick boundary reports it in this tick.
        """
        d = self.data
        warn, no_warn, qacc, hooks = self._warn, self._no_warn, self._qacc, self.control_hooks
        advance = self.advance
        for _ in range(self.controls_per_tick):
            for c in controllers:
                if not c.done:
                    c.update(self)
            t0 = d.time
            advance()
            # cheapest checks of tiny arrays: bytes compare, one dot product
            # (a NaN/Inf anywhere in qacc makes the dot non-finite)
            if warn.tobytes() != no_warn or not math.isfinite(qacc.dot(qacc)):
                self._raise_instability(t0)
            for hook in hooks:
                hook(self)
        for c in controllers:
            if not c.done:
                c.poll(self)
        self.tick += 1
        return [c.outcome for c in controllers]

    def run_until_done(self, controllers: Sequence[Steppable], max_ticks: int) -> int:
        """Run ticks until every controller is done or ``max_ticks``; return ticks run."""
        for n in range(1, max_ticks + 1):
            self.run_tick(controllers)
            if all(c.done for c in controllers):
                return n
        return max_ticks

    def _raise_instability(self, t0: float) -> None:
        what = []
        for i, n in enumerate(self._warn.tolist()):
            if n:
                what.append(f"MuJoCo warning {_WARNING_NAMES[i]} x{n} "
                            f"(info {int(self.data.warning.lastinfo[i])})")
        if not what:
            bad = np.flatnonzero(~np.isfinite(self._qacc)).tolist()
            what.append(f"non-finite qacc at dofs {bad}")
        raise SimulationInstabilityError(
            "; ".join(what) + f" during the physics steps from t={t0:.4f} s",
            tick=self.tick, time=float(t0))

    # ----------------------------------------------------------- save/restore
    def get_state(self, extra: dict | None = None) -> SimState:
        """Snapshot everything ``mj_step`` depends on (mjSTATE_INTEGRATION), the tick and
        an optional ``extra`` dict (e.g. controller state) kept by reference."""
        buf = np.empty(self._state_size, np.float64)
        mujoco.mj_getState(self.model, self.data, buf, STATE_SPEC)
        return SimState(buf, self.tick, dict(extra or {}))

    def set_state(self, state: SimState) -> None:
        """Restore a :meth:`get_state` snapshot (bitwise) and recompute derived quantities."""
        if not isinstance(state, SimState) or state.physics.shape != (self._state_size,):
            raise ValueError("state must be a SimState taken from a Simulation of this model")
        mujoco.mj_setState(self.model, self.data, state.physics, STATE_SPEC)
        self.tick = state.tick
        mujoco.mj_forward(self.model, self.data)
        for r in self.robots.values():
            r._bind()


_DSBL_SENSOR = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


def _sensors_skippable(model: mujoco.MjModel) -> bool:
    """Whether computing the sensors only in the ``mj_step1`` of a control update is
    exact: the model has sensors, all of position or velocity stage, none delayed,
    sampled at an interval, noisy or computed by a plugin."""
    if model.nsensor == 0:
        return False
    return not (np.any(model.sensor_needstage >= int(mujoco.mjtStage.mjSTAGE_ACC))
                or np.any(model.sensor_history) or np.any(model.sensor_delay)
                or np.any(model.sensor_interval) or np.any(model.sensor_noise)
                or np.any(model.sensor_plugin >= 0))


def check_clocks(physics_timestep: float, control_period: float,
                 decision_tick: float) -> tuple[int, int]:
    """Validate the three clocks (s); return (physics steps per control update, control
    updates per decision tick). Raises a ValueError naming the offending clocks."""
    for name, v in (("physics_timestep", physics_timestep),
                    ("control_period", control_period), ("decision_tick", decision_tick)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                math.isfinite(v) and v > 0):
            raise ValueError(f"{name}={v!r} must be a positive finite number of seconds")
    k = _multiple(control_period, physics_timestep)
    if k is None:
        raise ValueError(f"control_period={control_period!r} s must be a whole multiple of "
                         f"physics_timestep={physics_timestep!r} s")
    n = _multiple(decision_tick, control_period)
    if n is None:
        raise ValueError(f"decision_tick={decision_tick!r} s must be a whole multiple of "
                         f"control_period={control_period!r} s")
    return k, n


__all__: Iterable[str] = ["DEFAULT_CLOCKS", "STATE_SPEC", "SimState", "Simulation", "check_clocks"]
