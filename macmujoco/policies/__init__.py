"""Scripted policies (reference returns, rollout videos) behind one interface.

A policy is created for one environment with :func:`make_policy` and is called once per
decision tick: ``actions = policy.act(obs, infos)``, where ``obs`` and ``infos`` are what
the env's last ``reset``/``step`` returned. Scripted policies use only what the agents
observe plus ``infos`` (``mac_done``, ``cur_mac``, ``action_mask``), so the same policy
runs unchanged on both backends of a domain. :func:`reference_policy` names a domain's
scripted reference policy; :func:`run_episode` runs one episode of any policy.
"""

from __future__ import annotations

import abc
import importlib
from typing import Any

import numpy as np

from macmujoco.policies.episode import EpisodeResult, discounted_return, run_episode

__all__ = ["POLICIES", "EpisodeResult", "Policy", "RandomPolicy", "default_policy",
           "discounted_return", "make_policy", "policy_names", "reference_policy",
           "run_episode"]

#: env id -> policy name -> "module:Class" (the class takes the env as its argument).
POLICIES: dict[str, dict[str, str]] = {
    "BoxPushing-v0": {"optimal": "macmujoco.domains.box_pushing.policies:BoxPushingOptimal"},
    "CaptureTarget-v0": {"optimal": "macmujoco.domains.capture_target.policies:CaptureTargetOptimal"},
    "WarehouseToolDelivery-v0": {"scripted": "macmujoco.domains.warehouse.policies:WarehouseScripted"},
}


class Policy(abc.ABC):
    """Base class: ``reset(seed)`` at episode start, ``act(obs, infos)`` every tick."""

    def __init__(self, env: Any) -> None:
        self.env = env

    def reset(self, seed: int | None = None) -> None:  # noqa: B027 (optional hook)
        """Called at episode start; stateless policies need nothing."""

    @abc.abstractmethod
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        """The action of every agent for this tick (see the module docstring)."""


class RandomPolicy(Policy):
    """Uniform over each agent's allowed actions (``infos[agent]["action_mask"]``)."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def act(self, obs, infos):
        out = {}
        for agent in self.env.possible_agents:
            allowed = np.flatnonzero(infos[agent]["action_mask"])
            out[agent] = int(allowed[self.rng.integers(len(allowed))])
        return out


def policy_names(env_id: str) -> list[str]:
    """Names of the policies available for ``env_id`` (always includes ``random``)."""
    if env_id not in POLICIES:
        raise ValueError(f"unknown environment {env_id!r}; available: {sorted(POLICIES)}")
    return sorted([*POLICIES[env_id], "random"])


def default_policy(names: list[str]) -> str:
    """``optimal`` if among ``names``, else ``scripted``, else the first scripted one,
    else ``random``."""
    for name in ("optimal", "scripted"):
        if name in names:
            return name
    scripted = [n for n in names if n != "random"]
    return scripted[0] if scripted else "random"


def reference_policy(env_id: str) -> str:
    """Name of the scripted reference policy of ``env_id``: ``optimal`` where registered
    (Box Pushing, Capture Target), else ``scripted`` (the Warehouse)."""
    return default_policy(policy_names(env_id))


def make_policy(name: str, env: Any, env_id: str | None = None) -> Policy:
    """Create scripted policy ``name`` for ``env`` (``env_id`` defaults to ``env.env_id``)."""
    env_id = env_id or getattr(env, "env_id", None)
    names = policy_names(env_id)
    if name not in names:
        raise ValueError(f"unknown policy {name!r} for {env_id}; available: {names}")
    if name == "random":
        return RandomPolicy(env)
    module, cls = POLICIES[env_id][name].split(":")
    return getattr(importlib.import_module(module), cls)(env)
