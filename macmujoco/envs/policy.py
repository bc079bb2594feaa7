"""The policy interface: the base class of every scripted policy (each domain's
``policies`` module subclasses it) and the uniform random policy. Create policies with
:func:`macmujoco.policies.make_policy`."""

from __future__ import annotations

import abc
from typing import Any

import numpy as np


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


def default_policy(names: list[str]) -> str:
    """``optimal`` if among ``names``, else ``scripted``, else the first scripted one,
    else ``random``."""
    for name in ("optimal", "scripted"):
        if name in names:
            return name
    scripted = [n for n in names if n != "random"]
    return scripted[0] if scripted else "random"
