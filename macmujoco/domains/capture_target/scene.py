"""The MuJoCo scene of Capture Target: a walled grid arena, two TurtleBots, a target puck.

Geometry (metres): an ``N x N`` grid of square cells of side :data:`CELL` = 0.5 m (a
TurtleBot, 0.356 m across, turns in place inside one) covers the arena interior
``[0, N CELL]^2``, x to the east, y to the north; cell ``(ix, iy)`` (the abstract
backend's integer coordinates) is centred at ``((ix + 0.5) CELL, (iy + 0.5) CELL)``.

The target is a driven body: a red puck (radius :data:`PUCK_RADIUS`, 1 kg) on two
horizontal slide joints (``target/x``, ``target/y``, whose positions are the puck's
world x, y) with one position servo each (``target/x``, ``target/y``; force-limited to
:data:`PUCK_FORCE` N, so a robot leaning on it feels a firm but finite obstacle). It
touches the robots but not the floor. :class:`TargetDriver` moves it one cell per tick
along a smooth (minimum-jerk) reference. The robots touch it only through an explicit
pair of their bumper spheres with the puck's contact sphere (horizontal normals).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from dm_control import mjcf

from macmujoco.sim.compose import WorldBuilder

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

#: side of a grid cell (m)
CELL = 0.5
#: the target puck: radius (m), height (m), clearance above the floor (m), mass (kg)
PUCK_RADIUS = 0.08
PUCK_HEIGHT = 0.10
PUCK_CLEARANCE = 0.01
PUCK_MASS = 1.0
#: position servo of the puck: stiffness (N/m), force limit (N); damping is critical
PUCK_KP = 300.0
PUCK_FORCE = 40.0
#: contact margin (m) of the robot-puck sphere pairs: the contact is active from this
#: distance before the spheres touch, so a robot and the puck closing at up to ~1.8 m/s
#: (robot cruise plus the puck's minimum-jerk peak, 18 mm per 10 ms physics step) are
#: slowed before they overlap; without it such a touch overlapped 11-12 mm in the first
#: step (3 of 1000 random episodes)
PUCK_CONTACT_MARGIN = 0.015
#: a target move takes this fraction of the decision tick, then the puck holds still
MOVE_FRACTION = 0.8
#: robot prefixes in the scene, in agent order
ROBOT_PREFIXES = ("tb0", "tb1")
TARGET_PREFIX = "target"
#: the TurtleBot's deck and basket geoms: collision-free in this domain (it carries
#: nothing; they sit above every other body, so this changes no contact, only cost)
CARGO_GEOMS = ("deck", "basket_floor", "basket_wall_f", "basket_wall_b", "basket_wall_l",
               "basket_wall_r")


def cell_centre(ix: int, iy: int) -> tuple[float, float]:
    """Centre (m) of cell ``(ix, iy)``."""
    return (ix + 0.5) * CELL, (iy + 0.5) * CELL


def cell_of(x: float, y: float, n: int) -> tuple[int, int]:
    """The cell ``(ix, iy)`` containing the point (x, y) m, clamped to the ``n x n`` grid."""
    top = n - 1
    ix = int(math.floor(x / CELL))
    iy = int(math.floor(y / CELL))
    return (0 if ix < 0 else top if ix > top else ix), (0 if iy < 0 else top if iy > top else iy)


def target_model(arena_size: float) -> mjcf.RootElement:
    """The target puck as a PyMJCF model (attach it welded at the world origin)."""
    model = mjcf.RootElement(model=TARGET_PREFIX)
    body = model.worldbody.add("body", name="puck")
    for axis_name, axis in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
        body.add("joint", name=axis_name, type="slide", axis=axis, damping=0.5, armature=0.01)
    z = PUCK_CLEARANCE + 0.5 * PUCK_HEIGHT
    body.add("geom", name="puck", type="cylinder", size=[PUCK_RADIUS, 0.5 * PUCK_HEIGHT],
             pos=[0, 0, z], mass=PUCK_MASS, rgba=[0.85, 0.12, 0.1, 1], condim=3,
             friction=[0.3, 0.005, 0.0001])
    # the robots touch the puck through this sphere of its radius at its mid-height, paired
    # with their bumper spheres (build_world): sphere-sphere contacts push along the line
    # of centres (horizontal), never along a cylinder's axis as the convex collider of
    # two cylinders (shell and puck) may
    body.add("geom", name="puck_contact", type="sphere", size=[PUCK_RADIUS], pos=[0, 0, z],
             mass=0, contype=0, conaffinity=0, group=4)
    # the paper's red cross, drawn on top of the puck (visual only)
    top = PUCK_CLEARANCE + PUCK_HEIGHT + 0.004
    for k, yaw in enumerate((0.25 * math.pi, -0.25 * math.pi)):
        body.add("geom", name=f"cross{k}", type="box", size=[0.11, 0.018, 0.004],
                 pos=[0, 0, top], euler=[0, 0, yaw], rgba=[1.0, 0.85, 0.85, 1],
                 contype=0, conaffinity=0, density=0, group=1)
    kv = 2.0 * math.sqrt(PUCK_KP * (PUCK_MASS + 0.01))  # critical damping
    for axis_name in ("x", "y"):
        model.actuator.add("position", name=axis_name, joint=axis_name, kp=PUCK_KP, kv=kv,
                           ctrlrange=[0.0, arena_size], forcerange=[-PUCK_FORCE, PUCK_FORCE])
    return model


def build_world(grid_size: int, *, render_size: tuple[int, int] = (640, 480)) -> WorldBuilder:
    """Compose the arena of an ``grid_size`` x ``grid_size`` grid with the robots at
    placeholder poses and the puck (the env places everything at reset)."""
    size = grid_size * CELL
    world = WorldBuilder(size=(size, size), render_size=render_size, name="capture_target")
    for k, prefix in enumerate(ROBOT_PREFIXES):
        x, y = cell_centre(k, 0)
        world.add_robot(prefix, (x, y, 0.0))
        for name in CARGO_GEOMS:  # nothing is carried here: the deck and basket only show
            geom = world.root.find("geom", f"{prefix}/{name}")
            geom.contype = 0
            geom.conaffinity = 0
    # floor checker squares of one cell instead of the arena's 1 m (one texture period,
    # 2 x 2 squares, spans 2 m / texrepeat; the floor plane is centred on the origin,
    # so square edges fall on cell edges)
    world.root.find("material", "floor").texrepeat = [1.0 / CELL] * 2
    world.add_object(TARGET_PREFIX, target_model(size), (0.0, 0.0, 0.0), free=False)
    world.root.contact.add("exclude", body1="world", body2=f"{TARGET_PREFIX}/puck")
    root = world.root
    puck = root.find("body", f"{TARGET_PREFIX}/puck")
    contact = root.find("geom", f"{TARGET_PREFIX}/puck_contact")
    for prefix in ROBOT_PREFIXES:
        root.contact.add("exclude", body1=root.find("body", f"{prefix}/base"), body2=puck)
        root.contact.add("pair", geom1=root.find("geom", f"{prefix}/bumper"), geom2=contact,
                         condim=3, friction=[0.3, 0.3, 0.005, 0.0001, 0.0001],
                         margin=PUCK_CONTACT_MARGIN)
    return world


class TargetDriver:
    """Drives the target puck's servos (one per axis) along its move of the tick.

    :meth:`begin` starts a move from the puck's current cell centre to the next (or a
    hold, when both are equal) at the current simulated time; the reference follows a
    minimum-jerk profile over ``MOVE_FRACTION`` of a decision tick. It is a
    :class:`~macmujoco.sim.simulation.Steppable`: put it in the controllers passed to
    ``Simulation.run_tick`` and it writes the servo references every control period
    (the reference of the *end* of the coming period, which halves the servo lag).
    """

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        idx = sim.index
        self.act_x = idx.id("actuator", f"{TARGET_PREFIX}/x")
        self.act_y = idx.id("actuator", f"{TARGET_PREFIX}/y")
        jx = idx.id("joint", f"{TARGET_PREFIX}/x")
        jy = idx.id("joint", f"{TARGET_PREFIX}/y")
        self.qpos_x = int(sim.model.jnt_qposadr[jx])
        self.qpos_y = int(sim.model.jnt_qposadr[jy])
        self.qvel_x = int(sim.model.jnt_dofadr[jx])
        self.qvel_y = int(sim.model.jnt_dofadr[jy])
        self.duration = MOVE_FRACTION * sim.decision_tick
        self.lead = sim.control_period
        self._from = (0.0, 0.0)
        self._to = (0.0, 0.0)
        self._t0 = 0.0
        self._settled = True

    @property
    def done(self) -> bool:
        return False

    def position(self) -> tuple[float, float]:
        """The puck's centre (x m, y m) now."""
        q = self.sim.data.qpos
        return float(q[self.qpos_x]), float(q[self.qpos_y])

    def place(self, x: float, y: float) -> None:
        """Put the puck at rest at (x, y) m with its servos holding it there."""
        d = self.sim.data
        d.qpos[self.qpos_x] = x
        d.qpos[self.qpos_y] = y
        d.qvel[self.qvel_x] = 0.0
        d.qvel[self.qvel_y] = 0.0
        d.ctrl[self.act_x] = x
        d.ctrl[self.act_y] = y
        self._from = self._to = (x, y)
        self._t0 = float(d.time)
        self._settled = True

    def begin(self, goal: tuple[float, float]) -> None:
        """Start moving from the current reference end point to ``goal`` (m)."""
        self._from = self._to
        self._to = (float(goal[0]), float(goal[1]))
        self._t0 = float(self.sim.data.time)
        self._settled = self._from == self._to

    def update(self, sim: Simulation) -> None:
        if self._settled:
            return
        s = (sim.data.time + self.lead - self._t0) / self.duration
        if s >= 1.0:
            x, y = self._to
            self._settled = True
        else:
            s = 0.0 if s < 0.0 else s
            f = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))  # minimum jerk
            (x0, y0), (x1, y1) = self._from, self._to
            x, y = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
        c = sim.data.ctrl
        c[self.act_x] = x
        c[self.act_y] = y

    def poll(self, sim: Simulation) -> None:
        return None

    #: the target runs no macro-action: nothing to report
    outcome = None

    def get_state(self) -> tuple:
        return self._from, self._to, self._t0, self._settled

    def set_state(self, state: tuple) -> None:
        self._from, self._to, self._t0, self._settled = state


__all__ = ["CELL", "PUCK_RADIUS", "ROBOT_PREFIXES", "TargetDriver", "build_world",
           "cell_centre", "cell_of", "target_model"]
