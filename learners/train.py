"""The training loop: episodes, epsilon-greedy acting, updates, evaluation, checkpoints.

:class:`Trainer` runs one configuration (:class:`~learners.config.Config`) into a run
directory::

    runs/NAME/
        config.yaml          the resolved configuration
        metrics.csv          one row per training episode (see METRIC_COLUMNS)
        tb/                  TensorBoard events
        checkpoints/         ep0000500.pt ... written atomically every checkpoint_every
        ...                  what the end-of-run outputs write (``train(outputs=...)``;
                             ``macmujoco train`` hands it curve.png and final.mp4)

Loop (ticks are decision steps, counted over the whole run):

* training episode ``e`` (0-based) resets its env from ``derive_seed(seed, 0, e)``,
  acts with ``epsilon(e)`` and records every tick into the learner;
* every ``train_every`` ticks one ``train_step(hysteresis(e))``; every
  ``target_update_every`` ticks ``sync_target()``;
* after every training episode ``episode_update()`` where the learner has one: the
  on-policy actor-critics (:mod:`learners.actor_critic`) update there, on their last
  ``train_freq`` episodes, and do nothing per tick;
* epsilon and the hysteretic factor are linear in the episode index from their
  ``*_start`` to ``*_end`` values over ``eps_decay_episodes`` episodes;
* after every ``eval_every``-th episode, ``eval_episodes`` greedy episodes on a separate
  env (seeds ``derive_seed(seed, 1, e, k)``) give ``eval_return``, the mean discounted
  return ``sum_t gamma^t r_t`` (the paper's measure). ``train_return`` is the discounted
  return of the training episode itself. With ``eval_reset_state`` the same episodes are
  also played with the recurrent state reset at every decision (``eval_return_reset``).
  An actor-critic samples its policy there (the authors' evaluation) and also plays
  the same episodes greedily, its most probable macro-action (``eval_return_greedy``);
* after every ``checkpoint_every``-th episode, and when ``checkpoint_minutes`` of wall
  time have passed since the last one (the first after at most
  :data:`FIRST_CHECKPOINT_MINUTES`), and at the end, a checkpoint holds the learner's
  ``state_dict()`` (networks, targets, optimisers, its RNGs, replay), the global RNG
  states, the counters and all metric rows. Checkpoints do not change the trajectory.

With ``num_envs`` K > 1 the episodes are collected by K worker processes in rounds of
``round_episodes`` (default K) episodes acting with the round's start weights (:mod:`learners.collector`); the
learner then records them in episode order, with the same updates per tick collected,
evaluations and checkpoints (these at round ends). K = 1 is the in-process loop above.
The learner runs on ``device`` (``cpu``, ``cuda``, ``auto``); acting in workers on the CPU.

``train(until=...)`` stops the loop early (the learning benchmark stops at a target
return); ``train(outputs=...)`` runs callables at the end of a finished run (the
learning curve and the video of :mod:`eval`, supplied by the CLI: this layer imports
nothing above it).

Resuming loads the newest checkpoint, truncates ``metrics.csv`` to it and continues; as
every episode's env seed depends only on (seed, episode) and all other state is in the
checkpoint, the resumed run is identical to the uninterrupted one (``wall_time`` aside).
A run killed before its first checkpoint resumes by starting again from episode 0 with
its ``config.yaml`` (saying so on stderr).
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import random
import shutil
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from learners import checkpoint as ckpt
from learners.base import EnvSpec, resolve_device
from learners.collector import (
    CollectedEpisode,
    Collector,
    CollectorError,
    Job,
    record_collected,
)
from learners.config import ACTOR_CRITIC_ALGOS, Config
from learners.registry import make_learner
from learners.rollout import (
    COLLECT_STREAM,
    EVAL_STREAM,
    TRAIN_STREAM,
    derive_seed,
    greedy_episode,
    recorded_episode,
)
from learners.run_env import make_env

METRIC_COLUMNS = ("episode", "ticks", "episode_ticks", "train_return", "eval_return",
                  "epsilon", "hysteresis", "loss", "updates", "wall_time")
#: the column a run with ``eval_reset_state`` adds after :data:`METRIC_COLUMNS`: the
#: same evaluation with the recurrent state reset at every decision.
RESET_EVAL_COLUMN = "eval_return_reset"


#: the column an actor-critic's run adds last: the same evaluation with the most probable
#: macro-action at every decision (``eval_return`` samples the policy, as the authors
#: evaluate).
GREEDY_EVAL_COLUMN = "eval_return_greedy"


def metric_columns(cfg: Config) -> tuple[str, ...]:
    """The columns of a run's ``metrics.csv``: :data:`METRIC_COLUMNS`, then
    :data:`RESET_EVAL_COLUMN` where ``cfg.eval_reset_state``, then
    :data:`GREEDY_EVAL_COLUMN` for an actor-critic."""
    return METRIC_COLUMNS + ((RESET_EVAL_COLUMN,) if cfg.eval_reset_state else ()) + \
        ((GREEDY_EVAL_COLUMN,) if cfg.algo in ACTOR_CRITIC_ALGOS else ())
#: config fields that may differ when resuming (they do not change the trajectory).
RESUMABLE_CHANGES = ("episodes", "checkpoint_every", "checkpoint_minutes", "video_backend")
#: minutes to the first wall-time checkpoint of a ``train()`` call at most (then every
#: ``checkpoint_minutes``), so that a run killed early still has one to resume from.
FIRST_CHECKPOINT_MINUTES = 1.0
#: files of a run directory that a fresh run with ``overwrite`` removes (with the
#: checkpoints and tb/): its own, and those of the end-of-run outputs ``macmujoco train``
#: hands it.
RUN_OUTPUTS = ("metrics.csv", "config.yaml", "curve.png", "final.mp4", "optimal.json")


def schedule(start: float, end: float, episode: int, span: int) -> float:
    """Linear ``start -> end`` over ``span`` episodes, then ``end`` (span 0: ``end``)."""
    if span <= 0:
        return float(end)
    frac = min(1.0, episode / span)
    return float(start + (end - start) * frac)


def exploration(cfg: Config, episode: int) -> tuple[float, float]:
    """(epsilon, hysteresis factor) of training episode ``episode`` (0-based): both hold
    their start values for ``eps_hold_episodes`` episodes, then go linearly to their end
    values over ``eps_decay_episodes``."""
    e = max(0, episode - cfg.eps_hold_episodes)
    h_start, h_end = cfg.hysteresis_schedule
    return (schedule(cfg.eps_start, cfg.eps_end, e, cfg.eps_decay_episodes),
            schedule(h_start, h_end, e, cfg.eps_decay_episodes))


def default_learner_factory(cfg: Config, env: Any) -> Any:
    """``make_learner(cfg, EnvSpec.from_env(env))``."""
    return make_learner(cfg, EnvSpec.from_env(env))


def seed_everything(seed: int) -> None:
    """Seed Python's ``random``, NumPy's global RNG and torch (seed 0 included)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


