"""Seeds of the run's episodes, and a learner seen as a policy: greedy, or exploring.

Every episode is reset from a seed derived from the run seed and the episode's position
(:func:`derive_seed`), so an episode does not depend on how many episodes ran before it
in this process: that is what makes a resumed run replay the uninterrupted one exactly.
A greedy episode is the one episode loop of :func:`macmujoco.policies.run_episode`
run with :class:`GreedyPolicy`; a training episode (:func:`recorded_episode`) the same
loop with :class:`ExploringPolicy`, every tick recorded into the learner's replay.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from macmujoco.policies.episode import EpisodeResult, run_episode

#: seed streams (the second key of :func:`derive_seed`).
TRAIN_STREAM = 0
EVAL_STREAM = 1
CLI_EVAL_STREAM = 2
VIDEO_STREAM = 3
#: exploration draws of training episode e when a collector worker runs it
#: (``derive_seed(seed, COLLECT_STREAM, e)``; the in-process loop uses the learner's stream).
COLLECT_STREAM = 4


def derive_seed(*keys: int) -> int:
    """A 32-bit seed from integer keys, e.g. ``derive_seed(run_seed, TRAIN_STREAM, episode)``.

    Uses ``numpy.random.SeedSequence``, so nearby keys give unrelated seeds; seed 0 is a
    valid run seed like any other.
    """
    for k in keys:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"seed keys must be non-negative integers, got {keys!r}")
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(1, np.uint32)[0])


class GreedyPolicy:
    """A learner as a policy acting greedily (``act(..., epsilon=0.0)``).

    Nothing is recorded into the learner's replay, and the learner's training random
    stream is not touched: ``act`` gets its own stream, seeded from the episode's seed
    (a greedy act draws nothing from it anyway).
    """

    def __init__(self, learner: Any) -> None:
        self.learner = learner
        self.rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self.learner.reset_episode()
        self.rng = np.random.default_rng(seed)

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        return self.learner.act(obs, infos, 0.0, rng=self.rng)


def greedy_episode(learner: Any, env: Any, seed: int) -> EpisodeResult:
    """One greedy episode of ``learner`` in ``env`` from ``env.reset(seed=seed)``."""
    return run_episode(env, GreedyPolicy(learner), seed)


class ExploringPolicy:
    """A learner as a policy acting epsilon-greedily from its training random stream."""

    def __init__(self, learner: Any, epsilon: float) -> None:
        self.learner, self.epsilon = learner, epsilon

    def reset(self, seed: int | None = None) -> None:
        self.learner.reset_episode()

    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> dict[str, int]:
        return self.learner.act(obs, infos, self.epsilon)


def recorded_episode(learner: Any, env: Any, seed: int, epsilon: float, *,
                     on_tick: Callable[[float], None] | None = None) -> EpisodeResult:
    """One ``epsilon``-greedy episode of ``learner`` in ``env`` whose every tick is
    recorded into its replay (the macro-actions that ran, the team reward, the first
    agent's termination and truncation), each followed by ``on_tick(reward)`` (the
    trainer's updates); then ``learner.end_episode()``."""
    agents = env.possible_agents
    agent0 = agents[0]

    def record(obs: dict, _actions: dict, rew: dict, next_obs: dict, terms: dict,
               truncs: dict, next_infos: dict) -> None:
        r = float(rew[agent0])
        ran = {a: next_infos[a]["cur_mac"] for a in agents}
        learner.record(obs, ran, r, next_obs, bool(terms[agent0]), bool(truncs[agent0]),
                       next_infos)
        if on_tick is not None:
            on_tick(r)

    # a learner whose critic reads the global state (learners.actor_critic) gets
    # ``env.state()`` after the reset and after every tick
    observe = getattr(learner, "observe_state", None) if getattr(learner, "needs_state", False) \
        else None
    on_step = None if observe is None else (lambda _result, _infos: observe(env.state()))
    result = run_episode(env, ExploringPolicy(learner, epsilon), seed, on_transition=record,
                         on_step=on_step)
    learner.end_episode()
    return result
