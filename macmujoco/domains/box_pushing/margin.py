"""The big box's physical margin, probed directly (issue 15): scenes with the box's mass
and friction and the robots' mass scaled, robots placed below the box, full-torque
drives, and how far the box moved.

Used by ``tests/domains/box_pushing/test_big_box_margin.py`` (the corners that hold) and
``python -m eval.bench.big_box_margin`` (every case, including those that do not).
Units: metres, degrees, seconds.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco

from macmujoco.domains.box_pushing.macros import BoxPush
from macmujoco.domains.box_pushing.mujoco_env import BoxPushingEnv

#: the one-factor corners of the validated range: (box mass, box friction, robot mass).
CORNERS: tuple[tuple[float, float, float], ...] = (
    (0.8, 1.0, 0.8), (1.0, 0.8, 1.2), (1.2, 1.0, 0.8), (1.0, 1.2, 1.2))
#: the distance (m) from contact to the robot's centre when touching the box's face.
CONTACT_GAP = 0.1765


def scaled_scene(box_mass: float = 1.0, box_friction: float = 1.0, robot_mass: float = 1.0,
                 grid_size: int = 6, physics_timestep: float | None = None) -> Any:
    """A MuJoCo Box Pushing env, reset with seed 0, with the big box's mass and inertia
    times ``box_mass``, its sliding friction times ``box_friction`` and both robots'
    masses and inertias times ``robot_mass`` (the model is changed in place).
    ``physics_timestep`` (s): another physics step than the scene's default, also one
    outside the validated ones (a probe of what a larger step does; it warns)."""
    for name, v in (("box_mass", box_mass), ("box_friction", box_friction),
                    ("robot_mass", robot_mass)):
        if not v > 0:
            raise ValueError(f"{name}={v!r} must be a positive factor")
    clock = {} if physics_timestep is None else {"physics_timestep": physics_timestep,
                                                 "allow_unvalidated_timestep": True}
    env = BoxPushingEnv(grid_size=grid_size, **clock)
    env.reset(seed=0)
    m, world = env.sim.model, env.world
    big = world._big_body
    m.body_mass[big] *= box_mass
    m.body_inertia[big] *= box_mass
    for g in world.big_geoms:
        m.geom_friction[g][0] *= box_friction
    for robot in world.robots:
        for b in robot.body_ids:
            m.body_mass[b] *= robot_mass
            m.body_inertia[b] *= robot_mass
    mujoco.mj_setConst(m, env.sim.data)
    return env


def place_below_big_box(env: Any, robots: tuple[int, ...], at_waypoint: bool
                        ) -> tuple[float, float, float]:
    """Robots facing north below the big box's halves (robot k of ``robots`` at half k),
    touching its face or at their Move_to_big_box waypoints; with one robot the other
    is parked in a corner. Returns the box's start pose (x m, y m, yaw rad)."""
    sim, world = env.sim, env.world
    x0, y0, yaw0 = world.box_pose(2)
    depth = env.spec.big_box_size[1]
    for k, i in enumerate(robots):
        x = x0 + (k - 0.5) * env.grid.cell
        y = world.waypoint(2 + k, i)[1] if at_waypoint else y0 - depth / 2 - CONTACT_GAP
        sim.set_robot_pose(f"tb{i}", x, y, 0.5 * math.pi)
    if len(robots) == 1:
        sim.set_robot_pose(f"tb{1 - robots[0]}", 0.3, 0.3, 0.0)
    return x0, y0, yaw0


def drive_full_torque(env: Any, robots: tuple[int, ...], seconds: float = 3.0) -> None:
    """Command the wheel speed limit to both wheels of ``robots`` for ``seconds`` of
    control updates: a robot held back by the box stalls its motors at full torque."""
    for _ in range(round(seconds / env.sim.control_period)):
        for i in robots:
            robot = env.world.robots[i]
            robot.set_wheel_speeds(robot.max_wheel_speed, robot.max_wheel_speed)
        env.sim.step_control()


def big_box_motion(env: Any, start: tuple[float, float, float]) -> tuple[float, float]:
    """How far the big box has moved (m) and turned (degrees) since ``start``."""
    x, y, yaw = env.world.box_pose(2)
    return math.hypot(x - start[0], y - start[1]), math.degrees(abs(yaw - start[2]))


def push_alone_from_waypoint(env: Any, seconds: float = 5.0) -> tuple[Any, tuple[float, float]]:
    """Robot 0 runs the Push macro-action alone from its Move_to_big_box waypoint (the
    teammate parked) for at most ``seconds`` of ticks; returns the finished controller
    (its ``outcome`` and ``penalty``) and the box's (displacement m, turn degrees)."""
    start = place_below_big_box(env, (0,), at_waypoint=True)
    w = env.world
    push = BoxPush(w.robots[0], w, 0, big_box_geoms=w.big_geoms,
                   teammate_geoms=w.robot_geoms[1]).start(env.sim)
    env.sim.run_until_done([push], max(1, round(seconds / env.sim.decision_tick)))
    return push, big_box_motion(env, start)
