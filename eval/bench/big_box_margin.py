"""The big box's margin in physics: what one robot and two robots do to it.

``python -m eval.bench.big_box_margin [--seconds 3] [--physics-timestep DT] [--json PATH]``

For the nominal scene, the one-factor corners the tests hold
(:data:`macmujoco.domains.box_pushing.margin.CORNERS`) and the compound corners
(box mass x friction 0.64 with robot mass 1.2; 1.44 with 0.8), physics Box Pushing 6x6:

* ``alone_from_contact``: one robot touching the box's face, full torque for
  ``--seconds`` (goal: the box moves < 2 cm and turns < 2 degrees);
* ``alone_run_up``: the same from the robot's Move_to_big_box waypoint, so it hits the
  box at speed (the same goal);
* ``push_alone``: the Push macro-action from the waypoint, alone (goal: as above, and
  FAILED with the penalty);
* ``two_from_contact``: both robots touching, full torque (goal: the box moves > 0.2 m
  and turns < 2 degrees).

Reports per case the box's displacement (m) and turn (degrees), whether the goal holds,
and the Push outcome. ``--physics-timestep`` probes another physics step than the
scene's 0.01 s (e.g. 0.02: whether the margin would survive a faster clock). Units:
metres, degrees, seconds (simulated).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
import warnings
from pathlib import Path
from typing import Any

import mujoco

from macmujoco.domains.box_pushing import margin

#: the nominal scene, the tests' corners, and the compound corners beyond them.
SCENES: tuple[tuple[float, float, float], ...] = (
    ((1.0, 1.0, 1.0),) + margin.CORNERS + ((0.8, 0.8, 1.2), (1.2, 1.2, 0.8)))
#: goals: one robot moves the box less than ALONE_M and turns it less than TURN_DEG;
#: two move it more than TWO_M.
ALONE_M, TURN_DEG, TWO_M = 0.02, 2.0, 0.2


def probe(box_mass: float, box_friction: float, robot_mass: float,
          seconds: float = 3.0, physics_timestep: float | None = None) -> dict[str, Any]:
    """The four probes of the module docstring on one scaled scene (``physics_timestep``
    in s: None for the scene's default)."""
    out: dict[str, Any] = {"box_mass": box_mass, "box_friction": box_friction,
                           "robot_mass": robot_mass}
    for name, robots, at_waypoint in (("alone_from_contact", (0,), False),
                                      ("alone_run_up", (0,), True),
                                      ("two_from_contact", (0, 1), False)):
        env = margin.scaled_scene(box_mass, box_friction, robot_mass,
                                  physics_timestep=physics_timestep)
        start = margin.place_below_big_box(env, robots, at_waypoint)
        margin.drive_full_torque(env, robots, seconds)
        dist, turn = margin.big_box_motion(env, start)
        ok = (dist > TWO_M if len(robots) == 2 else dist < ALONE_M) and turn < TURN_DEG
        out[name] = {"moved_m": round(dist, 4), "turned_deg": round(turn, 2), "goal": ok}
    push, (dist, turn) = margin.push_alone_from_waypoint(
        margin.scaled_scene(box_mass, box_friction, robot_mass,
                            physics_timestep=physics_timestep))
    failed = push.outcome.status.name == "FAILED" and bool(push.penalty)
    out["push_alone"] = {"moved_m": round(dist, 4), "turned_deg": round(turn, 2),
                         "status": push.outcome.status.name, "reason": push.outcome.reason,
                         "penalised": bool(push.penalty),
                         "goal": failed and dist < ALONE_M and turn < TURN_DEG}
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=3.0,
                   help="simulated seconds of each full-torque drive (default 3)")
    p.add_argument("--physics-timestep", type=float, default=None,
                   help="physics step (s) to probe (default: the scene's, 0.01)")
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    args = p.parse_args(argv)
    if not args.seconds > 0:
        p.error(f"--seconds={args.seconds!r} must be > 0")
    dt = args.physics_timestep
    if dt is not None and not 0 < dt <= 0.1:
        p.error(f"--physics-timestep={dt!r} must be in (0, 0.1] s")
    t0 = time.process_time()
    rows = []
    for scene in SCENES:
        with warnings.catch_warnings():  # an unvalidated step warns once per scene
            warnings.simplefilter("ignore", UserWarning)
            r = probe(*scene, seconds=args.seconds, physics_timestep=dt)
        rows.append(r)
        cells = "  ".join(f"{k} {r[k]['moved_m']:.3f} m {r[k]['turned_deg']:.1f} deg "
                          f"{'ok' if r[k]['goal'] else 'MISS'}"
                          for k in ("alone_from_contact", "alone_run_up", "push_alone",
                                    "two_from_contact"))
        print(f"box mass {scene[0]} friction {scene[1]} robot mass {scene[2]}:  {cells}",
              flush=True)
    report = {"command": "python -m eval.bench.big_box_margin "
                         f"--seconds {args.seconds}"
                         + (f" --physics-timestep {dt}" if dt is not None else "")
                         + (f" --json {args.json}" if args.json else ""),
              "machine": platform.platform(), "mujoco": mujoco.__version__,
              "seconds": args.seconds, "physics_timestep": 0.01 if dt is None else dt,
              "goals": {"alone_m": ALONE_M, "turn_deg": TURN_DEG, "two_m": TWO_M},
              "results": rows, "cpu_s": round(time.process_time() - t0, 1)}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_suffix(args.json.suffix + ".tmp")
        tmp.write_text(json.dumps(report, indent=1))
        tmp.replace(args.json)


if __name__ == "__main__":
    main()
