"""Parallel experience collection: K worker processes acting with the learner's weights.

:class:`Collector` starts ``K`` worker processes (``spawn``, one torch thread each). Each
worker holds its own environment (a :class:`macmujoco.envs.vector.VectorMacroEnv`, here
the in-process :class:`~macmujoco.envs.vector.SequentialVectorEnv` of one world) and an
acting copy of the learner (same algorithm and networks, on the CPU, with a replay of
one episode that is never filled). The trainer (:mod:`learners.train`, ``num_envs`` K >
1) runs the run in *rounds* of consecutive training episodes (``round_episodes``,
default K):

1. :meth:`Collector.collect` ships the learner's online weights (CPU arrays,
   :meth:`learners.base.Learner.acting_weights`) and the round's episodes to the
   workers (one job at a time to whichever worker is free; a round holds
   ``round_episodes`` episodes, by default K); every worker runs its episodes with
   those weights, the round's start weights;
2. each episode ``e`` resets its env from ``derive_seed(seed, TRAIN_STREAM, e)`` (as the
   in-process loop does) and draws its exploration from its own stream
   ``derive_seed(seed, COLLECT_STREAM, e)``, so it does not depend on which worker ran
   it; it acts ``epsilon(e)``-greedily and is sent back whole: every tick's observations,
   the macro-actions that ran, the team reward, termination, truncation, the slim
   ``infos`` a replay needs and (``trace_state="stored"``) the acting recurrent state;
3. the trainer consumes the round's episodes in episode order: records each tick into
   the learner's replay and keeps the configured ratio (one update per ``train_every``
   ticks collected, one target sync per ``target_update_every``), evaluations after
   every ``eval_every``-th episode, then checkpoints at the round's end.

So a run is reproducible for a given seed and K and resumes bit for bit from its
checkpoints (which lie at round ends).

``collect_mode: async`` trades that for speed: every worker runs one episode at a time
with the weights of the moment it was handed the job (:meth:`Collector.submit`), and the
trainer consumes episodes as they arrive (:meth:`Collector.wait_any`), giving that
worker its next job at once, so collection overlaps the learner's updates. Not
reproducible (which episode arrives first depends on timing); the metrics rows count
episodes in the order they were consumed, each with the epsilon and hysteresis of its
own episode index; a resumed async run hands out the episode indices from the consumed
count again (an episode in flight at the checkpoint may be run twice). It differs from the K = 1 in-process loop (whose
episodes act with the weights of the moment, from the learner's own stream): K = 1 keeps
that loop exactly. Extending ``episodes`` of a finished run whose episode count is not a
multiple of K shifts the later rounds, so it is not the longer run bit for bit.

A worker that raises sends its traceback; :meth:`Collector.collect` then raises
:class:`CollectorError` naming the worker and the episode (the trainer keeps, and if
needed writes, the checkpoint of the last completed round). A worker that dies without a
word (killed, segfault) is reported with its exit code. :meth:`Collector.close` (also on
``KeyboardInterrupt``: workers ignore SIGINT and leave it to the trainer) ends them.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np
import torch

from learners.base import EnvSpec
from learners.config import ACTOR_CRITIC_ALGOS, Config
from learners.registry import make_learner
from learners.run_env import make_env
from macmujoco.envs.vector import SequentialVectorEnv

#: seconds to wait for a worker to start (build its env and actor) or to close.
START_TIMEOUT_S = 300.0
CLOSE_TIMEOUT_S = 5.0
#: the keys of an agent's ``infos`` that a tick of a collected episode keeps.
INFO_KEYS = ("cur_mac", "mac_done", "action_mask")


class CollectorError(RuntimeError):
    """A collector worker failed; the message names the worker and the episode and holds
    the worker's traceback."""


@dataclass(frozen=True)
class Job:
    """One training episode for a worker: its index, env seed, exploration seed and
    epsilon."""

    episode: int
    env_seed: int
    act_seed: int
    epsilon: float


