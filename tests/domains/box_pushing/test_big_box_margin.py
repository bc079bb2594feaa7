"""The big box by physics with margin (issue 15): one robot at full torque cannot move
it, two move it, at the corners of the validated range (box mass or box friction
0.8x-1.2x, robot mass 0.8x-1.2x), and Push penalises pushing it alone."""

from __future__ import annotations

import pytest

from macmujoco.domains.box_pushing.margin import (
    CORNERS,
    big_box_motion,
    drive_full_torque,
    place_below_big_box,
    push_alone_from_waypoint,
    scaled_scene,
)


@pytest.mark.parametrize("box_mass,box_friction,robot_mass", CORNERS)
def test_one_robot_at_full_torque_cannot_move_the_big_box(box_mass, box_friction, robot_mass):
    env = scaled_scene(box_mass, box_friction, robot_mass)
    start = place_below_big_box(env, (0,), at_waypoint=False)
    drive_full_torque(env, (0,), 3.0)  # the motors stall at full torque
    dist, turn = big_box_motion(env, start)
    assert dist < 0.02 and turn < 2.0, (dist, turn)


@pytest.mark.parametrize("robot_mass", [0.8, 1.2])
def test_push_from_the_waypoint_alone_fails_with_the_penalty(robot_mass):
    push, (dist, turn) = push_alone_from_waypoint(scaled_scene(0.8, 1.0, robot_mass))
    assert dist < 0.02 and turn < 2.0, (dist, turn)
    assert push.outcome.status.name == "FAILED" and push.penalty, push.outcome


@pytest.mark.parametrize("robot_mass", [0.8, 1.2])
def test_two_robots_move_the_heavier_big_box(robot_mass):
    env = scaled_scene(1.2, 1.0, robot_mass)
    start = place_below_big_box(env, (0, 1), at_waypoint=False)
    drive_full_torque(env, (0, 1), 3.0)
    dist, turn = big_box_motion(env, start)
    assert dist > 0.2 and turn < 2.0, (dist, turn)


def test_scripted_policy_delivers_the_heavier_big_box():
    from macmujoco.policies import make_policy, reference_policy
    from macmujoco.policies.episode import run_episode
    env = scaled_scene(1.2, 1.0, 1.0)
    env.sim.mark_initial_state()  # reset keeps the heavier box (the masses are the model's)
    policy = make_policy(reference_policy("BoxPushing-v0"), env)
    result = run_episode(env, policy, 0)
    assert result.terminated and max(result.rewards) >= 99.0, result.rewards
