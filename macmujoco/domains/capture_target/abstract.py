"""Capture Target on the paper's torus grid (the reference dynamics, ``backend="abstract"``).

This backend reproduces the authors' reference code rule for rule (DOMAINS.md, "The
reference rules, exactly"). An ``N x N`` grid (``N`` in 3..30) whose borders wrap
around (a torus); cells are integer ``(x, y)``, x to the east, y to the north.

Start: the two robots and the target each get an independent uniform cell (three
independent draws, so two or all three of them may coincide, as in the reference).

One tick:

1. each robot runs its action (robot 0 first, then robot 1; they do not interact):
   a primitive move goes one cell in the chosen direction, except that with
   probability ``noise`` (default 0.1) it slips sideways, to one of the two
   perpendicular neighbours (each ``noise / 2``); ``stay`` never slips. Macro-actions
   are described below;
2. capture check: if both robots now stand on the target's cell, reward +1, the
   episode terminates and **the target does not move**;
3. otherwise the target moves one cell up, down, left, right or stays, each with
   probability 1/5 (wrapping), and the capture is checked again (+1, terminal);
4. each robot takes a low-level observation: its own cell (always) and the target's
   cell, hidden independently per robot with probability ``flicker`` (default 0.3).

Actions. Primitive (``actions="primitive"``): 0 up, 1 down, 2 left, 3 right, 4 stay.
Macro (``actions="macro"``): 0 Move_to_Target, 1 Stay (one tick, no move).

Move_to_Target, one step per tick until it ends:

* goal memory: on every tick the robot runs Move_to_Target and its latest low-level
  observation (the one of step 4 of the previous tick, or of the reset) shows the
  target, the goal becomes that observed target cell. Ticks spent in Stay (or in a
  primitive action) never update it, even when the target is seen; it is kept for
  the whole episode. With no goal (the target never seen while running
  Move_to_Target), the macro-action ends at once: no move, status ``failed``;
* planner (:func:`greedy_moves`): among the five candidate cells, the four wrapped
  neighbours (up, down, left, right) and the current cell, keep those with the
  smallest straight-line distance to the goal measured on the *flat* grid (the
  wrapped candidate's coordinates, no wrap-around shortcut in the distance), and pick
  one of them uniformly at random. So a robot at x = 1 heading for x = N - 1 goes
  east the long way, while a robot at x = 0 heading for x = N - 1 (or N - 2) steps
  west across the border, because that wrapped neighbour is flat-closer;
* the chosen move then slips sideways with probability ``noise`` like a primitive
  move; the "stay" candidate (chosen only on the goal cell, where it is the unique
  minimum) never slips;
* it ends (succeeded) at the end of the tick in which the robot stands on the goal
  cell after the move, the slip included (as in the reference: a move that slips has
  not reached the goal, since a goal next to the robot is always the planner's unique
  choice, so the macro-action goes on); started on the goal cell it stays one tick
  (no slip) and ends.

Observation of a robot (float32, 4 values): its own cell, then the target's cell, each
coordinate divided by the scale of the reference: ``N`` for the macro version (values
in ``[0, (N-1)/N]``), ``(N - 1) / 2`` for the primitive version (values in ``[0, 2]``);
the target reads ``-1, -1`` when hidden in that tick ("unseen", the reference's
encoding, in both versions). :func:`obs_scale` gives the divisor; the observation space
is ``Box(-1, 1)`` (macro) or ``Box(-1, 2)`` (primitive). Macro-observations are the
observation of the tick the macro-action ended (frozen while it runs). Global state (6
values): both robots' and the target's cells, divided by the same scale as the
observations (never hidden). Horizon: 60 ticks.

Decisions where the reference is silent or where we deliberately differ:

* The hidden target reads ``-1, -1`` (the reference's flicker value), not a value off
  the grid in some other way: kept so that a policy trained on the reference encoding
  transfers.
* A running Move_to_Target whose robot takes part in a capture without standing on its
  goal cell (the goal is an older sighting, or the target stepped onto the robots)
  stays ``running`` in the final ``infos`` and its macro-observation stays frozen,
  as in the reference, which refreshes only the observations of finished
  macro-actions; the episode is over anyway. The primitive version and Stay always
  end, so their final observation is fresh.
* The reference decodes the goal from its normalised float observation
  (``x / N * N``), which for a few cells of large grids (e.g. N = 22, x = 15) is off by
  one rounding unit and then breaks an exact distance tie deterministically. We plan
  on the exact integer cell, so ties are always broken at random (the rule the
  reference intends; for N <= 21 both are identical).
* The reference draws the slip outcome even for the "stay" candidate (where every
  outcome is "stay"); we draw nothing there. Random numbers are consumed in a fixed
  order (at reset the start cells, then the two flicker draws; per tick: robot 0
  tie-break and slip, robot 1 tie-break and slip, the target's move, the two flicker
  draws; a tie-break only on a tie, a slip only for a move), so the same seed and
  actions give the same episode bitwise, but not the reference's random stream.
"""

from __future__ import annotations

import numpy as np