@dataclass
class TrainResult:
    """Summary of a finished (or stopped) :meth:`Trainer.train` call."""

    run_dir: Path
    episodes: int
    ticks: int
    updates: int
    wall_time: float
    last_eval: float | None
    #: what the end-of-run outputs wrote: name -> path (e.g. ``curve``, ``video``)
    outputs: dict[str, Path] = field(default_factory=dict)


#: an end-of-run output: called with the finished :class:`Trainer`, returns the file it
#: wrote (or None).
Output = Callable[["Trainer"], "Path | None"]


def init_weights(learner: Any, cfg: Config) -> Path:
    """Load the network weights named by ``cfg.init_from`` (a run directory: its newest
    checkpoint; or a checkpoint file) into ``learner``; returns the checkpoint used.
    The source run must be of the same domain (``env``) and algorithm."""
    src = Path(cfg.init_from)
    if not src.exists():
        raise ValueError(f"init_from={cfg.init_from!r} does not exist (a run directory or "
                         "a checkpoint file)")
    path = ckpt.latest_checkpoint(src) if src.is_dir() else src
    state = ckpt.load(path)
    src_cfg = Config.from_dict(state["config"])
    for name in ("env", "algo"):
        if getattr(src_cfg, name) != getattr(cfg, name):
            raise ValueError(f"init_from={cfg.init_from!r} was trained with {name}="
                             f"{getattr(src_cfg, name)!r}; this run has {name}="
                             f"{getattr(cfg, name)!r}")
    try:
        learner.load_weights(state["learner"])
    except ValueError as exc:
        raise ValueError(f"init_from={cfg.init_from!r}: {exc}") from None
    return path


