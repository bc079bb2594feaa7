"""A tool table with a Fetch beside it: the Warehouse tool room's work station.

:func:`add_tool_station` adds, to a :class:`~macmujoco.sim.compose.WorldBuilder`, a
table (static, 0.55 m high) with three storage spots and two waiting spots, a Fetch
facing it, the tools at their storage spots, and returns a :class:`ToolStation`
with every spot in world coordinates. :func:`table_scene` builds the small ``table``
scene of the controller CLI (one tool on the table, the Fetch beside it).

Station frame (origin at the Fetch base centre, +x towards the table, +y to the
Fetch's left), in metres::

    table top      x 0.36 .. 0.86, y -0.45 .. 0.45, height 0.55
    storage spots  (0.72, -0.22) (0.76, 0.0) (0.72, 0.22)
    waiting spots  (0.52, -0.13) (0.52, 0.13)
    pass spots     (0.22, 0.64) and (0.22, -0.64): where a TurtleBot stops so that its
                   basket is inside the arm's reach (left and right of the Fetch)

Tools lie with their long axis along the station's y axis (heading ``yaw + pi/2``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from dm_control import mjcf

from macmujoco.checks import check_vector
from macmujoco.sim.compose import WorldBuilder
from macmujoco.sim.fetch import Fetch, reset_with_fetch
from macmujoco.sim.robots import TurtleBot
from macmujoco.sim.scenes import ControllerScene

#: tool name -> (MJCF asset, height of its origin above the surface it rests on, m).
TOOLS: dict[str, tuple[str, float]] = {
    "hammer": ("objects/tool_hammer.xml", 0.012),
    "screwdriver": ("objects/tool_screwdriver.xml", 0.013),
    "wrench": ("objects/tool_wrench.xml", 0.011),
}
TABLE_HEIGHT = 0.55
TABLE_X = (0.36, 0.86)
TABLE_Y = (-0.45, 0.45)
STORAGE_SPOTS = ((0.72, -0.22), (0.76, 0.0), (0.72, 0.22))
WAITING_SPOTS = ((0.52, -0.13), (0.52, 0.13))
PASS_SPOTS = ((0.22, 0.64), (0.22, -0.64))
#: heading of a tool on the table relative to the station (rad).
TOOL_YAW = 0.5 * math.pi


@dataclass(frozen=True)
class ToolStation:
    """World coordinates of a tool station (metres, radians).

    ``fetch``: the Fetch's prefix; ``fetch_pose``: its (x, y, yaw); ``tools``: prefix
    of each tool entity, in storage order; ``tool_names``; ``storage`` / ``waiting``:
    (x, y, z) of each spot on the table top (z = ``table_height``; a tool's origin
    rests :meth:`rest_height` above the floor there); ``tool_yaw``: the heading of a
    tool lying on the table; ``pass_spots``: (x, y, yaw) where a TurtleBot should stop
    (facing the way the Fetch faces) to be handed a tool; ``table_height``;
    ``table``: the table's prefix.
    """
    fetch: str
    fetch_pose: tuple[float, float, float]
    tools: tuple[str, ...]
    tool_names: tuple[str, ...]
    storage: tuple[tuple[float, float, float], ...]
    waiting: tuple[tuple[float, float, float], ...]
    tool_yaw: float
    pass_spots: tuple[tuple[float, float, float], ...]
    table_height: float
    table: str

    def rest_height(self, tool_index: int) -> float:
        """Height (m) of tool ``tool_index``'s origin when it lies on the table."""
        return self.table_height + TOOLS[self.tool_names[tool_index]][1]


