"""Collection benchmark: training ticks collected per second with K collector processes.

    python -m eval.bench.collection --json docs/results/collection_boxpushing6.json
    python -m eval.bench.collection --episodes 4 --workers 1,2,4 --json out/c.json

Physics Box Pushing 6x6 (preset ``boxpushing6_mujoco_cen``: backend mujoco, grid 6,
Cen-DDRQN network shapes), two policies:

* ``random``: epsilon 1, the start of training (the network still runs: its recurrent
  state is what the replay stores);
* ``learned``: greedy acting through a Cen-DDRQN network of the preset's shapes (fresh
  weights: only the cost of acting matters here).

``K = 1`` is the trainer's in-process loop (:func:`learners.rollout.recorded_episode`
into the learner's replay, no updates); ``K > 1`` the :class:`learners.collector.Collector`
of ``num_envs = K``: rounds of K episodes acting with the shipped weights, the episodes
recorded into the learner's replay in the main process
(:func:`learners.collector.record_collected`) between rounds, as training does (no
updates). Worker start-up and a warm-up round are not timed. Reported per (policy, K):
ticks per second (wall), the ratio to K = 1, the memory (RSS, PSS and USS, MiB: see
:func:`memory_mib`) of the main process and of each worker, and the load average (``os.getloadavg``) before and after:
on a shared machine the wall ratio is only meaningful with the load beside it. So also
the CPU seconds of the main process and of each worker, and from them
``ticks_per_s_uncontended`` = ticks / (main CPU + the busiest worker's CPU): the wall
time the synchronous rounds would take with a free core per process (the main process
records between rounds while the workers wait; it waits while they collect).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import torch

from learners.base import EnvSpec
from learners.collector import Collector, Job, record_collected
from learners.config import Config
from learners.registry import make_learner
from learners.rollout import COLLECT_STREAM, TRAIN_STREAM, derive_seed, recorded_episode
from learners.run_env import make_env

PRESET = "boxpushing6_mujoco_cen"
POLICIES = {"random": 1.0, "learned": 0.0}
GOAL_RATIO = 1.7


def rss_mib(pid: int | str = "self") -> float:
    """Resident set size of process ``pid`` in MiB (from /proc; NaN where unreadable)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def memory_mib(pid: int | str = "self") -> dict[str, float]:
    """``rss`` (resident, shared libraries counted whole), ``pss`` (shared pages split
    among their users) and ``uss`` (private to the process) of ``pid`` in MiB, from
    /proc (NaN where unreadable)."""
    out = {"rss": rss_mib(pid), "pss": float("nan"), "uss": float("nan")}
    try:
        fields = {}
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]:
            name, value, *_ = line.split()
            fields[name.rstrip(":")] = int(value) / 1024.0
        out["pss"] = fields["Pss"]
        out["uss"] = fields["Private_Clean"] + fields["Private_Dirty"]
    except (OSError, KeyError, ValueError):
        pass
    return {k: round(v, 1) for k, v in out.items()}


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds process ``pid`` has used (from /proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _jobs(cfg: Config, episodes: range, epsilon: float) -> list[Job]:
    return [Job(e, derive_seed(cfg.seed, TRAIN_STREAM, e),
                derive_seed(cfg.seed, COLLECT_STREAM, e), epsilon) for e in episodes]


def measure(cfg: Config, workers: int, epsilon: float, episodes: int,
            round_episodes: int = 0) -> dict[str, Any]:
    """Collect ``episodes`` training episodes with ``workers`` processes (1 = in-process)
    after one untimed warm-up round, in rounds of ``round_episodes`` (0 = ``workers``,
    the trainer's default); ticks per second and memory."""
    per_round = round_episodes or workers
    env = make_env(cfg)
    learner = make_learner(cfg, EnvSpec.from_env(env))
    load_before = os.getloadavg()
    worker_mem: list[dict[str, float]] = []
    cpu_workers: list[float] = []
    ticks = 0
    if workers == 1:
        recorded_episode(learner, env, derive_seed(cfg.seed, TRAIN_STREAM, 0), epsilon)
        t0, c0 = time.perf_counter(), time.process_time()
        for e in range(1, episodes + 1):
            ticks += recorded_episode(learner, env, derive_seed(cfg.seed, TRAIN_STREAM, e),
                                      epsilon).ticks
        seconds, cpu_main = time.perf_counter() - t0, time.process_time() - c0
    else:
        with Collector(cfg.replace(num_envs=workers), workers) as collector:
            for ep in collector.collect(learner.acting_weights(),
                                        _jobs(cfg, range(workers), epsilon)):
                record_collected(learner, ep)
            t0, c0 = time.perf_counter(), time.process_time()
            w0 = [cpu_seconds(pid) for pid in collector.pids]
            e = workers
            while e < workers + episodes:
                last = min(e + per_round, workers + episodes)
                for ep in collector.collect(learner.acting_weights(),
                                            _jobs(cfg, range(e, last), epsilon)):
                    record_collected(learner, ep)
                    ticks += len(ep.ticks)
                e = last
            seconds, cpu_main = time.perf_counter() - t0, time.process_time() - c0
            cpu_workers = [round(cpu_seconds(pid) - c, 3)
                           for pid, c in zip(collector.pids, w0)]
            worker_mem = [memory_mib(pid) for pid in collector.pids]
    return {"workers": workers, "round_episodes": per_round if workers > 1 else None,
            "epsilon": epsilon, "episodes": episodes, "ticks": ticks,
            "seconds": round(seconds, 3), "ticks_per_s": round(ticks / seconds, 2),
            "cpu_s_main": round(cpu_main, 3), "cpu_s_workers": cpu_workers,
            # the wall time without other jobs on the cores: the main process's work
            # (between rounds, serial) plus the busiest worker's
            "ticks_per_s_uncontended": round(
                ticks / (cpu_main + max(cpu_workers, default=0.0)), 2),
            "memory_mib_main": memory_mib(), "memory_mib_workers": worker_mem,
            "loadavg_before": [round(v, 2) for v in load_before],
            "loadavg_after": [round(v, 2) for v in os.getloadavg()]}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m eval.bench.collection", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=20,
                   help="timed episodes per measurement (default 20)")
    p.add_argument("--workers", default="1,2", help="values of K, e.g. 1,2 (default)")
    p.add_argument("--policies", default="random,learned",
                   help=f"comma-separated, of {list(POLICIES)}")
    p.add_argument("--round-episodes", type=int, default=0, metavar="R",
                   help="episodes per synchronous round for K > 1 (config round_episodes; "
                        "default 0 = K)")
    p.add_argument("--json", metavar="PATH", help="write the report as JSON")
    args = p.parse_args(argv)
    if args.episodes < 1:
        raise SystemExit(f"--episodes {args.episodes} must be >= 1")
    if args.round_episodes < 0:
        raise SystemExit(f"--round-episodes {args.round_episodes} must be >= 0")
    try:
        ks = [int(k) for k in args.workers.split(",")]
    except ValueError:
        raise SystemExit(f"--workers {args.workers!r} must look like 1,2") from None
    if not ks or min(ks) < 1:
        raise SystemExit(f"--workers {args.workers!r} must list integers >= 1")
    policies = [s.strip() for s in args.policies.split(",")]
    bad = [s for s in policies if s not in POLICIES]
    if bad:
        raise SystemExit(f"--policies: unknown {bad}; choose from {list(POLICIES)}")
    torch.set_num_threads(1)
    cfg = Config.from_yaml(PRESET)
    report: dict[str, Any] = {
        "benchmark": "collection", "preset": PRESET, "env": cfg.env, "backend": cfg.backend,
        "grid_size": cfg.grid_size, "horizon": cfg.horizon, "algo": cfg.algo,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version(), "torch": torch.__version__},
        "goal_ratio": GOAL_RATIO, "round_episodes": args.round_episodes,
        "results": [], "ratio": {},
        "ratio_uncontended": {}}
    t0 = time.perf_counter()
    for policy in policies:
        by_k, by_unc = {}, {}
        for k in ks:
            r = {"policy": policy, **measure(cfg, k, POLICIES[policy], args.episodes,
                                             args.round_episodes)}
            report["results"].append(r)
            by_k[k] = r["ticks_per_s"]
            by_unc[k] = r["ticks_per_s_uncontended"]
            rss = [m["rss"] for m in r["memory_mib_workers"]]
            uss = [m["uss"] for m in r["memory_mib_workers"]]
            print(f"{policy:8s} K={k}: {r['ticks_per_s']:8.1f} ticks/s  ({r['ticks']} ticks "
                  f"in {r['seconds']:.1f} s; RSS main {r['memory_mib_main']['rss']} MiB, "
                  f"workers RSS {rss} USS {uss}; load {r['loadavg_after'][0]})", flush=True)
        if 1 in by_k:
            report["ratio"][policy] = {str(k): round(v / by_k[1], 3)
                                       for k, v in by_k.items() if k != 1}
            report["ratio_uncontended"][policy] = {
                str(k): round(v / by_unc[1], 3) for k, v in by_unc.items() if k != 1}
    report["elapsed_s"] = round(time.perf_counter() - t0, 1)
    print("ratio to K=1:", report["ratio"], "uncontended (from CPU time):",
          report["ratio_uncontended"])
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
