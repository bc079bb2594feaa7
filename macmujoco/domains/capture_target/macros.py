"""Capture Target's controllers: Move_to_Target (chase a moving goal cell around
obstacles) and the primitive one-cell move.

:class:`ChaseTarget` is the foundation's :class:`~macmujoco.controllers.mobile.GoToPose`
(its turn-then-drive law, acceleration limits and rangefinder slow-down) with a goal
that the environment may move every tick (:meth:`ChaseTarget.retarget`: the last
observed target cell) and a waypoint recomputed every control period:

* the robot heads for an *approach slot*: one of the four points :data:`SLOT_RADIUS` m
  east, north, west or south of the goal cell centre that lie inside the walls, the
  nearest to it except the one nearest the teammate when the teammate is near the goal.
  So the two robots end on different sides of the target, at least 90 degrees apart
  (two TurtleBots and the puck cannot share one point), even when the target is in a
  corner, where only two slots exist;
* when the teammate or the target puck lies on the straight way to the slot, it heads
  for a detour point beside that obstacle instead;
* a slip (the domain's transition noise) shifts the waypoint by one cell sideways for
  the tick it is set.

Sensing: the robot's own pose from its localisation, the teammate's from the teammate's
localisation (communicated), the goal from the agent's last observation. Kept
privileged, and why: the puck's centre (``puck()``) for the detour around it, a stand-in
for seeing the puck ahead with the rangefinders (the goal itself is never read from the
simulator).

It SUCCEEDS as soon as the robot's centre is within ``reach`` m of the goal cell centre,
FAILS ("blocked") when that distance has not dropped by 2 cm for ``stall_window`` s
(a changed goal restarts this clock), and ends TIMED_OUT after ``max_duration`` s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from macmujoco.checks import check_positive
from macmujoco.controllers.mobile import GoToPose, MobileController
from macmujoco.sim.geometry import wrap_angle
from macmujoco.status import Status

if TYPE_CHECKING:
    from macmujoco.sim.robots import TurtleBot
    from macmujoco.sim.simulation import Simulation

#: distance (m) from the goal cell centre to the approach slot
SLOT_RADIUS = 0.3
#: directions of the four approach slots around a goal: east, north, west, south
_SLOT_DIRS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))
#: the teammate counts as "at the goal" within this distance (m) of it
TEAMMATE_NEAR = 0.8
#: clearances (m) kept from the teammate's and the puck's centres when detouring
TEAMMATE_CLEARANCE = 0.40
PUCK_CLEARANCE = 0.30
#: a detour point closer than this (m) to the robot is ignored
MIN_DETOUR = 0.1
#: CellStep backs up when the goal lies more than this (rad) off its heading
REVERSE_BEARING = 0.5 * math.pi + 0.2
#: CellStep drives only while its heading error is below this (rad)
DRIVE_ERROR = 0.6
#: the robot centre keeps this far (m) from the walls
WALL_MARGIN = 0.2


def _detour(px: float, py: float, wx: float, wy: float, ox: float, oy: float,
            clearance: float) -> tuple[float, float] | None:
    """A point beside obstacle (ox, oy) when it is within ``clearance`` m of the
    segment P->W (away from its ends), else None."""
    sx, sy = wx - px, wy - py
    ll = sx * sx + sy * sy
    if ll < 1e-12:
        return None
    t = ((ox - px) * sx + (oy - py) * sy) / ll
    if t <= 0.0 or t >= 1.0:
        return None
    cx, cy = px + t * sx, py + t * sy
    dx, dy = cx - ox, cy - oy
    d = math.hypot(dx, dy)
    if d >= clearance:
        return None
    if d < 1e-6:  # straight through the centre: pass on the left of the way
        dx, dy, d = -sy, sx, math.sqrt(ll)
    k = (clearance + 0.1) / d
    return ox + k * dx, oy + k * dy


def _nearest(points: tuple[tuple[float, float], ...], x: float, y: float) -> int:
    """Index of the point nearest (x, y) (the first of equally near ones, as ``min``)."""
    best, k = math.inf, 0
    for i, (px, py) in enumerate(points):
        d = (px - x) ** 2 + (py - y) ** 2
        if d < best:
            best, k = d, i
    return k


class ChaseTarget(GoToPose):
    """Move_to_Target for one TurtleBot (see the module docstring).

    Args:
        robot: the robot it drives.
        goal: the goal cell centre (x m, y m).
        teammate: the other robot (its pose is read every control period).
        puck: a callable returning the target puck's centre (x m, y m).
        arena: side of the square arena (m), for keeping waypoints inside.
        reach: success radius (m) around the goal cell centre.
        max_duration: simulated seconds before it ends TIMED_OUT.
    """

    name = "chase_target"
    goal_help = "X,Y: the goal cell centre (m)"

    def __init__(self, robot: TurtleBot, goal: tuple[float, float], *, teammate: TurtleBot,
                 puck: Callable[[], tuple[float, float]], arena: float, reach: float, max_duration: float,
                 cruise_speed: float = 0.6, max_turn_rate: float = 3.0,
                 max_ang_accel: float = 12.0, max_accel: float = 1.5,
                 stall_window: float = 3.0) -> None:
        super().__init__(robot, (goal[0], goal[1], None), pos_tol=reach,
                         cruise_speed=cruise_speed, max_turn_rate=max_turn_rate,
                         max_accel=max_accel, max_ang_accel=max_ang_accel,
                         stall_window=stall_window, max_duration=max_duration)
        self.cell_goal = (float(goal[0]), float(goal[1]))
        self.teammate = teammate
        self.puck = puck
        self.arena = float(arena)
        self._goal_slots = self._slots()
        self.reach = float(reach)
        self.slip = (0.0, 0.0)
        self.goal_dist = math.inf

    def retarget(self, goal: tuple[float, float]) -> None:
        """Move the goal cell centre (m); restarts the stall clock when it changes."""
        g = (float(goal[0]), float(goal[1]))
        if g != self.cell_goal:
            self.cell_goal = g
            self._goal_slots = self._slots()
            self._progress.reset(math.inf, self.sim.data.time)

    def set_slip(self, dx: float, dy: float) -> None:
        """Shift the waypoint by (dx, dy) m until changed (the tick's transition noise)."""
        self.slip = (float(dx), float(dy))

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        self._progress.reset(math.inf, sim.data.time)

    def _slots(self) -> tuple[tuple[float, float], ...]:
        """The approach slots of the current goal that lie inside the walls (computed
        when the goal changes, kept in ``_goal_slots``)."""
        gx, gy = self.cell_goal
        lo, hi = WALL_MARGIN, self.arena - WALL_MARGIN
        out = []
        for dx, dy in _SLOT_DIRS:
            sx, sy = gx + SLOT_RADIUS * dx, gy + SLOT_RADIUS * dy
            if lo <= sx <= hi and lo <= sy <= hi:
                out.append((sx, sy))
        return tuple(out)

    def _waypoint(self, x: float, y: float) -> tuple[float, float]:
        gx, gy = self.cell_goal
        slots = self._goal_slots
        qx, qy, _ = self.teammate.localise()
        if len(slots) > 1 and math.hypot(qx - gx, qy - gy) < TEAMMATE_NEAR:
            k = _nearest(slots, qx, qy)  # the teammate's slot is taken
            slots = slots[:k] + slots[k + 1:]
        wx, wy = slots[_nearest(slots, x, y)]
        w = _detour(x, y, wx, wy, qx, qy, TEAMMATE_CLEARANCE)
        if w is None:
            tx, ty = self.puck()
            w = _detour(x, y, wx, wy, tx, ty, PUCK_CLEARANCE)
        if w is not None and math.hypot(w[0] - x, w[1] - y) > MIN_DETOUR:
            wx, wy = w  # (a detour point where the robot already is would stall it)
        wx += self.slip[0]
        wy += self.slip[1]
        lo, hi = WALL_MARGIN, self.arena - WALL_MARGIN
        return (lo if wx < lo else hi if wx > hi else wx), (lo if wy < lo else hi if wy > hi else wy)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        x, y, yaw = self.robot.localise()
        gx, gy = self.cell_goal
        dist = math.hypot(gx - x, gy - y)
        self.goal_dist = dist
        if dist <= self.reach:
            return Status.SUCCEEDED, (f"reached the last seen target cell ({dist:.2f} m <= "
                                      f"{self.reach:g} m from its centre)")
        if self._progress.stalled(dist, sim.data.time):
            what = self.robot.front_range()
            return Status.FAILED, (f"blocked: {dist:.2f} m from the goal cell for "
                                   f"{self.stall_window:g} s (obstacle {what:.2f} m ahead)")
        wx, wy = self._waypoint(x, y)
        self.goal = (wx, wy, None)
        dx, dy = wx - x, wy - y
        self._err = (math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - yaw), 0.0)
        self._aligning = False
        return None

    def target_pose(self) -> tuple[float, float, float | None]:
        return self.cell_goal[0], self.cell_goal[1], None


