"""Scripted Capture Target policies (the paper's reference behaviour).

* Macro-actions: always Move_to_Target. The macro-action itself follows the target:
  since it runs on every tick, its goal memory is refreshed at every sighting.
* Primitive actions: the same chase written with primitive moves, so that both versions
  behave alike (in distribution): each robot remembers the last target cell it observed
  (read from its observation with the primitive scale ``(N - 1) / 2``; ``-1, -1`` means
  unseen) and takes the reference planner's move towards it
  (:func:`~macmujoco.domains.capture_target.abstract.greedy_moves`: the neighbour or the current
  cell with the smallest flat-grid distance, ties broken at random by the policy's own
  generator, seeded by ``reset(seed)``); the abstract torus wraps the candidate cells,
  the walled MuJoCo arena does not. Stay while the target has not been seen yet.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from macmujoco.domains.capture_target.spec import STAY, greedy_moves, obs_scale
from macmujoco.envs.policy import Policy

MOVE_TO_TARGET = 0


class CaptureTargetOptimal(Policy):
    """Chase the last seen target (see the module docstring)."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.agents = list(env.possible_agents)
        self.primitive = env.action_kind == "primitive"
        self.n = int(env.grid_size)
        self.scale = obs_scale(self.n, env.action_kind)
        self.wrap = env.backend == "abstract"  # the physical arena has walls
        self.rng = np.random.default_rng(0)
        self._forget()

    def _forget(self) -> None:
        self._last: dict[str, tuple[int, int] | None] = dict.fromkeys(self.agents)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._forget()

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        if not self.primitive:
            return dict.fromkeys(self.agents, MOVE_TO_TARGET)
        if all(infos[a]["cur_mac"] == -1 for a in self.agents):
            self._forget()  # a fresh episode
        out = {}
        k = self.scale
        for a in self.agents:
            o = obs[a]
            if o[2] >= 0.0:
                self._last[a] = (int(round(float(o[2]) * k)), int(round(float(o[3]) * k)))
            goal = self._last[a]
            if goal is None:
                out[a] = STAY
                continue
            x, y = int(round(float(o[0]) * k)), int(round(float(o[1]) * k))
            moves = greedy_moves(x, y, goal[0], goal[1], self.n, wrap=self.wrap)
            out[a] = moves[0] if len(moves) == 1 else moves[int(self.rng.integers(len(moves)))]
        return out
