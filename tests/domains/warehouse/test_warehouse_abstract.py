"""The abstract Warehouse pins the reference rules of DOMAINS.md ("The reference rules,
exactly"), each from a constructed situation: rounded arrivals (a 4.8 m trip, the
rounding edge), Get_Tool's waiting time, Search_Tool and the frozen Fetch, Pass_to_T
(waiting at its start and end, -10 at its end, an empty table, a Get_Tool timing out
as it ends), FIFO passing, the hand-over and the human's step rule, the 13/4-value
observations, the scripted policy, rewards, horizon and rendering. The recorded
reference episodes themselves replay in ``test_reference_replay.py``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import macmujoco
from macmujoco.abstract.canvas import ROBOT_COLORS
from macmujoco.domains.warehouse.abstract import AbstractWarehouseEnv
from macmujoco.domains.warehouse.spec import (
    AT_TABLE,
    AT_TR,
    AT_WS,
    GET_TOOL,
    GO_TO_TR,
    GO_TO_WS,
    IN_TRANSIT,
    PASS_0,
    PASS_1,
    SEARCH_0,
    SEARCH_1,
    SEARCH_2,
    TABLE_SPOTS,
    TR,
    TURTLEBOT_STARTS,
    WAIT_T,
    WS,
    round_cm,
)
from macmujoco.policies import make_policy
from macmujoco.status import describe_status

TB0, TB1, FETCH = "turtlebot_0", "turtlebot_1", "fetch"
Z4 = [0.0] * 4


def make(**kw) -> AbstractWarehouseEnv:
    env = macmujoco.make("WarehouseToolDelivery-v0", backend="abstract", **kw)
    env.reset(seed=0)
    return env


def tick(env, tb0=GO_TO_TR, tb1=GO_TO_TR, fetch=WAIT_T):
    obs, rew, term, trunc, infos = env.step({TB0: tb0, TB1: tb1, FETCH: fetch})
    return obs, rew[FETCH], term[FETCH], trunc[FETCH], infos


def until_done(env, agent, **acts):
    """Send ``acts`` every tick until ``agent``'s macro-action ends; return ticks etc."""
    n, total = 0, 0.0
    while True:
        obs, r, term, trunc, infos = tick(env, **acts)
        n += 1
        total += r
        if infos[agent]["mac_done"] or term or trunc:
            return n, total, obs, infos


def ref_trip(a, b, v):
    """Ticks of a drive from a to b by the reference rule, computed on the distance
    alone (the straight line: the position is a - travelled along it)."""
    d, n = math.dist(a, b), 1
    while round_cm(d) >= v:
        d, n = d - v, n + 1
    return n


def test_layout_and_validation():
    env = make()
    assert env.horizon == 150 and env.turtlebot_speed == 0.6
    assert env.possible_agents == [TB0, TB1, FETCH]
    assert env.action_names[0] == ["Go_to_WS", "Go_to_TR", "Get_Tool"]
    assert env.action_names[2] == ["Wait_T", "Pass_to_T(0)", "Pass_to_T(1)",
                                   "Search_Tool(0)", "Search_Tool(1)", "Search_Tool(2)"]
    assert [env.observation_space(a).shape for a in env.possible_agents] == [(13,), (13,), (4,)]
    assert env.state().shape == (25,)
    assert WS == (6.0, 3.0) and TR == (2.5, 3.5) and TABLE_SPOTS == ((0.8, 3.0), (1.2, 3.0))
    assert env.snapshot()["turtlebots"] == [(3.0, 1.5), (3.0, 2.5)]
    for bad in (0, -0.6, 11, "0.6", None, True):
        with pytest.raises(ValueError, match="turtlebot_speed"):
            make(turtlebot_speed=bad)
    with pytest.raises(ValueError, match=r"actions='primitive'.*\['macro'\]"):
        make(actions="primitive")
    assert make(actions="macro").action_kind == "macro"


def test_rounding_is_numpy_style():
    # rint(100 d) / 100: halves go to the even cent, as np.round does
    assert round_cm(0.125) == 0.12 and round_cm(0.135) == 0.14
    assert round_cm(0.595) == float(np.round(0.595, 2))
    assert round_cm(0.6049) == 0.6 and round_cm(0.6051) == 0.61


