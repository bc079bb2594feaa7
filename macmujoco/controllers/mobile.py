"""Mobile-base macro-action controllers for differential-drive robots (TurtleBot).

* :class:`GoToPose`: drive to a waypoint (x, y) and end at a heading, with arrival
  tolerances (m, rad), a cruise speed (m/s), acceleration-limited wheel commands, and
  a blocked check (no progress for ``stall_window`` s -> FAILED).
* :class:`Turn`: turn in place by an angle (rad).
* :class:`DriveForward` / :class:`Push`: drive straight ahead until wall contact, a
  stall, a distance, an obstacle in rangefinder range or a caller's predicate.
* :class:`Wait` / :class:`Stay`: hold still for a duration (s or ticks) or until a
  predicate holds.

All termination decisions read what the robot senses (:mod:`macmujoco.sim.sensing`):
its pose from the modelled localisation system (:meth:`RobotHandle.localise
<macmujoco.sim.robots.RobotHandle.localise>`), the wheel speeds / free-joint velocity
(odometry, :meth:`TurtleBot.velocity`), contacts of its own geoms (bumper), the
rangefinders and simulated time; before them the robot's faults (tipped over, left the
arena) are checked by :class:`~macmujoco.controllers.base.Controller`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from macmujoco.checks import check_positive, check_vector
from macmujoco.controllers.base import Controller, Predicate, predicate_reason
from macmujoco.sim.geometry import wrap_angle
from macmujoco.status import Status

if TYPE_CHECKING:
    from macmujoco.sim.robots import TurtleBot
    from macmujoco.sim.simulation import Simulation


def _clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class _Progress:
    """Detects 'no progress': a cost that has not dropped by ``min_gain`` for ``window`` s.

    O(1) per update: remembers the best cost and when it was last beaten by min_gain.
    """

    __slots__ = ("window", "min_gain", "best", "since")

    def __init__(self, window: float, min_gain: float) -> None:
        self.window, self.min_gain = window, min_gain
        self.best, self.since = math.inf, 0.0

    def reset(self, cost: float, now: float) -> None:
        self.best, self.since = cost, now

    def stalled(self, cost: float, now: float) -> bool:
        if cost < self.best - self.min_gain:
            self.best, self.since = cost, now
            return False
        return now - self.since >= self.window


class MobileController(Controller):
    """Base of the mobile-base controllers: acceleration-limited twist commands.

    ``max_accel`` (m/s^2) and ``max_ang_accel`` (rad/s^2) bound how fast the commanded
    forward speed and yaw rate may change per control period, which keeps the wheel
    commands smooth (no torque spikes, no wheel slip, no tipping).
    """

    def __init__(self, robot: TurtleBot, *, max_duration: float = 30.0,
                 max_accel: float = 1.0, max_ang_accel: float = 6.0) -> None:
        super().__init__(robot, max_duration=max_duration)
        self.max_accel = check_positive("max_accel", max_accel, unit="m/s^2")
        self.max_ang_accel = check_positive("max_ang_accel", max_ang_accel, unit="rad/s^2")
        self._v = 0.0
        self._w = 0.0

    def _begin(self, sim: Simulation) -> None:
        v, w = self.robot.velocity()
        self._v, self._w = v, w
        self._dv = self.max_accel * sim.control_period
        self._dw = self.max_ang_accel * sim.control_period

    def _drive(self, v: float, w: float) -> None:
        """Command (v m/s, w rad/s), moving at most one acceleration step from the last."""
        pv, pw, dv, dw = self._v, self._w, self._dv, self._dw
        v = pv + dv if v > pv + dv else pv - dv if v < pv - dv else v
        w = pw + dw if w > pw + dw else pw - dw if w < pw - dw else w
        self._v, self._w = v, w
        self.robot.set_twist(v, w)

    def _halt(self) -> None:
        self._v = self._w = 0.0
        self.robot.stop()


class GoToPose(MobileController):
    """Drive to ``goal`` = (x m, y m, yaw rad or None) and stop there.

    The robot turns towards the waypoint, drives with a speed profile (at most
    ``cruise_speed``, slowing down so it can stop at the goal with ``max_accel``) until
    it is within ``pos_tol / 2``, then turns in place to the final heading. It SUCCEEDS
    once the position error is at most ``pos_tol`` (m) and the heading error at most
    ``yaw_tol / 2`` (rad), or at most ``yaw_tol`` once it cannot improve any more
    (settled); a success always meets both tolerances. ``yaw=None``: any heading. Obstacles
    seen by the rangefinders closer than the goal make it stop ``clearance`` m short
    of them; when the pose error has not improved by 2 cm (or 0.1 rad) for
    ``stall_window`` s it ends FAILED ("blocked"). ``max_duration`` defaults to
    twice the time of a straight trip plus two half-turns, plus 5 s.
    """

    name = "go_to_pose"
    summary = "drive to a waypoint, end at a heading (tolerances in m and rad)"
    goal_help = "X,Y[,YAW_DEG]: waypoint (m) and optional final heading (degrees)"

    def __init__(self, robot: TurtleBot, goal: Sequence[float | None], *,
                 pos_tol: float = 0.05, yaw_tol: float = 0.05, cruise_speed: float = 0.6,
                 max_turn_rate: float = 1.8, max_accel: float = 1.0,
                 max_ang_accel: float = 6.0, clearance: float = 0.05,
                 stall_window: float = 2.0, max_duration: float | None = None) -> None:
        super().__init__(robot, max_duration=1.0 if max_duration is None else max_duration, max_accel=max_accel,
                         max_ang_accel=max_ang_accel)
        self.goal = _check_goal(goal)
        self.pos_tol = check_positive("pos_tol", pos_tol, unit="m")
        self.yaw_tol = check_positive("yaw_tol", yaw_tol, unit="rad")
        limit = getattr(robot, "max_speed", math.inf)
        self.cruise_speed = check_positive("cruise_speed", cruise_speed, unit="m/s")
        if self.cruise_speed > limit:
            raise ValueError(f"cruise_speed={cruise_speed!r} m/s exceeds the robot's top "
                             f"speed of {limit:.3f} m/s")
        self.max_turn_rate = check_positive("max_turn_rate", max_turn_rate, unit="rad/s")
        self.clearance = check_positive("clearance", clearance, unit="m")
        self.stall_window = check_positive("stall_window", stall_window, unit="s")
        self._auto_duration = max_duration is None
        self._aligning = False

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        gx, gy, _ = self.goal
        margin = getattr(self.robot, "body_radius", 0.0)
        if not sim.in_bounds(gx, gy, margin):
            raise ValueError(
                f"goal (x={gx:g}, y={gy:g}) is outside the arena {sim.bounds} (the robot "
                f"centre must stay {margin:g} m inside the walls)")
        if self._auto_duration:
            dist, _ = self.robot.pose_error(self.goal)
            self.max_duration = (2.0 * dist / self.cruise_speed
                                 + 2.0 * math.pi / self.max_turn_rate + 5.0)
            self._deadline = self.start_time + self.max_duration - 1e-6
        self._aligning = False
        self._progress = _Progress(self.stall_window, 0.02)
        self._progress.reset(math.inf, sim.data.time)

    def _errors(self) -> tuple[float, float, float]:
        """(distance m, bearing error rad, final heading error rad) at the current pose."""
        x, y, yaw = self.robot.localise()
        gx, gy, gyaw = self.goal
        dx, dy = gx - x, gy - y
        dist = math.hypot(dx, dy)
        bearing = wrap_angle(math.atan2(dy, dx) - yaw)
        heading = 0.0 if gyaw is None else wrap_angle(gyaw - yaw)
        return dist, bearing, heading

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        dist, bearing, heading = self._errors()
        self._err = (dist, bearing, heading)
        # drive until well inside the tolerance (or the goal falls behind), then turn
        # to the final heading; drive again only if the position error leaves pos_tol
        if not self._aligning and (dist <= 0.5 * self.pos_tol or (
                dist <= self.pos_tol and abs(bearing) > 0.5 * math.pi)):
            self._aligning = True
            self._progress.reset(math.inf, sim.data.time)
        elif self._aligning and dist > self.pos_tol:
            self._aligning = False
            self._progress.reset(math.inf, sim.data.time)
        if self._aligning and dist <= self.pos_tol and abs(heading) <= 0.5 * self.yaw_tol:
            return Status.SUCCEEDED, self._success(dist, heading)
        cost = dist + 0.2 * abs(heading if self._aligning else bearing)
        if self._progress.stalled(cost, sim.data.time):
            if dist <= self.pos_tol and abs(heading) <= self.yaw_tol:
                return Status.SUCCEEDED, self._success(dist, heading) + " (settled)"
            ahead = self.robot.front_range() if hasattr(self.robot, "front_range") else math.inf
            what = (f"an obstacle {ahead:.2f} m ahead" if ahead < 3 * self.clearance + 0.1
                    else "no progress")
            return Status.FAILED, (
                f"blocked: pose error stayed at {dist:.2f} m / {abs(bearing):.2f} rad for "
                f"{self.stall_window:g} s ({what})")
        return None

    def target_pose(self) -> tuple[float, float, float | None]:
        return self.goal

    def _success(self, dist: float, heading: float) -> str:
        return (f"reached the goal: position error {dist:.3f} m <= {self.pos_tol:g} m, "
                f"heading error {abs(heading):.3f} rad <= {self.yaw_tol:g} rad")

    def _command(self, sim: Simulation) -> None:
        dist, bearing, heading = self._err
        k_w = 3.0
        if self._aligning:
            # turn in place to the final heading, correcting the position error along
            # the heading (a differential drive cannot correct it sideways)
            a = abs(heading)
            w = math.copysign(max(0.1, min(self.max_turn_rate, 3.0 * a,
                                           math.sqrt(self.max_ang_accel * a))), heading)
            if a <= 0.25 * self.yaw_tol:
                w = 0.0
            x, y, yaw = self.robot.localise()
            along = (self.goal[0] - x) * math.cos(yaw) + (self.goal[1] - y) * math.sin(yaw)
            self._drive(_clamp(2.0 * along, -0.1, 0.1), w)
            return
        w = _clamp(k_w * bearing, -self.max_turn_rate, self.max_turn_rate)
        ab = abs(bearing)
        if ab > 0.4:
            v = 0.0  # face the waypoint first (turn in place)
        else:
            v = max(0.03, min(self.cruise_speed, math.sqrt(1.6 * self.max_accel * dist),
                              2.0 * dist)) * (1.0 - ab / 0.4)
            rng = self.robot.front_range()
            ahead = rng + self.robot.range_offset  # from the robot origin
            if ahead < dist:
                # an obstacle closer than the goal: stop `clearance` short of it
                room = max(rng - self.clearance, 0.0)
                v = min(v, math.sqrt(2.0 * 0.8 * self.max_accel * room))
        self._drive(v, w)

    @classmethod
    def from_goal(cls, robot: TurtleBot, goal: Sequence[float] | None, **options: Any
                  ) -> GoToPose:
        if goal is None:
            raise ValueError("go_to_pose needs --goal X,Y[,YAW_DEG]")
        vals = list(goal)
        if len(vals) not in (2, 3):
            raise ValueError(f"go_to_pose --goal takes X,Y[,YAW_DEG], got {len(vals)} values: {vals}")
        yaw = math.radians(vals[2]) if len(vals) == 3 else None
        return cls(robot, (vals[0], vals[1], yaw), **options)


class Turn(MobileController):
    """Turn in place by ``angle`` rad (positive: counter-clockwise / left), or to the
    absolute ``heading`` rad by the shortest rotation (give exactly one).

    The rotation is tracked by integrating the pose's yaw at every control period, so
    angles beyond +-pi work. SUCCEEDS when the remaining angle is at most ``tol`` rad;
    FAILED when the rotation has not advanced by 0.05 rad for ``stall_window`` s.
    ``max_duration`` defaults to twice the nominal time plus 3 s.
    """

    name = "turn"
    summary = "turn in place by an angle or to an absolute heading"
    goal_help = "ANGLE_DEG: rotation in place (degrees, + = left), e.g. 90 or -90"

    def __init__(self, robot: TurtleBot, angle: float | None = None, *,
                 heading: float | None = None, tol: float = 0.01,
                 max_turn_rate: float = 1.8, max_ang_accel: float = 6.0,
                 stall_window: float = 1.5, max_duration: float | None = None) -> None:
        super().__init__(robot, max_duration=1.0 if max_duration is None else max_duration, max_ang_accel=max_ang_accel)
        if (angle is None) == (heading is None):
            raise ValueError(f"Turn needs exactly one of angle= (relative, rad) or heading= "
                             f"(absolute, rad); got angle={angle!r}, heading={heading!r}")
        self.heading = None if heading is None else check_vector("heading", [heading], 1, "rad")[0]
        self.angle = 0.0 if angle is None else check_vector("angle", [angle], 1, "rad")[0]
        self.tol = check_positive("tol", tol, unit="rad")
        self.max_turn_rate = check_positive("max_turn_rate", max_turn_rate, unit="rad/s")
        self.stall_window = check_positive("stall_window", stall_window, unit="s")
        self._auto_duration = max_duration is None

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        if self.heading is not None:  # the shortest rotation to the absolute heading
            self.angle = wrap_angle(self.heading - self.start_pose[2])
        if self._auto_duration:
            self.max_duration = 2.0 * abs(self.angle) / self.max_turn_rate + 3.0
            self._deadline = self.start_time + self.max_duration - 1e-6
        self._turned = 0.0
        self._last_yaw = self.start_pose[2]
        self._progress = _Progress(self.stall_window, 0.05)
        self._progress.reset(math.inf, sim.data.time)

    def target_pose(self) -> tuple[float, float, float | None]:
        x, y, yaw = self.start_pose
        return x, y, wrap_angle(yaw + self.angle)

    @property
    def remaining(self) -> float:
        """Angle still to turn (rad)."""
        return self.angle - self._turned

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        yaw = self.robot.localise()[2]
        self._turned += wrap_angle(yaw - self._last_yaw)
        self._last_yaw = yaw
        rem = self.angle - self._turned
        if abs(rem) <= self.tol:
            return Status.SUCCEEDED, (f"turned {self._turned:.3f} rad of {self.angle:.3f} rad "
                                      f"(error {abs(rem):.3f} <= {self.tol:g} rad)")
        if self._progress.stalled(abs(rem), sim.data.time):
            return Status.FAILED, (f"blocked: rotation stuck {rem:.2f} rad short for "
                                   f"{self.stall_window:g} s")
        return None

    def _command(self, sim: Simulation) -> None:
        rem = self.angle - self._turned
        a = abs(rem)
        # decelerate to stop on the target; at least 0.08 rad/s so it never creeps
        w = max(0.08, min(self.max_turn_rate, math.sqrt(self.max_ang_accel * a), 3.0 * a))
        self._drive(0.0, math.copysign(w, rem))

    @classmethod
    def from_goal(cls, robot: TurtleBot, goal: Sequence[float] | None, **options: Any) -> Turn:
        vals = [90.0] if goal is None else list(goal)
        if len(vals) != 1:
            raise ValueError(f"turn --goal takes one ANGLE_DEG, got {len(vals)} values: {vals}")
        return cls(robot, angle=math.radians(vals[0]), **options)


class DriveForward(MobileController):
    """Drive straight ahead (holding the start heading) at ``speed`` m/s until:

    * ``distance`` m travelled (if given; it decelerates to stop there) -> SUCCEEDED;
    * contact with a geom of ``until_contact`` (``"walls"``: the arena walls; an
      iterable of geom ids; None: ignore contacts) -> SUCCEEDED, naming the geom;
    * ``stop_range`` (m): a rangefinder reads an obstacle that close -> SUCCEEDED;
    * ``predicate(sim)`` is true -> SUCCEEDED (a string result is the reason);
    * a stall: less than ``stall_distance`` m of progress in ``stall_time`` s while
      commanding motion -> FAILED;
    * ``max_duration`` s (default: twice the nominal time plus 3 s with a distance,
      else 30 s) -> TIMED_OUT.
    """

    name = "drive_forward"
    summary = "drive straight until a wall, a stall, a distance, an obstacle or a predicate"
    goal_help = "[DISTANCE]: metres to drive (default: until a wall or a stall)"

    def __init__(self, robot: TurtleBot, *, distance: float | None = None, speed: float = 0.3,
                 until_contact: str | Iterable[int] | None = "walls",
                 stop_range: float | None = None, predicate: Predicate | None = None,
                 stall_time: float = 1.0, stall_distance: float = 0.02,
                 max_accel: float = 1.0, max_duration: float | None = None) -> None:
        super().__init__(robot, max_duration=1.0 if max_duration is None else max_duration,
                         max_accel=max_accel)
        self.distance = check_positive("distance", distance, allow_none=True, unit="m")
        self.speed = check_positive("speed", speed, unit="m/s")
        limit = getattr(robot, "max_speed", math.inf)
        if self.speed > limit:
            raise ValueError(f"speed={speed!r} m/s exceeds the robot's top speed of {limit:.3f} m/s")
        if isinstance(until_contact, str) and until_contact != "walls":
            raise ValueError(f"until_contact={until_contact!r}: use 'walls', geom ids or None")
        self.until_contact = until_contact
        self.stop_range = check_positive("stop_range", stop_range, allow_none=True, unit="m")
        if predicate is not None and not callable(predicate):
            raise ValueError(f"predicate={predicate!r} must be callable(sim) -> bool | str | None")
        self.predicate = predicate
        self.stall_time = check_positive("stall_time", stall_time, unit="s")
        self.stall_distance = check_positive("stall_distance", stall_distance, unit="m")
        self._auto_duration = max_duration is None

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        if self.until_contact == "walls":
            self._contact_geoms = sim.wall_geoms
        elif self.until_contact is None:
            self._contact_geoms = frozenset()
        else:
            self._contact_geoms = frozenset(int(g) for g in self.until_contact)
        if self._auto_duration:
            self.max_duration = (2.0 * self.distance / self.speed + 3.0
                                 if self.distance is not None else 30.0)
            self._deadline = self.start_time + self.max_duration - 1e-6
        x0, y0, yaw0 = self.start_pose
        self._c, self._s = math.cos(yaw0), math.sin(yaw0)
        self._travel = 0.0
        # a slow drive is not a stall: expect at most half the commanded travel
        need = min(self.stall_distance, 0.5 * self.speed * self.stall_time)
        self._progress = _Progress(self.stall_time, need)
        self._progress.reset(0.0, sim.data.time)

    def target_pose(self) -> tuple[float, float, float | None] | None:
        if self.distance is None:
            return None
        x, y, yaw = self.start_pose
        return x + self.distance * math.cos(yaw), y + self.distance * math.sin(yaw), yaw

    @property
    def travelled(self) -> float:
        """Distance driven along the start heading (m)."""
        return self._travel

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        x, y, _ = self.robot.localise()
        x0, y0, _ = self.start_pose
        self._travel = travel = (x - x0) * self._c + (y - y0) * self._s
        if self.distance is not None and travel >= self.distance - 0.005:
            return Status.SUCCEEDED, f"drove {travel:.3f} m (asked {self.distance:g} m)"
        if self._contact_geoms:
            g = self.robot.touching(self._contact_geoms)
            if g is not None:
                name = sim.index.model.geom(g).name or f"geom {g}"
                return Status.SUCCEEDED, f"touched {name} after {travel:.2f} m"
        if self.stop_range is not None:
            r = self.robot.front_range()
            if r <= self.stop_range:
                return Status.SUCCEEDED, f"obstacle {r:.3f} m ahead after {travel:.2f} m"
        if self.predicate is not None:
            why = predicate_reason(self.predicate(sim))
            if why is not None:
                return Status.SUCCEEDED, why
        if self._progress.stalled(-travel, sim.data.time):
            return Status.FAILED, (f"stalled: less than {self.stall_distance:g} m of progress in "
                                   f"{self.stall_time:g} s while driving at {self.speed:g} m/s "
                                   f"(after {travel:.2f} m)")
        return None

    def _command(self, sim: Simulation) -> None:
        v = self.speed
        if self.distance is not None:
            rem = max(self.distance - self._travel, 0.0)
            v = min(v, math.sqrt(2.0 * 0.8 * self.max_accel * rem), 3.0 * rem + 0.02)
        yaw = self.robot.localise()[2]
        w = _clamp(4.0 * wrap_angle(self.start_pose[2] - yaw), -1.0, 1.0)
        self._drive(v, w)

    @classmethod
    def from_goal(cls, robot: TurtleBot, goal: Sequence[float] | None, **options: Any
                  ) -> DriveForward:
        vals = [] if goal is None else list(goal)
        if len(vals) > 1:
            raise ValueError(f"{cls.name} --goal takes at most one DISTANCE, got {vals}")
        return cls(robot, distance=vals[0] if vals else None, **options)


class Push(DriveForward):
    """Push whatever is in front: :class:`DriveForward` at a gentle 0.25 m/s by default,
    ending at wall contact (SUCCEEDED), a stall (FAILED), a distance, or a predicate
    (e.g. "the box reached the goal area")."""

    name = "push"
    summary = "drive_forward at 0.25 m/s: push what is in front until the wall or a stall"

    def __init__(self, robot: TurtleBot, *, speed: float = 0.25, **kwargs: Any) -> None:
        super().__init__(robot, speed=speed, **kwargs)


class Wait(MobileController):
    """Hold still (zero wheel speed) for ``duration`` s or ``ticks`` decision ticks, or
    until ``predicate(sim)`` holds (SUCCEEDED). With only a predicate, it ends
    TIMED_OUT after ``max_duration`` s (default 30 s)."""

    name = "wait"
    summary = "hold still for a duration (s or ticks) or until a predicate"
    goal_help = "[TICKS]: decision ticks to hold still (default 1)"

    def __init__(self, robot: TurtleBot, *, duration: float | None = None,
                 ticks: int | None = None, predicate: Predicate | None = None,
                 max_duration: float | None = None) -> None:
        super().__init__(robot, max_duration=30.0 if max_duration is None else max_duration)
        if duration is not None and ticks is not None:
            raise ValueError(f"give duration={duration!r} or ticks={ticks!r}, not both")
        self.duration = check_positive("duration", duration, allow_none=True, unit="s")
        if ticks is not None and (isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1):
            raise ValueError(f"ticks={ticks!r} must be a positive integer")
        self.ticks = ticks
        if predicate is not None and not callable(predicate):
            raise ValueError(f"predicate={predicate!r} must be callable(sim) -> bool | str | None")
        if duration is None and ticks is None and predicate is None:
            raise ValueError("Wait needs duration=, ticks= or predicate=")
        self.predicate = predicate
        self._explicit_max = max_duration is not None

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        self._hold = (self.ticks * sim.decision_tick if self.ticks is not None else self.duration)
        if self._hold is not None and not self._explicit_max:
            self.max_duration = self._hold + sim.control_period
            self._deadline = self.start_time + self.max_duration - 1e-6
        self.robot.stop()

    def target_pose(self) -> tuple[float, float, float | None]:
        return self.start_pose  # holding still: it should end where it started

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self.predicate is not None:
            why = predicate_reason(self.predicate(sim))
            if why is not None:
                return Status.SUCCEEDED, why
        if self._hold is not None and sim.data.time - self.start_time >= self._hold - 1e-6:
            what = f"{self.ticks} tick(s) = " if self.ticks is not None else ""
            return Status.SUCCEEDED, f"waited {what}{self._hold:g} s"
        return None

    def _command(self, sim: Simulation) -> None:
        self.robot.stop()

    @classmethod
    def from_goal(cls, robot: TurtleBot, goal: Sequence[float] | None, **options: Any) -> Wait:
        vals = [1] if goal is None else list(goal)
        if len(vals) != 1 or float(vals[0]) != int(vals[0]) or int(vals[0]) < 1:
            raise ValueError(f"{cls.name} --goal takes one positive integer TICKS, got {vals}")
        return cls(robot, ticks=int(vals[0]), **options)


class Stay(Wait):
    """The domains' Stay macro-action: :class:`Wait` (one tick by default)."""

    name = "stay"
    summary = "the domains' Stay: hold still for one tick"

    def __init__(self, robot: TurtleBot, *, duration: float | None = None,
                 ticks: int | None = None, predicate: Predicate | None = None,
                 max_duration: float | None = None) -> None:
        if duration is None and ticks is None and predicate is None:
            ticks = 1
        super().__init__(robot, duration=duration, ticks=ticks, predicate=predicate,
                         max_duration=max_duration)


def _check_goal(goal: Any) -> tuple[float, float, float | None]:
    """Validate a GoToPose goal: (x, y) or (x, y, yaw) with yaw None allowed."""
    if isinstance(goal, (str, bytes)) or not hasattr(goal, "__len__"):
        raise ValueError(f"goal={goal!r} must be (x m, y m) or (x m, y m, yaw rad)")
    vals = list(goal)
    if len(vals) not in (2, 3):
        raise ValueError(f"goal={goal!r} must have 2 or 3 values (x m, y m[, yaw rad]), got {len(vals)}")
    yaw = vals[2] if len(vals) == 3 else None
    x, y = check_vector("goal", vals[:2], 2, "x m, y m")
    if yaw is not None:
        (yaw,) = check_vector("goal yaw", [yaw], 1, "rad")
    return x, y, yaw
