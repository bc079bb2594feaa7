"""Seed batches against separate runs: speed, memory, physics, and statistical equivalence.

    python -m eval.bench.seed_batch --speed --json out/seed_batch_speed.json
    python -m eval.bench.seed_batch --memory --json out/seed_batch_memory.json
    python -m eval.bench.seed_batch --physics --json out/seed_batch_physics.json
    python -m eval.bench.seed_batch --equivalence --seeds 0-19 --workers 2 \
        --runs-dir out/equiv --json out/seed_batch_equivalence.json

Sections (each alone, or several in one call):

* ``speed``: episodes per second of one process on one core (``torch.set_num_threads(1)``)
  training S = 1 and S = ``--S`` (40) seeds of a preset (``boxpushing_dec``, the authors'
  Dec-HDDRQN on Box Pushing 10x10, and ``boxpushing_cen``, Cen-DDRQN 128 x 15) for
  ``--speed-episodes`` episodes per seed from the start (epsilon 1 -> the same phase
  of the schedule in both), their ratio, the same for a single run with ``num_envs=1``
  (the plain loop), and the milliseconds per update step at both sizes with its
  arithmetic (multiply-adds per update, GFLOP/s reached).
* ``memory``: the resident memory (VmRSS, /proc) of a batch of ``--S`` runs of
  ``boxpushing_dec`` with its replay (100,000 ticks) *filled* (every replay array
  written, as a full replay is), against the batch's own estimate.
* ``physics``: MuJoCo Box Pushing 6x6 Cen-DDRQN (preset ``quick``), S = 4 seeds in one
  batch over K = 2 collector workers against the same 4 seeds as separate runs two at a
  time (``--launcher process --workers 2``, each run ``num_envs=1``): wall time per
  episode per seed.
* ``equivalence``: ``--seeds`` (20) seeds of Dec-HDDRQN and Cen-DDRQN on abstract Box
  Pushing 6x6 (``--dec-preset``/``--cen-preset`` with ``--episodes``), trained as seed
  batches (``--workers`` processes of ``len(seeds)/workers`` seeds) and as separate
  runs (``--workers`` processes): per method the fraction of seeds whose greedy
  evaluation reaches 95 % of the scripted optimum, the episode at which it first does
  (the IQM over the seeds that do), and the IQM of the final return (the mean of each
  run's last 10 evaluations), each with its 95 % bootstrap interval, and whether the
  batched and separate intervals overlap.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PRESETS = Path(__file__).resolve().parents[2] / "learners" / "presets"


def _machine() -> dict[str, Any]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import torch
    return {"platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(),
            "torch": torch.__version__,
            "torch_cpu_capability": torch.backends.cpu.get_cpu_capability()}


def _rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    return 0


def _config(preset: str, **changes: Any) -> Any:
    from learners.config import Config

    return Config.from_yaml(PRESETS / f"{preset}.yaml").replace(**changes)


# -------------------------------------------------------------------- speed
def _update_ms(trainer: Any, n: int = 10) -> float:
    owing = list(range(trainer.S))
    trainer._updates(owing, 0.3)
    t0 = time.perf_counter()
    for _ in range(n):
        trainer._updates(owing, 0.3)
    return (time.perf_counter() - t0) / n * 1e3


def _macs_per_update(cfg: Any, spec: Any, S: int) -> float:
    """Multiply-adds of one update step (online forward + target forward + backward as
    two forwards) for S runs, from the layer sizes and the fixed squeezed width."""
    T = (cfg.trace_len if cfg.trace_len > 0 else spec.horizon) + 1
    H, k = cfg.rnn_hidden, 4 if cfg.rnn_type == "lstm" else 3
    if cfg.algo.startswith("cen"):
        slots, D, A = 1, sum(spec.obs_dims), int(np.prod(spec.n_actions))
    else:
        slots, D, A = spec.n_agents, max(spec.obs_dims), max(spec.n_actions)
    sizes = [D, *cfg.mlp_sizes]
    rows = cfg.batch_size * T
    per = rows * sum(a * b for a, b in zip(sizes[:-1], sizes[1:]))
    per += rows * sizes[-1] * k * H + rows * H * k * H
    per += rows * (H * cfg.head_size + cfg.head_size * A)
    return 4.0 * per * slots * S


def bench_speed(preset: str, S: int, episodes: int) -> dict[str, Any]:
    """Episodes/s of S = 1 and S seeds of ``preset`` for ``episodes`` episodes each."""
    import torch

    from learners.seed_batch import SeedBatchTrainer
    from learners.train import Trainer

    torch.set_num_threads(1)
    cfg = _config(preset, episodes=episodes, checkpoint_every=0, checkpoint_minutes=0)
    out: dict[str, Any] = {"preset": preset, "episodes_per_seed": episodes, "S": S}
    with tempfile.TemporaryDirectory() as d:
        t = Trainer(cfg, Path(d) / "single", progress=False, tensorboard=False)
        t0 = time.perf_counter()
        t.train()
        dt = time.perf_counter() - t0
        out["single_num_envs_1"] = {"seconds": dt, "episodes_per_s": episodes / dt,
                                    "ticks": t.ticks, "updates": t.updates}
        for n in (1, S):
            b = SeedBatchTrainer([cfg.replace(seed=s) for s in range(n)],
                                 [Path(d) / f"b{n}" / f"seed_{s}" for s in range(n)],
                                 progress=False)
            t0 = time.perf_counter()
            b.train()
            dt = time.perf_counter() - t0
            ms = _update_ms(b)
            macs = _macs_per_update(cfg, b.spec, n)
            out[f"batch_S{n}"] = {
                "seconds": dt, "episodes_per_s": n * episodes / dt,
                "ticks_per_seed": float(np.mean([tr.ticks for tr in b.trainers])),
                "updates_per_seed": float(np.mean([tr.updates for tr in b.trainers])),
                "update_step_ms": ms, "update_step_ms_per_seed": ms / n,
                "update_gflop": 2 * macs / 1e9, "update_gflops": 2 * macs / (ms / 1e3) / 1e9}
            del b
    out["ratio_S_over_S1"] = out[f"batch_S{S}"]["episodes_per_s"] / \
        out["batch_S1"]["episodes_per_s"]
    out["ratio_S_over_single"] = out[f"batch_S{S}"]["episodes_per_s"] / \
        out["single_num_envs_1"]["episodes_per_s"]
    return out


# ------------------------------------------------------------------- memory
def bench_memory(S: int) -> dict[str, Any]:
    """VmRSS of S runs of boxpushing_dec with every replay array written."""
    import torch

    from learners.seed_batch import SeedBatchTrainer, estimate_memory_bytes

    torch.set_num_threads(1)
    cfg = _config("boxpushing_dec", episodes=1, checkpoint_every=0, checkpoint_minutes=0)
    before = _rss_bytes()
    with tempfile.TemporaryDirectory() as d:
        b = SeedBatchTrainer([cfg.replace(seed=s) for s in range(S)],
                             [Path(d) / f"seed_{s}" for s in range(S)], progress=False)
        b.train()
        for lr in b.learners:          # a full replay: every page of every array written
            rp = lr.replay
            for name in ("obs", "next_obs", "next_mask", "act", "rew", "done", "ret_dec",
                         "tau_dec", "ret_cen", "tau_cen", "owner", "hidden"):
                a = getattr(rp, name)
                if a is not None:
                    a.reshape(-1)[::max(1, 4096 // a.itemsize)] = a.reshape(-1)[0]
        rss = _rss_bytes()
        est = estimate_memory_bytes(cfg, b.spec, S)
    return {"S": S, "preset": "boxpushing_dec", "replay_capacity": cfg.replay_capacity,
            "rss_gib": rss / 2**30, "rss_before_gib": before / 2**30,
            "estimate_gib": est / 2**30, "limit_gib": 6.0, "within_limit": rss <= 6 * 2**30}


# ------------------------------------------------------------------ physics
def _sweep_cmd(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "macmujoco", "sweep", "--quiet", *args], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def bench_physics(episodes: int, S: int = 4, K: int = 2) -> dict[str, Any]:
    common = ["--config", "quick", "--episodes", str(episodes), "--seeds", f"0-{S - 1}",
              "--set", "checkpoint_every=0"]
    with tempfile.TemporaryDirectory() as d:
        batch = _sweep_cmd([*common, "--launcher", "batch", "--workers", "1",
                            "--set", f"num_envs={K}", "--out", f"{d}/batch"])
        separate = _sweep_cmd([*common, "--launcher", "process", "--workers", "2",
                               "--set", "num_envs=1", "--out", f"{d}/separate"])
    n = S * episodes
    return {"preset": "quick (Cen-DDRQN, MuJoCo Box Pushing 6x6)", "S": S, "K": K,
            "episodes_per_seed": episodes,
            "batch_wall_s": batch, "batch_s_per_episode_per_seed": batch / n,
            "separate_wall_s": separate, "separate_s_per_episode_per_seed": separate / n,
            "separate_how": "4 runs, 2 processes at a time, num_envs=1 each",
            "ratio_separate_over_batch": separate / batch}


# -------------------------------------------------------------- equivalence
def _figures(run_dir: Path, optimal: float, target: float = 0.95, last: int = 10) -> dict:
    import csv

    with open(run_dir / "metrics.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["eval_return"] not in ("", None)]
    ev = [(int(r["episode"]), float(r["eval_return"])) for r in rows]
    first = next((e for e, v in ev if v >= target * optimal), None)
    return {"reached": first is not None, "episode": first,
            "final": float(np.mean([v for _, v in ev[-last:]]))}


def _stats(figs: list[dict], reps: int = 2000) -> dict[str, Any]:
    from eval.report import bootstrap_ci, iqm

    reached = np.array([f["reached"] for f in figs], float)
    p, lo, hi = bootstrap_ci([reached], lambda x, axis: np.mean(x, axis=axis), reps=reps, seed=0)
    out: dict[str, Any] = {"n": len(figs), "fraction_reached": {"point": float(p),
                                                                "ci": [float(lo), float(hi)]}}
    eps = np.array([f["episode"] for f in figs if f["reached"]], float)
    if len(eps):
        p, lo, hi = bootstrap_ci([eps], iqm, reps=reps, seed=0)
        out["episode_reached_iqm"] = {"point": float(p), "ci": [float(lo), float(hi)],
                                      "n": len(eps)}
    fin = np.array([f["final"] for f in figs])
    p, lo, hi = bootstrap_ci([fin], iqm, reps=reps, seed=0)
    out["final_iqm"] = {"point": float(p), "ci": [float(lo), float(hi)]}
    return out


def _overlap(a: dict | None, b: dict | None) -> bool | None:
    if a is None or b is None:
        return None
    return bool(a["ci"][0] <= b["ci"][1] and b["ci"][0] <= a["ci"][1])


def bench_equivalence(seeds: list[int], workers: int, runs_dir: Path, *, dec_preset: str,
                      cen_preset: str, episodes: int) -> dict[str, Any]:
    from eval.optimal import optimal_for_config
    from learners.config import Config

    out: dict[str, Any] = {"seeds": seeds, "workers": workers, "episodes": episodes}
    seed_text = ",".join(map(str, seeds))
    per = max(1, len(seeds) // workers)
    for name, preset in (("dec-hddrqn", dec_preset), ("cen-ddrqn", cen_preset)):
        common = ["--config", preset, "--grid-size", "6", "--episodes", str(episodes),
                  "--seeds", seed_text, "--set", "checkpoint_every=0"]
        walls = {}
        for how, extra in (("batched", ["--launcher", "batch", "--seeds-per-process", str(per),
                                        "--workers", str(workers)]),
                           ("separate", ["--launcher", "process", "--workers", str(workers)])):
            d = runs_dir / name / how
            walls[how] = _sweep_cmd([*common, *extra, "--out", str(d)])
        cfg = Config.from_yaml(runs_dir / name / "batched" / f"seed_{seeds[0]}" / "config.yaml")
        opt = optimal_for_config(cfg)
        res = {"preset": preset, "optimal": opt, "wall_s": walls}
        for how in ("batched", "separate"):
            figs = [_figures(runs_dir / name / how / f"seed_{s}", opt) for s in seeds]
            res[how] = _stats(figs)
        res["agree"] = {k: _overlap(res["batched"].get(k), res["separate"].get(k))
                        for k in ("fraction_reached", "episode_reached_iqm", "final_iqm")}
        out[name] = res
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speed", action="store_true")
    ap.add_argument("--memory", action="store_true")
    ap.add_argument("--physics", action="store_true")
    ap.add_argument("--equivalence", action="store_true")
    ap.add_argument("--S", type=int, default=40, help="seeds of the large batch (default 40)")
    ap.add_argument("--speed-presets", default="boxpushing_dec,boxpushing_cen")
    ap.add_argument("--speed-episodes", type=int, default=100)
    ap.add_argument("--physics-episodes", type=int, default=20)
    ap.add_argument("--seeds", default="0-19")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--episodes", type=int, default=1500)
    ap.add_argument("--dec-preset", default="boxpushing_dec")
    ap.add_argument("--cen-preset", default="quick_abstract")
    ap.add_argument("--runs-dir", type=Path, default=None)
    ap.add_argument("--json", type=Path, required=True)
    a = ap.parse_args(argv)
    if not (a.speed or a.memory or a.physics or a.equivalence):
        ap.error("choose at least one of --speed --memory --physics --equivalence")
    from learners.cli import parse_seeds

    doc: dict[str, Any] = {"machine": _machine(), "command": " ".join(sys.argv)}
    if a.speed:
        doc["speed"] = [bench_speed(p, a.S, a.speed_episodes) for p in a.speed_presets.split(",")]
    if a.memory:
        doc["memory"] = bench_memory(a.S)
    if a.physics:
        doc["physics"] = bench_physics(a.physics_episodes)
    if a.equivalence:
        runs = a.runs_dir or Path(tempfile.mkdtemp(prefix="seed_batch_equiv_"))
        doc["equivalence"] = bench_equivalence(parse_seeds(a.seeds), a.workers, runs,
                                               dec_preset=a.dec_preset,
                                               cen_preset=a.cen_preset, episodes=a.episodes)
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