@pytest.mark.parametrize("v, ticks", [(0.6, 9), (0.8, 7)])
def test_a_4_8_m_trip(v, ticks):
    # TurtleBot 1's table spot (1.2, 3.0) -> the workshop spot (6.0, 3.0): 4.8 m
    env = make(turtlebot_speed=v)
    until_done(env, TB1, tb1=GET_TOOL)  # arrives, waits, times out at its spot
    assert env.snapshot()["turtlebots"][1] == TABLE_SPOTS[1]
    done, xs = [], []
    for _ in range(ticks):
        obs, r, term, trunc, infos = tick(env, tb1=GO_TO_WS)
        done.append(infos[TB1]["mac_done"])
        xs.append(env.snapshot()["turtlebots"][1][0])
    # 4.8 / v - 1 moves of v, then one more move from exactly v (not < v: no snap) onto
    # the spot, then the snap from 0 m in the last tick
    assert done == [False] * (ticks - 1) + [True]
    assert xs == pytest.approx([1.2 + v * k for k in range(1, ticks)] + [6.0])
    assert env.snapshot()["locations"][1] == AT_WS
    assert env.snapshot()["turtlebots"][1] == WS
    assert infos[TB1]["mac_ticks"] == ticks and describe_status(infos[TB1]["mac_status"]) == "succeeded"


def test_the_rounding_edge_does_not_snap():
    # TurtleBot 1, start -> tool-room spot: 1.118 m. At v = 0.56 the first move leaves
    # 0.558 m, rounded 0.56, not strictly less than v: a second move, the snap third
    for v, ticks in ((0.56, 3), (0.57, 2), (0.55, 3), (0.6, 2)):
        env = make(turtlebot_speed=v)
        n, *_ = until_done(env, TB1, tb1=GO_TO_TR, tb0=GO_TO_TR)
        assert n == ticks == ref_trip(TURTLEBOT_STARTS[1], TR, v), v
        assert env.snapshot()["turtlebots"][1] == TR
    env = make(turtlebot_speed=0.56)
    tick(env)
    tick(env)
    x, y = env.snapshot()["turtlebots"][1]
    assert math.dist((x, y), TR) < 1e-9 and env.snapshot()["locations"][1] == IN_TRANSIT
    assert not env._mac_done[1]


@pytest.mark.parametrize("v", [0.6, 0.8, 0.35])
def test_travel_times_follow_the_speed(v):
    env = make(turtlebot_speed=v)
    n0, *_ = until_done(env, TB0, tb0=GO_TO_WS, tb1=GO_TO_TR)
    assert n0 == ref_trip(TURTLEBOT_STARTS[0], WS, v)
    assert env.snapshot()["turtlebots"][0] == WS and env.snapshot()["locations"][0] == AT_WS
    env = make(turtlebot_speed=v)
    n1, *_ = until_done(env, TB1, tb0=GO_TO_WS, tb1=GO_TO_TR)
    assert n1 == ref_trip(TURTLEBOT_STARTS[1], TR, v)
    assert env.snapshot()["locations"][1] == AT_TR
    # the position advances v metres per tick along the straight line (v / d_rounded of
    # the way: within 0.5 cm of v)
    env = make(turtlebot_speed=v)
    tick(env, tb0=GO_TO_WS)
    assert math.dist(env.snapshot()["turtlebots"][0], TURTLEBOT_STARTS[0]) == pytest.approx(
        v, abs=0.005)
    assert env.snapshot()["locations"][0] == IN_TRANSIT


def test_go_to_ws_again_lasts_one_tick():
    env = make()
    until_done(env, TB0, tb0=GO_TO_WS)
    n, *_, infos = until_done(env, TB0, tb0=GO_TO_WS)
    assert n == 1 and describe_status(infos[TB0]["mac_status"]) == "succeeded"


def test_get_tool_waits_from_its_arrival_tick():
    env = make()
    # TurtleBot 0 arrives at its spot in its 5th tick (tick 4), the first tick of
    # waiting; it times out on the 11th tick of waiting (tick 14)
    arrive = ref_trip(TURTLEBOT_STARTS[0], TABLE_SPOTS[0], 0.6)
    assert arrive == 5
    n, total, obs, infos = until_done(env, TB0, tb0=GET_TOOL)
    assert n == arrive + 10 and describe_status(infos[TB0]["mac_status"]) == "timed_out"
    assert total == -n and env.tick == 15
    assert env.snapshot()["locations"][0] == AT_TABLE
    # chosen while already at the spot: 11 ticks before it times out
    n, *_, infos = until_done(env, TB0, tb0=GET_TOOL)
    assert n == 11 and describe_status(infos[TB0]["mac_status"]) == "timed_out"


