"""Replay of the reference implementation's recorded episodes through our abstract API.

The files in ``tests/data/reference_episodes/`` (copied from ``shared/reference-episodes``,
format in its README) were played on the paper authors' own code with random actions.
The reference dynamics are deterministic given the actions, so our ``backend="abstract"``
must give the same rewards, macro-action ends, observations and episode length at every
tick. :func:`replay_file` returns a list of human-readable mismatches (empty = exact).
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco

DATA = Path(__file__).parent / "data" / "reference_episodes"
FILES = sorted(p.name.removesuffix(".json.gz") for p in DATA.glob("lockstep_*.json.gz"))
REWARD_TOL = 1e-6


def load(name: str) -> dict[str, Any]:
    """The recorded file ``name`` (without ``.json.gz``)."""
    with gzip.open(DATA / f"{name}.json.gz", "rt") as f:
        return json.load(f)


def replay_episode(env: Any, agents: list[str], ep: dict[str, Any],
                   max_report: int = 3) -> list[str]:
    """Replay one recorded episode on ``env``; return its mismatches (at most a few)."""
    errors: list[str] = []
    seed = ep["seed"]

    def check(cond: bool, msg: str) -> None:
        if not cond and len(errors) < max_report:
            errors.append(f"seed {seed}: {msg}")

    obs, _ = env.reset(seed=int(seed))
    for i, a in enumerate(agents):
        check(np.array_equal(obs[a], np.asarray(ep["obs"][0][i], np.float32)),
              f"reset obs of {a}: ours {obs[a].tolist()} ref {ep['obs'][0][i]}")
    n = ep["len"]
    for t in range(n):
        actions = {a: int(ep["actions"][t][i]) for i, a in enumerate(agents)}
        obs, rew, term, trunc, infos = env.step(actions)
        r = rew[agents[0]]
        check(abs(r - ep["rewards"][t]) <= REWARD_TOL,
              f"tick {t} (actions {ep['actions'][t]}): reward ours {r} ref {ep['rewards'][t]}")
        for i, a in enumerate(agents):
            check(int(infos[a]["mac_done"]) == ep["done"][t][i],
                  f"tick {t} (actions {ep['actions'][t]}): mac_done of {a} ours "
                  f"{int(infos[a]['mac_done'])} ref {ep['done'][t][i]}")
            check(np.array_equal(obs[a], np.asarray(ep["obs"][t + 1][i], np.float32)),
                  f"tick {t} (actions {ep['actions'][t]}): obs of {a} ours "
                  f"{obs[a].tolist()} ref {ep['obs'][t + 1][i]}")
        over = term[agents[0]] or trunc[agents[0]]
        check(over == (t == n - 1), f"tick {t}: episode over={over}, reference length {n}")
        if errors or over:
            break
    return errors


def replay_file(name: str, max_episodes: int | None = None) -> list[str]:
    """Replay every episode of one recorded file; return all mismatches found."""
    data = load(name)
    make = data["make"]
    env = macmujoco.make(make["env_id"], **make["kwargs"])
    agents = list(data["agents"])
    assert env.possible_agents == agents, (env.possible_agents, agents)
    errors: list[str] = []
    try:
        for ep in data["episodes"][:max_episodes]:
            errors += replay_episode(env, agents, ep)
    finally:
        env.close()
    return errors
