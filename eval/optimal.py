"""The scripted optimal return of a run's domain: the dash-dot line of the curves.

:func:`optimal_for_config` runs the domain's reference scripted policy
(:func:`macmujoco.policies.reference_policy`: ``optimal`` for Box Pushing and Capture
Target, ``scripted`` for the Warehouse) in the run's environment (same backend, grid,
horizon, action kind and options) and returns the mean discounted return
``sum_t gamma^t r_t`` with the run's gamma, the measure of the learning curves.
Deterministic domains take one episode; stochastic ones (Capture Target) the
benchmark's number of seeds (:mod:`eval.bench.optimal`: 200 abstract, 40 MuJoCo).
:func:`write_optimal` keeps it in a run directory (``optimal.json``). Torch-free.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco
from eval.bench.optimal import DEFAULT_EPISODES, STOCHASTIC
from learners.config import Config
from learners.rollout import derive_seed
from macmujoco.policies import make_policy, policy_names, reference_policy, run_episode

#: seed stream of the scripted episodes (distinct from the training/eval streams).
OPTIMAL_STREAM = 7


def scripted_optimal_return(env: Any, gamma: float, episodes: int = 1,
                            seed: int = 0) -> float:
    """Mean discounted return of the domain's reference scripted policy in ``env``.

    Raises KeyError if the domain has no such policy.
    """
    name = reference_policy(env.env_id)
    if name is None:
        raise KeyError(f"{env.env_id} has no reference scripted policy; "
                       f"available: {policy_names(env.env_id)}")
    policy = make_policy(name, env)
    values = [run_episode(env, policy, derive_seed(seed, OPTIMAL_STREAM, k)).discounted(gamma)
              for k in range(episodes)]
    return float(np.mean(values))


def optimal_for_config(config: dict[str, Any] | Config,
                       episodes: int | None = None) -> float | None:
    """The scripted optimal return for a run config, or None if the domain has none.

    ``episodes``: default 1 for deterministic domains, the benchmark's count otherwise.
    """
    cfg = config if isinstance(config, Config) else Config.from_dict(dict(config))
    if reference_policy(cfg.env) is None:
        return None
    if episodes is None:
        episodes = DEFAULT_EPISODES[cfg.backend] if cfg.env in STOCHASTIC else 1
    env = macmujoco.make(cfg.env, **cfg.env_kwargs())
    try:
        return scripted_optimal_return(env, cfg.gamma, episodes=episodes, seed=cfg.seed)
    finally:
        env.close()


def write_optimal(cfg: Config, run_dir: str | Path) -> float | None:
    """Compute the scripted optimal return of ``cfg``'s domain into ``run_dir/optimal.json``
    (read back by the curves); None, and no file, where the domain has none."""
    value = optimal_for_config(cfg)
    if value is not None:
        (Path(run_dir) / "optimal.json").write_text(json.dumps(
            {"discounted": value, "policy": reference_policy(cfg.env), "gamma": cfg.gamma}))
    return value


def optimal_output(trainer: Any) -> Path | None:
    """End-of-run output of a sweep's run (picklable): :func:`write_optimal` into the
    run directory; returns ``optimal.json`` (None where the domain has no optimum)."""
    write_optimal(trainer.cfg, trainer.run_dir)
    path = Path(trainer.run_dir) / "optimal.json"
    return path if path.is_file() else None
