"""How often random macro-actions coordinate on the big box of Box Pushing, per backend.

``python -m eval.bench.exploration [--backends abstract,mujoco] [--grid 6] [--episodes N]
[--horizon T] [--decision-tick SECONDS] [--seed S] [--json PATH]``

Decentralised learners see the +100 of the big box only in episodes where exploration
happened to push it with both robots at once. This measures that rate under uniformly
random macro-actions (the epsilon = 1 phase of training), per backend:

* ``ticks``: mean episode length; ``ended``: the fraction of episodes ending on a small
  box, on the big box, or at the horizon;
* ``pushes_at_big_box``: Push macro-actions started while the observation shows the big
  box in front, per agent and episode (on the abstract backend, the reference rule, a
  joint push needs the robots' last-reached waypoints to be the big-box spots, not
  their cells, so a joint push can also start from a robot that has since moved away;
  such pushes are not counted here, and ``p_joined`` is then a slight overestimate);
* ``joint_pushes``: big-box deliveries per episode;
* ``p_joined``: joint pushes over one robot's pushes at the big box, i.e. the chance
  that a robot's push at the big box is joined by the teammate;
* ``hysteresis_bound``: ``15 p / (1 - p)``, the hysteretic factor below which pushing at
  the big box is worth more to a hysteretic learner than a small box's +10. It is the
  fixed point of the expected update of ``Q = Q(big box ahead, Push)``, success with
  probability p (TD error ``100 - Q``, full weight) against a lone push (``-5`` and back
  to the same spot, TD error about ``-5 - 0.1 Q``, weighted by the factor), taken at
  ``Q = 10``: ``90 p = factor (1 - p) 6``. A back-of-the-envelope bound for the start of
  training, when the teammate still acts at random. "Factor" is the weight of a
  negative TD error in the gradient: ``h`` for ``hysteresis_form: weighted_loss`` but
  ``h**2`` for the reference form ``scaled_td`` (the default), whose bound on ``h`` is
  therefore ``hysteresis_bound_scaled_td = sqrt(hysteresis_bound)``;
* ``duration``: mean ticks of every macro-action.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco
from eval.bench.report import header, print_table, write_json
from macmujoco.domains.box_pushing.spec import BIG, BIG_BOX_REWARD, MACRO_ACTIONS
from macmujoco.policies import RandomPolicy, run_episode

PUSH = MACRO_ACTIONS.index("Push")


class _CountingRandom(RandomPolicy):
    """Uniformly random macro-actions that count the pushes started facing the big box."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.pushes_at_big = 0

    def act(self, obs, infos):
        out = super().act(obs, infos)
        for agent, a in out.items():
            if infos[agent]["mac_done"] and a == PUSH and obs[agent][BIG] > 0.5:
                self.pushes_at_big += 1
        return out


def measure(backend: str, grid: int, episodes: int, seed: int = 0, horizon: int = 60,
            decision_tick: float | None = None) -> dict[str, Any]:
    """The statistics of the module docstring for ``episodes`` random episodes (seeds
    ``seed, seed + 1, ...``) of Box Pushing ``grid x grid``, ``horizon`` ticks;
    ``decision_tick`` (s, MuJoCo only) None = the env's default."""
    options: dict[str, Any] = {} if decision_tick is None else {"decision_tick": decision_tick}
    env = macmujoco.make("BoxPushing-v0", backend=backend, grid_size=grid, horizon=horizon,
                         **options)
    policy = _CountingRandom(env)
    durations: dict[int, list[int]] = defaultdict(list)

    def on_step(result: Any, infos: dict) -> None:
        for info in infos.values():
            if result.ticks and info["mac_done"]:
                durations[info["cur_mac"]].append(info["mac_ticks"])

    ticks, ends = [], {"small box": 0, "big box": 0, "horizon": 0}
    for k in range(episodes):
        ep = run_episode(env, policy, seed + k, on_step=on_step)
        ticks.append(ep.ticks)
        big = ep.terminated and max(ep.rewards) >= BIG_BOX_REWARD / 2
        ends["big box" if big else "small box" if ep.terminated else "horizon"] += 1
    env.close()
    n_agents = len(env.possible_agents)
    # a joint push holds one push of every robot: per robot, the joined share of its pushes
    p = ends["big box"] * n_agents / policy.pushes_at_big if policy.pushes_at_big else 0.0
    return {"backend": backend, "grid": grid, "episodes": episodes, "horizon": env.horizon,
            **options,
            "ticks": float(np.mean(ticks)),
            "ended": {k: v / episodes for k, v in ends.items()},
            "pushes_at_big_box": policy.pushes_at_big / (episodes * n_agents),
            "joint_pushes": ends["big box"] / episodes,
            "p_joined": p,
            "hysteresis_bound": (bound := 15.0 * p / (1.0 - p) if p < 1.0 else float("inf")),
            "hysteresis_bound_scaled_td": float(np.sqrt(bound)),
            "duration": {MACRO_ACTIONS[a]: float(np.mean(v)) for a, v in sorted(durations.items())}}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench.exploration",
                                description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--backends", default="abstract,mujoco",
                   help="comma-separated backends (default abstract,mujoco)")
    p.add_argument("--grid", type=int, default=6, help="grid size N (default 6)")
    p.add_argument("--episodes", type=int, default=None,
                   help="random episodes per backend (default 3000 abstract, 400 mujoco)")
    p.add_argument("--horizon", type=int, default=60,
                   help="episode length in ticks (default 60, the authors' decentralised runs)")
    p.add_argument("--decision-tick", type=float, default=None,
                   help="MuJoCo decision tick in seconds (default: the env's, 1.0)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed")
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    for b in backends:
        if b not in ("abstract", "mujoco"):
            raise SystemExit(f"--backends: {b!r} is not allowed; choose from ['abstract', 'mujoco']")
    if args.episodes is not None and args.episodes < 1:
        raise SystemExit(f"--episodes={args.episodes} must be >= 1")
    results: dict[str, Any] = {**header(), "backends": {}}
    for b in backends:
        n = args.episodes or (3000 if b == "abstract" else 400)
        tick = args.decision_tick if b == "mujoco" else None
        results["backends"][b] = r = measure(b, args.grid, n, args.seed, args.horizon, tick)
        print(f"--- {b}")
        print_table({k: v for k, v in r.items() if k != "backend"})
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
