"""The Warehouse Tool Delivery room in MuJoCo: layout and scene composition.

A 7 m x 5 m walled room (x east, y north), split at x = 3.5 m by a partition with a
door (y 1.8 .. 4.2 m): the tool room (west) and the workshop (east).

* Tool room: the Fetch stands at :data:`FETCH_POSE` facing north; its table is on its
  left (west), holding the three tools at storage spots and offering two waiting spots;
  the two TurtleBot table spots of DOMAINS.md, (0.8, 3.0) and (1.2, 3.0), are in front
  of the Fetch so that both baskets are within the arm's top-down reach.
* Workshop: a workbench at the east wall and a kinematic human (:mod:`warehouse_human`)
  standing between the two workshop slots.

Deviation from DOMAINS.md (documented): the Fetch stands at (1.0, 2.4) instead of
(0.9, 1.8). A Fetch arm reaches about 0.75 m top-down from the base centre, and the
table spots are 1.2 m from (0.9, 1.8); the Fetch never drives and its position is not
part of any observation, so moving it changes no abstract semantics.

Each TurtleBot has its own east-west lane (TurtleBot 0: y = 3.55 m, through the tool-room
spot (2.5, 3.5); TurtleBot 1: y = 3.0 m, through the workshop spot (6.0, 3.0) and its
table spot), so the two robots never meet head-on; each has its own slot at the
workshop and the tool room on its lane (:data:`WS_SLOTS`, :data:`TR_SLOTS`; TurtleBot 1's
workshop slot is the DOMAINS.md spot (6.0, 3.0), TurtleBot 0's tool-room slot is 5 cm from
(2.5, 3.5); the other two slots are 0.55 m from the DOMAINS.md spot, on the robot's lane).

The table spots are given in the "station" frame, the Fetch's base frame (+x north, +y
west here): the storage and waiting spots lie on the Fetch's left, the two table spots
0.6 m in front of it, 0.2 m either side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dm_control import mjcf

from macmujoco.domains.warehouse.tool_table import TABLE_HEIGHT, TOOLS, table_model
from macmujoco.sim.compose import WorldBuilder, fit_camera, load_model
from macmujoco.sim.fetch import Fetch
from macmujoco.sim.robots import TurtleBot

ROOM = (7.0, 5.0)
PARTITION_X = 3.5
DOOR = (1.8, 4.2)
#: the Fetch's base (x m, y m, yaw rad): facing north between the table and the spots.
FETCH_POSE = (1.0, 2.4, 0.5 * math.pi)
TURTLEBOT_PREFIXES = ("tb0", "tb1")
FETCH_PREFIX = "fetch"
TOOL_PREFIXES = ("tool0", "tool1", "tool2")
#: tool k of the task (the order the human needs them) -> its model.
TOOL_NAMES = ("hammer", "screwdriver", "wrench")
#: start poses (x, y, yaw) of DOMAINS.md, facing west towards the tool room.
TURTLEBOT_STARTS = ((3.0, 1.5, math.pi), (3.0, 2.5, math.pi))
#: per TurtleBot: its lane (y, m), table spot, workshop slot and tool-room slot (m).
LANES = (3.55, 3.0)
TABLE_SPOTS = ((0.8, 3.0), (1.2, 3.0))
WS_SLOTS = ((6.0, 3.55), (6.0, 3.0))
TR_SLOTS = ((2.5, 3.55), (2.5, 3.0))
#: station-frame spots (m): the storage spot of each tool (a column at x = 0.36) and
#: the two waiting spots (a column at x = 0.17), inside the arm's top-down reach at
#: table height; tools lie with their long axis along the station's x axis (north,
#: tangential to the arm's swing), 0.12 / 0.14 m apart.
STORAGE_STATION = ((0.36, 0.40), (0.36, 0.52), (0.36, 0.64))
WAITING_STATION = ((0.17, 0.46), (0.17, 0.60))
#: heading of a tool on the table relative to the station (rad).
TOOL_YAW_STATION = 0.0
#: the human (standing, m), its workbench (x0, y0, x1, y1, height, m) and where the
#: delivered tools are laid down on it (x, y) in delivery order.
HUMAN_XY = (6.45, 3.27)
BENCH = (6.62, 2.7, 6.95, 3.85, 0.75)
BENCH_SLOTS = ((6.78, 2.95), (6.78, 3.27), (6.78, 3.59))
#: the hand's rest position relative to the human's feet (m) and its shoulder.
HAND_REST = (-0.12, -0.22, 1.0)
SHOULDER = (0.0, -0.2, 1.4)


@dataclass(frozen=True)
class WarehouseLayout:
    """World coordinates of the scene's spots (m, rad), see the module constants."""

    storage: tuple[tuple[float, float, float], ...]
    waiting: tuple[tuple[float, float, float], ...]
    tool_yaw: float
    tool_rest: tuple[float, ...]

    def rest_height(self, k: int) -> float:
        """Height (m) of tool ``k``'s origin when it lies on the table."""
        return self.tool_rest[k]


