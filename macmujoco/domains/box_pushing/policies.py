"""Scripted optimal Box Pushing policy (both robots push the big box together).

It reads only what every backend provides (``infos`` and the env's public
``action_kind``/``grid_size``), so it runs unchanged on ``backend="abstract"`` and
``backend="mujoco"``.

* Macro-actions: robot i runs its plan (:func:`macro_plan`), each macro-action again
  if it fails, until its last step has succeeded; the first robot done runs Stay until
  the teammate is done too; then both choose Push at the same tick (on the reference
  grid the joint push then carries the box to the goal row by itself). The plan is
  Move_to_big_box(i), or on the abstract backend, where it is faster,
  Move_to_small_box(i) then Move_to_big_box(i): the reference's greedy Move_to
  zig-zags (a turn per diagonal step) on a long diagonal trip, while going straight up
  to the small box's spot and then straight across to the big-box spot costs only
  three turns. That is faster from N = 12 up (11 instead of 13 ticks at N = 12, 29
  instead of 37 at N = 30) and equal at 8 and 10. Robots do not interact before the
  joint push on the reference grid (they pass through each other, and boxes move only
  when an episode is ending), so the per-robot fastest plans make the joint optimum:
  ``tests/domains/box_pushing/test_box_pushing_abstract.py`` checks the script against
  a breadth-first search over every penalty-free joint macro-action sequence at 4 x 4
  and 6 x 6, and per robot against a search over its own sequences up to 20 x 20.
  Ticks on the reference grid: 4 (N = 4), 6 (N = 6), 10 (N = 8), 13 (N = 10),
  16 (N = 12). On the MuJoCo backend Move_to drives shortest paths, so the plan is
  Move_to_big_box(i) alone.
* Primitive actions: an open-loop schedule computed from the start layout of
  DOMAINS.md: forward to the big-box spot's column, turn north, forward to the spot,
  Stay until the teammate's schedule reaches the same point, then Move_forward together
  until the box is in the goal row. Robots pass through each other on the reference
  grid, so nothing blocks it; each robot needs its Manhattan distance plus one turn, and
  the box one tick per row (checked by the same search at 4 x 4 and 6 x 6).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from macmujoco.domains.box_pushing.abstract import AbstractBoxPushingEnv
from macmujoco.domains.box_pushing.spec import EAST, NORTH, WEST, layout
from macmujoco.envs.policy import Policy
from macmujoco.status import Status

_SUCCEEDED = Status.SUCCEEDED.code

_MOVE_TO_SMALL = (0, 1)
_MOVE_TO_BIG = (2, 3)
_PUSH, _STAY = 4, 7
_P_FORWARD, _P_LEFT, _P_RIGHT, _P_STAY = 0, 1, 2, 3


def plan_ticks(grid_size: int, robot: int, plan: tuple[int, ...]) -> int:
    """Ticks robot ``robot`` needs for the macro-actions ``plan`` on the reference grid
    from the start layout (the teammate staying; robots do not interact there)."""
    env = AbstractBoxPushingEnv(grid_size=grid_size)
    env.reset(seed=0)
    agents = env.possible_agents
    ticks = 0
    for a in plan:
        acts = {agents[0]: _STAY, agents[1]: _STAY}
        acts[agents[robot]] = a
        while True:
            *_, infos = env.step(acts)
            ticks += 1
            if infos[agents[robot]]["mac_done"]:
                break
    return ticks


def macro_plan(grid_size: int, backend: str = "abstract") -> tuple[tuple[int, ...], ...]:
    """Per robot, the macro-actions that make big-box spot i its last-reached waypoint,
    facing north, fastest (see the module docstring)."""
    plans = []
    for i in (0, 1):
        direct = (_MOVE_TO_BIG[i],)
        if backend != "abstract":
            plans.append(direct)
            continue
        via = (_MOVE_TO_SMALL[i], _MOVE_TO_BIG[i])
        faster = plan_ticks(grid_size, i, via) < plan_ticks(grid_size, i, direct)
        plans.append(via if faster else direct)
    return tuple(plans)


def primitive_schedule(grid_size: int) -> list[tuple[int, int]]:
    """The joint primitive-action sequence (robot_0, robot_1) of the optimal script."""
    lay = layout(grid_size)
    waypoints = lay.waypoints()[2:]
    per_robot: list[list[int]] = []
    for (x, y, h), (tx, ty) in zip(lay.robots, waypoints):
        seq: list[int] = []
        if tx != x:
            want = EAST if tx > x else WEST
            seq += _turns(h, want)
            seq += [_P_FORWARD] * abs(tx - x)
            h = want
        seq += _turns(h, NORTH)
        seq += [_P_FORWARD] * (ty - y)
        per_robot.append(seq)
    length = max(len(s) for s in per_robot)
    for s in per_robot:
        s += [_P_STAY] * (length - len(s))
    pushes = grid_size - 1 - lay.big_box[1]
    for s in per_robot:
        s += [_P_FORWARD] * pushes
    return list(zip(*per_robot))


def _turns(h: int, want: int) -> list[int]:
    """Primitive turns from heading ``h`` to ``want`` (0 N, 1 E, 2 S, 3 W; right = +1)."""
    d = (want - h) % 4
    return {0: [], 1: [_P_RIGHT], 2: [_P_RIGHT, _P_RIGHT], 3: [_P_LEFT]}[d]


class BoxPushingOptimal(Policy):
    """Both robots to the big-box spots, the first to arrive waits, both push."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.agents = list(env.possible_agents)
        self.primitive = env.action_kind == "primitive"
        self._schedule = primitive_schedule(env.grid_size) if self.primitive else []
        self._plans = () if self.primitive else macro_plan(env.grid_size, env.backend)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._step = [0, 0]
        self._t = 0

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        if all(infos[a]["cur_mac"] == -1 for a in self.agents):
            self.reset()  # a fresh episode
        if self.primitive:
            joint = self._schedule[min(self._t, len(self._schedule) - 1)]
            self._t += 1
            return dict(zip(self.agents, joint))
        plans, step = self._plans, self._step
        for i, a in enumerate(self.agents):
            info = infos[a]
            if (step[i] < len(plans[i]) and info["mac_done"]
                    and info["cur_mac"] == plans[i][step[i]]
                    and info["mac_status"] == _SUCCEEDED):
                step[i] += 1
        arrived = [step[i] == len(plans[i]) for i in (0, 1)]
        out = {}
        for i, a in enumerate(self.agents):
            if not arrived[i]:
                out[a] = plans[i][step[i]]
            elif not all(arrived):
                out[a] = _STAY
            else:
                out[a] = _PUSH
        return out
