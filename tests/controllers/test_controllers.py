"""Mobile-base controllers: reaching goals, turning, pushing, blocking, bad goals."""

from __future__ import annotations

import math

import numpy as np
import pytest

import macmujoco  # noqa: F401
from macmujoco.controllers import CONTROLLERS, controller_class
from macmujoco.controllers.mobile import DriveForward, GoToPose, Push, Stay, Turn, Wait
from macmujoco.sim import WorldBuilder, box_model
from macmujoco.sim.geometry import wrap_angle
from macmujoco.status import Status


def arena(size=(4.0, 4.0), box=None, obstacle=None, second=False):
    world = WorldBuilder(size=size)
    world.add_robot("tb0", (1.0, 1.0, 0.0))
    if second:
        world.add_robot("tb1", (3.0, 3.0, math.pi))
    if box is not None:
        world.add_object("box0", "objects/light_box.xml", box)
    if obstacle is not None:  # a fixed 1.2 m x 0.2 m block welded to the floor
        world.add_object("block", box_model("block", (0.2, 1.2, 0.3), 50.0), obstacle, free=False)
    return world.build()


def run(sim, ctrl, max_ticks=100):
    ctrl.start(sim)
    ticks = sim.run_until_done([ctrl], max_ticks)
    assert ctrl.done, f"{ctrl} still running after {max_ticks} ticks"
    return ticks


def test_go_to_pose_reaches_random_goals_from_random_starts():
    sim = arena()
    tb = sim.robot("tb0")
    for seed in range(12):
        rng = sim.reset(seed)
        sx, sy, gx, gy = rng.uniform(0.4, 3.6, 4)
        syaw, gyaw = rng.uniform(-math.pi, math.pi, 2)
        sim.set_robot_pose("tb0", sx, sy, syaw)
        c = GoToPose(tb, (gx, gy, gyaw), pos_tol=0.05, yaw_tol=0.05)
        ticks = run(sim, c)
        dist, head = tb.pose_error((gx, gy, gyaw))
        assert c.status is Status.SUCCEEDED, (seed, c.reason)
        assert dist <= 0.05 and head <= 0.05, (seed, dist, head)
        # it does not dawdle: at most the straight-line time at 0.6 m/s plus 8 s
        assert ticks <= math.hypot(gx - sx, gy - sy) / 0.6 + 8, (seed, ticks)
        # the robot is at rest at the end (it stopped its wheels)
        assert tb.command() == (0.0, 0.0)
        assert tb.tilt() < 0.05


def test_go_to_pose_respects_cruise_speed_and_no_heading_goal():
    sim = arena()
    tb = sim.robot("tb0")
    c = GoToPose(tb, (3.0, 1.0), cruise_speed=0.3).start(sim)
    top = 0.0
    while not c.done:
        sim.run_tick([c])
        top = max(top, tb.velocity()[0])
    assert c.status is Status.SUCCEEDED
    assert 0.25 < top <= 0.31
    assert c.target_pose() == (3.0, 1.0, None)


@pytest.mark.parametrize("angle", [math.pi / 2, -math.pi / 2, math.pi, 2.5 * math.pi])
def test_turn_is_accurate(angle):
    sim = arena()
    tb = sim.robot("tb0")
    x0, y0, yaw0 = tb.pose()
    c = Turn(tb, angle=angle)
    run(sim, c)
    assert c.status is Status.SUCCEEDED, c.reason
    x, y, yaw = tb.pose()
    assert abs(wrap_angle(yaw - (yaw0 + angle))) <= c.tol + 0.005  # incl. coasting after stop
    assert math.hypot(x - x0, y - y0) < 0.01  # in place


