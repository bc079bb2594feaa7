"""``macmujoco sweep``: seeds (times an optional grid of settings) of one config in a
process pool or as Ray tasks (:func:`learners.sweep.sweep`), then their curves together
(``OUT/curves.png``).

Only ``--seeds`` names the seeds (``0-39``, ``0,3,5``, ``7``); ``--seed`` and
``--set seed=...`` are refused with a message saying so.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from eval.optimal import optimal_output
from eval.plot import plot_runs
from learners.cli import add_sweep_parser as add_parser
from learners.cli import config_from_args, default_run_name, parse_seeds
from learners.sweep import parse_grid, sweep
from macmujoco.cli.train import end_of_run_outputs

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    if args.cfg_seed is not None or any(o.strip().startswith("seed=") for o in args.overrides):
        raise ValueError("sweep takes its seeds from --seeds (e.g. --seeds 0-39, 0,3,5 or 7), "
                         "not --seed / --set seed=")
    seeds = parse_seeds(args.seeds)
    if args.launcher != "ray":
        for flag, value, default in (("--address", args.address, None),
                                     ("--cpus-per-run", args.cpus_per_run, 1.0),
                                     ("--max-retries", args.max_retries, 3)):
            if value != default:
                raise ValueError(f"{flag} is for --launcher ray (got --launcher {args.launcher})")
    if not args.cpus_per_run > 0:
        raise ValueError(f"--cpus-per-run {args.cpus_per_run} must be > 0")
    if args.max_retries < 0 or args.keep_checkpoints < 0:
        raise ValueError(f"--max-retries {args.max_retries} and --keep-checkpoints "
                         f"{args.keep_checkpoints} must be >= 0")
    grid = parse_grid(args.grid)
    cfg, name = config_from_args(args)
    out = Path(args.out) if args.out else \
        Path("runs") / f"{default_run_name(cfg, name, with_seed=False)}_sweep"
    outputs = {"optimal": optimal_output, **end_of_run_outputs(plot=False, video=args.video)}
    result = sweep(cfg, seeds, out, workers=args.workers, outputs=outputs, grid=grid,
                   launcher=args.launcher, address=args.address,
                   cpus_per_run=args.cpus_per_run, max_retries=args.max_retries,
                   keep_checkpoints=args.keep_checkpoints, progress=not args.quiet,
                   seeds_per_process=args.seeds_per_process)
    if result.done:
        result.curves = plot_runs(result.done, out / "curves.png")
    for line in result.lines:
        print(line)
    print(f"curves: {result.curves}")
    if result.failed:
        print(f"failed: {', '.join(result.failed)} (run the same command again to resume)")
    return 0 if not result.failed else 1