def test_search_takes_6_ticks_and_the_frozen_fetch():
    env = make()
    n, total, obs, infos = until_done(env, FETCH, fetch=SEARCH_2)
    assert n == 6 and describe_status(infos[FETCH]["mac_status"]) == "succeeded"
    assert env.snapshot()["table"] == [2] and total == -6
    assert obs[FETCH].tolist() == [1, 0, 0, 0]  # one tool ready
    n, *_, infos = until_done(env, FETCH, fetch=SEARCH_2)  # already found
    assert n == 6 and describe_status(infos[FETCH]["mac_status"]) == "failed"
    assert "already found" in env.reason(FETCH)
    until_done(env, FETCH, fetch=SEARCH_0)
    assert env.snapshot()["table"] == [2, 0]
    # both waiting spots are taken: frozen for 6 ticks, nothing is found
    ticks = []
    for _ in range(6):
        obs, r, term, trunc, infos = tick(env, fetch=SEARCH_1)
        ticks.append(infos[FETCH]["mac_done"])
    assert ticks == [False] * 5 + [True] and describe_status(infos[FETCH]["mac_status"]) == "failed"
    assert "frozen" in env.reason(FETCH)
    assert env.snapshot()["table"] == [2, 0] and not env.snapshot()["found"][1]
    assert obs[FETCH].tolist() == [0, 1, 0, 0]  # two tools ready


def script(env, plan):
    """Run ``plan``: a list of (ticks, tb0, tb1, fetch); return per tick (reward,
    mac_done of each agent) and the last infos and observations."""
    out, infos, obs = [], None, None
    for n, tb0, tb1, fetch in plan:
        for _ in range(n):
            obs, r, term, trunc, infos = tick(env, tb0=tb0, tb1=tb1, fetch=fetch)
            out.append((r, [int(infos[a]["mac_done"]) for a in (TB0, TB1, FETCH)]))
    return out, infos, obs


def test_pass_is_fifo_and_takes_4_ticks():
    env = make()
    # tools 1 then 0 found while the TurtleBots park at the tool-room spot (ticks 0-11)
    script(env, [(6, GO_TO_TR, GO_TO_TR, SEARCH_1), (6, GO_TO_TR, GO_TO_TR, SEARCH_0)])
    assert env.snapshot()["table"] == [1, 0]
    # both fetch: TurtleBot 0 arrives at tick 14, TurtleBot 1 at 14 (3 ticks each)
    script(env, [(3, GET_TOOL, GET_TOOL, WAIT_T)])
    assert env.snapshot()["locations"] == [AT_TABLE, AT_TABLE]
    steps, infos, obs = script(env, [(4, GET_TOOL, GET_TOOL, PASS_0)])
    assert [r for r, _ in steps] == [-1] * 4
    assert [d for _, d in steps] == [[0, 0, 0]] * 3 + [[1, 0, 1]]
    assert describe_status(infos[FETCH]["mac_status"]) == "succeeded" and infos[FETCH]["mac_ticks"] == 4
    assert env.snapshot()["carrying"] == [[1], []]  # the first found goes first
    assert describe_status(infos[TB0]["mac_status"]) == "succeeded"
    assert obs[TB0].tolist() == [0, 0, 1, 0] + Z4 + [0, 1, 0] + [1, 0]  # one tool left
    steps, infos, obs = script(env, [(4, GO_TO_TR, GET_TOOL, PASS_1)])
    assert [d[1:] for _, d in steps] == [[0, 0]] * 3 + [[1, 1]]
    assert env.snapshot()["carrying"] == [[1], [0]] and env.snapshot()["table"] == []
    assert obs[FETCH].tolist() == [0, 0, 0, 1]  # none ready, TurtleBot 1 beside


def _tool_0_found_tb0_at_tr(env):
    """Ticks 0-5: tool 0 found; TurtleBot 0 parks at the tool-room spot (tick 3)."""
    script(env, [(6, GO_TO_TR, GO_TO_TR, SEARCH_0)])
    assert env.snapshot()["table"] == [0] and env.snapshot()["locations"][0] == AT_TR


