"""Box Pushing in MuJoCo physics (``macmujoco.make("BoxPushing-v0", grid_size=10)``).

Two TurtleBots, two light small boxes and a big box spanning two cells on an ``N x N``
grid of ``cell_size`` m cells (N in 4..30, layouts of DOMAINS.md, see
:mod:`macmujoco.domains.box_pushing.scene`). The goal area is the top row (green strip).
Agents, action indices, observation encoding, state encoding and ``infos`` keys are
those of the abstract backend (:mod:`macmujoco.domains.box_pushing.abstract`).

Macro-actions (``actions="macro"``), run by controllers at ``control_period``:

* 0 Move_to_small_box(0), 1 Move_to_small_box(1), 2 Move_to_big_box(0),
  3 Move_to_big_box(1): plan around the boxes and the teammate, drive to the waypoint
  below that box (below the left/right half of the big box) and end facing north.
  FAILED when blocked (by the teammate: ``"blocked by teammate ..."``) or when there is
  no path; TIMED_OUT after ``3 N + 10`` s.
* 4 Push: drive forward along the grid line at 0.4 m/s (at 0.1 m/s until the bumper
  first touches something, so an impact does not shove a box). SUCCEEDED when a box
  reaches the goal area or the robot arrives in the last cell before the boundary;
  FAILED with a -5 penalty on touching the boundary (a push started in that last cell)
  or when it pushes the big box alone: it presses on the big box while the teammate has
  not touched it during this push, and the box either stays still for 0.5 s or moves
  2 cm (should the physics let one robot move it, that is a penalised failure too, not
  a penalty-free stall); FAILED without penalty when it touches the teammate or stalls
  against anything else. Two robots pushing the big box
  adjust their speeds to its yaw, which keeps it square.
* 5 Turn_left, 6 Turn_right: turn in place to the next compass heading; 7 Stay. One
  tick each (a turn takes ~0.8 s; one that is not done at the tick's end is TIMED_OUT).

Primitive actions (``actions="primitive"``), one tick each: 0 Move_forward (drive to
the centre of the next cell ahead, pushing what is there, with the same hits as Push;
at the tick's end a move within 3 cm of that centre has SUCCEEDED, one still further
away is TIMED_OUT and the next Move_forward continues to the same cell), 1 Turn_left,
2 Turn_right, 3 Stay.

When a box reaches the goal every Push ends SUCCEEDED; a teammate's other macro-action
still running at that tick is reported ``running`` (as in the abstract backend).

Whether the big box moves is decided by the physics alone: its sliding friction is 1.5
times what one robot's wheel motors can push, and its torsional friction makes turning
it about a far corner (what an off-centre push tries) as hard as sliding it, so one
robot stalls against it (box mass or friction down to 0.8x, robot mass 0.8x-1.2x) and
two side by side move it (box mass up to 1.2x); tests check the corners
(:mod:`macmujoco.domains.box_pushing.scene`).

Rewards per tick (shared): -0.1; +10 when a small box's centre enters the goal area,
+100 for the big box (the episode then terminates); -5 per hit. Truncation at
``horizon`` ticks.

Observation (``observation="paper"``, default): the five binary values of the abstract
backend, in the reference's order (0 small box, 1 big box, 2 empty, 3 wall, 4
teammate), here always exactly one set (one-hot), from the robot's three
rangefinder rays (their directions and height, cast from the robot's axis so that an
object pressed against the bumper is seen too): the nearest hit whose point lies at
most ``1.2 cell`` ahead of the robot's centre and at most half a cell to the side names
the class of the geom it hit.
``observation="rich"`` appends the own position ``x/(N cell), y/(N cell)`` and heading
``((cos+1)/2, (sin+1)/2)`` (9 values). Frozen while a macro-action runs.

Where this physical version and the reference (``backend="abstract"``) differ, and why:

* Move_to plans a shortest path around the boxes and the teammate and turns on the spot
  as part of driving; the reference's greedy one-step planner with turning costs (and
  its excluded cells) is a property of its grid code, not of a robot, and physical
  robots cannot pass through each other, so they plan around and may be blocked.
* The big box moves only when the physics moves it: two robots pressing on it together.
  The reference's rule (both Push at one tick after their last-reached waypoints were
  the two big-box spots, then a latch carrying box and robots to the goal) has no
  physical counterpart; here each Push keeps running while the box moves, and stops with
  its own checks.
* A Push or Move_forward into the teammate stops (it is a body), no penalty.
* The observation is sensed: one object, the nearest ahead, so one value is set; the
  reference's multi-hot cases (teammate inside a box's cell or off the grid) cannot
  occur with bodies. At reset the robots sense what is in front of them, where the
  reference reports "empty" whatever is there (at 4 x 4 robot 0's side rays already
  see the south wall, so it starts with "wall").
* The horizon defaults to 100 ticks for both action kinds (the abstract primitive
  version defaults to the reference's 50).

Faults: see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`: a tipped-over robot
(or one outside the walls) fails each macro-action at once with that reason while it
stays so; the episode goes on. Sensing: see :mod:`macmujoco.domains.box_pushing.macros`
(the controllers steer by localisation and the box tracker; the env's rewards and
state use the simulator's truth).

Global state (18 floats, as the abstract backend but continuous): per robot
``x/(N cell), y/(N cell)`` and the one-hot(4) of its nearest compass heading (N, E, S, W),
then the centres of small box 0, small box 1 and the big box over ``N cell``.

Rendering: ``render()`` returns the ``camera`` view (``"overview"`` top-down by default,
or ``"perspective"``) at ``render_size`` (width, height px); ``overlay=True`` draws each
robot's macro-action and status, the tick and the return on it.
``frame_callback(env)`` is called every ``frame_every`` control updates inside a tick
(smooth videos); ``env.sim.control_hooks`` is also available to tools.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from macmujoco.checks import check_choice
from macmujoco.controllers.base import Controller
from macmujoco.controllers.mobile import Stay
from macmujoco.domains.box_pushing.grid import STEP, heading_of_yaw
from macmujoco.domains.box_pushing.macros import BoxPush, CardinalTurn, MoveToWaypoint
from macmujoco.domains.box_pushing.scene import (
    CELL_SIZE,
    ROBOT_PREFIXES,
    SMALL_BOX_PREFIXES,
    BoxPushingWorld,
    build_scene,
    scene_spec,
)
from macmujoco.domains.box_pushing.spec import (
    BIG,
    BIG_BOX_REWARD,
    BOUNDARY,
    EMPTY,
    FRONT_ONEHOT,
    HIT_PENALTY,
    MACRO_ACTIONS,
    PRIMITIVE_ACTIONS,
    SMALL,
    SMALL_BOX_REWARD,
    TEAMMATE,
    TICK_REWARD,
)
from macmujoco.envs.mujoco_env import MujocoMacroEnv
from macmujoco.sim import DEFAULT_CLOCKS

OBSERVATIONS = ("paper", "rich")
#: how far ahead (in cells, from the robot's centre) a ray hit counts as "in front"
FRONT_REACH = 1.2
_MACRO_MOVE, _PUSH, _LEFT, _RIGHT, _STAY = (0, 1, 2, 3), 4, 5, 6, 7
_P_FORWARD, _P_LEFT, _P_RIGHT, _P_STAY = 0, 1, 2, 3


class BoxPushingEnv(MujocoMacroEnv):
    """Box Pushing on a physical grid (see the module docstring).

    Args:
        grid_size: N (4..30); the arena is ``N cell_size`` metres square.
        actions: ``"macro"`` or ``"primitive"``.
        horizon: episode length limit (ticks).
        render_mode: None or ``"rgb_array"``.
        observation: ``"paper"`` (one-hot 5) or ``"rich"`` (plus own pose, 9 values).
        cell_size: cell side (m), 0.45..1.0.
        physics_timestep, control_period, decision_tick: the clocks (s); defaults
            10 ms / 100 ms / 1 s (:data:`macmujoco.sim.DEFAULT_CLOCKS`).
        allow_unvalidated_timestep: run a ``physics_timestep`` outside
            :attr:`validated_timesteps` with a warning instead of a ValueError.
        render_size: (width, height) of rendered frames (px).
        camera: ``"overview"`` or ``"perspective"``.
        overlay: draw the macro-actions, statuses, tick and return on rendered frames.
        frame_callback: called as ``frame_callback(env)`` every ``frame_every``
            control updates inside each tick (for smooth videos), or None.
        frame_every: control updates between ``frame_callback`` calls.
        randomize: domain randomisation, off by default (``"default"``, named ranges:
            :mod:`macmujoco.sim.randomize`; see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`).
    """

    env_id = "BoxPushing-v0"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4, "name": "box_pushing_mujoco_v0"}

    def __init__(self, grid_size: int = 10, actions: str = "macro", horizon: int = 100,
                 render_mode: str | None = None, observation: str = "paper",
                 cell_size: float = CELL_SIZE,
                 physics_timestep: float = DEFAULT_CLOCKS["physics_timestep"],
                 control_period: float = DEFAULT_CLOCKS["control_period"],
                 decision_tick: float = DEFAULT_CLOCKS["decision_tick"],
                 render_size: tuple[int, int] = (480, 480), camera: str = "overview",
                 overlay: bool = False, frame_callback: Callable[[Any], None] | None = None,
                 frame_every: int = 1, randomize: Any = None,
                 allow_unvalidated_timestep: bool = False,
                 mask_running: bool = False) -> None:
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         render_size=render_size, camera=camera, overlay=overlay,
                         frame_callback=frame_callback, frame_every=frame_every,
                         randomize=randomize,
                         mask_running=mask_running)
        check_choice("observation", observation, OBSERVATIONS)
        self.observation_kind = observation
        self.spec = scene_spec(grid_size, cell_size)
        self.grid = self.spec.grid
        self.grid_size = self.grid.n
        self.layout = self.spec.layout
        self._use_simulation(build_scene(self.spec).build(physics_timestep=physics_timestep,
                                                          control_period=control_period,
                                                          decision_tick=decision_tick))
        # (after the build, whose clock checks come first)
        self.check_timestep(physics_timestep, allow_unvalidated_timestep)
        self.possible_agents = ["robot_0", "robot_1"]
        names = MACRO_ACTIONS if actions == "macro" else PRIMITIVE_ACTIONS
        obs_dim = 5 if observation == "paper" else 9
        self._setup([list(names), list(names)], [obs_dim, obs_dim], 18)
        self._primitive = actions == "primitive"
        self._index_scene()
        self._ctrl: list[Controller | None] = [None, None]
        self._world_reset(np.random.default_rng(0))

    # ---------------------------------------------------------------- set-up
    def _index_scene(self) -> None:
        sim, m = self.sim, self.sim.model
        idx = sim.index
        self.world = world = BoxPushingWorld(sim, self.spec)
        self.robots = world.robots
        self._robot_body = [idx.id("body", f"{p}/base") for p in ROBOT_PREFIXES]
        # geom id -> observation class, per observing robot (-1: ignored)
        self._geom_class = []
        for me in (0, 1):
            cls = np.full(m.ngeom, -1, np.int64)
            for g in sim.wall_geoms:
                cls[g] = BOUNDARY
            for p in SMALL_BOX_PREFIXES:
                cls[list(sim.geom_ids(f"{p}/"))] = SMALL
            cls[list(world.big_geoms)] = BIG
            cls[list(world.robot_geoms[1 - me])] = TEAMMATE
            self._geom_class.append(cls)
        self._ray_sites = [[idx.id("site", f"{p}/range_{s}") for s in ("left", "center", "right")]
                           for p in ROBOT_PREFIXES]
        self._geomid = np.zeros(1, np.int32)
        self._vec = np.zeros(3)
        self._pnt = np.zeros(3)

    # ------------------------------------------------------------ world state
    def positions(self) -> dict[str, tuple[int, ...]]:
        """Cells (and compass headings 0 N, 1 E, 2 S, 3 W) of everything, as the abstract
        backend's ``positions()``; the big box by its left cell."""
        grid = self.grid
        out: dict[str, tuple[int, ...]] = {}
        for i, r in enumerate(self.robots):
            x, y, yaw = r.pose()
            out[f"robot_{i}"] = (*grid.cell_of(x, y), heading_of_yaw(yaw))
        for k in (0, 1):
            out[f"small_box_{k}"] = grid.cell_of(*self.world.box_pose(k)[:2])
        x, y, _ = self.world.box_pose(2)
        out["big_box"] = grid.cell_of(x - 0.5 * grid.cell, y)
        return out

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """(x m, y m, yaw rad) of the robots and boxes."""
        out = {f"robot_{i}": r.pose() for i, r in enumerate(self.robots)}
        for k, name in enumerate(("small_box_0", "small_box_1", "big_box")):
            out[name] = self.world.box_pose(k)
        return out

    # ---------------------------------------------------------------- hooks
    def _world_reset(self, rng: np.random.Generator) -> None:
        self._np_random = rng
        self.sim.reset()
        self.world.reset_tracker()
        self._ctrl = [None, None]

    def _new_controller(self, i: int, a: int) -> Controller:
        robot, tick = self.robots[i], self.sim.decision_tick
        if self._primitive:
            if a == _P_FORWARD:
                return self._forward(i)
            op = (None, _LEFT, _RIGHT, _STAY)[a]
        else:
            op = a
        if op in _MACRO_MOVE:
            n = self.grid_size
            return MoveToWaypoint(robot, self.world, i, self.world.waypoint(op, i),
                                  max_duration=3.0 * n + 10.0)
        if op == _PUSH:
            return BoxPush(robot, self.world, i, big_box_geoms=self.world.big_geoms,
                           teammate_geoms=self.world.robot_geoms[1 - i],
                           max_duration=3.0 * self.grid_size + 10.0)
        if op == _LEFT:
            return CardinalTurn(robot, +1, max_duration=tick)
        if op == _RIGHT:
            return CardinalTurn(robot, -1, max_duration=tick)
        return Stay(robot, ticks=1)

    def _forward(self, i: int) -> BoxPush:
        """Primitive Move_forward: to the centre of the next cell ahead (into the wall
        when there is none)."""
        grid, robot = self.grid, self.robots[i]
        x, y, yaw = robot.pose()
        h = heading_of_yaw(yaw)
        ix, iy = grid.cell_of(x, y)
        dx, dy = STEP[h]
        cx, cy = grid.centre(ix + dx, iy + dy)
        along = (cx - x) * math.cos(yaw) + (cy - y) * math.sin(yaw)
        return BoxPush(robot, self.world, i, big_box_geoms=self.world.big_geoms,
                       teammate_geoms=self.world.robot_geoms[1 - i], distance=max(along, 0.01),
                       speed=0.8, max_accel=2.5, max_duration=10.0 * self.sim.decision_tick)

    def _world_step(self, chosen: list[int | None]) -> float:
        ctrl = self._ctrl
        for i, a in enumerate(chosen):
            if a is not None:
                ctrl[i] = self._new_controller(i, a).start(self.sim)
        outcomes = self.sim.run_tick(ctrl)
        reward = TICK_REWARD
        for i, out in enumerate(outcomes):
            if self._primitive and not out.done:
                # a primitive action lasts one tick
                out = ctrl[i].interrupt("the tick ended before it finished")
            self._report(i, out.status, out.reason)
            if out.done and out.penalty:
                reward += HIT_PENALTY
        # a box in the goal ends every Push (their own check); a teammate's macro-action
        # that is still running at termination is reported running, as in the abstract
        # backend
        return reward + self._goal_reward()

    def _goal_reward(self) -> float:
        gy = self.grid.goal_y
        reward = 0.0
        for k, row in enumerate(self.world.box_xpos):
            if row[1] >= gy:
                reward += BIG_BOX_REWARD if k == 2 else SMALL_BOX_REWARD
                self._terminated = True
        return reward

    def front(self, i: int) -> int:
        """Class (0-4) of what is in the cell in front of robot ``i`` now (rangefinder rays)."""
        m, d = self.sim.model, self.sim.data
        robot = self.robots[i]
        x, y, yaw = robot.pose()
        c, s = math.cos(yaw), math.sin(yaw)
        cell = self.grid.cell
        reach, half = FRONT_REACH * cell, 0.5 * cell
        best, best_f = EMPTY, math.inf
        cls = self._geom_class[i]
        pnt, vec, gid = self._pnt, self._vec, self._geomid
        body = self._robot_body[i]
        for site in self._ray_sites[i]:
            # the sensor's ray, cast from the robot's axis at the sensor's height (so an
            # object pressed against the bumper is still seen)
            pnt[0], pnt[1], pnt[2] = x, y, d.site_xpos[site][2]
            vec[:] = d.site_xmat[site].reshape(3, 3)[:, 2]
            dist = mujoco.mj_ray(m, d, pnt, vec, None, 1, body, gid)
            if dist < 0 or gid[0] < 0:
                continue
            k = cls[gid[0]]
            if k < 0:
                continue
            hx, hy = dist * vec[0], dist * vec[1]
            f, lat = hx * c + hy * s, -hx * s + hy * c
            if f <= reach and abs(lat) <= half and f < best_f:
                best, best_f = int(k), f
        return best

    def _observe(self, i: int) -> np.ndarray:
        paper = FRONT_ONEHOT[self.front(i)]
        if self.observation_kind == "paper":
            return paper
        x, y, yaw = self.robots[i].pose()
        side = self.grid.size
        extra = np.array([x / side, y / side, 0.5 * (math.cos(yaw) + 1.0),
                          0.5 * (math.sin(yaw) + 1.0)], np.float32)
        out = np.concatenate([paper, np.clip(extra, 0.0, 1.0)])
        out.flags.writeable = False
        return out

    def _global_state(self) -> np.ndarray:
        side = self.grid.size
        s = np.zeros(18, np.float32)
        for i, r in enumerate(self.robots):
            x, y, yaw = r.pose()
            s[6 * i] = x / side
            s[6 * i + 1] = y / side
            s[6 * i + 2 + heading_of_yaw(yaw)] = 1.0
        for k in range(3):
            x, y, _ = self.world.box_pose(k)
            s[12 + 2 * k] = x / side
            s[13 + 2 * k] = y / side
        return s
