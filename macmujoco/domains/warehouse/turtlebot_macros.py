"""TurtleBot macro-action controllers of the Warehouse: lane routes and Get_Tool.

Each TurtleBot drives on its own east-west lane (:data:`~warehouse_scene.LANES`), so the
two never meet head-on. :func:`route` turns "go to slot S" into waypoints: onto the lane
(straight up or down when leaving a table spot, else diagonally towards S), along the
lane, then off it to S when S is not on the lane (TurtleBot 0's table spot).

:class:`RouteDrive` follows the waypoints: turn in place when the next waypoint is
more than 0.6 rad off the heading, otherwise drive with a speed profile (at most
``speed`` m/s, slowing for corners and to stop at the end) and steer towards the
waypoint. It yields (stops) while the teammate is on the next 0.7 m of its path:
TurtleBot 0 always yields, TurtleBot 1 only when TurtleBot 0 is not yielding to it, so
crossings never deadlock. While ``hold()`` is true (the human is lifting a tool out of
this robot's basket: driving off would drag the welded tool through the basket's walls)
it stands still before moving off. It SUCCEEDS within ``pos_tol`` m of the goal; FAILED when it
makes no progress for ``stall_window`` s while not yielding, or yields for more than
``yield_limit`` s; TIMED_OUT after ``max_duration`` s.

:class:`GetTool` is a RouteDrive to the robot's table spot that then holds still
(``phase == "wait"``; started within 0.2 m of the spot it drives straight onto it); it
SUCCEEDS when a tool lands in its basket, and is TIMED_OUT at the end of the
:data:`~macmujoco.domains.warehouse.spec.GET_TOOL_WAIT`-th tick after its arrival tick.
Units: metres, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from macmujoco.checks import check_positive
from macmujoco.controllers.mobile import MobileController
from macmujoco.domains.warehouse.scene import LANES, TABLE_SPOTS
from macmujoco.domains.warehouse.spec import GET_TOOL_WAIT
from macmujoco.sim.geometry import wrap_angle
from macmujoco.status import Outcome, Status

if TYPE_CHECKING:
    from macmujoco.sim.robots import TurtleBot
    from macmujoco.sim.simulation import Simulation

#: how close (m) the teammate's centre may come to the path ahead before yielding: the
#: two bodies' radii (2 x 0.178 m) plus 4 mm. The table spots are 0.4 m apart and a robot
#: stops within 3 cm of its spot, so a robot parked at its spot never blocks the other's
#: way to the neighbouring spot.
YIELD_CLEARANCE = 0.36
#: how far ahead (m) along the path the teammate is looked for.
LOOK_AHEAD = 0.7
#: a waypoint closer than this (m) to the previous one is dropped.
MIN_SEGMENT = 0.05
#: a Get_Tool started this close (m) to its table spot drives straight onto it.
NEAR_SPOT = 0.2


def route(i: int, x: float, y: float, goal: tuple[float, float]) -> list[tuple[float, float]]:
    """Waypoints (m) for TurtleBot ``i`` from (x, y) to ``goal`` via its lane."""
    lane = LANES[i]
    gx, gy = goal
    pts: list[tuple[float, float]] = []
    if abs(y - lane) > 0.1:
        tx, ty = TABLE_SPOTS[i]
        if math.hypot(x - tx, y - ty) < 0.2 or abs(gx - x) < 0.05:
            pts.append((x, lane))  # straight onto the lane (leaving the table spot)
        else:
            step = math.copysign(min(0.6, abs(gx - x)), gx - x)
            pts.append((x + step, lane))
    if abs(gy - lane) > 0.05:
        pts.append((gx, lane))
    pts.append((gx, gy))
    out: list[tuple[float, float]] = []
    px, py = x, y
    for p in pts:
        if math.hypot(p[0] - px, p[1] - py) >= MIN_SEGMENT or p == pts[-1]:
            out.append(p)
            px, py = p
    return out


def _point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    n = dx * dx + dy * dy
    t = 0.0 if n < 1e-12 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / n))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


class RouteDrive(MobileController):
    """Drive TurtleBot ``index`` to ``goal`` (x m, y m) along its lane (module docstring).

    ``teammate()``: returns the teammate's (x, y) and whether it is yielding now;
    ``yielding``: this controller's own flag (read by the teammate's controller);
    ``hold()``: while true the robot stands still (not counted as a stall).
    """

    name = "route_drive"

    def __init__(self, robot: TurtleBot, index: int, goal: Sequence[float], *,
                 teammate: Callable[[], tuple[float, float, bool]],
                 hold: Callable[[], bool] | None = None, speed: float = 0.6,
                 pos_tol: float = 0.04, max_accel: float = 1.5, max_turn_rate: float = 2.5,
                 stall_window: float = 3.0, yield_limit: float = 8.0,
                 max_duration: float = 40.0) -> None:
        super().__init__(robot, max_duration=max_duration, max_accel=max_accel,
                         max_ang_accel=8.0)
        if index not in (0, 1):
            raise ValueError(f"index={index!r} must be 0 or 1 (TurtleBot 0 or 1)")
        self.index = index
        self.goal = (float(goal[0]), float(goal[1]))
        self.teammate = teammate
        self.hold = hold
        self.speed = check_positive("speed", speed, unit="m/s")
        limit = getattr(robot, "max_speed", math.inf)
        if self.speed > limit - 0.1:
            raise ValueError(f"speed={speed!r} m/s needs headroom below the robot's top speed "
                             f"of {limit:.3f} m/s")
        self.pos_tol = check_positive("pos_tol", pos_tol, unit="m")
        self.max_turn_rate = check_positive("max_turn_rate", max_turn_rate, unit="rad/s")
        self.stall_window = check_positive("stall_window", stall_window, unit="s")
        self.yield_limit = check_positive("yield_limit", yield_limit, unit="s")
        self.yielding = False
        self.phase = "idle"

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        x, y, _ = self.robot.localise()
        self.points = route(self.index, x, y, self.goal)
        self.k = 0
        self.phase = "drive"
        self.yielding = False
        self._yield_since = math.nan
        self._best = math.inf
        self._best_t = sim.data.time

    def target_pose(self) -> tuple[float, float, None]:
        return self.goal[0], self.goal[1], None

    def remaining(self, x: float, y: float) -> float:
        """Path length (m) still to drive from (x, y)."""
        pts = self.points
        d = math.hypot(pts[self.k][0] - x, pts[self.k][1] - y)
        for a, b in zip(pts[self.k:], pts[self.k + 1:]):
            d += math.hypot(b[0] - a[0], b[1] - a[1])
        return d

    def _arrived(self, sim: Simulation) -> tuple[Status, str] | None:
        return Status.SUCCEEDED, f"arrived at ({self.goal[0]:g}, {self.goal[1]:g})"

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self.phase != "drive":
            return self._hold_check(sim)
        x, y, _ = self.robot.localise()
        pts = self.points
        # advance past intermediate waypoints
        while self.k < len(pts) - 1 and math.hypot(pts[self.k][0] - x, pts[self.k][1] - y) < 0.08:
            self.k += 1
        gx, gy = self.goal
        if math.hypot(gx - x, gy - y) <= self.pos_tol and self.k == len(pts) - 1:
            self.yielding = False
            return self._arrived(sim)
        t = sim.data.time
        rem = self.remaining(x, y)
        if rem < self._best - 0.02:
            self._best, self._best_t = rem, t
        if self.hold is not None and self.hold():
            self._best_t = t  # standing still on purpose
        elif self.yielding:
            if t - self._yield_since > self.yield_limit:
                return Status.FAILED, (f"blocked by the teammate for {self.yield_limit:g} s "
                                       f"({rem:.2f} m to go)")
            self._best_t = t
        elif t - self._best_t > self.stall_window:
            return Status.FAILED, f"blocked: no progress for {self.stall_window:g} s ({rem:.2f} m to go)"
        return None

    def _hold_check(self, sim: Simulation) -> tuple[Status, str] | None:
        return None

    def _conflict(self, x: float, y: float) -> bool:
        tx, ty, other_yields = self.teammate()
        if math.hypot(tx - x, ty - y) > LOOK_AHEAD + YIELD_CLEARANCE:
            return False
        if self.index == 1 and other_yields:
            return False
        budget, ax, ay = LOOK_AHEAD, x, y
        for bx, by in self.points[self.k:]:
            seg = math.hypot(bx - ax, by - ay)
            if seg > budget:
                f = budget / seg
                bx, by = ax + f * (bx - ax), ay + f * (by - ay)
            if _point_segment(tx, ty, ax, ay, bx, by) < YIELD_CLEARANCE:
                # only what lies ahead of the robot counts (not the one beside or behind)
                return True
            budget -= seg
            if budget <= 0:
                break
            ax, ay = bx, by
        return False

    def _command(self, sim: Simulation) -> None:
        if self.phase != "drive" or (self.hold is not None and self.hold()):
            self._drive(0.0, 0.0)
            return
        x, y, yaw = self.robot.localise()
        pts = self.points
        wx, wy = pts[self.k]
        dist = math.hypot(wx - x, wy - y)
        bearing = wrap_angle(math.atan2(wy - y, wx - x) - yaw)
        last = self.k == len(pts) - 1
        if last and dist < 0.5 * self.pos_tol:
            self._drive(0.0, 0.0)
            return
        conflict = self._conflict(x, y)
        if conflict and not self.yielding:
            self._yield_since = sim.data.time
        self.yielding = conflict
        ab = abs(bearing)
        w = max(-self.max_turn_rate, min(self.max_turn_rate, 4.0 * bearing))
        if ab > 0.6 and dist > 0.5 * self.pos_tol:
            self._drive(0.0, w)  # face the waypoint first
            return
        if conflict:
            self._drive(0.0, 0.0)
            return
        if last:
            v_end, d_brake = 0.0, dist
        else:
            nx, ny = pts[self.k + 1]
            turn = abs(wrap_angle(math.atan2(ny - wy, nx - wx) - math.atan2(wy - y, wx - x)))
            v_end = self.speed * max(0.0, math.cos(min(turn, 0.5 * math.pi))) ** 2
            d_brake = dist
        v = min(self.speed, math.sqrt(v_end * v_end + 2.0 * 0.7 * self.max_accel * d_brake),
                v_end + 2.5 * dist if last else self.speed)
        v = max(v, 0.05) * (1.0 - ab / 0.6)
        self._drive(v, w)


class GetTool(RouteDrive):
    """Drive to the table spot of TurtleBot ``index`` and wait there (module docstring).

    While waiting, ``landed()`` is checked every control period: a true value (a tool
    came to rest in the basket) ends it SUCCEEDED. At the end of every tick after the
    one it arrived in (an arrival at a tick's end belongs to that tick; one at its very
    start, chosen at the spot, to its first tick) it counts a tick of waiting, and ends
    TIMED_OUT after :data:`GET_TOOL_WAIT` of them.
    """

    name = "get_tool"

    def __init__(self, robot: TurtleBot, index: int, *, landed: Callable[[], bool],
                 **kwargs: object) -> None:
        super().__init__(robot, index, TABLE_SPOTS[index], pos_tol=0.03, **kwargs)
        self.landed = landed
        self.arrival_time = math.nan
        self.start_tick = 0
        self.waited = 0

    def _begin(self, sim: Simulation) -> None:
        super()._begin(sim)
        self.start_tick = sim.tick  # the tick it starts in
        self.waited = 0
        x, y, _ = self.robot.localise()
        if math.hypot(x - self.goal[0], y - self.goal[1]) < NEAR_SPOT:
            # chosen again at (or next to) its spot: straight there, no detour via the
            # lane, so it arrives in its first tick (11 ticks to the timeout, as the
            # reference's Get_Tool chosen at the spot)
            self.points = [self.goal]

    def _arrived(self, sim: Simulation) -> tuple[Status, str] | None:
        self.phase = "wait"
        self.arrival_time = sim.data.time
        self._halt()
        return self._hold_check(sim)

    def _hold_check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self.landed():
            return Status.SUCCEEDED, "received a tool"
        return None

    def poll(self, sim: Simulation) -> Outcome:
        """The tick's end (:meth:`Simulation.run_tick`): the termination check, then one
        more tick of waiting counted (see the class docstring)."""
        super().poll(sim)
        if self.status is Status.RUNNING and self.phase == "wait":
            arrived = max(math.ceil(self.arrival_time / sim.decision_tick - 1e-9) - 1,
                          self.start_tick)
            if arrived < sim.tick:
                self.waited += 1
            if self.waited >= GET_TOOL_WAIT:
                self.finish(Status.TIMED_OUT, f"no tool after {GET_TOOL_WAIT} ticks of waiting")
        return self.outcome