def test_pass_to_a_turtlebot_arriving_on_its_first_tick_succeeds():
    # Get_Tool from the tool-room spot (3 ticks to the table) started at tick 4 arrives
    # at tick 6, the pass's first tick: that counts as waiting
    env = make()
    script(env, [(4, GO_TO_TR, GO_TO_TR, SEARCH_0)])  # TurtleBot 0 at TR since tick 3
    steps, infos, obs = script(env, [(2, GET_TOOL, GO_TO_TR, SEARCH_0)])  # ticks 4, 5
    assert env.snapshot()["table"] == [0] and env.snapshot()["locations"][0] == IN_TRANSIT
    steps, infos, obs = script(env, [(4, GET_TOOL, GO_TO_TR, PASS_0)])  # ticks 6-9
    assert [r for r, _ in steps] == [-1] * 4
    assert [d[0] for _, d in steps] == [0, 0, 0, 1]
    assert describe_status(infos[FETCH]["mac_status"]) == "succeeded"
    assert env.snapshot()["carrying"][0] == [0] and env.snapshot()["table"] == []


def test_pass_to_a_turtlebot_arriving_during_the_pass_costs_10_at_its_end():
    env = make()
    _tool_0_found_tb0_at_tr(env)
    # the pass starts at tick 6 while TurtleBot 0 starts Get_Tool; it arrives at tick 8
    steps, infos, obs = script(env, [(4, GET_TOOL, GO_TO_TR, PASS_0)])  # ticks 6-9
    assert env.snapshot()["locations"][0] == AT_TABLE
    assert [r for r, _ in steps] == [-1, -1, -1, -11]  # -10 at the pass's end
    assert [d for _, d in steps] == [[0, 1, 0]] * 3 + [[0, 1, 1]]
    assert describe_status(infos[FETCH]["mac_status"]) == "failed"
    assert "not waiting" in env.reason(FETCH)
    assert env.snapshot()["table"] == [0] and env.snapshot()["carrying"][0] == []
    assert describe_status(infos[TB0]["mac_status"]) == "running"  # its Get_Tool goes on


def test_pass_with_nobody_waiting_and_to_the_other_turtlebot():
    # an empty table and nobody at the table: -10, at the end (tick 3), not the start
    env = make()
    steps, infos, _ = script(env, [(4, GO_TO_TR, GO_TO_TR, PASS_0)])
    assert [r for r, _ in steps] == [-1, -1, -1, -11]
    assert describe_status(infos[FETCH]["mac_status"]) == "failed"
    # TurtleBot 0 waits at the table, the pass targets TurtleBot 1: -10 (the target
    # counts, not "anybody beside the table")
    env = make()
    script(env, [(6, GET_TOOL, GO_TO_TR, SEARCH_0)])  # TurtleBot 0 waits since tick 4
    steps, infos, _ = script(env, [(4, GET_TOOL, GO_TO_TR, PASS_1)])  # ticks 6-9
    assert [r for r, _ in steps] == [-1, -1, -1, -11]
    assert "turtlebot_1" in env.reason(FETCH)
    assert env.snapshot()["table"] == [0]  # the tool stays


def test_pass_from_an_empty_table_ends_the_waiting_get_tool_with_nothing():
    env = make()
    # TurtleBot 0 waits at its spot from tick 4; a pass at ticks 5-8, nothing on the table
    script(env, [(5, GET_TOOL, GO_TO_TR, WAIT_T)])
    steps, infos, obs = script(env, [(4, GET_TOOL, GO_TO_TR, PASS_0)])
    assert [r for r, _ in steps] == [-1] * 4  # no penalty
    assert [d[0::2] for _, d in steps] == [[0, 0]] * 3 + [[1, 1]]
    assert describe_status(infos[FETCH]["mac_status"]) == "failed" and "no tool" in env.reason(FETCH)
    assert describe_status(infos[TB0]["mac_status"]) == "failed" and infos[TB0]["mac_ticks"] == 9
    assert obs[TB0].tolist() == [0, 0, 1, 0] + Z4 + [0, 0, 0] + [0, 0]


