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

    def _check_reset(self, world_ids: Sequence[int], seeds: Sequence[int | None] | None
                     ) -> tuple[list[int], list[int | None]]:
        """``reset``'s arguments checked: distinct valid world ids, one seed each."""
        ids = [self._check_world(w) for w in world_ids]
        if len(set(ids)) != len(ids):
            raise ValueError(f"world_ids={list(world_ids)!r} lists a world twice")
        seeds = [None] * len(ids) if seeds is None else list(seeds)
        if len(seeds) != len(ids):
            raise ValueError(f"reset got {len(ids)} world ids but {len(seeds)} seeds")
        return ids, seeds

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
        ids, seeds = self._check_reset(world_ids, seeds)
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


def _of(cls: type[SequentialVectorEnv], envs: Sequence[Any]) -> SequentialVectorEnv:
    """A :class:`SequentialVectorEnv` over existing MacroEnvs (world w is ``envs[w]``)."""
    it = iter(envs)
    return cls(lambda: next(it), len(envs))


SequentialVectorEnv.of = classmethod(_of)  # type: ignore[attr-defined]


def _subproc_worker(make_env: Callable[[], Any], worlds: int, conn: Any) -> None:
    """A :class:`SubprocVectorEnv` worker: a SequentialVectorEnv of its worlds, driven by
    ``(method, args)`` messages until ``close``."""
    import signal
    import traceback

    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C
    try:
        vec = SequentialVectorEnv(make_env, worlds)
        conn.send(("ok", (vec.possible_agents, vec.state_space, vec.horizon, vec.action_kind,
                          {a: vec.observation_space(a) for a in vec.possible_agents},
                          {a: vec.action_space(a) for a in vec.possible_agents})))
    except BaseException:
        conn.send(("error", traceback.format_exc()))
        return
    while True:
        try:
            method, args = conn.recv()
        except (EOFError, OSError):
            break
        if method == "close":
            break
        try:
            conn.send(("ok", getattr(vec, method)(*args)))
        except BaseException:
            conn.send(("error", traceback.format_exc()))
    vec.close()


class SubprocVectorEnv(VectorMacroEnv):
    """:class:`VectorMacroEnv` over ``num_worlds`` worlds spread over ``workers`` spawned
    processes (contiguous blocks of worlds; each block a :class:`SequentialVectorEnv`),
    stepped in parallel. ``make_env`` must pickle (a module-level callable). A worker that
    fails raises RuntimeError with its traceback."""

    def __init__(self, make_env: Callable[[], Any], num_worlds: int, *, workers: int) -> None:
        import multiprocessing as mp

        for name, v in (("num_worlds", num_worlds), ("workers", workers)):
            if isinstance(v, bool) or not isinstance(v, INT_TYPES) or v < 1:
                raise ValueError(f"{name}={v!r} must be an integer >= 1")
        self.num_worlds = int(num_worlds)
        K = min(int(workers), self.num_worlds)
        sizes = [self.num_worlds // K + (k < self.num_worlds % K) for k in range(K)]
        self._blocks = [sum(sizes[:k]) for k in range(K + 1)]
        ctx = mp.get_context("spawn")
        self._conns, self._procs = [], []
        for k in range(K):
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_subproc_worker, args=(make_env, sizes[k], child),
                            daemon=True)
            p.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(p)
        info = [self._recv(k) for k in range(K)][0]
        (self.possible_agents, self.state_space, self.horizon, self.action_kind,
         self._obs_spaces, self._act_spaces) = info
        self.possible_agents = list(self.possible_agents)

    def _recv(self, k: int) -> Any:
        try:
            status, value = self._conns[k].recv()
        except (EOFError, OSError):
            code = self._procs[k].exitcode
            raise RuntimeError(f"vector-env worker {k} died (exit code {code})") from None
        if status == "error":
            raise RuntimeError(f"vector-env worker {k} failed:\n{value}")
        return value

    def _call(self, per_worker: list[tuple[str, tuple]]) -> list[Any]:
        for conn, msg in zip(self._conns, per_worker):
            conn.send(msg)
        return [self._recv(k) for k in range(len(self._conns))]

    def _split(self, world: int) -> tuple[int, int]:
        for k in range(len(self._conns)):
            if world < self._blocks[k + 1]:
                return k, world - self._blocks[k]
        raise AssertionError(world)

    def observation_space(self, agent: str) -> Any:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> Any:
        return self._act_spaces[agent]

    def reset(self, world_ids: Sequence[int],
              seeds: Sequence[int | None] | None = None) -> tuple[list[dict], list[dict]]:
        ids, seeds = self._check_reset(world_ids, seeds)
        K = len(self._conns)
        local: list[tuple[list[int], list]] = [([], []) for _ in range(K)]
        for w, s in zip(ids, seeds):
            k, j = self._split(w)
            local[k][0].append(j)
            local[k][1].append(s)
        got = self._call([("reset", local[k]) for k in range(K)])
        obs_of, infos_of = {}, {}
        for k in range(K):
            for j, o, i in zip(local[k][0], *got[k]):
                obs_of[self._blocks[k] + j], infos_of[self._blocks[k] + j] = o, i
        return [obs_of[w] for w in ids], [infos_of[w] for w in ids]

    def step(self, actions: Sequence[dict[str, int] | None]) -> VectorStep:
        if len(actions) != self.num_worlds:
            raise ValueError(f"step needs one entry per world ({self.num_worlds}), "
                             f"got {len(actions)}")
        b = self._blocks
        parts = self._call([("step", (list(actions[b[k]:b[k + 1]]),))
                            for k in range(len(self._conns))])
        return VectorStep(*(sum((getattr(p, f) for p in parts), [])
                            for f in ("obs", "rewards", "terminations", "truncations", "infos")),
                          np.concatenate([p.stepped for p in parts]),
                          np.concatenate([p.done for p in parts]))

    def ready(self) -> np.ndarray:
        return np.concatenate(self._call([("ready", ())] * len(self._conns)))

    def active(self) -> np.ndarray:
        return np.concatenate(self._call([("active", ())] * len(self._conns)))

    def close(self) -> None:
        for conn in self._conns:
            try:
                conn.send(("close", ()))
            except (OSError, BrokenPipeError):
                pass
        for p in self._procs:
            p.join(5.0)
            if p.is_alive():
                p.kill()
        self._conns, self._procs = [], []