@dataclass
class CollectedEpisode:
    """A whole training episode as a worker ran it.

    ``ticks``: per tick ``(obs, ran, reward, next_obs, terminated, truncated,
    next_infos, hidden)``: the per-agent observation dicts before and after, the
    macro-actions that ran (dict agent -> int), the team reward, the first agent's
    termination and truncation, ``next_infos`` restricted to :data:`INFO_KEYS` and the
    acting recurrent state to store (None unless the learner stores states).
    """

    episode: int
    worker: int
    ticks: list[tuple] = field(default_factory=list)
    #: the env's global state after the reset and after every tick (only for a learner
    #: whose ``needs_state``: the state critics of :mod:`learners.actor_critic`)
    states: list = field(default_factory=list)


# ------------------------------------------------------------------ worker side
def _slim(infos: dict[str, dict]) -> dict[str, dict]:
    return {a: {k: i[k] for k in INFO_KEYS if k in i} for a, i in infos.items()}


def run_jobs(vec: Any, actors: list[Any], jobs: Sequence[Job],
             send: Callable[[CollectedEpisode], None], worker: int = 0,
             on_start: Callable[[int], None] | None = None) -> None:
    """Run ``jobs`` in the worlds of ``vec`` (``actors[w]`` acts in world ``w``), each
    episode sent whole with ``send`` when it ends; ``on_start(e)`` before episode e runs.
    Worlds take the next job as they become free, so with one world the jobs run in order.
    """
    agents = list(vec.possible_agents)
    agent0 = agents[0]
    queue = list(jobs)
    W = vec.num_worlds
    cur: list[CollectedEpisode | None] = [None] * W
    job_of: list[Job | None] = [None] * W
    rngs: list[np.random.Generator | None] = [None] * W
    obs: list[Any] = [None] * W
    infos: list[Any] = [None] * W

    def start(w: int) -> None:
        job = queue.pop(0)
        if on_start is not None:
            on_start(job.episode)
        o, i = vec.reset([w], [job.env_seed])
        obs[w], infos[w] = o[0], i[0]
        actors[w].reset_episode()
        rngs[w] = np.random.default_rng(job.act_seed)
        job_of[w], cur[w] = job, CollectedEpisode(job.episode, worker)
        keep_state(w)

    def keep_state(w: int) -> None:   # the global state, for a learner that needs it
        if getattr(actors[w], "needs_state", False):
            cur[w].states.append(np.asarray(vec.envs[w].state()).copy())

    for w in range(W):
        if queue:
            start(w)
    while any(c is not None for c in cur):
        actions: list[dict | None] = [None] * W
        for w in range(W):
            if cur[w] is not None:
                actions[w] = actors[w].act(obs[w], infos[w], job_of[w].epsilon, rng=rngs[w])
        step = vec.step(actions)
        for w in range(W):
            ep = cur[w]
            if ep is None:
                continue
            nxt, nxt_infos = step.obs[w], step.infos[w]
            actor = actors[w]
            ep.ticks.append((
                obs[w], {a: int(nxt_infos[a]["cur_mac"]) for a in agents},
                float(step.rewards[w][agent0]), nxt, bool(step.terminations[w][agent0]),
                bool(step.truncations[w][agent0]), _slim(nxt_infos),
                actor._acting_state() if actor.stores_state else None))
            obs[w], infos[w] = nxt, nxt_infos
            keep_state(w)
            if step.done[w]:
                send(ep)
                cur[w] = job_of[w] = None
                if queue:
                    start(w)


def record_collected(learner: Any, ep: CollectedEpisode,
                     on_tick: Callable[[float], None] | None = None) -> None:
    """Record a collected episode into ``learner``'s replay tick by tick, each tick
    followed by ``on_tick(reward)`` (the trainer's updates), then ``end_episode()``: what
    :func:`learners.rollout.recorded_episode` does while acting in-process."""
    for obs, ran, r, next_obs, term, trunc, infos, hidden in ep.ticks:
        learner.record(obs, ran, r, next_obs, term, trunc, infos, hidden=hidden)
        if on_tick is not None:
            on_tick(r)
    for state in ep.states:
        learner.observe_state(state)
    learner.end_episode()


