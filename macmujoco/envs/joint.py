"""Gymnasium joint view of a :class:`~macmujoco.envs.base.MacroEnv`.

One ``gymnasium.Env`` controls all agents: the action is a ``MultiDiscrete`` vector
(one index per agent, in ``possible_agents`` order), the observation a ``Tuple`` of the
agents' macro-observations, the reward the shared team reward. ``info`` holds the
per-agent ``infos`` of the parallel env under ``info["agents"]`` plus ``info["state"]``
(the global state). Unlike the parallel env, whose observation and mask arrays are
shared read-only objects (cheap), the joint view returns fresh writable copies, as
Gymnasium's checker requires. Registered as ``macmujoco/<EnvId>`` on ``import macmujoco``
(through :func:`macmujoco.registry.make_joint`, which makes the parallel env it wraps).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

if TYPE_CHECKING:
    from macmujoco.envs.base import MacroEnv


class JointEnv(gym.Env):
    """Joint-action Gymnasium wrapper (see module docstring)."""

    def __init__(self, env: MacroEnv) -> None:
        self.par = env
        self.metadata = dict(self.par.metadata)
        self.render_mode = self.par.render_mode
        agents = self.par.possible_agents
        self.action_space = spaces.MultiDiscrete(
            [self.par.action_space(a).n for a in agents]
        )
        self.observation_space = spaces.Tuple([self.par.observation_space(a) for a in agents])

    def _info(self, infos: dict) -> dict[str, Any]:
        agents = {
            a: {**info, "action_mask": info["action_mask"].copy()} for a, info in infos.items()
        }
        return {"agents": agents, "state": self.par.state()}

    def _obs(self, obs: dict) -> tuple[np.ndarray, ...]:
        return tuple(obs[a].copy() for a in self.par.possible_agents)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, infos = self.par.reset(seed=seed, options=options)
        return self._obs(obs), self._info(infos)

    def step(self, action):
        agents = self.par.possible_agents
        action = np.asarray(action)
        if action.shape != (len(agents),):
            raise ValueError(
                f"action {action!r} must have shape ({len(agents)},): one index per agent {agents}"
            )
        acts = {a: action[i].item() for i, a in enumerate(agents)}
        obs, rew, term, trunc, infos = self.par.step(acts)
        a0 = agents[0]
        return (
            self._obs(obs),
            float(rew[a0]),
            bool(term[a0]),
            bool(trunc[a0]),
            self._info(infos),
        )

    def render(self):
        return self.par.render()

    def close(self) -> None:
        self.par.close()