def station_to_world(x: float, y: float) -> tuple[float, float]:
    """A point of the Fetch's base frame (m) in world coordinates."""
    fx, fy, fyaw = FETCH_POSE
    c, s = math.cos(fyaw), math.sin(fyaw)
    return fx + c * x - s * y, fy + s * x + c * y


def station_from_world(x: float, y: float) -> tuple[float, float]:
    """A world point (m) in the Fetch's base frame."""
    fx, fy, fyaw = FETCH_POSE
    c, s = math.cos(fyaw), math.sin(fyaw)
    dx, dy = x - fx, y - fy
    return c * dx + s * dy, -s * dx + c * dy


def layout() -> WarehouseLayout:
    rest = tuple(TABLE_HEIGHT + TOOLS[n][1] for n in TOOL_NAMES)
    storage = tuple((*station_to_world(*p), TABLE_HEIGHT) for p in STORAGE_STATION)
    waiting = tuple((*station_to_world(*p), TABLE_HEIGHT) for p in WAITING_STATION)
    return WarehouseLayout(storage=storage, waiting=waiting,
                           tool_yaw=FETCH_POSE[2] + TOOL_YAW_STATION, tool_rest=rest)


#: how the human's hand is driven (``human_hand``): "mocap" (default; every committed
#: Warehouse figure was measured with it) or "servo" (see :func:`_add_human`).
HUMAN_HANDS = ("mocap", "servo")
#: the servo hand's velocity servos (N s/m per axis) and its mass (kg): force =
#: kv * (v_cmd - v), time constant mass / kv = 5 ms.
HAND_KV = 100.0
HAND_MASS = 0.5


def _add_human(root: mjcf.RootElement, hand_kind: str = "mocap") -> dict[str, mjcf.Element]:
    """Add the human figure: a static body ``human`` (legs, torso, head; visual only), the
    hand ``human_hand`` (a sphere whose contacts are detected but exert no force:
    ``margin == gap``) and the mocap body ``human_forearm`` (a visual capsule from the
    shoulder to the hand; mocap bodies must be children of the world).

    ``hand_kind`` "mocap": the hand is a mocap body, moved to its next point once per
    control period. At the hand's 1.2 m/s that is a 12 cm jump, and a tool welded below
    the hand is whipped round by each jump: 5-7 rad/s while carried in the scripted
    episodes, and in random episode 573 a tool spinning at 6 rad/s hit the bench and the
    simulation became unstable. "servo": the hand is a gravity-compensated body on three
    slide joints ``human_hand_x/y/z`` driven by velocity servos ``human_hand_vx/vy/vz``,
    so it moves smoothly within each period (3 more degrees of freedom; the scripted
    episodes about 10% slower)."""
    skin, cloth = [0.93, 0.76, 0.62, 1], [0.25, 0.45, 0.7, 1]
    vis = {"contype": 0, "conaffinity": 0, "group": 1}
    hx, hy = HUMAN_XY
    body = root.worldbody.add("body", name="human", pos=[hx, hy, 0])
    body.add("geom", name="human_legs", type="capsule", fromto=[0, 0, 0.1, 0, 0, 0.85],
             size=[0.1], rgba=[0.2, 0.2, 0.25, 1], **vis)
    body.add("geom", name="human_torso", type="capsule", fromto=[0, 0, 0.95, 0, 0, 1.35],
             size=[0.17], rgba=cloth, **vis)
    body.add("geom", name="human_head", type="sphere", pos=[0, 0, 1.66], size=[0.12],
             rgba=skin, **vis)
    rest = [hx + HAND_REST[0], hy + HAND_REST[1], HAND_REST[2]]
    if hand_kind == "mocap":
        hand = root.worldbody.add("body", name="human_hand", mocap=True, pos=rest)
        mass: dict[str, float] = {}
    else:
        hand = root.worldbody.add("body", name="human_hand", gravcomp=1.0, pos=rest)
        hand.add("inertial", pos=[0, 0, 0], mass=HAND_MASS, diaginertia=[1e-4, 1e-4, 1e-4])
        for axis, name in zip(([1, 0, 0], [0, 1, 0], [0, 0, 1]), "xyz"):
            hand.add("joint", name=f"human_hand_{name}", type="slide", axis=axis)
            root.actuator.add("velocity", name=f"human_hand_v{name}",
                              joint=f"human_hand_{name}", kv=HAND_KV)
        mass = {"mass": 0.0}
    # contype 0 / conaffinity 1: meets the tools (and other contype-1 geoms); margin = gap
    # makes every such contact inactive (reported in data.contact, no force), so touching
    # a tool is detected without the hand shoving it.
    hand.add("geom", name="human_hand", type="sphere", size=[0.03], rgba=skin, contype=0,
             conaffinity=1, margin=0.012, gap=0.012, group=1, **mass)
    fore = root.worldbody.add("body", name="human_forearm", mocap=True, pos=[hx, hy, 1.2])
    fore.add("geom", name="human_forearm", type="capsule", fromto=[0, 0, -0.5, 0, 0, 0],
             size=[0.04], rgba=cloth, **vis)
    return {"hand": hand, "forearm": fore}


