"""Tools dropped onto the floor: how deep the first touch overlaps at a physics step.

``python -m eval.bench.tool_drop [--heights H ...] [--timesteps DT ...] [--phases N] [--json PATH]``

The random-policy contacts benchmark (:mod:`eval.bench.contacts`) counts a Warehouse
episode as *deep* when a contact overlaps more than 1 cm, and most that it finds are
tools the random policy drops onto the floor. This probe isolates that impact. In the
MuJoCo Warehouse scene (reset with seed 0), each tool in turn is put at rest on open
floor (:data:`SPOT`), at its table yaw, with its lowest point ``h`` m above the floor,
and let fall for :data:`FALL_S` simulated seconds with no controller running; every
physics step is checked. Collision detection is discrete: the step before the touch
ends somewhere above the floor and the next one carries the tool up to ``v dt`` past it
before the contact is seen. So each height is dropped ``--phases`` times, raised by
``i / N`` of one step's fall (``i = 0 .. N - 1``), which spreads where in a step the
floor is crossed. Per tool, height and physics step (s):

``impact_speed_m_s``
    the tool's speed at the last step before it touched the floor (mean over the
    phases; a free fall: about ``sqrt(2 g h)``);
``step_fall_m``
    how far it falls in one physics step at that speed (``v dt``: the deepest overlap
    that detection alone allows);
``depth_max_m``, ``depth_mean_m``
    the deepest overlap of the tool with the floor (``-dist`` of its contacts);
``deep_share``
    the share of the phases whose overlap exceeds the contacts benchmark's 1 cm.

Other physics steps than the scene's 0.01 s are run with ``allow_unvalidated_timestep``
(a probe of what a finer step would buy; they warn). Units: metres, seconds.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

import macmujoco
from eval.bench.report import header, write_json
from macmujoco.domains.warehouse.scene import TOOL_PREFIXES
from macmujoco.sim.robots import in_subtree

#: where the tools fall (m): open floor between the TurtleBots' start poses and the bench
SPOT = (4.5, 1.0)
#: simulated seconds of each fall (enough to land and settle from 0.65 m)
FALL_S = 1.0
#: the contacts benchmark's depth limit (m)
DEEP_M = 0.01
HEIGHTS = (0.05, 0.1, 0.2, 0.3, 0.45, 0.65)
TIMESTEPS = (0.01, 0.005)
#: gravity (m/s^2) of the scene, for the phase offsets
G = 9.81


def _half_height(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> float:
    """Half of geom ``g``'s extent along world z (m): exact for boxes, spheres,
    capsules and cylinders, the bounding sphere for other shapes."""
    size, t = m.geom_size[g], int(m.geom_type[g])
    up = d.geom_xmat[g].reshape(3, 3)[2]  # world z in the geom's frame
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.abs(up) @ size)
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(size[0])
    if t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        c = abs(float(up[2]))  # the axis is the geom's z
        disc = float(size[0]) * (1.0 if t == mujoco.mjtGeom.mjGEOM_CAPSULE
                                 else math.sqrt(max(0.0, 1.0 - c * c)))
        return c * float(size[1]) + disc
    return float(m.geom_rbound[g])


def _lowest_point(m: mujoco.MjModel, d: mujoco.MjData, geoms: frozenset[int]) -> float:
    """Lowest z (m) of ``geoms``."""
    return min(float(d.geom_xpos[g][2]) - _half_height(m, d, g) for g in geoms)


def drop(tool: int, height: float, physics_timestep: float = 0.01) -> tuple[float, float]:
    """Drop tool ``tool`` with its lowest point ``height`` m above the floor; returns its
    speed (m/s) at the last step before the touch and the deepest overlap (m)."""
    kw: dict[str, Any] = {}
    if physics_timestep != 0.01:
        kw = {"physics_timestep": physics_timestep, "allow_unvalidated_timestep": True}
    env = macmujoco.make("WarehouseToolDelivery-v0", **kw)
    env.reset(seed=0)
    sim = env.sim
    m, d = sim.model, sim.data
    prefix = TOOL_PREFIXES[tool]
    floor = sim.index.id("geom", "floor")
    body = sim.index.id("body", f"{prefix}/")
    geoms = frozenset(g for g in range(m.ngeom) if in_subtree(m, int(m.geom_bodyid[g]), body))
    dof = int(m.jnt_dofadr[m.body_jntadr[body]])
    sim.set_free_pose(prefix, SPOT[0], SPOT[1], env.layout.tool_yaw, z=0.0)
    sim.set_free_pose(prefix, SPOT[0], SPOT[1], env.layout.tool_yaw,
                      z=height - _lowest_point(m, d, geoms))
    depth, speed, touched = 0.0, math.nan, False
    for _ in range(int(round(FALL_S / sim.physics_timestep))):
        v = d.qvel[dof:dof + 3]
        before = float(math.sqrt(v.dot(v)))
        mujoco.mj_step(m, d)
        for c in d.contact[:d.ncon] if d.ncon else ():
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if (g1 == floor and g2 in geoms) or (g2 == floor and g1 in geoms):
                if not touched:
                    touched, speed = True, before
                depth = max(depth, -float(c.dist))
    env.close()
    return speed, depth


def sweep(tool: int, height: float, physics_timestep: float, phases: int) -> dict[str, Any]:
    """``phases`` drops of ``tool`` from ``height`` m raised by ``i / phases`` of one
    step's fall; the figures of the module docstring."""
    step_fall = math.sqrt(2.0 * G * height) * physics_timestep
    speeds, depths = [], []
    for i in range(phases):
        v, dep = drop(tool, height + step_fall * i / phases, physics_timestep)
        speeds.append(v)
        depths.append(dep)
    return {"tool": TOOL_PREFIXES[tool], "height_m": height,
            "physics_timestep": physics_timestep, "phases": phases,
            "impact_speed_m_s": round(sum(speeds) / phases, 3),
            "step_fall_m": round(sum(speeds) / phases * physics_timestep, 4),
            "depth_max_m": round(max(depths), 4),
            "depth_mean_m": round(sum(depths) / phases, 4),
            "deep_share": round(sum(dep > DEEP_M for dep in depths) / phases, 3)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--heights", type=float, nargs="+", default=list(HEIGHTS),
                   help=f"drop heights (m) of the tool's lowest point (default {HEIGHTS})")
    p.add_argument("--timesteps", type=float, nargs="+", default=list(TIMESTEPS),
                   help=f"physics steps (s) to compare (default {TIMESTEPS})")
    p.add_argument("--phases", type=int, default=8,
                   help="drops per height, spread over one physics step's fall (default 8)")
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    args = p.parse_args(argv)
    for h in args.heights:
        if not 0.0 < h <= 2.0:
            p.error(f"--heights: {h!r} must be in (0, 2] m")
    for dt in args.timesteps:
        if not 0.0 < dt <= 0.02 or abs(0.1 / dt - round(0.1 / dt)) > 1e-9:
            p.error(f"--timesteps: {dt!r} must divide the 0.1 s control period and be in "
                    "(0, 0.02] s")
    if not 1 <= args.phases <= 100:
        p.error(f"--phases={args.phases!r} must be in 1..100")
    t0 = time.process_time()
    rows = []
    with warnings.catch_warnings():  # an unvalidated step warns once per env
        warnings.simplefilter("ignore", UserWarning)
        for dt in args.timesteps:
            for h in args.heights:
                for k in range(len(TOOL_PREFIXES)):
                    r = sweep(k, h, dt, args.phases)
                    rows.append(r)
                    print(f"dt {dt:g} s  {r['tool']:6s} from {h:.2f} m: impact "
                          f"{r['impact_speed_m_s']:.2f} m/s (v dt {1000 * r['step_fall_m']:.1f} "
                          f"mm), overlap max {1000 * r['depth_max_m']:.1f} mm, mean "
                          f"{1000 * r['depth_mean_m']:.1f} mm, deeper than 1 cm in "
                          f"{100 * r['deep_share']:.0f}%", flush=True)
    write_json(args.json, {**header(), "spot_m": SPOT, "fall_s": FALL_S, "deep_m": DEEP_M,
                           "drops": rows, "cpu_s": round(time.process_time() - t0, 1)})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
