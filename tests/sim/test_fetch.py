"""The Fetch model and its robot handle: structure, limits, holding a pose, the parking
brake, reset and determinism."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401  (selects the GL backend before mujoco renders)
from macmujoco.controllers.arm import PickPlace
from macmujoco.domains.warehouse.tool_table import add_tool_station, table_scene
from macmujoco.sim import WorldBuilder
from macmujoco.sim.fetch import ARM_HOME, ARM_JOINTS, TORSO_HOME, Fetch, reset_with_fetch

PRIMITIVES = {int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_SPHERE),
              int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER),
              int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)}


@pytest.fixture(scope="module")
def scene():
    sim, station = table_scene("hammer")
    return sim, station


@pytest.fixture()
def sim(scene):
    s, _ = scene
    reset_with_fetch(s, 0)
    return s


def test_fetch_structure_and_limits(sim):
    m = sim.model
    f = sim.robot("fetch")
    assert isinstance(f, Fetch)
    deg = math.degrees
    lim = {j: m.jnt_range[m.joint(f"fetch/{j}_joint").id] for j in ARM_JOINTS}
    assert deg(lim["shoulder_pan"][1]) == pytest.approx(92, abs=0.1)
    assert deg(lim["shoulder_pan"][0]) == pytest.approx(-92, abs=0.1)
    assert deg(lim["shoulder_lift"][0]) == pytest.approx(-70, abs=0.1)
    assert deg(lim["shoulder_lift"][1]) == pytest.approx(87, abs=0.1)
    assert deg(lim["elbow_flex"][1]) == pytest.approx(129, abs=0.1)
    assert lim["wrist_flex"][1] == pytest.approx(2.16)  # URDF: 2.16 rad (~124 deg)
    for roll in ("upperarm_roll", "forearm_roll", "wrist_roll"):
        assert lim[roll][1] >= 2 * math.pi - 1e-6  # continuous joints, modelled +-2 pi
    for name in ("torso_lift_joint", "l_gripper_finger_joint", "r_gripper_finger_joint"):
        assert m.jnt_type[m.joint(f"fetch/{name}").id] == mujoco.mjtJoint.mjJNT_SLIDE
    for name in ("l_wheel_joint", "r_wheel_joint", "head_pan_joint", "head_tilt_joint"):
        assert m.jnt_type[m.joint(f"fetch/{name}").id] == mujoco.mjtJoint.mjJNT_HINGE
    for act in ("l_wheel", "r_wheel", "torso_lift", "head_pan", "head_tilt",
                "l_gripper_finger", "r_gripper_finger", *ARM_JOINTS):
        a = m.actuator(f"fetch/{act}").id
        assert m.actuator_forcelimited[a] and m.actuator_forcerange[a, 1] > 0
    assert m.camera("fetch/head_camera").id >= 0
    # base about 0.56 m across
    assert 2 * m.geom_size[m.geom("fetch/base").id, 0] == pytest.approx(0.56, abs=0.01)


def test_only_primitive_geoms_and_no_self_collision(sim):
    m = sim.model
    f = sim.robot("fetch")
    for g in f.geom_ids:
        assert int(m.geom_type[g]) in PRIMITIVES, m.geom(g).name
        ct, ca = int(m.geom_contype[g]), int(m.geom_conaffinity[g])
        # (2, 1): touches the default (1, 1) world, never another (2, 1) Fetch geom
        assert (ct, ca) in ((2, 1), (0, 0)), (m.geom(g).name, ct, ca)
    for i in range(sim.data.ncon):
        a, b = sim.data.contact.geom[i]
        assert not (a in f.geom_ids and b in f.geom_ids)


def test_home_pose_holds_without_sag_or_oscillation(sim):
    f = sim.robot("fetch")
    q0 = f.arm_q()
    assert np.allclose(q0, ARM_HOME)
    assert f.torso_height() == pytest.approx(TORSO_HOME, abs=1e-3)
    g0, _ = f.grip_pose()
    peak_speed = 0.0
    for _ in range(3):
        for _ in range(sim.controls_per_tick):
            sim.step_control()  # raises SimulationInstabilityError on any warning
            peak_speed = max(peak_speed, float(np.abs(f.arm_qd()).max()))
    assert np.abs(f.arm_q() - q0).max() < 2e-3  # rad
    assert np.linalg.norm(f.grip_pose()[0] - g0) < 2e-3  # m
    assert peak_speed < 0.01  # rad/s: no oscillation
    assert not sim.data.warning.number.any()


def test_holding_a_tool_does_not_sag(sim):
    f = sim.robot("fetch")
    c = PickPlace(f, "tool0", sim.data.xpos[sim.index.id("body", "tool0/")])
    c.grasp.start(sim)
    sim.run_until_done([c.grasp], 6)
    assert c.grasp.status.value == "succeeded", c.grasp.reason
    for _ in range(sim.controls_per_tick // 2):  # let the lift motion settle
        sim.step_control()
    g0, _ = f.grip_pose()
    speeds = []
    for _ in range(2 * sim.controls_per_tick):
        sim.step_control()
        speeds.append(float(np.abs(f.arm_qd()).max()))
    assert np.linalg.norm(f.grip_pose()[0] - g0) < 2e-3
    assert max(speeds) < 0.02


def test_plain_reset_holds_the_home_pose(scene):
    # Simulation.reset zeroes data.ctrl; for the Fetch a zero command means "hold home"
    sim, station = scene
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    wx, wy, _ = station.waiting[0]
    c = PickPlace(f, "tool0", (wx, wy, station.rest_height(0))).start(sim)
    sim.run_until_done([c], 8)
    sim.reset(0)  # no hold()
    assert not sim.data.ctrl.any()
    for _ in range(2 * sim.controls_per_tick):
        sim.step_control()
    assert np.abs(f.arm_q() - ARM_HOME).max() < 2e-3
    assert f.torso_height() == pytest.approx(TORSO_HOME, abs=1e-3)
    assert float(np.abs(f.arm_qd()).max()) < 0.01


def test_parking_brake_holds_the_base_and_releases(scene):
    sim, station = scene
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    assert f.parked
    p0 = f.pose()
    wx, wy, _ = station.waiting[1]
    c = PickPlace(f, "tool0", (wx, wy, station.rest_height(0))).start(sim)
    sim.run_until_done([c], 8)
    assert c.status.value == "succeeded", c.reason
    x, y, yaw = f.pose()
    assert math.hypot(x - p0[0], y - p0[1]) < 1e-3 and abs(yaw - p0[2]) < 2e-3
    # released, the wheels drive the base
    f.unpark()
    assert not f.parked
    for _ in range(2 * sim.controls_per_tick):
        f.set_wheel_speeds(6.0, 6.0)
        sim.step_control()
    x1, y1, _ = f.pose()
    assert x1 - x > 0.2  # ~0.37 m/s forward for 2 s minus the spin-up
    f.park()
    assert f.parked


def test_set_pose_moves_the_brake_anchor():
    builder = WorldBuilder(size=(4.0, 4.0))
    add_tool_station(builder, (1.5, 1.5, 0.4), tools=("wrench",))
    sim = builder.build()
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    sim.set_robot_pose("fetch", 0.6, 3.0, -0.3)  # clear of the table
    f.hold()
    for _ in range(sim.controls_per_tick):
        sim.step_control()
    x, y, yaw = f.pose()
    assert (x, y) == pytest.approx((0.6, 3.0), abs=1e-3) and yaw == pytest.approx(-0.3, abs=2e-3)
    # a reset returns to the initial pose and the brake follows it there (no yank back)
    reset_with_fetch(sim, 0)
    for _ in range(sim.controls_per_tick):
        sim.step_control()
    x, y, yaw = f.pose()
    assert (x, y) == pytest.approx((1.5, 1.5), abs=1e-3) and yaw == pytest.approx(0.4, abs=2e-3)


def test_reset_and_runs_are_bitwise_reproducible(scene):
    sim, station = scene
    runs = []
    for _ in range(2):
        reset_with_fetch(sim, 3)
        f = sim.robot("fetch")
        wx, wy, _ = station.waiting[0]
        c = PickPlace(f, "tool0", (wx, wy, station.rest_height(0))).start(sim)
        sim.run_until_done([c], 8)
        runs.append((sim.data.qpos.copy(), sim.data.qvel.copy(), c.status, c.elapsed))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][2:] == runs[1][2:]


def test_command_helpers_clip_to_ranges(sim):
    f = sim.robot("fetch")
    f.set_gripper(5.0)
    assert sim.data.ctrl[f.finger_act[0]] == pytest.approx(0.05)
    f.set_gripper(-1.0)
    assert sim.data.ctrl[f.finger_act[0]] == 0.0
    f.set_torso(2.0)  # the torso command is an offset from TORSO_HOME
    assert sim.data.ctrl[f.torso_act] + TORSO_HOME == pytest.approx(0.386)
    f.command_arm(np.array(ARM_HOME) + 0.1)
    assert np.allclose(f.arm_command(), np.array(ARM_HOME) + 0.1)
    f.set_wheel_speeds(100.0, 50.0)
    left, right = sim.data.ctrl[list(f.wheel_act)]
    assert left == pytest.approx(f.max_wheel_speed) and right == pytest.approx(f.max_wheel_speed / 2)
    with pytest.raises(ValueError, match="shape"):
        f.set_arm_pose([0.0, 1.0])
