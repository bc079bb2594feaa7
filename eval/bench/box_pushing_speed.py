"""Tick rate of the MuJoCo Box Pushing env: ``python -m eval.bench.box_pushing_speed``.

Per policy (``random``, ``optimal``) at ``--grid-size`` (default 10), in one process:

``<policy>_ticks_per_s``
    decision ticks per second of CPU time of this process (one core): ``env.step`` and
    ``env.reset`` only (the policy's own time is excluded), best of ``--repeats``;
``<policy>_wall_ticks_per_s``
    the same per second of wall time;
``<policy>_raw_ticks_per_s``, ``<policy>_ratio_to_raw``
    the recorded wheel commands of that run replayed open loop from the same start
    states with the physics of one control period (``Simulation.advance``) per update (same
    simulated time, no controllers, no env; :mod:`eval.bench.env_speed`) and the env's
    CPU time divided by the replay's (goal: <= 1.2, issue 15).

``measure(args)`` takes the namespace of ``python -m eval.bench.sim --env BoxPushing-v0``
(``grid_size``, ``ticks``, ``repeats``).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import macmujoco
from eval.bench.env_speed import clocks, measure_env
from eval.bench.report import header, print_table, speed_parser, write_json
from macmujoco.policies import reference_policy

#: measured policies: uniform random and the scripted reference (``optimal``)
POLICIES = ("random", reference_policy("BoxPushing-v0"))


def measure_policies(grid_size: int = 10, ticks: int = 500, repeats: int = 3,
                     policies: tuple[str, ...] = POLICIES,
                     actions: str = "macro") -> dict[str, Any]:
    """The figures of the module docstring for ``grid_size`` (see there), measured by
    :func:`eval.bench.env_speed.measure_env`."""
    env = macmujoco.make("BoxPushing-v0", grid_size=grid_size, actions=actions)
    out: dict[str, Any] = {
        "env": "BoxPushing-v0", "backend": "mujoco", "grid_size": grid_size, "actions": actions,
        "ticks": ticks, **clocks(env.sim),
    }
    for name in policies:
        speed = measure_env(env, name, ticks, repeats)
        out[f"{name}_ticks_per_s"] = ticks / speed.cpu
        out[f"{name}_wall_ticks_per_s"] = ticks / speed.wall
        out[f"{name}_raw_ticks_per_s"] = ticks / speed.raw
        out[f"{name}_ratio_to_raw"] = speed.cpu / speed.raw
    env.close()
    return out


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Entry point for ``python -m eval.bench.sim --env BoxPushing-v0 [--grid-size N]``."""
    n = getattr(args, "grid_size", None) or 10
    return measure_policies(grid_size=n, ticks=int(getattr(args, "ticks", 500)),
                            repeats=int(getattr(args, "repeats", 3)))


def main(argv: list[str] | None = None) -> int:
    p = speed_parser("python -m eval.bench.box_pushing_speed", __doc__, ticks=500)
    p.add_argument("--grid-size", type=int, default=10)
    p.add_argument("--actions", default="macro", choices=["macro", "primitive"])
    args = p.parse_args(argv)
    if args.ticks < 1 or args.repeats < 1:
        p.error("--ticks and --repeats must be >= 1")
    try:
        res = measure_policies(args.grid_size, args.ticks, args.repeats, actions=args.actions)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    res = {**header(python=False), **res}
    print_table(res)
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
