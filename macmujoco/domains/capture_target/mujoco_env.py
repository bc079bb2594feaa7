"""Capture Target in MuJoCo: two TurtleBots catch a randomly moving target puck.

The arena is an ``N x N`` grid of 0.5 m cells (``N`` in 4..30; see
:mod:`macmujoco.domains.capture_target.scene`), walled, with two TurtleBots (``robot_0`` =
``tb0/``, ``robot_1`` = ``tb1/``) and a target: a red puck driven by two slide-joint
position servos. Agents, actions, observation encoding, global state and ``infos`` are
those of the abstract backend (:mod:`macmujoco.domains.capture_target.abstract`), so policies
and learners run unchanged on both.

Start: three cells drawn as the abstract backend draws them (three independent uniform
cells, the same random numbers), redrawn until they are distinct, since bodies cannot
overlap; so a seed gives the same start cells on both backends whenever the abstract
draw has three distinct cells (the abstract ones coincide with probability about
``3 / N**2``). Robots stand on their cell centres with a uniformly random heading, the
puck on its cell centre.

One tick (``decision_tick`` = 1 s of simulated time):

1. the target picks up/down/left/right/stay with probability 1/5 each and moves one
   cell (a smooth 0.8 s move between cell centres);
2. each robot runs its action through the foundation's controllers:

   * primitive ``up/down/left/right`` (0-3): drive to the centre of the neighbouring cell
     (:class:`~macmujoco.domains.capture_target.macros.CellStep`: turn, or back up when the
     cell lies behind, then drive), except that with probability ``noise`` the goal
     slips to one of the two sideways neighbours (the paper's transition noise as a
     perturbed goal cell); ``stay`` (4) holds still. Each lasts exactly one tick: it
     succeeds when the robot ends the tick in the goal cell, otherwise it ends
     ``timed_out`` and the next action starts from where the robot is (under a random
     policy about 86% of the moves end in their goal cell; a quarter turn plus 0.5 m
     does not fit in 1 s for a TurtleBot, but it usually crosses into the cell). A move
     whose goal cell lies outside the arena is refused: the robot stays and the action
     fails.
   * macro ``Move_to_Target`` (0): :class:`~macmujoco.domains.capture_target.macros.ChaseTarget`
     towards the centre of the robot's goal cell. The goal memory follows the reference
     rule of the abstract backend: it becomes the observed target cell on every tick the
     robot runs Move_to_Target and its latest look (the one at the end of the previous
     tick) shows the target, and ticks spent in Stay never update it. Each tick, with
     probability ``noise``, the waypoint slips one cell sideways. It succeeds when the
     robot's centre comes within ``capture_radius`` of that cell centre, fails when
     blocked for 3 s (no 2 cm of progress), and fails at once (after one tick of
     standing still) when the robot has no goal (it never saw the target while running
     Move_to_Target); otherwise it runs until the episode ends.
     Started within ``capture_radius`` of its goal, it holds still one tick and succeeds.
     ``Stay`` (1) holds still for one tick.
3. capture: reward +1 and the episode terminates when at the end of the tick both
   robots' centres are within ``capture_radius`` of the puck's centre (default
   ``CELL / sqrt(2)`` = 0.354 m: the disc circumscribing the target's cell);
4. each robot looks at the target: seen with probability ``1 - flicker``.

How the physical version differs from the reference rules (the abstract backend keeps
them all), and why:

* Walls instead of wrap-around: a target move or a primitive robot move that would
  leave the arena is refused (the target stays put for the tick; the robot stays and
  its action fails), and Move_to_Target drives inside the arena (there is no short way
  across a border).
* Bodies cannot overlap: the target refuses a move whose path passes within
  0.31 m of a robot's centre (robot radius + puck radius + 5 cm), and robots cannot
  stand on the target or on each other. Hence capture is "both robots' centres within
  ``capture_radius`` of the target's centre" rather than "all three on one cell": a
  TurtleBot (0.356 m across) fills most of a 0.5 m cell, so three bodies cannot share
  one. The default radius is that of the disc circumscribing the target's cell (every
  point of the cell is inside it): a robot centre can come to 0.258 m of the puck's
  centre (touching; the sphere pair pushes back from 15 mm before that,
  ``PUCK_CONTACT_MARGIN``), and two robots both within 0.354 m fit side by side when
  they are at least about 60 degrees apart around the puck, while a robot on the centre
  of a neighbouring cell (0.5 m away) does not count.
* Motion takes time: robots accelerate, turn and brake, so a primitive move that needs a
  turn may finish after its tick, and Move_to_Target covers up to 1.2 cells per tick
  (0.6 m/s cruise).
* Tick order: robots and target move at the same time (physics has no "robots first"),
  so the capture is checked once, at the end of the tick; the target's move is decided
  at the start of the tick and refused when a robot blocks its path. In the reference
  the robots move first and a capture before the target moves freezes the target.
* Move_to_Target drives a continuous controller (to an approach slot beside the goal
  cell's centre, detouring round the teammate and the puck: two bodies cannot share
  the target's cell), not the reference's one-cell greedy planner with random ties; its
  slip is a one-cell sideways offset of the waypoint for the tick. It
  ends within ``capture_radius`` of the goal centre rather than on the goal cell, and at
  a capture every running macro-action ends (``"the target is captured"``), where the
  reference leaves it running.
* Start cells are distinct (see above).

Observation of a robot (float32, 4 values, encoded exactly as the abstract backend,
with the reference's scales): ``ix / s, iy / s`` of the cell holding its centre, then the
cell holding the puck's centre the same way, or ``-1, -1`` when the target is hidden in
that tick; ``s`` is :func:`~macmujoco.domains.capture_target.abstract.obs_scale`: ``N`` for the
macro version, ``(N - 1) / 2`` for the primitive version (observation space
``Box(-1, 1)`` or ``Box(-1, 2)``). Global state (6 values): both robots' and the target's
cells, divided by the same scale.

Faults: see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`: a robot that has tipped
over or left the arena fails each macro-action (or primitive move) at once with that
reason while it stays so; the episode goes on (a capture needs both robots). Sensing:
the controllers steer by localisation (see :mod:`macmujoco.domains.capture_target.macros`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from macmujoco.checks import check_int_range, check_probability
from macmujoco.controllers.mobile import Stay
from macmujoco.domains.capture_target.macros import CellStep, ChaseTarget
from macmujoco.domains.capture_target.scene import (
    CELL,
    PUCK_RADIUS,
    ROBOT_PREFIXES,
    TargetDriver,
    build_world,
    cell_centre,
    cell_of,
)
from macmujoco.domains.capture_target.spec import (
    DX,
    DY,
    MACRO_ACTIONS,
    PRIMITIVE_ACTIONS,
    SIDEWAYS,
    UNSEEN,
    obs_high,
    obs_scale,
)
from macmujoco.envs.mujoco_env import MujocoMacroEnv
from macmujoco.sim.robots import TurtleBot
from macmujoco.status import Outcome, Status

MIN_SIZE, MAX_SIZE = 4, 30
CAPTURE_REWARD = 1.0
#: default capture distance (m): the radius of the disc circumscribing a cell
CAPTURE_RADIUS = CELL / math.sqrt(2.0)
#: target moves are refused when their path passes this close (m) to a robot centre
TARGET_BLOCK = TurtleBot.body_radius + PUCK_RADIUS + 0.05
_MACRO_STAY = 1  # macro 0 is Move_to_Target
_STAY = 4
_S, _F, _R, _T = Status.SUCCEEDED, Status.FAILED, Status.RUNNING, Status.TIMED_OUT


def _check_length(name: str, value: float, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not lo <= float(value) <= hi:
        raise ValueError(f"{name}={value!r} must be a length in [{lo}, {hi}] m")
    return float(value)


def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float
                      ) -> float:
    """Distance (m) from point P to the segment A-B."""
    sx, sy = bx - ax, by - ay
    ll = sx * sx + sy * sy
    t = 0.0 if ll == 0.0 else max(0.0, min(1.0, ((px - ax) * sx + (py - ay) * sy) / ll))
    return math.hypot(ax + t * sx - px, ay + t * sy - py)


class CaptureTargetEnv(MujocoMacroEnv):
    """Capture Target with MuJoCo physics (see the module docstring).

    Args:
        grid_size: N, the arena is N x N cells of 0.5 m (4..30).
        actions: ``"macro"`` (Move_to_Target, Stay) or ``"primitive"`` (up, down, left,
            right, stay).
        horizon: episode length limit in ticks (the paper: 60).
        flicker: probability that a robot does not see the target in a tick.
        noise: probability that a move slips sideways (primitive moves and each tick
            of Move_to_Target).
        capture_radius: capture (and Move_to_Target arrival) distance in m, 0.3..0.5
            (default 0.354, see the module docstring).
        physics_timestep, control_period, decision_tick: the clocks (s).
        allow_unvalidated_timestep: run a ``physics_timestep`` outside
            :attr:`validated_timesteps` with a warning instead of a ValueError.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: (width, height) px of rendered frames.
        camera: camera of rendered frames, ``"overview"`` (top-down) or ``"perspective"``.
        overlay, frame_callback, frame_every, randomize (domain randomisation, off by
            default): see :class:`~macmujoco.envs.mujoco_env.MujocoMacroEnv`.
    """

    env_id = "CaptureTarget-v0"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4, "name": "capture_target_v0"}

    def __init__(self, grid_size: int = 10, actions: str = "macro", horizon: int = 60,
                 flicker: float = 0.3, noise: float = 0.1, capture_radius: float = CAPTURE_RADIUS,
                 physics_timestep: float = 0.01, control_period: float = 0.1,
                 decision_tick: float = 1.0, render_mode: str | None = None,
                 render_size: tuple[int, int] = (640, 480), camera: str = "overview",
                 overlay: bool = False, frame_callback: Callable[[Any], None] | None = None,
                 frame_every: int = 1, randomize: Any = None,
                 allow_unvalidated_timestep: bool = False,
                 mask_running: bool = False) -> None:
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         render_size=render_size, camera=camera, overlay=overlay,
                         frame_callback=frame_callback, frame_every=frame_every,
                         randomize=randomize,
                         mask_running=mask_running)
        self.grid_size = n = check_int_range("grid_size", grid_size, MIN_SIZE, MAX_SIZE)
        self.flicker = check_probability("flicker", flicker)
        self.noise = check_probability("noise", noise)
        self.capture_radius = _check_length("capture_radius", capture_radius, 0.3, 0.5)
        self.possible_agents = ["robot_0", "robot_1"]
        names = MACRO_ACTIONS if actions == "macro" else PRIMITIVE_ACTIONS
        #: divisor of the observed coordinates (N macro, (N - 1) / 2 primitive)
        self.obs_scale = obs_scale(n, actions)
        self._setup([list(names), list(names)], [4, 4], 6, obs_low=UNSEEN,
                    obs_high=obs_high(actions))
        self._primitive = actions == "primitive"
        world = build_world(n, render_size=self.render_size)
        self._use_simulation(world.build(physics_timestep=physics_timestep,
                                         control_period=control_period,
                                         decision_tick=decision_tick))
        # (after the build, whose clock checks come first)
        self.check_timestep(physics_timestep, allow_unvalidated_timestep)
        self.robots = [self.sim.robot(p) for p in ROBOT_PREFIXES]
        self.target = TargetDriver(self.sim)
        # one Stay and one cell-move controller per robot, re-armed by start() for every
        # action (a controller's start() resets all of its state)
        self._stays = [Stay(r, ticks=1) for r in self.robots]
        self._steps = [CellStep(r, max_duration=decision_tick) for r in self.robots]
        self.arena = n * CELL
        #: longest Move_to_Target (s): the episode's length (it is not cut short on its
        #: own: it ends on arrival, when blocked, or with the episode)
        self.chase_duration = self.horizon * self.sim.decision_tick
        self._world_reset(np.random.default_rng(0))

    # ------------------------------------------------------------- world state
    def _world_reset(self, rng: np.random.Generator) -> None:
        self._np_random = rng
        n = self.grid_size
        sim = self.sim
        sim.reset()
        cells = rng.integers(0, n * n, size=3).tolist()  # the abstract backend's draw
        while len(set(cells)) < 3:  # bodies cannot share a cell: redraw
            cells = rng.integers(0, n * n, size=3).tolist()
        yaws = rng.uniform(-math.pi, math.pi, size=2).tolist()
        for i, robot in enumerate(self.robots):
            x, y = cell_centre(cells[i] % n, cells[i] // n)
            robot.set_pose(x, y, yaws[i])
        self._tcell = (cells[2] % n, cells[2] // n)
        self.target.place(*cell_centre(*self._tcell))
        sim.forward()
        self._ctrl: list[CellStep | ChaseTarget | Stay | None] = [None, None]
        self._seen = [False, False]
        self._seen_cell = [(-1, -1), (-1, -1)]  # the target cell of the latest look
        self._last = [(-1, -1), (-1, -1)]  # Move_to_Target goal memory
        self._move_goal: list[tuple[int, int] | None] = [None, None]
        self._move_dir = [_STAY, _STAY]
        self.captured = False
        self._look()

    def _look(self) -> None:
        """Each robot's low-level observation of the target (with flicker)."""
        rng = self._np_random
        cell = self.target_cell()
        for i in (0, 1):
            seen = bool(rng.random() >= self.flicker)
            self._seen[i] = seen
            if seen:
                self._seen_cell[i] = cell

    def robot_cell(self, i: int) -> tuple[int, int]:
        """The cell holding robot i's centre."""
        x, y, _ = self.robots[i].pose()
        return cell_of(x, y, self.grid_size)

    def target_cell(self) -> tuple[int, int]:
        """The cell holding the puck's centre."""
        x, y = self.target.position()
        return cell_of(x, y, self.grid_size)

    def _observe(self, i: int) -> np.ndarray:
        s = self.obs_scale
        rx, ry = self.robot_cell(i)
        if self._seen[i]:
            tx, ty = self.target_cell()
            return np.array((rx / s, ry / s, tx / s, ty / s), np.float32)
        return np.array((rx / s, ry / s, UNSEEN, UNSEEN), np.float32)

    def _global_state(self) -> np.ndarray:
        s = self.obs_scale
        cells = (self.robot_cell(0), self.robot_cell(1), self.target_cell())
        return np.array([v / s for c in cells for v in c], np.float32)

    def positions(self) -> dict[str, tuple[int, int]]:
        """Cells of the robots and the target, for tests and tools."""
        return {"robot_0": self.robot_cell(0), "robot_1": self.robot_cell(1),
                "target": self.target_cell()}

    def poses(self) -> dict[str, tuple[float, ...]]:
        """Metric poses: robots (x m, y m, yaw rad), target (x m, y m)."""
        return {"robot_0": self.robots[0].pose(), "robot_1": self.robots[1].pose(),
                "target": self.target.position()}

    def last_seen(self, i: int) -> tuple[int, int] | None:
        """Robot i's Move_to_Target goal memory: the target cell it last observed on a
        tick it ran Move_to_Target (None if there is none yet this episode)."""
        return None if self._last[i][0] < 0 else self._last[i]

    def distances(self) -> tuple[float, float]:
        """Distance (m) of each robot's centre to the puck's centre."""
        tx, ty = self.target.position()
        out = []
        for r in self.robots:
            x, y, _ = r.pose()
            out.append(math.hypot(x - tx, y - ty))
        return out[0], out[1]

    # ------------------------------------------------------------------ step
    def _move_target(self) -> None:
        d = int(self._np_random.random() * 5.0)
        cx, cy = self._tcell
        nx, ny = cx + DX[d], cy + DY[d]
        n = self.grid_size
        if d != _STAY and 0 <= nx < n and 0 <= ny < n:
            ax, ay = cell_centre(cx, cy)
            bx, by = cell_centre(nx, ny)
            for r in self.robots:
                px, py, _ = r.pose()
                if _segment_distance(px, py, ax, ay, bx, by) < TARGET_BLOCK:
                    nx, ny = cx, cy  # a robot is in the way: refused
                    break
            self._tcell = (nx, ny)
        self.target.begin(cell_centre(*self._tcell))

    def _slip(self, d: int) -> int:
        """Direction after the transition noise (one uniform draw for a move)."""
        if d == _STAY:
            return d
        u = self._np_random.random()
        if u < self.noise:
            return SIDEWAYS[d][0 if u < 0.5 * self.noise else 1]
        return d

    def _start_primitive(self, i: int, a: int) -> None:
        d = self._slip(a)
        self._move_dir[i] = d
        cx, cy = self.robot_cell(i)
        nx, ny = cx + DX[d], cy + DY[d]
        sim = self.sim
        if d == _STAY or not (0 <= nx < self.grid_size and 0 <= ny < self.grid_size):
            self._move_goal[i] = None if d == _STAY else (-1, -1)
            self._ctrl[i] = self._stays[i].start(sim)
            return
        self._move_goal[i] = (nx, ny)
        gx, gy = cell_centre(nx, ny)
        step = self._steps[i]
        step.goal = (gx, gy)
        self._ctrl[i] = step.start(sim)

    def _start_macro(self, i: int, a: int) -> None:
        sim, robot = self.sim, self.robots[i]
        self._move_goal[i] = None
        if a != _MACRO_STAY and self._seen[i]:
            self._last[i] = self._seen_cell[i]  # a sighting while running Move_to_Target
        if a == _MACRO_STAY or self._last[i][0] < 0:
            self._ctrl[i] = self._stays[i].start(sim)
            return
        goal = cell_centre(*self._last[i])
        x, y, _ = robot.pose()
        if math.hypot(goal[0] - x, goal[1] - y) <= self.capture_radius:
            self._ctrl[i] = self._stays[i].start(sim)
            return
        self._ctrl[i] = ChaseTarget(robot, goal, teammate=self.robots[1 - i],
                                    puck=self.target.position, arena=self.arena,
                                    reach=self.capture_radius,
                                    max_duration=self.chase_duration).start(sim)

    def _chase_tick(self, i: int) -> None:
        """Per-tick update of a running Move_to_Target: new goal, this tick's slip."""
        c = self._ctrl[i]
        if self._seen[i]:
            self._last[i] = self._seen_cell[i]
            c.retarget(cell_centre(*self._last[i]))
        sx = sy = 0.0
        u = self._np_random.random()
        if u < self.noise:
            x, y, _ = self.robots[i].pose()
            gx, gy = c.cell_goal
            dx, dy = gx - x, gy - y
            norm = math.hypot(dx, dy) or 1.0
            side = 1.0 if u < 0.5 * self.noise else -1.0
            sx, sy = -dy / norm * CELL * side, dx / norm * CELL * side
        c.set_slip(sx, sy)

    def _world_step(self, chosen: list[int | None]) -> float:
        self._move_target()
        for i in (0, 1):
            a = chosen[i]
            if a is not None:
                if self._primitive:
                    self._start_primitive(i, a)
                else:
                    self._start_macro(i, a)
            if isinstance(self._ctrl[i], ChaseTarget) and not self._ctrl[i].done:
                self._chase_tick(i)
        c0, c1 = self._ctrl
        outcomes = self.sim.run_tick((c0, c1, self.target))
        for i in (0, 1):
            self._finish(i, outcomes[i])
        reward = 0.0
        d0, d1 = self.distances()
        if d0 <= self.capture_radius and d1 <= self.capture_radius:
            self._terminated = True
            self.captured = True
            reward = CAPTURE_REWARD
            ready = self.ready()
            for i in (0, 1):
                if not ready[i]:
                    self._ctrl[i].interrupt("the target is captured", _S)
                self._report(i, _S, "the target is captured")
        self._look()
        return reward

    def _finish(self, i: int, out: Outcome) -> None:
        """Turn controller i's outcome after the tick into the macro-action's status."""
        c = self._ctrl[i]
        if out.fault:  # tipped over / left the arena: say so, whatever the action
            self._report(i, out.status, out.reason)
            return
        a = self._cur_mac[i]
        if self._primitive:
            goal = self._move_goal[i]
            name = PRIMITIVE_ACTIONS[a]
            if self._move_dir[i] != a:
                name += f" (slipped {PRIMITIVE_ACTIONS[self._move_dir[i]]})"
            if goal is None:
                self._report(i, _S, "stayed")
            elif goal[0] < 0:
                self._report(i, _F, f"{name}: refused, the move would leave the arena")
            elif self.robot_cell(i) == goal:
                self._report(i, _S, f"{name}: in cell {goal}")
            else:
                c.interrupt("the tick is over")  # the cell move lasts one tick
                dist, _ = self.robots[i].pose_error(c.target_pose())
                self._report(i, _T, f"{name}: still {dist:.2f} m from the centre of cell "
                                       f"{goal} at the end of the tick")
            return
        if a == _MACRO_STAY:
            self._report(i, _S, "stayed")
        elif isinstance(c, ChaseTarget):
            if out.done:
                self._report(i, out.status, out.reason)
            else:
                self._report(i, _R, "moving to the last seen target cell")
        elif self._last[i][0] < 0:
            self._report(i, _F, "the target was never seen")
        else:
            self._report(i, _S, "already at the last seen target cell")
