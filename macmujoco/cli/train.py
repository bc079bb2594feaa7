"""``macmujoco train``: train a learner into a run directory, then draw its curve and video.

The parser and the config resolution are :mod:`learners.cli`'s; this subcommand joins
the trainer (:mod:`learners.train`) with its end-of-run outputs from :mod:`eval`
(``curve.png``: :func:`eval.plot.run_curve`; ``final.mp4``: :func:`eval.video.final_video`).
Torch and the renderer are imported only when it runs (``macmujoco --help`` stays fast).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from eval.plot import run_curve
from learners.cli import (
    DEFAULT_PRESET,
    config_from_args,
    default_run_name,
    flag_overrides,
    unique_dir,
)
from learners.cli import add_train_parser as add_parser
from learners.config import parse_override

__all__ = ["OUTPUT_CHOICES", "add_parser", "end_of_run_outputs", "output_choices", "run"]

#: the run directory's record of ``train``'s output choices (``--plot``/``--video``)
OUTPUT_CHOICES = "outputs.json"


def end_of_run_outputs(*, plot: bool, video: bool) -> dict[str, Any]:
    """The end-of-run outputs of a run: ``curve`` (curve.png, optimal.json) and ``video``
    (final.mp4), as asked."""
    outputs: dict[str, Any] = {}
    if plot:
        outputs["curve"] = run_curve
    if video:
        from eval.video import final_video  # the renderer, torch

        outputs["video"] = final_video
    return outputs


def output_choices(args: argparse.Namespace, run_dir: Path | None) -> dict[str, bool]:
    """``{"plot": ..., "video": ...}`` for this ``train``: the flags given (``--plot``,
    ``--no-video``, ...), else the choices recorded in ``run_dir/outputs.json`` by the
    run being resumed (``run_dir``; None for a new run), else both True."""
    recorded: dict[str, bool] = {}
    path = None if run_dir is None else Path(run_dir) / OUTPUT_CHOICES
    if path is not None and path.is_file():
        recorded = json.loads(path.read_text())
    return {k: bool(getattr(args, k) if getattr(args, k) is not None else recorded.get(k, True))
            for k in ("plot", "video")}


def run(args: argparse.Namespace) -> int:
    from learners.train import RESUMABLE_CHANGES, Trainer  # torch

    progress = not args.quiet
    choices = output_choices(args, args.resume)
    if args.resume:
        given = dict(parse_override(o) for o in flag_overrides(args) + list(args.overrides))
        bad = [k for k in given if k not in RESUMABLE_CHANGES]
        bad += (["--env-option"] if args.env_options else []) \
            + (["--config"] if args.config else []) + (["--out"] if args.out else [])
        if bad:
            raise ValueError(f"--resume continues a run with its own config; only "
                             f"{list(RESUMABLE_CHANGES)} may change (got {bad})")
        trainer = Trainer.resume(args.resume, changes=given, progress=progress)
        print(f"resuming {args.resume} at episode {trainer.episode} of {trainer.cfg.episodes}",
              file=sys.stderr)
    else:
        cfg, name = config_from_args(args)
        main_job = not args.config and not flag_overrides(args) and not args.overrides \
            and not args.env_options
        overwrite = args.overwrite
        if args.out:
            out = Path(args.out)
        elif main_job:
            # the README's main job always writes runs/quick (a re-run replaces it)
            out = Path("runs") / DEFAULT_PRESET
            if out.exists():
                print(f"replacing the previous main-job run in {out}", file=sys.stderr)
            overwrite = True
        else:
            out = unique_dir(Path("runs") / default_run_name(cfg, name))
        try:
            trainer = Trainer(cfg, out, progress=progress, overwrite=overwrite)
        except FileExistsError as exc:
            raise ValueError(str(exc)) from None
        print(f"training {cfg.algo} on {cfg.env} ({cfg.backend}"
              f"{f', {cfg.grid_size}x{cfg.grid_size}' if cfg.grid_size else ''}) for "
              f"{cfg.episodes} episodes, seed {cfg.seed}, base config {name!r} -> {out}",
              file=sys.stderr)
    (Path(trainer.run_dir) / OUTPUT_CHOICES).write_text(json.dumps(choices) + "\n")
    try:
        result = trainer.train(outputs=end_of_run_outputs(**choices))
    except KeyboardInterrupt:
        print(f"\ninterrupted; continue with: macmujoco train --resume {trainer.run_dir}",
              file=sys.stderr)
        return 130
    run_dir = result.run_dir
    ev = "n/a" if result.last_eval is None else f"{result.last_eval:.3f}"
    print(f"done: {result.episodes} episodes, {result.ticks} ticks, {result.updates} updates "
          f"in {result.wall_time:.1f} s; last greedy discounted return {ev}")
    print(f"run directory: {run_dir}")
    print(f"  metrics:     {run_dir / 'metrics.csv'}")
    print(f"  tensorboard: {run_dir / 'tb'}")
    for name, path in result.outputs.items():
        print(f"  {name + ':':<13}{path}")
    return 0
