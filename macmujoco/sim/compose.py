"""Programmatic scene composition with dm_control's PyMJCF.

A :class:`WorldBuilder` makes a rectangular walled arena spanning ``[0, size_x] x
[0, size_y]`` metres (origin at the south-west inner corner, x east, y north), with a
floor, four walls (``wall_south``, ``wall_north``, ``wall_west``, ``wall_east``),
lights and two cameras (``overview``: top-down over the whole arena; ``perspective``:
from the south, looking north 50 degrees down, as close as fits the walls in a square
or wider frame, :func:`fit_camera`). Robots and objects are attached under their
own prefix (``tb0/``, ``tb1/``, ``box0/``, ...) with a free joint. ``build()`` compiles
to a ``mujoco.MjModel`` and wraps it in a :class:`~macmujoco.sim.simulation.Simulation`.
Two robots with a bumper (:attr:`~macmujoco.sim.robots.RobotHandle.bumper`, the
TurtleBots) touch each other only through an explicit ``<pair>`` of their bumper
spheres; every other contact between their bases is excluded.

Rendering is kept cheap for software OpenGL: no shadows, no reflections, one light.
Domain scenes can add anything else through ``builder.root`` (a PyMJCF root element).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from dm_control import mjcf

from macmujoco.assets import asset_text
from macmujoco.sim.fetch import Fetch
from macmujoco.sim.geometry import quat_from_yaw
from macmujoco.sim.robots import RobotHandle, TurtleBot
from macmujoco.sim.simulation import Simulation

#: robot kind -> robot entity (its class), for ``add_robot(..., kind="fetch")``.
ROBOTS: dict[str, type[RobotHandle]] = {r.kind: r for r in (TurtleBot, Fetch)}

WALL_NAMES = ("wall_south", "wall_north", "wall_west", "wall_east")

#: colours (rgba) given in turn to the ``accent`` material of the robots that have one
#: (the TurtleBot's deck): blue, purple, teal, pink; none near the orange, brown-red,
#: red, yellow or green of the domains' boxes, targets, tools and goal areas.
ROBOT_ACCENTS: tuple[tuple[float, float, float, float], ...] = (
    (0.2, 0.45, 0.9, 1.0), (0.62, 0.3, 0.85, 1.0), (0.1, 0.65, 0.75, 1.0),
    (0.9, 0.35, 0.65, 1.0))


def load_model(relpath: str, name: str) -> mjcf.RootElement:
    """Parse an MJCF asset (e.g. ``"objects/light_box.xml"``) and name it ``name``.

    The name becomes the prefix of every element once attached (``name/...``).
    """
    model = mjcf.from_xml_string(asset_text(relpath))
    model.model = name
    return model


def box_model(name: str, size: tuple[float, float, float], mass: float, *,
              friction: float = 0.4, rgba: tuple[float, float, float, float] = (0.8, 0.6, 0.3, 1)
              ) -> mjcf.RootElement:
    """A free box of full extents ``size`` (m) and ``mass`` (kg); origin at its bottom centre.

    Its body is ``name/box`` and its geom ``name/box`` once attached.
    """
    sx, sy, sz = (float(v) for v in size)
    if min(sx, sy, sz) <= 0 or not all(math.isfinite(v) for v in (sx, sy, sz)):
        raise ValueError(f"box size={size!r} must be three positive finite lengths (m)")
    if not (mass > 0 and math.isfinite(mass)):
        raise ValueError(f"box mass={mass!r} must be a positive finite number (kg)")
    model = mjcf.RootElement(model=name)
    body = model.worldbody.add("body", name="box")
    body.add("geom", name="box", type="box", size=[sx / 2, sy / 2, sz / 2], pos=[0, 0, sz / 2],
             mass=mass, friction=[friction, 0.005, 0.0001], rgba=list(rgba), condim=3)
    return model


@dataclass
class _Entity:
    robot: type[RobotHandle] | None  # None: an object
    pose: tuple[float, float, float]


@dataclass
class WorldBuilder:
    """Compose an arena with robots and objects; see the module docstring.

    Parameters: ``size`` (x, y) of the arena interior (m), ``wall_height`` (m),
    ``wall_thickness`` (m), ``render_size`` (the largest offscreen frame, width x height
    in pixels, that renderers may ask for).
    """

    size: tuple[float, float] = (4.0, 4.0)
    wall_height: float = 0.3
    wall_thickness: float = 0.05
    render_size: tuple[int, int] = (1280, 960)
    name: str = "arena"
    entities: dict[str, _Entity] = field(default_factory=dict)

    def __post_init__(self) -> None:
        sx, sy = (float(v) for v in self.size)
        if not (sx > 0 and sy > 0 and math.isfinite(sx) and math.isfinite(sy)):
            raise ValueError(f"arena size={self.size!r} must be two positive lengths (m)")
        self.size = (sx, sy)
        self.root = self._make_arena()
        #: (base body, bumper geom) of the robots attached so far that have a bumper
        self._bumpers: list[tuple[mjcf.Element, mjcf.Element]] = []

    # ------------------------------------------------------------------ arena
    def _make_arena(self) -> mjcf.RootElement:
        sx, sy = self.size
        h, t = float(self.wall_height), float(self.wall_thickness)
        root = mjcf.RootElement(model=self.name)
        root.compiler.angle = "radian"
        # implicitfast: velocity servos and joint damping are integrated implicitly,
        # which keeps the stiff wheel-speed loops stable at the 10 ms timestep.
        root.option.integrator = "implicitfast"
        root.option.timestep = 0.01  # Simulation sets its physics_timestep
        w, hgt = self.render_size
        glob = getattr(root.visual, "global")  # `global` is a Python keyword
        glob.offwidth, glob.offheight = int(w), int(hgt)
        root.visual.quality.shadowsize = 0
        root.visual.headlight.ambient = [0.35, 0.35, 0.35]
        root.visual.headlight.diffuse = [0.45, 0.45, 0.45]
        root.visual.headlight.specular = [0.05, 0.05, 0.05]
        root.visual.map.znear = 0.01

        # 1 m checker squares aligned with integer metres (grid cells of the domains):
        # the floor plane is centred on the origin, and one texture period (2 x 2
        # squares) spans 2 m.
        tex = root.asset.add("texture", name="grid", type="2d", builtin="checker",
                             rgb1=[0.82, 0.82, 0.8], rgb2=[0.72, 0.72, 0.7], width=64, height=64)
        floor_mat = root.asset.add("material", name="floor", texture=tex,
                                   texrepeat=[1, 1], texuniform=True, reflectance=0)
        wall_mat = root.asset.add("material", name="wall", rgba=[0.55, 0.6, 0.68, 1],
                                  reflectance=0)
        # rendered extent: the arena plus a margin that fills the perspective view; the third size is the spacing of
        # the plane's render grid: 0.5 m keeps the triangle count (and the software-GL
        # cost) low, where MuJoCo's fine default costs half the frame rate.
        half = max(sx, sy) + 4.0
        root.worldbody.add("geom", name="floor", type="plane", pos=[0, 0, 0],
                           size=[half, half, 0.5], material=floor_mat,
                           friction=[1.0, 0.005, 0.0001], condim=3)
        walls = {
            "wall_south": ([sx / 2, -t / 2, h / 2], [sx / 2 + t, t / 2, h / 2]),
            "wall_north": ([sx / 2, sy + t / 2, h / 2], [sx / 2 + t, t / 2, h / 2]),
            "wall_west": ([-t / 2, sy / 2, h / 2], [t / 2, sy / 2, h / 2]),
            "wall_east": ([sx + t / 2, sy / 2, h / 2], [t / 2, sy / 2, h / 2]),
        }
        for name, (pos, half) in walls.items():
            root.worldbody.add("geom", name=name, type="box", pos=pos, size=half,
                               material=wall_mat, friction=[0.3, 0.005, 0.0001])
        root.worldbody.add("light", name="sun", directional=True, castshadow=False,
                           pos=[sx / 2, sy / 2, 5], dir=[0.2, 0.3, -1],
                           diffuse=[0.55, 0.55, 0.55], specular=[0.1, 0.1, 0.1])

        fovy = 45.0
        tan = math.tan(math.radians(fovy) / 2)
        aspect = 4.0 / 3.0
        height = 1.06 * max((sy / 2 + t) / tan, (sx / 2 + t) / (tan * aspect)) + h
        root.worldbody.add("camera", name="overview", pos=[sx / 2, sy / 2, height],
                           xyaxes=[1, 0, 0, 0, 1, 0], fovy=fovy)
        # the walls' outer corners, at the floor and at the top
        corners = [(x, y, z) for x in (-t, sx + t) for y in (-t, sy + t) for z in (0.0, h)]
        eye, xyaxes = fit_camera(corners, PERSPECTIVE_ELEVATION, fovy, aspect=1.0)
        root.worldbody.add("camera", name="perspective", pos=eye, xyaxes=xyaxes, fovy=fovy)
        return root

    # ---------------------------------------------------------------- entities
    def add_robot(self, prefix: str, pose: tuple[float, float, float],
                  kind: str | type[RobotHandle] = TurtleBot, *, free: bool = True
                  ) -> mjcf.Element:
        """Attach a robot under ``prefix`` (e.g. ``"tb0"``) at pose (x, y, yaw): ``kind``
        is its entity class (:class:`~macmujoco.sim.robots.TurtleBot`,
        :class:`~macmujoco.sim.fetch.Fetch`) or that class's name (:data:`ROBOTS`); the
        entity's MJCF is attached and ``build()`` gives it its handle. A robot whose MJCF
        has an ``accent`` material gets the next colour of :data:`ROBOT_ACCENTS`.

        Returns the attachment frame (a PyMJCF body carrying the free joint; with
        ``free=False`` the base is bolted to the world there, for robots that never
        drive: fewer degrees of freedom, cheaper physics).
        """
        if isinstance(kind, str):
            if kind not in ROBOTS:
                raise KeyError(f"unknown robot kind {kind!r}; valid kinds: {sorted(ROBOTS)}")
            kind = ROBOTS[kind]
        model = load_model(kind.asset, prefix)
        accent = model.find("material", "accent")
        if accent is not None:  # a colour per robot of this kind, in the order added
            n = sum(1 for e in self.entities.values() if e.robot is kind)
            accent.rgba = list(ROBOT_ACCENTS[n % len(ROBOT_ACCENTS)])
        return self._attach(prefix, model, pose, kind, free=free)

    def add_object(self, prefix: str, model: mjcf.RootElement | str,
                   pose: tuple[float, float, float], *, free: bool = True) -> mjcf.Element:
        """Attach an object (a PyMJCF model or an asset path such as
        ``"objects/light_box.xml"``) under ``prefix`` at pose (x, y, yaw); free-floating
        unless ``free=False`` (then welded to the world)."""
        if isinstance(model, str):
            model = load_model(model, prefix)
        else:
            model.model = prefix
        return self._attach(prefix, model, pose, None, free=free)

    def _attach(self, prefix: str, model: mjcf.RootElement, pose: tuple[float, float, float],
                robot: type[RobotHandle] | None, free: bool = True) -> mjcf.Element:
        if not prefix or "/" in prefix:
            raise ValueError(f"prefix={prefix!r} must be a non-empty name without '/'")
        if prefix in self.entities:
            raise ValueError(f"prefix {prefix!r} is already used; used: {sorted(self.entities)}")
        x, y, yaw = check_pose(pose, "pose")
        frame = self.root.attach(model)
        if robot is not None and robot.bumper is not None:
            self._pair_bumpers(prefix, model, robot.bumper)
        frame.pos = [x, y, 0.0]
        frame.quat = list(quat_from_yaw(yaw))
        if free:
            frame.add("freejoint", name="root")
        self.entities[prefix] = _Entity(robot, (x, y, yaw))
        return frame

    def _pair_bumpers(self, prefix: str, model: mjcf.RootElement,
                      bumper: tuple[str, float, float]) -> None:
        """Give the robot ``prefix`` just attached its bumper sphere (geom ``bumper``,
        :attr:`RobotHandle.bumper <macmujoco.sim.robots.RobotHandle.bumper>`), pair it
        with the bumpers of the robots attached before it and exclude every other
        contact between their bodies. The pair's friction is that of the robot's shell
        (geom ``base_shell``) when it has one."""
        name, radius, height = bumper
        body = model.find("body", name)
        if body is None:
            raise ValueError(f"robot {prefix!r} has no bumper body {name!r}")
        geom = body.add("geom", name="bumper", type="sphere", size=[radius],
                        pos=[0.0, 0.0, height], contype=0, conaffinity=0, group=4, mass=0)
        shell = model.find("geom", "base_shell")
        mu = float(shell.friction[0]) if shell is not None and shell.friction is not None else 0.3
        for other_body, other_geom in self._bumpers:
            self.root.contact.add("exclude", body1=other_body, body2=body)
            self.root.contact.add("pair", geom1=other_geom, geom2=geom, condim=3,
                                  friction=[mu, mu, 0.005, 0.0001, 0.0001])
        self._bumpers.append((body, geom))

    # ----------------------------------------------------------------- compile
    def compile(self) -> mujoco.MjModel:
        """Compile the composed MJCF to a ``mujoco.MjModel``."""
        xml = self.root.to_xml_string()
        return mujoco.MjModel.from_xml_string(xml, self.root.get_assets())

    def robots(self) -> dict[str, type[RobotHandle]]:
        """prefix -> entity class of every attached robot."""
        return {p: e.robot for p, e in self.entities.items() if e.robot is not None}

    def build(self, **clocks: Any) -> Simulation:
        """Compile and return a :class:`~macmujoco.sim.simulation.Simulation`.

        Keyword arguments are the clocks: ``physics_timestep``, ``control_period``,
        ``decision_tick`` (seconds).
        """
        return Simulation(self.compile(), robots=self.robots(),
                          bounds=(0.0, 0.0, self.size[0], self.size[1]), **clocks)


def check_pose(pose: Any, what: str) -> tuple[float, float, float]:
    """Return ``pose`` as (x m, y m, yaw rad) floats, else a ValueError naming ``what``."""
    try:
        vals = tuple(float(v) for v in pose)
    except (TypeError, ValueError):
        raise ValueError(f"{what}={pose!r} must be three numbers (x m, y m, yaw rad)") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what}={pose!r} must be three finite numbers (x m, y m, yaw rad)")
    return vals  # type: ignore[return-value]


_check_pose = check_pose  # older name, kept for importers

#: the ``perspective`` camera looks north, this many degrees below the horizontal
PERSPECTIVE_ELEVATION = 50.0


def fit_camera(points: list[tuple[float, float, float]], elevation: float, fovy: float, *,
               aspect: float = 1.0, margin: float = 0.03, azimuth: float = 90.0
               ) -> tuple[list[float], list[float]]:
    """The closest camera looking towards ``azimuth`` (degrees counter-clockwise from
    east: 90 = north), ``elevation`` degrees below the horizontal, that sees every point
    (world x, y, z in m) inside a frame of vertical field of view ``fovy`` (degrees) and
    ``aspect`` = width / height, leaving ``margin`` of the half-frame free at the edges.
    Returns ``(pos, xyaxes)`` for an MJCF ``camera``.

    For a fixed orientation each point bounds the eye by two half-planes per image
    axis (it must lie inside the frustum), so the fit is closed-form: the eye backs
    off along the view direction until the tighter axis just fits, centred on the
    points in both axes.
    """
    if not 0.0 < elevation < 90.0:
        raise ValueError(f"elevation={elevation!r} must be in (0, 90) degrees")
    el, az = math.radians(elevation), math.radians(azimuth)
    fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    right = np.array([math.sin(az), -math.cos(az), 0.0])
    up = np.cross(right, fwd)
    p = np.asarray(points, float)
    w = p @ fwd
    back = []
    centre = []
    for axis, tan in ((right, math.tan(math.radians(fovy) / 2) * aspect),
                      (up, math.tan(math.radians(fovy) / 2))):
        a = tan * (1.0 - margin)
        u = p @ axis
        lo, hi = float(np.max(u - a * w)), float(np.min(u + a * w))
        back.append((hi - lo) / (2 * a))  # the eye's coordinate along fwd where it fits
        centre.append((lo + hi) / 2)
    eye = centre[0] * right + centre[1] * up + min(back) * fwd
    return eye.tolist(), [*right.tolist(), *up.tolist()]

