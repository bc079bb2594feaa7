"""Warehouse Tool Delivery in MuJoCo: passes into baskets, the failed-pass penalty, the
frozen Fetch, the human's progress rule, observation encodings, determinism, the
scripted policy delivering every tool, and bad inputs."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import macmujoco
from macmujoco.domains.warehouse.human import HUMAN_STEP_TICKS
from macmujoco.domains.warehouse.mujoco_env import WarehouseEnv
from macmujoco.domains.warehouse.policies import WarehouseScripted
from macmujoco.domains.warehouse.scene import BENCH, BENCH_SLOTS, LANES, TABLE_SPOTS
from macmujoco.domains.warehouse.spec import (
    _FETCH_OBS,
    _TURTLEBOT_OBS,
    AT_TABLE,
    AT_WS,
    CARRIED_0,
    DELIVERED,
    GET_TOOL,
    GO_TO_TR,
    GO_TO_WS,
    IN_TRANSIT,
    NOT_FOUND,
    ON_TABLE,
    PASS_0,
    PASS_1,
    SEARCH_0,
    WAIT_T,
)
from macmujoco.domains.warehouse.turtlebot_macros import GetTool, RouteDrive, route
from macmujoco.status import describe_status

AGENTS = ("turtlebot_0", "turtlebot_1", "fetch")


@pytest.fixture(scope="module")
def env():
    e = WarehouseEnv()
    yield e
    e.close()


def _acts(tb0: int, tb1: int, fetch: int) -> dict[str, int]:
    return {"turtlebot_0": tb0, "turtlebot_1": tb1, "fetch": fetch}


def _run_until(env, actions, agent: str, max_ticks: int):
    """Step with ``actions`` until ``agent``'s macro-action ends; return the last step."""
    for _ in range(max_ticks):
        out = env.step(actions)
        if out[4][agent]["mac_done"]:
            return out
    raise AssertionError(f"{agent} did not finish within {max_ticks} ticks")


def test_search_then_pass_into_a_basket(env):
    obs, infos = env.reset(seed=0)
    # TurtleBot 1 drives to its table spot while the Fetch searches tool 0
    out = _run_until(env, _acts(GO_TO_TR, GET_TOOL, SEARCH_0), "fetch", 10)
    assert describe_status(out[4]["fetch"]["mac_status"]) == "succeeded", env.reason("fetch")
    assert env.snapshot()["table"] == [0]
    assert not env.at_storage(0)
    assert 0 in env.waiting_occupied()
    assert env.tool_locations()[0] == ON_TABLE
    for _ in range(6):  # until TurtleBot 1 waits beside the table
        if env.location(1) == AT_TABLE:
            break
        out = env.step(_acts(GO_TO_TR, GET_TOOL, WAIT_T))
    assert env.location(1) == AT_TABLE
    assert out[0]["fetch"][3] == 1.0  # the Fetch sees TurtleBot 1 beside the table
    ticks = 0
    reward = 0.0
    received = []  # TurtleBot 1's Get_Tool endings
    for _ in range(8):  # TurtleBot 1 is still running Get_Tool: its Go_to_WS waits
        obs, rew, term, trunc, infos = env.step(_acts(GO_TO_TR, GO_TO_WS, PASS_1))
        ticks += 1
        reward += rew["fetch"]
        if infos["turtlebot_1"]["mac_done"]:
            received.append((ticks, describe_status(infos["turtlebot_1"]["mac_status"]),
                             env.reason("turtlebot_1")))
        if infos["fetch"]["mac_done"]:
            break
    assert describe_status(infos["fetch"]["mac_status"]) == "succeeded", env.reason("fetch")
    assert reward == -ticks  # no penalty: a TurtleBot was beside the table
    assert 3 <= ticks <= 6
    # physics: the tool rests in the basket, and Get_Tool ended with it
    assert env.tool_in_basket(1, 0)
    assert env.carried(1) == [0]
    assert env.tool_locations()[0] == CARRIED_0 + 1
    # Get_Tool ended when the tool came to rest, at most a tick before the arm retreated
    assert len(received) == 1 and received[0][1:] == ("succeeded", "received a tool")
    assert received[0][0] >= ticks - 1
    assert obs["turtlebot_1"][8:11].tolist() == [1.0, 0.0, 0.0]
    assert env.snapshot()["table"] == []
    # the tool stays in the basket while the TurtleBot drives to the workshop
    _run_until(env, _acts(GO_TO_TR, GO_TO_WS, WAIT_T), "turtlebot_1", 15)
    assert env.location(1) == AT_WS
    assert 0 in env.carried(1) or env.human.received == 1


