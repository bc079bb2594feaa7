"""Box Pushing on the paper's grid: the reference dynamics (``backend="abstract"``).

This backend reproduces the dynamics of the paper authors' own code, rule for rule and
quirks included (``DOMAINS.md``, "The reference rules, exactly"), so that a learning
curve measured here can be compared with the paper's. The recorded episodes of that
code (``tests/data/reference_episodes``) replay through this env tick for tick.

Grid and layout
---------------
An ``N x N`` grid of unit cells (``N`` in 4..30), x to the east, y to the north; cell
``(x, y)`` (integers, as :meth:`~AbstractBoxPushingEnv.positions` reports them) is
centred at ``(x + 0.5, y + 0.5)``. Two robots, two small boxes, one big box covering two
cells side by side; the goal area is the top row ``y = N - 1``. Layouts (:func:`layout`)
follow ``DOMAINS.md`` for ``N >= 8``, ``N = 6`` and ``N = 4``. Headings: 0 north,
1 east, 2 south, 3 west. Robot 0 starts facing east, robot 1 facing west. The four
waypoints (the cells below small box 0, small box 1, and the left and right halves of
the big box) are fixed cells of the start layout: they do not follow the boxes.

Macro-actions (index: name), one tick = one MacDec-POMDP step
-------------------------------------------------------------
* 0 Move_to_small_box(0), 1 Move_to_small_box(1), 2 Move_to_big_box(0),
  3 Move_to_big_box(1): a greedy one-step planner (not a shortest path). Each tick,
  if the robot already stands on the waypoint it turns north (in one tick, whatever its
  heading) and the macro-action succeeds. Otherwise it scores the four neighbouring
  cells by their Euclidean distance to the waypoint plus a turning cost (0 for the
  current heading, 0.1 for a 90 degree turn, 0.2 for 180 degrees) and takes the first
  minimum in the order N, E, S, W: straight ahead, the robot moves into that cell; 90
  degrees, it only turns to face it this tick; 180 degrees, it only turns right by 90
  degrees this tick. A move that ends on the waypoint facing north succeeds at once;
  a robot arriving facing another way spends the next tick turning north. Excluded
  from the choice are only the cells in the row small box 0 occupies *now* at the x of
  small box 0, small box 1 and the big box's two cells. Walls and the teammate are not
  considered: robots share cells and pass through each other, and a robot above small
  box 0 facing the west wall walks off the grid (the cell beyond the wall scores best;
  nothing stops it) and comes back around the box. Once small box 0 has moved up, the
  other boxes' cells are no longer excluded and Move_to drives through them (a robot
  then stands inside a box's cell; only Push and Move_forward check boxes, in the
  entered cell). Reaching the waypoint records
  it as the robot's *last-reached waypoint* (:meth:`~AbstractBoxPushingEnv.last_waypoint`);
  it is never cleared.
* 4 Push: a robot in the last cell before the wall in its heading gets -5 and the Push
  ends (failed). Otherwise it moves forward one cell per tick. A small box in the entered
  cell is pushed one cell north if the robot faces north (nothing beyond it is checked),
  and the Push then keeps going until that box reaches the goal row (succeeded). A
  forward move into the big box, or into a small box while not facing north, is undone,
  costs -5 and ends the Push (failed). A move that arrives at the last cell before the
  wall ends the Push (succeeded, no penalty). The teammate is not an obstacle.
* Joint big-box push: when both robots are ready and both choose Push at the same tick,
  both face north, and their last-reached waypoints are the two big-box spots (2 and 3,
  in either order) -- the robots' current cells are *not* checked -- the big box and
  both robots move one cell north that tick and every following tick until the box is
  in the goal row, whatever actions are sent (both Push macro-actions run until then).
* 5 Turn_left, 6 Turn_right, 7 Stay: one tick each.

Within a tick robot 0 acts before robot 1 (robot 1 sees the boxes robot 0 moved).

Primitive version (``actions="primitive"``)
-------------------------------------------
0 Move_forward, 1 Turn_left, 2 Turn_right, 3 Stay, one tick each, every action ends in
its tick. Move_forward moves one cell; a move off the grid is undone and costs -5; then,
for the cell the robot stands in now, a small box there is pushed one cell north if the
robot faces north, otherwise (or for the big box) the move is undone and costs -5. The
big box moves (one cell, with both robots) when both robots send Move_forward, both face
north and stand in the two cells just below it; there is no latch: each such tick moves
it by one cell. The teammate is no obstacle here either. The default horizon is 50
ticks (macro version: 100).

Rewards, episode end
--------------------
Per tick (shared, summed): -0.1; +10 per small box in the goal row, +100 for the big
box (the episode then terminates); -5 per hit. Truncation at ``horizon`` ticks (default
100 macro, 50 primitive, as in the reference; the authors trained Dec learners with 60).

Macro-observation
-----------------
Five binary values about the cell in front of the robot, in the reference's order:
0 small box, 1 big box, 2 empty, 3 wall (outside the grid), 4 teammate. More than one
can be set: the teammate standing in a box's cell, or off the grid, sets both (e.g.
``[1, 0, 0, 0, 1]``); "empty" is set only when none of the others is. The observation is
frozen while a macro-action runs, and at reset every robot observes "empty"
(``[0, 0, 1, 0, 0]``), whatever is in front of it.

Global state (``state()``, float32, 18 values): per robot ``x/N, y/N`` of its cell
centre and a one-hot(4) heading (N, E, S, W); then the centres of small box 0, small
box 1 and the big box (midpoint of its two cells), each ``x/N, y/N``.

Extension: odd grid sizes
-------------------------
In the reference code odd sizes put the waypoints on half cells, so Move_to never ends
there (its arrival test needs the robot on the waypoint). This backend instead lays odd
sizes out with the boxes at row ``N // 2`` (``N = 5`` and ``7`` use the 4 x 4 and 6 x 6
layouts, shifted), so every waypoint is a cell and all the rules above apply unchanged.
That is an extension of ours, not reference behaviour; even sizes are the reference's.

Tools and tests can set up a situation with :meth:`~AbstractBoxPushingEnv.place`, and
save and restore the whole env state with :meth:`~AbstractBoxPushingEnv.snapshot` /
:meth:`~AbstractBoxPushingEnv.restore` (exhaustive searches of the optimum).
"""

