"""The TurtleBot MJCF: geometry, sensors, and that it drives, turns and pushes cleanly."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401
from macmujoco.sim import TurtleBot, WorldBuilder, box_model


def make_sim(pose=(1.0, 2.0, 0.0), size=(6.0, 4.0), box=None, **clocks):
    world = WorldBuilder(size=size)
    world.add_robot("tb0", pose)
    if box is not None:
        world.add_object("box0", "objects/light_box.xml", box)
    sim = world.build(**clocks)
    return sim, sim.robot("tb0")


def drive(sim, robot, v, w, seconds):
    """Command a constant twist; record (x, y, yaw, z, tilt, v_forward) each control period."""
    rows = []
    for _ in range(round(seconds / sim.control_period)):
        robot.set_twist(v, w)
        sim.step_control()
        x, y, yaw = robot.pose()
        rows.append((x, y, yaw, robot.height, robot.tilt(), robot.velocity()[0]))
    return np.array(rows)


def test_dimensions_match_a_turtlebot2():
    sim, tb = make_sim()
    m = sim.model
    idx = sim.index
    shell = idx.id("geom", "tb0/base_shell")
    assert 0.34 <= 2 * m.geom_size[shell][0] <= 0.36  # ~0.35 m across
    wl, wr = idx.id("body", "tb0/wheel_left"), idx.id("body", "tb0/wheel_right")
    assert m.body_pos[wl][1] - m.body_pos[wr][1] == pytest.approx(TurtleBot.wheel_separation)
    assert m.geom_size[idx.id("geom", "tb0/wheel_left")][0] == pytest.approx(TurtleBot.wheel_radius)
    base = idx.id("body", "tb0/base")
    total = m.body_subtreemass[base]
    assert 4.0 < total < 6.5  # kg, TurtleBot 2 class
    # primitive collision geoms only
    primitives = {int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER,
                                   mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CAPSULE)}
    for g in tb.geom_ids:
        if m.geom_contype[g] or m.geom_conaffinity[g]:
            assert int(m.geom_type[g]) in primitives, m.geom(g).name
    # wheel torque limits exist and are modest
    assert 0.1 < tb.max_torque < 2.0
    assert 0.95 <= tb.max_speed <= 1.2  # m/s: 0.6 (paper) and 0.8 (warehouse) fit


def test_reaches_paper_and_top_speed_and_drives_straight():
    sim, tb = make_sim(pose=(0.5, 2.0, 0.0))
    rows = drive(sim, tb, 0.6, 0.0, 4.0)
    assert rows[-1, 5] == pytest.approx(0.6, abs=0.01)
    t_reach = np.argmax(rows[:, 5] > 0.58) * sim.control_period
    assert t_reach <= 1.0  # accelerates to 0.6 m/s within a second
    assert np.abs(rows[:, 1] - 2.0).max() < 0.002  # straight: < 2 mm sideways over 2.4 m
    assert np.abs(rows[:, 2]).max() < 0.002  # heading kept
    sim2, tb2 = make_sim(pose=(0.5, 2.0, 0.0))
    rows2 = drive(sim2, tb2, 1.0, 0.0, 3.0)
    assert rows2[-1, 5] > 0.95


def test_turns_in_place_without_drifting():
    sim, tb = make_sim(pose=(3.0, 2.0, 0.0))
    rows = drive(sim, tb, 0.0, 1.5, 4.2)  # ~1 full turn
    yaw_rate = np.diff(np.unwrap(rows[:, 2])) / sim.control_period
    assert np.median(yaw_rate) == pytest.approx(1.5, rel=0.03)
    assert np.hypot(rows[:, 0] - 3.0, rows[:, 1] - 2.0).max() < 0.01


def test_no_tipping_sinking_or_warnings_under_hard_commands():
    sim, tb = make_sim(pose=(3.0, 2.0, 0.0))
    phases = [(1.0, 0.0, 1.0), (-1.0, 0.0, 1.0), (0.0, 0.0, 0.5), (0.8, 3.0, 1.0),
              (0.0, -3.0, 1.0), (0.0, 0.0, 1.0)]
    rows = np.concatenate([drive(sim, tb, v, w, t) for v, w, t in phases])
    assert rows[:, 4].max() < 0.05  # rad of tilt: all wheels/casters stay down
    assert rows[:, 3].min() > -0.001  # m: no sinking into the floor
    assert rows[:, 3].max() < 0.002  # no hopping
    assert not sim.data.warning.number.any()
    # at rest after braking: no jitter
    still = drive(sim, tb, 0.0, 0.0, 2.0)
    assert np.abs(np.diff(still[-10:, :2], axis=0)).max() < 1e-5
    assert abs(still[-1, 5]) < 1e-3


def test_pushes_a_light_box():
    sim, tb = make_sim(pose=(1.0, 2.0, 0.0), box=(1.6, 2.0, 0.0))
    box0 = sim.body_pose("box0/box")
    rows = drive(sim, tb, 0.3, 0.0, 5.0)
    box1 = sim.body_pose("box0/box")
    assert box1[0] - box0[0] > 1.0  # pushed more than a metre east
    assert rows[:, 4].max() < 0.05 and rows[:, 3].min() > -0.001
    assert not sim.data.warning.number.any()


def test_rangefinder_and_odometry_read_the_scene():
    sim, tb = make_sim(pose=(1.0, 2.0, 0.0), size=(6.0, 4.0))
    left, centre, right = tb.ranges()
    assert centre == pytest.approx(6.0 - 1.0 - tb.range_offset, abs=2e-3)  # east wall
    # side rays at +-25 deg from sites 2 cm left/right: the nearer of the east wall
    # and the north (left) / south (right) wall
    a = math.radians(25.0)
    sx = 1.0 + tb.range_offset
    assert left == pytest.approx(min((6.0 - sx) / math.cos(a), (4.0 - 2.02) / math.sin(a)), abs=2e-3)
    assert right == pytest.approx(min((6.0 - sx) / math.cos(a), (2.0 - 0.02) / math.sin(a)), abs=2e-3)
    a0 = tb.wheel_angles()
    drive(sim, tb, 0.5, 0.0, 2.0)
    drive(sim, tb, 0.0, 0.0, 1.0)
    x, _, _ = tb.pose()
    a1 = tb.wheel_angles()
    travelled = (x - 1.0) / tb.wheel_radius
    for i in range(2):
        assert a1[i] - a0[i] == pytest.approx(travelled, rel=0.01)
    assert tb.wheel_speeds() == pytest.approx((0.0, 0.0), abs=1e-2)
    # the ray sees a box put in front of it
    sim2, tb2 = make_sim(pose=(1.0, 2.0, 0.0), box=(2.0, 2.0, 0.0))
    assert tb2.ranges()[1] == pytest.approx(2.0 - 0.125 - 1.0 - tb2.range_offset, abs=2e-3)


def test_basket_carries_a_tool():
    world = WorldBuilder(size=(6.0, 4.0))
    world.add_robot("tb0", (1.0, 2.0, 0.0))
    world.add_object("tool", box_model("tool", (0.1, 0.04, 0.03), 0.2), (1.0, 2.0, 0.0))
    sim = world.build()
    sim.set_free_pose("tool", 1.0, 2.0, 0.3, z=0.224)
    tb = sim.robot("tb0")
    for v, w, t in [(0.0, 0.0, 0.5), (0.6, 0.0, 2.0), (0.0, 1.5, 1.0), (0.0, 0.0, 1.0)]:
        drive(sim, tb, v, w, t)
    tool = sim.index.id("body", "tool/box")
    assert tb.in_basket(sim.data.xipos[tool].tolist())  # still inside the 0.18 m basket
    assert not tb.in_basket((1.0, 2.0, 0.1))  # the robot's start point, below the basket
    assert sim.data.xpos[tool][2] > 0.2


def test_crashes_at_top_speed_stay_stable_and_upright():
    """Head-on collision of two robots and one robot into a wall, all at 1 m/s."""
    world = WorldBuilder(size=(6.0, 3.0))
    world.add_robot("tb0", (1.0, 1.5, 0.0))
    world.add_robot("tb1", (5.0, 1.5, math.pi))
    world.add_robot("tb2", (3.0, 0.6, -math.pi / 2))
    sim = world.build()
    robots = [sim.robot(p) for p in ("tb0", "tb1", "tb2")]
    worst = 0.0
    for _ in range(60):
        for r in robots:
            r.set_twist(1.0, 0.0)
        sim.step_control()  # raises SimulationInstabilityError on any MuJoCo warning
        worst = max(worst, *(r.tilt() for r in robots))
    assert worst < 0.5  # rad: they bump and rock but none flips over
    for r in robots:
        r.stop()
    for _ in range(20):
        sim.step_control()
    assert all(r.tilt() < 0.02 and abs(r.height) < 0.002 for r in robots)  # back on the floor
