"""Seed batches: S independent training runs of one configuration in one process.

:class:`SeedBatchTrainer` trains the seeds ``s_1..s_S`` of one :class:`~learners.config.Config`
into ``run_dirs`` (``OUT/seed_<s>``, each exactly the run directory a single run
writes: ``config.yaml``, ``metrics.csv``, ``tb/``, ``checkpoints/``). Every run keeps
its own :class:`~learners.train.Trainer` state: learner (networks, target networks,
Adam state, replay, RNGs), epsilon and hysteresis schedule, tick, update and
target-sync counters, evaluation env and metrics. Only the arithmetic is batched:
acting is one forward pass over all runs' networks stacked on a leading axis
(:class:`~learners.batched_nets.StackedNets`; for Dec-HDDRQN the axis is seeds x
agents), and for the Dec learners every update step is one forward/backward over all
runs that owe one, after which each run's own optimiser steps its own parameters.
Cen-DDRQN's updates are each run's own :meth:`~learners.base.Learner.train_step`, one
after another: its one joint network (an LSTM of 64 over 128 traces of 15 ticks in
``boxpushing_cen``) runs faster alone in PyTorch's fused ``nn.LSTM`` than stacked in
the step loop (12.6 against 17.6 ms per run and update on one core, 20 runs stacked;
``docs/SCALING.md``).

Rounds (the synchronous-collection rule of :mod:`learners.collector`, one episode per run)
-------------------------------------------------------------------------------------------
A batch runs in rounds; in round ``e`` every run plays its training episode ``e``:

1. collection: the S worlds (one per run; with ``num_envs`` K > 1 spread over K worker
   processes, :class:`macmujoco.envs.vector.SubprocVectorEnv`) step together. Run s's
   world resets from ``derive_seed(s, TRAIN_STREAM, e)`` and explores from
   ``derive_seed(s, COLLECT_STREAM, e)`` (the streams of a collector worker), with
   epsilon(e) and the run's weights at the round's start. A world whose episode has
   ended idles until the round's last one ends;
2. consumption: every run records its episode tick by tick into its own replay, with an
   update every ``train_every`` of its ticks (once its replay holds a batch) and a
   target sync every ``target_update_every``; the updates that the runs owe are taken
   together, one batched step per round of owed updates;
3. then, for every run at once, the metrics row, a greedy evaluation when due (the S
   evaluation worlds step together too) and, at round ends, the checkpoints.

So each run is the run ``num_envs=K, round_episodes=1`` would give (acting with the
round's start weights), computed in batch: it is reproducible for its (seed, S) and
does not depend on K. No data or gradient crosses runs: every reduction (loss means,
gradient clipping, Adam's moments, replay sampling, the RNG draws) is per run, and
run s's numbers do not depend on what the others did nor on how many share a step:
squeezed sequences are padded to a width fixed by the config (``max(trace_len,
burn_in + 1)`` steps, whole episodes to the horizon), the batched products are per
slot, the elementwise kernels work lane by lane with their scalar tail in a blank
slot after the owing runs, and the step loop is the same at every size
(``tests/test_seed_batch.py`` perturbs one run and checks the others bit for bit, and
takes one run's update alone, second of two and last of three).

Checkpoints and resume: at a round end every run's checkpoint is written (each
atomically, in its own directory, at the same episode). :meth:`SeedBatchTrainer.resume`
restarts every run from the newest episode that *all* of them have a checkpoint of (a
kill between two runs' checkpoints leaves the previous one, ``keep_checkpoints`` >= 2),
and the resumed batch equals the uninterrupted one. Each run directory is also an
ordinary run: ``macmujoco eval``, ``plot``, ``report`` read it, and ``macmujoco train
--resume`` continues it alone (then with the single run's rules).

Differences from S separate single runs: a single run with ``num_envs=1`` acts with the
weights of the moment (updates take effect mid-episode) and explores from its learner's
stream; a batch run acts with each round's start weights. ``python -m
eval.bench.seed_batch`` compares the two statistically. With S = 1 a batch run is the
``num_envs=K, round_episodes=1`` single run in every discrete quantity (actions,
episodes, replay, updates) with the same float values up to the last bits of the
batched products (``tests/test_seed_batch.py``): the Dec update runs the step loop
on padded sequences, and acting computes every run's Q-values in stacked form.
"""

from __future__ import annotations

