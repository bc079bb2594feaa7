"""Seed sweeps (optionally over a grid of config settings) in a process pool or on Ray.

Every run of a sweep is one ``(grid point, seed)``: it trains ``cfg`` with the point's
settings and ``seed=s`` into ``out/seed_<s>`` (no grid) or ``out/<point>/seed_<s>``
(e.g. ``out/lr=0.001,gamma=0.95/seed_3``; see :func:`plan`). Two launchers run them:

* ``process`` (default): a pool of ``workers`` spawned processes on this machine (one
  torch thread each: ``OMP_NUM_THREADS=1`` is set before torch is imported and
  ``torch.set_num_threads(cfg.torch_threads)`` by the loop); ``workers=1`` trains in
  this process.
* ``batch``: the seeds of each grid point are trained ``seeds_per_process`` at a time as
  seed batches (:mod:`learners.seed_batch`: one process trains S independent runs,
  batching their arithmetic), the batches in a pool of ``workers`` processes (1: in
  this process). ``ray`` with ``seeds_per_process`` S > 1 makes each Ray task a batch.
  A batch writes the same ``seed_<s>`` directories; its runs follow the synchronous
  rounds rule (one episode per run per round, see :mod:`learners.seed_batch`).
* ``ray``: each run is one Ray task declaring ``cpus_per_run`` CPUs. Without an
  ``address`` the sweep starts its own local Ray instance with ``workers * cpus_per_run``
  CPUs (no dashboard, warnings only) and stops it at the end; with ``address`` (e.g.
  ``auto`` or ``10.0.0.1:6379``) it joins a running cluster and disconnects at the end; if
  this process is already connected (``ray.init`` called before) that connection is used
  and left open. A task whose worker or node is lost is retried by Ray on another node
  (``max_retries`` times; an ``OSError`` raised by the run, e.g. a hiccup of a network
  filesystem, is retried too; any other exception is the run's failure and is reported,
  not retried), and the other runs go on. On a cluster the run directories must be on a
  filesystem every node mounts at the same path (NFS, a shared volume): a retried run
  resumes from the checkpoint its lost worker wrote there, and macmujoco (with the same
  version) must be installed on every node.

Re-running the same sweep continues it: a run whose newest checkpoint is at (or past)
its episode budget is skipped (its summary read from that checkpoint; its end-of-run
outputs are not redone), a run with an earlier checkpoint is resumed from it (the
resumed run equals the uninterrupted one, see :mod:`learners.train`), a run directory
without a checkpoint starts afresh. A run directory holding a run of another config is
an error. Each finished run then runs the end-of-run ``outputs`` it is given
(``macmujoco sweep``: ``optimal.json``, and ``final.mp4`` with ``--video``);
``macmujoco sweep`` then plots the runs together into ``out/curves.png``.

This module imports torch only inside the worker and Ray only for the ``ray`` launcher.
"""

from __future__ import annotations

import itertools
import logging
import multiprocessing as mp
import os
import re
import socket
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from learners.config import Config, parse_override

if TYPE_CHECKING:
    from learners.train import Output

LAUNCHERS = ("process", "ray", "batch")
#: config fields a resumed or skipped run may differ in from the asked config.
FREE_FIELDS = ("episodes", "checkpoint_every", "checkpoint_minutes")


@dataclass
class SweepRun:
    """One run of a sweep: its grid point (``key=value`` texts), seed, config, directory."""

    point: tuple[str, ...]
    seed: int
    cfg: Config
    run_dir: Path

    @property
    def label(self) -> str:
        """E.g. ``seed 3`` or ``lr=0.001,gamma=0.95 seed 3``."""
        return " ".join([",".join(self.point), f"seed {self.seed}"] if self.point
                        else [f"seed {self.seed}"])


@dataclass
class SweepResult:
    """What :func:`sweep` did: per-run summary lines, the run dirs, the curve file
    (set by whoever plots them)."""

    out: Path
    runs: list[Path]
    lines: list[str] = field(default_factory=list)
    curves: Path | None = None
    #: the labels of the runs that failed (see :attr:`SweepRun.label`)
    failed: list[str] = field(default_factory=list)
    #: the run dirs of the runs that finished (or were already done)
    done: list[Path] = field(default_factory=list)
    #: the summaries of :func:`train_seed` of the finished runs, in plan order
    summaries: list[dict[str, Any]] = field(default_factory=list)


