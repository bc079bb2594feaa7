"""The Warehouse Tool Delivery specification shared by both backends: agents' actions,
the room's layout (workshop, tool room, table spots), durations, rewards, the location
classes and the observation and state encodings.

The dynamics that use them are specified in :mod:`macmujoco.domains.warehouse.abstract`
(the reference) and :mod:`macmujoco.domains.warehouse.mujoco_env` (physics).
"""

from __future__ import annotations

import numpy as np

TURTLEBOT_ACTIONS = ("Go_to_WS", "Go_to_TR", "Get_Tool")
FETCH_ACTIONS = ("Wait_T", "Pass_to_T(0)", "Pass_to_T(1)",
                 "Search_Tool(0)", "Search_Tool(1)", "Search_Tool(2)")
GO_TO_WS, GO_TO_TR, GET_TOOL = range(3)
WAIT_T, PASS_0, PASS_1, SEARCH_0, SEARCH_1, SEARCH_2 = range(6)

ROOM = (7.0, 5.0)  # metres
TOOL_ROOM_X = 3.5  # tool room: x < 3.5 m; workshop: x >= 3.5 m
WS = (6.0, 3.0)
TR = (2.5, 3.5)
TABLE_SPOTS = ((0.8, 3.0), (1.2, 3.0))
TURTLEBOT_STARTS = ((3.0, 1.5), (3.0, 2.5))
FETCH_POSITION = (0.9, 1.8)
N_TOOLS = 3
TABLE_CAPACITY = 2
SEARCH_TICKS = 6
PASS_TICKS = 4
#: Get_Tool times out on the (GET_TOOL_WAIT + 1)-th tick of waiting (arrival tick included)
GET_TOOL_WAIT = 10
HUMAN_STEPS = 4
HUMAN_STEP_TICKS = 18
TICK_REWARD = -1.0
DELIVERY_REWARD = 100.0
FAILED_PASS_PENALTY = -10.0
#: TurtleBot location classes (the first four values of its observation)
AT_WS, AT_TR, AT_TABLE, IN_TRANSIT = range(4)
#: tool location classes (global state)
NOT_FOUND, ON_TABLE, CARRIED_0, CARRIED_1, DELIVERED = range(5)
#: observation sizes and layout (TurtleBot: station 0:4, human step 4:8, basket 8:11,
#: tools ready 11:13; Fetch: tools ready 0:2, beside the table 2:4)
TURTLEBOT_OBS_DIM, FETCH_OBS_DIM, STATE_DIM = 13, 4, 25
OBS_STEP = slice(4, 8)
OBS_BASKET = slice(8, 11)
OBS_READY = slice(11, 13)
FETCH_OBS_READY = slice(0, 2)
FETCH_OBS_BESIDE = (2, 3)



def _frozen(values) -> np.ndarray:
    v = np.asarray(values, np.float32)
    v.flags.writeable = False
    return v


def ready_code(n: int) -> tuple[float, float]:
    """The reference's "tools ready" pair for ``n`` tools waiting on the table."""
    return ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))[min(n, TABLE_CAPACITY)]


def _fetch_obs_table() -> dict[tuple[int, bool, bool], np.ndarray]:
    return {(n, b0, b1): _frozen([*ready_code(n), float(b0), float(b1)])
            for n in range(TABLE_CAPACITY + 1) for b0 in (False, True) for b1 in (False, True)}


_FETCH_OBS = _fetch_obs_table()


def _turtlebot_obs_table() -> tuple[np.ndarray, ...]:
    """All TurtleBot observations, indexed by ``(location * 7 + seen) * 8 + carried``
    (:func:`turtlebot_obs_index`): ``seen`` 0-3 is the human's step (at the workshop),
    4-6 four plus the number of tools on the table (elsewhere); ``carried`` a bit mask
    of the tools in the basket."""
    out = []
    for loc in range(4):
        for seen in range(7):
            for carried in range(8):
                v = [0.0] * TURTLEBOT_OBS_DIM
                v[loc] = 1.0
                if seen < HUMAN_STEPS:
                    v[4 + seen] = 1.0
                else:
                    v[11], v[12] = ready_code(seen - HUMAN_STEPS)
                for k in range(N_TOOLS):
                    if carried >> k & 1:
                        v[8 + k] = 1.0
                out.append(_frozen(v))
    return tuple(out)


_TURTLEBOT_OBS = _turtlebot_obs_table()


def turtlebot_obs_index(loc: int, human_step: int, n_ready: int, carried: int) -> int:
    """Index into the TurtleBot observation table: the human's step is seen only at the
    workshop (``loc == AT_WS``), the tools ready only elsewhere."""
    seen = human_step if loc == AT_WS else HUMAN_STEPS + min(n_ready, TABLE_CAPACITY)
    return (loc * 7 + seen) * 8 + carried


def round_cm(d: float) -> float:
    """``d`` rounded to 0.01 as NumPy rounds (``rint(100 d) / 100``), as the reference."""
    return round(d * 100.0) / 100.0