def test_failed_pass_penalty_and_the_tool_stays(env):
    env.reset(seed=0)
    # nobody waiting at the table (and nothing on it): -10 in the pass's last tick
    rewards = []
    for _ in range(4):
        obs, rew, term, trunc, infos = env.step(_acts(GO_TO_TR, GO_TO_TR, PASS_0))
        rewards.append(rew["fetch"])
    assert rewards == [-1.0, -1.0, -1.0, -11.0]
    assert infos["fetch"]["mac_done"] and describe_status(infos["fetch"]["mac_status"]) == "failed"
    assert env.reason("fetch") == "turtlebot_0 was not waiting at the table"
    assert infos["fetch"]["mac_ticks"] == 4
    # a found tool, but TurtleBot 0 is not waiting: penalty at the end, FAILED, tool stays
    env.reset(seed=0)
    _run_until(env, _acts(GO_TO_TR, GO_TO_TR, SEARCH_0), "fetch", 10)
    obs, rew, term, trunc, infos = env.step(_acts(GO_TO_TR, GO_TO_TR, PASS_0))
    assert rew["fetch"] == -1.0
    out = _run_until(env, _acts(GO_TO_TR, GO_TO_TR, PASS_0), "fetch", 5)
    assert out[1]["fetch"] == -11.0
    assert describe_status(out[4]["fetch"]["mac_status"]) == "failed"
    assert "turtlebot_0 was not waiting at the table" in env.reason("fetch")
    assert env.snapshot()["table"] == [0] and 0 in env.waiting_occupied()


def test_pass_from_an_empty_table_ends_the_waiting_get_tool(env):
    env.reset(seed=0)
    for _ in range(12):  # TurtleBot 1 drives to its table spot and waits there
        out = env.step(_acts(GO_TO_TR, GET_TOOL, WAIT_T))
        if env.location(1) == AT_TABLE:
            break
    assert env.location(1) == AT_TABLE and not out[4]["turtlebot_1"]["mac_done"]
    rewards, tb1 = [], []
    for _ in range(4):
        obs, rew, term, trunc, infos = env.step(_acts(GO_TO_TR, GET_TOOL, PASS_1))
        rewards.append(rew["fetch"])
        tb1.append(infos["turtlebot_1"]["mac_done"])
    assert rewards == [-1.0] * 4  # no penalty: it was waiting
    assert tb1 == [False] * 3 + [True]
    assert env.reason("fetch") == "no tool on the table"
    assert describe_status(infos["turtlebot_1"]["mac_status"]) == "failed"
    assert env.reason("turtlebot_1") == "the Fetch passed from an empty table"
    assert obs["turtlebot_1"].tolist() == [0, 0, 1, 0] + [0] * 9


def test_frozen_fetch_when_both_waiting_spots_are_taken(env):
    env.reset(seed=0)
    for k in (0, 1):
        out = _run_until(env, _acts(GO_TO_TR, GO_TO_TR, SEARCH_0 + k), "fetch", 10)
        assert describe_status(out[4]["fetch"]["mac_status"]) == "succeeded", env.reason("fetch")
    assert env.snapshot()["table"] == [0, 1]
    assert sorted(env.waiting_occupied()) == [0, 1]
    cmd0 = env.fetch.arm_command().copy()
    grip0 = env.fetch.grip_pose()[0]
    tool2 = env.tool_position(2)
    statuses = []
    for _ in range(6):
        obs, rew, term, trunc, infos = env.step(_acts(GO_TO_TR, GO_TO_TR, SEARCH_0 + 2))
        statuses.append(describe_status(infos["fetch"]["mac_status"]))
    assert statuses == ["running"] * 5 + ["failed"]
    assert env.reason("fetch") == "table full: frozen"
    assert np.array_equal(env.fetch.arm_command(), cmd0)  # frozen: no new arm command
    assert np.linalg.norm(env.fetch.grip_pose()[0] - grip0) < 0.02  # (servos settling)
    assert np.linalg.norm(env.tool_position(2) - tool2) < 1e-3
    assert env.at_storage(2) and env.tool_locations()[2] == NOT_FOUND
    # the Fetch's observation: two tools wait
    assert obs["fetch"][:2].tolist() == [0.0, 1.0]


