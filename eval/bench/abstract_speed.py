"""Tick rate of the abstract backends through the full PettingZoo API.

``python -m eval.bench.abstract_speed [--json PATH] [--ticks N] [--repeats R]``

Each measurement runs one env in this process (one core) under uniformly random
allowed actions: every tick one ``env.step(actions_dict)`` (validation, the world tick,
observation/reward/termination/truncation dicts and per-agent ``infos`` included),
with ``reset()`` whenever an episode ends. The random actions are drawn in advance in
one NumPy call; a drawn action that the agent's ``infos[agent]["action_mask"]`` forbids
is replaced by an allowed one. Rates are ticks per CPU second of this process
(``time.process_time``, i.e. per core, robust to other jobs sharing the machine), with
the wall-clock rate alongside; each is the best of ``repeats`` runs. :func:`measure` is the entry point of ``python -m eval.bench.sim --env ID
--backend abstract``.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

import macmujoco
from eval.bench.report import header, speed_parser, write_json
from macmujoco.domains import DOMAINS

#: (label, env id, options) measured by default: each domain's ``speed_cases``.
CASES: tuple[tuple[str, str, dict[str, Any]], ...] = tuple(
    (label, env_id, options) for env_id, d in DOMAINS.items() for label, options in d.speed_cases
)


def ticks_per_second(env_id: str, ticks: int = 200_000, repeats: int = 3, seed: int = 0,
                     **options: Any) -> dict[str, float]:
    """Best-of-``repeats`` tick rates of ``env_id`` (abstract backend) under random
    actions through ``env.step``: ``{"cpu": ticks per CPU second, "wall": ticks per
    wall-clock second}``; ``options`` go to the env constructor."""
    if ticks < 1 or repeats < 1:
        raise ValueError(f"ticks={ticks!r} and repeats={repeats!r} must be >= 1")
    env = macmujoco.make(env_id, backend="abstract", **options)
    agents = list(env.possible_agents)
    n_actions = env.n_actions
    rng = np.random.default_rng(seed)
    draws = [rng.integers(0, n, size=ticks).tolist() for n in n_actions]
    best_cpu = best_wall = 0.0
    for r in range(repeats):
        obs, infos = env.reset(seed=seed + r)
        step, reset = env.step, env.reset
        columns = [list(zip([a] * ticks, d)) for a, d in zip(agents, draws)]
        w0, c0 = time.perf_counter(), time.process_time()
        for pairs in zip(*columns):
            acts = dict(pairs)
            for a, x in pairs:
                if not infos[a]["action_mask"][x]:
                    allowed = np.flatnonzero(infos[a]["action_mask"])
                    acts[a] = int(allowed[x % len(allowed)])
            obs, rew, term, trunc, infos = step(acts)
            if not env.agents:
                obs, infos = reset()
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        best_cpu = max(best_cpu, ticks / max(cpu, 1e-9))
        best_wall = max(best_wall, ticks / max(wall, 1e-9))
    env.close()
    return {"cpu": best_cpu, "wall": best_wall}


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Entry point of ``python -m eval.bench.sim --env ID --backend abstract``: uses
    ``args.env``, ``args.grid_size`` (if the domain has one), ``args.ticks`` and
    ``args.repeats``."""
    options: dict[str, Any] = {}
    if getattr(args, "grid_size", None) is not None:
        options["grid_size"] = args.grid_size
    ticks, repeats = int(args.ticks), int(getattr(args, "repeats", 3))
    rate = ticks_per_second(args.env, ticks=ticks, repeats=repeats, **options)
    return {"env": args.env, "backend": "abstract", **options, "ticks": ticks,
            "repeats": repeats, "random_ticks_per_cpu_s": rate["cpu"],
            "random_ticks_per_wall_s": rate["wall"], "us_per_tick": 1e6 / rate["cpu"]}


def measure_all(ticks: int = 200_000, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Ticks per CPU second and per wall second, and CPU microseconds per tick, of
    every case in :data:`CASES`."""
    out = {}
    for label, env_id, options in CASES:
        rate = ticks_per_second(env_id, ticks=ticks, repeats=repeats, **options)
        out[label] = {"ticks_per_cpu_s": rate["cpu"], "ticks_per_wall_s": rate["wall"],
                      "us_per_tick": 1e6 / rate["cpu"]}
    return out


def main(argv: list[str] | None = None) -> int:
    args = speed_parser("python -m eval.bench.abstract_speed", __doc__,
                        ticks=200_000).parse_args(argv)
    if args.ticks < 1 or args.repeats < 1:
        print("error: --ticks and --repeats must be >= 1", file=sys.stderr)
        return 2
    results = {
        **header(mujoco=False),
        "ticks": args.ticks, "repeats": args.repeats,
        "random_actions": measure_all(args.ticks, args.repeats),
    }
    width = max(len(k) for k in results["random_actions"])
    for label, r in results["random_actions"].items():
        print(f"{label:<{width}}  {r['ticks_per_cpu_s']:>10,.0f} ticks/CPU-s  "
              f"{r['us_per_tick']:6.2f} us/tick  (wall: {r['ticks_per_wall_s']:,.0f} ticks/s)")
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
