"""MuJoCo Capture Target: scene, target motion, actions, observations, capture, determinism."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from bitwise import bitwise_equal

import macmujoco
from eval.bench import capture_target_speed
from macmujoco.domains.capture_target.macros import SLOT_RADIUS, ChaseTarget, _nearest
from macmujoco.domains.capture_target.mujoco_env import TARGET_BLOCK, CaptureTargetEnv
from macmujoco.domains.capture_target.scene import CELL, PUCK_RADIUS, cell_centre
from macmujoco.errors import EpisodeOverError
from macmujoco.policies import make_policy
from macmujoco.status import describe_status

AGENTS = ("robot_0", "robot_1")
ROBOT_RADIUS = 0.178


@pytest.fixture(scope="module")
def macro4() -> CaptureTargetEnv:
    return macmujoco.make("CaptureTarget-v0", grid_size=4)


@pytest.fixture(scope="module")
def prim4() -> CaptureTargetEnv:
    return macmujoco.make("CaptureTarget-v0", grid_size=4, actions="primitive", noise=0.0)


def _both(a: int) -> dict[str, int]:
    return dict.fromkeys(AGENTS, a)


def _place(env: CaptureTargetEnv, robots: list[tuple[float, float, float]],
           target: tuple[int, int]) -> None:
    """Put the robots at (x m, y m, yaw rad) and the target on a cell, after a reset."""
    for r, pose in zip(env.robots, robots):
        r.set_pose(*pose)
    env._tcell = target
    env.target.place(*cell_centre(*target))
    env.sim.forward()


# ------------------------------------------------------------------ construction
def test_make_gives_the_mujoco_backend_with_the_abstract_spaces() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=5, actions="primitive")
    ref = macmujoco.make("CaptureTarget-v0", backend="abstract", grid_size=5,
                         actions="primitive")
    assert isinstance(env, CaptureTargetEnv) and env.backend == "mujoco"
    assert env.possible_agents == ref.possible_agents
    assert env.action_names == ref.action_names
    for a in AGENTS:
        assert env.observation_space(a) == ref.observation_space(a)
        assert env.action_space(a) == ref.action_space(a)
    assert env.state_space.shape == ref.state_space.shape == (6,)
    assert env.sim.bounds == (0.0, 0.0, 5 * CELL, 5 * CELL)


def test_start_cells_match_the_abstract_backend_and_are_distinct() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4)
    ref = macmujoco.make("CaptureTarget-v0", backend="abstract", grid_size=4)
    matched = redrawn = 0
    for seed in range(40):
        env.reset(seed=seed)
        ref.reset(seed=seed)
        assert len(set(env.positions().values())) == 3  # bodies cannot share a cell
        if len(set(ref.positions().values())) == 3:
            assert env.positions() == ref.positions()  # the same draw
            matched += 1
        else:
            redrawn += 1
        for name, (x, y, *_) in env.poses().items():  # on the cell centres
            assert (x, y) == pytest.approx(cell_centre(*env.positions()[name]), abs=1e-9)
    assert matched >= 30 and redrawn >= 1  # abstract starts coincide with p ~ 3/16


@pytest.mark.parametrize("kwargs, bad", [
    ({"grid_size": 3}, "grid_size=3"), ({"grid_size": 31}, "grid_size=31"),
    ({"grid_size": "4"}, "grid_size='4'"), ({"flicker": 1.5}, "flicker=1.5"),
    ({"noise": -0.1}, "noise=-0.1"), ({"capture_radius": 0.2}, "capture_radius=0.2"),
    ({"actions": "joint"}, "actions='joint'"), ({"camera": "top"}, "camera='top'"),
    ({"decision_tick": 0.25}, "decision_tick=0.25"), ({"horizon": 0}, "horizon=0"),
    ({"render_size": (0, 10)}, "width=0"), ({"render_size": 64}, "render_size=64"),
])
def test_bad_options_name_the_value(kwargs: dict, bad: str) -> None:
    with pytest.raises(ValueError, match=bad.replace("(", r"\(")):
        macmujoco.make("CaptureTarget-v0", **kwargs)


def test_unknown_option_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="grid"):
        macmujoco.make("CaptureTarget-v0", grid=4)


def test_bad_actions_and_stepping_after_the_end(macro4: CaptureTargetEnv) -> None:
    macro4.reset(seed=0)
    with pytest.raises(ValueError, match=r"action 2 for agent 'robot_0'.*\[0, 1\]"):
        macro4.step({"robot_0": 2, "robot_1": 0})
    with pytest.raises(KeyError, match="missing \\['robot_1'\\]"):
        macro4.step({"robot_0": 0})
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, horizon=2, flicker=1.0)
    env.reset(seed=0)
    env.step(_both(1))
    _, _, term, trunc, _ = env.step(_both(1))
    assert trunc["robot_0"] and not term["robot_0"] and env.agents == []
    with pytest.raises(EpisodeOverError):
        env.step(_both(1))


# ------------------------------------------------------------------ target
def test_target_moves_at_most_one_cell_per_tick_inside_the_walls() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, horizon=60, flicker=1.0)
    moves = 0
    for seed in (0, 1):
        env.reset(seed=seed)
        # park the robots in two corners so that walls, not robots, limit the target
        _place(env, [(0.25, 0.25, 0.0), (1.75, 0.25, 0.0)], env.positions()["target"])
        prev = env.positions()["target"]
        for _ in range(25):
            env.step(_both(1))  # Stay
            cell = env.positions()["target"]
            assert abs(cell[0] - prev[0]) + abs(cell[1] - prev[1]) <= 1
            assert 0 <= cell[0] < 4 and 0 <= cell[1] < 4
            x, y = env.target.position()  # settled on the cell centre by the tick end
            assert (x, y) == pytest.approx(cell_centre(*cell), abs=0.01)
            moves += cell != prev
            prev = cell
    assert 20 <= moves <= 45  # 4/5 of the draws move, minus those refused at walls/robots


def test_target_refuses_moves_through_robots() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, horizon=60, flicker=1.0)
    env.reset(seed=3)
    # target in the middle, one robot east and one north of it: it may only go W/S/stay
    _place(env, [(*cell_centre(2, 1), 0.0), (*cell_centre(1, 2), 0.0)], (1, 1))
    env.step(_both(1))
    assert env.positions()["target"] in {(1, 1), (0, 1), (1, 0)}
    for _ in range(30):
        env.step(_both(1))
        for d in env.distances():
            assert d >= ROBOT_RADIUS + PUCK_RADIUS - 0.005  # never driven into a robot
        tx, ty = env.target.position()
        for r in env.robots:
            x, y, _ = r.pose()
            assert math.hypot(x - tx, y - ty) >= TARGET_BLOCK - CELL / 2


# ------------------------------------------------------------------ primitive
def test_primitive_moves_refusals_and_stay(prim4: CaptureTargetEnv) -> None:
    prim4.reset(seed=0)
    _place(prim4, [(*cell_centre(1, 1), math.pi / 2), (*cell_centre(0, 3), 0.0)], (3, 3))
    _, _, _, _, infos = prim4.step({"robot_0": 0, "robot_1": 0})  # up / up into the wall
    assert prim4.positions()["robot_0"] == (1, 2)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded" and infos["robot_0"]["mac_done"]
    assert describe_status(infos["robot_1"]["mac_status"]) == "failed"
    assert "leave the arena" in prim4.reason("robot_1")
    x1, y1, _ = prim4.robots[1].pose()
    assert (x1, y1) == pytest.approx(cell_centre(0, 3), abs=0.01)  # it did not move
    before = prim4.robots[0].pose()
    _, _, _, _, infos = prim4.step({"robot_0": 4, "robot_1": 3})  # stay / right
    assert prim4.reason("robot_0") == "stayed"
    assert prim4.robots[0].pose()[:2] == pytest.approx(before[:2], abs=0.02)
    assert infos["robot_1"]["cur_mac"] == 3


@pytest.mark.parametrize("yaw_deg", [90, 30, 0, -90, -150, 180])
def test_a_one_cell_move_ends_in_the_goal_cell_whatever_the_heading(
        prim4: CaptureTargetEnv, yaw_deg: float) -> None:
    prim4.reset(seed=0)
    yaw = math.radians(yaw_deg)
    _place(prim4, [(*cell_centre(1, 1), yaw), (*cell_centre(3, 0), 0.0)], (3, 3))
    _, _, _, _, infos = prim4.step({"robot_0": 0, "robot_1": 4})  # up
    assert prim4.positions()["robot_0"] == (1, 2), prim4.reason("robot_0")
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    final_yaw = prim4.robots[0].pose()[2]
    if yaw_deg in (-90, -150):  # the cell lies behind: it backs up instead of turning round
        assert abs(math.remainder(final_yaw + math.pi / 2, 2 * math.pi)) < 0.5
    else:
        assert abs(math.remainder(final_yaw - math.pi / 2, 2 * math.pi)) < 0.5


def test_primitive_noise_slips_sideways() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=5, actions="primitive", noise=1.0)
    seen = set()
    for seed in range(6):
        env.reset(seed=seed)
        _place(env, [(*cell_centre(2, 2), math.pi / 2), (*cell_centre(0, 0), 0.0)], (4, 4))
        _, _, _, _, infos = env.step({"robot_0": 0, "robot_1": 4})  # up, always slips
        assert "slipped" in env.reason("robot_0")
        goal = env._move_goal[0]
        assert goal in {(1, 2), (3, 2)}  # left or right of (2, 2), never up
        seen.add(goal)
        assert "slipped" not in env.reason("robot_1")  # stay never slips
    assert seen == {(1, 2), (3, 2)}


# ------------------------------------------------------------------ macro
def test_move_to_target_fails_when_the_target_was_never_seen() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, flicker=1.0)
    obs, _ = env.reset(seed=0)
    assert all(list(o[2:]) == [-1.0, -1.0] for o in obs.values())
    _, _, _, _, infos = env.step(_both(0))
    for a in AGENTS:
        assert describe_status(infos[a]["mac_status"]) == "failed"
        assert env.reason(a) == "the target was never seen"


def test_move_to_target_runs_with_frozen_observations_until_it_reaches_the_cell() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=8, flicker=0.0, noise=0.0)
    obs, _ = env.reset(seed=2)
    _place(env, [(*cell_centre(0, 0), 0.0), (*cell_centre(7, 0), math.pi)], (4, 6))
    env._look()
    obs = {a: env._observe(i) for i, a in enumerate(AGENTS)}
    env._obs = [obs[a].copy() for a in AGENTS]
    first = {a: o.copy() for a, o in obs.items()}
    running_ticks = 0
    for _ in range(20):
        # flicker 0: each robot runs Move_to_Target and sees the target, so its goal in
        # the coming tick is the target cell of the latest look
        goals = [env.positions()["target"]] * 2
        obs, _, term, _, infos = env.step(_both(0))
        if term["robot_0"]:
            break
        for i, a in enumerate(AGENTS):
            if not infos[a]["mac_done"]:
                running_ticks += 1
                assert describe_status(infos[a]["mac_status"]) == "running"
                np.testing.assert_array_equal(obs[a], first[a])  # frozen
            else:
                assert describe_status(infos[a]["mac_status"]) == "succeeded", env.reason(a)
                gx, gy = cell_centre(*goals[i])
                x, y, _ = env.robots[i].pose()
                assert math.hypot(x - gx, y - gy) <= env.capture_radius + 1e-9
                first[a] = obs[a].copy()
    assert running_ticks >= 4  # 3+ m to drive: the macro-action lasts several ticks


@pytest.mark.parametrize("kind, scale, stay", [("macro", 6.0, 1), ("primitive", 2.5, 4)])
def test_observation_encoding_and_state(kind: str, scale: float, stay: int) -> None:
    """The abstract backend's encoding and the reference's scales: N (macro), (N-1)/2
    (primitive); -1, -1 when hidden."""
    env = macmujoco.make("CaptureTarget-v0", grid_size=6, flicker=0.5, actions=kind)
    ref = macmujoco.make("CaptureTarget-v0", backend="abstract", grid_size=6, actions=kind)
    assert env.obs_scale == ref.obs_scale == scale
    assert env.observation_space("robot_0") == ref.observation_space("robot_0")
    f = np.float32
    hidden = shown = 0
    for seed in range(3):
        obs, infos = env.reset(seed=seed)
        for _ in range(5):
            for a in AGENTS:
                if not infos[a]["mac_done"]:
                    continue
                o = obs[a]
                assert o.dtype == np.float32 and o.shape == (4,)
                assert env.observation_space(a).contains(o)
                rx, ry = env.positions()[a]
                assert o[:2].tolist() == [f(rx / scale), f(ry / scale)]
                if o[2] < 0:
                    hidden += 1
                    assert list(o[2:]) == [-1.0, -1.0]
                else:
                    shown += 1
                    tx, ty = env.positions()["target"]
                    assert o[2:].tolist() == [f(tx / scale), f(ty / scale)]
            s = env.state()
            cells = [v for k in ("robot_0", "robot_1", "target") for v in env.positions()[k]]
            assert s.tolist() == [f(c / scale) for c in cells]
            obs, _, term, trunc, infos = env.step(_both(stay))
            if term["robot_0"] or trunc["robot_0"]:
                break
    assert hidden >= 3 and shown >= 3


def test_goal_memory_updates_only_while_running_move_to_target() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=6, flicker=0.0, noise=0.0)
    env.reset(seed=0)
    _place(env, [(*cell_centre(0, 0), 0.0), (*cell_centre(5, 0), math.pi)], (3, 4))
    env._look()
    for _ in range(2):
        env.step(_both(1))  # Stay, seeing the target every tick
    assert env.last_seen(0) is None and env.last_seen(1) is None
    seen = env.positions()["target"]
    _, _, _, _, infos = env.step({"robot_0": 0, "robot_1": 1})
    assert env.last_seen(0) == seen and env.last_seen(1) is None
    assert describe_status(infos["robot_0"]["mac_status"]) == "running"


# ------------------------------------------------------------------ capture
def test_scripted_policy_captures_at_4x4_and_the_capture_rule_holds(
        macro4: CaptureTargetEnv) -> None:
    policy = make_policy("optimal", macro4)
    captured = 0
    for seed in range(6):
        obs, infos = macro4.reset(seed=seed)
        policy.reset(seed)
        while True:
            obs, rew, term, trunc, infos = macro4.step(policy.act(obs, infos))
            d0, d1 = macro4.distances()
            inside = d0 <= macro4.capture_radius and d1 <= macro4.capture_radius
            assert (rew["robot_0"] == 1.0) == inside == term["robot_0"]
            x0, y0, _ = macro4.robots[0].pose()
            x1, y1, _ = macro4.robots[1].pose()
            assert math.hypot(x0 - x1, y0 - y1) >= 2 * ROBOT_RADIUS - 0.01  # no overlap
            if term["robot_0"] or trunc["robot_0"]:
                break
        captured += macro4.captured
        if macro4.captured:
            assert macro4.episode_return == 1.0 and macro4.tick <= 60
    assert captured >= 5


def test_a_cornered_target_is_captured_from_the_free_side() -> None:
    # robot 1 holds the east side of a target in the south-west corner, which pins the
    # target there; robot 0 must take the only other slot (north) and not the diagonal
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, flicker=0.0, noise=0.0)
    env.reset(seed=0)
    _place(env, [(*cell_centre(3, 3), math.pi), (0.55, 0.25, math.pi)], (0, 0))
    env._look()
    for _ in range(15):
        _, rew, term, _, infos = env.step({"robot_0": 0, "robot_1": 1})
        assert env.positions()["target"] == (0, 0)  # pinned: every move is refused
        if term["robot_0"]:
            break
    assert env.captured and rew["robot_0"] == 1.0
    x, y, _ = env.robots[0].pose()
    assert x < 0.4 and y > 0.45  # north of the target, beside the wall


def test_one_robot_near_the_target_is_not_a_capture() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, flicker=1.0)
    env.reset(seed=0)
    _place(env, [(*cell_centre(2, 1), math.pi), (*cell_centre(0, 3), 0.0)], (1, 1))
    _, rew, term, _, _ = env.step(_both(1))
    assert rew["robot_0"] == 0.0 and not term["robot_0"] and not env.captured


# ------------------------------------------------------------------ determinism
def _rollout(env: CaptureTargetEnv, seed: int, ticks: int) -> list:
    rng = np.random.default_rng(seed + 100)
    out = []
    obs, infos = env.reset(seed=seed)
    out.append((obs, infos))
    for _ in range(ticks):
        act = {a: int(rng.integers(env.action_space(a).n)) for a in AGENTS}
        step = env.step(act)
        out.append((*step, env.sim.data.qpos.copy()))
        if env.episode_over:
            break
    return out



@pytest.mark.parametrize("actions", ["macro", "primitive"])
def test_same_seed_same_actions_bitwise_identical(actions: str) -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, actions=actions, flicker=0.3)
    a = _rollout(env, 5, 8)
    _rollout(env, 9, 5)  # something else in between
    b = _rollout(env, 5, 8)
    assert bitwise_equal(a, b)
    other = macmujoco.make("CaptureTarget-v0", grid_size=4, actions=actions)
    assert bitwise_equal(a, _rollout(other, 5, 8))  # a fresh env gives the same episode
    assert not bitwise_equal(a, _rollout(env, 6, 8))


# ------------------------------------------------------------------ render
def test_render_frames_show_the_scene() -> None:
    env = macmujoco.make("CaptureTarget-v0", grid_size=4, render_mode="rgb_array",
                         render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    red = (frame[..., 0] > 150) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    assert red.sum() > 5  # the target puck is visible from the overview camera
    env.step(_both(0))
    assert not np.array_equal(env.render(), frame)
    env.close()
    assert macmujoco.make("CaptureTarget-v0", grid_size=4).render() is None


def test_approach_slots_follow_the_goal_and_ties_keep_the_first(macro4: CaptureTargetEnv) -> None:
    """Move_to_Target's approach slots are recomputed when the goal moves (two in a
    corner, four in the middle), and the nearest slot is the first of equally near
    ones, as ``min`` picks it."""
    assert _nearest(((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)), 0.0, 0.0) == 0
    assert _nearest(((1.0, 0.0), (0.0, 1.0)), 0.1, 0.9) == 1
    env = macro4
    env.reset(seed=0)
    corner, middle = cell_centre(0, 0), cell_centre(1, 2)
    c = ChaseTarget(env.robots[0], corner, teammate=env.robots[1], puck=env.target.position,
                    arena=env.arena, reach=env.capture_radius, max_duration=5.0).start(env.sim)
    assert c._goal_slots == c._slots() and len(c._goal_slots) == 2
    c.retarget(middle)
    assert c._goal_slots == c._slots() and len(c._goal_slots) == 4
    assert all(abs(math.hypot(x - middle[0], y - middle[1]) - SLOT_RADIUS) < 1e-12
               for x, y in c._goal_slots)


# ------------------------------------------------------------------ benchmark
def test_speed_benchmark_reports_rates_and_an_identical_replay(tmp_path) -> None:
    out = tmp_path / "speed.json"
    assert capture_target_speed.main(["--grid-size", "4", "--ticks", "6", "--repeats", "1",
                                      "--actions", "macro", "--json", str(out)]) == 0
    (run,) = json.loads(out.read_text())["runs"]
    assert run["grid_size"] == 4 and run["ticks"] == 6
    assert run["replay_identical"] is True  # the replay is the same physics
    assert run["ticks_per_s"] > 0 and run["raw_ticks_per_s"] > 0
    assert run["mj_step_ratio"] == pytest.approx(run["raw_ticks_per_s"] / run["ticks_per_s"])
