"""Warehouse Tool Delivery in MuJoCo physics (``macmujoco.make("WarehouseToolDelivery-v0")``).

Two TurtleBots, a Fetch beside a tool table, three tools and a kinematic human in a
7 m x 5 m room (:mod:`macmujoco.domains.warehouse.scene`). Agents, action indices, the
observation encodings (the reference's 13 values per TurtleBot and 4 for the Fetch),
the global state, rewards and ``infos`` are those of the abstract backend
(:mod:`macmujoco.domains.warehouse.abstract`, whose encoding tables are reused here), so one
policy runs on both.

Macro-actions (controllers at ``control_period``):

* TurtleBot 0 Go_to_WS, 1 Go_to_TR: drive along the robot's lane to its workshop /
  tool-room slot (:mod:`warehouse_nav`); SUCCEEDED on arrival (chosen while already
  there: one tick, i.e. waiting). 2 Get_Tool: drive to its table spot and wait;
  SUCCEEDED in the tick a tool comes to rest in its basket (physics: the tool's origin
  inside the basket, touching a basket geom, free of the Fetch's pads and slower than
  0.05 m/s), TIMED_OUT in the 10th tick after the arrival tick, so 11 ticks when chosen
  at the spot (the reference's count, the arrival tick being the first tick of waiting);
  FAILED when a pass from an empty table ends it (below).
* Fetch 0 Wait_T (1 tick). 3-5 Search_Tool(k): head scan, then grasp tool k at its
  storage spot and place it on a free waiting spot; if both waiting spots are occupied
  (physics: a tool resting on each) the Fetch is frozen for 6 ticks (FAILED); a tool
  that is no longer at its storage spot was already found (6 ticks, FAILED).
  1-2 Pass_to_T(i), the reference's rule carried over: TurtleBot i must be *waiting*
  (running Get_Tool and standing at its table spot) when the pass starts, else the
  Fetch holds for 4 ticks and the pass FAILS with -10 in its last tick. With TurtleBot i
  waiting and an empty table the Fetch holds 4 ticks and then ends that Get_Tool with
  nothing (no penalty; -10 if the Get_Tool has timed out by then). Otherwise the arm
  grasps the first-found waiting tool (FIFO) and places it into the basket; a pass that
  ends without the tool resting there (the TurtleBot left, the grasp failed) costs -10
  in its last tick.
* Durations (scripted policy, ``python -m eval.bench.warehouse_speed``): Search_Tool 6
  ticks, Pass_to_T(0) 4, Pass_to_T(1) 5; Go_to_WS from the table 10-12 ticks at 0.6 m/s
  (8-10 at 0.8). The reference's are 6, 4 and its rounded straight-line trips.
* "Beside the table" / "at a spot": the robot's centre within 0.1 m of its spot and
  slower than 0.2 m/s (standing, below 0.05 m/s, to be handed a tool or to hand one
  over).

The human (:mod:`warehouse_human`) takes the tool it needs from the basket of a
TurtleBot standing in its workshop slot whose macro-action is Go_to_WS (running, or
the last one it ran: a Go_to_WS ends on arrival and is chosen again to wait, as in the
reference), with its servo-driven hand through a contact-gated weld (+100 the moment it grips
it), and advances by the reference rule (the step's 18 ticks are up and its tool is
received); the next tool can only be gripped in a later tick than the advance (the
advance is decided at the tick's end, the hand needs the following control periods).
The episode terminates at the end of the tick the third tool is received; truncation
at ``horizon`` (150) ticks. Rewards: -1 per tick.

Where physics and the reference differ, and why:

* Travel times are real driving times (lanes, turns, braking, yielding), not the
  reference's rounded straight-line steps of ``v`` metres.
* A pass needs TurtleBot i standing at its spot when the pass *starts* (the start of
  the tick): a robot arriving during that tick is not yet there for the arm, whereas
  the reference counts an arrival in the pass's first tick as waiting.
* A pass ends when the tool rests in the basket (4-6 ticks), not after exactly 4.
* Observations are those of the robot's physical location when its macro-action ends
  (a TurtleBot sees the human's step only in its workshop slot, the tools ready
  anywhere else): "in transit" also after a macro-action that failed away from its
  spot (the reference's macro-actions always end at a waypoint, so there it is seen
  only at reset). The Fetch sees a TurtleBot beside the table when it stands at its
  spot (the reference: exactly on the spot's coordinates).

Faults: see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv` (a tipped or escaped
TurtleBot's macro-actions fail at once with that reason while it stays so; a pass or a
search whose tool leaves the fingers ends ``"lost grasp: ..."``; the Fetch is bolted
down). Sensing: a TurtleBot steers by its localisation and sees its teammate through
the teammate's communicated localisation. Kept privileged, and why: the tools' poses
for the Fetch (its camera perception, see :class:`~macmujoco.controllers.arm.GraspObject`),
where the basket is (``_basket_point``: the Fetch's view of the TurtleBot beside the
table) and whether a tool rests in a basket (``tool_in_basket``: a basket load sensor
in the reference's sense of "a tool was delivered").

Randomness: ``reset(seed)`` places each tool up to 1 cm / 0.08 rad off its storage
spot (uniform); everything else is deterministic physics.

Rendering: ``render()`` returns the ``camera`` view (default ``perspective``: the room
from the south; ``overview``: top-down; ``station``: the tool table and the two
TurtleBot table spots) with the human's progress bar (done / current / remaining steps)
and, with ``inset=True`` (default), the ``station`` view in the bottom-left corner (0.4
of the frame's width, :data:`INSET_FRACTION`), where the 0.1 m tools are large enough to
follow: in the room-wide views they are 10-15 px long at 640 x 480. ``overlay=True``
also draws each agent's macro-action and status, the tick and the return.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from macmujoco.checks import check_choice
from macmujoco.controllers.base import Controller
from macmujoco.domains.warehouse.fetch_macros import Hold, PassTool, SearchTool
from macmujoco.domains.warehouse.human import HUMAN_STEP_TICKS, HUMAN_STEPS, N_TOOLS, Human
from macmujoco.domains.warehouse.scene import (
    FETCH_PREFIX,
    HUMAN_HANDS,
    ROOM,
    TABLE_SPOTS,
    TOOL_PREFIXES,
    TR_SLOTS,
    TURTLEBOT_PREFIXES,
    WS_SLOTS,
    build_scene,
    layout,
    station_from_world,
)
from macmujoco.domains.warehouse.spec import (
    _FETCH_OBS,
    _TURTLEBOT_OBS,
    AT_TABLE,
    AT_TR,
    AT_WS,
    CARRIED_0,
    DELIVERED,
    DELIVERY_REWARD,
    FAILED_PASS_PENALTY,
    FETCH_ACTIONS,
    FETCH_OBS_DIM,
    GET_TOOL,
    GO_TO_WS,
    IN_TRANSIT,
    NOT_FOUND,
    ON_TABLE,
    PASS_0,
    PASS_1,
    PASS_TICKS,
    SEARCH_0,
    SEARCH_TICKS,
    STATE_DIM,
    TABLE_CAPACITY,
    TICK_REWARD,
    TURTLEBOT_ACTIONS,
    TURTLEBOT_OBS_DIM,
    WAIT_T,
    turtlebot_obs_index,
)
from macmujoco.domains.warehouse.turtlebot_macros import GetTool, RouteDrive
from macmujoco.envs.mujoco_env import MujocoMacroEnv
from macmujoco.render.overlay import font_size_for, paste_inset, progress_bar
from macmujoco.sim import DEFAULT_CLOCKS
from macmujoco.sim.fetch import Fetch
from macmujoco.status import Outcome, Status

#: width of the ``station`` inset as a fraction of the frame's width (4:3 aspect)
INSET_FRACTION = 0.4
#: a robot counts as at a spot within this distance (m) and below this speed (m/s)
#: (so driving through a spot is not being there); the human and the Fetch's hand-over
#: need it standing (below STILL_SPEED m/s).
SPOT_RADIUS = 0.1
SPOT_SPEED = 0.2
STILL_SPEED = 0.05
#: a tool rests on a waiting spot within this horizontal distance (m).
WAITING_RADIUS = 0.05
#: a tool is still at its storage spot within this horizontal distance (m).
STORAGE_RADIUS = 0.04
#: basket interior half-size (m) and height band of a tool's origin in it (m, robot frame).
BASKET_HALF = 0.095
BASKET_Z = (0.2, 0.33)
BASKET_FLOOR_Z = 0.223  # top of the basket floor above the robot origin (m)
#: placement jitter of each tool on its storage spot per seed (m, rad)
TOOL_JITTER = (0.01, 0.08)
#: the table top in the Fetch's base frame (x0, x1, y0, y1, m), see warehouse_scene.
TABLE_STATION = (-0.45, 0.45, 0.36, 0.86)


class WarehouseEnv(MujocoMacroEnv):
    """Warehouse Tool Delivery in physics (see the module docstring).

    Args:
        turtlebot_speed: TurtleBot cruise speed (m/s, 0 < v <= 0.9; default 0.6).
        horizon: episode length limit (ticks).
        actions: ``"macro"`` (the only kind).
        render_mode: None or ``"rgb_array"``.
        physics_timestep, control_period, decision_tick: the clocks (s).
        allow_unvalidated_timestep: run a ``physics_timestep`` outside
            :attr:`validated_timesteps` with a warning instead of a ValueError.
        render_size: (width, height) of rendered frames (px).
        camera: ``"perspective"`` (default: the room from the south, 58 degrees down,
            :data:`~macmujoco.domains.warehouse.scene.PERSPECTIVE_ELEVATION`) or
            ``"overview"`` (top-down).
        overlay: draw agent labels, tick and return (the progress bar is always drawn).
        inset: draw the ``station`` camera's view in the bottom-left corner (not when
            ``camera="station"``).
        frame_callback, frame_every: see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`.
        randomize: domain randomisation, off by default (``"default"``, named ranges:
            :mod:`macmujoco.sim.randomize`; see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`).
        search_scan: seconds the Fetch scans with its head before picking a tool.
        arm_speed: fraction of the arm's joint velocity/acceleration limits (0, 1].
        human_hand: ``"mocap"`` (default) or ``"servo"``: how the human's hand follows
            its planned path (:mod:`macmujoco.domains.warehouse.human`). The mocap hand
            jumps once per control period and whips a tool it carries round (5-7 rad/s;
            1 of 1000 random episodes became unstable); the servo hand moves smoothly and
            costs about 10% of the speed. Every committed Warehouse figure was measured
            with the mocap hand, which stays the default until they are re-measured.
    """

    env_id = "WarehouseToolDelivery-v0"
    cameras = ("perspective", "overview", "station")
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4,
                "name": "warehouse_tool_delivery_mujoco_v0"}

    def __init__(self, turtlebot_speed: float = 0.6, horizon: int = 150,
                 actions: str = "macro", render_mode: str | None = None,
                 physics_timestep: float = DEFAULT_CLOCKS["physics_timestep"],
                 control_period: float = DEFAULT_CLOCKS["control_period"],
                 decision_tick: float = DEFAULT_CLOCKS["decision_tick"],
                 render_size: tuple[int, int] = (640, 480), camera: str = "perspective",
                 overlay: bool = False, inset: bool = True, search_scan: float = 2.5,
                 arm_speed: float = 1.0, frame_callback: Callable[[Any], None] | None = None,
                 frame_every: int = 1, randomize: Any = None,
                 allow_unvalidated_timestep: bool = False, human_hand: str = "mocap",
                 mask_running: bool = False) -> None:
        check_choice("actions", actions, ("macro",))  # the domain has no primitive version
        check_choice("human_hand", human_hand, HUMAN_HANDS)
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         render_size=render_size, camera=camera, overlay=overlay,
                         frame_callback=frame_callback, frame_every=frame_every,
                         randomize=randomize,
                         mask_running=mask_running)
        if isinstance(turtlebot_speed, bool) or not isinstance(
                turtlebot_speed, (int, float, np.floating, np.integer)) \
                or not 0.0 < float(turtlebot_speed) <= 0.9:
            raise ValueError(f"turtlebot_speed={turtlebot_speed!r} must be a speed in m/s in "
                             "(0, 0.9] (the TurtleBot's top speed is 1.05 m/s)")
        for name, v, hi in (("search_scan", search_scan, 10.0), ("arm_speed", arm_speed, 1.0)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < v <= hi:
                raise ValueError(f"{name}={v!r} must be a number in (0, {hi:g}]")
        if not isinstance(inset, (bool, np.bool_)):
            raise ValueError(f"inset={inset!r} must be True or False")
        self.inset = bool(inset) and camera != "station"
        self._inset_renderer: Any = None
        self.turtlebot_speed = float(turtlebot_speed)
        self.search_scan = float(search_scan)
        self.arm_speed = float(arm_speed)
        self.human_hand = human_hand
        self._use_simulation(build_scene(human_hand).build(physics_timestep=physics_timestep,
                                                 control_period=control_period,
                                                 decision_tick=decision_tick))
        # (after the build, whose clock checks come first)
        self.check_timestep(physics_timestep, allow_unvalidated_timestep)
        self.layout = layout()
        self.possible_agents = ["turtlebot_0", "turtlebot_1", "fetch"]
        self._setup([list(TURTLEBOT_ACTIONS)] * 2 + [list(FETCH_ACTIONS)],
                    [TURTLEBOT_OBS_DIM, TURTLEBOT_OBS_DIM, FETCH_OBS_DIM], STATE_DIM)
        self._index_scene()
        self.human = Human(self.sim)
        self.human.offers = self._offer
        self.sim.control_hooks.insert(0, self.human.control)  # before any frame hook
        self._ctrl: list[Controller | None] = [None, None, None]
        self._world_reset(np.random.default_rng(0))

    # ---------------------------------------------------------------- set-up
    def _index_scene(self) -> None:
        sim, m, idx = self.sim, self.sim.model, self.sim.index
        self.turtlebots = [sim.robot(p) for p in TURTLEBOT_PREFIXES]
        self.fetch: Fetch = sim.robot(FETCH_PREFIX)
        self._tool_body = [idx.id("body", f"{p}/") for p in TOOL_PREFIXES]
        self._tool_dof = [int(m.jnt_dofadr[m.body_jntadr[b]]) for b in self._tool_body]
        self._tool_mask = []
        for p in TOOL_PREFIXES:
            mask = np.zeros(m.ngeom, bool)
            mask[list(sim.geom_ids(f"{p}/"))] = True
            self._tool_mask.append(mask)
        self._tool_geom_set = [frozenset(np.flatnonzero(mk).tolist()) for mk in self._tool_mask]
        self._basket_geoms = [frozenset(idx.id("geom", f"{p}/{g}") for g in (
            "basket_floor", "basket_wall_f", "basket_wall_b", "basket_wall_l", "basket_wall_r"))
            for p in TURTLEBOT_PREFIXES]
        self._tool_rest = [self.layout.rest_height(k) - self.layout.storage[k][2]
                           for k in range(N_TOOLS)]

    # ------------------------------------------------------------ world state
    def _speed(self, i: int) -> float:
        return self.turtlebots[i].speed()

    def location(self, i: int) -> int:
        """Location class of TurtleBot ``i`` (AT_WS, AT_TR, AT_TABLE, IN_TRANSIT) from its
        pose and speed."""
        x, y, _ = self.turtlebots[i].pose()
        if self._speed(i) > SPOT_SPEED:
            return IN_TRANSIT
        for cls, spot in ((AT_WS, WS_SLOTS[i]), (AT_TR, TR_SLOTS[i]), (AT_TABLE, TABLE_SPOTS[i])):
            if math.hypot(x - spot[0], y - spot[1]) <= SPOT_RADIUS:
                return cls
        return IN_TRANSIT

    def tool_position(self, k: int) -> np.ndarray:
        """World position (m) of tool ``k``'s origin (a copy)."""
        return self.sim.data.xpos[self._tool_body[k]].copy()

    def _tool_speed(self, k: int) -> float:
        a = self._tool_dof[k]
        v = self.sim.data.qvel[a:a + 3]
        return float(math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))

    def _in_basket_volume(self, i: int, k: int) -> bool:
        x, y, yaw = self.turtlebots[i].pose()
        p = self.sim.data.xpos[self._tool_body[k]]
        dx, dy = float(p[0]) - x, float(p[1]) - y
        if dx * dx + dy * dy > 0.04:
            return False
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        z = float(p[2]) - self.turtlebots[i].height
        return abs(lx) <= BASKET_HALF and abs(ly) <= BASKET_HALF and BASKET_Z[0] <= z <= BASKET_Z[1]

    def _touches(self, geoms_a: frozenset, geoms_b: frozenset) -> bool:
        d = self.sim.data
        n = d.ncon
        if not n:
            return False
        for a, b in d.contact.geom[:n].tolist():
            if (a in geoms_a and b in geoms_b) or (b in geoms_a and a in geoms_b):
                return True
        return False

    def tool_in_basket(self, i: int, k: int) -> bool:
        """Tool ``k`` rests in TurtleBot ``i``'s basket: inside it, touching a basket geom,
        not held by the Fetch's pads nor the human's hand, slower than 0.05 m/s."""
        if k < self.human.received or not self._in_basket_volume(i, k):
            return False
        if self._tool_speed(k) > 0.05 + self._speed(i):
            return False
        if not self._touches(self._tool_geom_set[k], self._basket_geoms[i]):
            return False
        fl, fr = self.fetch.pad_contacts(self._tool_mask[k])
        return fl <= 0.0 and fr <= 0.0

    def _landed(self, i: int) -> bool:
        """More tools rest in TurtleBot i's basket than when its Get_Tool started."""
        return sum(self.tool_in_basket(i, k) for k in range(N_TOOLS)) > self._basket_count[i]

    def carried(self, i: int) -> list[int]:
        """Tools in TurtleBot ``i``'s basket (inside its volume, not yet received)."""
        return [k for k in range(N_TOOLS)
                if k >= self.human.received and self._in_basket_volume(i, k)]

    def _on_spot(self, k: int, spot: tuple[float, float, float], radius: float) -> bool:
        p = self.sim.data.xpos[self._tool_body[k]]
        return (math.hypot(float(p[0]) - spot[0], float(p[1]) - spot[1]) <= radius
                and abs(float(p[2]) - self.layout.rest_height(k)) < 0.02)

    def waiting_occupied(self) -> list[int]:
        """Per waiting spot: the tool resting on it, or -1."""
        out = []
        for spot in self.layout.waiting:
            out.append(next((k for k in range(N_TOOLS) if self._on_spot(k, spot, WAITING_RADIUS)), -1))
        return out

    def at_storage(self, k: int) -> bool:
        """Tool ``k`` still lies at its storage spot."""
        return self._on_spot(k, self.layout.storage[k], STORAGE_RADIUS)

    def on_table(self, k: int) -> bool:
        """Tool ``k`` lies on the table top (anywhere on it, e.g. knocked off its spot)."""
        p = self.sim.data.xpos[self._tool_body[k]]
        sx, sy = station_from_world(float(p[0]), float(p[1]))
        return (TABLE_STATION[0] <= sx <= TABLE_STATION[1] and TABLE_STATION[2] <= sy <= TABLE_STATION[3]
                and abs(float(p[2]) - self.layout.rest_height(k)) < 0.02)

    def tool_locations(self) -> list[int]:
        """Per tool its location class (NOT_FOUND, ON_TABLE, CARRIED_0/1, DELIVERED), as
        the abstract backend's ``tool_locations()``; a tool dropped elsewhere counts as
        NOT_FOUND."""
        out = []
        for k in range(N_TOOLS):
            if k < self.human.received:
                out.append(DELIVERED)
            elif k in self._table:
                out.append(ON_TABLE)
            elif self._in_basket_volume(0, k):
                out.append(CARRIED_0)
            elif self._in_basket_volume(1, k):
                out.append(CARRIED_0 + 1)
            else:
                out.append(NOT_FOUND)
        return out

    def _offer(self, k: int) -> tuple[int, np.ndarray] | None:
        """For the human: (TurtleBot index, tool k's position) when a TurtleBot whose
        macro-action is Go_to_WS stands in its workshop slot with tool k resting in its
        basket."""
        for i in (0, 1):
            if self._cur_mac[i] == GO_TO_WS and self._speed(i) < STILL_SPEED \
                    and self.location(i) == AT_WS and self.tool_in_basket(i, k):
                return i, self.tool_position(k)
        return None

    def _basket_point(self, i: int) -> np.ndarray | None:
        """Floor centre (m) of TurtleBot i's basket while it is beside the table, else None."""
        if self.location(i) != AT_TABLE or self._speed(i) > STILL_SPEED:
            return None
        x, y, _ = self.turtlebots[i].pose()
        return np.array([x, y, self.turtlebots[i].height + BASKET_FLOOR_Z])

    def snapshot(self) -> dict[str, Any]:
        """Readable world state (positions in metres), for tests and tools."""
        return {
            "turtlebots": [r.pose()[:2] for r in self.turtlebots],
            "locations": [self.location(i) for i in (0, 1)],
            "carrying": [self.carried(i) for i in (0, 1)],
            "table": list(self._table),
            "waiting_spots": self.waiting_occupied(),
            "delivered": self.human.received,
            "human_step": self.human.step,
            "human_time": self.human.time,
            "human_phase": self.human.phase,
        }

    # ---------------------------------------------------------------- hooks
    def _world_reset(self, rng: np.random.Generator) -> None:
        self._np_random = rng
        self.sim.reset()
        # each tool lies on its storage spot up to TOOL_JITTER (m, rad) off, per seed
        dxy, dyaw = TOOL_JITTER
        for k, prefix in enumerate(TOOL_PREFIXES):
            x, y, _ = self.layout.storage[k]
            ox, oy = rng.uniform(-dxy, dxy, 2)
            self.sim.set_free_pose(prefix, float(x + ox), float(y + oy),
                                   float(self.layout.tool_yaw + rng.uniform(-dyaw, dyaw)),
                                   z=self.layout.rest_height(k))
        self.fetch.hold()
        self.human.reset()
        self._ctrl = [None, None, None]
        self._table: list[int] = []  # FIFO of found tools on the waiting spots
        self._basket_count = [0, 0]
        self._booked: Controller | None = None
        self._pass: tuple[int, str] | None = None  # running pass: (TurtleBot, kind)

    def _teammate(self, i: int):
        other = 1 - i

        def info() -> tuple[float, float, bool]:
            x, y, _ = self.turtlebots[other].localise()  # its localisation, communicated
            c = self._ctrl[other]
            return x, y, bool(isinstance(c, RouteDrive) and not c.done and c.yielding)

        return info

    def _new_turtlebot_controller(self, i: int, a: int) -> Controller:
        robot = self.turtlebots[i]
        kw = {"teammate": self._teammate(i), "speed": self.turtlebot_speed,
              "hold": lambda: self.human.lifting_from(i)}
        if a == GET_TOOL:
            self._basket_count[i] = len(self.carried(i))
            return GetTool(robot, i, landed=lambda: self._landed(i), max_duration=80.0, **kw)
        goal = WS_SLOTS[i] if a == GO_TO_WS else TR_SLOTS[i]
        x, y, _ = robot.localise()
        if math.hypot(x - goal[0], y - goal[1]) <= SPOT_RADIUS:
            # already there: the macro-action is waiting one tick
            return Hold(robot, 1, Status.SUCCEEDED, "already there: waited")
        return RouteDrive(robot, i, goal, max_duration=60.0, **kw)

    def _new_fetch_controller(self, a: int) -> Controller:
        f = self.fetch
        if a == WAIT_T:
            return Hold(f, 1, Status.SUCCEEDED, "waited")
        if a in (PASS_0, PASS_1):
            t = a - PASS_0
            if not self._waiting(t):
                self._pass = (t, "not waiting")
                return Hold(f, PASS_TICKS, Status.FAILED,
                            f"turtlebot_{t} was not waiting at the table")
            if not self._table:
                self._pass = (t, "empty")
                return Hold(f, PASS_TICKS, Status.FAILED, "no tool on the table")
            self._pass = (t, "tool")
            k = self._table[0]  # the first-found tool
            occupied = self.waiting_occupied()
            spot = occupied.index(k) if k in occupied else 0
            home = np.array(self.layout.waiting[spot][:2] + (self.layout.rest_height(k),))
            return PassTool(f, TOOL_PREFIXES[k], lambda: self._basket_point(t),
                            lambda: self.tool_in_basket(t, k), rest_offset=self._tool_rest[k],
                            home=home, speed_scale=self.arm_speed)
        k = a - SEARCH_0
        occupied = self.waiting_occupied()
        if all(o >= 0 for o in occupied) or len(self._table) >= TABLE_CAPACITY:
            return Hold(f, SEARCH_TICKS, Status.FAILED, "table full: frozen")
        if k < self.human.received or k in self._table or k in occupied \
                or self.carried(0).count(k) or self.carried(1).count(k):
            return Hold(f, SEARCH_TICKS, Status.FAILED, f"tool {k} was already found")
        if not self.on_table(k):
            return Hold(f, SEARCH_TICKS, Status.FAILED, f"tool {k} is lost (off the table)")
        spot = occupied.index(-1)
        wx, wy, _ = self.layout.waiting[spot]
        return SearchTool(f, TOOL_PREFIXES[k], np.array([wx, wy, self.layout.rest_height(k)]),
                          scan=self.search_scan, speed_scale=self.arm_speed)

    def _waiting(self, t: int) -> bool:
        """TurtleBot t runs Get_Tool and stands at its table spot."""
        c = self._ctrl[t]
        return isinstance(c, GetTool) and not c.done and self.location(t) == AT_TABLE

    def _world_step(self, chosen: list[int | None]) -> float:
        ctrl, sim = self._ctrl, self.sim
        for i, a in enumerate(chosen):
            if a is None:
                continue
            ctrl[i] = (self._new_fetch_controller(a) if i == 2
                       else self._new_turtlebot_controller(i, a))
            ctrl[i].start(sim)
        self.human.events = []
        outcomes = sim.run_tick(ctrl)  # (a Get_Tool counts its ticks of waiting itself)
        reward = TICK_REWARD
        # the Fetch's bookkeeping: found tools join the FIFO, passed ones leave it
        f = ctrl[2]
        if outcomes[2].done and f is not self._booked:
            reward += self._book_fetch(f, outcomes[2])
        # the human
        deliveries = len(self.human.events)
        reward += DELIVERY_REWARD * deliveries
        if self.human.tick():
            self._terminated = True
        for i, c in enumerate(ctrl):
            out = c.interrupt("the task is solved", Status.SUCCEEDED) if self._terminated \
                else c.outcome
            self._report(i, out.status, out.reason)
        return reward

    def _book_fetch(self, f: Controller, out: Outcome) -> float:
        """A Fetch macro-action ended: found tools join the FIFO, passed ones leave it; a
        pass settles (ends a waiting Get_Tool, or -10). Returns the penalty."""
        self._booked = f
        if isinstance(f, SearchTool):
            k = TOOL_PREFIXES.index(f.obj)
            if k not in self._table and k in self.waiting_occupied():
                self._table.append(k)
        elif isinstance(f, PassTool):
            k = TOOL_PREFIXES.index(f.obj)
            if k in self._table and k not in self.waiting_occupied():
                self._table.remove(k)
        if self._pass is None or out.status is Status.RUNNING:
            return 0.0
        t, kind = self._pass
        self._pass = None
        if kind == "empty" and self._waiting(t):
            self._ctrl[t].interrupt("the Fetch passed from an empty table", Status.FAILED)
            return 0.0
        if kind == "tool" and out.status is Status.SUCCEEDED:
            return 0.0
        return FAILED_PASS_PENALTY

    # ------------------------------------------------------------ observations
    def _observe(self, i: int) -> np.ndarray:
        n = len(self._table)
        if i == 2:
            return _FETCH_OBS[min(n, TABLE_CAPACITY),
                              self.location(0) == AT_TABLE, self.location(1) == AT_TABLE]
        carried = 0
        for k in self.carried(i):
            carried |= 1 << k
        return _TURTLEBOT_OBS[turtlebot_obs_index(self.location(i), self.human.step, n,
                                                  carried)]

    def _global_state(self) -> np.ndarray:
        s = np.zeros(STATE_DIM, np.float32)
        (x0, y0, _), (x1, y1, _) = self.turtlebots[0].pose(), self.turtlebots[1].pose()
        s[0:4] = (x0 / ROOM[0], y0 / ROOM[1], x1 / ROOM[0], y1 / ROOM[1])
        for k, where in enumerate(self.tool_locations()):
            s[4 + 5 * k + where] = 1.0
        s[19 + self.human.step] = 1.0
        s[23] = self.human.time / HUMAN_STEP_TICKS
        s[24] = self.human.received / N_TOOLS
        return s

    # ---------------------------------------------------------------- render
    def _decorate(self, frame: np.ndarray) -> np.ndarray:
        """The ``station`` inset (with ``inset=True``) and the human's progress bar, on
        every frame."""
        if self.inset:
            H, W = frame.shape[:2]
            w = max(8, int(round(INSET_FRACTION * W)))
            h = max(6, (3 * w) // 4)
            if self._inset_renderer is None:
                from macmujoco.render.renderer import OffscreenRenderer  # only when rendering

                self._inset_renderer = OffscreenRenderer(self.sim.model, w, h,
                                                         camera="station")
            # bottom left, above the overlay's tick line
            y = H - h - 2 * font_size_for(H)
            paste_inset(frame, self._inset_renderer.render(self.sim.data), 1, y)
        done, frac = self.human.progress()
        progress_bar(frame, done, frac, HUMAN_STEPS,
                     label=f"human step {self.human.step + 1}/{HUMAN_STEPS}, "
                           f"tools {self.human.received}/{N_TOOLS}")
        return frame

    def close(self) -> None:
        if getattr(self, "_inset_renderer", None) is not None:
            self._inset_renderer.close()
            self._inset_renderer = None
        super().close()
