"""Simulation core: scene composition (PyMJCF), robot entities and :class:`Simulation`.

Typical use::

    from macmujoco.sim import WorldBuilder
    world = WorldBuilder(size=(4.0, 4.0))
    world.add_robot("tb0", pose=(1.0, 1.0, 0.0))
    world.add_object("box0", "objects/light_box.xml", pose=(2.0, 1.0, 0.0))
    sim = world.build(physics_timestep=0.01, control_period=0.1, decision_tick=1.0)
    tb = sim.robot("tb0")
"""

from macmujoco.sim.compose import ROBOTS, WALL_NAMES, WorldBuilder, box_model, load_model
from macmujoco.sim.fetch import Fetch
from macmujoco.sim.robots import RobotHandle, TurtleBot
from macmujoco.sim.simulation import DEFAULT_CLOCKS, STATE_SPEC, SimState, Simulation, check_clocks

__all__ = [
    "DEFAULT_CLOCKS",
    "ROBOTS",
    "STATE_SPEC",
    "WALL_NAMES",
    "Fetch",
    "RobotHandle",
    "SimState",
    "Simulation",
    "TurtleBot",
    "WorldBuilder",
    "box_model",
    "check_clocks",
    "load_model",
]
