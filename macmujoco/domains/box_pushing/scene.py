"""The Box Pushing MuJoCo scene: arena, goal strip, two TurtleBots, two small boxes, a big box.

Composed with the foundation's :class:`~macmujoco.sim.compose.WorldBuilder` (PyMJCF).
The start layout is the abstract backend's :func:`macmujoco.domains.box_pushing.abstract.layout`
(DOMAINS.md), scaled by the cell size (default 0.5 m: a TurtleBot, 0.352 m across,
turns inside a cell with 7 cm to spare on each side).

Physical design (SI units):

* small boxes: cubes of side ``0.6 cell`` and :data:`SMALL_BOX_MASS` kg; sliding them
  on the floor (friction 0.5) takes ~2.5 N, a small fraction of what one robot pushes.
* the big box: ``1.8 cell x 0.7 cell`` (it spans two cells), with a mass chosen so that
  its sliding friction is :data:`BIG_BOX_FRICTION_RATIO` (1.5) times the largest
  forward thrust of one robot. That thrust is bounded by the wheel motors,
  ``2 tau_max / r_wheel`` (read from the robot model: ``actuator_forcerange`` and the
  wheel radius; 34 N for the TurtleBot), not by the tyres: the floor's friction (1.5)
  and sprung casters (the driven wheels carry ~90% of the weight) give the tyres more
  grip than that. So one robot pushing alone stalls its motors against a box in static
  friction, while two side by side have 2/1.5 = 1.33 times the force needed. This is
  physics, checked by tests; no rule in the code moves or blocks the box.
* the big box's torsional friction (``condim`` 4, :data:`BIG_BOX_TORSION` ``x cell`` m
  at each of its four floor contacts): a robot pushes the big box at the centre of one
  half, a quarter of its length off its centre, and sliding friction alone lets such a
  push turn the box about its far end with 0.64 times the force that slides it (one
  robot turned it ~35 degrees at 0.8x box mass). With the torsion the turn costs more
  than the slide, and the margin is what the ratio gives: one robot at full torque for
  3 s moves the box < 2 cm and turns it < 2 degrees with box mass or friction 0.8x to
  1.2x and robot mass 0.8x to 1.2x (margin 1.2 at 0.8x), while two robots still deliver
  it at 1.2x box mass (margin 1.11). The range is of one factor at a time: the
  0.8 x 0.8 corner (0.64 of the nominal friction force) and a two-robot push at
  1.2 x 1.2 (1.44) span 2.25x, more than the 2x between one and two robots' thrust, so
  no ratio serves both. A robot charging the box at full torque from its Move_to
  waypoint (~15 cm, ~1 m/s at impact) does move it by its momentum; the macro-actions
  never do that (Push approaches at 0.1 m/s until the bumper touches).
* friction: elliptic cones with ``impratio`` 10, so static friction holds (MuJoCo's
  default soft pyramidal friction lets a box under a sub-threshold push creep ~1 cm/s);
  the boxes' and the bumper's friction win against the floor's by ``priority``.
* the goal area: the top row, a green strip on the floor (visual only, no collision).
* collision filtering: the robots' deck and basket plates (Warehouse parts) do not
  collide here, and the floor only collides with wheels, casters and boxes (contype
  bit 2), which removes collision tests that can never produce a contact in this task.
* sleeping: bodies at rest (untouched boxes, standing robots) sleep until touched,
  which drops their contacts from the solver (about 30% less physics time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
from dm_control import mjcf

from macmujoco.domains.box_pushing.grid import Grid, yaw_of_heading
from macmujoco.domains.box_pushing.spec import Layout, layout
from macmujoco.sim.compose import WorldBuilder
from macmujoco.sim.geometry import yaw_from_quat
from macmujoco.sim.sensing import BOX_TRACKER_RANGE

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

#: default cell side (m)
CELL_SIZE = 0.5
#: allowed cell sides (m): a TurtleBot must turn inside a cell; boxes must fit
CELL_RANGE = (0.45, 1.0)
SMALL_BOX_MASS = 0.5  # kg
BOX_HEIGHT = 0.3  # m
BOX_FRICTION = 0.5  # sliding friction coefficient against the floor (wins by priority)
#: tyre/floor friction: with 1.5 the tyres grip beyond the wheel motors' torque limit,
#: so a robot pushing an immovable box stalls its motors instead of slipping its tyres
FLOOR_FRICTION = 1.5
#: the big box's sliding friction force / the largest thrust of one robot
BIG_BOX_FRICTION_RATIO = 1.5
#: torsional friction of the big box's floor contacts per metre of cell side (m / m):
#: 0.3 m at 0.5 m cells, 2.4 times the 0.125 m (sliding friction x the push's offset of
#: half a cell) above which turning the box under a one-robot push costs more than
#: sliding it
BIG_BOX_TORSION = 0.6
#: friction of the robots' bumper (shell) against anything (it wins by priority)
BUMPER_FRICTION = 0.2
#: contact time constant (s) and damping ratio of the casters against the floor
CASTER_SOLREF = (0.1, 1.0)
IMPRATIO = 10.0
GRAVITY = 9.81  # m/s^2

#: entity prefixes in the compiled model
ROBOT_PREFIXES = ("tb0", "tb1")
SMALL_BOX_PREFIXES = ("sb0", "sb1")
BIG_BOX_PREFIX = "bb"

_FLOOR_BIT = 2  # contype bit shared by the floor and what may touch it
_BODY_BIT = 1  # contype bit of everything that collides above the floor


def robot_thrust(model: mujoco.MjModel, prefix: str = "tb0") -> float:
    """The largest forward force (N) one robot's two wheel motors can exert.

    ``2 * tau_max / r``: the torque limit of the wheel actuators (``forcerange``, N m)
    over the wheel radius (m), both read from the compiled robot model.
    """
    total = 0.0
    for side in ("left", "right"):
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{prefix}/wheel_{side}")
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{prefix}/wheel_{side}")
        if a < 0 or g < 0:
            raise KeyError(f"robot {prefix!r} has no wheel_{side} actuator/geom")
        total += float(model.actuator_forcerange[a][1]) / float(model.geom_size[g][0])
    return total


@dataclass(frozen=True)
class SceneSpec:
    """Geometry and masses of one Box Pushing scene (metres, kilograms)."""
    grid: Grid
    layout: Layout
    small_box_side: float
    big_box_size: tuple[float, float]  # (east-west length, north-south depth)
    big_box_mass: float

    @property
    def big_box_friction_force(self) -> float:
        """Force (N) needed to slide the big box on the floor."""
        return BOX_FRICTION * self.big_box_mass * GRAVITY


def scene_spec(grid_size: int, cell_size: float = CELL_SIZE, thrust: float | None = None
               ) -> SceneSpec:
    """The :class:`SceneSpec` of an ``grid_size`` grid of ``cell_size`` m cells.

    ``thrust``: one robot's largest forward force (N); by default it is read from the
    TurtleBot model (:func:`robot_thrust`).
    """
    lay = layout(grid_size)
    if isinstance(cell_size, bool) or not isinstance(cell_size, (int, float)) or not (
            CELL_RANGE[0] <= cell_size <= CELL_RANGE[1]):
        raise ValueError(f"cell_size={cell_size!r} must be a number of metres in "
                         f"[{CELL_RANGE[0]}, {CELL_RANGE[1]}]")
    if thrust is None:
        thrust = _turtlebot_thrust()
    c = float(cell_size)
    mass = BIG_BOX_FRICTION_RATIO * thrust / (BOX_FRICTION * GRAVITY)
    return SceneSpec(Grid(lay.grid_size, c), lay, 0.6 * c, (1.8 * c, 0.7 * c), mass)


_THRUST: list[float] = []


def _turtlebot_thrust() -> float:
    if not _THRUST:
        b = WorldBuilder(size=(1.0, 1.0))
        b.add_robot("tb0", (0.5, 0.5, 0.0))
        _THRUST.append(robot_thrust(b.compile()))
    return _THRUST[0]


def build_scene(spec: SceneSpec) -> WorldBuilder:
    """Compose the scene of ``spec`` (not compiled): call ``.build(**clocks)`` on it."""
    grid, lay = spec.grid, spec.layout
    side = grid.size
    b = WorldBuilder(size=(side, side), name="box_pushing")
    root = b.root
    # elliptic friction cones with a high impedance ratio: static friction holds (a
    # box under a sub-threshold push creeps < 1 mm/s instead of ~1 cm/s)
    root.option.cone = "elliptic"
    root.option.impratio = IMPRATIO
    # resting bodies (boxes nobody touches, robots standing still) sleep: their
    # contacts drop out of the solver until something touches them (~30% faster)
    root.option.flag.sleep = "enable"
    # Floor checker squares of one cell, aligned with the cell edges.
    floor = root.find("geom", "floor")
    mid = round(grid.n / 2) * grid.cell
    floor.pos = [mid, mid, 0.0]
    floor.contype, floor.conaffinity = _FLOOR_BIT, _FLOOR_BIT
    floor.friction = [FLOOR_FRICTION, 0.005, 0.0001]
    # (the builtin checker is 2 x 2 squares per repeat; uniform repeats count per 2 m)
    root.find("material", "floor").texrepeat = [1.0 / grid.cell, 1.0 / grid.cell]
    # The goal area: the top row, a green strip (visual only).
    root.asset.add("material", name="goal", rgba=[0.3, 0.75, 0.35, 1.0], reflectance=0)
    root.worldbody.add("geom", name="goal_area", type="box", material="goal",
                       pos=[side / 2, grid.goal_y + grid.cell / 2, 0.0005],
                       size=[side / 2, grid.cell / 2, 0.0005],
                       contype=0, conaffinity=0, group=0)

    for prefix, (ix, iy, h) in zip(ROBOT_PREFIXES, lay.robots):
        x, y = grid.centre(ix, iy)
        frame = b.add_robot(prefix, (x, y, yaw_of_heading(h)))
        _filter_robot_collisions(frame)

    s = spec.small_box_side
    colours = ((0.85, 0.6, 0.25, 1.0), (0.85, 0.6, 0.25, 1.0))
    for k, (prefix, (ix, iy)) in enumerate(zip(SMALL_BOX_PREFIXES, lay.small_boxes)):
        x, y = grid.centre(ix, iy)
        _add_box(b, prefix, (s, s, BOX_HEIGHT), SMALL_BOX_MASS, (x, y), colours[k])
    bx, by = lay.big_box
    x, y = grid.centre(bx + 0.5, by)
    length, depth = spec.big_box_size
    _add_box(b, BIG_BOX_PREFIX, (length, depth, BOX_HEIGHT), spec.big_box_mass, (x, y),
             (0.6, 0.25, 0.2, 1.0), torsion=BIG_BOX_TORSION * grid.cell)
    return b


def _filter_robot_collisions(frame) -> None:
    """Deck/basket plates off; wheels and casters also touch the floor (bit 2).

    The shell keeps the class default (contype = conaffinity = 1), so it collides with
    walls, boxes and the other robot but is never tested against the floor. Visual
    geoms keep contype 0 from their class.
    """
    for geom in frame.find_all("geom"):
        name = geom.name or ""
        if name.startswith(("deck", "basket")):
            geom.contype, geom.conaffinity = 0, 0
        elif name.startswith("wheel_"):
            geom.contype, geom.conaffinity = _FLOOR_BIT | _BODY_BIT, _FLOOR_BIT | _BODY_BIT
        elif name.startswith("caster_"):
            geom.contype, geom.conaffinity = _FLOOR_BIT | _BODY_BIT, _FLOOR_BIT | _BODY_BIT
            # sprung casters (soft contact, as the Kobuki's spring-loaded wheel
            # suspension): the driven wheels carry ~90% of the weight, so their grip
            # (floor friction x load) exceeds the motors' thrust
            geom.solref = list(CASTER_SOLREF)
            geom.solmix = 100.0
        elif name == "base_shell":
            # a smooth bumper: low friction against boxes, walls and the teammate
            geom.friction = [BUMPER_FRICTION, 0.005, 0.0001]
            geom.priority = 2


def _add_box(b: WorldBuilder, prefix: str, size: tuple[float, float, float], mass: float,
             xy: tuple[float, float], rgba: tuple[float, ...], torsion: float = 0.0) -> None:
    """A free box of full extents ``size`` (m) and ``mass`` (kg) at ``xy`` (m);
    ``torsion`` > 0: torsional friction (m) of its floor contacts (``condim`` 4)."""

    model = mjcf.RootElement(model=prefix)
    body = model.worldbody.add("body", name="box")
    sx, sy, sz = size
    bits = _FLOOR_BIT | _BODY_BIT
    body.add("geom", name="box", type="box", size=[sx / 2, sy / 2, sz / 2],
             pos=[0, 0, sz / 2], mass=mass,
             friction=[BOX_FRICTION, torsion if torsion > 0 else 0.005, 0.0001],
             rgba=list(rgba), condim=4 if torsion > 0 else 3, contype=bits,
             conaffinity=bits, priority=1)
    b.add_object(prefix, model, (xy[0], xy[1], 0.0))


class BoxPushingWorld:
    """What the Box Pushing macro-actions see of the built scene (the
    :class:`~macmujoco.domains.box_pushing.macros.BoxWorld` view): the grid, the two
    robots, the boxes' poses and geoms, and the queries planned on them. The env owns
    one and hands it, never itself, to its controllers.

    Two kinds of readings: :meth:`box_pose` is the simulator's truth (for the env's
    rewards, global state and positions); the controllers' queries (:meth:`tracked_pose`,
    :meth:`obstacles`, :meth:`blocked_cells`, :meth:`big_box_pose`,
    :meth:`big_box_speed`, :meth:`waypoint`, :meth:`teammate_xy`) go through the
    modelled sensors of :mod:`macmujoco.sim.sensing`: the box tracker (pose with noise,
    seen within :data:`~macmujoco.sim.sensing.BOX_TRACKER_RANGE` m of the observing
    robot, else the last pose it saw: at reset, the known start layout) and the
    teammate's localised pose (communicated). One read is kept privileged:
    :meth:`box_in_goal`, the task's goal event (the signal that gives the reward and
    ends the episode), which ends every Push as a referee's whistle would.
    """
    def __init__(self, sim: Simulation, spec: SceneSpec) -> None:
        m, idx = sim.model, sim.index
        self.sim = sim
        self.grid = spec.grid
        self.robots = [sim.robot(p) for p in ROBOT_PREFIXES]
        self.robot_geoms = [sim.geom_ids(f"{p}/") for p in ROBOT_PREFIXES]
        self._small_body = [idx.id("body", f"{p}/box") for p in SMALL_BOX_PREFIXES]
        self._big_body = idx.id("body", f"{BIG_BOX_PREFIX}/box")
        self.big_geoms = sim.geom_ids(f"{BIG_BOX_PREFIX}/")
        #: geoms of the boxes (what a push may touch besides walls and the teammate)
        self.solid_geoms = self.big_geoms.union(*(sim.geom_ids(f"{p}/") for p in SMALL_BOX_PREFIXES))
        self._box_names = ("small box 0", "small box 1", "the big box")
        # views of the boxes' world positions (rows of data.xpos, updated in place)
        xpos = sim.data.xpos
        self.box_xpos = tuple(xpos[b] for b in (*self._small_body, self._big_body))
        big_j = int(m.body_jntadr[idx.id("body", f"{BIG_BOX_PREFIX}/")])
        self._big_dof = int(m.jnt_dofadr[big_j])
        half_small = spec.small_box_side / 2
        length, depth = spec.big_box_size
        self._half = [(half_small, half_small), (half_small, half_small), (length / 2, depth / 2)]
        self._teammate_half = self.robots[0].body_radius
        self.reset_tracker()

    def reset_tracker(self) -> None:
        """Forget what the box tracker saw (call at reset): each robot knows the start
        layout, the boxes' poses now."""
        start = [self.box_pose(k) for k in range(3)]
        self._seen = [list(start), list(start)]

    def tracked_pose(self, k: int, me: int) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of box k as robot ``me``'s box tracker reports it now
        (with the tracker's noise; the last pose seen when the box is out of range)."""
        x, y, yaw = self.box_pose(k)
        rx, ry, _ = self.robots[me].pose()
        if math.hypot(x - rx, y - ry) > BOX_TRACKER_RANGE:
            return self._seen[me][k]
        n = self.sim.noise
        if n.active:
            x, y, yaw = n.pose(self.sim, f"box{k}/by{me}", x, y, yaw, n.box_xy, n.box_yaw)
        self._seen[me][k] = (x, y, yaw)
        return x, y, yaw

    def box_pose(self, k: int) -> tuple[float, float, float]:
        """(x, y, yaw) of box k: 0, 1 the small boxes, 2 the big box (the simulator's
        truth: for the env, not the controllers)."""
        b = self._small_body[k] if k < 2 else self._big_body
        d = self.sim.data
        x, y = float(d.xpos[b][0]), float(d.xpos[b][1])
        w, qx, qy, qz = d.xquat[b].tolist()
        return x, y, yaw_from_quat(w, qx, qy, qz)

    def box_rect(self, k: int, me: int) -> tuple[float, float, float, float]:
        """Axis-aligned bounding rectangle (m) of box k as robot ``me`` tracks it."""
        x, y, yaw = self.tracked_pose(k, me)
        a, b = self._half[k]
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        hx, hy = c * a + s * b, s * a + c * b
        return x - hx, y - hy, x + hx, y + hy

    def obstacles(self, me: int) -> list[tuple[float, float, float, float]]:
        """Axis-aligned bounding rectangles (m) of the boxes and the teammate."""
        out = [self.box_rect(k, me) for k in range(3)]
        tx, ty = self.teammate_xy(me)
        r = self._teammate_half
        out.append((tx - r, ty - r, tx + r, ty + r))
        return out

    def blocked_cells(self, me: int) -> set[tuple[int, int]]:
        """Cells overlapped by a box or the teammate (more than 2 cm in)."""
        grid = self.grid
        out = set()
        for x0, y0, x1, y1 in self.obstacles(me):
            ax, ay = grid.cell_of(x0 + 0.02, y0 + 0.02)
            bx, by = grid.cell_of(x1 - 0.02, y1 - 0.02)
            for ix in range(ax, bx + 1):
                for iy in range(ay, by + 1):
                    out.add((ix, iy))
        return out

    def teammate_xy(self, me: int) -> tuple[float, float]:
        """The teammate's position (m) from its localisation, communicated."""
        x, y, _ = self.robots[1 - me].localise()
        return x, y

    def box_in_goal(self) -> str | None:
        """The name of a box whose centre is in the goal area now, or None."""
        gy = self.grid.goal_y
        for k, row in enumerate(self.box_xpos):
            if row[1] >= gy:
                return self._box_names[k]
        return None

    def big_box_speed(self, me: int) -> float:
        """Planar speed (m/s) of the big box from robot ``me``'s box tracker (its
        track's velocity: the free joint's, without noise; 0 out of range)."""
        x, y, _ = self.box_pose(2)
        rx, ry, _ = self.robots[me].pose()
        if math.hypot(x - rx, y - ry) > BOX_TRACKER_RANGE:
            return 0.0
        v = self.sim.data.qvel
        a = self._big_dof
        return math.hypot(float(v[a]), float(v[a + 1]))

    def big_box_pose(self, me: int) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of the big box from robot ``me``'s box tracker."""
        return self.tracked_pose(2, me)

    def waypoint(self, k: int, me: int) -> tuple[float, float] | None:
        """Waypoint (m) of Move_to macro-action ``k`` (0-3) from the boxes' positions now
        as robot ``me`` tracks them:
        the centre of the row below the box, under the box's centre (small boxes) or
        under the centre of the big box's left/right half; None when the box is in the
        bottom row."""
        grid = self.grid
        x, y, _ = self.tracked_pose(0 if k == 0 else 1 if k == 1 else 2, me)
        if k >= 2:
            x += (-0.5 if k == 2 else 0.5) * grid.cell
        _, iy = grid.cell_of(x, y)
        if iy == 0:
            return None  # the box is in the bottom row: there is no cell below it
        _, wy = grid.centre(0, iy - 1)
        margin = self.robots[0].body_radius + 0.02
        return min(max(x, margin), grid.size - margin), wy


__all__ = [
    "BIG_BOX_FRICTION_RATIO",
    "CELL_SIZE",
    "BoxPushingWorld",
    "SceneSpec",
    "build_scene",
    "robot_thrust",
    "scene_spec",
]
