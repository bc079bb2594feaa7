"""Simulation core: composition, clocks, determinism, save/restore, instability checks."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401
from macmujoco.controllers.mobile import GoToPose, Turn
from macmujoco.errors import SimulationInstabilityError
from macmujoco.sim import DEFAULT_CLOCKS, Simulation, WorldBuilder, check_clocks


def two_robot_world(**clocks) -> Simulation:
    world = WorldBuilder(size=(4.0, 3.0))
    world.add_robot("tb0", (1.0, 1.0, 0.0))
    world.add_robot("tb1", (3.0, 2.0, math.pi))
    world.add_object("box0", "objects/light_box.xml", (2.0, 1.0, 0.0))
    return world.build(**clocks)


# ---------------------------------------------------------------- composition
def test_composition_prefixes_walls_cameras_and_lookups():
    sim = two_robot_world()
    idx = sim.index
    for name in ("tb0/base", "tb1/base", "box0/box", "tb0/wheel_left"):
        assert idx.has("body", name)
    assert set(idx.names("camera")) >= {"overview", "perspective"}
    assert len(sim.wall_geoms) == 4
    assert sim.bounds == (0.0, 0.0, 4.0, 3.0)
    assert sorted(sim.robots) == ["tb0", "tb1"]
    x, y, yaw = sim.robot("tb1").pose()
    assert (x, y) == pytest.approx((3.0, 2.0)) and abs(abs(yaw) - math.pi) < 1e-9
    assert sim.body_pose("box0/box")[:2] == pytest.approx((2.0, 1.0))
    # the two robots' geoms are disjoint sets
    assert not sim.robot("tb0").geom_ids & sim.robot("tb1").geom_ids
    # rendering is cheap: no shadows
    assert sim.model.vis.quality.shadowsize == 0
    assert all(not sim.model.light_castshadow[i] for i in range(sim.model.nlight))
    with pytest.raises(KeyError, match="tb0/base"):
        idx.id("body", "tb0/nope")
    with pytest.raises(KeyError, match=r"robots in this scene: \['tb0', 'tb1'\]"):
        sim.robot("tb7")


def test_composition_rejects_bad_input():
    world = WorldBuilder(size=(2.0, 2.0))
    world.add_robot("tb0", (0.5, 0.5, 0.0))
    with pytest.raises(ValueError, match="already used"):
        world.add_robot("tb0", (1.5, 1.5, 0.0))
    with pytest.raises(KeyError, match="valid kinds"):
        world.add_robot("tb1", (1.5, 1.5, 0.0), kind="hovercraft")
    with pytest.raises(ValueError, match="pose"):
        world.add_robot("tb1", (1.5, math.nan, 0.0))
    with pytest.raises(ValueError, match="size"):
        WorldBuilder(size=(0.0, 2.0))


# --------------------------------------------------------------------- clocks
def test_clocks_are_validated_and_derived():
    assert check_clocks(0.01, 0.1, 1.0) == (10, 10)
    assert check_clocks(0.002, 0.02, 0.5) == (10, 25)
    with pytest.raises(ValueError, match=r"control_period=0.015 s .* physics_timestep=0.01"):
        check_clocks(0.01, 0.015, 1.0)
    with pytest.raises(ValueError, match=r"decision_tick=1.0 s .* control_period=0.3"):
        check_clocks(0.01, 0.3, 1.0)
    with pytest.raises(ValueError, match="physics_timestep"):
        check_clocks(-0.01, 0.1, 1.0)
    with pytest.raises(ValueError, match="decision_tick"):
        check_clocks(0.01, 0.1, math.inf)
    sim = two_robot_world(physics_timestep=0.005, control_period=0.05, decision_tick=0.5)
    assert (sim.substeps, sim.controls_per_tick) == (10, 10)
    assert sim.model.opt.timestep == 0.005
    sim.run_tick()
    assert sim.tick == 1 and sim.time == pytest.approx(0.5)
    with pytest.raises(ValueError, match="control_period"):
        two_robot_world(control_period=0.025)
    assert DEFAULT_CLOCKS["decision_tick"] == 1.0


# ---------------------------------------------------------------- determinism
def _episode(sim: Simulation, seed: int) -> np.ndarray:
    rng = sim.reset(seed)
    goals = rng.uniform(0.5, 2.5, (2, 2))
    c0 = GoToPose(sim.robot("tb0"), (goals[0, 0], goals[0, 1], 0.5)).start(sim)
    c1 = Turn(sim.robot("tb1"), angle=1.2).start(sim)
    states = []
    for _ in range(6):
        sim.run_tick([c0, c1])
        states.append(np.concatenate([sim.data.qpos, sim.data.qvel, sim.data.sensordata]))
    return np.array(states)


def test_same_seed_same_commands_bitwise_identical():
    a = _episode(two_robot_world(), 3)
    b = _episode(two_robot_world(), 3)
    assert np.array_equal(a, b)
    sim = two_robot_world()
    first = _episode(sim, 3)
    _episode(sim, 5)  # something else in between
    again = _episode(sim, 3)
    assert np.array_equal(first, again)
    assert not np.array_equal(first, _episode(sim, 4))  # the seed matters


def test_save_restore_is_bitwise_with_controllers():
    sim = two_robot_world()
    sim.reset(0)
    c0 = GoToPose(sim.robot("tb0"), (3.0, 2.0, 1.0)).start(sim)
    c1 = Turn(sim.robot("tb1"), angle=-2.0).start(sim)
    for _ in range(2):
        sim.run_tick([c0, c1])
    saved = sim.get_state(extra={"c0": c0.get_state(), "c1": c1.get_state()})
    assert saved.extra["c0"]["_progress"] is not c0._progress  # a deep copy
    for _ in range(3):
        sim.run_tick([c0, c1])
    want = (sim.data.qpos.copy(), sim.data.qvel.copy(), sim.tick, c0.status, c1.status)
    sim.set_state(saved)
    c0.set_state(saved.extra["c0"])
    c1.set_state(saved.extra["c1"])
    assert sim.tick == 2
    for _ in range(3):
        sim.run_tick([c0, c1])
    got = (sim.data.qpos, sim.data.qvel, sim.tick, c0.status, c1.status)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert got[2:] == want[2:]
    with pytest.raises(ValueError, match="SimState"):
        sim.set_state("not a state")


def test_mark_initial_state_changes_what_reset_returns_to():
    sim = two_robot_world()
    sim.set_robot_pose("tb0", 2.5, 2.0, 1.0)
    sim.mark_initial_state()
    sim.robot("tb0").set_twist(0.5, 0.0)
    sim.run_tick()
    sim.reset(1)
    assert sim.robot("tb0").pose() == pytest.approx((2.5, 2.0, 1.0))
    assert sim.tick == 0 and sim.time == 0.0 and not sim.data.ctrl.any()


# ---------------------------------------------------------------- instability
def test_nan_injection_raises_with_tick_time_and_what():
    sim = two_robot_world()
    sim.run_tick()
    sim.run_tick()
    sim.data.qvel[3] = math.nan
    with pytest.raises(SimulationInstabilityError) as info:
        sim.run_tick()
    err = info.value
    assert err.tick == 2 and err.time == pytest.approx(2.0)
    assert "mjWARN_BADQ" in err.what  # MuJoCo flagged the non-finite state


def test_absurd_timestep_is_detected():
    world = WorldBuilder(size=(4.0, 4.0))
    world.add_robot("tb0", (2.0, 2.0, 0.0))
    # the robot is dropped from 1 m onto the box at a 0.5 s timestep
    world.add_object("box0", "objects/light_box.xml", (2.0, 2.0, 0.0))
    sim = world.build(physics_timestep=0.5, control_period=0.5, decision_tick=1.0)
    sim.data.qpos[2] = 1.0
    sim.data.qvel[:] = 50.0
    sim.forward()
    with pytest.raises(SimulationInstabilityError, match="simulation unstable at tick"):
        for _ in range(20):
            sim.robot("tb0").set_twist(1.0, 5.0)
            sim.run_tick()


def test_physics_runs_in_nstep_chunks():
    """One control period = exactly `substeps` physics steps (time advances by it)."""
    sim = two_robot_world()
    t0 = sim.data.time
    sim.step_control()
    assert sim.data.time - t0 == pytest.approx(sim.control_period)
    assert sim.substeps == round(sim.control_period / sim.physics_timestep)
    # derived data describe the current state (mj_step1 after the chunk)
    xpos = sim.data.xpos.copy()
    mujoco.mj_forward(sim.model, sim.data)
    assert np.array_equal(xpos, sim.data.xpos)


def test_benchmark_script_writes_the_figures(tmp_path):
    import json

    from eval.bench.sim import main

    out = tmp_path / "bench.json"
    assert main(["--seconds", "4", "--repeats", "1", "--frames", "4", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for key in ("mj_steps_per_s", "real_time_factor", "overhead_ratio",
                "render_fps_320x240", "render_fps_640x480"):
        assert figures[key] > 0, key
    assert figures["replay_matches_loop"] is True  # the raw replay is the same trajectory
    assert figures["real_time_factor"] == pytest.approx(
        figures["mj_steps_per_s"] * figures["physics_timestep"])
    assert main(["--env", "Nope-v0"]) == 2