from __future__ import annotations

import math

import numpy as np

from macmujoco.abstract.canvas import (
    BIG_BOX,
    GOAL,
    ROBOT_COLORS,
    SMALL_BOX,
    Canvas,
)
from macmujoco.domains.box_pushing.spec import (
    _B_BIG,
    _B_EMPTY,
    _B_MATE,
    _B_SMALL,
    _B_WALL,
    _LEFT,
    _PUSH,
    _RIGHT,
    _STAY,
    BIG_BOX_REWARD,
    EAST,
    FRONT_BITS,
    HIT_PENALTY,
    MACRO_ACTIONS,
    MACRO_HORIZON,
    NORTH,
    PRIMITIVE_ACTIONS,
    PRIMITIVE_HORIZON,
    SMALL_BOX_REWARD,
    SOUTH,
    TICK_REWARD,
    TURN_COST,
    WEST,
    layout,
)
from macmujoco.envs.base import MacroEnv
from macmujoco.status import Status

_S, _F, _R = Status.SUCCEEDED, Status.FAILED, Status.RUNNING
#: cell steps of the headings (0 north, 1 east, 2 south, 3 west)
_DX = (0, 1, 0, -1)
_DY = (1, 0, -1, 0)
_INF = float("inf")
_PRIMITIVE_OP = (_PUSH, _LEFT, _RIGHT, _STAY)


