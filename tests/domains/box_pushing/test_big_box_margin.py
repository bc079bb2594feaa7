"""The big box by physics with margin (issue 15): one robot at full torque cannot move
it, two move it, at the corners of the validated range (box mass or box friction
0.8x-1.2x, robot mass 0.8x-1.2x), and Push penalises pushing it alone."""

from __future__ import annotations

import math

import mujoco
import pytest

import macmujoco
from macmujoco.domains.box_pushing.macros import BoxPush


def _scene(box_mass: float, box_friction: float, robot_mass: float):
    env = macmujoco.make("BoxPushing-v0", grid_size=6)
    env.reset(seed=0)
    sim, world = env.sim, env.world
    m = sim.model
    big = world._big_body
    m.body_mass[big] *= box_mass
    m.body_inertia[big] *= box_mass
    for g in world.big_geoms:
        m.geom_friction[g][0] *= box_friction
    for robot in world.robots:
        for b in robot.body_ids:
            m.body_mass[b] *= robot_mass
            m.body_inertia[b] *= robot_mass
    mujoco.mj_setConst(m, sim.data)
    return env


def _place(env, robots: tuple[int, ...], at_waypoint: bool) -> tuple[float, float, float]:
    """Robots below the big box's halves (robot k at half k, or robot 0 at the left
    half), touching it or at its Move_to waypoint; the other robot out of the way."""
    sim, world = env.sim, env.world
    x0, y0, yaw0 = world.box_pose(2)
    depth = env.spec.big_box_size[1]
    for k, i in enumerate(robots):
        x = x0 + (k - 0.5) * env.grid.cell
        y = world.waypoint(2 + k, i)[1] if at_waypoint else y0 - depth / 2 - 0.1765
        sim.set_robot_pose(f"tb{i}", x, y, 0.5 * math.pi)
    if len(robots) == 1:
        sim.set_robot_pose("tb1", 0.3, 0.3, 0.0)
    return x0, y0, yaw0


def _moved(env, start: tuple[float, float, float]) -> tuple[float, float]:
    x, y, yaw = env.world.box_pose(2)
    return math.hypot(x - start[0], y - start[1]), math.degrees(abs(yaw - start[2]))


CORNERS = [(0.8, 1.0, 0.8), (1.0, 0.8, 1.2), (1.2, 1.0, 0.8), (1.0, 1.2, 1.2)]


@pytest.mark.parametrize("box_mass,box_friction,robot_mass", CORNERS)
def test_one_robot_at_full_torque_cannot_move_the_big_box(box_mass, box_friction, robot_mass):
    env = _scene(box_mass, box_friction, robot_mass)
    start = _place(env, (0,), at_waypoint=False)
    robot = env.world.robots[0]
    for _ in range(30):  # 3 s at full wheel speed command: the motors stall at full torque
        robot.set_wheel_speeds(30.0, 30.0)
        env.sim.step_control()
    dist, turn = _moved(env, start)
    assert dist < 0.02 and turn < 2.0, (dist, turn)


@pytest.mark.parametrize("robot_mass", [0.8, 1.2])
def test_push_from_the_waypoint_alone_fails_with_the_penalty(robot_mass):
    env = _scene(0.8, 1.0, robot_mass)
    start = _place(env, (0,), at_waypoint=True)
    w = env.world
    push = BoxPush(w.robots[0], w, 0, big_box_geoms=w.big_geoms,
                   teammate_geoms=w.robot_geoms[1]).start(env.sim)
    env.sim.run_until_done([push], 5)
    dist, turn = _moved(env, start)
    assert dist < 0.02 and turn < 2.0, (dist, turn)
    assert push.outcome.status.name == "FAILED" and push.penalty, push.outcome


@pytest.mark.parametrize("robot_mass", [0.8, 1.2])
def test_two_robots_move_the_heavier_big_box(robot_mass):
    env = _scene(1.2, 1.0, robot_mass)
    start = _place(env, (0, 1), at_waypoint=False)
    for _ in range(30):
        for robot in env.world.robots:
            robot.set_wheel_speeds(30.0, 30.0)
        env.sim.step_control()
    dist, turn = _moved(env, start)
    assert dist > 0.2 and turn < 2.0, (dist, turn)


def test_scripted_policy_delivers_the_heavier_big_box():
    from macmujoco.policies import make_policy, reference_policy
    from macmujoco.policies.episode import run_episode
    env = _scene(1.2, 1.0, 1.0)
    env.sim.mark_initial_state()  # reset keeps the heavier box (the masses are the model's)
    policy = make_policy(reference_policy("BoxPushing-v0"), env)
    result = run_episode(env, policy, 0)
    assert result.terminated and max(result.rewards) >= 99.0, result.rewards
