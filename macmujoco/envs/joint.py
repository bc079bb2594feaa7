"""Gymnasium joint view of a :class:`~macmujoco.envs.base.MacroEnv`.

One ``gymnasium.Env`` controls all agents: the action is a ``MultiDiscrete`` vector
(one index per agent, in ``possible_agents`` order), the observation a ``Tuple`` of the
agents' macro-observations, the reward the shared team reward. ``info`` holds the
per-agent ``infos`` of the parallel env under ``info["agents"]`` plus ``info["state"]``
(the global state). Unlike the parallel env, whose observation and mask arrays are
shared read-only objects (cheap), the joint view returns fresh writable copies, as
Gymnasium's checker requires. Registered as ``macmujoco/<EnvId>`` on ``import macmujoco``
(through :func:`macmujoco.registry.make_joint`, which makes the parallel env it wraps).

``flatten=True`` (``gymnasium.make("macmujoco/BoxPushing-v0", flatten=True)``) gives the
single-agent view that Stable-Baselines3 and most single-agent libraries take: the
observation is one float32 ``Box``, the agents' macro-observations concatenated in
``possible_agents`` order (bounds concatenated the same way); the action space stays the
``MultiDiscrete`` vector (SB3's PPO, A2C take it). Everything else (reward, episode end,
``info``) is the same, and the same seed and actions give bitwise the same values as the
unflattened view. Actions are not masked by the view: a ready agent sent an action its
``info["agents"][agent]["action_mask"]`` rules out raises a ValueError (Box Pushing and
Capture Target never mask; the Warehouse does).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from macmujoco.checks import check_choice

if TYPE_CHECKING:
    from macmujoco.envs.base import MacroEnv


class JointEnv(gym.Env):
    """Joint-action Gymnasium wrapper (see module docstring)."""

    def __init__(self, env: MacroEnv, flatten: bool = False) -> None:
        check_choice("flatten", flatten, (False, True))
        self.par = env
        self.flatten = flatten
        self.metadata = dict(self.par.metadata)
        self.render_mode = self.par.render_mode
        agents = self.par.possible_agents
        self.action_space = spaces.MultiDiscrete(
            [self.par.action_space(a).n for a in agents]
        )
        boxes = [self.par.observation_space(a) for a in agents]
        if flatten:
            self.observation_space = spaces.Box(
                low=np.concatenate([b.low.ravel() for b in boxes]).astype(np.float32),
                high=np.concatenate([b.high.ravel() for b in boxes]).astype(np.float32),
                dtype=np.float32,
            )
        else:
            self.observation_space = spaces.Tuple(boxes)

    def _info(self, infos: dict) -> dict[str, Any]:
        agents = {
            a: {**info, "action_mask": info["action_mask"].copy()} for a, info in infos.items()
        }
        return {"agents": agents, "state": self.par.state()}

    def _obs(self, obs: dict) -> tuple[np.ndarray, ...] | np.ndarray:
        if self.flatten:
            return np.concatenate(
                [obs[a].ravel() for a in self.par.possible_agents]
            ).astype(np.float32, copy=False)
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