@pytest.mark.parametrize("start, ok", [(10, True), (11, False)])
def test_a_get_tool_timing_out_as_the_pass_ends_is_not_waiting(start, ok):
    env = make()
    # TurtleBot 0 waits from tick 4 and times out at tick 14; tool 0 found at tick 5
    script(env, [(6, GET_TOOL, GO_TO_TR, SEARCH_0), (start - 6, GET_TOOL, GO_TO_TR, WAIT_T)])
    steps, infos, obs = script(env, [(4, GET_TOOL, GO_TO_TR, PASS_0)])  # ends at start+3
    assert env.tick == start + 4
    assert [d[0::2] for _, d in steps] == [[0, 0]] * 3 + [[1, 1]]
    if ok:  # ends at tick 13: the tool, no penalty
        assert [r for r, _ in steps] == [-1] * 4
        assert describe_status(infos[TB0]["mac_status"]) == "succeeded" and env.snapshot()["carrying"][0] == [0]
    else:  # ends at tick 14, the Get_Tool's timeout tick: -10, the tool stays
        assert [r for r, _ in steps] == [-1, -1, -1, -11]
        assert describe_status(infos[TB0]["mac_status"]) == "timed_out"
        assert env.snapshot()["carrying"][0] == [] and env.snapshot()["table"] == [0]


def _load(env, tools, tb=0, fast_tb=GET_TOOL):
    """TurtleBot ``tb`` receives ``tools`` (in order) at the table; the other parks at
    the tool-room spot."""
    acts = {"tb0": GET_TOOL if tb == 0 else GO_TO_TR, "tb1": GET_TOOL if tb == 1 else GO_TO_TR}
    for k in tools:
        until_done(env, FETCH, fetch=SEARCH_0 + k, **acts)
        n, total, _, infos = until_done(env, FETCH, fetch=PASS_0 + tb, **acts)
        assert describe_status(infos[FETCH]["mac_status"]) == "succeeded", env.reason(FETCH)
    assert env.snapshot()["carrying"][tb] == list(tools)


def test_hand_over_in_the_arrival_tick_and_the_next_tool_a_tick_after_the_advance():
    env = make()
    _load(env, [0, 1])  # tick 19: TurtleBot 0 carries tools 0 and 1
    assert env.tick == 20
    n, total, obs, infos = until_done(env, TB0, tb0=GO_TO_WS)  # 5.2 m: 9 ticks
    # arrival at tick 28: the human, on step 0 (time up at tick 17), takes tool 0 and
    # advances in the same tick; tool 1 is not taken in that tick
    assert n == 9 and env.tick == 29 and total == -9 + 100
    assert env.snapshot()["delivered"] == 1 and env.snapshot()["human_step"] == 1
    assert env.snapshot()["carrying"][0] == [1]
    assert obs[TB0].tolist() == [1, 0, 0, 0] + [0, 1, 0, 0] + [0, 1, 0] + [0, 0]
    # Go_to_WS again (waiting at the workshop): tool 1 in the next tick
    n, total, obs, infos = until_done(env, TB0, tb0=GO_TO_WS)
    assert n == 1 and total == 99 and env.snapshot()["delivered"] == 2
    assert obs[TB0].tolist() == [1, 0, 0, 0] + [0, 1, 0, 0] + [0, 0, 0] + [0, 0]


def test_only_go_to_ws_hands_over():
    env = make()
    _load(env, [0, 1])
    until_done(env, TB0, tb0=GO_TO_WS)  # tick 28: tool 0 handed over, the human advances
    # from the workshop spot, Go_to_TR (or Get_Tool) drives off before the hand-over
    # check of its tick: tool 1 stays in the basket
    for a in (GO_TO_TR, GET_TOOL):
        e2 = make()
        _load(e2, [0, 1])
        until_done(e2, TB0, tb0=GO_TO_WS)
        obs, r, *_ = tick(e2, tb0=a)
        assert r == -1 and e2.snapshot()["carrying"][0] == [1]
        assert e2.snapshot()["locations"][0] == IN_TRANSIT
    obs, r, *_ = tick(env, tb0=GO_TO_WS)
    assert r == 99 and env.snapshot()["carrying"][0] == []


