"""``macmujoco eval``: greedy episodes of a saved run (:func:`eval.evaluate.evaluate_run`),
also on the other backend of its domain; torch is imported only when it runs."""

from __future__ import annotations

import argparse

from learners.cli import add_eval_parser as add_parser
from macmujoco.cli.options import parse_env_options

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    from eval.evaluate import evaluate_run, write_report  # torch

    report = evaluate_run(args.run, episodes=args.episodes, backend=args.backend,
                          env_options=parse_env_options(args.env_options), seed=args.seed,
                          checkpoint=args.checkpoint, video=args.video)
    print(report.summary())
    if args.video:
        print(f"video: {args.video}")
    if args.json:
        print(f"report: {write_report(report, args.json)}")
    return 0