def _bench_model() -> mjcf.RootElement:
    x0, y0, x1, y1, h = BENCH
    model = mjcf.RootElement(model="bench")
    b = model.worldbody.add("body", name="bench")
    b.add("geom", name="top", type="box", size=[(x1 - x0) / 2, (y1 - y0) / 2, 0.02],
          pos=[(x0 + x1) / 2, (y0 + y1) / 2, h - 0.02], rgba=[0.5, 0.36, 0.25, 1],
          friction=[0.8, 0.005, 0.0001])
    b.add("geom", name="base", type="box", size=[(x1 - x0) / 2 - 0.03, (y1 - y0) / 2 - 0.03,
                                                   (h - 0.04) / 2],
          pos=[(x0 + x1) / 2, (y0 + y1) / 2, (h - 0.04) / 2], rgba=[0.4, 0.3, 0.22, 1])
    return model


#: friction-to-normal impedance ratio of the room (MuJoCo ``impratio``). The tool
#: table's 10 (macmujoco.domains.warehouse.tool_table) makes the Newton solver take ~25% more
#: iterations (``mj_step`` ~15% slower here); the grasps do not need it: over the first
#: three scripted episodes (seeds 0-2) the tool's drift in the grip frame while both pads
#: hold it was median 2.3 / max 5.3 mm at 10 and 2.5 / 5.0 mm at 3, with the same returns.
IMPRATIO = 3.0
#: the Fetch's geoms that only ever touch the floor (its wheels and casters)
FETCH_FLOOR_GEOMS = ("l_wheel", "r_wheel", "caster_front", "caster_back")


def _add_fixed_fetch(builder: WorldBuilder) -> None:
    """The Fetch never drives here: its base is bolted to the world at
    :data:`FETCH_POSE` (no free joint, no parking-brake weld) and its wheels and casters
    are out of collision. A parked free base cost 6 degrees of freedom, the weld's 6
    constraint rows and 4 floor contacts in every physics step: ~20% of ``mj_step``
    (``python -m eval.bench.sim --env WarehouseToolDelivery-v0``)."""
    builder.add_robot(FETCH_PREFIX, FETCH_POSE, kind=Fetch, free=False)
    root = builder.root
    root.find("equality", f"{FETCH_PREFIX}/parking_brake").remove()
    for g in FETCH_FLOOR_GEOMS:
        geom = root.find("geom", f"{FETCH_PREFIX}/{g}")
        geom.contype, geom.conaffinity = 0, 0


#: the Warehouse's ``perspective`` camera (the videos' default): looking north this many
#: degrees down, fitted to the room's walls, the human's head and the Fetch's head in a
#: 4:3 frame. Steeper than the arenas' 50 degrees so the partition hides less of the
#: floor; from straight above (``overview``) the 0.12 m tools are ~11 px long at
#: 640 x 480 and a standing figure near the frame's edge reads as lying down.
PERSPECTIVE_ELEVATION = 58.0
#: the tallest points the perspective camera must see (m): the human's head and the
#: Fetch's head at full torso lift
TALL_POINTS = ((HUMAN_XY[0], HUMAN_XY[1], 1.8), (FETCH_POSE[0], FETCH_POSE[1], 1.5))


#: the ``station`` camera (the videos' inset): looking south, 70 degrees down, at the
#: tool table's north end (the storage and waiting spots) and the two TurtleBots at
#: their table spots, from the floor to just above the table (m): a 0.12 m tool is
#: ~21 px long in the 256 x 192 inset of a 640 x 480 frame (~10 px from ``overview``,
#: ~7 px from ``perspective``, which sees it end-on).
STATION_VIEW = dict(azimuth=270.0, elevation=70.0, fovy=45.0, z=(0.0, 0.6))


