"""Scripted Warehouse Tool Delivery policy: a hand-written schedule that delivers all
three tools (reference returns, rollout videos).

It reads only the agents' macro-observations and ``infos`` (the reference's 13- and
4-value layouts of :mod:`macmujoco.abstract.warehouse`), so it runs on both backends.

* Fetch: the plan Search_Tool(0), Pass_to_T(1), Search_Tool(1), Pass_to_T(0),
  Search_Tool(2), Pass_to_T(last); a step of the plan is repeated until it succeeds, and
  a pass waits (Wait_T) while its TurtleBot is not beside the table (Fetch observation).
  ``last`` is TurtleBot 1, or the TurtleBot that holds tool 1 for tool 2 (below).
* TurtleBots: Go_to_WS while carrying a tool (choosing it again at the workshop waits
  to deliver), otherwise Get_Tool. One exception: the TurtleBot that receives tool 1
  *holds* it (Get_Tool again at the table) and takes tool 2 along when the other
  TurtleBot cannot be back at the table before the Fetch has found tool 2. The estimate
  uses trip times measured in the episode (the other TurtleBot's last drive from the
  table to the workshop, the Fetch's last search): it arrives at
  ``start of its Get_Tool + trip - 1`` and is seen a tick later, so it is late when
  that arrival is after the tick the Fetch is ready to pass tool 2. Carrying tool 1
  and 2 together costs one tick (tool 2 is taken the tick after tool 1, once the human
  advanced); a pass that has to wait for a TurtleBot costs the wait.

Abstract backend (``python -m eval.bench.optimal --backend abstract``):

* v = 0.6 m per tick: TurtleBot 1 delivers tool 0 at tick 18; TurtleBot 0 receives
  tool 1 at tick 19 and holds it (TurtleBot 1 would be back only at tick 27, the Fetch
  is ready at 26), gets tool 2 at tick 29 and delivers both at ticks 38 and 39: 40
  ticks, return 260 at gamma 1, the optimum: the Fetch's three searches and three
  passes end at tick 29 at the earliest, a trip from the table to the workshop takes 9
  ticks, and neither TurtleBot can make a second trip in time (see
  ``tests/test_abstract_warehouse.py::test_scripted_schedule_is_optimal``).
* v = 0.8: tool 0 at tick 16 (TurtleBot 1), tool 1 at 26 (TurtleBot 0), tool 2 at 36
  (TurtleBot 1, back at the table at tick 23): 37 ticks, return 263, the bound set by
  the human alone (tool 0 by tick 17, its steps of 18 ticks: the last tool at tick 36
  at the earliest).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from macmujoco.abstract.warehouse import (
    FETCH_OBS_BESIDE,
    GET_TOOL,
    GO_TO_WS,
    OBS_BASKET,
    PASS_0,
    PASS_1,
    SEARCH_0,
    SEARCH_1,
    SEARCH_2,
    SEARCH_TICKS,
    WAIT_T,
)
from macmujoco.policies import Policy

FETCH_PLAN = (SEARCH_0, PASS_1, SEARCH_1, PASS_0, SEARCH_2, PASS_1)
_LAST = len(FETCH_PLAN) - 1  # the pass of tool 2


class WarehouseScripted(Policy):
    """The schedule of the module docstring."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.agents = list(env.possible_agents)  # turtlebot_0, turtlebot_1, fetch
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._k = 0  # next step of FETCH_PLAN
        self._issued: int | None = None  # plan step the Fetch is running, if any
        self._t = 0  # ticks since the reset
        self._hold: int | None = None  # the TurtleBot holding tool 1 for tool 2
        self._decided = False
        self._trip = [None, None]  # last table -> workshop drive (ticks) per TurtleBot
        self._search = SEARCH_TICKS  # last measured Search_Tool duration
        self._tb_start = [0, 0]  # tick each TurtleBot's current macro-action started
        self._from_table = [False, False]  # its current Go_to_WS started at the table

    def _eta_table(self, b: int, infos: dict[str, dict]) -> int:
        """Tick TurtleBot b is expected at its table spot (if driving there or at the
        workshop)."""
        info = infos[self.agents[b]]
        trip = self._trip[b] or self._trip[1 - b] or 10
        if info["cur_mac"] == GET_TOOL and not info["mac_done"]:
            return self._tb_start[b] + trip - 1
        return self._t + trip - 1  # it starts back now (or after its delivery)

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        if all(infos[a]["cur_mac"] == -1 for a in self.agents):
            self.reset()  # a fresh episode
        t = self._t
        self._t += 1
        out = {}
        fetch = self.agents[2]
        finfo = infos[fetch]
        for i, a in enumerate(self.agents[:2]):
            info = infos[a]
            if info["mac_done"] and info["cur_mac"] == GO_TO_WS and self._from_table[i]:
                self._trip[i] = info["mac_ticks"]
        if finfo["mac_done"] and finfo["cur_mac"] >= SEARCH_0:
            self._search = finfo["mac_ticks"]
        for i, a in enumerate(self.agents[:2]):
            info = infos[a]
            basket = obs[a][OBS_BASKET]
            if (not self._decided and info["mac_done"] and info["cur_mac"] == GET_TOOL
                    and basket.tolist() == [0.0, 1.0, 0.0]):
                # received tool 1: hold it if the other TurtleBot is late for tool 2
                self._decided = True
                ready = t + (self._search if self._k <= FETCH_PLAN.index(SEARCH_2) else 0)
                if self._eta_table(1 - i, infos) > ready:
                    self._hold = i
            carrying = basket.any()
            if self._hold == i and not basket[2]:
                out[a] = GET_TOOL
            else:
                out[a] = GO_TO_WS if carrying else GET_TOOL
            if info["mac_done"]:
                self._tb_start[i] = t
                self._from_table[i] = out[a] == GO_TO_WS and info["cur_mac"] == GET_TOOL
        if self._issued is not None and finfo["mac_done"]:
            if finfo["mac_status"] == "succeeded":
                self._k = self._issued + 1
            self._issued = None
        if self._k >= len(FETCH_PLAN):
            out[fetch] = WAIT_T
            return out
        step = FETCH_PLAN[self._k]
        if self._k == _LAST and self._hold is not None:
            step = PASS_0 + self._hold
        if step in (PASS_0, PASS_1) and not obs[fetch][FETCH_OBS_BESIDE[step - PASS_0]]:
            out[fetch] = WAIT_T
        else:
            out[fetch] = step
            if finfo["mac_done"]:
                self._issued = self._k
        return out
