"""Numeric ``infos`` (issue 30): status and reason codes and their names, the ``ready``
flag, and ``mask_running`` (a running agent's ``action_mask`` allows only its running
action), pinned on constructed situations of every domain and both backends."""

from __future__ import annotations

import numpy as np
import pytest

import macmujoco
from macmujoco.domains.warehouse.spec import GET_TOOL, GO_TO_TR, SEARCH_0
from macmujoco.status import (
    REASON_NAMES,
    STATUS_NAMES,
    Status,
    describe,
    describe_reason,
    describe_status,
    reason_code,
)

M2S0, PUSH, STAY = 0, 4, 7  # Box Pushing macro-actions
EAST = 1


def _box(mask_running: bool = False, backend: str = "abstract", **kw):
    n = 6 if backend == "abstract" else 4
    env = macmujoco.make("BoxPushing-v0", backend=backend, grid_size=n,
                         mask_running=mask_running, **kw)
    env.reset(seed=0)
    return env


def test_status_codes_round_trip_and_are_stable():
    assert STATUS_NAMES == ("idle", "running", "succeeded", "failed", "timed_out")
    for s in Status:
        assert describe_status(s.code) == s.value and Status(STATUS_NAMES[s.code]) is s
        assert describe_status(np.int64(s.code)) == s.value
    assert REASON_NAMES[:5] == ("episode start", "running", "succeeded", "timed out", "failed")


@pytest.mark.parametrize("bad", [-1, 5, 2.5, "running", None])
def test_a_bad_status_code_names_the_allowed_codes(bad):
    with pytest.raises(ValueError, match=r"status code .*(0\.\.4|not an integer)"):
        describe_status(bad)


@pytest.mark.parametrize("status, text, name", [
    (Status.IDLE, "episode start", "episode start"),
    (Status.RUNNING, "pushing the big box together", "running"),
    (Status.SUCCEEDED, "small box 0 reached the goal", "succeeded"),
    (Status.TIMED_OUT, "still 0.21 m from the centre of cell (1, 2)", "timed out"),
    (Status.FAILED, "tipped over (tilt 41 deg)", "tipped over"),
    (Status.FAILED, "left the arena (x=3.1 m)", "left the arena"),
    (Status.FAILED, "lost grasp: tool_0 slipped 0.031 m in the gripper", "lost grasp"),
    (Status.FAILED, "simulation unstable: at tick 3", "simulation unstable"),
    (Status.FAILED, "blocked by teammate (stalled)", "blocked"),
    (Status.FAILED, "stalled: less than 0.02 m of progress", "blocked"),
    (Status.FAILED, "hit the wall", "hit an obstacle"),
    (Status.FAILED, "hit a small box from the side", "hit an obstacle"),
    (Status.FAILED, "pushed the big box alone (it moved)", "pushed the big box alone"),
    (Status.FAILED, "the target was never seen", "target never seen"),
    (Status.FAILED, "turtlebot_0 was not waiting at the table", "handover failed"),
    (Status.FAILED, "table full: frozen", "failed"),
])
def test_reason_classes(status, text, name):
    code = reason_code(status, text)
    assert describe_reason(code) == name and REASON_NAMES.index(name) == code


def test_reset_infos_are_numbers_and_every_agent_is_ready():
    env = _box()
    _, infos = env.reset(seed=0)
    for a, info in infos.items():
        assert info["ready"] is True and info["mac_done"] is True
        assert info["mac_status"] == Status.IDLE.code == 0 and info["mac_reason"] == 0
        assert describe(info)["mac_status"] == "idle"
        assert describe(info)["mac_reason"] == "episode start" == env.reason(a)
        assert env.status(a) is Status.IDLE
        for k, v in info.items():
            assert isinstance(v, (bool, int, np.ndarray)), (k, v)