def seed_dir(out: str | Path, seed: int) -> Path:
    """``out/seed_<seed>``."""
    return Path(out) / f"seed_{seed}"


def _split_values(text: str) -> list[str]:
    """Split ``v1,v2`` on the commas outside brackets (``[64,64],[32]`` -> 2 values)."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return [p.strip() for p in parts]


def parse_grid(items: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``["lr=1e-3,6e-4", "gamma=0.95,0.98"]`` -> ``[("lr", ["1e-3", "6e-4"]), ...]``.

    Each item is ``key=v1,v2,...`` (a config field, values parsed as YAML like ``--set``;
    commas inside brackets belong to a value: ``mlp_sizes=[64,64],[32,32]``). Raises
    ValueError for a malformed item, an unknown field, ``seed`` (use the seeds), a key
    given twice or an empty / repeated value.
    """
    out: list[tuple[str, list[str]]] = []
    for item in items:
        if "=" not in item:
            raise ValueError(f"--grid {item!r} must look like key=v1,v2 (e.g. lr=1e-3,6e-4)")
        key, raw = item.split("=", 1)
        key = key.strip()
        values = _split_values(raw)
        if key == "seed":
            raise ValueError("--grid seed=... is not allowed: give the seeds with --seeds")
        if key in {k for k, _ in out}:
            raise ValueError(f"--grid {key!r} is given twice; list all its values in one")
        if not all(values) or len(set(values)) != len(values):
            raise ValueError(f"--grid {item!r} must list distinct non-empty values")
        for v in values:
            parse_override(f"{key}={v}")  # an unknown field is named here
        out.append((key, values))
    return out


def _point_name(point: tuple[str, ...]) -> str:
    return re.sub(r"[^A-Za-z0-9._=,+-]", "_", ",".join(point))


def plan(cfg: Config, seeds: Sequence[int], out: str | Path,
         grid: Sequence[tuple[str, list[str]]] = ()) -> list[SweepRun]:
    """The runs of a sweep: every grid point (product of the grid's values, first key
    slowest) times every seed. Without a grid the runs are ``out/seed_<s>``, with one
    ``out/<key=value,...>/seed_<s>`` (characters other than letters, digits and
    ``._=,+-`` become ``_``). A point's settings are applied on top of ``cfg`` (invalid
    values are refused here, before anything runs)."""
    out = Path(out)
    points: list[tuple[str, ...]] = [()]
    if grid:
        points = [tuple(f"{k}={v}" for k, v in zip([k for k, _ in grid], combo))
                  for combo in itertools.product(*(vals for _, vals in grid))]
    runs, dirs = [], set()
    for point in points:
        base = cfg.with_overrides(list(point)) if point else cfg
        where = out / _point_name(point) if point else out
        if point and where in dirs:
            raise ValueError(f"grid points {point} collide in directory {where}")
        dirs.add(where)
        runs.extend(SweepRun(point, s, base.replace(seed=s), seed_dir(where, s)) for s in seeds)
    return runs


def check_same_run(path: Path, saved: dict[str, Any], cfg: Config) -> None:
    """ValueError unless the run saved in ``path`` (its checkpoint's config ``saved``) is
    a run of ``cfg`` (up to :data:`FREE_FIELDS`)."""
    have = {k: v for k, v in Config.from_dict(saved).to_dict().items() if k not in FREE_FIELDS}
    want = {k: v for k, v in cfg.to_dict().items() if k not in FREE_FIELDS}
    if have != want:
        diff = sorted(k for k in want if have.get(k) != want[k])
        raise ValueError(f"{path} holds a run with another config (differs in {diff}); "
                         "use another --out")


