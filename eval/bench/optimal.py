"""Reference returns of the scripted policies (the dash-dot lines of the learning curves).

``python -m eval.bench.optimal --backend abstract|mujoco [--json PATH]``

Per domain, action kind and size: the scripted policy's episode length in ticks, its
success rate and its discounted return ``sum_t gamma^t r_t`` (t from 0) for gamma 0.95
and 0.98 (and 1.0 for the Warehouse), with the domain's default horizon:

* BoxPushing-v0, policy ``optimal``, sizes 4, 6, 8, 10, 12, 14, 20, 30, macro and
  primitive actions (deterministic: one episode);
* CaptureTarget-v0, policy ``optimal``, sizes 4 and 10, macro and primitive, mean over
  ``--episodes`` seeds (0, 1, ...; default 2000 on the abstract backend, 40 on MuJoCo)
  with the standard error (printed as ``mean +- SE``);
* WarehouseToolDelivery-v0, policy ``scripted``, TurtleBot speeds 0.6 and 0.8 m per
  tick (deterministic).

With ``--backend mujoco`` every domain with a MuJoCo backend registered runs the same
way; domains without one are skipped with a printed note.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco
from macmujoco.domains import DOMAINS
from macmujoco.policies import discounted_return, make_policy, reference_policy, run_episode
from macmujoco.registry import BACKENDS, has_backend
from macmujoco.registry import ENVS as ENVS  # the registry table, re-exported

#: env id -> discount factors of its reference returns (from the domains' descriptors)
GAMMAS = {env_id: d.gammas for env_id, d in DOMAINS.items()}
#: env id -> its scripted reference policy (:func:`macmujoco.policies.reference_policy`)
POLICY = {env_id: reference_policy(env_id) for env_id in GAMMAS}
STOCHASTIC = {env_id for env_id, d in DOMAINS.items() if d.stochastic}
#: seeds averaged for stochastic domains, per backend
DEFAULT_EPISODES = {"abstract": 2000, "mujoco": 40}


#: ``sum_t gamma^t r_t`` with t counted from 0 (kept under its old name)
discounted = discounted_return


def evaluate(env_id: str, backend: str, options: dict[str, Any], episodes: int) -> dict:
    """Ticks, success rate and discounted returns of the domain's scripted policy."""
    env = macmujoco.make(env_id, backend=backend, **options)
    policy = make_policy(POLICY[env_id], env)
    n = episodes if env_id in STOCHASTIC else 1
    ticks, wins = [], []
    returns: dict[float, list[float]] = {g: [] for g in GAMMAS[env_id]}
    for seed in range(n):
        episode = run_episode(env, policy, seed)
        ticks.append(episode.ticks)
        wins.append(episode.terminated)
        for g in returns:
            returns[g].append(discounted_return(episode.rewards, g))
    env.close()
    out: dict[str, Any] = {"policy": POLICY[env_id], "episodes": n,
                           "horizon": env.horizon, "ticks": float(np.mean(ticks)),
                           "success_rate": float(np.mean(wins))}
    for g, vals in returns.items():
        out[f"return_gamma_{g:g}"] = float(np.mean(vals))
        if n > 1:
            out[f"return_gamma_{g:g}_sem"] = float(np.std(vals, ddof=1) / math.sqrt(n))
    return out


def cases(env_id: str) -> list[tuple[str, str, dict[str, Any]]]:
    """(action kind, size label, constructor options) measured for ``env_id`` (its
    descriptor's ``reference_cases``)."""
    if env_id not in DOMAINS or not DOMAINS[env_id].reference_cases:
        raise ValueError(f"no reference cases for {env_id!r}; known: {sorted(POLICY)}")
    return [(k, label, dict(options)) for k, label, options in DOMAINS[env_id].reference_cases]


def measure(backend: str, episodes: int = 200,
            domains: list[str] | None = None) -> dict[str, Any]:
    """Reference figures of every domain (or ``domains``) on ``backend``."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; available: {list(BACKENDS)}")
    if episodes < 1:
        raise ValueError(f"episodes={episodes!r} must be >= 1")
    results: dict[str, Any] = {}
    for env_id in domains or list(POLICY):
        if env_id not in POLICY:
            raise ValueError(f"unknown domain {env_id!r}; available: {sorted(POLICY)}")
        if not has_backend(env_id, backend):
            print(f"note: {env_id} has no {backend!r} backend yet; skipped")
            continue
        per_kind: dict[str, dict[str, Any]] = {}
        for kind, label, options in cases(env_id):
            per_kind.setdefault(kind, {})[label] = evaluate(env_id, backend, options, episodes)
        results[env_id] = per_kind
    return results


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench.optimal",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--backend", default="abstract", choices=list(BACKENDS))
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    p.add_argument("--episodes", type=int, default=None,
                   help="seeds averaged for stochastic domains (default 2000 abstract, "
                        "40 mujoco)")
    p.add_argument("--domain", action="append", dest="domains", choices=list(POLICY),
                   help="only this domain (repeatable)")
    args = p.parse_args(argv)
    episodes = args.episodes or DEFAULT_EPISODES[args.backend]
    try:
        figures = measure(args.backend, episodes, args.domains)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for env_id, per_kind in figures.items():
        for kind, rows in per_kind.items():
            for label, r in rows.items():
                rets = "  ".join(
                    f"g={k.split('_')[-1]}: {v:8.3f}"
                    + (f" +- {r[k + '_sem']:.3f}" if k + "_sem" in r else "")
                    for k, v in r.items()
                    if k.startswith("return_gamma") and not k.endswith("sem"))
                print(f"{env_id:<26} {kind:<9} {label:>6}  ticks {r['ticks']:6.2f}  "
                      f"success {r['success_rate']:.3f}  {rets}  ({r['episodes']} ep.)")
    if args.json:
        out = {"backend": args.backend, "episodes_stochastic": episodes,
               "machine": platform.platform(), "results": figures}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