from macmujoco.abstract.canvas import GRID, RED, ROBOT_COLORS, Canvas
from macmujoco.abstract.uniforms import Uniforms
from macmujoco.checks import check_int_range, check_probability
from macmujoco.domains.capture_target.spec import (
    CAPTURE_REWARD,
    DX,
    DY,
    MACRO_ACTIONS,
    MAX_SIZE,
    MIN_SIZE,
    PRIMITIVE_ACTIONS,
    SIDEWAYS,
    STAY,
    UNSEEN,
    greedy_moves,
    obs_high,
    obs_scale,
)
from macmujoco.envs.base import MacroEnv
from macmujoco.status import Status

_S, _F, _R = Status.SUCCEEDED, Status.FAILED, Status.RUNNING


class AbstractCaptureTargetEnv(MacroEnv):
    """Capture Target of the paper (see the module docstring).

    Args:
        grid_size: N, the torus is N x N cells (3..30).
        actions: ``"macro"`` (Move_to_Target, Stay) or ``"primitive"`` (5 moves).
        horizon: episode length limit in ticks.
        flicker: probability that a robot does not see the target in a tick.
        noise: probability that a move slips sideways.
        render_mode: ``None`` or ``"rgb_array"``.
    """

    env_id = "CaptureTarget-v0"
    backend = "abstract"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4,
                "name": "capture_target_abstract_v0"}

    def __init__(self, grid_size: int = 10, actions: str = "macro", horizon: int = 60,
                 flicker: float = 0.3, noise: float = 0.1,
                 render_mode: str | None = None,
                 mask_running: bool = False) -> None:
        super().__init__(actions=actions, horizon=horizon, render_mode=render_mode,
                         mask_running=mask_running)
        self.grid_size = check_int_range("grid_size", grid_size, MIN_SIZE, MAX_SIZE)
        self.flicker = check_probability("flicker", flicker)
        self.noise = check_probability("noise", noise)
        self.possible_agents = ["robot_0", "robot_1"]
        names = MACRO_ACTIONS if actions == "macro" else PRIMITIVE_ACTIONS
        #: divisor of the observed coordinates (N macro, (N - 1) / 2 primitive)
        self.obs_scale = obs_scale(self.grid_size, actions)
        self._setup([list(names), list(names)], [4, 4], 6, obs_low=UNSEEN,
                    obs_high=obs_high(actions))
        self._primitive = actions == "primitive"
        self._obs_cache: dict[int, np.ndarray] = {}  # read-only observation arrays
        self._plans: dict[int, tuple[int, ...]] = {}  # (cell, goal) -> greedy_moves
        self._world_reset(np.random.default_rng(0))

    # ------------------------------------------------------------- world state
    def _world_reset(self, rng: np.random.Generator) -> None:
        self._np_random = rng
        n = self.grid_size
        cells = rng.integers(0, n * n, size=3).tolist()  # independent: may coincide
        self._u = Uniforms(rng)
        self._x = [c % n for c in cells]  # robot 0, robot 1, target
        self._y = [c // n for c in cells]
        self._seen = [False, False]  # target seen by robot i in the latest look
        self._last = [(-1, -1), (-1, -1)]  # Move_to_Target goal memory per robot
        self._look()

    def _look(self) -> None:
        """Each robot's low-level observation of the target (with flicker)."""
        f, u = self.flicker, self._u
        self._seen[0] = u.next() >= f
        self._seen[1] = u.next() >= f

    def _observe(self, i: int) -> np.ndarray:
        n = self.grid_size
        x, y = self._x, self._y
        key = ((x[i] * n + y[i]) * n + x[2]) * n + y[2] if self._seen[i] \
            else -1 - (x[i] * n + y[i])
        v = self._obs_cache.get(key)
        if v is None:
            s = self.obs_scale
            if self._seen[i]:
                v = np.array((x[i] / s, y[i] / s, x[2] / s, y[2] / s), np.float32)
            else:
                v = np.array((x[i] / s, y[i] / s, UNSEEN, UNSEEN), np.float32)
            v.flags.writeable = False
            if len(self._obs_cache) >= 200_000:
                self._obs_cache.clear()
            self._obs_cache[key] = v
        return v

    def _global_state(self) -> np.ndarray:
        s = self.obs_scale
        return np.array([v / s for xy in zip(self._x, self._y) for v in xy], np.float32)

    def positions(self) -> dict[str, tuple[int, int]]:
        """Integer cells of the robots and the target, for tests and tools."""
        return {name: (self._x[k], self._y[k])
                for k, name in enumerate(("robot_0", "robot_1", "target"))}

    def last_seen(self, i: int) -> tuple[int, int] | None:
        """Robot i's Move_to_Target goal memory: the target cell it last observed on a
        tick it ran Move_to_Target (None if there is none yet this episode)."""
        return None if self._last[i][0] < 0 else self._last[i]

    def sees_target(self, i: int) -> bool:
        """Whether robot i's latest low-level observation shows the target."""
        return self._seen[i]

    def place(self, robot_0: tuple[int, int] | None = None,
              robot_1: tuple[int, int] | None = None, target: tuple[int, int] | None = None,
              *, seen: tuple[bool, bool] | None = None,
              goals: tuple[tuple[int, int] | None, tuple[int, int] | None] | None = None
              ) -> dict[str, np.ndarray]:
        """Test-only hook (for constructed situations): after ``reset``, put the robots
        and/or the target on the given cells, optionally set whether each robot's latest
        look shows the target (``seen``) and each robot's Move_to_Target goal memory
        (``goals``, a cell or None). The macro-observations of the agents that are ready
        are refreshed and returned (running ones stay frozen). Not part of the MacDec-POMDP:
        learners and policies never call it."""
        if self._over:
            raise RuntimeError("place() needs a running episode; call reset() first")
        n = self.grid_size
        for k, cell in enumerate((robot_0, robot_1, target)):
            if cell is None:
                continue
            cx, cy = (check_int_range("cell x", cell[0], 0, n - 1),
                      check_int_range("cell y", cell[1], 0, n - 1))
            self._x[k], self._y[k] = cx, cy
        if seen is not None:
            self._seen = [bool(seen[0]), bool(seen[1])]
        if goals is not None:
            self._last = [(-1, -1) if g is None else
                          (check_int_range("goal x", g[0], 0, n - 1),
                           check_int_range("goal y", g[1], 0, n - 1)) for g in goals]
        ready = self.ready()
        for i in (0, 1):
            if ready[i]:
                self._obs[i] = self._observe(i)
        return dict(zip(self.possible_agents, self._obs))

    # ------------------------------------------------------------------ step
    def _move(self, k: int, d: int) -> None:
        """Move robot k one cell in direction d, with the sideways slip."""
        if d != STAY:
            u = self._u.next()
            if u < self.noise:
                d = SIDEWAYS[d][0 if u < 0.5 * self.noise else 1]
            n = self.grid_size
            self._x[k] = (self._x[k] + DX[d]) % n
            self._y[k] = (self._y[k] + DY[d]) % n

    def _captured(self) -> bool:
        x, y = self._x, self._y
        return x[0] == x[1] == x[2] and y[0] == y[1] == y[2]

    def _world_step(self, chosen: list[int | None]) -> float:
        cur, report = self._cur_mac, self._report
        for i in (0, 1):  # 1. the robots move
            a = cur[i]
            if self._primitive:
                self._move(i, a)
                report(i, _S, PRIMITIVE_ACTIONS[a])
            elif a == 1:
                report(i, _S, "stayed")
            else:
                self._move_to_target(i)
        reward = 0.0
        if self._captured():  # 2. captured before the target moves: it stays
            self._terminated = True
            reward = CAPTURE_REWARD
        else:  # 3. the target moves, then the capture is checked again
            d = int(self._u.next() * 5.0)
            if d != STAY:
                n = self.grid_size
                self._x[2] = (self._x[2] + DX[d]) % n
                self._y[2] = (self._y[2] + DY[d]) % n
                if self._captured():
                    self._terminated = True
                    reward = CAPTURE_REWARD
        self._look()  # 4. the low-level observations
        return reward

    def _move_to_target(self, i: int) -> None:
        x, y = self._x, self._y
        if self._seen[i]:
            # the target has not moved yet in this tick: it is on the cell robot i saw
            self._last[i] = (x[2], y[2])
        gx, gy = self._last[i]
        if gx < 0:
            self._report(i, _F, "the target was never seen")
            return
        n = self.grid_size
        key = ((x[i] * n + y[i]) * n + gx) * n + gy
        moves = self._plans.get(key)
        if moves is None:
            moves = self._plans[key] = greedy_moves(x[i], y[i], gx, gy, n)
        d = moves[0] if len(moves) == 1 else moves[int(self._u.next() * len(moves))]
        self._move(i, d)
        if x[i] == gx and y[i] == gy:
            self._report(i, _S, "reached the last seen target cell")
        else:
            self._report(i, _R, "moving to the last seen target cell")

    # ---------------------------------------------------------------- render
    def _render_frame(self) -> np.ndarray:
        n = self.grid_size
        c = Canvas(n, n, max(12, 480 // n))
        c.grid(n, GRID)
        for i in (0, 1):
            if self._last[i][0] >= 0:  # a ring on robot i's Move_to_Target goal
                lx, ly = self._last[i]
                c.disk(lx + 0.5, ly + 0.5, 0.22, ROBOT_COLORS[i])
                c.disk(lx + 0.5, ly + 0.5, 0.15, (255, 255, 255))
        tx, ty = self._x[2] + 0.5, self._y[2] + 0.5
        c.line(tx - 0.3, ty - 0.3, tx + 0.3, ty + 0.3, 0.12, RED)
        c.line(tx - 0.3, ty + 0.3, tx + 0.3, ty - 0.3, 0.12, RED)
        for i in (0, 1):
            off = -0.12 if i == 0 else 0.12  # robots sharing a cell stay visible
            c.disk(self._x[i] + 0.5 + off, self._y[i] + 0.5, 0.3, ROBOT_COLORS[i])
        return c.img
