"""Robot-robot contacts are the explicit pair of the robots' bumper spheres (issue 15):
two TurtleBots driving into each other at full torque touch with a horizontal normal,
a shallow depth, and neither tips over."""

from __future__ import annotations

import math

import numpy as np

from macmujoco.sim import WorldBuilder


def test_two_turtlebots_bumper_to_bumper_touch_through_their_bumpers_only():
    world = WorldBuilder(size=(3.0, 3.0))
    world.add_robot("tb0", (1.3235, 1.5, 0.0))
    world.add_robot("tb1", (1.6765, 1.5, math.pi))  # shells 0.352 m across: just touching
    sim = world.build()
    m, d = sim.model, sim.data
    bumpers = {sim.index.id("geom", f"tb{i}/bumper") for i in (0, 1)}
    mine = [sim.robot(f"tb{i}").geom_ids for i in (0, 1)]
    assert m.npair == 1 and {int(m.pair_geom1[0]), int(m.pair_geom2[0])} == bumpers
    seen = 0
    for _ in range(20):  # 2 s, both at full wheel speed command into each other
        for i in (0, 1):
            sim.robot(f"tb{i}").set_wheel_speeds(30.0, 30.0)
        sim.step_control()
        for k in range(d.ncon):
            a, b = (int(g) for g in d.contact.geom[k])
            if (a in mine[0] and b in mine[1]) or (a in mine[1] and b in mine[0]):
                assert {a, b} == bumpers
                assert abs(float(d.contact.frame[k][2])) < 0.05  # the normal is horizontal
                assert -float(d.contact.dist[k]) < 0.01
                seen += 1
        for i in (0, 1):
            # (pressing at full torque pitches them a few degrees on their sprung casters)
            assert math.degrees(sim.robot(f"tb{i}").tilt()) < 10.0
    assert seen > 0
    assert np.isfinite(d.qacc).all()
