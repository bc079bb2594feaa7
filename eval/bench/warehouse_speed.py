"""Tick rate of the MuJoCo Warehouse: ``python -m eval.bench.warehouse_speed``.

Runs ``WarehouseToolDelivery-v0`` (MuJoCo backend) in this process on one core under
the ``scripted`` policy, episode after episode (seeds 0, 1, ...), for ``--ticks``
decision ticks per repeat at ``--speed`` m/s, measured by
:func:`eval.bench.env_speed.measure_env` (the figures ``ticks_per_s``,
``ticks_per_s_with_resets``, ``raw_ticks_per_s``, ``mj_steps_per_s``, ``mj_step_ratio``
and ``replay_identical`` are defined there; the replay sets the recorded actuator
commands (the human hand's servos included), the mocap pose of the human's forearm and the human's weld switches
and weld poses: everything the env writes into the physics between control periods, so
it ends bitwise in the env's state), plus:

``tools_delivered``, ``episode_returns``
    tools the human received, and the return of every finished episode, of a run;
``durations``
    per macro-action (over every episode of the first timed run): the count and the
    distribution of its duration in ticks (``{ticks: count}``) and by final status.

``--human-hand`` measures the human's hand(s) given (``mocap``, the env's default, and
``servo``: :data:`~macmujoco.domains.warehouse.scene.HUMAN_HANDS`), one run each.

Goals (issue 15): ``ticks_per_s >= 300`` and ``mj_step_ratio <= 1.2``.
"""

from __future__ import annotations

import argparse
from collections import Counter, defaultdict
from typing import Any

import macmujoco
from eval.bench.env_speed import (
    CTRL_MOCAP_WELDS,
    Goals,
    clocks,
    measure_env,
)
from eval.bench.report import check_counts, speed_parser, write_json
from macmujoco.domains.warehouse.scene import HUMAN_HANDS
from macmujoco.policies import reference_policy
from macmujoco.status import describe_status

GOALS = Goals(ticks_per_s=300.0, mj_step_ratio=1.2)


class _Episodes:
    """Tick observer: tools delivered, the return of every finished episode and per
    macro-action the ``(ticks, final status)`` counts of the finished macro-actions."""

    def __init__(self) -> None:
        self.delivered, self.returns, self.ret = 0, [], 0.0
        self.durations: dict[str, Counter] = defaultdict(Counter)

    def __call__(self, env: Any, rew: dict, infos: dict, over: bool) -> None:
        self.ret += rew[env.possible_agents[0]]
        for i, a in enumerate(env.possible_agents):
            info = infos[a]
            if info["mac_done"]:
                name = env.action_names[i][info["cur_mac"]]
                self.durations[name][(info["mac_ticks"],
                                      describe_status(info["mac_status"]))] += 1
        if over:
            self.delivered += env.human.received
            self.returns.append(self.ret)
            self.ret = 0.0

    def table(self) -> dict[str, dict[str, Any]]:
        """Per macro-action: count, mean ticks, ``{ticks: count}``, ``{status: count}``."""
        table = {}
        for name, counts in sorted(self.durations.items()):
            by_ticks: Counter = Counter()
            by_status: Counter = Counter()
            for (t, status), n in counts.items():
                by_ticks[t] += n
                by_status[status] += n
            total = sum(by_ticks.values())
            table[name] = {"count": total,
                           "mean_ticks": sum(t * n for t, n in by_ticks.items()) / total,
                           "ticks": {str(t): n for t, n in sorted(by_ticks.items())},
                           "status": dict(sorted(by_status.items()))}
        return table


def measure(speed: float = 0.6, ticks: int = 300, repeats: int = 3,
            human_hand: str = "mocap") -> dict[str, Any]:
    """Figures of one configuration (see the module docstring), measured by
    :func:`eval.bench.env_speed.measure_env` (replaying mocap poses and welds too)."""
    env = macmujoco.make("WarehouseToolDelivery-v0", turtlebot_speed=speed,
                         human_hand=human_hand)
    episodes = _Episodes()
    policy = reference_policy("WarehouseToolDelivery-v0")
    run = measure_env(env, policy, ticks, repeats, inputs=CTRL_MOCAP_WELDS,
                      observe=episodes)
    clocks_s = clocks(env.sim)
    env.close()
    return {
        "turtlebot_speed": speed, "human_hand": human_hand, "ticks": ticks, "policy": policy,
        "episodes": run.episodes, "tools_delivered": episodes.delivered,
        "episode_returns": episodes.returns, "clocks_s": clocks_s,
        **run.figures(), "durations": episodes.table(),
    }


def bench(args: argparse.Namespace) -> dict[str, Any]:
    """Entry point for ``python -m eval.bench.sim --env WarehouseToolDelivery-v0``."""
    return {"goals": GOALS.as_dict(),
            "runs": [measure(0.6, int(getattr(args, "ticks", 200) or 200),
                             int(getattr(args, "repeats", 3) or 3))]}


def build_parser() -> argparse.ArgumentParser:
    p = speed_parser("python -m eval.bench.warehouse_speed", __doc__, ticks=200)
    p.add_argument("--speed", type=float, nargs="+", default=[0.6],
                   help="TurtleBot speed(s) in m/s (default 0.6)")
    p.add_argument("--human-hand", nargs="+", choices=HUMAN_HANDS, default=["mocap"],
                   help="the human's hand(s) (default mocap, the env's default)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    check_counts(args)
    results = GOALS.results()
    for speed, hand in ((v, h) for v in args.speed for h in args.human_hand):
        r = measure(speed, args.ticks, args.repeats, hand)
        results["runs"].append(r)
        print(f"WarehouseToolDelivery-v0 mujoco v={speed:g} m/s, {hand} hand (scripted): "
              + GOALS.summary(
            r, f"{r['tools_delivered']} tools delivered in {r['episodes']} episodes, "
               f"returns {r['episode_returns']}"))
        for name, row in r["durations"].items():
            print(f"  {name:15s} n={row['count']:3d} mean {row['mean_ticks']:.2f} ticks "
                  f"{row['ticks']} {row['status']}")
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