import copy
import csv
import time
from collections.abc import Callable, Generator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from learners import checkpoint as ckpt
from learners.base import (
    action_mask,
    explore_draw,
    masked_argmax,
    semi_mdp_double_q_loss,
    split_state,
    squeezed_q,
)
from learners.batched_nets import StackedNets
from learners.cen_ddrqn import conditional_allowed
from learners.collector import INFO_KEYS
from learners.config import ACTOR_CRITIC_ALGOS, Config
from learners.replay import TickBatch
from learners.rollout import COLLECT_STREAM, EVAL_STREAM, TRAIN_STREAM, derive_seed
from learners.train import METRIC_COLUMNS, Trainer, _fmt, exploration
from macmujoco.envs.vector import SequentialVectorEnv, SubprocVectorEnv, VectorMacroEnv
from macmujoco.policies.episode import discounted_return

#: config fields that a batch cannot honour (field -> why).
UNBATCHABLE = {
    "collect_mode": "a batch collects in synchronous rounds; collect_mode 'async' is "
                    "not reproducible and cannot be batched",
    "round_episodes": "a batch's rounds hold one episode per run (round_episodes must be 0)",
    "init_from": "init_from is per run: start each run from its weights alone",
}
#: the share of the machine's available memory a batch may plan to use.
MEMORY_HEADROOM = 0.8


def check_batch(cfgs: Sequence[Config]) -> None:
    """Refuse a batch that cannot run: runs that differ in more than their seed, seeds
    duplicated or negative, options a batch cannot honour (named with the reason)."""
    if not cfgs:
        raise ValueError("a seed batch needs at least one run (S >= 1)")
    seeds = [c.seed for c in cfgs]
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds {seeds} must be non-negative")
    dup = sorted({s for s in seeds if seeds.count(s) > 1})
    if dup:
        raise ValueError(f"seeds {dup} appear more than once in the batch {seeds}")
    base = cfgs[0].to_dict()
    base.pop("seed")
    for c in cfgs[1:]:
        d = c.to_dict()
        d.pop("seed")
        if d != base:
            diff = sorted(k for k in base if base[k] != d.get(k))
            raise ValueError(f"the runs of a batch may differ only in their seed; seed "
                             f"{c.seed} differs in {diff}")
    c = cfgs[0]
    if c.algo in ACTOR_CRITIC_ALGOS:
        raise ValueError(f"algo={c.algo!r} cannot be seed-batched: a batch runs the replay "
                         "learners' stacked networks and updates; train its seeds with the "
                         "process launchers (sweep --workers, ray, slurm)")
    bad = []
    if c.collect_mode != "sync":
        bad.append("collect_mode")
    if c.round_episodes:
        bad.append("round_episodes")
    if c.init_from is not None:
        bad.append("init_from")
    if bad:
        raise ValueError("options that cannot be batched: " +
                         "; ".join(f"{k}={getattr(c, k)!r} ({UNBATCHABLE[k]})" for k in bad))


def estimate_memory_bytes(cfg: Config, spec: Any, S: int) -> int:
    """Resident memory of S runs (bytes), dominated by the replays: per stored tick the
    joint observations (twice), masks, actions, accumulators and (``stored``) recurrent
    states; plus the networks (online, target, two Adam moments) and a fixed 400 MB for
    the interpreter, torch and the envs."""
    n, D, A = spec.n_agents, sum(spec.obs_dims), sum(spec.n_actions)
    per_tick = 2 * 4 * D + A + 8 * n + 4 + n + 4 * n + 8 * n + 4 + 8 + 8
    if cfg.trace_len > 0 and cfg.trace_state == "stored":
        k = 2 if cfg.rnn_type == "lstm" else 1
        per_tick += 4 * (n if cfg.algo != "cen-ddrqn" else 1) * k * cfg.rnn_hidden
    H = cfg.rnn_hidden
    params = 4 * (D * H + 8 * H * H + H * 64 + 64 * A) * max(1, n)
    return int(S * (cfg.replay_capacity * per_tick + 4 * 4 * params) + 400e6)


