"""Box Pushing in MuJoCo: physics of the big box, macro-actions, primitive moves,
observations, determinism, scripted optimal policy and bad inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bitwise import bitwise_equal

import macmujoco
from macmujoco.domains.box_pushing.grid import EAST, NORTH, SOUTH, WEST, yaw_of_heading
from macmujoco.domains.box_pushing.scene import build_scene, robot_thrust, scene_spec
from macmujoco.domains.box_pushing.spec import BIG, BOUNDARY, EMPTY, SMALL, TEAMMATE
from macmujoco.policies import make_policy
from macmujoco.status import describe_status

MOVE_SMALL0, MOVE_SMALL1, MOVE_BIG0, MOVE_BIG1, PUSH, LEFT, RIGHT, STAY = range(8)
P_FORWARD, P_LEFT, P_RIGHT, P_STAY = range(4)


def make(n: int = 6, **kw):
    return macmujoco.make("BoxPushing-v0", grid_size=n, **kw)


def place(env, i: int, cell: tuple[float, float], heading: int) -> None:
    """Teleport robot i to the centre of ``cell`` facing compass ``heading``."""
    x, y = env.grid.centre(*cell)
    env.sim.set_robot_pose(f"tb{i}", x, y, yaw_of_heading(heading))


def step(env, a0: int, a1: int):
    return env.step({"robot_0": a0, "robot_1": a1})


def run_until_done(env, agent: str, a0: int, a1: int, max_ticks: int = 40):
    """Step with (a0, a1) until ``agent``'s macro-action ends; return the last step."""
    total = 0.0
    for _ in range(max_ticks):
        out = step(env, a0, a1)
        total += out[1][agent]
        if out[4][agent]["mac_done"] or not env.agents:
            return out, total
    raise AssertionError(f"{agent}'s macro-action did not end in {max_ticks} ticks")


# ------------------------------------------------------------------- physics
def _pushing_scene(two: bool, touching: bool):
    spec = scene_spec(6)
    sim = build_scene(spec).build()
    g, (bx, by) = spec.grid, spec.layout.big_box
    box_y = g.centre(bx, by)[1]
    y = box_y - spec.big_box_size[1] / 2 - 0.18 if touching else g.centre(bx, by - 1)[1]
    sim.set_robot_pose("tb0", g.centre(bx, 0)[0], y, math.pi / 2)
    other = (g.centre(bx + 1, 0)[0], y) if two else g.centre(0, 0)
    sim.set_robot_pose("tb1", *other, math.pi / 2)
    return spec, sim


def _full_throttle(sim, robots, seconds: float) -> list[float]:
    """Command the top wheel speed (so the motors saturate at their torque limit)."""
    forces = []
    for _ in range(round(seconds / sim.control_period)):
        for r in robots:
            r.set_wheel_speeds(r.max_wheel_speed, r.max_wheel_speed)
        sim.step_control()
        forces.append(float(np.max(np.abs(sim.data.actuator_force[:2]))))
    return forces


def test_big_box_friction_exceeds_one_robot_thrust_but_not_two():
    spec = scene_spec(6)
    sim = build_scene(spec).build()
    thrust = robot_thrust(sim.model)
    assert thrust == pytest.approx(2 * 0.6 / 0.035, rel=1e-6)  # from the robot's MJCF
    assert thrust < spec.big_box_friction_force < 2 * thrust


def test_one_robot_at_full_torque_cannot_move_the_big_box():
    spec, sim = _pushing_scene(two=False, touching=True)
    box = sim.index.id("body", "bb/box")
    start = sim.data.xpos[box].copy()
    forces = _full_throttle(sim, [sim.robot("tb0")], 3.0)
    moved = float(np.linalg.norm(sim.data.xpos[box][:2] - start[:2]))
    assert max(forces[5:]) == pytest.approx(0.6)  # the motors are at their torque limit
    assert moved < 0.015, f"one robot moved the big box {moved:.3f} m"