class AbstractBoxPushingEnv(MacroEnv):
    """Box Pushing grid world of the reference code (see the module docstring).

    Args:
        grid_size: N, the grid is N x N cells (4..30).
        actions: ``"macro"`` (8 macro-actions) or ``"primitive"`` (4 one-tick actions).
        horizon: episode length limit in ticks; default 100 (macro) or 50 (primitive).
        render_mode: ``None`` or ``"rgb_array"``.
    """

    env_id = "BoxPushing-v0"
    backend = "abstract"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4,
                "name": "box_pushing_abstract_v0"}

    def __init__(self, grid_size: int = 10, actions: str = "macro",
                 horizon: int | None = None, render_mode: str | None = None,
                 mask_running: bool = False) -> None:
        if horizon is None:
            horizon = PRIMITIVE_HORIZON if actions == "primitive" else MACRO_HORIZON
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         mask_running=mask_running)
        self.layout = layout(grid_size)
        self.grid_size = self.layout.grid_size
        self.waypoints = self.layout.waypoints()
        self.possible_agents = ["robot_0", "robot_1"]
        names = MACRO_ACTIONS if actions == "macro" else PRIMITIVE_ACTIONS
        self._setup([list(names), list(names)], [5, 5], 18)
        self._primitive = actions == "primitive"
        (s0x, _), (s1x, _) = self.layout.small_boxes
        bx = self.layout.big_box[0]
        # the x of the excluded cells (box x never change: boxes only move north)
        self._excluded_x = frozenset((s0x, s1x, bx, bx + 1))
        self._plan: dict[tuple[int, ...], tuple[int, int, int]] = {}
        self._world_reset(np.random.default_rng(0))

    # ------------------------------------------------------------- world state
    def _world_reset(self, rng: np.random.Generator) -> None:
        self._np_random = rng  # the dynamics are deterministic; kept for uniformity
        lay = self.layout
        self._rx = [r[0] for r in lay.robots]
        self._ry = [r[1] for r in lay.robots]
        self._rh = [r[2] for r in lay.robots]
        self._sx = [b[0] for b in lay.small_boxes]
        self._sy = [b[1] for b in lay.small_boxes]
        self._bx, self._by = lay.big_box
        self._last_wp = [-1, -1]
        self._latched = False

    def place(self, robot_0: tuple[int, int, int] | None = None,
              robot_1: tuple[int, int, int] | None = None,
              small_box_0: tuple[int, int] | None = None,
              small_box_1: tuple[int, int] | None = None,
              big_box_row: int | None = None,
              last_waypoints: tuple[int, int] | None = None) -> None:
        """Set up a situation (for tests and tools), after ``reset()``.

        ``robot_i`` = ``(x, y, heading)``; ``small_box_k`` = ``(x, y)`` (a box keeps its
        column in this domain, but any cell is accepted); ``big_box_row`` the big box's
        row; ``last_waypoints`` = the two robots' last-reached waypoints (0-3, or -1 for
        none). Observations are not refreshed: each robot sees the change at the end of
        its next macro-action.
        """
        for i, r in enumerate((robot_0, robot_1)):
            if r is not None:
                self._rx[i], self._ry[i], self._rh[i] = (int(v) for v in r)
                if not 0 <= self._rh[i] < 4:
                    raise ValueError(f"heading {self._rh[i]} must be 0 N, 1 E, 2 S or 3 W")
        for k, b in enumerate((small_box_0, small_box_1)):
            if b is not None:
                self._sx[k], self._sy[k] = (int(v) for v in b)
        self._excluded_x = frozenset((*self._sx, self._bx, self._bx + 1))
        self._plan.clear()
        if big_box_row is not None:
            self._by = int(big_box_row)
        if last_waypoints is not None:
            self._last_wp = [int(v) for v in last_waypoints]

    def snapshot(self) -> tuple:
        """Everything that determines the rest of the episode (world and running
        macro-actions), for :meth:`restore` (planning and search tools)."""
        return (tuple(self._rx), tuple(self._ry), tuple(self._rh), tuple(self._sx),
                tuple(self._sy), self._bx, self._by, tuple(self._last_wp), self._latched,
                *self._episode_state())

    def restore(self, snap: tuple) -> None:
        """Put the env back in the state a :meth:`snapshot` recorded."""
        rx, ry, rh, sx, sy, self._bx, self._by, wp, self._latched = snap[:9]
        self._rx, self._ry, self._rh = list(rx), list(ry), list(rh)
        self._sx, self._sy, self._last_wp = list(sx), list(sy), list(wp)
        excluded = frozenset((*self._sx, self._bx, self._bx + 1))
        if excluded != self._excluded_x:
            self._excluded_x = excluded
            self._plan.clear()
        self._restore_episode_state(snap[9:])

    def last_waypoint(self, i: int) -> int:
        """Index (0-3) of the waypoint robot ``i`` last reached by Move_to, -1 if none."""
        return self._last_wp[i]

    @property
    def pushing_big_box(self) -> bool:
        """Whether the joint big-box push has started (macro version: it then runs until
        the box is in the goal row)."""
        return self._latched

    def front(self, i: int) -> tuple[int, ...]:
        """Indices (SMALL ... TEAMMATE) of the values set in robot ``i``'s observation of
        the cell in front of it right now."""
        m = self._front_bits(i)
        return tuple(c for c in range(5) if (m >> c) & 1)

    def _front_bits(self, i: int) -> int:
        h = self._rh[i]
        fx, fy = self._rx[i] + _DX[h], self._ry[i] + _DY[h]
        n = self.grid_size
        sx, sy = self._sx, self._sy
        bits = 0
        if (sx[0] == fx and sy[0] == fy) or (sx[1] == fx and sy[1] == fy):
            bits = _B_SMALL
        if fy == self._by and (fx == self._bx or fx == self._bx + 1):
            bits |= _B_BIG
        if fx < 0 or fy < 0 or fx >= n or fy >= n:
            bits |= _B_WALL
        o = 1 - i
        if fx == self._rx[o] and fy == self._ry[o]:
            bits |= _B_MATE
        return bits or _B_EMPTY

    def _observe(self, i: int) -> np.ndarray:
        if self.tick == 0:  # the reference's reset observation
            return FRONT_BITS[_B_EMPTY]
        return FRONT_BITS[self._front_bits(i)]

    def _global_state(self) -> np.ndarray:
        n = float(self.grid_size)
        s = np.zeros(18, np.float32)
        for i in range(2):
            s[6 * i] = (self._rx[i] + 0.5) / n
            s[6 * i + 1] = (self._ry[i] + 0.5) / n
            s[6 * i + 2 + self._rh[i]] = 1.0
        s[12:18] = (
            (self._sx[0] + 0.5) / n, (self._sy[0] + 0.5) / n,
            (self._sx[1] + 0.5) / n, (self._sy[1] + 0.5) / n,
            (self._bx + 1.0) / n, (self._by + 0.5) / n,
        )
        return s

    def positions(self) -> dict[str, tuple[int, ...]]:
        """Integer cells (and headings) of everything, for tests and tools."""
        return {
            "robot_0": (self._rx[0], self._ry[0], self._rh[0]),
            "robot_1": (self._rx[1], self._ry[1], self._rh[1]),
            "small_box_0": (self._sx[0], self._sy[0]),
            "small_box_1": (self._sx[1], self._sy[1]),
            "big_box": (self._bx, self._by),
        }

    # ------------------------------------------------------------- navigation
    def greedy_step(self, x: int, y: int, h: int, k: int) -> tuple[int, int, int]:
        """One tick of Move_to waypoint ``k`` from cell (x, y) heading ``h`` when not on
        the waypoint: the new ``(x, y, heading)`` (the module docstring's planner)."""
        s0y = self._sy[0]
        key = (x, y, h, k, s0y)
        out = self._plan.get(key)
        if out is not None:
            return out
        tx, ty = self.waypoints[k]
        excluded = self._excluded_x
        cost = TURN_COST[h]
        best, bd = _INF, 0
        for d in range(4):
            mx, my = x + _DX[d], y + _DY[d]
            if my == s0y and mx in excluded:
                f = _INF
            else:
                dx, dy = float(tx - mx), float(ty - my)
                f = math.sqrt(dx * dx + dy * dy) + cost[d]
            if f < best:
                best, bd = f, d
        c = cost[bd]
        if c == 0.0:
            out = (x + _DX[bd], y + _DY[bd], h)
        elif c == 0.2:
            out = (x, y, (h + 1) & 3)
        else:
            out = (x, y, bd)
        if len(self._plan) > 65536:
            self._plan.clear()
        self._plan[key] = out
        return out

    # ------------------------------------------------------------------ step
    def _world_step(self, chosen: list[int | None]) -> float:
        cur = self._cur_mac
        rh = self._rh
        reward = TICK_REWARD
        if self._primitive:
            op0, op1 = _PRIMITIVE_OP[cur[0]], _PRIMITIVE_OP[cur[1]]
            rx, ry, by, bx = self._rx, self._ry, self._by, self._bx
            if (op0 == _PUSH and op1 == _PUSH and rh[0] == NORTH and rh[1] == NORTH
                    and ry[0] == by - 1 and ry[1] == by - 1
                    and ((rx[0] == bx and rx[1] == bx + 1)
                         or (rx[1] == bx and rx[0] == bx + 1))):
                ry[0] += 1
                ry[1] += 1
                self._by += 1
                for i in (0, 1):
                    self._report(i, _S, "pushed the big box together")
            else:
                reward += self._act(0, op0) + self._act(1, op1)
        else:
            if (not self._latched and chosen[0] == _PUSH and chosen[1] == _PUSH
                    and rh[0] == NORTH and rh[1] == NORTH):
                w0, w1 = self._last_wp
                if (w0 == 2 and w1 == 3) or (w0 == 3 and w1 == 2):
                    self._latched = True
            if self._latched:
                self._ry[0] += 1
                self._ry[1] += 1
                self._by += 1
                if self._by == self.grid_size - 1:
                    for i in (0, 1):
                        self._report(i, _S, "big box reached the goal")
                else:
                    for i in (0, 1):
                        self._report(i, _R, "pushing the big box together")
            else:
                reward += self._act(0, cur[0]) + self._act(1, cur[1])
        goal = self.grid_size - 1
        sy = self._sy
        if sy[0] == goal or sy[1] == goal or self._by == goal:
            self._terminated = True
            reward += (SMALL_BOX_REWARD * ((sy[0] == goal) + (sy[1] == goal))
                       + BIG_BOX_REWARD * (self._by == goal))
        return reward

    def _act(self, i: int, op: int) -> float:
        """Run one tick of operation ``op`` for robot ``i``; return its reward part."""
        if op == _PUSH:
            return self._forward(i) if self._primitive else self._push(i)
        if op == _STAY:
            self._report(i, _S, "stayed")
        elif op == _LEFT:
            self._rh[i] = (self._rh[i] + 3) & 3
            self._report(i, _S, "turned left")
        elif op == _RIGHT:
            self._rh[i] = (self._rh[i] + 1) & 3
            self._report(i, _S, "turned right")
        else:
            self._move_to(i, op)
        return 0.0

    def _move_to(self, i: int, k: int) -> None:
        tx, ty = self.waypoints[k]
        x, y, h = self._rx[i], self._ry[i], self._rh[i]
        if x == tx and y == ty:
            self._rh[i] = NORTH
            self._last_wp[i] = k
            self._report(i, _S, "at the waypoint, turned north")
            return
        x, y, h2 = self.greedy_step(x, y, h, k)
        self._rx[i], self._ry[i], self._rh[i] = x, y, h2
        if x == tx and y == ty and h2 == NORTH:
            self._last_wp[i] = k
            self._report(i, _S, "reached the waypoint")
        elif h2 == h:
            self._report(i, _R, "moving to the waypoint")
        else:
            self._report(i, _R, "turning towards the waypoint")

    def _at_last_cell(self, x: int, y: int, h: int) -> bool:
        last = self.grid_size - 1
        return ((h == NORTH and y == last) or (h == EAST and x == last)
                or (h == SOUTH and y == 0) or (h == WEST and x == 0))

    def _push(self, i: int) -> float:
        """One tick of the macro Push of robot ``i`` (the reference's order of checks)."""
        x, y, h = self._rx[i], self._ry[i], self._rh[i]
        if self._at_last_cell(x, y, h):
            self._report(i, _F, "hit the wall")
            return HIT_PENALTY
        dx, dy = _DX[h], _DY[h]
        x += dx
        y += dy
        reward = 0.0
        pushing = failed = done = False
        reason = ""
        sx, sy = self._sx, self._sy
        for k in (0, 1):
            if sx[k] == x and sy[k] == y:
                if h == NORTH:
                    pushing = True
                    sy[k] += 1
                    if sy[k] == self.grid_size - 1:
                        done, reason = True, "small box reached the goal"
                else:
                    x -= dx
                    y -= dy
                    failed, reason = True, "hit a small box from the side"
                    reward += HIT_PENALTY
        if y == self._by and (x == self._bx or x == self._bx + 1):
            x -= dx
            y -= dy
            failed, reason = True, "pushed the big box alone"
            reward += HIT_PENALTY
        self._rx[i], self._ry[i] = x, y
        if not pushing and self._at_last_cell(x, y, h):
            done = True
            reason = reason or "stopped at the last cell before the wall"
        if failed:
            self._report(i, _F, reason)
        elif done:
            self._report(i, _S, reason)
        else:
            self._report(i, _R, "pushing a small box" if pushing else "moving forward")
        return reward

    def _forward(self, i: int) -> float:
        """Primitive Move_forward of robot ``i`` (the reference's order of checks)."""
        x, y, h = self._rx[i], self._ry[i], self._rh[i]
        dx, dy = _DX[h], _DY[h]
        x += dx
        y += dy
        n = self.grid_size
        reward = 0.0
        reason = ""
        if x >= n or x < 0 or y >= n or y < 0:
            x -= dx
            y -= dy
            reward += HIT_PENALTY
            reason = "hit the wall"
        sx, sy = self._sx, self._sy
        for k in (0, 1):
            if sx[k] == x and sy[k] == y:
                if h == NORTH:
                    sy[k] += 1
                    reason = reason or "pushed a small box"
                else:
                    x -= dx
                    y -= dy
                    reward += HIT_PENALTY
                    reason = "hit a small box from the side"
        if y == self._by and (x == self._bx or x == self._bx + 1):
            x -= dx
            y -= dy
            reward += HIT_PENALTY
            reason = "pushed the big box alone"
        self._rx[i], self._ry[i] = x, y
        if reward:
            self._report(i, _F, reason)
        else:
            self._report(i, _S, reason or "moved forward")
        return reward

    # ---------------------------------------------------------------- render
    def _render_frame(self) -> np.ndarray:
        n = self.grid_size
        c = Canvas(n, n, max(12, 480 // n))
        c.rect(0, n - 1, n, n, GOAL)
        c.grid(n)
        for x, y in zip(self._sx, self._sy):
            c.rect(x + 0.15, y + 0.15, x + 0.85, y + 0.85, SMALL_BOX)
        c.rect(self._bx + 0.08, self._by + 0.08, self._bx + 1.92, self._by + 0.92, BIG_BOX)
        shared = self._rx[0] == self._rx[1] and self._ry[0] == self._ry[1]
        for i in range(2):
            heading = (np.pi / 2, 0.0, -np.pi / 2, np.pi)[self._rh[i]]
            # robots may share a cell: then robot 1 is drawn smaller, on top
            radius = 0.24 if shared and i == 1 else 0.38
            c.robot(self._rx[i] + 0.5, self._ry[i] + 0.5, heading, radius, ROBOT_COLORS[i])
        return c.img