def test_human_progress_rule(env):
    env.reset(seed=0)
    h = env.human
    for _ in range(HUMAN_STEP_TICKS + 7):  # time runs on, but no tool: no advance
        h.tick()
    assert (h.step, h.time, h.wants) == (0, HUMAN_STEP_TICKS + 7, 0)
    h.received = 1  # tool 0 received: advance at the next tick, then wait for tool 1
    assert not h.tick()
    assert (h.step, h.time, h.wants) == (1, 0, 1)
    h.received = 2  # early delivery: the step's 18 ticks still have to pass
    for _ in range(HUMAN_STEP_TICKS - 1):
        h.tick()
    assert h.step == 1 and h.wants == -1  # at most one tool ahead
    h.tick()
    assert (h.step, h.time) == (2, 0)
    h.received = 3
    assert h.tick()  # all tools received: solved
    env.reset(seed=0)
    assert (env.human.step, env.human.time, env.human.received) == (0, 0, 0)


def test_observation_encodings_match_the_abstract_semantics(env):
    obs, infos = env.reset(seed=0)
    # both TurtleBots start in the tool room, in transit (no spot), carrying nothing
    for i in (0, 1):
        assert obs[AGENTS[i]] is _TURTLEBOT_OBS[(IN_TRANSIT * 7 + 4 + 0) * 8 + 0]
    assert obs["fetch"] is _FETCH_OBS[0, False, False]
    s = env.state()
    assert s.shape == (25,) and s.dtype == np.float32
    assert s[0:4] == pytest.approx([3.0 / 7, 1.5 / 5, 3.0 / 7, 2.5 / 5], abs=1e-3)
    for k in range(3):
        assert s[4 + 5 * k + NOT_FOUND] == 1.0 and s[4 + 5 * k:9 + 5 * k].sum() == 1.0
    assert s[19] == 1.0 and s[23] == 0.0 and s[24] == 0.0
    # TurtleBot 1 at the workshop sees the human's step; TurtleBot 0 at its table spot
    # in the tool room sees the table (empty) and is seen by the Fetch
    out = None
    for _ in range(20):
        out = env.step(_acts(GET_TOOL, GO_TO_WS, WAIT_T))
        if out[4]["turtlebot_1"]["mac_done"]:
            break
    assert describe_status(out[4]["turtlebot_1"]["mac_status"]) == "succeeded"
    assert out[0]["turtlebot_1"] is _TURTLEBOT_OBS[(AT_WS * 7 + 0) * 8 + 0]
    for _ in range(10):
        if env.location(0) == AT_TABLE:
            break
        out = env.step(_acts(GET_TOOL, GO_TO_WS, WAIT_T))
    out = env.step(_acts(GET_TOOL, GO_TO_WS, WAIT_T))
    assert env.location(0) == AT_TABLE
    assert out[0]["fetch"] is _FETCH_OBS[0, True, False]
    # frozen while Get_Tool runs: TurtleBot 0's observation is still the start one
    assert out[0]["turtlebot_0"] is _TURTLEBOT_OBS[(IN_TRANSIT * 7 + 4) * 8 + 0]
    assert env._observe(0) is _TURTLEBOT_OBS[(AT_TABLE * 7 + 4) * 8 + 0]
    for o in out[0].values():
        assert not o.flags.writeable


