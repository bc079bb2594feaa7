"""Scenes for running one controller standalone (``macmujoco controller run``).

:data:`SCENES` maps a scene name to ``"module:function"``; the function is called as
``fn(seed=..., start=...)`` and returns a :class:`ControllerScene`. Domain scenes
(Box Pushing, Capture Target, Warehouse) register theirs here.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from macmujoco.checks import check_vector
from macmujoco.sim.compose import WorldBuilder
from macmujoco.sim.simulation import Simulation

#: scene name -> "module:function(seed: int, start: (x, y, yaw) | "random" | None)".
SCENES: dict[str, str] = {
    "empty": "macmujoco.sim.scenes:empty_scene",
    "table": "macmujoco.domains.warehouse.tool_table:table_controller_scene",
    "table_screwdriver": "macmujoco.domains.warehouse.tool_table:table_screwdriver_scene",
    "table_wrench": "macmujoco.domains.warehouse.tool_table:table_wrench_scene",
}


@dataclass
class ControllerScene:
    """A simulation ready for one controller.

    ``robot``: the default robot prefix; ``default_goals``: controller name -> the
    numbers its ``--goal`` takes when none is given (CLI units, see ``goal_help``);
    ``description``: one line for ``controller list``.
    """

    sim: Simulation
    robot: str
    default_goals: dict[str, list[float]] = field(default_factory=dict)
    description: str = ""


def scene_names() -> list[str]:
    return sorted(SCENES)


def make_scene(name: str, *, seed: int = 0,
               start: Sequence[float] | str | None = None) -> ControllerScene:
    """Build scene ``name`` (KeyError listing the valid names when unknown)."""
    if name not in SCENES:
        raise KeyError(f"unknown scene {name!r}; valid scenes: {scene_names()}")
    module, fn = SCENES[name].split(":")
    return getattr(importlib.import_module(module), fn)(seed=seed, start=start)


#: size (m) of the empty scene's arena and its default robot start (x m, y m, yaw rad).
EMPTY_SIZE = (4.0, 4.0)
EMPTY_START = (1.0, 1.0, 0.0)


def empty_scene(seed: int = 0, start: Sequence[float] | str | None = None) -> ControllerScene:
    """A 4 m x 4 m walled arena, TurtleBot ``tb0`` (default start (1, 1) facing east,
    x east / y north) and a light box ``box0`` (0.25 m, 0.5 kg) 0.6 m ahead of it.

    ``start``: (x m, y m, yaw rad), ``"random"`` (drawn from ``seed``; the box is then
    placed 0.6 m ahead of the robot when that fits), or None for the default.
    """
    world = WorldBuilder(size=EMPTY_SIZE)
    world.add_robot("tb0", EMPTY_START)
    world.add_object("box0", "objects/light_box.xml", (EMPTY_START[0] + 0.6, EMPTY_START[1], 0.0))
    sim = world.build()
    rng = sim.reset(seed)
    if start is not None:
        if isinstance(start, str):
            if start != "random":
                raise ValueError(f"start={start!r}: give x,y,yaw or 'random'")
            x, y = (float(v) for v in rng.uniform(0.5, EMPTY_SIZE[0] - 0.5, 2))
            start = (x, y, float(rng.uniform(-math.pi, math.pi)))

        x, y, yaw = check_vector("start", start, 3, "x m, y m, yaw rad")
        if not sim.in_bounds(x, y, 0.2):
            raise ValueError(f"start (x={x:g}, y={y:g}) is outside the arena {sim.bounds} "
                             f"(keep 0.2 m from the walls)")
        sim.set_robot_pose("tb0", x, y, yaw)
        bx, by = x + 0.6 * math.cos(yaw), y + 0.6 * math.sin(yaw)
        if sim.in_bounds(bx, by, 0.3):
            sim.set_free_pose("box0", bx, by, yaw)
        else:  # no room ahead: put the box out of the way in a far corner
            cx = 0.3 if x > EMPTY_SIZE[0] / 2 else EMPTY_SIZE[0] - 0.3
            cy = 0.3 if y > EMPTY_SIZE[1] / 2 else EMPTY_SIZE[1] - 0.3
            sim.set_free_pose("box0", cx, cy, 0.0)
        sim.mark_initial_state()  # this placement is what reset() returns to
    goals = {
        "go_to_pose": [3.0, 3.0, 90.0],
        "turn": [90.0],
        "drive_forward": [1.0],
        "push": [1.2],
        "wait": [2],
        "stay": [1],
    }
    return ControllerScene(sim, "tb0", goals,
                           "4 m x 4 m walled arena, one TurtleBot (tb0) and a light box (box0)")
