"""Warehouse learning benchmark: Cen-DDRQN and Dec-HDDRQN trained in physics, transfer.

    python -m eval.bench.warehouse_learning --runs-dir runs/wh --json out/wh_learning.json
    python -m eval.bench.warehouse_learning --runs-dir runs/wh --from-runs --json PATH
    python -m eval.bench.warehouse_learning --runs-dir runs/wh --runs mujoco_cen-ddrqn --seeds 2

Trains (or with ``--from-runs`` reads) these run directories under ``--runs-dir``, for
the seeds ``0 .. --seeds - 1`` (``NAME_sSEED``):

* ``mujoco_cen-ddrqn``: Cen-DDRQN (conditional) on the MuJoCo Warehouse, preset
  ``warehouse_mujoco_cen`` (1200 episodes);
* ``mujoco_dec-hddrqn``: Dec-HDDRQN on the MuJoCo Warehouse, ``warehouse_mujoco_dec``;
* ``abstract_cen-ddrqn``: Cen-DDRQN on the abstract Warehouse, ``warehouse_cen`` with
  ``ABSTRACT_SETTINGS`` (2000 episodes, epsilon over 1500);
* ``abstract_dec-hddrqn``: Dec-HDDRQN on the abstract Warehouse, ``warehouse_dec`` with
  the same ``ABSTRACT_SETTINGS`` (the paper's Fig. 7 comparison at one budget).

and reports, per run, the figures of :func:`eval.bench.learning.run_figure` against the
scripted policy's return on the run's own backend (``reached``: a greedy evaluation
during training at or above ``--target`` (0.9) of it; ``episodes`` and ``seconds`` of
wall clock until then; ``best_eval``; ``hold``: the evaluations after that), then
greedy evaluations of each final policy (``--eval-episodes`` seeds, mean return):

* ``eval_mujoco``: in MuJoCo at the default TurtleBot speed 0.6 m/s;
* ``eval_mujoco_speed_0.8``: in MuJoCo at ``turtlebot_speed=0.8``, without retraining,
  next to the scripted policy's return at 0.8;
* for the abstract run, ``eval_mujoco`` is the abstract-trained policy run unchanged in
  physics (and ``eval_abstract`` on its own backend).

Gamma is 1.0 in this domain: the discounted return is the undiscounted return.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path
from typing import Any

import torch

from eval.bench.learning import median_of_reached, run_figure, train_figure
from eval.evaluate import evaluate_run
from eval.optimal import optimal_for_config
from learners.config import Config

ENV = "WarehouseToolDelivery-v0"
#: the abstract run: the authors' warehouse settings with a schedule that fits a benchmark
ABSTRACT_SETTINGS = ["episodes=2000", "eps_decay_episodes=1500"]
#: run name -> (preset, overrides)
RUNS = {
    "mujoco_cen-ddrqn": ("warehouse_mujoco_cen", []),
    "mujoco_dec-hddrqn": ("warehouse_mujoco_dec", []),
    "abstract_cen-ddrqn": ("warehouse_cen", ABSTRACT_SETTINGS),
    "abstract_dec-hddrqn": ("warehouse_dec", ABSTRACT_SETTINGS),
}
FAST = {"turtlebot_speed": 0.8}


def run_config(name: str, seed: int = 0) -> Config:
    """The config of the benchmark run ``name`` (a key of :data:`RUNS`)."""
    if name not in RUNS:
        raise ValueError(f"unknown run {name!r}; choose from {sorted(RUNS)}")
    preset, overrides = RUNS[name]
    return Config.from_yaml(preset, overrides).replace(seed=seed)


def _eval(run_dir: Path, episodes: int, **kw: Any) -> dict[str, Any]:
    d = evaluate_run(run_dir, episodes=episodes, **kw).to_dict()
    keys = ("backend", "env_options", "episodes", "trained_episodes", "checkpoint",
            "mean_return", "stderr_discounted", "returns", "mean_ticks", "success_rate")
    return {k: d[k] for k in keys}


def bench_run(name: str, run_dir: Path, *, target: float, eval_episodes: int,
              from_runs: bool, seed: int = 0) -> dict[str, Any]:
    """Train (unless ``from_runs``: then its own ``config.yaml`` is reported) and evaluate
    one run of :data:`RUNS`."""
    cfg = (Config.from_yaml(run_dir / "config.yaml") if from_runs
           else run_config(name, seed))
    optimal = optimal_for_config(cfg)
    if optimal is None:  # pragma: no cover - the Warehouse has a scripted policy
        raise ValueError(f"{cfg.env} has no scripted policy")
    if from_runs:
        fig = run_figure(run_dir, target=target, optimal=optimal)
    else:
        fig = train_figure(cfg, run_dir, target=target, optimal=optimal)
    out: dict[str, Any] = {"preset": RUNS[name][0], "overrides": RUNS[name][1],
                           "config": cfg.to_dict(), "scripted_return": optimal, **fig}
    if cfg.backend == "abstract":
        out["eval_abstract"] = _eval(run_dir, eval_episodes)
    out["eval_mujoco"] = _eval(run_dir, eval_episodes, backend="mujoco")
    if cfg.backend == "mujoco":
        out["eval_mujoco_speed_0.8"] = _eval(run_dir, eval_episodes, env_options=FAST)
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m eval.bench.warehouse_learning",
                                description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs-dir", type=Path, required=True, help="run directories live here")
    p.add_argument("--from-runs", action="store_true",
                   help="train nothing: read and evaluate the run directories there")
    p.add_argument("--runs", default=",".join(RUNS), help=f"comma-separated, from {list(RUNS)}")
    p.add_argument("--seeds", type=int, default=1, help="seeds per run (0 .. N-1)")
    p.add_argument("--target", type=float, default=0.9, help="fraction of the scripted return")
    p.add_argument("--eval-episodes", type=int, default=20, help="greedy episodes per evaluation")
    p.add_argument("--json", type=Path, help="write the report here")
    args = p.parse_args(argv)
    names = [n for n in args.runs.split(",") if n]
    bad = [n for n in names if n not in RUNS]
    if bad:
        p.error(f"unknown --runs {bad}; choose from {list(RUNS)}")
    for flag in ("eval_episodes", "seeds"):
        if getattr(args, flag) < 1:
            p.error(f"--{flag.replace('_', '-')} must be >= 1, got {getattr(args, flag)}")
    if not 0.0 < args.target <= 1.0:
        p.error(f"--target must be in (0, 1], got {args.target}")
    torch.set_num_threads(1)
    scripted = {f"mujoco_speed_{v}": optimal_for_config(
        Config.from_yaml("warehouse_mujoco_cen").replace(env_options={"turtlebot_speed": v}))
        for v in (0.6, 0.8)}
    scripted["abstract"] = optimal_for_config(Config.from_yaml("warehouse_cen"))
    report: dict[str, Any] = {"machine": {"platform": platform.platform(),
                                          "torch": torch.__version__, "torch_threads": 1},
                              "env": ENV, "target": args.target, "scripted_return": scripted,
                              "runs": {}}
    for name in names:
        seeds = []
        for seed in range(args.seeds):
            r = bench_run(name, args.runs_dir / f"{name}_s{seed}", target=args.target,
                          eval_episodes=args.eval_episodes, from_runs=args.from_runs,
                          seed=seed)
            r["seed"] = seed
            seeds.append(r)
            _print(name, r)
        reached = [r for r in seeds if r["reached"]]
        report["runs"][name] = {
            "seeds": seeds, "reached": len(reached),
            "median_episodes": median_of_reached([r["episodes"] for r in reached], len(seeds)),
            "median_seconds": median_of_reached([r["seconds"] for r in reached], len(seeds))}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
    return report


def _print(name: str, r: dict[str, Any]) -> None:
    print(f"{name} seed {r['seed']}: reached={r['reached']} episodes={r['episodes']} "
          f"seconds={r['seconds']:.0f} best={r['best_eval']:.1f}/{r['scripted_return']:.1f}; "
          + "; ".join(f"{k} {v['mean_return']:.1f}" for k, v in r.items()
                      if k.startswith("eval_")), flush=True)


if __name__ == "__main__":
    main()
