"""Box Pushing macro-actions as controllers, built on :mod:`macmujoco.controllers.mobile`.

* :class:`MoveToWaypoint`: Move_to_small_box(i) / Move_to_big_box(i). Plans a path on
  the grid around the boxes and the teammate (breadth-first search over free cells,
  then shortcuts wherever the straight segment keeps the robot clear of every obstacle),
  drives it leg by leg with :class:`~macmujoco.controllers.mobile.GoToPose` and ends at
  the waypoint facing north. Ends FAILED when no path exists or a leg is blocked
  (naming the teammate when it is the obstacle ahead), TIMED_OUT after its maximum
  duration.
* :class:`BoxPush`: Push (and the primitive Move_forward, with a distance of one
  cell). A :class:`~macmujoco.controllers.mobile.Push` that also ends when a box reaches
  the goal area, when it arrives in the last cell before the boundary, on touching the
  boundary or the teammate, and when it pushes the big box alone: pressing on it while
  the teammate has not touched it in this push, whether the box stays still (0.5 s) or
  moves (2 cm): FAILED with the penalty, never a penalty-free stall. Hits set the
  outcome's ``penalty``.
* :class:`CardinalTurn`: Turn_left / Turn_right to the next compass heading.

The world queries (where the boxes and the teammate are, which geoms are what) come
from a :class:`BoxWorld` view (:class:`~macmujoco.domains.box_pushing.scene.BoxPushingWorld`),
never from the environment: the boxes from the modelled box tracker, the teammate from
its communicated localisation, the robot's own pose from its localisation
(:mod:`macmujoco.sim.sensing`), contacts from the bumper. Kept privileged, and why:
``box_in_goal`` (the task's goal event, the referee's signal that also gives the
reward) and the geom ids of what is touched (a bumper's contact sensor tells *that*
it touches; which object it is comes from the ids: a stand-in for the robot's
recognising the box it pushes against, which the tracker also tells).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

from macmujoco.controllers.base import Controller
from macmujoco.controllers.mobile import GoToPose, Push, Turn
from macmujoco.domains.box_pushing.grid import HALF_PI, STEP, Grid, heading_of_yaw, yaw_of_heading
from macmujoco.status import Outcome, Status

if TYPE_CHECKING:
    from macmujoco.sim.robots import TurtleBot
    from macmujoco.sim.simulation import Simulation

#: clearance (m) kept between a planned robot path and the boxes / the teammate
PATH_CLEARANCE = 0.04
#: Push: "pushing the big box alone" is pressing on it while the teammate has not
#: touched it during this push (a joint push), and either for this many seconds while
#: it moves slower than BIG_BOX_STILL m/s ...
ALONE_WINDOW = 0.5
BIG_BOX_STILL = 0.02  # m/s
#: ... or while it has moved this far (m) since the push began (the physics let one
#: robot move it: also a failed push with the penalty, never a penalty-free stall)
BOX_MOVED = 0.02
#: Move_forward: a move this close (m) to the next cell's centre at the tick's end arrived
ARRIVAL_TOL = 0.03
#: Push: relative speed change per radian of big-box yaw (keeps a joint push square)
SQUARE_GAIN = 8.0
#: Push: speed (m/s) at which the bumper first touches what is ahead
APPROACH_SPEED = 0.1


class BoxWorld(Protocol):
    """What the Box Pushing controllers need to know about the scene."""

    grid: Grid
    #: geoms of the boxes (what a push may touch besides walls and the teammate)
    solid_geoms: frozenset[int]
    #: the two robots, by agent index (a push asks whether the teammate is on the box)
    robots: list[TurtleBot]

    def obstacles(self, me: int) -> list[tuple[float, float, float, float]]:
        """Axis-aligned rectangles (x0, y0, x1, y1) m of the boxes and the teammate's
        footprint, as seen by robot ``me``."""
        ...

    def blocked_cells(self, me: int) -> set[tuple[int, int]]:
        """Cells robot ``me`` must not enter (boxes, the teammate)."""
        ...

    def teammate_xy(self, me: int) -> tuple[float, float]:
        ...

    def box_in_goal(self) -> str | None:
        """The name of a box whose centre is in the goal area, or None."""
        ...

    def big_box_speed(self, me: int) -> float:
        """Planar speed of the big box (m/s) as robot ``me`` senses it."""
        ...

    def big_box_pose(self, me: int) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of the big box as robot ``me`` senses it."""
        ...