def _add_station_camera(builder: WorldBuilder) -> None:
    """Add the fixed ``station`` camera (see :data:`STATION_VIEW`)."""
    lay = layout()
    t = 0.07  # half a tool's length and a little: whole tools on their spots
    xy = [(p[0] + dx, p[1] + dy) for p in (*lay.storage, *lay.waiting)
          for dx in (-t, t) for dy in (-t, t)]
    r = 0.2  # a TurtleBot's radius and a little: whole robots at the table spots
    xy += [(x + dx, y + dy) for x, y in TABLE_SPOTS for dx in (-r, r) for dy in (-r, r)]
    v = STATION_VIEW
    points = [(x, y, z) for x, y in xy for z in v["z"]]
    pos, xyaxes = fit_camera(points, v["elevation"], v["fovy"], aspect=4.0 / 3.0,
                             margin=0.03, azimuth=v["azimuth"])
    builder.root.worldbody.add("camera", name="station", pos=pos, xyaxes=xyaxes,
                               fovy=v["fovy"])


def _aim_perspective(builder: WorldBuilder) -> None:
    """Re-aim the arena's ``perspective`` camera at the whole room (see
    :data:`PERSPECTIVE_ELEVATION`)."""
    sx, sy = ROOM
    t, h = builder.wall_thickness, builder.wall_height
    points = [(x, y, z) for x in (-t, sx + t) for y in (-t, sy + t) for z in (0.0, h)]
    cam = builder.root.find("camera", "perspective")
    cam.pos, cam.xyaxes = fit_camera([*points, *TALL_POINTS], PERSPECTIVE_ELEVATION,
                                     float(cam.fovy), aspect=4.0 / 3.0)


def build_scene(human_hand: str = "mocap") -> WorldBuilder:
    """Compose the room, the station, the TurtleBots, the workbench and the human."""
    builder = WorldBuilder(size=ROOM, name="warehouse", wall_height=0.4)
    root = builder.root
    _aim_perspective(builder)
    _add_station_camera(builder)
    # friction grasps need elliptic cones with a raised impedance ratio (see tool_table)
    root.option.cone = "elliptic"
    root.option.impratio = IMPRATIO
    wall_mat = root.asset.find("material", "wall")
    h, t = 0.4, 0.05
    for name, (ya, yb) in (("partition_south", (0.0, DOOR[0])), ("partition_north", (DOOR[1], ROOM[1]))):
        root.worldbody.add("geom", name=name, type="box", material=wall_mat,
                           pos=[PARTITION_X, (ya + yb) / 2, h / 2], size=[t / 2, (yb - ya) / 2, h / 2])
    # floor markings of the spots (visual only)
    vis = {"contype": 0, "conaffinity": 0, "group": 1}
    marks = [*TABLE_SPOTS, *WS_SLOTS, *TR_SLOTS]
    for k, (x, y) in enumerate(marks):
        root.worldbody.add("geom", name=f"mark{k}", type="cylinder", pos=[x, y, 0.001],
                           size=[0.05, 0.001], rgba=[0.85, 0.2, 0.2, 1], **vis)
    _add_fixed_fetch(builder)
    builder.add_object("table", table_model("table"),
                       (FETCH_POSE[0], FETCH_POSE[1], FETCH_POSE[2] + 0.5 * math.pi), free=False)
    lay = layout()
    tool_bodies = []
    for k, (prefix, name) in enumerate(zip(TOOL_PREFIXES, TOOL_NAMES)):
        x, y, _ = lay.storage[k]
        model = load_model(TOOLS[name][0], prefix)
        frame = builder.add_object(prefix, model, (x, y, lay.tool_yaw))
        frame.pos = [x, y, lay.rest_height(k)]
        # the weld grips the tool's own (massive) body, not the massless attachment frame
        tool_bodies.append(model.find("body", "tool"))
    for prefix, pose in zip(TURTLEBOT_PREFIXES, TURTLEBOT_STARTS):
        builder.add_robot(prefix, pose, kind=TurtleBot)
    builder.add_object("bench", _bench_model(), (0.0, 0.0, 0.0), free=False)
    human = _add_human(root, human_hand)
    # the human's grip: one weld per tool from the hand, off until the hand touches the
    # tool (warehouse_human switches it on and sets its relative pose then)
    for prefix, body in zip(TOOL_PREFIXES, tool_bodies):
        root.equality.add("weld", name=f"grip_{prefix}", body1=human["hand"], body2=body,
                          active=False, solref=[0.02, 1.0])
    return builder
