"""Scripted Warehouse Tool Delivery policy: a hand-written schedule that delivers all
three tools (reference returns, rollout videos).

It reads only the agents' macro-observations and ``infos`` (the reference's 13- and
4-value layouts of :mod:`macmujoco.domains.warehouse.abstract`), so it runs on both backends.

* Fetch: the plan Search_Tool(0), Pass_to_T(1), Search_Tool(1), Pass_to_T(0),
  Search_Tool(2), Pass_to_T(1); a step of the plan is repeated until it succeeds, and a
  pass waits (Wait_T) while its TurtleBot is not beside the table (Fetch observation).
* TurtleBots: Go_to_WS while carrying a tool (choosing it again at the workshop waits
  to deliver), otherwise Get_Tool.

Abstract backend (``python -m eval.bench.optimal --backend abstract``), both optimal:

* v = 0.6 m per tick: TurtleBot 1 delivers tool 0 at tick 18, TurtleBot 0 tool 1 at
  tick 28, TurtleBot 1 tool 2 at tick 39: 40 ticks, return 260 at gamma 1. (TurtleBot
  1's eighth step back from the workshop ends exactly on its table spot at tick 26, so
  the Fetch sees it beside the table then and its pass starts at tick 27, the snap
  tick, which counts as waiting.) No schedule is shorter: the Fetch's three searches
  and three passes end at tick 29 at the earliest and a trip from the table to the
  workshop takes 9 ticks, so a tool passed last arrives at tick 38 at the earliest;
  tool 0 must arrive by tick 19 (else the human's step 1 ends after tick 37), so its
  TurtleBot is back at the table at tick 27 at the earliest and any second tool it
  fetches arrives at tick 39 or later; the other TurtleBot then has to bring tools 1
  and 2, and whether on one trip (tool 2 the tick after tool 1) or two, tool 2
  arrives at tick 39 or later.
* v = 0.8: tool 0 at tick 16 (TurtleBot 1), tool 1 at 26 (TurtleBot 0), tool 2 at 36
  (TurtleBot 1): 37 ticks, return 263, the bound set by the human alone (steps of 18
  ticks: the last tool at tick 36 at the earliest).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from macmujoco.domains.warehouse.spec import (
    FETCH_OBS_BESIDE,
    GET_TOOL,
    GO_TO_WS,
    OBS_BASKET,
    PASS_0,
    PASS_1,
    SEARCH_0,
    SEARCH_1,
    SEARCH_2,
    WAIT_T,
)
from macmujoco.envs.policy import Policy
from macmujoco.status import Status

_SUCCEEDED = Status.SUCCEEDED.code

FETCH_PLAN = (SEARCH_0, PASS_1, SEARCH_1, PASS_0, SEARCH_2, PASS_1)


class WarehouseScripted(Policy):
    """The schedule of the module docstring."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.agents = list(env.possible_agents)  # turtlebot_0, turtlebot_1, fetch
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._k = 0  # next step of FETCH_PLAN
        self._issued: int | None = None  # plan step the Fetch is running, if any

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        if all(infos[a]["cur_mac"] == -1 for a in self.agents):
            self.reset()  # a fresh episode
        out = {}
        for a in self.agents[:2]:
            out[a] = GO_TO_WS if obs[a][OBS_BASKET].any() else GET_TOOL
        fetch = self.agents[2]
        info = infos[fetch]
        if self._issued is not None and info["mac_done"]:
            if info["mac_status"] == _SUCCEEDED:
                self._k = self._issued + 1
            self._issued = None
        if self._k >= len(FETCH_PLAN):
            out[fetch] = WAIT_T
            return out
        step = FETCH_PLAN[self._k]
        if step in (PASS_0, PASS_1) and not obs[fetch][FETCH_OBS_BESIDE[step - PASS_0]]:
            out[fetch] = WAIT_T
        else:
            out[fetch] = step
            if info["mac_done"]:
                self._issued = self._k
        return out