def test_turn_to_absolute_heading_takes_the_short_way():
    sim = arena()
    tb = sim.robot("tb0")
    sim.set_robot_pose("tb0", 2.0, 2.0, 3.0)
    c = Turn(tb, heading=-3.0)  # 0.28 rad counter-clockwise, not 6 rad the other way
    run(sim, c)
    assert c.status is Status.SUCCEEDED
    assert abs(c.angle - wrap_angle(-3.0 - 3.0)) < 1e-9 and abs(c.angle) < 0.3
    assert abs(wrap_angle(tb.pose()[2] + 3.0)) < 0.02
    with pytest.raises(ValueError, match="exactly one"):
        Turn(tb, angle=1.0, heading=1.0)


def test_push_moves_a_light_box_until_the_wall():
    sim = arena(box=(1.6, 1.0, 0.0))
    tb = sim.robot("tb0")
    box0 = sim.body_pose("box0/box")
    c = Push(tb)
    run(sim, c)
    box1 = sim.body_pose("box0/box")
    assert box1[0] - box0[0] > 1.5  # the box travelled most of the way east
    # ends at the wall: either the robot touched it or it stalled with the box pinned
    assert c.status in (Status.SUCCEEDED, Status.FAILED)
    assert ("touched wall_east" in c.reason) or ("stalled" in c.reason), c.reason
    assert box1[0] + 0.125 > 3.6  # the box is at (or near) the east wall


def test_drive_forward_distance_wall_predicate_and_range():
    sim = arena()
    tb = sim.robot("tb0")
    c = DriveForward(tb, distance=1.0, speed=0.5)
    run(sim, c)
    assert c.status is Status.SUCCEEDED and "drove" in c.reason
    assert tb.pose()[0] - 1.0 == pytest.approx(1.0, abs=0.02)
    c = DriveForward(tb, speed=0.5)
    run(sim, c)
    assert c.status is Status.SUCCEEDED and "touched wall_east" in c.reason
    assert tb.pose()[0] == pytest.approx(4.0 - 0.176, abs=0.01)
    sim.reset(0)
    c = DriveForward(tb, predicate=lambda s: "past x=2" if s.robot("tb0").pose()[0] > 2 else None)
    run(sim, c)
    assert c.reason == "past x=2" and 2.0 < tb.pose()[0] < 2.1
    sim.reset(0)
    c = DriveForward(tb, stop_range=0.3, speed=0.4)
    run(sim, c)
    assert "ahead" in c.reason and tb.front_range() <= 0.3


def test_blocked_path_fails_with_a_reason_and_never_hangs():
    # a fixed block between the robot and its goal
    sim = arena(obstacle=(2.0, 1.0, 0.0))
    tb = sim.robot("tb0")
    c = GoToPose(tb, (3.0, 1.0, 0.0))
    ticks = run(sim, c, max_ticks=100)
    assert c.status in (Status.FAILED, Status.TIMED_OUT)
    assert "blocked" in c.reason or "maximum duration" in c.reason
    assert ticks <= c.max_duration + 1
    assert tb.pose()[0] < 1.9 - 0.17  # it stopped in front of the block
    # driving into the block stalls
    sim.reset(0)
    c = DriveForward(tb, until_contact=None, speed=0.4)
    run(sim, c)
    assert c.status is Status.FAILED and "stalled" in c.reason
    # a very short max duration times out
    sim.reset(0)
    c = GoToPose(tb, (3.0, 3.0, 0.0), max_duration=1.0)
    assert run(sim, c) == 1
    assert c.status is Status.TIMED_OUT and "maximum duration of 1 s" in c.reason


def test_wait_and_stay_end_exactly_on_tick_boundaries():
    sim = arena()
    tb = sim.robot("tb0")
    assert run(sim, Stay(tb)) == 1
    c = Wait(tb, ticks=3)
    assert run(sim, c) == 3 and c.status is Status.SUCCEEDED
    assert c.elapsed == pytest.approx(3.0)
    c = Wait(tb, duration=1.5)
    run(sim, c)
    assert c.elapsed == pytest.approx(1.5)
    c = Wait(tb, predicate=lambda s: s.time >= 2.0 - 1e-6 + c.start_time, max_duration=5.0)
    run(sim, c)
    assert c.status is Status.SUCCEEDED and c.elapsed == pytest.approx(2.0)
    c = Wait(tb, predicate=lambda s: False, max_duration=2.0)
    assert run(sim, c) == 2 and c.status is Status.TIMED_OUT
    # it holds the robot still even when it was moving
    tb.set_twist(0.5, 0.0)
    sim.step_control()
    run(sim, Wait(tb, ticks=2))
    assert tb.speed() < 1e-3


