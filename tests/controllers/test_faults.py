"""Honest termination: a tipped-over robot, a robot outside the arena and a lost grasp
end the macro-action FAILED with their own reasons (not "blocked: no progress")."""

from __future__ import annotations

import numpy as np

import macmujoco
from macmujoco.controllers.arm import Grasp, Place
from macmujoco.controllers.mobile import DriveForward, GoToPose, Wait
from macmujoco.domains.warehouse.tool_table import table_scene
from macmujoco.sim.fetch import reset_with_fetch
from macmujoco.status import FAULTS, Outcome, Status, describe_status
from tests.controllers.test_controllers import arena


def shove(sim, body: str, force: tuple[float, float, float], until: float) -> None:
    """Push ``body`` with ``force`` (N, world frame) from now until simulated time ``until``."""
    b = sim.index.id("body", body)

    def hook(s) -> None:
        s.data.xfrc_applied[b, :3] = force if s.data.time < until else 0.0

    sim.control_hooks.append(hook)
    hook(sim)


def test_a_90_newton_sideways_shove_tips_a_turtlebot_over():
    sim = arena()
    shove(sim, "tb0/", (0.0, 90.0, 0.0), until=0.1)  # 90 N for 0.1 s, sideways (+y)
    c = Wait(sim.robot("tb0"), duration=3.0).start(sim)
    sim.run_until_done([c], 5)
    assert c.status is Status.FAILED and c.reason.startswith("tipped over"), c.reason
    assert c.outcome.fault == "tipped over"
    assert c.elapsed < 1.5  # it ends as it tips, not at the end of the wait
    # a later macro-action of the tipped robot ends at once, with the same reason
    sim.control_hooks.clear()
    g = GoToPose(sim.robot("tb0"), (2.0, 2.0)).start(sim)
    sim.run_tick([g])
    assert g.status is Status.FAILED and g.reason.startswith("tipped over")
    assert g.updates == 1


def test_a_gentle_shove_does_not_tip_it():
    sim = arena()
    shove(sim, "tb0/", (0.0, 30.0, 0.0), until=0.1)
    c = Wait(sim.robot("tb0"), duration=2.0).start(sim)
    sim.run_until_done([c], 4)
    assert c.status is Status.SUCCEEDED, c.reason


def test_a_robot_outside_the_arena_reports_it():
    sim = arena()  # walls around [0, 4] x [0, 4] m
    sim.set_robot_pose("tb0", -0.6, 1.0, 0.0)  # beyond the west wall
    c = DriveForward(sim.robot("tb0"), distance=0.5).start(sim)
    sim.run_tick([c])
    assert c.status is Status.FAILED and c.reason.startswith("left the arena"), c.reason
    assert "x=-0.60" in c.reason
    sim.set_robot_pose("tb0", 1.0, 1.0, 0.0)  # back inside: it acts again
    c = DriveForward(sim.robot("tb0"), distance=0.3).start(sim)
    sim.run_until_done([c], 5)
    assert c.status is Status.SUCCEEDED, c.reason


def test_knocking_the_tool_out_of_the_gripper_is_a_lost_grasp():
    sim, station = table_scene("hammer")
    reset_with_fetch(sim, 1)
    f = sim.robot("fetch")
    g = Grasp(f, "tool0").start(sim)
    sim.run_until_done([g], 5)
    assert g.status is Status.SUCCEEDED, g.reason
    wx, wy, _ = station.waiting[0]
    p = Place(f, "tool0", (wx, wy, station.rest_height(0))).start(sim)
    sim.run_tick([p])
    assert p.status is Status.RUNNING and p.phase == "carry"
    # the hammer is knocked out of the fingers mid-carry: it lands on the other
    # waiting spot (placed there at rest: a blow hard enough to tear it out of the pads'
    # squeeze would make the contact solver diverge in one control period)
    x, y, _ = station.waiting[1]
    sim.set_free_pose("tool0", x, y, 0.0, z=station.rest_height(0))
    sim.run_until_done([p], 4)
    assert p.status is Status.FAILED and p.reason.startswith("lost grasp"), p.reason
    assert p.outcome.fault == "lost grasp"


def test_outcome_fault_names_only_failures_for_a_fault():
    assert Outcome(Status.FAILED, "tipped over (tilt 60 deg > 30 deg)").fault == "tipped over"
    assert Outcome(Status.FAILED, "blocked: no progress").fault is None
    assert Outcome(Status.SUCCEEDED, "lost grasp").fault is None
    assert FAULTS == ("tipped over", "left the arena", "lost grasp")


def test_the_env_reports_a_tipped_robot_in_mac_reason():
    env = macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4)
    env.reset(seed=0)
    shove(env.sim, "tb0/", (90.0, 0.0, 0.0), until=0.1)
    stay = {"robot_0": 7, "robot_1": 7}
    _, _, _, _, infos = env.step(stay)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert env.reason("robot_0").startswith("tipped over")
    assert describe_status(infos["robot_1"]["mac_status"]) == "succeeded"
    env.sim.control_hooks.clear()
    _, _, _, _, infos = env.step(stay)  # still lying there: its next action fails at once
    assert env.reason("robot_0").startswith("tipped over")
    assert np.isfinite(env.state()).all()
