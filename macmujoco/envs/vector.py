"""N worlds of one domain behind one interface: per-world macro-action termination and
per-world reset (torch-free).

:class:`VectorMacroEnv` is the contract the experience collector of
:mod:`learners.collector` drives; :class:`SequentialVectorEnv` implements it in-process
over N :class:`~macmujoco.envs.base.MacroEnv` instances, stepped one after another. A
batched physics backend (e.g. MuJoCo Warp, all worlds in one device call) implements the
same methods and slots in without changes to the learners.

Contract
========

Worlds are indexed ``0 .. num_worlds - 1``. Each world runs its own episodes, with the
semantics of one :class:`~macmujoco.envs.base.MacroEnv` (macro-actions, frozen
macro-observations, team reward, termination and truncation); worlds never interact.

``reset(world_ids, seeds)``
    Start a new episode in each listed world, world ``world_ids[k]`` from
    ``seeds[k]`` (an int >= 0: the episode is then bitwise the one
    ``MacroEnv.reset(seed=seeds[k])`` gives; ``None`` = unseeded). Other worlds are
    untouched (a world may be reset at any time, also mid-episode). Returns
    ``(obs, infos)``: lists over ``world_ids``, each the world's per-agent dicts as
    ``MacroEnv.reset`` returns them. There is no auto-reset: a world whose episode
    ended stays ended until it is reset (the caller owns the seed of every episode).
``step(actions)``
    ``actions`` is a list of length ``num_worlds``: a per-agent action dict for every
    world to advance one decision tick, ``None`` for a world to leave as it is (an
    idle world, or one the caller is not stepping now). Stepping a world whose episode
    has ended (or never started) raises :class:`~macmujoco.errors.EpisodeOverError`.
    Returns a :class:`VectorStep`: per world, what its ``MacroEnv.step`` returned (None
    for worlds not stepped).
``ready()``
    bool array ``[num_worlds, n_agents]``: which agent reads a new action in which
    world at its next step (its macro-action terminated, or the episode just started);
    all False in a world whose episode is over. Agents not ready ignore the action they
    are sent (as in ``MacroEnv.step``), so a caller only chooses for the ready ones.
``active()``
    bool array ``[num_worlds]``: the world has an episode running.
``possible_agents``, ``observation_space(agent)``, ``action_space(agent)``,
``state_space``, ``horizon``, ``action_kind``
    as on the single env (identical in every world).

Arrays returned (observations, masks) may be shared with the world and are read-only,
as for ``MacroEnv``: copy before modifying.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from macmujoco.checks import INT_TYPES
from macmujoco.errors import EpisodeOverError


@dataclass
class VectorStep:
    """What :meth:`VectorMacroEnv.step` returned; every list has one entry per world
    (None where the world was not stepped)."""

    #: per-agent macro-observations (dict agent -> array)
    obs: list[dict[str, np.ndarray] | None]
    #: per-agent rewards (the team reward of the tick, same for every agent)
    rewards: list[dict[str, float] | None]
    terminations: list[dict[str, bool] | None]
    truncations: list[dict[str, bool] | None]
    infos: list[dict[str, dict] | None]
    #: bool [num_worlds]: the world was stepped
    stepped: np.ndarray
    #: bool [num_worlds]: the world's episode ended in this step (terminated or truncated)
    done: np.ndarray


class VectorMacroEnv(abc.ABC):
    """N independent worlds of one domain (see the module docstring for the contract)."""

    num_worlds: int
    possible_agents: list[str]

    @abc.abstractmethod
    def reset(self, world_ids: Sequence[int],
              seeds: Sequence[int | None] | None = None) -> tuple[list[dict], list[dict]]:
        """Start an episode in each of ``world_ids`` (from ``seeds``)."""

    @abc.abstractmethod
    def step(self, actions: Sequence[dict[str, int] | None]) -> VectorStep:
        """Advance the worlds given an action dict by one decision tick."""

    @abc.abstractmethod
    def ready(self) -> np.ndarray:
        """bool [num_worlds, n_agents]: the agents that read a new action next step."""

    @abc.abstractmethod
    def active(self) -> np.ndarray:
        """bool [num_worlds]: the worlds with an episode running."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the worlds' resources."""

    def _check_world(self, w: Any) -> int:
        if isinstance(w, bool) or not isinstance(w, INT_TYPES) or not 0 <= w < self.num_worlds:
            raise ValueError(f"world id {w!r} is invalid; worlds are 0..{self.num_worlds - 1}")
        return int(w)


class SequentialVectorEnv(VectorMacroEnv):
    """:class:`VectorMacroEnv` over ``num_worlds`` MacroEnvs in this process, stepped in
    world order (``make_env()`` builds each world)."""

    def __init__(self, make_env: Callable[[], Any], num_worlds: int) -> None:
        if isinstance(num_worlds, bool) or not isinstance(num_worlds, INT_TYPES) \
                or num_worlds < 1:
            raise ValueError(f"num_worlds={num_worlds!r} must be an integer >= 1")
        self.envs = [make_env() for _ in range(int(num_worlds))]
        self.num_worlds = len(self.envs)
        first = self.envs[0]
        self.possible_agents = list(first.possible_agents)
        self.state_space = first.state_space
        self.horizon = first.horizon
        self.action_kind = first.action_kind
        self._active = np.zeros(self.num_worlds, bool)

    def observation_space(self, agent: str) -> Any:
        return self.envs[0].observation_space(agent)

    def action_space(self, agent: str) -> Any:
        return self.envs[0].action_space(agent)

    def reset(self, world_ids: Sequence[int],
              seeds: Sequence[int | None] | None = None) -> tuple[list[dict], list[dict]]:
        ids = [self._check_world(w) for w in world_ids]
        if len(set(ids)) != len(ids):
            raise ValueError(f"world_ids={list(world_ids)!r} lists a world twice")
        seeds = [None] * len(ids) if seeds is None else list(seeds)
        if len(seeds) != len(ids):
            raise ValueError(f"reset got {len(ids)} world ids but {len(seeds)} seeds")
        obs, infos = [], []
        for w, s in zip(ids, seeds):
            o, i = self.envs[w].reset(seed=s)
            self._active[w] = True
            obs.append(o)
            infos.append(i)
        return obs, infos

    def step(self, actions: Sequence[dict[str, int] | None]) -> VectorStep:
        if len(actions) != self.num_worlds:
            raise ValueError(f"step needs one entry per world ({self.num_worlds}), "
                             f"got {len(actions)}")
        n = self.num_worlds
        out = VectorStep([None] * n, [None] * n, [None] * n, [None] * n, [None] * n,
                         np.zeros(n, bool), np.zeros(n, bool))
        for w, a in enumerate(actions):
            if a is None:
                continue
            if not self._active[w]:
                raise EpisodeOverError(f"world {w} has no episode running; reset([{w}]) first")
            o, r, te, tr, i = self.envs[w].step(a)
            out.obs[w], out.rewards[w], out.terminations[w] = o, r, te
            out.truncations[w], out.infos[w] = tr, i
            out.stepped[w] = True
            if any(te.values()) or any(tr.values()):
                out.done[w] = True
                self._active[w] = False
        return out

    def ready(self) -> np.ndarray:
        return np.array([e.ready() if act else [False] * len(self.possible_agents)
                         for e, act in zip(self.envs, self._active)], bool)

    def active(self) -> np.ndarray:
        return self._active.copy()

    def close(self) -> None:
        for e in self.envs:
            e.close()