def test_two_robots_side_by_side_move_the_big_box():
    spec, sim = _pushing_scene(two=True, touching=True)
    box = sim.index.id("body", "bb/box")
    y0 = float(sim.data.xpos[box][1])
    _full_throttle(sim, [sim.robot("tb0"), sim.robot("tb1")], 3.0)
    assert float(sim.data.xpos[box][1]) - y0 > 0.4


def test_small_box_is_light_enough_for_one_robot():
    spec = scene_spec(6)
    sim = build_scene(spec).build()
    g = spec.grid
    x, y = g.centre(0, 3)
    sim.set_robot_pose("tb0", x, y - 0.45, math.pi / 2)
    box = sim.index.id("body", "sb0/box")
    y0 = float(sim.data.xpos[box][1])
    _full_throttle(sim, [sim.robot("tb0")], 1.0)
    assert float(sim.data.xpos[box][1]) - y0 > 0.3


# ------------------------------------------------------------ macro-actions
def test_move_to_big_box_ends_on_the_waypoint_facing_north():
    env = make(6)
    env.reset(seed=0)
    (obs, rew, term, trunc, infos), _ = run_until_done(env, "robot_0", MOVE_BIG0, STAY)
    info = infos["robot_0"]
    assert describe_status(info["mac_status"]) == "succeeded", env.reason("robot_0")
    assert info["cur_mac"] == MOVE_BIG0 and info["mac_ticks"] >= 2
    x, y, yaw = env.robots[0].pose()
    wx, wy = env.world.waypoint(MOVE_BIG0, 0)
    assert math.hypot(x - wx, y - wy) < 0.06 and abs(yaw - math.pi / 2) < 0.06
    assert env.positions()["robot_0"] == (2, 2, NORTH)
    assert int(np.argmax(obs["robot_0"])) == BIG  # the big box is in the cell in front