class CellStep(MobileController):
    """A primitive one-cell move: drive to a cell centre, forwards or in reverse.

    A differential drive cannot move sideways, so the robot first turns (towards the
    goal, or away from it when the goal lies behind: then it backs up, which saves the
    half turn) with the fastest yaw rate from which it can still stop on the heading
    (at most ``turn_rate`` rad/s, ``max_ang_accel`` rad/s^2), starts driving once the
    heading error is below :data:`DRIVE_ERROR` rad, and brakes to stop on the centre
    (at most ``speed`` m/s, ``max_accel`` m/s^2). It SUCCEEDS within ``pos_tol`` m of
    the centre and ends TIMED_OUT after ``max_duration`` s (one decision tick in the
    domain; in 1 s a move that starts with a quarter turn covers about 0.3 m of its
    0.5 m: it has entered the goal cell but stops short of the centre, and the next
    action starts from there). Set :attr:`goal` (x m, y m) before ``start``.
    """

    name = "cell_step"
    goal_help = "X,Y: the cell centre (m)"

    def __init__(self, robot: TurtleBot, *, speed: float = 0.8, turn_rate: float = 4.0,
                 max_accel: float = 2.0, max_ang_accel: float = 16.0, pos_tol: float = 0.04,
                 max_duration: float = 1.0) -> None:
        super().__init__(robot, max_duration=max_duration, max_accel=max_accel,
                         max_ang_accel=max_ang_accel)
        self.speed = check_positive("speed", speed, unit="m/s")
        self.turn_rate = check_positive("turn_rate", turn_rate, unit="rad/s")
        self.pos_tol = check_positive("pos_tol", pos_tol, unit="m")
        self.goal = (math.nan, math.nan)
        self.direction = 1.0
        self._state = (0.0, 0.0)

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        gx, gy = self.goal
        if not sim.in_bounds(gx, gy, self.robot.body_radius):
            raise ValueError(f"goal (x={gx:g}, y={gy:g}) is outside the arena {sim.bounds}")
        x, y, yaw = self.start_pose
        bearing = wrap_angle(math.atan2(gy - y, gx - x) - yaw)
        self.direction = 1.0 if abs(bearing) <= REVERSE_BEARING else -1.0
        self._dt = sim.control_period

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        x, y, yaw = self.robot.localise()
        gx, gy = self.goal
        dx, dy = gx - x, gy - y
        dist = math.hypot(dx, dy)
        if dist <= self.pos_tol:
            return Status.SUCCEEDED, f"reached the cell centre ({dist:.3f} m <= {self.pos_tol:g} m)"
        facing = yaw if self.direction > 0.0 else yaw + math.pi
        self._state = (dist, wrap_angle(math.atan2(dy, dx) - facing))
        return None

    def _command(self, sim: Simulation) -> None:
        dist, err = self._state
        a = abs(err)
        w = math.copysign(min(self.turn_rate, math.sqrt(1.6 * self.max_ang_accel * a),
                              a / self._dt), err)
        v = 0.0
        if a < DRIVE_ERROR:
            along = dist * math.cos(err)
            if along > 0.0:
                v = self.direction * min(self.speed, math.sqrt(1.6 * self.max_accel * along),
                                         along / self._dt)
        self._drive(v, w)

    def target_pose(self) -> tuple[float, float, float | None]:
        return self.goal[0], self.goal[1], None