def test_human_advances_only_when_its_step_time_is_up():
    env = make(turtlebot_speed=2.0)
    _load(env, [0])  # TurtleBot 0 waits from tick 1; tool 0 passed at tick 9
    rewards = [tick(env, tb0=GO_TO_WS)[1] for _ in range(4)]  # 5.2 m at 2 m/tick: 3 ticks
    assert env.tick == 14 and rewards == [-1, -1, 99, -1]
    assert env.snapshot()["delivered"] == 1
    while env.tick < 17:
        tick(env, tb0=GO_TO_WS)
        assert env.snapshot()["human_step"] == 0  # its 18 ticks are not up yet
    tick(env, tb0=GO_TO_WS)  # tick 17, the 18th tick of step 0
    assert env.tick == 18 and env.snapshot()["human_step"] == 1
    assert env.snapshot()["human_time"] == 0


def test_next_tool_waits_for_the_human_step_and_the_last_one_ends_the_episode():
    env = make(turtlebot_speed=2.0)
    _load(env, [0, 1])  # tick 19
    until_done(env, TB0, tb0=GO_TO_WS)  # tick 22: tool 0 taken, the human advances
    assert env.snapshot()["delivered"] == 1 and env.snapshot()["human_step"] == 1
    until_done(env, TB0, tb0=GO_TO_WS)  # tick 23: tool 1 taken (early for step 1)
    assert env.tick == 24 and env.snapshot()["delivered"] == 2
    # back at the table at tick 26 while tool 2 is found (ticks 24-29), passed 30-33
    script(env, [(6, GET_TOOL, GO_TO_TR, SEARCH_2), (4, GET_TOOL, GO_TO_TR, PASS_0)])
    assert env.snapshot()["carrying"][0] == [2] and env.tick == 34
    terminal, obs, rewards = None, None, []
    while env.agents:
        obs, r, term, trunc, infos = tick(env, tb0=GO_TO_WS)  # at the workshop: tick 36
        rewards.append(r)
        if term:
            terminal = env.tick - 1
    # step 1 began at tick 22 and is up at tick 40, when the human advances to step 2:
    # tool 2 is taken in the next tick
    assert rewards == [-1] * 7 + [99]
    assert terminal == 41 and env.snapshot()["delivered"] == 3
    assert obs[TB0].tolist() == [1, 0, 0, 0] + [0, 0, 1, 0] + [0, 0, 0] + [0, 0]


def test_a_late_last_tool_shows_step_3_in_the_terminal_tick():
    env = make(turtlebot_speed=2.0)
    _load(env, [0, 1])
    until_done(env, TB0, tb0=GO_TO_WS)
    until_done(env, TB0, tb0=GO_TO_WS)  # tick 23, tool 1; step 2 begins at tick 40
    script(env, [(6, GET_TOOL, GO_TO_TR, SEARCH_2), (4, GET_TOOL, GO_TO_TR, PASS_0)])
    while env.tick < 57:
        tick(env, tb0=GO_TO_TR)
    assert env.snapshot()["human_step"] == 2
    n, total, obs, infos = until_done(env, TB0, tb0=GO_TO_WS)  # 3.54 m: 2 ticks
    # tool 2 at tick 58, step 2's 18th tick: the human advances to step 3 in the
    # terminal tick, and the TurtleBot at the workshop sees it
    assert env.tick == 59 and total == 98 and env.episode_over
    assert obs[TB0].tolist() == [1, 0, 0, 0] + [0, 0, 0, 1] + [0, 0, 0] + [0, 0]
    assert env.snapshot()["human_step"] == 3 and env.snapshot()["delivered"] == 3


def test_wrong_tool_is_not_taken():
    env = make()
    _load(env, [2])
    n, total, obs, infos = until_done(env, TB0, tb0=GO_TO_WS)
    assert total == -n and env.snapshot()["carrying"][0] == [2]
    for _ in range(20):
        _, r, *_ = tick(env, tb0=GO_TO_WS)
        assert r == -1
    assert env.snapshot()["delivered"] == 0