def train_seed(cfg_dict: dict[str, Any], run_dir: str,
               outputs: Mapping[str, Output] | None = None,
               keep_checkpoints: int = 2) -> dict[str, Any]:
    """Train, resume or skip one run; runs in a worker process or Ray task (``outputs``:
    module-level functions, so that they pickle). Returns a summary dict: ``seed``,
    ``run_dir``, ``episodes``, ``wall_time`` (s of training), ``elapsed`` (s in this
    call), ``last_eval``, ``resumed_at`` (the checkpoint's episode, None for a fresh
    run), ``skipped`` (already finished), ``host`` (``hostname:pid`` of the worker)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    from learners import checkpoint as ckpt  # torch: only in the worker, after the env vars
    from learners.train import Trainer

    cfg = Config.from_dict(cfg_dict)
    path = Path(run_dir)
    t0 = time.perf_counter()
    summary: dict[str, Any] = {"seed": cfg.seed, "run_dir": str(path), "skipped": False,
                               "host": f"{socket.gethostname()}:{os.getpid()}"}
    found = ckpt.list_checkpoints(path)
    if found:
        state = ckpt.load(found[-1][1])
        check_same_run(path, state["config"], cfg)
        c = state["counters"]
        if c["episode"] >= cfg.episodes:
            return {**summary, "episodes": int(c["episode"]),
                    "wall_time": float(c["wall_time"]), "elapsed": time.perf_counter() - t0,
                    "last_eval": c["last_eval"], "resumed_at": int(c["episode"]),
                    "skipped": True}
        del state
        trainer = Trainer.resume(path, episodes=cfg.episodes, progress=False,
                                 changes={"checkpoint_every": cfg.checkpoint_every},
                                 keep_checkpoints=keep_checkpoints)
        resumed_at = trainer.episode
    else:
        trainer = Trainer(cfg, path, progress=False, overwrite=True,
                          keep_checkpoints=keep_checkpoints)
        resumed_at = None
    r = trainer.train(outputs=outputs)
    return {**summary, "episodes": r.episodes, "wall_time": r.wall_time,
            "elapsed": time.perf_counter() - t0, "last_eval": r.last_eval,
            "resumed_at": resumed_at}


def _line(run: SweepRun, s: dict[str, Any]) -> str:
    ev = "n/a" if s["last_eval"] is None else f"{s['last_eval']:.3f}"
    if s["skipped"]:
        res = " (already done)"
    else:
        res = "" if s["resumed_at"] is None else f" (resumed at episode {s['resumed_at']})"
    return (f"{run.label}: {s['episodes']} episodes in {s['wall_time']:.1f} s of "
            f"training, last greedy discounted return {ev}{res} -> {s['run_dir']}")


def sweep(cfg: Config, seeds: Sequence[int], out: str | Path, *, workers: int = 2,
          outputs: Mapping[str, Output] | None = None, progress: bool = True,
          grid: Sequence[tuple[str, list[str]]] = (), launcher: str = "process",
          address: str | None = None, cpus_per_run: float = 1,
          max_retries: int = 3, keep_checkpoints: int = 2,
          seeds_per_process: int | None = None) -> SweepResult:
    """Train ``cfg`` for every grid point and seed (see :func:`plan`), each finished run
    running ``outputs`` (see :meth:`learners.train.Trainer.train`).

    ``launcher`` ``process``: ``workers`` processes (1 = in this process); ``ray``: Ray
    tasks of ``cpus_per_run`` CPUs, on a local instance of ``workers * cpus_per_run``
    CPUs or on the cluster at ``address``, each retried up to ``max_retries`` times when
    its worker or node is lost. ``keep_checkpoints``: newest checkpoint files kept per
    run (0: all; the report's best-checkpoint metric chooses among them).
    A failed run is reported (``SweepResult.failed``, a line on stderr) and the others go on.
    ``seeds_per_process`` S (``batch`` launcher, default all seeds of a grid point in one
    batch; ``ray``: S > 1 makes each task a batch): the seeds are taken S at a time, in
    the order given, per grid point. A batch's runs fail or finish together.
    """
    if launcher not in LAUNCHERS:
        raise ValueError(f"launcher {launcher!r} must be one of {LAUNCHERS}")
    if workers < 1:
        raise ValueError(f"workers={workers} must be >= 1")
    if not cpus_per_run > 0:
        raise ValueError(f"cpus_per_run={cpus_per_run} must be > 0")
    if max_retries < 0 or keep_checkpoints < 0:
        raise ValueError(f"max_retries={max_retries} and keep_checkpoints={keep_checkpoints} "
                         "must be >= 0")
    if address is not None and launcher != "ray":
        raise ValueError("an address is only for the ray launcher (--launcher ray)")
    batches = _check_batching(launcher, seeds, seeds_per_process, keep_checkpoints)
    out = Path(out).resolve()  # absolute: Ray workers may run in another directory
    runs = plan(cfg, seeds, out, grid)
    if batches:
        from learners.seed_batch import check_batch
        groups = _groups(runs, batches)
        for g in groups:
            check_batch([runs[i].cfg for i in g])   # unbatchable options fail here
        return _sweep_batches(runs, groups, out, cfg, outputs=outputs, progress=progress,
                              launcher=launcher, address=address, workers=workers,
                              cpus_per_run=cpus_per_run, max_retries=max_retries,
                              keep_checkpoints=keep_checkpoints)
    out.mkdir(parents=True, exist_ok=True)
    cfg.to_yaml(out / "sweep_config.yaml")
    jobs = [(r.cfg.to_dict(), str(r.run_dir), outputs, keep_checkpoints) for r in runs]
    result = SweepResult(out, [r.run_dir for r in runs])
    summaries: dict[int, dict[str, Any]] = {}
    bar = tqdm(total=len(runs), unit="run", disable=not progress, desc="sweep")

    def failed(i: int, exc: BaseException) -> None:
        result.failed.append(runs[i].label)
        print(f"{runs[i].label} failed: {type(exc).__name__}: {exc}", file=sys.stderr)

    if launcher == "ray":
        _ray_runs(jobs, summaries, failed, bar, address=address, workers=workers,
                  cpus_per_run=cpus_per_run, max_retries=max_retries)
    elif workers == 1:
        for i, job in enumerate(jobs):
            summaries[i] = train_seed(*job)
            bar.update(1)
    else:
        _pool_jobs(train_seed, jobs, workers, summaries.__setitem__, failed, bar)
    bar.close()
    return _finish(result, runs, summaries)


def _pool_jobs(fn: Any, jobs: list[tuple], workers: int, done: Any, failed: Any,
               bar: Any) -> None:
    """``fn(*job)`` for every job in a pool of ``workers`` spawned processes; each
    result to ``done(i, value)``, each exception to ``failed(i, exc)`` (the others go on)."""
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                done(i, fut.result())
            except Exception as exc:  # report and keep the other runs
                failed(i, exc)
            bar.update(1)


def _finish(result: SweepResult, runs: list[SweepRun],
            summaries: dict[int, dict[str, Any]]) -> SweepResult:
    """The summary lines, finished run dirs and summaries, in plan order."""
    order = [i for i in range(len(runs)) if i in summaries]
    result.lines = [_line(runs[i], summaries[i]) for i in order]
    result.done = [runs[i].run_dir for i in order]
    result.summaries = [summaries[i] for i in order]
    return result


def _check_batching(launcher: str, seeds: Sequence[int], per_process: int | None,
                    keep_checkpoints: int) -> int:
    """The seeds per batch (0: no batches) of a sweep, or ValueError for bad input."""
    if len(set(seeds)) != len(seeds) or any(int(s) < 0 for s in seeds):
        raise ValueError(f"seeds {list(seeds)} must be distinct non-negative integers")
    if per_process is None:
        return len(seeds) if launcher == "batch" else 0
    if isinstance(per_process, bool) or int(per_process) != per_process or per_process < 1:
        raise ValueError(f"seeds_per_process={per_process!r} must be an integer >= 1")
    if per_process > len(seeds):
        raise ValueError(f"seeds_per_process={per_process} is more than the {len(seeds)} "
                         f"seeds given ({list(seeds)})")
    if launcher == "process":
        raise ValueError("seeds_per_process is for --launcher batch or ray (got process)")
    if keep_checkpoints == 1:
        raise ValueError("a seed batch keeps at least 2 checkpoints per run (a kill between "
                         "two runs' checkpoints resumes from the previous one); got "
                         "keep_checkpoints=1")
    return int(per_process) if (launcher == "batch" or per_process > 1) else 0


def _groups(runs: list[SweepRun], size: int) -> list[list[int]]:
    """Indices of ``runs`` in batches of ``size`` seeds, never across grid points."""
    by_point: dict[tuple[str, ...], list[int]] = {}
    for i, r in enumerate(runs):
        by_point.setdefault(r.point, []).append(i)
    return [idx[k:k + size] for idx in by_point.values() for k in range(0, len(idx), size)]


def _sweep_batches(runs: list[SweepRun], groups: list[list[int]], out: Path, cfg: Config, *,
                   outputs: Mapping[str, Output] | None, progress: bool, launcher: str,
                   address: str | None, workers: int, cpus_per_run: float,
                   max_retries: int, keep_checkpoints: int) -> SweepResult:
    """:func:`sweep` with seed batches: one job per group of runs."""
    from learners.seed_batch import train_batch

    out.mkdir(parents=True, exist_ok=True)
    cfg.to_yaml(out / "sweep_config.yaml")
    result = SweepResult(out, [r.run_dir for r in runs])
    summaries: dict[int, dict[str, Any]] = {}
    jobs = [([runs[i].cfg.to_dict() for i in g], [str(runs[i].run_dir) for i in g])
            for g in groups]
    kw = {"keep_checkpoints": keep_checkpoints, "outputs": outputs}
    bar = tqdm(total=len(groups), unit="batch", disable=not progress, desc="sweep (batches)")

    def done(k: int, got: list[dict[str, Any]]) -> None:
        for i, summary in zip(groups[k], got):
            summaries[i] = summary

    def failed(k: int, exc: BaseException) -> None:
        label = ", ".join(runs[i].label for i in groups[k])
        result.failed.extend(runs[i].label for i in groups[k])
        print(f"batch [{label}] failed: {type(exc).__name__}: {exc}", file=sys.stderr)

    if launcher == "ray":
        _ray_runs([(*j, kw) for j in jobs], {}, failed, bar, address=address, workers=workers,
                  cpus_per_run=cpus_per_run, max_retries=max_retries, task_fn=_batch_job,
                  on_result=done)
    elif workers == 1:
        for k, job in enumerate(jobs):
            done(k, train_batch(*job, **kw, progress=progress))
            bar.update(1)
    else:
        _pool_jobs(_batch_job, [(*j, kw) for j in jobs], workers, done, failed, bar)
    bar.close()
    return _finish(result, runs, summaries)


def _batch_job(cfg_dicts: list[dict[str, Any]], run_dirs: list[str],
               kw: dict[str, Any]) -> list[dict[str, Any]]:
    """A batch in a worker process or Ray task (one torch thread, set before torch loads)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    from learners.seed_batch import train_batch

    return train_batch(cfg_dicts, run_dirs, **kw)


def _ray_runs(jobs: list[tuple], summaries: dict[int, dict[str, Any]], failed: Any, bar: Any,
              *, address: str | None, workers: int, cpus_per_run: float,
              max_retries: int, task_fn: Any = None, on_result: Any = None) -> None:
    """Run ``jobs`` (the arguments of ``task_fn``, default :func:`train_seed`) as Ray
    tasks; see :func:`sweep`. ``on_result(i, value)`` receives each result (default:
    ``summaries[i] = value``)."""
    try:
        import ray
    except ImportError:
        raise ValueError("--launcher ray needs Ray: pip install 'macmujoco[ray]' "
                         "(or pip install ray)") from None
    connected_here = not ray.is_initialized()
    if connected_here:
        quiet = {"logging_level": logging.WARNING, "log_to_driver": True}
        if address is None:
            ray.init(num_cpus=int(max(1, round(workers * cpus_per_run))),
                     include_dashboard=False, **quiet)
        else:
            try:
                ray.init(address=address, **quiet)
            except (ConnectionError, RuntimeError) as exc:
                raise ValueError(f"cannot join the Ray cluster at address {address!r} "
                                 f"(is one running? `ray start --head`): {exc}") from None
    try:
        task = ray.remote(num_cpus=cpus_per_run, max_retries=max_retries,
                          retry_exceptions=[OSError])(task_fn or train_seed)
        refs = {task.remote(*job): i for i, job in enumerate(jobs)}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                i = refs[ref]
                try:
                    value = ray.get(ref)
                    if on_result is None:
                        summaries[i] = value
                    else:
                        on_result(i, value)
                except Exception as exc:  # the run's own error, or retries used up
                    cause = getattr(exc, "cause", None)
                    failed(i, cause if isinstance(cause, BaseException) else exc)
                bar.update(1)
    finally:
        if connected_here:
            ray.shutdown()