def table_model(name: str, height: float = TABLE_HEIGHT) -> mjcf.RootElement:
    """A static table (PyMJCF model ``name``) in the station frame: a 0.04 m top and four
    legs. Its geoms are ``name/top`` and ``name/leg_*``."""
    model = mjcf.RootElement(model=name)
    body = model.worldbody.add("body", name="table")
    (x0, x1), (y0, y1) = TABLE_X, TABLE_Y
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    hx, hy, ht = 0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.02
    body.add("geom", name="top", type="box", size=[hx, hy, ht], pos=[cx, cy, height - ht],
             rgba=[0.62, 0.45, 0.3, 1], friction=[0.8, 0.005, 0.0001])
    # a camera looking at the table and the Fetch from the front-left (``name/view``)
    eye = np.array([1.55, 1.1, 1.35])
    target = np.array([0.45, 0.0, 0.55])
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    model.worldbody.add("camera", name="view", pos=eye.tolist(),
                        xyaxes=[*right.tolist(), *up.tolist()], fovy=55)
    leg_h = 0.5 * (height - 2 * ht)
    for tag, sx, sy in (("fl", 1, 1), ("fr", 1, -1), ("bl", -1, 1), ("br", -1, -1)):
        body.add("geom", name=f"leg_{tag}", type="box", size=[0.025, 0.025, leg_h],
                 pos=[cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), leg_h],
                 rgba=[0.45, 0.32, 0.2, 1])
    return model


def add_tool_station(builder: WorldBuilder, fetch_pose: tuple[float, float, float], *,
                     fetch: str = "fetch", table: str = "table",
                     tools: tuple[str, ...] = ("hammer", "screwdriver", "wrench"),
                     tool_prefixes: tuple[str, ...] | None = None,
                     storage_index: tuple[int, ...] | None = None,
                     pass_spots: tuple[tuple[float, float], ...] = PASS_SPOTS) -> ToolStation:
    """Add the station to ``builder`` with the Fetch at ``fetch_pose`` (x m, y m, yaw rad).

    ``tools``: the tool names (keys of :data:`TOOLS`, at most 3), attached as
    ``tool_prefixes`` (default ``tool0``, ``tool1``, ...) on the storage spots
    ``storage_index`` (default 0, 1, 2). ``pass_spots``: station-frame (x, y) of the
    TurtleBot stops (default :data:`PASS_SPOTS`); a basket is reachable top-down when it
    is 0.45-0.65 m from the shoulder (station (0.15, 0)) horizontally and clear of the
    table and the Fetch's base (TurtleBot radius 0.18 m). Returns the station's world
    coordinates. Sets the world's ``option cone="elliptic" impratio="10"`` (needed to
    hold a tool by friction).
    """
    x, y, yaw = check_vector("fetch_pose", fetch_pose, 3, "x m, y m, yaw rad")
    spots = [check_vector("pass_spots", p, 2, "station-frame x m, y m") for p in pass_spots]
    tools = tuple(tools)
    for t in tools:
        if t not in TOOLS:
            raise KeyError(f"unknown tool {t!r}; valid tools: {sorted(TOOLS)}")
    if len(tools) > len(STORAGE_SPOTS):
        raise ValueError(f"tools={tools!r}: at most {len(STORAGE_SPOTS)} tools fit on the table")
    prefixes = tuple(tool_prefixes) if tool_prefixes is not None else tuple(
        f"tool{i}" for i in range(len(tools)))
    index = tuple(storage_index) if storage_index is not None else tuple(range(len(tools)))
    if len(prefixes) != len(tools) or len(index) != len(tools):
        raise ValueError(f"tool_prefixes={prefixes!r} and storage_index={index!r} need one "
                         f"entry per tool {tools!r}")
    if len(set(index)) != len(index) or not all(0 <= i < len(STORAGE_SPOTS) for i in index):
        raise ValueError(f"storage_index={index!r} must be distinct spots in 0..{len(STORAGE_SPOTS) - 1}")
    # friction grasps need elliptic friction cones with a high impedance ratio: with
    # pyramidal cones MuJoCo's soft friction let a 0.3 kg tool creep out of a 2 x 40 N
    # grip under 2-10 N of load; elliptic + impratio 10 held 40 N with ~1 mm of creep.
    builder.root.option.cone = "elliptic"
    builder.root.option.impratio = 10.0
    builder.add_robot(fetch, (x, y, yaw), kind=Fetch)
    builder.add_object(table, table_model(table), (x, y, yaw), free=False)
    c, s = math.cos(yaw), math.sin(yaw)

    def world(px: float, py: float) -> tuple[float, float]:
        return x + c * px - s * py, y + s * px + c * py

    tool_yaw = yaw + TOOL_YAW
    for name, prefix, i in zip(tools, prefixes, index):
        asset, _ = TOOLS[name]
        frame = builder.add_object(prefix, asset, (*world(*STORAGE_SPOTS[i]), tool_yaw))
        frame.pos = [*world(*STORAGE_SPOTS[i]), TABLE_HEIGHT + TOOLS[name][1]]
    storage = tuple((*world(*p), TABLE_HEIGHT) for p in STORAGE_SPOTS)
    waiting = tuple((*world(*p), TABLE_HEIGHT) for p in WAITING_SPOTS)
    stops = tuple((*world(*p), yaw) for p in spots)
    return ToolStation(fetch=fetch, fetch_pose=(x, y, yaw), tools=prefixes, tool_names=tools,
                       storage=storage, waiting=waiting, tool_yaw=tool_yaw,
                       pass_spots=stops, table_height=TABLE_HEIGHT, table=table)