def test_observations():
    env = make()
    obs, infos = env.reset(seed=0)
    # at reset: in transit, the rest zeros; the Fetch: zeros
    assert obs[TB0].tolist() == [0, 0, 0, 1] + [0] * 9
    assert obs[FETCH].tolist() == Z4
    n, total, obs, infos = until_done(env, TB1, tb0=GET_TOOL, tb1=GO_TO_WS, fetch=SEARCH_0)
    # at the workshop: the human's step (0) seen, the tools ready hidden
    assert env.tick == 6 and env.snapshot()["table"] == [0]
    assert obs[TB1].tolist() == [1, 0, 0, 0] + [1, 0, 0, 0] + [0, 0, 0] + [0, 0]
    assert obs[FETCH].tolist() == [1, 0, 1, 0]  # one tool ready, TurtleBot 0 beside
    n, total, obs, infos = until_done(env, TB1, tb0=GET_TOOL, tb1=GO_TO_TR, fetch=SEARCH_1)
    # at the tool-room spot: the tools ready (one; the second comes at tick 11) seen
    assert env.tick == 12 and obs[TB1].tolist() == [0, 1, 0, 0] + Z4 + [0, 0, 0] + [0, 1]
    # at the table: TurtleBot 0's Get_Tool timed out at tick 14: two tools ready
    n, total, obs, infos = until_done(env, TB0, tb0=GET_TOOL, tb1=GO_TO_TR)
    assert env.tick == 15 and obs[TB0].tolist() == [0, 0, 1, 0] + Z4 + [0, 0, 0] + [0, 1]
    # the Fetch sees TurtleBots standing on their table spots, whatever they run
    obs, *_ = tick(env, tb0=GO_TO_WS)  # TurtleBot 0 leaves its spot in this tick
    assert obs[FETCH].tolist() == [0, 1, 0, 0]
    # frozen while a macro-action runs
    obs2, *_ = tick(env, tb0=GO_TO_WS)
    assert obs2[TB0] is obs[TB0]


@pytest.mark.parametrize("speed, ticks, delivered", [(0.6, 40, [18, 28, 39]),
                                                     (0.8, 37, [16, 26, 36])])
def test_scripted_schedule(speed, ticks, delivered):
    env = make(turtlebot_speed=speed)
    pol = make_policy("scripted", env)
    obs, infos = env.reset(seed=0)
    rewards = []
    while env.agents:
        obs, rew, term, trunc, infos = env.step(pol.act(obs, infos))
        rewards.append(rew[FETCH])
    assert term[FETCH] and env.snapshot()["delivered"] == 3
    assert len(rewards) == ticks and sum(rewards) == 300 - ticks  # no failed pass
    assert [t for t, r in enumerate(rewards) if r == 99.0] == delivered
    # 0.8: the human's bound (tool 0 by tick 17, 18-tick steps: the last at tick 36)
    # 0.6: the bound of the policy's module docstring (the last tool at tick 39)
    assert ticks == {0.6: 40, 0.8: 37}[speed]


def test_horizon_and_tick_reward():
    env = make(horizon=150)
    rewards = []
    while env.agents:
        _, r, term, trunc, _ = tick(env)
        rewards.append(r)
    assert len(rewards) == 150 and set(rewards) == {-1.0} and trunc and not term


def test_render():
    env = make(render_mode="rgb_array")
    pol = make_policy("scripted", env)
    obs, infos = env.reset(seed=0)
    for _ in range(12):
        obs, *_, infos = env.step(pol.act(obs, infos))
    img = env.render()
    assert img.shape == (400, 560, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {ROBOT_COLORS[0], ROBOT_COLORS[1], ROBOT_COLORS[2]} <= colours
    assert (230, 120, 20) in colours  # tool 0 carried by TurtleBot 1


def test_wait_t_and_repeated_go_to_tr_last_one_tick():
    env = make()
    obs, r, term, trunc, infos = tick(env, tb0=GO_TO_TR, fetch=WAIT_T)
    assert infos[FETCH]["mac_done"] and infos[FETCH]["mac_ticks"] == 1 and r == -1
    n, *_ = until_done(env, TB0, tb0=GO_TO_TR)
    assert n + 1 == ref_trip(TURTLEBOT_STARTS[0], TR, 0.6) == 4
    n, *_, infos = until_done(env, TB0, tb0=GO_TO_TR)
    assert n == 1 and env.snapshot()["locations"][0] == AT_TR


def test_state_and_determinism():
    a, b = make(), make()
    rng = np.random.default_rng(3)
    for _ in range(60):
        acts = {TB0: int(rng.integers(3)), TB1: int(rng.integers(3)), FETCH: int(rng.integers(6))}
        oa = a.step(acts)
        ob = b.step(acts)
        assert np.array_equal(a.state(), b.state())
        assert all(np.array_equal(oa[0][k], ob[0][k]) for k in oa[0])
    s = a.state()
    assert s.dtype == np.float32 and s[4:19].reshape(3, 5).sum(axis=1).tolist() == [1, 1, 1]