def test_move_to_fails_when_the_teammate_stands_on_the_waypoint():
    env = make(6)
    env.reset(seed=0)
    place(env, 1, (2, 2), NORTH)  # robot 1 on robot 0's big-box spot
    (_, _, _, _, infos), _ = run_until_done(env, "robot_0", MOVE_BIG0, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "blocked by teammate" in env.reason("robot_0")


def test_move_to_small_box_goes_around_the_big_box():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (3, 4), WEST)  # north of the big box: the waypoint is south of it
    (_, _, _, _, infos), _ = run_until_done(env, "robot_0", MOVE_SMALL1, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded", env.reason("robot_0")
    assert env.positions()["robot_0"] == (5, 2, NORTH)
    assert env.positions()["big_box"] == (2, 3)  # not disturbed


def test_move_to_goes_around_the_teammate():
    env = make(8)
    env.reset(seed=0)
    place(env, 1, (2, 2), SOUTH)  # on the straight line from robot 0 to its spot (3, 3)
    x1, y1, _ = env.robots[1].pose()
    (_, _, _, _, infos), _ = run_until_done(env, "robot_0", MOVE_BIG0, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded", env.reason("robot_0")
    assert env.positions()["robot_0"] == (3, 3, NORTH)
    x, y, _ = env.robots[1].pose()
    assert math.hypot(x - x1, y - y1) < 0.01  # never touched


def test_push_stops_in_the_last_cell_before_the_boundary():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (2, 1), WEST)
    (_, rew, _, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert "stopped at the boundary" in env.reason("robot_0")
    assert env.positions()["robot_0"][:2] == (0, 1)
    assert total == pytest.approx(-0.1 * infos["robot_0"]["mac_ticks"])  # no penalty


def test_push_from_the_last_cell_hits_the_boundary():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (0, 1), WEST)
    (obs, rew, _, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "hit the boundary" in env.reason("robot_0")
    assert rew["robot_0"] == pytest.approx(-5.1)
    assert int(np.argmax(obs["robot_0"])) == BOUNDARY


def test_push_against_the_big_box_alone_is_penalised_and_moves_nothing():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (2, 2), NORTH)
    y0 = env.poses()["big_box"][1]
    (_, rew, term, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert env.reason("robot_0").startswith("pushed the big box alone")
    assert rew["robot_0"] == pytest.approx(-5.1) and not term["robot_0"]
    assert abs(env.poses()["big_box"][1] - y0) < 0.03


def test_two_pushes_carry_the_big_box_into_the_goal():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (2, 2), NORTH)
    place(env, 1, (3, 2), NORTH)
    (_, rew, term, trunc, infos), total = run_until_done(env, "robot_0", PUSH, PUSH)
    assert term["robot_0"] and not trunc["robot_0"] and env.agents == []
    assert rew["robot_0"] == pytest.approx(100 - 0.1)
    for a in ("robot_0", "robot_1"):
        assert describe_status(infos[a]["mac_status"]) == "succeeded"
        assert "big box reached the goal" in env.reason(a)
    assert env.poses()["big_box"][1] >= env.grid.goal_y


def test_joint_push_squares_up_a_tilted_big_box():
    env = make(10)
    env.reset(seed=0)
    bx, by, _ = env.world.box_pose(2)
    env.sim.set_free_pose("bb", bx, by, 0.06)  # 3.4 degrees off square
    place(env, 0, (4, 4), NORTH)
    place(env, 1, (5, 4), NORTH)
    for _ in range(5):
        step(env, PUSH, PUSH)
    x, y, yaw = env.world.box_pose(2)
    assert y > by + 0.8 and abs(yaw) < 0.02


def test_pushing_a_small_box_into_the_goal_gives_ten():
    env = make(4)
    env.reset(seed=0)
    place(env, 0, (0, 1), NORTH)
    (_, rew, term, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert term["robot_0"] and rew["robot_0"] == pytest.approx(10 - 0.1)
    assert "small box 0 reached the goal" in env.reason("robot_0")


def test_push_into_the_teammate_fails_without_penalty():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (1, 1), EAST)
    place(env, 1, (3, 1), WEST)
    (_, rew, _, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "teammate" in env.reason("robot_0")
    assert total == pytest.approx(-0.1 * infos["robot_0"]["mac_ticks"])


@pytest.mark.parametrize("action,after", [(LEFT, NORTH), (RIGHT, SOUTH), (STAY, EAST)])
def test_turns_and_stay_last_one_tick(action, after):
    env = make(6)
    env.reset(seed=0)
    x0, y0, _ = env.robots[0].pose()
    obs, rew, term, trunc, infos = step(env, action, STAY)
    info = infos["robot_0"]
    assert info["mac_done"] and info["mac_ticks"] == 1 and describe_status(info["mac_status"]) == "succeeded"
    x, y, _ = env.robots[0].pose()
    assert env.positions()["robot_0"] == (0, 1, after)
    assert math.hypot(x - x0, y - y0) < 0.02
    assert rew["robot_0"] == pytest.approx(-0.1)


# --------------------------------------------------------------- primitives
def test_primitive_moves_one_cell_per_tick_and_turns():
    env = make(6, actions="primitive")
    env.reset(seed=0)
    for k in range(1, 3):
        obs, rew, term, trunc, infos = step(env, P_FORWARD, P_STAY)
        assert infos["robot_0"]["mac_done"] and infos["robot_0"]["mac_ticks"] == 1
        x, y, _ = env.robots[0].pose()
        cx, cy = env.grid.centre(k, 1)
        assert math.hypot(x - cx, y - cy) < 0.03, (k, x, y)
    step(env, P_LEFT, P_RIGHT)
    assert env.positions()["robot_0"] == (2, 1, NORTH)
    assert env.positions()["robot_1"] == (5, 1, NORTH)


def test_primitive_forward_into_the_wall_is_a_hit():
    env = make(6, actions="primitive")
    env.reset(seed=0)
    place(env, 0, (0, 1), WEST)
    obs, rew, term, trunc, infos = step(env, P_FORWARD, P_STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "hit the boundary" in env.reason("robot_0")
    assert rew["robot_0"] == pytest.approx(-5.1)


# ------------------------------------------------------------ observations
def test_front_classes_from_the_rangefinders():
    env = make(6)
    env.reset(seed=0)
    assert env.front(0) == EMPTY and env.front(1) == EMPTY
    cases = [((0, 2), NORTH, SMALL), ((2, 2), NORTH, BIG), ((3, 2), NORTH, BIG),
             ((0, 1), WEST, BOUNDARY), ((0, 1), SOUTH, EMPTY), ((1, 4), NORTH, EMPTY),
             ((1, 5), NORTH, BOUNDARY), ((4, 1), EAST, TEAMMATE)]
    for cell, heading, want in cases:
        place(env, 0, cell, heading)
        assert env.front(0) == want, (cell, heading)


def test_rich_observation_and_state():
    env = make(6, observation="rich")
    obs, infos = env.reset(seed=0)
    o = obs["robot_0"]
    assert o.shape == (9,) and env.observation_space("robot_0").contains(o)
    x, y = env.grid.centre(0, 1)
    assert o[5] == pytest.approx(x / env.grid.size) and o[6] == pytest.approx(y / env.grid.size)
    assert o[7] == pytest.approx(1.0) and o[8] == pytest.approx(0.5, abs=1e-6)  # east
    s = env.state()
    assert s.shape == (18,) and s.dtype == np.float32
    assert s[2 + EAST] == 1.0 and s[6 + 2 + WEST] == 1.0
    assert s[16] == pytest.approx(3.0 / 6) and s[17] == pytest.approx(3.5 / 6)  # big box


def test_observation_is_frozen_while_a_macro_action_runs():
    env = make(6)
    obs, infos = env.reset(seed=0)
    first = obs["robot_0"].copy()
    obs, *_, infos = step(env, MOVE_BIG0, STAY)
    assert not infos["robot_0"]["mac_done"]
    assert np.array_equal(obs["robot_0"], first)


# ------------------------------------------------- determinism and policies
def _trace(env, seed: int, actions: list[tuple[int, int]]):
    out = [env.reset(seed=seed)]
    for a0, a1 in actions:
        if not env.agents:
            break
        out.append(step(env, a0, a1))
    return out, env.sim.data.qpos.tobytes()



def test_same_seed_and_actions_give_identical_episodes():
    rng = np.random.default_rng(3)
    actions = [tuple(int(v) for v in rng.integers(0, 8, 2)) for _ in range(12)]
    env = make(6)
    a, qa = _trace(env, 7, actions)
    b, qb = _trace(make(6), 7, actions)
    c, qc = _trace(env, 7, actions)  # the same instance again, after other episodes
    assert bitwise_equal(a, b) and bitwise_equal(a, c)
    assert qa == qb == qc


@pytest.mark.parametrize("kind", ["macro", "primitive"])
@pytest.mark.parametrize("n", [4, 6, 8])
def test_optimal_policy_pushes_the_big_box_into_the_goal(n, kind):
    env = make(n, actions=kind)
    policy = make_policy("optimal", env)
    obs, infos = env.reset(seed=0)
    policy.reset(seed=0)
    ret = 0.0
    for _ in range(env.horizon):
        obs, rew, term, trunc, infos = env.step(policy.act(obs, infos))
        ret += rew["robot_0"]
        if term["robot_0"] or trunc["robot_0"]:
            break
    assert term["robot_0"], f"not solved within {env.horizon} ticks"
    assert env.poses()["big_box"][1] >= env.grid.goal_y
    assert ret > 100 - 0.1 * 30


# ------------------------------------------------------------ render & hooks
def test_render_overlay_and_frame_callback():
    calls = []
    env = make(4, render_mode="rgb_array", render_size=(96, 96), overlay=True,
               frame_callback=lambda e: calls.append(e.sim.time), frame_every=2)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (96, 96, 3) and frame.dtype == np.uint8
    plain = make(4, render_mode="rgb_array", render_size=(96, 96))
    plain.reset(seed=0)
    assert not np.array_equal(plain.render(), frame)  # the overlay drew something
    step(env, STAY, STAY)
    assert len(calls) == env.sim.controls_per_tick // 2
    assert make(4).render() is None


# ------------------------------------------------------------------ inputs
@pytest.mark.parametrize("kw,match", [
    ({"grid_size": 3}, "grid_size"), ({"grid_size": 31}, "grid_size"),
    ({"grid_size": "10"}, "grid_size"), ({"cell_size": 0.2}, "cell_size"),
    ({"observation": "pixels"}, "observation"), ({"camera": "top"}, "camera"),
    ({"render_size": (0, 10)}, "width"), ({"render_size": 5}, "render_size"),
    ({"frame_every": 0}, "frame_every"), ({"frame_callback": 3}, "frame_callback"),
    ({"physics_timestep": 0.003, "control_period": 0.1}, "multiple"),
])
def test_bad_options_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        macmujoco.make("BoxPushing-v0", **kw)


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="gravity"):
        macmujoco.make("BoxPushing-v0", gravity=1.0)


def test_push_stalling_against_a_jammed_small_box_fails_without_penalty():
    env = make(6)
    env.reset(seed=0)
    place(env, 0, (1, 3), WEST)  # small box 0 is in (0, 3), against the west wall
    (_, _, _, _, infos), total = run_until_done(env, "robot_0", PUSH, STAY)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert env.reason("robot_0").startswith("stalled")
    assert total == pytest.approx(-0.1 * infos["robot_0"]["mac_ticks"])


def test_move_to_times_out_with_a_reason():
    from macmujoco.domains.box_pushing.macros import MoveToWaypoint

    env = make(10)
    env.reset(seed=0)
    c = MoveToWaypoint(env.robots[0], env.world, 0, env.world.waypoint(MOVE_BIG0, 0), max_duration=2.0)
    c.start(env.sim)
    env.sim.run_until_done([c], max_ticks=5)
    assert c.status.value == "timed_out" and "within 2 s" in c.reason


# ------------------------------------------------------- same API as abstract
def test_same_agents_actions_encodings_and_start_state_as_the_abstract_backend():
    for kind in ("macro", "primitive"):
        mj = make(8, actions=kind)
        ab = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=8, actions=kind)
        assert mj.possible_agents == ab.possible_agents
        assert mj.action_names == ab.action_names
        assert mj.state_space.shape == ab.state_space.shape
        o1, i1 = mj.reset(seed=0)
        o2, i2 = ab.reset(seed=0)
        for a in mj.possible_agents:
            assert mj.observation_space(a) == ab.observation_space(a)
            assert np.array_equal(o1[a], o2[a])
            assert i1[a].keys() == i2[a].keys()
        np.testing.assert_allclose(mj.state(), ab.state(), atol=1e-6)
        assert mj.positions() == ab.positions()
        acts = {"robot_0": 0, "robot_1": 0}
        assert mj.step(acts)[4]["robot_0"].keys() == ab.step(acts)[4]["robot_0"].keys()


# ------------------------------------------------------------------ benchmark
def test_env_speed_replay_is_bitwise_and_rates_are_consistent():
    from eval.bench.env_speed import measure_env

    env = macmujoco.make("BoxPushing-v0", grid_size=4)
    speed = measure_env(env, "optimal", ticks=6, repeats=1)
    fig = speed.figures()
    assert speed.replay_identical and fig["replay_identical"] is True
    assert speed.episodes >= 1 and speed.cpu >= speed.cpu_step > 0 and speed.raw > 0
    assert fig["mj_step_ratio"] == pytest.approx(fig["raw_ticks_per_s"] / fig["ticks_per_s"])
    assert fig["mj_steps_per_s"] == pytest.approx(
        fig["raw_ticks_per_s"] * env.sim.controls_per_tick * env.sim.substeps)
    with pytest.raises(ValueError, match="ticks=0"):
        measure_env(env, "optimal", ticks=0, repeats=1)
    with pytest.raises(ValueError, match="'qfoo'"):
        measure_env(env, "optimal", ticks=2, repeats=1, inputs=("qfoo",))