def test_same_seed_same_actions_is_bitwise_identical():
    def run() -> list:
        e = macmujoco.make("WarehouseToolDelivery-v0", horizon=14)
        rng = np.random.default_rng(5)
        obs, infos = e.reset(seed=3)
        rec = []
        while e.agents:
            acts = {a: int(rng.integers(e.action_space(a).n)) for a in AGENTS}
            obs, rew, term, trunc, infos = e.step(acts)
            rec.append(([o.tobytes() for o in obs.values()], list(rew.values()),
                        [(i["cur_mac"], i["mac_status"], i["mac_reason"], e.reason(a),
                          i["mac_ticks"]) for a, i in infos.items()], e.state().tobytes(),
                        e.sim.data.qpos.tobytes()))
        e.close()
        return rec

    assert run() == run()


def _scripted_episode(speed: float) -> tuple[WarehouseEnv, float, list]:
    e = WarehouseEnv(turtlebot_speed=speed)
    policy = WarehouseScripted(e)
    obs, infos = e.reset(seed=0)
    total, trace = 0.0, []
    while e.agents:
        before = (e.human.step, e.human.received)
        obs, rew, term, trunc, infos = e.step(policy.act(obs, infos))
        total += rew["fetch"]
        trace.append((before, (e.human.step, e.human.time, e.human.received), rew["fetch"],
                      [e.location(i) for i in (0, 1)]))
    return e, total, trace


@pytest.mark.parametrize("speed", [0.6, 0.8])
def test_scripted_policy_delivers_every_tool(speed):
    e, total, trace = _scripted_episode(speed)
    assert e.human.received == 3
    assert e.tick < 100 and e.tick == len(trace)
    assert total == pytest.approx(300.0 - e.tick - 10.0 * sum(
        1 for t in trace if t[2] in (-11.0, 89.0)))
    for (step0, rec0), (step1, time1, rec1), r, locs in trace:
        got = rec1 - rec0
        assert r in (-1.0 + 100.0 * got, -11.0 + 100.0 * got)
        if got:
            assert AT_WS in locs  # received from a TurtleBot at its workshop slot
        assert step1 - step0 in (0, 1)
        if step1 > step0:  # advanced: the step's time was up and its tool received
            assert rec1 > step0 and time1 == 0
    # the delivered tools were carried by the hand onto the bench (not teleported); the
    # episode ends when the last one is gripped, so let the hand finish putting it down
    assert e.human.phase != "idle"
    for _ in range(4):
        e.sim.run_tick([])
    assert e.human.phase == "idle" and not e.sim.data.eq_active[list(e.human._weld)].any()
    for k in range(3):
        p = e.tool_position(k)
        assert math.hypot(p[0] - BENCH_SLOTS[k][0], p[1] - BENCH_SLOTS[k][1]) < 0.06
        assert abs(p[2] - BENCH[4]) < 0.05
        assert e.tool_locations()[k] == DELIVERED
    e.close()


def test_routes_stay_on_the_robots_lanes():
    # TurtleBot 0 leaves its table spot straight up to its lane, then drives east on it
    pts = route(0, *TABLE_SPOTS[0], (6.0, LANES[0]))
    assert pts == [(TABLE_SPOTS[0][0], LANES[0]), (6.0, LANES[0])]
    # coming back it drives along its lane and then down to the table spot
    pts = route(0, 6.0, LANES[0], TABLE_SPOTS[0])
    assert pts == [(TABLE_SPOTS[0][0], LANES[0]), TABLE_SPOTS[0]]
    # TurtleBot 1's table spot lies on its lane: one straight leg
    assert route(1, 6.0, LANES[1], TABLE_SPOTS[1]) == [TABLE_SPOTS[1]]


@pytest.mark.parametrize("mate, other_yields, index, conflict", [
    ((TABLE_SPOTS[1][0] - 0.03, TABLE_SPOTS[1][1]), False, 0, False),  # parked next door
    ((TABLE_SPOTS[0][0], 3.3), False, 0, True),  # in the way down to the table spot
    ((TABLE_SPOTS[0][0], 3.3), True, 0, True),  # TurtleBot 0 always yields
    ((TABLE_SPOTS[0][0], 3.3), True, 1, False),  # TurtleBot 1 passes a yielding TurtleBot 0
    ((3.0, 1.0), False, 0, False),  # far away
])
def test_yield_rule(env, mate, other_yields, index, conflict):
    robot = env.turtlebots[index]
    drive = RouteDrive(robot, index, TABLE_SPOTS[0], teammate=lambda: (*mate, other_yields))
    x, y = TABLE_SPOTS[0][0], LANES[0]
    drive.points, drive.k = route(0, x, y, TABLE_SPOTS[0]), 0
    assert drive._conflict(x, y) is conflict