def test_a_terminated_macro_action_has_its_code_name_and_words():
    env = _box()
    env.place(robot_0=(5, 2, EAST))  # on the last column, facing the east wall
    _, rew, *_, infos = env.step({"robot_0": PUSH, "robot_1": STAY})
    info = infos["robot_0"]
    assert info["mac_done"] and info["ready"]
    assert describe_status(info["mac_status"]) == "failed" and env.status("robot_0") is Status.FAILED
    assert describe_reason(info["mac_reason"]) == "hit an obstacle"
    assert env.reason("robot_0") == "hit the wall"
    assert describe(info) == {**info, "mac_status": "failed", "mac_reason": "hit an obstacle"}


@pytest.mark.parametrize("mask_running", [False, True])
def test_a_running_agents_mask_and_ready_flag(mask_running):
    env = _box(mask_running)
    _, _, _, _, infos = env.step({"robot_0": M2S0, "robot_1": STAY})  # M2S0 runs 4 ticks
    run, idle = infos["robot_0"], infos["robot_1"]
    assert describe_status(run["mac_status"]) == "running" and run["cur_mac"] == M2S0
    assert run["ready"] is False and idle["ready"] is True and env.ready() == [False, True]
    want = np.eye(8, dtype=np.int8)[M2S0] if mask_running else np.ones(8, np.int8)
    np.testing.assert_array_equal(run["action_mask"], want)
    np.testing.assert_array_equal(idle["action_mask"], np.ones(8, np.int8))
    assert not run["action_mask"].flags.writeable
    # a running agent still ignores what it is sent, masked or not
    _, _, _, _, infos = env.step({"robot_0": PUSH, "robot_1": STAY})
    assert infos["robot_0"]["cur_mac"] == M2S0
    while not infos["robot_0"]["mac_done"]:
        _, _, _, _, infos = env.step({"robot_0": M2S0, "robot_1": STAY})
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    np.testing.assert_array_equal(infos["robot_0"]["action_mask"], np.ones(8, np.int8))


def test_warehouse_masks_follow_each_agents_own_action_count():
    env = macmujoco.make("WarehouseToolDelivery-v0", backend="abstract", mask_running=True)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"turtlebot_0": GO_TO_TR, "turtlebot_1": GET_TOOL,
                                  "fetch": SEARCH_0})
    for a, act, n in (("turtlebot_0", GO_TO_TR, 3), ("turtlebot_1", GET_TOOL, 3),
                      ("fetch", SEARCH_0, 6)):
        assert not infos[a]["ready"]
        np.testing.assert_array_equal(infos[a]["action_mask"], np.eye(n, dtype=np.int8)[act])


def _masked_random_episode(env, seed: int) -> list:
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    rec = [(obs, infos)]
    while env.agents:
        acts = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"])))
                for a in env.possible_agents}
        out = env.step(acts)
        infos = out[4]
        rec.append(out)
    return rec


def _same(x, y) -> bool:
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)):
        return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))
    if isinstance(x, np.ndarray):
        return x.dtype == y.dtype and x.tobytes() == y.tobytes()
    return type(x) is type(y) and x == y


@pytest.mark.parametrize("env_id, opts", [
    ("BoxPushing-v0", {"grid_size": 6}),
    ("CaptureTarget-v0", {"grid_size": 6}),
    ("WarehouseToolDelivery-v0", {}),
])
def test_a_masked_random_policy_is_bitwise_reproducible(env_id, opts):
    runs = [_masked_random_episode(
        macmujoco.make(env_id, backend="abstract", mask_running=True, **opts), 11)
        for _ in range(2)]
    assert _same(runs[0], runs[1])


def test_mask_running_on_the_physics_backend():
    env = _box(True, backend="mujoco", horizon=3)
    _, _, _, _, infos = env.step({"robot_0": M2S0, "robot_1": STAY})
    assert describe_status(infos["robot_0"]["mac_status"]) == "running"
    np.testing.assert_array_equal(infos["robot_0"]["action_mask"],
                                  np.eye(8, dtype=np.int8)[M2S0])
    assert type(infos["robot_0"]["mac_reason"]) is int and env.reason("robot_0")
    env.close()


def test_mask_running_must_be_a_bool():
    with pytest.raises(ValueError, match="mask_running='yes' must be True or False"):
        macmujoco.make("BoxPushing-v0", backend="abstract", mask_running="yes")
