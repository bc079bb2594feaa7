"""Tick rate of the MuJoCo Capture Target: ``python -m eval.bench.capture_target_speed``.

Runs ``CaptureTarget-v0`` (MuJoCo backend) in this process on one core, episode after
episode (seeds 0, 1, ...), for ``--ticks`` decision ticks per repeat, at ``--grid-size``
(default 10) with macro-actions under the scripted ``optimal`` policy (always
Move_to_Target) and with primitive actions under the ``random`` policy, measured by
:func:`eval.bench.env_speed.measure_env` (the figures ``ticks_per_s``,
``ticks_per_s_with_resets``, ``raw_ticks_per_s``, ``mj_steps_per_s``, ``mj_step_ratio``
and ``replay_identical`` are defined there), plus ``captures``: the episodes of a run
that ended with the target captured.

Goals: ``ticks_per_s >= 300`` and ``mj_step_ratio <= 1.2`` (issue 15's ratio).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import macmujoco
from eval.bench.env_speed import Goals, clocks, measure_env
from eval.bench.report import check_counts, speed_parser, write_json
from macmujoco.policies import reference_policy

GOALS = Goals(ticks_per_s=300.0, mj_step_ratio=1.2)


def measure(grid_size: int = 10, actions: str = "macro", ticks: int = 300,
            repeats: int = 3) -> dict[str, Any]:
    """Figures of one configuration (see the module docstring), measured by
    :func:`eval.bench.env_speed.measure_env`."""
    env = macmujoco.make("CaptureTarget-v0", grid_size=grid_size, actions=actions)
    policy = reference_policy("CaptureTarget-v0") if actions == "macro" else "random"
    captures = [0]

    def count_captures(env: Any, _rew: dict, _infos: dict, over: bool) -> None:
        if over:
            captures[0] += int(env.captured)

    speed = measure_env(env, policy, ticks, repeats, observe=count_captures)
    clocks_s = clocks(env.sim)
    env.close()
    return {
        "grid_size": grid_size, "actions": actions, "ticks": ticks, "policy": policy,
        "episodes": speed.episodes, "captures": captures[0], "clocks_s": clocks_s,
        **speed.figures(),
    }


def bench(args: argparse.Namespace) -> dict[str, Any]:
    """Entry point for ``python -m eval.bench.sim --env CaptureTarget-v0``: one
    :func:`measure` with macro-actions at ``args.grid_size`` (default 10)."""
    return measure(grid_size=args.grid_size or 10, ticks=args.ticks, repeats=args.repeats)


def build_parser() -> argparse.ArgumentParser:
    p = speed_parser("python -m eval.bench.capture_target_speed", __doc__, ticks=300)
    p.add_argument("--grid-size", type=int, default=10, help="cells per side (4..30)")
    p.add_argument("--actions", choices=("macro", "primitive", "both"), default="both")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    check_counts(args)
    kinds = ("macro", "primitive") if args.actions == "both" else (args.actions,)
    results = GOALS.results()
    for kind in kinds:
        r = measure(args.grid_size, kind, args.ticks, args.repeats)
        results["runs"].append(r)
        print(f"CaptureTarget-v0 mujoco {r['grid_size']}x{r['grid_size']} {kind:9s} "
              f"({r['policy']}): " + GOALS.summary(
                  r, f"{r['captures']}/{r['episodes']} episodes captured"))
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