def table_scene(tool: str = "hammer", *, with_turtlebot: bool = True,
                **clocks: Any) -> tuple[Any, ToolStation]:
    """The controller CLI's ``table`` scene: a 3 m x 3 m room, the Fetch at (0.8, 1.5)
    facing east, the table, ``tool`` on storage spot 1 and (``with_turtlebot``) a
    TurtleBot ``tb0`` at pass spot 0. Returns ``(Simulation, ToolStation)``; keyword
    arguments are the clocks (s)."""
    builder = WorldBuilder(size=(3.0, 3.0), name="table_scene")
    station = add_tool_station(builder, (0.8, 1.5, 0.0), tools=(tool,), storage_index=(1,))
    if with_turtlebot:
        px, py, pyaw = station.pass_spots[0]
        builder.add_robot("tb0", (px, py, pyaw), kind=TurtleBot)
    sim = builder.build(**clocks)
    return sim, station


#: jitter of a tool's placement on its storage spot per scene seed: metres, radians.
PLACEMENT_JITTER = (0.01, 0.08)


def jitter_tools(sim: Any, station: ToolStation, rng: np.random.Generator) -> None:
    """Move every station tool by up to :data:`PLACEMENT_JITTER` (uniform) from its
    storage spot, at rest on the table (a different but reproducible layout per seed)."""
    dxy, dyaw = PLACEMENT_JITTER
    for i, prefix in enumerate(station.tools):
        body = sim.index.id("body", f"{prefix}/")
        x, y, _ = sim.data.xpos[body]
        _, _, yaw = sim.body_pose(body)
        ox, oy = rng.uniform(-dxy, dxy, 2)
        sim.set_free_pose(prefix, float(x + ox), float(y + oy), float(yaw + rng.uniform(-dyaw, dyaw)),
                          z=station.rest_height(i))


