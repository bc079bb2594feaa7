"""Arm controllers of the Fetch: IK accuracy, reaching, grasping and placing the three
tools, a pass into a TurtleBot basket, failure reasons, timeouts and bad inputs."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401
from macmujoco.controllers import controller_class
from macmujoco.controllers.arm import Grasp, PassToBasket, PickPlace, Place, ReachPose
from macmujoco.domains.warehouse.tool_table import TOOLS, table_scene
from macmujoco.sim.fetch import reset_with_fetch, top_down_quat
from macmujoco.sim.kinematics import (
    JointTrajectory,
    PathTrajectory,
    TimeScaling,
    _solve_linear,
    as_vector,
)
from macmujoco.sim.scenes import make_scene
from macmujoco.status import Status


@pytest.fixture(scope="module", params=sorted(TOOLS))
def tool_scene(request):
    sim, station = table_scene(request.param)
    return request.param, sim, station


@pytest.fixture(scope="module")
def hammer():
    return table_scene("hammer")


def _tool_pos(sim):
    return sim.data.xpos[sim.index.id("body", "tool0/")].copy()


def _run(sim, ctrl, ticks=10):
    ctrl.start(sim)
    sim.run_until_done([ctrl], ticks)
    return ctrl


# ----------------------------------------------------------------- kinematics
def test_ik_reaches_targets_accurately(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    targets = [(*station.storage[i][:2], 0.62) for i in range(3)] + [
        (*station.waiting[i][:2], 0.60) for i in range(2)]
    for k, p in enumerate(targets):
        quat = top_down_quat(0.3 * k)
        res = f.chain.solve(sim.data.qpos, np.array(p), quat, pos_tol=1e-3, rot_tol=1e-2)
        assert res.success, (p, res)
        pos, q = f.chain.forward(sim.data.qpos, res.q)
        assert np.linalg.norm(pos - p) < 1e-3
        assert abs(abs(float(np.dot(q, quat))) - 1.0) < 1e-4  # same rotation
        assert np.all(res.q >= f.chain.lower - 1e-9) and np.all(res.q <= f.chain.upper + 1e-9)
    # the simulation's own state is untouched by IK (scratch MjData)
    assert np.allclose(f.arm_q(), sim.data.qpos[f.arm_qpos_adr])


def test_ik_linear_solve_and_vector_checks_match_numpy():
    """The IK loop's shortcuts give numpy's numbers bit for bit: ``_solve_linear`` is
    ``np.linalg.solve`` (and raises as it does on a singular matrix); ``as_vector``
    returns a valid float64 vector itself and still refuses NaN, inf and bad shapes."""
    rng = np.random.default_rng(0)
    for rows in (3, 6):
        for _ in range(200):
            jac = rng.normal(size=(rows, 7))
            a = jac @ jac.T + np.eye(rows) * 4e-4
            b = rng.normal(size=rows)
            assert np.array_equal(_solve_linear(a, b), np.linalg.solve(a, b))
    with pytest.raises(np.linalg.LinAlgError):
        _solve_linear(np.zeros((3, 3)), np.ones(3))
    v = np.array([0.1, 0.2, 0.3])
    assert as_vector(v, 3, "p") is v
    for bad, match in ((np.array([0.1, np.nan, 0.3]), "finite"), (np.array([np.inf, 0, 0]), "finite"),
                       (np.zeros(4), "shape"), ([0.1, 0.2, 0.3], None)):
        if match is None:
            assert np.array_equal(as_vector(bad, 3, "p"), v)
        else:
            with pytest.raises(ValueError, match=match):
                as_vector(bad, 3, "p")


def test_trajectories_respect_joint_limits():
    vmax = np.array([1.0, 2.0, 1.5])
    amax = np.array([4.0, 6.0, 5.0])
    traj = JointTrajectory(np.zeros(3), np.array([1.2, -0.4, 0.0]), 2.0, vmax, amax)
    ts = np.linspace(traj.t0 - 0.1, traj.t1 + 0.1, 2001)
    qs = np.array([traj.sample(t)[0] for t in ts])
    vs = np.array([traj.sample(t)[1] for t in ts])
    assert np.allclose(qs[0], 0.0) and np.allclose(qs[-1], [1.2, -0.4, 0.0])
    assert np.all(np.abs(vs) <= vmax * 1.001)
    acc = np.diff(vs, axis=0) / np.diff(ts)[:, None]
    assert np.all(np.abs(acc) <= amax * 1.02)
    assert np.allclose(np.gradient(qs[:, 0], ts)[5:-5], vs[5:-5, 0], atol=2e-3)
    # the velocity limit binds for this long move: ~1.2 s of cruise plus the ramps
    assert 1.2 < traj.duration < 1.8
    path = PathTrajectory(np.array([[0, 0, 0], [0.3, 0.2, 0], [0.9, 0.1, 0.2], [1.0, 0.0, 0.5]]),
                          0.0, vmax, amax)
    ts = np.linspace(0.0, path.t1, 2001)
    vs = np.array([path.sample(t)[1] for t in ts])
    assert np.all(np.abs(vs) <= vmax * 1.001)
    assert np.allclose(path.sample(path.t1)[0], [1.0, 0.0, 0.5])
    scale = TimeScaling(np.array([0.01]), 0.0, np.array([1.0]), np.array([1.0]), 0.3)
    assert scale.duration == pytest.approx(0.3) and scale(0.3) == (1.0, 0.0)


# -------------------------------------------------------------------- reach
def test_reach_pose_reaches_within_tolerance(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    target = np.array([*station.storage[2][:2], 0.72])
    quat = top_down_quat(1.0)
    c = _run(sim, ReachPose(f, target, quat, pos_tol=0.01, rot_tol=0.05), 5)
    assert c.status is Status.SUCCEEDED, c.reason
    pos, mat = f.grip_pose()
    assert np.linalg.norm(pos - target) <= 0.01
    assert c.frame_error(target, quat)[1] <= 0.05
    assert c.elapsed < 3.0


def test_unreachable_target_fails_with_reason(hammer):
    sim, _ = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    q0 = f.arm_command()
    c = _run(sim, ReachPose(f, (3.0, 1.5, 0.8)), 2)
    assert c.status is Status.FAILED
    assert "out of reach" in c.reason and "m /" in c.reason
    assert np.allclose(f.arm_command(), q0)  # the arm did not move


def test_reach_times_out_when_blocked(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    # straight into the table top: IK finds it (no collisions in IK), physics stops it
    x, y, _ = station.storage[0]
    c = _run(sim, ReachPose(f, (x, y, station.table_height - 0.08), top_down_quat(0.0),
                            settle_time=0.5), 6)
    assert c.status is Status.TIMED_OUT, c.reason
    assert "did not settle" in c.reason


def test_max_duration_ends_timed_out(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    c = _run(sim, PickPlace(f, "tool0", station.waiting[0], max_duration=0.5), 3)
    assert c.status is Status.TIMED_OUT and "0.5 s" in c.reason
    assert c.elapsed == pytest.approx(0.5, abs=sim.control_period + 1e-9)


# ---------------------------------------------------------- grasp and place
def test_grasp_and_place_each_tool_on_the_table(tool_scene):
    name, sim, station = tool_scene
    reset_with_fetch(sim, 1)
    f = sim.robot("fetch")
    z0 = _tool_pos(sim)[2]
    g = _run(sim, Grasp(f, "tool0"), 5)
    assert g.status is Status.SUCCEEDED, (name, g.reason)
    assert _tool_pos(sim)[2] - z0 > 0.03  # it rose with the gripper
    fl, fr = f.pad_contacts(g.obj.mask)
    assert fl >= 5.0 and fr >= 5.0
    wx, wy, _ = station.waiting[0]
    target = (wx, wy, station.rest_height(0))
    p = _run(sim, Place(f, "tool0", target), 6)
    assert p.status is Status.SUCCEEDED, (name, p.reason)
    pos = _tool_pos(sim)
    assert math.hypot(pos[0] - wx, pos[1] - wy) <= 0.03
    assert pos[2] == pytest.approx(target[2], abs=0.005)  # lying flat on the table
    assert f.pad_contacts(g.obj.mask) == (0.0, 0.0)
    assert g.elapsed + p.elapsed < 6.0  # a Search_Tool fits its 6 ticks


def test_pass_into_the_turtlebot_basket(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 2)
    f = sim.robot("fetch")
    basket = sim.data.site_xpos[sim.index.id("site", "tb0/basket")].copy()
    c = _run(sim, PassToBasket(f, "tool0", basket), 8)
    assert c.status is Status.SUCCEEDED, c.reason
    pos = _tool_pos(sim)
    assert np.abs(pos[:2] - basket[:2]).max() < 0.06  # inside the 0.18 m basket
    assert 0.22 < pos[2] < 0.25  # on the basket floor, not on the rim
    tb = sim.robot("tb0")
    assert pos[2] > tb.height + 0.2
    assert c.elapsed < 5.0


def test_grasp_fails_when_the_object_cannot_be_lifted(hammer):
    sim, _ = hammer
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    body = sim.index.id("body", "tool0/tool")
    m = sim.model
    mass, inertia = float(m.body_mass[body]), m.body_inertia[body].copy()
    # 8 kg (78 N): beyond what 2 x 15 N of squeeze at friction 1.2 holds; the inertia
    # is scaled alike and the derived constants recomputed on a scratch MjData
    m.body_mass[body], m.body_inertia[body] = 8.0, inertia * (8.0 / mass)
    mujoco.mj_setConst(m, mujoco.MjData(m))
    try:
        g = _run(sim, Grasp(f, "tool0"), 6)
    finally:
        m.body_mass[body], m.body_inertia[body] = mass, inertia
        mujoco.mj_setConst(m, mujoco.MjData(m))
    assert g.status is Status.FAILED
    assert "rose only" in g.reason or "slipped" in g.reason, g.reason


def test_grasp_fails_when_the_tool_is_out_of_reach(hammer):
    sim, _ = hammer
    reset_with_fetch(sim, 0)
    sim.set_free_pose("tool0", 2.6, 2.6, 0.0, z=0.012)  # on the floor, far away
    g = _run(sim, Grasp(sim.robot("fetch"), "tool0"), 2)
    assert g.status is Status.FAILED and "out of reach" in g.reason


def test_place_fails_when_not_holding(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 0)
    p = _run(sim, Place(sim.robot("fetch"), "tool0", station.waiting[0]), 2)
    assert p.status is Status.FAILED and "not holding" in p.reason


# --------------------------------------------------------------- bad input
@pytest.mark.parametrize("position", [(np.nan, 1.0, 0.5), (1.0, 2.0), "abc", (1, 2, 3, 4)])
def test_bad_reach_targets_raise(hammer, position):
    sim, _ = hammer
    with pytest.raises(ValueError, match="position"):
        ReachPose(sim.robot("fetch"), position)


def test_bad_arguments_raise(hammer):
    sim, station = hammer
    f = sim.robot("fetch")
    with pytest.raises(ValueError, match="quat"):
        ReachPose(f, (1.0, 1.0, 0.8), (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="quat"):
        ReachPose(f, (1.0, 1.0, 0.8), (1.0, np.inf, 0.0, 0.0))
    with pytest.raises(ValueError, match="pos_tol"):
        ReachPose(f, (1.0, 1.0, 0.8), pos_tol=-1.0)
    with pytest.raises(ValueError, match="speed_scale"):
        ReachPose(f, (1.0, 1.0, 0.8), speed_scale=2.0)
    with pytest.raises(ValueError, match="target"):
        Place(f, "tool0", (1.0, np.nan, 0.6))
    with pytest.raises(ValueError, match="yaw"):
        Place(f, "tool0", (1.0, 1.0, 0.6), yaw=math.nan)
    with pytest.raises(ValueError, match="obj"):
        Grasp(f, "")
    with pytest.raises(ValueError, match="Fetch"):
        Grasp(sim.robot("tb0"), "tool0")
    with pytest.raises(KeyError, match="tool9"):
        Grasp(f, "tool9").start(sim)
    with pytest.raises(ValueError, match="free joint"):
        Grasp(f, "table").start(sim)


def test_cli_scene_and_registry(tmp_path):
    scene = make_scene("table_wrench", seed=4)
    assert scene.robot == "fetch"
    cls = controller_class("pick_place")
    c = cls.from_goal(scene.sim.robot("fetch"), scene.default_goals["pick_place"])
    c.start(scene.sim)
    scene.sim.run_until_done([c], 8)
    assert c.status is Status.SUCCEEDED, c.reason
    with pytest.raises(ValueError, match="x y z"):
        controller_class("place").from_goal(scene.sim.robot("fetch"), [1.0])
    # seeds move the tool (deterministically)
    a = make_scene("table", seed=1).sim
    b = make_scene("table", seed=1).sim
    c2 = make_scene("table", seed=2).sim
    pa, pb, pc = (_tool_pos(s) for s in (a, b, c2))
    assert np.array_equal(pa, pb) and not np.allclose(pa, pc)


def test_rotated_station_and_physics_queries():
    from macmujoco.domains.warehouse.tool_table import add_tool_station, in_basket, tools_near
    from macmujoco.sim import WorldBuilder

    builder = WorldBuilder(size=(4.0, 4.0))
    station = add_tool_station(builder, (2.0, 1.2, 1.2), tools=("screwdriver", "hammer"))
    px, py, pyaw = station.pass_spots[1]
    builder.add_robot("tb1", (px, py, pyaw), kind="turtlebot")
    sim = builder.build()
    reset_with_fetch(sim, 0)
    f = sim.robot("fetch")
    assert tools_near(sim, station, station.storage[0], 0.02) == [0]
    assert tools_near(sim, station, station.waiting[0]) == []
    wx, wy, _ = station.waiting[0]
    c = _run(sim, PickPlace(f, "tool1", (wx, wy, station.rest_height(1))), 8)
    assert c.status is Status.SUCCEEDED, c.reason
    assert tools_near(sim, station, station.waiting[0]) == [1]
    assert not in_basket(sim, "tool1", "tb1")
    basket = sim.data.site_xpos[sim.index.id("site", "tb1/basket")].copy()
    c = _run(sim, PassToBasket(f, "tool1", basket), 8)
    assert c.status is Status.SUCCEEDED, c.reason
    assert in_basket(sim, "tool1", "tb1") and not in_basket(sim, "tool0", "tb1")


def test_save_restore_mid_motion_is_bitwise(hammer):
    sim, station = hammer
    reset_with_fetch(sim, 5)
    f = sim.robot("fetch")
    wx, wy, _ = station.waiting[1]
    c = PickPlace(f, "tool0", (wx, wy, station.rest_height(0))).start(sim)
    sim.run_tick([c])
    sim.run_tick([c])
    snap, cstate = sim.get_state(), c.get_state()
    sim.run_until_done([c], 8)
    end_a = (sim.data.qpos.copy(), c.status, c.elapsed, c.reason)
    sim.set_state(snap)
    c.set_state(cstate)
    assert c.current.name in ("grasp", "place") and not c.done
    sim.run_until_done([c], 8)
    end_b = (sim.data.qpos.copy(), c.status, c.elapsed, c.reason)
    assert np.array_equal(end_a[0], end_b[0]) and end_a[1:] == end_b[1:]