def actor_config(cfg: Config, horizon: int) -> Config:
    """The config of a worker's acting learner: CPU, one torch thread, a one-episode
    replay (it records nothing)."""
    if cfg.algo in ACTOR_CRITIC_ALGOS:   # no replay to size (and none may be asked)
        return cfg.replace(device="cpu", torch_threads=1, init_from=None)
    return cfg.replace(device="cpu", torch_threads=1, replay_capacity=int(horizon),
                       init_from=None)


def _worker_main(cfg_dict: dict[str, Any], worker: int, conn: Connection,
                 env_factory: Callable[[Config], Any], worlds: int) -> None:
    """A worker process: build the env and actors, then run rounds until told to close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the trainer handles Ctrl-C
    episode: list[int | None] = [None]
    try:
        torch.set_num_threads(1)
        cfg = Config.from_dict(cfg_dict)
        vec = SequentialVectorEnv(lambda: env_factory(cfg), worlds)
        spec = EnvSpec.from_env(vec)
        acfg = actor_config(cfg, spec.horizon)
        actors = [make_learner(acfg, spec) for _ in range(worlds)]
        conn.send(("ready", os.getpid()))
    except BaseException:
        conn.send(("error", None, traceback.format_exc()))
        return
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the trainer is gone
            break
        if msg[0] == "close":
            break
        _, weights, jobs = msg
        try:
            for a in actors:
                a.load_acting_weights(weights)
            run_jobs(vec, actors, jobs, lambda ep: conn.send(("episode", ep)), worker,
                     on_start=lambda e: episode.__setitem__(0, e))
            conn.send(("round_done", None))
        except BaseException:
            try:
                conn.send(("error", episode[0], traceback.format_exc()))
            except (EOFError, OSError):
                break
    vec.close()
    # leave without the interpreter's teardown (seconds with torch loaded): nothing of
    # the worker's needs finalising once its last message is sent
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


# ------------------------------------------------------------------ trainer side
class Collector:
    """``num_workers`` collector processes for ``cfg`` (see the module docstring).

    ``env_factory(cfg)`` builds a worker's env (a module-level function, so that it
    pickles: :func:`learners.run_env.make_env` by default). Use as a context manager or
    call :meth:`close`.
    """

    def __init__(self, cfg: Config, num_workers: int,
                 env_factory: Callable[[Config], Any] | None = None) -> None:
        if isinstance(num_workers, bool) or not isinstance(num_workers, int) or num_workers < 1:
            raise ValueError(f"num_workers={num_workers!r} must be an integer >= 1")
        if env_factory is None:
            env_factory = make_env
        ctx = mp.get_context("spawn")
        self.cfg = cfg
        self.conns: list[Connection] = []
        self.procs: list[Any] = []
        self.pids: list[int] = []
        self._work: list[list[Job] | None] = [None] * num_workers
        self._got: list[list[CollectedEpisode]] = [[] for _ in range(num_workers)]
        try:
            for k in range(num_workers):
                parent, child = ctx.Pipe()
                p = ctx.Process(target=_worker_main, name=f"collector-{k}",
                                args=(cfg.to_dict(), k, child, env_factory, 1))
                p.start()
                child.close()
                self.conns.append(parent)
                self.procs.append(p)
            for k in range(num_workers):
                kind, *rest = self._recv(k, None, START_TIMEOUT_S)
                if kind != "ready":
                    raise CollectorError(f"collector worker {k} sent {kind!r} at start")
                self.pids.append(int(rest[0]))
        except BaseException:
            self.close()
            raise

    @property
    def num_workers(self) -> int:
        return len(self.procs)

    def _fail(self, k: int, episode: int | None, what: str) -> CollectorError:
        where = "while starting" if episode is None else f"in training episode {episode}"
        return CollectorError(f"collector worker {k} failed {where}: {what}")

    def _recv(self, k: int, episode: int | None, timeout: float | None) -> tuple:
        """The next message of worker ``k`` (an error message raised)."""
        conn, proc = self.conns[k], self.procs[k]
        waited = 0.0
        while not conn.poll(1.0):
            waited += 1.0
            if not proc.is_alive() and not conn.poll(0):
                raise self._fail(k, episode, f"the process exited with code {proc.exitcode}")
            if timeout is not None and waited >= timeout:
                raise self._fail(k, episode, f"no answer in {timeout:.0f} s")
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            proc.join(1.0)
            raise self._fail(k, episode, f"the process exited with code {proc.exitcode}") \
                from None
        if msg[0] == "error":
            raise self._fail(k, msg[1] if msg[1] is not None else episode,
                             f"worker traceback:\n{msg[2]}")
        return msg

    def submit(self, k: int, weights: dict[str, np.ndarray], jobs: Sequence[Job]) -> None:
        """Give idle worker ``k`` ``jobs`` to run with ``weights``; :meth:`wait_any`
        returns their episodes."""
        if self._work[k] is not None:
            raise RuntimeError(f"collector worker {k} is still busy")
        self._work[k], self._got[k] = list(jobs), []
        self.conns[k].send(("round", weights, list(jobs)))

    def _next_episode(self, k: int) -> int | None:
        done = {ep.episode for ep in self._got[k]}
        rest = [j.episode for j in self._work[k] or [] if j.episode not in done]
        return rest[0] if rest else None

    def wait_any(self) -> tuple[int, list[CollectedEpisode]]:
        """Block until a busy worker has finished its jobs: (worker, its episodes)."""
        while True:
            pending = [k for k in range(self.num_workers) if self._work[k] is not None]
            if not pending:
                raise RuntimeError("no collector worker has work")
            ready = wait([self.conns[k] for k in pending], timeout=1.0)
            if not ready:
                for k in pending:
                    if not self.procs[k].is_alive() and not self.conns[k].poll(0):
                        raise self._fail(k, self._next_episode(k), "the process exited "
                                         f"with code {self.procs[k].exitcode}")
                continue
            for conn in ready:
                k = self.conns.index(conn)
                msg = self._recv(k, self._next_episode(k), None)
                if msg[0] == "episode":
                    self._got[k].append(msg[1])
                elif msg[0] == "round_done":
                    got, self._work[k], self._got[k] = self._got[k], None, []
                    return k, got

    def collect(self, weights: dict[str, np.ndarray], jobs: Sequence[Job]
                ) -> list[CollectedEpisode]:
        """Run ``jobs`` (one round) with ``weights``; the episodes in episode order.

        Jobs go one at a time to whichever worker is free (the first K in order, then
        each next job to the worker that finished first), so a round of more jobs than
        workers keeps both busy even when episodes differ in length. Which worker ran an
        episode does not change it (its seeds are its own), so the round's result does
        not depend on that timing."""
        todo = list(jobs)
        for k in range(self.num_workers):
            if todo:
                self.submit(k, weights, [todo.pop(0)])
        got: list[CollectedEpisode] = []
        while any(w is not None for w in self._work):
            k, done = self.wait_any()
            got.extend(done)
            if todo:
                self.submit(k, weights, [todo.pop(0)])
        got.sort(key=lambda ep: ep.episode)
        want = sorted(j.episode for j in jobs)
        if [ep.episode for ep in got] != want:  # pragma: no cover - a protocol bug
            raise CollectorError(f"collected episodes {[ep.episode for ep in got]}, "
                                 f"expected {want}")
        return got

    def close(self) -> None:
        """End the worker processes (asks, then terminates, then kills)."""
        for conn in self.conns:
            try:
                conn.send(("close",))
            except (OSError, ValueError, BrokenPipeError):
                pass
        for p in self.procs:
            p.join(CLOSE_TIMEOUT_S)
            if p.is_alive():
                p.terminate()
                p.join(CLOSE_TIMEOUT_S)
            if p.is_alive():  # pragma: no cover
                p.kill()
                p.join()
        for conn in self.conns:
            conn.close()
        self.conns, self.procs = [], []

    def __enter__(self) -> Collector:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