def test_controller_writes_only_its_own_robot():
    sim = arena(second=True)
    c = GoToPose(sim.robot("tb0"), (2.0, 2.0, 0.0)).start(sim)
    a1 = (sim.robot("tb1").act_left, sim.robot("tb1").act_right)
    for _ in range(2):
        sim.run_tick([c])
        assert not sim.data.ctrl[list(a1)].any()
        assert sim.data.ctrl[[sim.robot("tb0").act_left, sim.robot("tb0").act_right]].any()


@pytest.mark.parametrize("goal", [(math.nan, 1.0, 0.0), (1.0, math.inf), (1.0,), (1, 2, 3, 4),
                                  "1,2", None, (1.0, 2.0, "north")])
def test_bad_goals_raise_value_error(goal):
    sim = arena()
    with pytest.raises(ValueError, match="goal"):
        GoToPose(sim.robot("tb0"), goal)


def test_goal_outside_the_arena_raises_value_error():
    sim = arena()
    for goal in [(5.0, 1.0, 0.0), (-0.5, 1.0, 0.0), (0.1, 1.0, 0.0), (2.0, 3.9, 0.0)]:
        with pytest.raises(ValueError, match="outside the arena"):
            GoToPose(sim.robot("tb0"), goal).start(sim)


def test_bad_parameters_raise_value_error():
    sim = arena()
    tb = sim.robot("tb0")
    with pytest.raises(ValueError, match="cruise_speed"):
        GoToPose(tb, (2, 2), cruise_speed=5.0)
    with pytest.raises(ValueError, match="max_duration"):
        Turn(tb, angle=1.0, max_duration=-1.0)
    with pytest.raises(ValueError, match="angle"):
        Turn(tb, angle=math.nan)
    with pytest.raises(ValueError, match="distance"):
        DriveForward(tb, distance=0.0)
    with pytest.raises(ValueError, match="ticks"):
        Wait(tb, ticks=0)
    with pytest.raises(ValueError, match="duration"):
        Wait(tb)
    with pytest.raises(RuntimeError, match="start"):
        Turn(tb, angle=1.0).update(sim)


def test_registry_lists_and_rejects_names():
    assert {"go_to_pose", "turn", "push", "drive_forward", "wait", "stay"} <= set(CONTROLLERS)
    assert controller_class("turn") is Turn
    with pytest.raises(KeyError, match="valid controllers"):
        controller_class("teleport")


def test_termination_comes_from_the_simulated_state():
    """Moving the robot by hand (not via the controller) is what GoToPose reacts to."""
    sim = arena()
    tb = sim.robot("tb0")
    c = GoToPose(tb, (3.0, 3.0, None)).start(sim)
    sim.run_tick([c])
    assert not c.done
    sim.set_robot_pose("tb0", 3.0, 3.01, 0.0)  # teleported onto the goal
    c.poll(sim)
    assert c.status is Status.SUCCEEDED
    assert np.allclose(tb.command(), 0.0)


def test_zero_max_duration_is_rejected_not_defaulted():
    sim = arena()
    tb = sim.robot("tb0")
    for make in (lambda: GoToPose(tb, (2, 2), max_duration=0.0),
                 lambda: Turn(tb, angle=1.0, max_duration=0.0),
                 lambda: DriveForward(tb, max_duration=0.0),
                 lambda: Wait(tb, ticks=1, max_duration=0.0)):
        with pytest.raises(ValueError, match="max_duration"):
            make()
