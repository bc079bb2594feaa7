"""One episode of a policy through the PettingZoo API: the loop every rollout runs.

A policy is anything with ``reset(seed=...)`` and ``act(obs, infos) -> actions``: the
scripted policies of :mod:`macmujoco.policies`, a learner acting greedily
(:class:`learners.rollout.GreedyPolicy`), or exploring while its ticks are recorded for
training (:func:`learners.rollout.recorded_episode`). :func:`run_episode` runs one
episode of it for ``macmujoco rollout``, videos (:mod:`macmujoco.policies.recording`),
training, the greedy evaluations of training and ``macmujoco eval``, the scripted
optimum and the benchmarks; :func:`discounted_return` is the paper's measure of it.
Torch-free.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def discounted_return(rewards: list[float] | np.ndarray, gamma: float) -> float:
    """``sum_t gamma^t r_t`` over the decision ticks t = 0, 1, ... (the paper's evaluation)."""
    r = np.asarray(rewards, dtype=np.float64)
    return float(np.sum(r * gamma ** np.arange(len(r), dtype=np.float64)))


@dataclass
class EpisodeResult:
    """Outcome of one episode; rewards are the team reward per decision tick."""

    seed: int
    rewards: list[float] = field(default_factory=list, repr=False)
    #: running sum of ``rewards`` (added tick by tick, in order)
    episode_return: float = 0.0
    #: whether the episode ended by termination (task solved) rather than truncation
    terminated: bool = False

    @property
    def ticks(self) -> int:
        """Decision ticks run so far."""
        return len(self.rewards)

    def discounted(self, gamma: float) -> float:
        """:func:`discounted_return` of the rewards so far."""
        return discounted_return(self.rewards, gamma)


#: ``(obs, actions, rewards, next_obs, terminations, truncations, next_infos)`` of one
#: ``env.step`` (the env's per-agent dicts)
Transition = Callable[[dict, dict, dict, dict, dict, dict, dict], None]


def run_episode(env: Any, policy: Any, seed: int, *,
                on_step: Callable[[EpisodeResult, dict], None] | None = None,
                on_act: Callable[[dict, dict], None] | None = None,
                on_transition: Transition | None = None) -> EpisodeResult:
    """Run one episode of ``policy`` from ``env.reset(seed=seed)`` (and
    ``policy.reset(seed=seed)``) until any agent terminates or is truncated.

    ``on_step(result, infos)`` is called after the reset (``result.ticks == 0``) and after
    every ``env.step`` with the result so far and the new ``infos``; ``on_act(actions,
    infos)`` is called before every ``env.step`` with the chosen actions and the
    ``infos`` they were chosen from; ``on_transition(obs, actions, rewards, next_obs,
    terminations, truncations, next_infos)`` right after every ``env.step`` (before
    ``on_step``) with what it was given and returned.
    """
    obs, infos = env.reset(seed=seed)
    policy.reset(seed=seed)
    agent = env.possible_agents[0]
    result = EpisodeResult(seed)
    if on_step is not None:
        on_step(result, infos)
    while True:
        actions = policy.act(obs, infos)
        if on_act is not None:
            on_act(actions, infos)
        next_obs, rew, term, trunc, infos = env.step(actions)
        if on_transition is not None:
            on_transition(obs, actions, rew, next_obs, term, trunc, infos)
        obs = next_obs
        r = float(rew[agent])
        result.rewards.append(r)
        result.episode_return += r
        if on_step is not None:
            on_step(result, infos)
        if any(term.values()) or any(trunc.values()):
            result.terminated = bool(any(term.values()))
            return result