@pytest.mark.parametrize("bad", [0, -0.5, 1.5, "fast", True, float("nan")])
def test_bad_turtlebot_speed(bad):
    with pytest.raises(ValueError, match="turtlebot_speed"):
        WarehouseEnv(turtlebot_speed=bad)


def test_bad_options_and_actions(env):
    with pytest.raises(ValueError, match="camera"):
        WarehouseEnv(camera="side")
    with pytest.raises(ValueError, match="render_size"):
        WarehouseEnv(render_size=(640,))
    with pytest.raises(ValueError, match="arm_speed"):
        WarehouseEnv(arm_speed=0.0)
    with pytest.raises(ValueError, match="actions"):
        WarehouseEnv(actions="primitive")
    with pytest.raises(TypeError, match="grid_size"):
        macmujoco.make("WarehouseToolDelivery-v0", grid_size=4)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="fetch"):
        env.step(_acts(GO_TO_WS, GO_TO_WS, 6))
    with pytest.raises(ValueError, match="turtlebot_0"):
        env.step(_acts(3, GO_TO_WS, WAIT_T))
    with pytest.raises(KeyError, match="missing"):
        env.step({"turtlebot_0": 0, "fetch": 0})
    assert env.tick == 0  # nothing was stepped


def test_render_draws_the_progress_bar():
    e = WarehouseEnv(render_mode="rgb_array", render_size=(320, 240), overlay=True)
    e.reset(seed=0)
    frame = e.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    # the bar's white frame is drawn in the bottom-right corner
    corner = frame[200:240, 240:320]
    assert (corner == 255).all(axis=2).sum() > 50
    e.close()



def test_the_fetch_base_is_bolted_down_and_grasps_ignore_visual_parts(env):
    from macmujoco.controllers.arm import GraspObject
    from macmujoco.domains.warehouse.scene import FETCH_POSE

    env.reset(seed=0)
    f = env.fetch
    assert f.fixed and f.parked and f.brake < 0
    assert f.pose() == pytest.approx(FETCH_POSE) and f.speed() == 0.0
    with pytest.raises(ValueError, match="fixed base"):
        f.set_pose(1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="fixed base"):
        f.unpark()
    # the wrench's jaws are visual only: tilted, they may dip below the table top, but
    # the grasp depth comes from the bar that rests on it
    m = env.sim.model
    wrench = GraspObject(env.sim, "tool2")
    assert len(wrench.solid) == 1 and len(wrench.geoms) == 4
    assert all(m.geom_contype[g] == 0 for g in set(wrench.geoms.tolist()) - set(wrench.solid.tolist()))
    env.sim.set_free_pose("tool2", 0.5, 2.6, 0.0, z=0.7)  # in the air, level
    d = env.sim.data
    bar = int(wrench.solid[0])
    assert wrench.bottom() == pytest.approx(d.geom_xpos[bar, 2] - m.geom_size[bar, 2])


def test_turtlebot_waits_while_the_human_lifts_a_tool_out_of_its_basket():
    """The scripted policy, except that a TurtleBot is sent away (Go_to_TR) in the tick
    after the human gripped a tool in its basket, while the hand still lifts it out:
    before the hold rule this dragged the welded tool through the basket walls (a
    physics blow-up, mjWARN_BADQACC)."""
    env = macmujoco.make("WarehouseToolDelivery-v0")
    policy = WarehouseScripted(env)
    obs, infos = env.reset(seed=0)
    held: dict[int, list] = {0: [], 1: []}

    def count(sim):
        for i in (0, 1):
            c = env._ctrl[i]
            if isinstance(c, RouteDrive) and not c.done and env.human.lifting_from(i):
                held[i].append(env.turtlebots[i].pose()[:2])

    env.sim.control_hooks.append(count)
    away = None
    while env.agents:                    # runs to the end without a physics blow-up
        acts = policy.act(obs, infos)
        if away is not None:
            acts[AGENTS[away]] = GO_TO_TR
            away = None
        before = env.human.received
        obs, rew, term, trunc, infos = env.step(acts)
        if env.human.received > before:
            away = env.human.events[-1][1]
    assert env.human.received == 3
    i = max((0, 1), key=lambda k: len(held[k]))
    assert len(held[i]) >= 2             # the hold really happened: it stood still
    assert math.dist(held[i][0], held[i][-1]) < 0.03
    env.close()