# --------------------------------------------------------------------- planning
def grid_path(grid: Grid, start: tuple[int, int], goal: tuple[int, int],
              blocked: set[tuple[int, int]]) -> list[tuple[int, int]] | None:
    """Shortest 4-connected path of cells from ``start`` to ``goal`` avoiding ``blocked``
    (the start cell itself may be blocked); None when there is none. Ties prefer moving
    east/west first, like the abstract backend."""
    if goal in blocked or not grid.inside(*goal):
        return None
    prev: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
    queue = deque([start])
    order = (1, 3, 0, 2)  # E, W, N, S
    while queue:
        cell = queue.popleft()
        if cell == goal:
            break
        x, y = cell
        for h in order:
            dx, dy = STEP[h]
            nxt = (x + dx, y + dy)
            if nxt not in prev and grid.inside(*nxt) and nxt not in blocked:
                prev[nxt] = cell
                queue.append(nxt)
    if goal not in prev:
        return None
    path = [goal]
    while path[-1] != start:
        path.append(prev[path[-1]])  # type: ignore[arg-type]
    path.reverse()
    return path


def segment_clear(p: tuple[float, float], q: tuple[float, float],
                  obstacles: Sequence[tuple[float, float, float, float]], radius: float) -> bool:
    """Whether a disc of ``radius`` m moving from ``p`` to ``q`` stays clear of every
    rectangle (sampled every 2 cm)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    n = max(1, int(math.hypot(dx, dy) / 0.02))
    r2 = radius * radius
    for k in range(n + 1):
        t = k / n
        x, y = p[0] + t * dx, p[1] + t * dy
        for x0, y0, x1, y1 in obstacles:
            ex = x0 - x if x < x0 else x - x1 if x > x1 else 0.0
            ey = y0 - y if y < y0 else y - y1 if y > y1 else 0.0
            if ex * ex + ey * ey < r2:
                return False
    return True


def shortcut(points: list[tuple[float, float]],
             obstacles: Sequence[tuple[float, float, float, float]], radius: float
             ) -> list[tuple[float, float]]:
    """Drop the intermediate points of ``points[0] -> ... -> points[-1]`` that a straight
    segment can skip (greedy: always jump to the farthest visible point)."""
    out = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1 and not segment_clear(points[i], points[j], obstacles, radius):
            j -= 1
        out.append(points[j])
        i = j
    return out


# -------------------------------------------------------------------- move to
class MoveToWaypoint(Controller):
    """Drive robot ``me`` to ``goal`` (x m, y m) and end facing north (see module doc).

    The goal's cell must be free (``goal=None``: there is no waypoint, it fails at
    once); the path is planned at start and re-planned from the robot's position
    before every leg. Each leg is a GoToPose (cruise ``speed`` m/s).
    """

    name = "move_to_waypoint"

    def __init__(self, robot: TurtleBot, world: BoxWorld, me: int,
                 goal: tuple[float, float] | None, *, speed: float = 0.6,
                 max_duration: float = 60.0) -> None:
        super().__init__(robot, max_duration=max_duration)
        self.world, self.me = world, me
        self.goal = None if goal is None else (float(goal[0]), float(goal[1]))
        self.speed = speed
        self.leg: GoToPose | None = None
        self.legs_done = 0

    def _plan(self) -> list[tuple[float, float]] | None:
        if self.goal is None:
            return None
        grid, me = self.world.grid, self.me
        x, y, _ = self.robot.localise()
        goal_cell = grid.cell_of(*self.goal)
        path = grid_path(grid, grid.cell_of(x, y), goal_cell, self.world.blocked_cells(me))
        if path is None:
            return None
        pts = [(x, y)] + [grid.centre(*c) for c in path[1:-1]] + [self.goal]
        radius = self.robot.body_radius + PATH_CLEARANCE
        return shortcut(pts, self.world.obstacles(me), radius)[1:]

    def _next_leg(self, sim: Simulation) -> None:
        """Plan from the current pose and start the next GoToPose leg (None: no path)."""
        pts = self._plan()
        if pts is None:
            self.leg = None
            return
        self._final = len(pts) == 1
        target = (*pts[0], HALF_PI if self._final else None)
        tol = 0.05 if self._final else 0.12
        self.leg = GoToPose(self.robot, target, pos_tol=tol, cruise_speed=self.speed,
                            max_turn_rate=3.0, max_ang_accel=10.0, stall_window=1.5)
        self.leg.start(sim)

    def _no_path_reason(self) -> str:
        if self.goal is None:
            return "no waypoint: the box is in the bottom row (no cell below it)"
        grid = self.world.grid
        if grid.cell_of(*self.world.teammate_xy(self.me)) == grid.cell_of(*self.goal):
            return "blocked by teammate: it stands on the waypoint"
        return "no path to the waypoint (walled in by boxes)"

    def _begin(self, sim: Simulation) -> None:
        self.legs_done = 0
        self._next_leg(sim)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        for _ in range(8):  # legs that end at once (already there) are skipped through
            leg = self.leg
            if leg is None:
                return Status.FAILED, self._no_path_reason()
            if leg.poll(sim).status is Status.RUNNING:
                return None
            if leg.status is not Status.SUCCEEDED:
                tx, ty = self.world.teammate_xy(self.me)
                x, y, _ = self.robot.localise()
                if math.hypot(tx - x, ty - y) < 2.5 * self.robot.body_radius + 0.1:
                    return Status.FAILED, f"blocked by teammate ({leg.reason})"
                return Status.FAILED, leg.reason
            self.legs_done += 1
            if self._final:
                return Status.SUCCEEDED, f"reached the waypoint facing north ({self.legs_done} legs)"
            self._next_leg(sim)
        return None

    def _command(self, sim: Simulation) -> None:
        self.leg._command(sim)

    def _timeout_reason(self, sim: Simulation) -> str:
        return f"did not reach the waypoint within {self.max_duration:g} s"


# ------------------------------------------------------------------------ push
class BoxPush(Push):
    """Push forward (see the module docstring); ``penalty`` is True after a hit.

    ``distance``: None for the macro-action (it stops by itself in the last cell before
    the boundary), or the metres to the next cell centre for the primitive Move_forward.
    """

    name = "box_push"

    def __init__(self, robot: TurtleBot, world: BoxWorld, me: int, *, big_box_geoms: frozenset[int],
                 teammate_geoms: frozenset[int], distance: float | None = None,
                 speed: float = 0.4, max_accel: float = 1.0, max_duration: float = 60.0) -> None:
        super().__init__(robot, distance=distance, speed=speed, until_contact=None,
                         predicate=None, stall_time=1.0, stall_distance=0.02,
                         max_accel=max_accel, max_duration=max_duration)
        self.world, self.me = world, me
        self.big_box_geoms = big_box_geoms
        self.teammate_geoms = teammate_geoms
        self.penalty = False

    def _begin(self, sim: Simulation) -> None:
        grid = self.world.grid
        x, y, yaw = self.robot.localise()
        h = heading_of_yaw(yaw)
        if self.distance is None:
            # the last cell before the boundary along the heading; starting in it means
            # the push goes into the wall (a hit), as in the abstract dynamics
            ix, iy = grid.cell_of(x, y)
            dx, dy = STEP[h]
            while grid.inside(ix + dx, iy + dy):
                ix, iy = ix + dx, iy + dy
            cx, cy = grid.centre(ix, iy)
            along = (cx - x) * math.cos(yaw) + (cy - y) * math.sin(yaw)
            self._stop_at = along if along > 0.25 * grid.cell else None
        else:
            self._stop_at = None
        self._lane = (yaw_of_heading(h), grid.centre(*grid.cell_of(x, y)))
        super()._begin(sim)
        self._alone_since = math.inf
        self._touched = False
        self._on_big_box = False
        self._joined = False  # the teammate touched the big box while this robot did
        self._box_start = self.world.big_box_pose(self.me)[:2]
        self._walls = sim.wall_geoms
        self._solid = self.world.solid_geoms | self.teammate_geoms | sim.wall_geoms

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        goal_box = self.world.box_in_goal()
        if goal_box is not None:
            return Status.SUCCEEDED, f"{goal_box} reached the goal area"
        contacts = self.robot.contact_geoms()  # one contact query per control period
        if contacts:
            wall = contacts & self._walls
            if wall:
                self.penalty = True
                name = sim.model.geom(min(wall)).name
                return Status.FAILED, f"hit the boundary (touched {name})"
            if not self._touched and contacts & self._solid:
                self._touched = True
            if contacts & self.teammate_geoms:
                return Status.FAILED, "blocked by teammate"
            self._on_big_box = bool(contacts & self.big_box_geoms)
            if self._on_big_box and not self._joined:
                mate = self.world.robots[1 - self.me]
                self._joined = mate.touching(self.big_box_geoms) is not None
        else:
            self._on_big_box = False
        end = super()._check(sim)  # distance and stall (walls are handled above)
        if end is not None:
            if end[0] is Status.FAILED:
                return self._stall_reason(contacts, end[1])
            return end
        if self._stop_at is not None and self.travelled >= self._stop_at - 0.01:
            return Status.SUCCEEDED, "stopped at the boundary (last cell)"
        if self._on_big_box and not self._joined:
            if self._box_moved():
                self.penalty = True
                return Status.FAILED, "pushed the big box alone (it moved)"
            if self.world.big_box_speed(self.me) < BIG_BOX_STILL:
                now = sim.data.time
                if self._alone_since == math.inf:
                    self._alone_since = now
                elif now - self._alone_since >= ALONE_WINDOW - 1e-6:
                    self.penalty = True
                    return Status.FAILED, "pushed the big box alone (it does not move)"
            else:
                self._alone_since = math.inf
        else:
            self._alone_since = math.inf
        return None

    def _box_moved(self) -> bool:
        """Whether the big box has moved since this push began (a joint push)."""
        x, y, _ = self.world.big_box_pose(self.me)
        x0, y0 = self._box_start
        return math.hypot(x - x0, y - y0) >= BOX_MOVED

    def _stall_reason(self, contacts: set[int], reason: str) -> tuple[Status, str]:
        if contacts & self.big_box_geoms and not self._joined:
            self.penalty = True
            return Status.FAILED, "pushed the big box alone"
        return Status.FAILED, reason

    def _command(self, sim: Simulation) -> None:
        # drive along the grid line through the start cell's centre in the compass
        # direction of the start heading (steering back onto it), so two robots
        # pushing side by side keep their lanes one cell apart
        v = self.speed
        limit = self._stop_at if self._stop_at is not None else self.distance
        if limit is not None:
            rem = max(limit - self.travelled, 0.0)
            v = min(v, math.sqrt(1.6 * self.max_accel * rem), 4.0 * rem + 0.02)
        if not self._touched:
            # approach what is ahead gently (no shove on impact), then push at speed
            v = min(v, max(APPROACH_SPEED, 2.5 * self.robot.front_range()))
        x, y, yaw = self.robot.localise()
        ref, (lx, ly) = self._lane
        if self._on_big_box:
            # keep the big box square: the pusher whose end of the box leads slows down,
            # the one that lags speeds up (the box's yaw error times the side it is on)
            bx, by, byaw = self.world.big_box_pose(self.me)
            side = -(x - bx) * math.sin(ref) + (y - by) * math.cos(ref)  # + = left
            lead = -math.remainder(byaw, math.pi) * (1.0 if side > 0 else -1.0)
            v *= max(0.2, min(1.5, 1.0 - SQUARE_GAIN * lead))
        lateral = -(x - lx) * math.sin(ref) + (y - ly) * math.cos(ref)
        want = ref - max(-0.35, min(0.35, 2.5 * lateral))
        w = max(-1.0, min(1.0, 4.0 * math.remainder(want - yaw, 2.0 * math.pi)))
        self._drive(v, w)

    def interrupt(self, reason: str, status: Status = Status.TIMED_OUT) -> Outcome:
        """End a primitive Move_forward at the tick boundary: FAILED with the penalty
        when it presses alone on the big box, SUCCEEDED when it has covered its distance
        (within ARRIVAL_TOL), else TIMED_OUT ("the tick ended: moved ..."); a ``status``
        other than TIMED_OUT ends it with ``reason``, as any controller."""
        if status is not Status.TIMED_OUT:
            return super().interrupt(reason, status)
        if self.status is Status.RUNNING:
            if not self._joined and self.robot.contact_geoms() & self.big_box_geoms and (
                    self.world.big_box_speed(self.me) < BIG_BOX_STILL or self._box_moved()):
                self.penalty = True
                self.finish(Status.FAILED, "pushed the big box alone")
            elif self.travelled >= self.distance - ARRIVAL_TOL:
                self.finish(Status.SUCCEEDED, f"moved {self.travelled:.3f} m to the next cell "
                                              f"(asked {self.distance:.3f} m)")
            else:
                self.finish(Status.TIMED_OUT, f"the tick ended: moved {self.travelled:.2f} m of "
                                              f"{self.distance:.2f} m")
        return self.outcome


# ------------------------------------------------------------------------ turn
class CardinalTurn(Turn):
    """Turn in place to the next compass heading: ``direction`` +1 left, -1 right."""

    name = "cardinal_turn"

    def __init__(self, robot: TurtleBot, direction: int, *, max_duration: float) -> None:
        h = heading_of_yaw(robot.localise()[2])
        target = (h - 1) % 4 if direction > 0 else (h + 1) % 4
        super().__init__(robot, heading=yaw_of_heading(target), tol=0.02, max_turn_rate=3.0,
                         max_ang_accel=12.0, stall_window=0.8, max_duration=max_duration)
        self.direction = direction

    def _command(self, sim: Simulation) -> None:
        # the foundation Turn's profile, with a stiffer final approach (8 rad/s per rad
        # instead of 3) so that a quarter turn settles within one 1 s tick
        rem = self.angle - self._turned
        a = abs(rem)
        w = max(0.15, min(self.max_turn_rate, math.sqrt(1.6 * self.max_ang_accel * a), 8.0 * a))
        self._drive(0.0, math.copysign(w, rem))
