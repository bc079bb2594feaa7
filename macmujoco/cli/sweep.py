"""``macmujoco sweep``: several seeds of one config in a process pool
(:func:`learners.sweep.sweep`), then their curves together (``OUT/curves.png``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from eval.plot import plot_runs
from learners.cli import add_sweep_parser as add_parser
from learners.cli import config_from_args, default_run_name, parse_seeds
from learners.sweep import sweep
from macmujoco.cli.train import end_of_run_outputs

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    seeds = parse_seeds(args.seeds)
    if args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1")
    if args.cfg_seed is not None or any(o.startswith("seed=") for o in args.overrides):
        raise ValueError("use --seeds (not --seed) with sweep")
    cfg, name = config_from_args(args)
    out = Path(args.out) if args.out else \
        Path("runs") / f"{default_run_name(cfg, name, with_seed=False)}_sweep"
    result = sweep(cfg, seeds, out, workers=args.workers,
                   outputs=end_of_run_outputs(plot=False, video=args.video))
    if result.done:
        result.curves = plot_runs(result.done, out / "curves.png")
    for line in result.lines:
        print(line)
    print(f"curves: {result.curves}")
    return 0 if not result.failed else 1
