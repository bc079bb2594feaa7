"""Scripted policies (reference returns, rollout videos) behind one interface.

A policy is created for one environment with :func:`make_policy` and is called once per
decision tick: ``actions = policy.act(obs, infos)``, where ``obs`` and ``infos`` are what
the env's last ``reset``/``step`` returned. Scripted policies use only what the agents
observe plus ``infos`` (``mac_done``, ``cur_mac``, ``action_mask``), so the same policy
runs unchanged on both backends of a domain. :func:`reference_policy` names a domain's
scripted reference policy; :func:`run_episode` runs one episode of any policy.
"""

from __future__ import annotations

from typing import Any

from macmujoco.domains import DOMAINS
from macmujoco.envs.policy import Policy, RandomPolicy, default_policy
from macmujoco.envs.spec import load
from macmujoco.policies.episode import EpisodeResult, discounted_return, run_episode

__all__ = ["POLICIES", "EpisodeResult", "Policy", "RandomPolicy", "default_policy",
           "discounted_return", "make_policy", "policy_names", "reference_policy",
           "run_episode"]

#: env id -> policy name -> "module:Class" (the class takes the env as its argument),
#: read from the domains' descriptors.
POLICIES: dict[str, dict[str, str]] = {
    env_id: dict(d.policies) for env_id, d in DOMAINS.items()
}


def policy_names(env_id: str) -> list[str]:
    """Names of the policies available for ``env_id`` (always includes ``random``)."""
    if env_id not in POLICIES:
        raise ValueError(f"unknown environment {env_id!r}; available: {sorted(POLICIES)}")
    return sorted([*POLICIES[env_id], "random"])


def reference_policy(env_id: str) -> str | None:
    """Name of the scripted reference policy of ``env_id`` (the optimum of the learning
    curves): ``optimal`` where registered (Box Pushing, Capture Target), else
    ``scripted`` (the Warehouse), else the first scripted one; None if it has none."""
    name = default_policy(policy_names(env_id))
    return None if name == "random" else name


def make_policy(name: str, env: Any, env_id: str | None = None) -> Policy:
    """Create scripted policy ``name`` for ``env`` (``env_id`` defaults to ``env.env_id``)."""
    env_id = env_id or getattr(env, "env_id", None)
    names = policy_names(env_id)
    if name not in names:
        raise ValueError(f"unknown policy {name!r} for {env_id}; available: {names}")
    if name == "random":
        return RandomPolicy(env)
    return load(POLICIES[env_id][name])(env)
