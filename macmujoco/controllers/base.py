"""The macro-action controller framework.

A :class:`Controller` drives one robot towards one goal. Life cycle::

    c = GoToPose(sim.robot("tb0"), goal=(2.0, 1.0, 0.0))   # validate the goal
    c.start(sim)                    # remember the start time/pose; status RUNNING
    while not c.done:               # normally Simulation.run_tick(controllers)
        c.update(sim)               # check termination, else write wheel commands
        sim.step_control()
    c.outcome                       # Outcome(SUCCEEDED / FAILED / TIMED_OUT, why)

``update`` is called once per control period with the simulation; it first decides
whether the macro-action has ended, from what the robot senses (its localised pose,
contacts, rangefinders, elapsed simulated time; :mod:`macmujoco.sim.sensing`), and
otherwise writes only its own robot's actuator commands. Before its own checks every
controller asks its robot for a fault (:meth:`RobotHandle.fault
<macmujoco.sim.robots.RobotHandle.fault>`): a robot that has tipped over (tilt above 30
degrees) or left the arena ends the macro-action FAILED with that reason (``"tipped
over (...)"``, ``"left the arena (...)"``), and so does every later macro-action of it
at its first control period, as long as the robot stays tipped or outside. ``poll`` does the termination check alone (the simulation calls it
at the end of each decision tick). When a controller ends it stops its robot (zero
wheel speed for a mobile base) and never writes again.

Both return the controller's :class:`~macmujoco.status.Outcome` (status, reason,
penalty), as :meth:`Simulation.run_tick` does for each controller at the tick's end:
that value is all an environment learns of a macro-action. An environment that must end
one early (the tick of a one-tick action is over, the task is solved) calls
:meth:`Controller.interrupt` with the cause, and is answered with the outcome.

Every controller has a maximum duration ``max_duration`` (simulated seconds): when it
is reached the controller ends TIMED_OUT, so none runs forever.

Subclasses implement :meth:`Controller._begin` (optional), :meth:`Controller._check`
(return ``None`` to keep running, or ``(Status, reason)``) and
:meth:`Controller._command`; keep both lean, they run on the hot path.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

from macmujoco.checks import check_positive
from macmujoco.status import Outcome, Status

if TYPE_CHECKING:
    from macmujoco.sim.robots import RobotHandle
    from macmujoco.sim.simulation import Simulation

#: a caller-given termination condition: called with the simulation each control
#: period; a true value ends the controller SUCCEEDED (a string is used as the reason).
Predicate = Callable[["Simulation"], "bool | str | None"]

#: attributes shared with the world, never copied by get_state/set_state.
_SHARED = frozenset({"robot", "sim", "predicate"})

_EPS_T = 1e-6  # s; tolerance when comparing accumulated simulated time to a duration


class Controller:
    """Base class of macro-action controllers (see the module docstring).

    Parameters: ``robot`` (the handle of the one robot it commands), ``max_duration``
    (simulated seconds before it ends TIMED_OUT).
    """

    #: registry name (``macmujoco controller list``).
    name: ClassVar[str] = "controller"
    #: how the CLI's ``--goal`` numbers are read (shown by ``controller list``).
    goal_help: ClassVar[str] = ""
    #: one line for ``controller list`` (default: the docstring's first sentence).
    summary: ClassVar[str] = ""

    def __init__(self, robot: RobotHandle, *, max_duration: float = 30.0) -> None:
        self.robot = robot
        self.max_duration = check_positive("max_duration", max_duration, unit="seconds")
        self.status = Status.IDLE
        self.reason = "not started"
        self.start_time = math.nan
        self.end_time = math.nan
        self.start_pose: tuple[float, float, float] = (math.nan, math.nan, math.nan)
        self.updates = 0
        #: whether it ended in a way the task penalises (set by a subclass before it ends)
        self.penalty = False
        self._deadline = math.inf

    # --------------------------------------------------------------- protocol
    @property
    def done(self) -> bool:
        """True once the controller has ended (SUCCEEDED, FAILED or TIMED_OUT)."""
        return self.status is not Status.RUNNING

    def start(self, sim: Simulation) -> Controller:
        """Begin at the current simulated state; returns ``self``."""
        self.sim = sim
        self.start_time = sim.data.time
        self.end_time = math.nan
        self.start_pose = self.robot.localise()
        self.updates = 0
        self._deadline = self.start_time + self.max_duration - _EPS_T
        self.status = Status.RUNNING
        self.reason = "running"
        self._begin(sim)
        return self

    @property
    def outcome(self) -> Outcome:
        """How it stands: status, reason and whether the task penalises it."""
        return Outcome(self.status, self.reason, self.penalty)

    def update(self, sim: Simulation) -> Outcome:
        """One control period: end if a termination condition holds, else command."""
        if self.status is not Status.RUNNING:
            if self.status is Status.IDLE:
                raise RuntimeError(f"{self.name}: call start(sim) before update(sim)")
            return self.outcome
        self.updates += 1
        self._poll(sim)
        if self.status is Status.RUNNING:
            self._command(sim)
        return self.outcome

    def poll(self, sim: Simulation) -> Outcome:
        """Check termination on the current state without commanding."""
        self._poll(sim)
        return self.outcome

    def _poll(self, sim: Simulation) -> None:
        if self.status is not Status.RUNNING:
            return
        fault = self.robot.fault() if hasattr(self.robot, "fault") else None
        end = (Status.FAILED, fault) if fault is not None else self._check(sim)
        if end is None and sim.data.time >= self._deadline:
            end = (Status.TIMED_OUT, self._timeout_reason(sim))
        if end is not None:
            self.finish(end[0], end[1])

    def interrupt(self, reason: str, status: Status = Status.TIMED_OUT) -> Outcome:
        """The caller ends the macro-action now (the tick of a one-tick action is over,
        the task is solved, ...): a running controller ends with ``status`` and
        ``reason`` (a subclass may judge the status itself, as Box Pushing's Move_forward
        does at the tick's end); returns the outcome."""
        if self.status is Status.RUNNING:
            self.finish(status, reason)
        return self.outcome

    def finish(self, status: Status, reason: str) -> None:
        """End now with ``status`` and ``reason`` and stop the robot."""
        if not status.done:
            raise ValueError(f"finish() needs a final status, got {status!r}")
        self.status = status
        self.reason = reason
        self.end_time = self.sim.data.time
        self._halt()

    @property
    def elapsed(self) -> float:
        """Simulated seconds since start (until the end once done)."""
        end = self.end_time if self.status.done else self.sim.data.time
        return float(end - self.start_time)

    # ------------------------------------------------------------------ hooks
    def _begin(self, sim: Simulation) -> None:
        """Called by :meth:`start` (validate goals against the scene, set up state)."""

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        """Return ``(status, reason)`` when the macro-action has ended, else None."""
        return None

    def _command(self, sim: Simulation) -> None:
        """Write this robot's actuator commands for the next control period."""

    def _halt(self) -> None:
        """Make the robot safe when the controller ends (mobile bases: stop)."""
        stop = getattr(self.robot, "stop", None)
        if stop is not None:
            stop()

    def _timeout_reason(self, sim: Simulation) -> str:
        return f"reached its maximum duration of {self.max_duration:g} s"

    def target_pose(self) -> tuple[float, float, float | None] | None:
        """Where the robot should end (x m, y m, yaw rad or None), when the controller
        has such a target (used to report the final pose error), else None."""
        return None

    # ----------------------------------------------------------------- state
    def get_state(self) -> dict[str, Any]:
        """A deep copy of everything that determines this controller's future (for
        save/restore together with :meth:`Simulation.get_state`)."""
        return copy.deepcopy({k: v for k, v in self.__dict__.items() if k not in _SHARED})

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot (copied again, so it can be reused)."""
        self.__dict__.update(copy.deepcopy(state))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.robot.prefix!r}, status={self.status.value}, reason={self.reason!r})"

    # ------------------------------------------------------------------- CLI
    @classmethod
    def from_goal(cls, robot: RobotHandle, goal: Sequence[float] | None, **options: Any
                  ) -> Controller:
        """Build from the CLI's ``--goal`` numbers (``None``: the scene's default)."""
        raise ValueError(f"{cls.__name__} does not take CLI goals")


def predicate_reason(result: bool | str | None) -> str | None:
    """Turn a predicate result into a reason string (None while it does not hold)."""
    if not result:
        return None
    return result if isinstance(result, str) else "the caller's condition holds"
