"""The reference code's recurrent-state rules, run: ``python -m eval.bench.reference_rule``.

DOMAINS.md ("Known defects") says of the authors' decentralized Box Pushing command that
its exploration rollouts reset the recurrent state at every decision while evaluation
carries it through the episode, "so the evaluated return stays far below the optimum
although the same network, run memoryless, is optimal". This benchmark checks that
statement on our learner: it trains Dec-HDDRQN with the authors' preset
(``boxpushing_dec``: 32 x 4 traces, gamma 0.95, reference hysteresis) under
``trace_state=reference`` (:mod:`learners.base`: exploring decisions from the zero
state, traces from the zero state, greedy decisions carrying the state) and, at every
evaluation of the run, scores the same network twice from the same start: greedy with
the state carried through the episode (the run's own ``eval_return``, what the
reference plots) and greedy memoryless (every decision from the zero state, the policy
that explored). Training is bit-for-bit the run it would be without the second score
(evaluation has its own random stream and environment).

    python -m eval.bench.reference_rule --grid 10 --seeds 3 --episodes 8000 \
        --runs-dir RUNS --json PATH

Per seed the JSON holds both curves (``episodes``, ``carried``, ``memoryless``) and,
per scoring, the first episode at or above ``--target`` (0.95) of the scripted
optimum, the fraction of evaluations there from that episode on, the best and the mean
of the last 10 evaluations. Each run is a full run directory under ``--runs-dir``
(metrics.csv, curve.png: ``macmujoco plot`` draws the carried curve) with its own
``reference_rule.json``, written when that run ends.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from eval.bench.learning import learning_config, parse_seed_list
from eval.bench.report import header, write_json
from eval.optimal import optimal_for_config
from eval.plot import run_curve
from learners.config import Config
from learners.rollout import EVAL_STREAM, derive_seed, greedy_episode
from learners.train import METRIC_COLUMNS, Trainer


def memoryless_return(trainer: Trainer, episode: int) -> float:
    """Mean discounted greedy return of the trainer's network with every decision taken
    from the zero state, over the evaluation episodes (seeds) that the trainer's own
    evaluation after episode index ``episode`` (0-based) uses."""
    learner, cfg = trainer.learner, trainer.cfg
    was = learner.memoryless
    learner.memoryless = True
    try:
        vals = [greedy_episode(learner, trainer.eval_env,
                               derive_seed(cfg.seed, EVAL_STREAM, episode, k)).discounted(cfg.gamma)
                for k in range(cfg.eval_episodes)]
    finally:
        learner.memoryless = was
    return float(np.mean(vals))


def scoring(episodes: list[int], values: list[float], target: float) -> dict[str, Any]:
    """First episode with ``value >= target`` (None if never), the fraction of the
    evaluations from there on at or above it, the best value, the mean of the last 10."""
    first = next((k for k, v in enumerate(values) if v >= target), None)
    return {
        "first_episode": None if first is None else episodes[first],
        "held": None if first is None else float(np.mean([v >= target for v in values[first:]])),
        "best": max(values), "last10_mean": float(np.mean(values[-10:]))}


def train_both(cfg: Config, run_dir: Path, target: float) -> dict[str, Any]:
    """Train ``cfg`` into ``run_dir`` scoring every evaluation both ways (module doc)."""
    optimal = optimal_for_config(cfg)
    if optimal is None:
        raise ValueError(f"{cfg.env} has no scripted optimal policy to compare with")
    eval_col = METRIC_COLUMNS.index("eval_return")
    episodes: list[int] = []
    carried: list[float] = []
    memoryless: list[float] = []

    def score(trainer: Trainer) -> bool:
        value = trainer.rows[-1][eval_col]
        if value is not None:
            episodes.append(trainer.episode)
            carried.append(float(value))
            # the evaluation after episode index e = trainer.episode - 1: the same seeds
            memoryless.append(memoryless_return(trainer, trainer.episode - 1))
        return False

    trainer = Trainer(cfg, run_dir, progress=False, tensorboard=False, overwrite=True)
    trainer.train(until=score, outputs={"curve": run_curve})
    level = target * optimal
    out = {"seed": cfg.seed, "optimal": optimal, "target": level, "run_dir": str(run_dir),
           "wall_s": round(trainer.wall_time, 1),
           "carried": scoring(episodes, carried, level),
           "memoryless": scoring(episodes, memoryless, level),
           "curves": {"episodes": episodes, "carried": carried, "memoryless": memoryless}}
    write_json(run_dir / "reference_rule.json", out)   # kept even if a later seed fails
    return out


def _one(args: tuple[Config, str, float]) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    cfg, run_dir, target = args
    return train_both(cfg, Path(run_dir), target)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench.reference_rule",
                                description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--grid", type=int, default=10, help="Box Pushing grid size (default 10)")
    p.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 (default 3)")
    p.add_argument("--seed-list", type=parse_seed_list, help="explicit seeds, e.g. 1,2")
    p.add_argument("--episodes", type=int, default=8000, help="training episodes (default 8000)")
    p.add_argument("--target", type=float, default=0.95,
                   help="fraction of the scripted optimum (default 0.95)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--workers", type=int, default=1, help="parallel runs (default 1)")
    p.add_argument("--runs-dir", required=True, help="where the run directories go")
    p.add_argument("--json", help="write the report here")
    args = p.parse_args(argv)
    if args.episodes < 1 or args.seeds < 1 or args.workers < 1:
        p.error(f"--episodes ({args.episodes}), --seeds ({args.seeds}) and --workers "
                f"({args.workers}) must be >= 1")
    if not 0 < args.target <= 1:
        p.error(f"--target={args.target} must lie in (0, 1]")
    seeds = args.seed_list or list(range(args.seeds))
    try:
        cfgs = [learning_config("dec-hddrqn", "abstract", args.grid,
                                [*args.overrides, f"episodes={args.episodes}", f"seed={s}"],
                                traces="reference") for s in seeds]
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    jobs = [(c, str(Path(args.runs_dir) / f"reference_s{c.seed}"), args.target) for c in cfgs]
    if args.workers == 1:
        runs = [_one(j) for j in jobs]
    else:
        with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
            runs = list(pool.map(_one, jobs))
    res = {**header(), "grid": args.grid, "episodes": args.episodes,
           "overrides": args.overrides, "runs": runs}
    for r in runs:
        c, m = r["carried"], r["memoryless"]
        print(f"seed {r['seed']}: carried first {c['first_episode']} best {c['best']:.2f} "
              f"last10 {c['last10_mean']:.2f} | memoryless first {m['first_episode']} "
              f"best {m['best']:.2f} last10 {m['last10_mean']:.2f} (target {r['target']:.2f})")
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
