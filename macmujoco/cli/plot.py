"""``macmujoco plot``: learning curves of runs in the paper's format (:func:`eval.plot.plot_runs`)."""

from __future__ import annotations

import argparse

from eval.plot import plot_runs
from learners.cli import add_plot_parser as add_parser

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    out = plot_runs(args.runs, args.out, window=args.smooth, title=args.title,
                    optimal=not args.no_optimal)
    print(f"curves: {out}")
    return 0
