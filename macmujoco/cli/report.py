"""``macmujoco report RUNS... --out DIR``: statistics over seeds of run directories
(:func:`eval.report.report`): IQM and mean with bootstrap CIs, the best checkpoint
re-evaluated, sample-efficiency curves, performance profiles, probability of
improvement; ``DIR/report.json``, ``DIR/report.md`` and PNGs."""

from __future__ import annotations

import argparse

from learners.cli import add_report_parser as add_parser

__all__ = ["add_parser", "run"]


def run(args: argparse.Namespace) -> int:
    from eval.report import report  # scipy, matplotlib: not for --help

    doc = report(args.runs, args.out, last=args.last, reps=args.reps, seed=args.seed,
                 absolute=not args.no_absolute, absolute_factor=args.absolute_factor,
                 smooth_window=args.smooth, note=args.note)
    for g in doc["groups"]:
        f = g["final"]["iqm"]
        print(f"{g['label']} [{g['task']}]: {g['n_runs']} runs, final IQM {f['point']:.3f} "
              f"[{f['ci'][0]:.3f}, {f['ci'][1]:.3f}]")
    print(f"report: {args.out}/report.md, {args.out}/report.json")
    return 0