def test_get_tool_times_out_10_ticks_after_its_arrival_tick(env):
    """As the reference: the arrival tick is the first of 11 ticks of waiting; chosen
    again at the spot it drives straight onto it and lasts 11 ticks."""
    env.reset(seed=0)
    acts = _acts(GET_TOOL, GO_TO_WS, WAIT_T)
    ticks, at_spot, infos = 0, None, None
    while infos is None or not infos["turtlebot_0"]["mac_done"]:
        obs, rew, term, trunc, infos = env.step(acts)
        ticks += 1
        if at_spot is None and isinstance(env._ctrl[0], GetTool) and env._ctrl[0].phase == "wait":
            at_spot = ticks
    assert describe_status(infos["turtlebot_0"]["mac_status"]) == "timed_out" and ticks == at_spot + 10
    out = _run_until(env, acts, "turtlebot_0", 20)
    assert out[4]["turtlebot_0"]["mac_ticks"] == 11
    assert describe_status(out[4]["turtlebot_0"]["mac_status"]) == "timed_out"
    assert env.location(0) == AT_TABLE


def _carry_watch(hand: str) -> dict:
    """The worst spin (rad/s) and turn in the grip (degrees) of a tool held by the hand
    over scripted episode 0, and the hand's worst lag behind its planned point (m)."""
    import mujoco

    env = macmujoco.make("WarehouseToolDelivery-v0", human_hand=hand)
    human, m = env.human, env.sim.model
    bodies = human._grip_body
    worst = {"spin": 0.0, "turn": 0.0, "lag": 0.0, "held": 0}
    v6, neg, rel, err = np.zeros(6), np.empty(4), np.empty(4), np.empty(4)

    def watch(sim):
        d = sim.data
        worst["lag"] = max(worst["lag"], float(np.linalg.norm(human._plan - human.hand_position())))
        k = human.tool
        if k < 0 or not d.eq_active[human._weld[k]]:
            return
        worst["held"] += 1
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, bodies[k], v6, 0)
        worst["spin"] = max(worst["spin"], float(np.linalg.norm(v6[:3])))
        mujoco.mju_negQuat(neg, d.xquat[human._hand_body])
        mujoco.mju_mulQuat(rel, neg, d.xquat[bodies[k]])
        mujoco.mju_negQuat(neg, m.eq_data[human._weld[k], 6:10])
        mujoco.mju_mulQuat(err, neg, rel)
        worst["turn"] = max(worst["turn"], math.degrees(2 * math.acos(min(1.0, abs(err[0])))))

    env.sim.control_hooks.insert(0, watch)  # before the human plans the next period
    policy = WarehouseScripted(env)
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, _, _, _, infos = env.step(policy.act(obs, infos))
    for _ in range(4):  # the last tool is put down after the episode's end
        env.sim.run_tick([])
    assert env.human.received == 3 and worst["held"] > 20, worst
    assert env.human.phase == "idle"
    env.close()
    return worst


def test_the_servo_hand_carries_a_tool_without_whipping_it_round():
    """human_hand="servo": the hand moves smoothly within each control period, so a tool
    it holds turns slower than 3 rad/s and stays within 10 degrees of its grip pose, and
    the hand tracks its planned point within 2 cm; the mocap hand (the default) jumps
    once per period and whips the tool round (measured, not assumed)."""
    servo, mocap = _carry_watch("servo"), _carry_watch("mocap")
    assert servo["spin"] < 3.0 and servo["turn"] < 10.0 and servo["lag"] < 0.02, servo
    assert mocap["spin"] > 2 * servo["spin"] and mocap["turn"] > 2 * servo["turn"], mocap


