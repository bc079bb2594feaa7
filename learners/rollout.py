"""Seeds and greedy rollouts shared by the training loop, ``macmujoco eval`` and videos.

Every episode is reset from a seed derived from the run seed and the episode's position
(:func:`derive_seed`), so an episode does not depend on how many episodes ran before it
in this process: that is what makes a resumed run replay the uninterrupted one exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: seed streams (the second key of :func:`derive_seed`).
TRAIN_STREAM = 0
EVAL_STREAM = 1
CLI_EVAL_STREAM = 2
VIDEO_STREAM = 3


def derive_seed(*keys: int) -> int:
    """A 32-bit seed from integer keys, e.g. ``derive_seed(run_seed, TRAIN_STREAM, episode)``.

    Uses ``numpy.random.SeedSequence``, so nearby keys give unrelated seeds; seed 0 is a
    valid run seed like any other.
    """
    for k in keys:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"seed keys must be non-negative integers, got {keys!r}")
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(1, np.uint32)[0])


def discounted_return(rewards: list[float] | np.ndarray, gamma: float) -> float:
    """``sum_t gamma**t * r_t`` with t counted in ticks from 0 (the paper's evaluation)."""
    r = np.asarray(rewards, dtype=np.float64)
    return float(np.sum(r * gamma ** np.arange(len(r), dtype=np.float64)))


@dataclass(frozen=True)
class EpisodeResult:
    """Outcome of one episode: ``discounted`` = sum_t gamma^t r_t, ``ret`` = sum_t r_t."""

    discounted: float
    ret: float
    ticks: int
    terminated: bool


FrameHook = Callable[[Any, dict, int, float], None]


def greedy_episode(learner: Any, env: Any, gamma: float, seed: int,
                   on_tick: FrameHook | None = None) -> EpisodeResult:
    """Run one greedy episode (``act(..., epsilon=0.0)``) of ``learner`` in ``env``.

    ``on_tick(env, infos, tick, return_so_far)`` is called after the reset and after
    every step (for videos). Nothing is recorded into the learner's replay, and the
    learner's training random stream is not touched: ``act`` gets its own stream,
    seeded from ``seed`` (a greedy act draws nothing from it anyway).
    """
    obs, infos = env.reset(seed=seed)
    learner.reset_episode()
    rng = np.random.default_rng(seed)
    agent0 = env.possible_agents[0]
    rewards: list[float] = []
    total = 0.0
    if on_tick is not None:
        on_tick(env, infos, 0, 0.0)
    terminated = truncated = False
    while not (terminated or truncated):
        actions = learner.act(obs, infos, 0.0, rng=rng)
        obs, rew, terms, truncs, infos = env.step(actions)
        r = float(rew[agent0])
        rewards.append(r)
        total += r
        terminated, truncated = bool(terms[agent0]), bool(truncs[agent0])
        if on_tick is not None:
            on_tick(env, infos, len(rewards), total)
    return EpisodeResult(discounted_return(rewards, gamma), total, len(rewards), terminated)