class Trainer:
    """Train ``cfg`` into ``run_dir`` (fresh) — or continue it with :meth:`resume`.

    Args:
        cfg: the configuration.
        run_dir: the run directory (created; a fresh run refuses a directory that
            already holds checkpoints or metrics unless ``overwrite``).
        progress: show a tqdm progress bar (ETA, latest eval return) on stderr.
        tensorboard: write TensorBoard events to ``run_dir/tb``.
        learner_factory: ``(cfg, env) -> Learner``; default
            ``make_learner(cfg, EnvSpec.from_env(env))``.
        keep_checkpoints: how many newest checkpoint files to keep.
        env_factory: ``cfg -> env`` of the training env(s) (default :func:`make_env`; a
            module-level function: with ``num_envs`` > 1 it is pickled to the workers).
        clock: the wall clock of the time-based checkpoints (seconds; tests mock it).
    """

    def __init__(self, cfg: Config, run_dir: str | Path, *, progress: bool = True,
                 tensorboard: bool = True, overwrite: bool = False,
                 learner_factory: Callable[[Config, Any], Any] | None = None,
                 keep_checkpoints: int = 2,
                 env_factory: Callable[[Config], Any] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 _resuming: bool = False) -> None:
        resolve_device(cfg.device)  # a device that is not there fails before any file
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.progress = progress
        self.tensorboard = tensorboard
        self.keep_checkpoints = keep_checkpoints
        self._factory = learner_factory or default_learner_factory
        self._env_factory = env_factory or make_env
        self._clock = clock
        self._last_save = clock()
        self._saved_in_call = False
        if not _resuming:
            existing = [p for p in ("metrics.csv", "checkpoints") if (self.run_dir / p).exists()]
            if existing and not overwrite:
                raise FileExistsError(
                    f"run directory {str(self.run_dir)!r} already holds {existing}; continue "
                    "it with --resume, or choose another --out (or --overwrite)"
                )
            if overwrite:
                for _, p in ckpt.list_checkpoints(self.run_dir):
                    p.unlink()
                for name in RUN_OUTPUTS:
                    (self.run_dir / name).unlink(missing_ok=True)
                if (self.run_dir / "tb").is_dir():
                    shutil.rmtree(self.run_dir / "tb")
        self.run_dir.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.torch_threads)
        seed_everything(cfg.seed)
        self.env = self._env_factory(cfg)
        self.eval_env = make_env(cfg)
        self.learner = self._factory(cfg, self.env)
        if cfg.init_from is not None and not _resuming:
            init_weights(self.learner, cfg)
        self.episode = 0  # training episodes completed
        self.ticks = 0
        self.updates = 0
        self.wall_time = 0.0
        self.rows: list[list[Any]] = []
        self.last_eval: float | None = None
        if not _resuming:
            cfg.to_yaml(self.run_dir / "config.yaml")
            self._rewrite_metrics()

    # ---------------------------------------------------------------- resume
    @classmethod
    def resume(cls, run_dir: str | Path, *, episodes: int | None = None,
               changes: dict[str, Any] | None = None, **kwargs: Any) -> Trainer:
        """Continue ``run_dir`` from its newest checkpoint.

        ``episodes`` (or ``changes``, restricted to :data:`RESUMABLE_CHANGES`) may extend
        or change the settings that do not alter the trajectory.
        """
        run_dir = Path(run_dir)
        changes = dict(changes or {})
        if episodes is not None:
            changes["episodes"] = episodes
        bad = sorted(set(changes) - set(RESUMABLE_CHANGES))
        if bad:
            raise ValueError(f"a resumed run keeps its config; {bad} cannot change "
                             f"(only {list(RESUMABLE_CHANGES)} can)")
        if not ckpt.list_checkpoints(run_dir) and (run_dir / "config.yaml").is_file():
            cfg = Config.from_yaml(run_dir / "config.yaml")
            print(f"{run_dir} has no checkpoint yet (stopped before its first one): "
                  "starting it again from episode 0 with its config.yaml", file=sys.stderr)
            return cls(cfg.replace(**changes) if changes else cfg, run_dir, overwrite=True,
                       **kwargs)
        path = ckpt.latest_checkpoint(run_dir)
        state = ckpt.load(path)
        cfg = Config.from_dict(state["config"])
        if changes:
            cfg = cfg.replace(**changes)
        self = cls(cfg, run_dir, _resuming=True, **kwargs)
        self.learner.load_state_dict(state["learner"])
        ckpt.set_global_rng_state(state["rng"])
        c = state["counters"]
        self.episode, self.ticks, self.updates = c["episode"], c["ticks"], c["updates"]
        self.wall_time = float(c["wall_time"])
        self.last_eval = c["last_eval"]
        self.rows = [list(r) for r in state["metrics"]]
        cfg.to_yaml(run_dir / "config.yaml")
        self._rewrite_metrics()
        return self

    # ------------------------------------------------------------- metrics
    def _rewrite_metrics(self) -> None:
        path = self.run_dir / "metrics.csv"
        tmp = path.with_name(".metrics.csv.tmp")
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(metric_columns(self.cfg))
            for r in self.rows:
                w.writerow([_fmt(v) for v in r])
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    def _state(self) -> dict[str, Any]:
        return {
            "config": self.cfg.to_dict(),
            "learner": self.learner.state_dict(),
            "rng": ckpt.global_rng_state(),
            "counters": {"episode": self.episode, "ticks": self.ticks,
                         "updates": self.updates, "wall_time": self.wall_time,
                         "last_eval": self.last_eval},
            "metrics": [list(r) for r in self.rows],
            "metric_columns": list(metric_columns(self.cfg)),
        }

    def save_checkpoint(self) -> Path:
        """Checkpoint the run at the current episode boundary."""
        path = ckpt.save_checkpoint(self.run_dir, self.episode, self._state(),
                                    keep=self.keep_checkpoints)
        self._last_save, self._saved_in_call = self._clock(), True
        return path

    def _time_checkpoint_due(self) -> bool:
        """``checkpoint_minutes`` have passed since the last checkpoint (the first of a
        ``train()`` call: at most FIRST_CHECKPOINT_MINUTES after its start)."""
        minutes = self.cfg.checkpoint_minutes
        if minutes <= 0:
            return False
        if not self._saved_in_call:
            minutes = min(minutes, FIRST_CHECKPOINT_MINUTES)
        return self._clock() - self._last_save >= 60.0 * minutes

    def _tick(self, hyst: float, losses: list[float]) -> None:
        """One collected tick: an update every ``train_every`` ticks, a target sync every
        ``target_update_every``."""
        cfg, learner = self.cfg, self.learner
        self.ticks += 1
        if self.ticks % cfg.train_every == 0:
            out = learner.train_step(hyst)
            if out is not None:
                self.updates += 1
                losses.append(float(out["loss"]))
        if self.ticks % cfg.target_update_every == 0:
            learner.sync_target()

    def _episode_update(self, losses: list[float]) -> None:
        """The update an on-policy learner owes at a training episode's end
        (``episode_update()``, the actor-critics of :mod:`learners.actor_critic`); the
        replay learners have none and nothing happens."""
        update = getattr(self.learner, "episode_update", None)
        out = update() if update is not None else None
        if out is not None:
            self.updates += 1
            losses.append(float(out["loss"]))

    # -------------------------------------------------------------- episodes
    def _train_episode(self, e: int, eps: float, hyst: float) -> tuple[float, int, float | None]:
        cfg, learner = self.cfg, self.learner
        losses: list[float] = []
        # the training episode's own discounted return, summed tick by tick as it runs
        # (``train_return``; the evaluations use :func:`discounted_return`)
        ret = {"sum": 0.0, "disc": 1.0}

        def train_tick(r: float) -> None:
            ret["sum"] += ret["disc"] * r
            ret["disc"] *= cfg.gamma
            self._tick(hyst, losses)

        result = recorded_episode(learner, self.env, derive_seed(cfg.seed, TRAIN_STREAM, e),
                                  eps, on_tick=train_tick)
        self._episode_update(losses)
        loss = float(np.mean(losses)) if losses else None
        return ret["sum"], result.ticks, loss

    def _consume_episode(self, ep: CollectedEpisode, hyst: float
                         ) -> tuple[float, int, float | None]:
        """Record a collected episode into the learner, tick by tick with the updates
        they owe (as :meth:`_train_episode` does while acting)."""
        gamma = self.cfg.gamma
        losses: list[float] = []
        ret = {"sum": 0.0, "disc": 1.0}

        def tick(r: float) -> None:
            ret["sum"] += ret["disc"] * r
            ret["disc"] *= gamma
            self._tick(hyst, losses)

        record_collected(self.learner, ep, on_tick=tick)
        self._episode_update(losses)
        loss = float(np.mean(losses)) if losses else None
        return ret["sum"], len(ep.ticks), loss

    def evaluate(self, e: int, *, reset_state: bool = False, greedy: bool = False) -> float:
        """Mean discounted greedy return over ``eval_episodes`` episodes (after episode e);
        ``reset_state``: every decision from the zero state; ``greedy``: an actor-critic
        takes its most probable macro-action (else it samples its policy)."""
        cfg = self.cfg
        with self.learner.reset_each_decision() if reset_state else contextlib.nullcontext(), \
                self.learner.greedy_actions() if greedy else contextlib.nullcontext():
            vals = [greedy_episode(self.learner, self.eval_env,
                                   derive_seed(cfg.seed, EVAL_STREAM, e, k)).discounted(cfg.gamma)
                    for k in range(cfg.eval_episodes)]
        return float(np.mean(vals))

    # ----------------------------------------------------------------- train
    def train(self, stop_after: int | None = None, *,
              until: Callable[[Trainer], bool] | None = None,
              outputs: Mapping[str, Output] | None = None) -> TrainResult:
        """Run until ``cfg.episodes`` episodes are done, or stop early: after ``stop_after``
        more episodes, or after the first episode for which ``until(self)`` is true
        (``self.rows[-1]`` is that episode's metrics row). A stopped run is left as if it
        had been killed: no final checkpoint or outputs; it can be resumed.

        At the end of a finished run: a final checkpoint, then every one of ``outputs``
        (name -> ``output(self)``, e.g. the learning curve and a video) in order; the
        paths they return are ``TrainResult.outputs``.
        """
        cfg = self.cfg
        writer = None
        if self.tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            writer = SummaryWriter(str(self.run_dir / "tb"), purge_step=self.episode + 1)
        bar = tqdm(total=cfg.episodes, initial=self.episode, disable=not self.progress,
                   unit="ep", dynamic_ncols=True, mininterval=0.5,
                   desc=f"{cfg.algo} {cfg.env}")
        csv_file = open(self.run_dir / "metrics.csv", "a", newline="")
        out = csv.writer(csv_file)
        columns = metric_columns(cfg)

        def log(e: int, eps: float, hyst: float, train_ret: float, n: int,
                loss: float | None, t0: float) -> None:
            """Evaluate (when due) and write the metrics row of finished episode e."""
            eval_ret = reset_ret = greedy_ret = None
            if self.episode % cfg.eval_every == 0:
                eval_ret = self.evaluate(e)
                self.last_eval = eval_ret
                if cfg.eval_reset_state:
                    reset_ret = self.evaluate(e, reset_state=True)
                if GREEDY_EVAL_COLUMN in columns:
                    greedy_ret = self.evaluate(e, greedy=True)
            self.wall_time += time.perf_counter() - t0
            row = [self.episode, self.ticks, n, train_ret, eval_ret, eps, hyst, loss,
                   self.updates, round(self.wall_time, 3)]
            if cfg.eval_reset_state:
                row.append(reset_ret)
            if GREEDY_EVAL_COLUMN in columns:
                row.append(greedy_ret)
            self.rows.append(row)
            out.writerow([_fmt(v) for v in row])
            csv_file.flush()
            if writer is not None:
                self._log_tb(writer, row, columns)
            bar.update(1)
            if eval_ret is not None:
                bar.set_postfix(eval=f"{eval_ret:.2f}", eps=f"{eps:.2f}", refresh=False)

        self._last_save, self._saved_in_call = self._clock(), False
        try:
            if cfg.num_envs == 1:
                stopped = self._train_inline(log, stop_after, until)
            elif cfg.collect_mode == "async":
                stopped = self._train_async(log, stop_after, until)
            else:
                stopped = self._train_rounds(log, stop_after, until)
        finally:
            csv_file.close()
            bar.close()
            if writer is not None:
                writer.close()
        result = TrainResult(self.run_dir, self.episode, self.ticks, self.updates,
                             self.wall_time, self.last_eval)
        if stopped:
            return result
        if not ckpt.list_checkpoints(self.run_dir) or \
                ckpt.list_checkpoints(self.run_dir)[-1][0] != self.episode:
            self.save_checkpoint()
        for name, output in (outputs or {}).items():
            path = output(self)
            if path is not None:
                result.outputs[name] = Path(path)
        return result

    def _checkpoint_due(self, every_crossed: bool) -> bool:
        return (bool(self.cfg.checkpoint_every) and every_crossed) or \
            self._time_checkpoint_due()

    def _train_inline(self, log: Callable[..., None], stop_after: int | None,
                      until: Callable[[Trainer], bool] | None) -> bool:
        """The in-process loop (``num_envs`` 1); True when stopped early."""
        cfg = self.cfg
        start_episode = self.episode
        while self.episode < cfg.episodes:
            if stop_after is not None and self.episode - start_episode >= stop_after:
                return True
            t0 = time.perf_counter()
            e = self.episode
            eps, hyst = exploration(cfg, e)
            train_ret, n, loss = self._train_episode(e, eps, hyst)
            self.episode = e + 1
            log(e, eps, hyst, train_ret, n, loss, t0)
            if self._checkpoint_due(self.episode % max(1, cfg.checkpoint_every) == 0):
                self.save_checkpoint()
            if until is not None and until(self):
                return True
        return False

    def _train_rounds(self, log: Callable[..., None], stop_after: int | None,
                      until: Callable[[Trainer], bool] | None) -> bool:
        """Rounds of ``round_episodes`` (default ``num_envs``) episodes collected by
        worker processes (see
        :mod:`learners.collector`); True when stopped early. A stop (``stop_after``,
        ``until``) drops the rest of its round, as a kill would. A worker failure
        raises :class:`CollectorError` after checkpointing the last completed round."""
        cfg, K = self.cfg, self.cfg.num_envs
        R = cfg.round_episodes or K  # episodes per round
        start_episode = self.episode
        collector = Collector(cfg, K, self._env_factory)
        try:
            while self.episode < cfg.episodes:
                if stop_after is not None and self.episode - start_episode >= stop_after:
                    return True
                t0 = time.perf_counter()
                first, last = self.episode, min(self.episode + R, cfg.episodes)
                jobs = [self._job(e) for e in range(first, last)]
                try:
                    episodes = collector.collect(self.learner.acting_weights(), jobs)
                except CollectorError:
                    self._checkpoint_after_failure()
                    raise
                crossed = False
                for ep in episodes:
                    e = ep.episode
                    eps, hyst = exploration(cfg, e)
                    train_ret, n, loss = self._consume_episode(ep, hyst)
                    self.episode = e + 1
                    log(e, eps, hyst, train_ret, n, loss, t0)
                    t0 = time.perf_counter()
                    crossed |= bool(cfg.checkpoint_every) and \
                        self.episode % cfg.checkpoint_every == 0
                    if (stop_after is not None and self.episode - start_episode >= stop_after) \
                            or (until is not None and until(self)):
                        return True
                if self._checkpoint_due(crossed):
                    self.save_checkpoint()
        finally:
            collector.close()
        return False

    def _job(self, e: int) -> Job:
        """Training episode ``e`` for a collector worker."""
        seed = self.cfg.seed
        return Job(e, derive_seed(seed, TRAIN_STREAM, e), derive_seed(seed, COLLECT_STREAM, e),
                   exploration(self.cfg, e)[0])

    def _checkpoint_after_failure(self) -> None:
        """Checkpoint the consumed episodes (unless that checkpoint exists) before a
        worker failure ends the run."""
        done = ckpt.list_checkpoints(self.run_dir)
        if self.episode > 0 and (not done or done[-1][0] != self.episode):
            self.save_checkpoint()

    def _train_async(self, log: Callable[..., None], stop_after: int | None,
                     until: Callable[[Trainer], bool] | None) -> bool:
        """``collect_mode: async`` (see :mod:`learners.collector`): each worker runs one
        episode at a time with the weights of the moment, the episodes consumed as they
        arrive; not reproducible. True when stopped early."""
        cfg = self.cfg
        start_episode, next_job = self.episode, self.episode
        collector = Collector(cfg, cfg.num_envs, self._env_factory)
        try:
            for k in range(collector.num_workers):
                if next_job < cfg.episodes:
                    collector.submit(k, self.learner.acting_weights(), [self._job(next_job)])
                    next_job += 1
            t0 = time.perf_counter()
            while self.episode < cfg.episodes:
                if stop_after is not None and self.episode - start_episode >= stop_after:
                    return True
                try:
                    k, (ep,) = collector.wait_any()
                except CollectorError:
                    self._checkpoint_after_failure()
                    raise
                if next_job < cfg.episodes:
                    collector.submit(k, self.learner.acting_weights(), [self._job(next_job)])
                    next_job += 1
                eps, hyst = exploration(cfg, ep.episode)
                train_ret, n, loss = self._consume_episode(ep, hyst)
                self.episode += 1
                log(self.episode - 1, eps, hyst, train_ret, n, loss, t0)
                t0 = time.perf_counter()
                if self._checkpoint_due(self.episode % max(1, cfg.checkpoint_every) == 0):
                    self.save_checkpoint()
                if until is not None and until(self):
                    return True
        finally:
            collector.close()
        return False

    @staticmethod
    def _log_tb(writer: Any, row: list[Any], columns: tuple[str, ...] | None = None) -> None:
        """One metrics row into TensorBoard (``columns``: the row's, default
        :data:`METRIC_COLUMNS` then the reset-state evaluation)."""
        r = dict(zip(columns or METRIC_COLUMNS, row))
        step = r["episode"]
        writer.add_scalar("train/return", r["train_return"], step)
        writer.add_scalar("train/epsilon", r["epsilon"], step)
        writer.add_scalar("train/hysteresis", r["hysteresis"], step)
        writer.add_scalar("train/episode_ticks", r["episode_ticks"], step)
        if r["loss"] is not None and math.isfinite(r["loss"]):
            writer.add_scalar("train/loss", r["loss"], step)
        if r["eval_return"] is not None:
            writer.add_scalar("eval/return", r["eval_return"], step)
        if columns is None:
            if len(row) > len(METRIC_COLUMNS) and row[len(METRIC_COLUMNS)] is not None:
                writer.add_scalar("eval/return_reset", row[len(METRIC_COLUMNS)], step)
            return
        for name, tag in ((RESET_EVAL_COLUMN, "eval/return_reset"),
                          (GREEDY_EVAL_COLUMN, "eval/return_greedy")):
            if r.get(name) is not None:
                writer.add_scalar(tag, r[name], step)