def _controller_scene(tool: str, seed: int, start: Any) -> Any:
    fetch_pose = (0.8, 1.5, 0.0)
    if start is not None:
        if isinstance(start, str):
            raise ValueError(f"start={start!r}: the table scenes take x,y,yaw for the Fetch "
                             "(the whole station moves with it), not 'random'")
        fetch_pose = check_vector("start", start, 3, "x m, y m, yaw rad")
        if not (0.4 <= fetch_pose[0] <= 2.6 and 0.4 <= fetch_pose[1] <= 2.6):
            raise ValueError(f"start={start!r}: keep the Fetch within 0.4 .. 2.6 m of the "
                             "3 m x 3 m room so the station fits")
    builder = WorldBuilder(size=(3.0, 3.0), name="table_scene")
    station = add_tool_station(builder, fetch_pose, tools=(tool,), storage_index=(1,))
    px, py, pyaw = station.pass_spots[0]
    builder.add_robot("tb0", (px, py, pyaw), kind=TurtleBot)
    sim = builder.build()
    rng = sim.reset(seed)
    jitter_tools(sim, station, rng)
    sim.mark_initial_state()
    reset_with_fetch(sim, seed)
    basket = sim.data.site_xpos[sim.index.id("site", "tb0/basket")]
    wx, wy, _ = station.waiting[0]
    tool_pos = sim.data.xpos[sim.index.id("body", "tool0/")]
    goals = {
        "reach_pose": [float(tool_pos[0]), float(tool_pos[1]), float(tool_pos[2] + 0.15), 0.0],
        "place": [wx, wy, station.rest_height(0)],
        "pick_place": [wx, wy, station.rest_height(0)],
        "pass_to_basket": [float(basket[0]), float(basket[1]), float(basket[2])],
    }
    return ControllerScene(sim, station.fetch, goals,
                           f"a Fetch beside a table with a {tool} (tool0) and a TurtleBot (tb0) "
                           "at pass spot 0; camera table/view")


def table_controller_scene(seed: int = 0, start: Any = None) -> Any:
    """Controller-CLI scene ``table``: the station with a hammer (tool0) on storage spot 1
    (jittered by ``seed``), a TurtleBot ``tb0`` at pass spot 0; ``start`` moves the Fetch
    (and the whole station) to (x m, y m, yaw rad)."""
    return _controller_scene("hammer", seed, start)


def table_screwdriver_scene(seed: int = 0, start: Any = None) -> Any:
    """Like :func:`table_controller_scene` with the screwdriver."""
    return _controller_scene("screwdriver", seed, start)


def table_wrench_scene(seed: int = 0, start: Any = None) -> Any:
    """Like :func:`table_controller_scene` with the wrench."""
    return _controller_scene("wrench", seed, start)


def tools_near(sim: Any, station: ToolStation, point: tuple[float, ...], radius: float = 0.05,
               max_speed: float = 0.05) -> list[int]:
    """Indices of the station tools resting (speed below ``max_speed`` m/s) with their
    origin within ``radius`` m (horizontally) of ``point`` (x, y[, z]) and below 1 m
    height difference: e.g. which tools lie on a waiting spot."""
    out = []
    for i, prefix in enumerate(station.tools):
        body = sim.index.id("body", f"{prefix}/")
        x, y, z = sim.data.xpos[body]
        j = int(sim.model.body_jntadr[body])
        v = sim.data.qvel[int(sim.model.jnt_dofadr[j]):int(sim.model.jnt_dofadr[j]) + 3]
        dz = abs(z - point[2]) if len(point) > 2 else 0.0
        if (math.hypot(x - point[0], y - point[1]) <= radius and dz < 1.0
                and float(np.linalg.norm(v)) < max_speed):
            out.append(i)
    return out


def in_basket(sim: Any, tool: str, turtlebot: str, half_width: float = 0.092,
              max_height: float = 0.06) -> bool:
    """Whether the origin of tool ``tool`` (its prefix) lies inside the basket of
    TurtleBot ``turtlebot`` (its prefix): within the basket walls (``half_width`` m of
    the basket centre in the robot's frame) and at most ``max_height`` m above the
    basket floor site. Read from the simulated poses, so it holds while the robot
    drives."""
    site = sim.index.id("site", f"{turtlebot}/basket")
    centre = sim.data.site_xpos[site]
    mat = sim.data.site_xmat[site].reshape(3, 3)
    rel = mat.T @ (sim.data.xpos[sim.index.id("body", f"{tool}/")] - centre)
    return bool(abs(rel[0]) <= half_width and abs(rel[1]) <= half_width
                and -0.02 <= rel[2] <= max_height)