def test_the_servo_hand_keeps_the_scripted_reward_ticks():
    """The servo hand changes how the tools move, not when the human grips them."""
    ticks = {}
    for hand in ("mocap", "servo"):
        env = macmujoco.make("WarehouseToolDelivery-v0", human_hand=hand)
        policy = WarehouseScripted(env)
        obs, infos = env.reset(seed=0)
        rewards = []
        while env.agents:
            obs, r, _, _, infos = env.step(policy.act(obs, infos))
            rewards.append(r["fetch"])
        ticks[hand] = [t for t, v in enumerate(rewards) if v > 50]
        env.close()
    assert ticks["servo"] == ticks["mocap"] and len(ticks["mocap"]) == 3, ticks


def test_the_forearm_points_at_the_hand_after_every_control_period():
    """The forearm (visual only) is placed again only when the hand has moved; after
    every control period, and after a state is put back, it still points from the
    shoulder to the hand exactly as a fresh placement would put it."""
    env = macmujoco.make("WarehouseToolDelivery-v0", horizon=40)
    h, d = env.human, env.sim.data
    fore = h._fore_mocap
    seen = {"periods": 0, "resting": 0}
    last = [None]

    def check(_sim) -> None:
        hand = h.hand_position()
        z = -(hand - h.shoulder) / np.linalg.norm(hand - h.shoulder)
        quat = np.empty(4)
        mujoco.mju_quatZ2Vec(quat, z)
        assert np.array_equal(d.mocap_pos[fore], hand + 0.5 * z)
        assert np.array_equal(d.mocap_quat[fore], quat)
        seen["periods"] += 1
        seen["resting"] += last[0] is not None and np.array_equal(last[0], hand)
        last[0] = hand

    env.sim.control_hooks.append(check)
    policy = WarehouseScripted(env)
    obs, infos = env.reset(seed=0)
    saved = None
    while env.agents:
        if env.sim.tick == 12:
            saved = env.sim.get_state()
        obs, _, _, _, infos = env.step(policy.act(obs, infos))
    env.sim.set_state(saved)  # a state of another moment: the hand and forearm with it
    last[0] = None
    env.sim.step_control()
    env.close()
    assert seen["periods"] > 300 and seen["resting"] > 50, seen


def test_speed_benchmark_measures_each_human_hand(tmp_path):
    """``eval.bench.warehouse_speed --human-hand mocap servo``: one run per hand, each
    with its replay ending bitwise in the env's state, against issue 15's goals."""
    import json

    from eval.bench import warehouse_speed

    out = tmp_path / "speed.json"
    assert warehouse_speed.main(["--ticks", "3", "--repeats", "1", "--human-hand", "mocap",
                                 "servo", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["goals"] == {"ticks_per_s": 300.0, "mj_step_ratio": 1.2}
    assert [r["human_hand"] for r in res["runs"]] == ["mocap", "servo"]
    for r in res["runs"]:
        assert r["replay_identical"] is True and r["ticks"] == 3 and r["ticks_per_s"] > 0


def test_bad_human_hand():
    with pytest.raises(ValueError, match="human_hand='robot'.*mocap.*servo"):
        macmujoco.make("WarehouseToolDelivery-v0", human_hand="robot")


def test_random_episode_573_is_stable_with_the_servo_hand():
    """Random-policy seed 573 (contacts bench): a tool spun by the mocap hand hits the
    bench at 61 rad/s and the simulation becomes unstable at t = 138.46 s; with the servo
    hand the episode runs to its horizon with no instability."""
    import warnings

    from macmujoco.policies import make_policy
    from macmujoco.policies.episode import run_episode

    env = macmujoco.make("WarehouseToolDelivery-v0", human_hand="servo")
    unstable = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # the env warns on an unstable tick
        result = run_episode(env, make_policy("random", env), 573,
                             on_step=lambda _r, infos: unstable.extend(
                                 a for a, i in infos.items() if "unstable" in i))
    assert result.ticks == env.horizon and not unstable
    env.close()
