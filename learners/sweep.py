"""Seed sweeps: one training run per seed in a pool of spawned processes, then curves.

Each seed ``s`` trains ``cfg.replace(seed=s)`` into ``out/seed_<s>`` in its own process
(``spawn`` start method, one torch thread: ``OMP_NUM_THREADS=1`` is set before torch is
imported and ``torch.set_num_threads(cfg.torch_threads)`` by the loop). A seed directory
that already has a checkpoint is resumed (a finished one just reports), so an
interrupted sweep is continued by running the same command again. Each finished seed
runs the end-of-run ``outputs`` it is given (``macmujoco sweep --video``: final.mp4);
``macmujoco sweep`` then plots the seeds together into ``out/curves.png``.

This module imports torch only inside the worker.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from learners.config import Config

if TYPE_CHECKING:
    from learners.train import Output


@dataclass
class SweepResult:
    """What :func:`sweep` did: per-seed summary lines, the run dirs, the curve file
    (set by whoever plots them)."""

    out: Path
    runs: list[Path]
    lines: list[str] = field(default_factory=list)
    curves: Path | None = None
    failed: list[int] = field(default_factory=list)
    #: the run dirs of the seeds that finished (or reported)
    done: list[Path] = field(default_factory=list)


def seed_dir(out: str | Path, seed: int) -> Path:
    """``out/seed_<seed>``."""
    return Path(out) / f"seed_{seed}"


def train_seed(cfg_dict: dict[str, Any], run_dir: str,
               outputs: Mapping[str, Output] | None = None) -> dict[str, Any]:
    """Train (or resume) one seed; runs in a worker process (``outputs``: module-level
    functions, so that they pickle). Returns a summary dict."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    from learners import checkpoint as ckpt  # torch: only in the worker, after the env vars
    from learners.train import Trainer

    cfg = Config.from_dict(cfg_dict)
    path = Path(run_dir)
    t0 = time.perf_counter()
    if ckpt.list_checkpoints(path):
        trainer = Trainer.resume(path, episodes=cfg.episodes, progress=False)
        free = ("episodes", "checkpoint_every", "checkpoint_minutes")
        have = {k: v for k, v in trainer.cfg.to_dict().items() if k not in free}
        want = {k: v for k, v in cfg.to_dict().items() if k not in free}
        if have != want:
            diff = sorted(k for k in want if have.get(k) != want[k])
            raise ValueError(f"{path} holds a run with another config (differs in {diff}); "
                             "use another --out")
        resumed_at = trainer.episode
    else:
        trainer = Trainer(cfg, path, progress=False, overwrite=True)
        resumed_at = None
    r = trainer.train(outputs=outputs)
    return {"seed": cfg.seed, "run_dir": str(path), "episodes": r.episodes,
            "wall_time": r.wall_time, "elapsed": time.perf_counter() - t0,
            "last_eval": r.last_eval, "resumed_at": resumed_at}


def _line(s: dict[str, Any]) -> str:
    ev = "n/a" if s["last_eval"] is None else f"{s['last_eval']:.3f}"
    res = "" if s["resumed_at"] is None else f" (resumed at episode {s['resumed_at']})"
    return (f"seed {s['seed']}: {s['episodes']} episodes in {s['wall_time']:.1f} s of "
            f"training, last greedy discounted return {ev}{res} -> {s['run_dir']}")


def sweep(cfg: Config, seeds: list[int], out: str | Path, *, workers: int = 2,
          outputs: Mapping[str, Output] | None = None, progress: bool = True) -> SweepResult:
    """Train ``cfg`` for every seed (``workers`` processes; 1 = in this process), each
    finished seed running ``outputs`` (see :meth:`learners.train.Trainer.train`)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg.to_yaml(out / "sweep_config.yaml")
    jobs = {s: (cfg.replace(seed=s).to_dict(), str(seed_dir(out, s))) for s in seeds}
    result = SweepResult(out, [seed_dir(out, s) for s in seeds])
    summaries: dict[int, dict[str, Any]] = {}
    bar = tqdm(total=len(seeds), unit="seed", disable=not progress, desc="sweep")
    if workers == 1:
        for s, (d, run_dir) in jobs.items():
            summaries[s] = train_seed(d, run_dir, outputs)
            bar.update(1)
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(workers, len(seeds)), mp_context=ctx) as pool:
            futures = {pool.submit(train_seed, d, run_dir, outputs): s
                       for s, (d, run_dir) in jobs.items()}
            for fut in as_completed(futures):
                s = futures[fut]
                try:
                    summaries[s] = fut.result()
                except Exception as exc:  # report and keep the other seeds
                    result.failed.append(s)
                    print(f"seed {s} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
                bar.update(1)
    bar.close()
    result.lines = [_line(summaries[s]) for s in seeds if s in summaries]
    result.done = [seed_dir(out, s) for s in seeds if s in summaries]
    return result