def available_memory_bytes() -> int:
    """MemAvailable of /proc/meminfo (bytes); 0 where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _blank_batch(tb: TickBatch) -> TickBatch:
    """A batch of the same shapes with nothing valid (the slot of a run that owes no
    update in this step: its outputs are computed and thrown away)."""
    z = {k: np.zeros_like(v) for k, v in vars(tb).items()}
    return TickBatch(**z)


def _cat_batches(tbs: list[TickBatch]) -> TickBatch:
    return TickBatch(**{k: np.concatenate([getattr(t, k) for t in tbs])
                        for k in vars(tbs[0])})


class SeedBatchTrainer:
    """Train the runs ``cfgs`` (one config, seeds differ) into ``run_dirs`` as one batch
    (see the module docstring). ``num_envs`` of the config: the collector worker
    processes the worlds are spread over (1: in this process)."""

    def __init__(self, cfgs: Sequence[Config], run_dirs: Sequence[str | Path], *,
                 progress: bool = True, tensorboard: bool = False, overwrite: bool = False,
                 keep_checkpoints: int = 2, env_factory: Callable[[Config], Any] | None = None,
                 _trainers: list[Trainer] | None = None) -> None:
        cfgs = list(cfgs)
        check_batch(cfgs)
        if len(run_dirs) != len(cfgs):
            raise ValueError(f"{len(cfgs)} runs but {len(run_dirs)} run directories")
        if keep_checkpoints == 1:
            raise ValueError("keep_checkpoints=1 cannot resume a batch killed between two "
                             "runs' checkpoints; keep 2 or more (0: all)")
        self.cfg, self.S = cfgs[0], len(cfgs)
        self.progress, self.tensorboard = progress, tensorboard
        from learners.run_env import make_env
        self._env_factory = env_factory or make_env
        torch.set_num_threads(self.cfg.torch_threads)
        if _trainers is None:
            from learners.base import EnvSpec
            self._check_memory(EnvSpec.from_env(self._env_factory(self.cfg)))
            _trainers = [Trainer(c, d, progress=False, tensorboard=False, overwrite=overwrite,
                                 keep_checkpoints=keep_checkpoints,
                                 env_factory=self._env_factory)
                         for c, d in zip(cfgs, run_dirs)]
        self.trainers = _trainers
        self.learners = [t.learner for t in self.trainers]
        first = self.learners[0]
        self.spec = first.spec
        self.kind = "dec" if hasattr(first, "nets") else "cen"
        self.nets = StackedNets(self.learners)
        width = self.cfg.trace_len if self.cfg.trace_len > 0 else self.spec.horizon
        self.width = width
        if self.kind == "dec":              # Cen updates run alone (see _updates)
            for lr in self.learners:
                lr.squeeze_width = width
            # the squeeze is one call over all runs' traces, through a copy of the first
            # learner that keeps no state (the start states are gathered per run)
            self._squeezer = copy.copy(first)
            self._squeezer.stores_state = False
        self.batch_size = int(self.cfg.batch_size)
        self.wall_time = max(t.wall_time for t in self.trainers)
        self._worlds: VectorMacroEnv | None = None
        self._eval_worlds: VectorMacroEnv | None = None
        self._pool: SubprocVectorEnv | None = None

    def _check_memory(self, spec: Any) -> None:
        """MemoryError where the batch's estimated memory exceeds what the machine has."""
        need, have = estimate_memory_bytes(self.cfg, spec, self.S), available_memory_bytes()
        if have and need > MEMORY_HEADROOM * have:
            raise MemoryError(
                f"a batch of S={self.S} runs needs about {need / 2**30:.1f} GiB (replays of "
                f"{self.cfg.replay_capacity} ticks each) but this machine has "
                f"{have / 2**30:.1f} GiB available ({MEMORY_HEADROOM:.0%} may be used); "
                "use fewer seeds per process (--seeds-per-process) or a smaller replay")

    # ------------------------------------------------------------------ resume
    @classmethod
    def resume(cls, run_dirs: Sequence[str | Path], *, episodes: int | None = None,
               progress: bool = True, tensorboard: bool = False, keep_checkpoints: int = 2,
               env_factory: Callable[[Config], Any] | None = None) -> SeedBatchTrainer:
        """Continue the batch of ``run_dirs`` from the newest episode every run has a
        checkpoint of (runs without any start again from episode 0)."""
        run_dirs = [Path(d) for d in run_dirs]
        lists = [ckpt.list_checkpoints(d) for d in run_dirs]
        if not all(lists):
            common = None
        else:
            shared = set.intersection(*({e for e, _ in lst} for lst in lists))
            if not shared:
                raise ValueError(f"the runs {[str(d) for d in run_dirs]} share no checkpoint "
                                 "episode; they were not trained as one batch")
            common = max(shared)
        trainers = []
        for d, lst in zip(run_dirs, lists):
            if common is None:
                cfg = Config.from_yaml(d / "config.yaml")
                if episodes is not None:
                    cfg = cfg.replace(episodes=episodes)
                trainers.append(Trainer(cfg, d, progress=False, tensorboard=False,
                                        overwrite=True, keep_checkpoints=keep_checkpoints,
                                        env_factory=env_factory))
                continue
            for e, p in lst:          # checkpoints past the common one are dropped
                if e > common:
                    p.unlink()
            trainers.append(Trainer.resume(d, episodes=episodes, progress=False,
                                           tensorboard=False,
                                           keep_checkpoints=keep_checkpoints,
                                           env_factory=env_factory))
        return cls([t.cfg for t in trainers], run_dirs, progress=progress,
                   tensorboard=tensorboard, keep_checkpoints=keep_checkpoints,
                   env_factory=env_factory, _trainers=trainers)

    # ------------------------------------------------------------------- worlds
    def _open_worlds(self) -> None:
        K = self.cfg.num_envs
        if K > 1:   # one pool of 2S worlds: run s trains in world 2s, evaluates in 2s + 1
            self._pool = SubprocVectorEnv(_EnvMaker(self._env_factory, self.cfg), 2 * self.S,
                                          workers=K)
            self._worlds = _WorldView(self._pool, list(range(0, 2 * self.S, 2)))
            self._eval_worlds = _WorldView(self._pool, list(range(1, 2 * self.S, 2)))
        else:
            self._worlds = SequentialVectorEnv.of([t.env for t in self.trainers])
            self._eval_worlds = SequentialVectorEnv.of([t.eval_env for t in self.trainers])

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
        self._pool = self._worlds = self._eval_worlds = None

    # ------------------------------------------------------------------ acting
    def _episodes(self, worlds: VectorMacroEnv, seeds: list[int], epsilon: float,
                  rngs: list[np.random.Generator] | None, params: dict[str, torch.Tensor],
                  keep_ticks: bool, reset_state: bool = False) -> list[dict[str, Any]]:
        """One episode in every world (all S), acting epsilon-greedily with the stacked
        ``params`` (``reset_state``: every decision from the zero state); returns per run
        its ticks (``keep_ticks``) and rewards."""
        lr0 = self.learners[0]
        agents = list(self.spec.agents)
        agent0, N, S = agents[0], len(agents), self.S
        stores = lr0.stores_state and keep_ticks
        from_zero = reset_state or lr0._from_zero(epsilon)
        obs, infos = worlds.reset(list(range(S)), seeds)
        G = self.nets.G
        H, D, A = int(self.cfg.rnn_hidden), self.nets.in_dim, self.nets.n_actions
        lstm = self.nets.rnn_type == "lstm"
        h = torch.zeros(G, 1, H)
        c = torch.zeros(G, 1, H) if lstm else None
        per = self.nets.per_run
        h_in = [np.zeros((per, (2 if lstm else 1) * H), np.float32) for _ in range(S)]
        out: list[dict[str, Any]] = [{"ticks": [], "rewards": []} for _ in range(S)]
        active = np.ones(S, bool)
        obs_dims, n_actions = self.spec.obs_dims, self.spec.n_actions
        while active.any():
            x = np.zeros((G, 1, 1, D), np.float32)
            ready = np.zeros((S, N), bool)
            for s in np.flatnonzero(active):
                inf = infos[s]
                ready[s] = [bool(inf[a]["mac_done"]) for a in agents]
                if self.kind == "dec":
                    for i, a in enumerate(agents):
                        if ready[s, i]:
                            x[s * N + i, 0, 0, :obs_dims[i]] = np.asarray(obs[s][a],
                                                                         np.float32).ravel()
                elif ready[s].any():
                    x[s, 0, 0, :] = np.concatenate(
                        [np.asarray(obs[s][a], np.float32).ravel() for a in agents])
            decides = ready.reshape(-1) if self.kind == "dec" else ready.any(1)  # [G]
            if stores:
                state = torch.cat([h[:, 0], c[:, 0]], -1) if lstm else h[:, 0]
                state_np = state.numpy()
                for g in np.flatnonzero(decides):
                    h_in[g // per][g % per] = state_np[g]
            hidden = None if from_zero else ((h, c) if lstm else h)
            with torch.no_grad():
                q, new = self.nets(torch.from_numpy(x), hidden, params=params)
            q = q.view(G, -1)
            if not from_zero:
                keep = torch.from_numpy(~decides).view(G, 1, 1)
                if lstm:
                    h, c = torch.where(keep, h, new[0]), torch.where(keep, c, new[1])
                else:
                    h = torch.where(keep, h, new)
            actions: list[dict[str, int] | None] = [None] * S
            if self.kind == "dec":
                allowed = np.zeros((G, A), bool)
                for s in np.flatnonzero(active):
                    for i, a in enumerate(agents):
                        if ready[s, i]:
                            allowed[s * N + i, :n_actions[i]] = action_mask(infos[s][a],
                                                                           n_actions[i])
                greedy = masked_argmax(q, torch.from_numpy(allowed)).numpy()
                for s in np.flatnonzero(active):
                    act = {}
                    for i, a in enumerate(agents):
                        if not ready[s, i]:
                            act[a] = int(infos[s][a]["cur_mac"])
                        else:
                            act[a] = self._choose(allowed[s * N + i], int(greedy[s * N + i]),
                                                  epsilon, rngs[s] if rngs else None)
                    actions[s] = act
            else:
                fixed = np.full((S, N), -1, np.int64)
                masks = [np.ones((S, n), bool) for n in n_actions]
                for s in np.flatnonzero(active):
                    for i, a in enumerate(agents):
                        if not ready[s, i]:
                            fixed[s, i] = int(infos[s][a]["cur_mac"])
                        masks[i][s] = action_mask(infos[s][a], n_actions[i])
                allowed = conditional_allowed(fixed, masks, lr0.table)
                greedy = masked_argmax(q, torch.from_numpy(allowed)).numpy()
                for s in np.flatnonzero(active):
                    if not ready[s].any():
                        actions[s] = {a: int(fixed[s, i]) for i, a in enumerate(agents)}
                        continue
                    j = self._choose(allowed[s], int(greedy[s]), epsilon,
                                     rngs[s] if rngs else None)
                    comps = lr0.table[j]
                    actions[s] = {a: (int(comps[i]) if ready[s, i] else int(fixed[s, i]))
                                  for i, a in enumerate(agents)}
            step = worlds.step(actions)
            for s in np.flatnonzero(active):
                nxt, nxt_infos = step.obs[s], step.infos[s]
                r = float(step.rewards[s][agent0])
                out[s]["rewards"].append(r)
                if keep_ticks:
                    out[s]["ticks"].append((
                        obs[s], {a: int(nxt_infos[a]["cur_mac"]) for a in agents}, r, nxt,
                        bool(step.terminations[s][agent0]), bool(step.truncations[s][agent0]),
                        {a: {k: v[k] for k in INFO_KEYS if k in v} for a, v in nxt_infos.items()},
                        h_in[s].copy() if stores else None))
                obs[s], infos[s] = nxt, nxt_infos
                if step.done[s]:
                    active[s] = False
        return out

    @staticmethod
    def _choose(allowed: np.ndarray, greedy: int, epsilon: float,
                rng: np.random.Generator | None) -> int:
        """:meth:`learners.base.Learner._explore_or_greedy` with the greedy index given
        (``rng`` None: greedy, no draws)."""
        explored = None if rng is None else explore_draw(allowed, epsilon, rng)
        return greedy if explored is None else explored

    # ---------------------------------------------------------------- updates
    def _consume(self, s: int, ticks: list[tuple], hyst: float
                 ) -> Generator[int, float, tuple[float, int, float | None]]:
        """Record run s's episode tick by tick (as :meth:`Trainer._consume_episode`),
        yielding at every update it owes (the batch sends back that update's loss)."""
        tr, lr, cfg = self.trainers[s], self.learners[s], self.cfg
        losses: list[float] = []
        total, disc = 0.0, 1.0
        for obs, ran, r, next_obs, term, trunc, infos, hidden in ticks:
            lr.record(obs, ran, r, next_obs, term, trunc, infos, hidden=hidden)
            total += disc * r
            disc *= cfg.gamma
            tr.ticks += 1
            if tr.ticks % cfg.train_every == 0 and lr.ready_to_train():
                loss = yield s
                tr.updates += 1
                losses.append(float(loss))
            if tr.ticks % cfg.target_update_every == 0:
                lr.sync_target()
                self.nets.invalidate_target()
        lr.end_episode()
        return total, len(ticks), (float(np.mean(losses)) if losses else None)

    def _consume_round(self, played: list[dict[str, Any]], hyst: float
                       ) -> list[tuple[float, int, float | None]]:
        """Every run records its episode (:meth:`_consume`); the updates the runs owe are
        taken together, one batched step per round of owed updates (Dec; a Cen run takes
        each of its updates alone, with its own network, as a single run does). Returns per run
        (train return, ticks, mean loss or None)."""
        gens = [self._consume(s, played[s]["ticks"], hyst) for s in range(self.S)]
        results: list[Any] = [None] * self.S
        pending: set[int] = set()

        def advance(s: int, loss: float | None) -> None:
            try:
                gens[s].send(loss) if loss is not None else next(gens[s])
                pending.add(s)
            except StopIteration as done:
                results[s] = done.value
                pending.discard(s)

        for s in range(self.S):
            advance(s, None)
        while pending:
            owing = sorted(pending)
            losses = self._updates(owing, hyst)
            for s in owing:
                advance(s, losses[s])
        return results

    def _updates(self, owing: list[int], hyst: float) -> dict[int, float]:
        """One update of each run of ``owing``: one batched step (Dec) or each run's own
        :meth:`~learners.base.Learner.train_step` (Cen: its fused ``nn.LSTM`` alone is
        faster than the stacked step loop). Returns each run's loss."""
        if self.kind == "dec":
            return self._update(owing, hyst)
        return {s: self.learners[s].train_step(hyst)["loss"] for s in owing}

    def _update(self, owing: list[int], hyst: float) -> dict[int, float]:
        """One batched Dec gradient step of the runs ``owing``: their slots, in order, and
        one blank slot after them (computed and thrown away). A run's numbers do not
        depend on its place in the step nor on how many runs share it: the batched
        products are per slot, the elementwise kernels lane by lane (their scalar tail
        falls in the blank slot), and the step loop is used at every size."""
        B, n, k = self.batch_size, len(owing) + 1, self.learners[0].burn_in
        tbs = [self.learners[s].replay.sample(B, self.cfg.trace_len, width=self.width)
               for s in owing]
        tb = _cat_batches([*tbs, _blank_batch(tbs[0])])
        b = self._squeezer.squeeze(tb)
        names = ("x", "act", "ret", "tau", "boot", "allowed_next", "valid")
        N = self.spec.n_agents

        def run_major(t: Any) -> Any:             # [N, n*B, ...] -> [n*N, B, ...]
            t = t.reshape(N, n, B, *t.shape[2:])
            t = t.transpose(0, 1) if isinstance(t, torch.Tensor) else t.swapaxes(0, 1)
            return t.reshape(n * N, B, *t.shape[3:])
        b = {m: run_major(b[m]) for m in names} | {"row": run_major(b["row"])}
        h0 = self._start_states(b["row"], owing)
        runs = [*owing, owing[0]]             # the blank slot: a detached copy of a run's weights
        lr0 = self.learners[0]
        per_sample, _ = semi_mdp_double_q_loss(
            *squeezed_q(self.nets.bind(self.nets.params(runs=runs)),
                        self.nets.bind(self.nets.params(target=True, runs=runs)), b["x"], h0, k,
                        lr0.memoryless, "next_state_from_zero" in lr0.rules),
            *(b[m][:, :, k:] for m in names[1:]), self.learners[0].gamma, hyst,
            self.learners[0].hysteresis_form)
        valid = b["valid"][:, :, k:]
        per_slot = per_sample.sum((1, 2)) / valid.sum((1, 2)).clamp(min=1)
        per_run = per_slot.detach().view(n, -1).mean(1)
        for s in owing:
            self.learners[s].optimiser.zero_grad(set_to_none=True)
        per_slot.sum().backward()
        losses = {}
        for j, s in enumerate(owing):
            lr = self.learners[s]
            if lr.grad_clip > 0:
                lr._clip_gradients(lr.grad_clip)
            lr.optimiser.step()
            lr.updates += 1
            losses[s] = float(per_run[j])
        return losses

    def _start_states(self, rows: np.ndarray, owing: list[int]) -> Any:
        """The stored start state of each slot of ``owing`` and the blank one
        ([n * per_run, B, values]; None: zero states)."""
        lr0 = self.learners[0]
        if not lr0.stores_state:
            return None
        per = self.nets.per_run
        out = np.zeros((rows.shape[0], rows.shape[1], lr0.replay.hidden.shape[-1]), np.float32)
        for j, s in enumerate(owing):
            for i in range(per):
                g = j * per + i
                out[g] = self.learners[s].replay.hidden[rows[g, :, 0], i]
        return split_state(torch.from_numpy(out), self.nets.rnn_type)

    # ------------------------------------------------------------------- train
    def train(self, stop_after: int | None = None) -> list[Any]:
        """Run every run to ``episodes`` (or ``stop_after`` more rounds, leaving the batch
        as a kill would); returns each run's :class:`~learners.train.TrainResult`."""
        from learners.train import TrainResult
        cfg, S = self.cfg, self.S
        start = [t.episode for t in self.trainers]
        if len(set(start)) != 1:
            raise ValueError(f"the runs of a batch must be at the same episode, got {start}")
        episode = start[0]
        bar = tqdm(total=cfg.episodes * S, initial=episode * S, disable=not self.progress,
                   unit="ep", dynamic_ncols=True, mininterval=0.5,
                   desc=f"{cfg.algo} {cfg.env} x{S} seeds")
        files = [open(t.run_dir / "metrics.csv", "a", newline="") for t in self.trainers]
        writers = [csv.writer(f) for f in files]
        tb = None
        if self.tensorboard:
            from torch.utils.tensorboard import SummaryWriter
            tb = [SummaryWriter(str(t.run_dir / "tb"), purge_step=episode + 1)
                  for t in self.trainers]
        seeds = [c.cfg.seed for c in self.trainers]
        stopped = False
        self._open_worlds()
        try:
            rounds = 0
            while episode < cfg.episodes:
                if stop_after is not None and rounds >= stop_after:
                    stopped = True
                    break
                t0 = time.perf_counter()
                eps, hyst = exploration(cfg, episode)
                rngs = [np.random.default_rng(derive_seed(s, COLLECT_STREAM, episode))
                        for s in seeds]
                played = self._episodes(self._worlds, [derive_seed(s, TRAIN_STREAM, episode)
                                                       for s in seeds],
                                        eps, rngs, self.nets.detached(), keep_ticks=True)
                results = self._consume_round(played, hyst)
                episode += 1
                evals: list[float | None] = [None] * S
                resets: list[float | None] = [None] * S
                if episode % cfg.eval_every == 0:
                    evals = self._evaluate(episode - 1)
                    if cfg.eval_reset_state:
                        resets = self._evaluate(episode - 1, reset_state=True)
                self.wall_time += time.perf_counter() - t0
                for s, tr in enumerate(self.trainers):
                    train_ret, n, loss = results[s]
                    tr.episode = episode
                    if evals[s] is not None:
                        tr.last_eval = evals[s]
                    tr.wall_time = self.wall_time
                    row = [episode, tr.ticks, n, train_ret, evals[s], eps, hyst, loss,
                           tr.updates, round(self.wall_time, 3)]
                    if cfg.eval_reset_state:
                        row.append(resets[s])
                    tr.rows.append(row)
                    writers[s].writerow([_fmt(v) for v in row])
                    if tb is not None:
                        Trainer._log_tb(tb[s], row)
                for f in files:
                    f.flush()
                bar.update(S)
                if evals[0] is not None:
                    bar.set_postfix(eval=f"{np.mean(evals):.2f}", eps=f"{eps:.2f}",
                                    refresh=False)
                rounds += 1
                crossed = bool(cfg.checkpoint_every) and episode % cfg.checkpoint_every == 0
                if crossed or self.trainers[0]._time_checkpoint_due():
                    self.save_checkpoints()
        finally:
            self.close()
            for f in files:
                f.close()
            bar.close()
            if tb is not None:
                for w in tb:
                    w.close()
        if not stopped:
            done = ckpt.list_checkpoints(self.trainers[0].run_dir)
            if not done or done[-1][0] != episode:
                self.save_checkpoints()
        return [TrainResult(t.run_dir, t.episode, t.ticks, t.updates, t.wall_time, t.last_eval)
                for t in self.trainers]

    def save_checkpoints(self) -> None:
        """Every run's checkpoint at this round's end (each written atomically)."""
        for t in self.trainers:
            t.save_checkpoint()

    def _evaluate(self, e: int, reset_state: bool = False) -> list[float]:
        """Every run's mean discounted greedy return over ``eval_episodes`` episodes
        (seeds ``derive_seed(seed, EVAL_STREAM, e, k)``, as a single run's);
        ``reset_state``: every decision from the zero state."""
        cfg = self.cfg
        params = self.nets.detached()
        vals = np.zeros((self.S, cfg.eval_episodes))
        for k in range(cfg.eval_episodes):
            seeds = [derive_seed(t.cfg.seed, EVAL_STREAM, e, k) for t in self.trainers]
            played = self._episodes(self._eval_worlds, seeds, 0.0, None, params,
                                    keep_ticks=False, reset_state=reset_state)
            for s in range(self.S):
                vals[s, k] = discounted_return(played[s]["rewards"], cfg.gamma)
        return [float(np.mean(v)) for v in vals]


class _WorldView(VectorMacroEnv):
    """Worlds ``ids`` of a vector env seen as worlds 0..len(ids)-1 (reset and step only)."""

    def __init__(self, vec: VectorMacroEnv, ids: list[int]) -> None:
        self.vec, self.ids, self.num_worlds = vec, ids, len(ids)
        self.possible_agents = vec.possible_agents

    def reset(self, world_ids: Sequence[int],
              seeds: Sequence[int | None] | None = None) -> tuple[list[dict], list[dict]]:
        return self.vec.reset([self.ids[w] for w in world_ids], seeds)

    def step(self, actions: Sequence[dict[str, int] | None]) -> Any:
        full: list[dict[str, int] | None] = [None] * self.vec.num_worlds
        for w, a in zip(self.ids, actions):
            full[w] = a
        st = self.vec.step(full)
        pick = self.ids
        return type(st)(*([getattr(st, f)[w] for w in pick] for f in
                          ("obs", "rewards", "terminations", "truncations", "infos")),
                        st.stepped[pick], st.done[pick])

    def ready(self) -> np.ndarray:
        return self.vec.ready()[self.ids]

    def active(self) -> np.ndarray:
        return self.vec.active()[self.ids]

    def close(self) -> None:
        pass


class _EnvMaker:
    """A picklable ``() -> env`` for the worker processes: ``factory(cfg)``."""

    def __init__(self, factory: Callable[[Config], Any], cfg: Config) -> None:
        self.factory, self.cfg = factory, cfg

    def __call__(self) -> Any:
        return self.factory(self.cfg)


def train_batch(cfg_dicts: list[dict[str, Any]], run_dirs: list[str], *,
                keep_checkpoints: int = 2, progress: bool = False,
                outputs: Any = None) -> list[dict[str, Any]]:
    """Train, resume or skip one batch (the seed-batch launcher's job, in a worker process
    or a Ray task); returns a summary per run as :func:`learners.sweep.train_seed` does."""
    import os
    import socket
    cfgs = [Config.from_dict(d) for d in cfg_dicts]
    t0 = time.perf_counter()
    host = f"{socket.gethostname()}:{os.getpid()}"
    dirs = [Path(d) for d in run_dirs]
    lists = [ckpt.list_checkpoints(d) for d in dirs]
    from learners.sweep import check_same_run
    resumed_at = None
    if any(lists):
        for c, d, lst in zip(cfgs, dirs, lists):
            if lst:
                check_same_run(d, ckpt.load(lst[-1][1])["config"], c)
        done = [lst[-1][0] if lst else 0 for lst in lists]
        if min(done) >= cfgs[0].episodes:
            out = []
            for c, d, lst in zip(cfgs, dirs, lists):
                counters = ckpt.load(lst[-1][1])["counters"]
                out.append({"seed": c.seed, "run_dir": str(d), "skipped": True, "host": host,
                            "episodes": int(counters["episode"]),
                            "wall_time": float(counters["wall_time"]),
                            "elapsed": time.perf_counter() - t0,
                            "last_eval": counters["last_eval"],
                            "resumed_at": int(counters["episode"])})
            return out
        trainer = SeedBatchTrainer.resume(dirs, episodes=cfgs[0].episodes, progress=progress,
                                          keep_checkpoints=keep_checkpoints)
        resumed_at = trainer.trainers[0].episode
    else:
        trainer = SeedBatchTrainer(cfgs, dirs, progress=progress, overwrite=True,
                                   keep_checkpoints=keep_checkpoints)
    results = trainer.train()
    out = []
    for t, r in zip(trainer.trainers, results):
        for output in (outputs or {}).values():
            output(t)
        out.append({"seed": t.cfg.seed, "run_dir": str(t.run_dir), "skipped": False,
                    "host": host, "episodes": r.episodes, "wall_time": r.wall_time,
                    "elapsed": time.perf_counter() - t0, "last_eval": r.last_eval,
                    "resumed_at": resumed_at})
    return out


__all__ = ["METRIC_COLUMNS", "SeedBatchTrainer", "check_batch", "estimate_memory_bytes",
           "train_batch"]
