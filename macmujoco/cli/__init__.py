"""The ``macmujoco`` console script: one entry point, one module per subcommand.

Each subcommand module defines ``add_parser(subparsers)`` (registers its arguments,
importing nothing heavy) and ``run(args) -> int``. Torch is imported only inside the
learner subcommands' ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NoReturn

#: subcommand -> module that implements it (add yours here).
SUBCOMMANDS: dict[str, str] = {
    "rollout": "macmujoco.cli.rollout",
    "train": "macmujoco.cli.train",
    "eval": "macmujoco.cli.eval",
    "plot": "macmujoco.cli.plot",
    "sweep": "macmujoco.cli.sweep",
    "report": "macmujoco.cli.report",
    "controller": "macmujoco.cli.controller",
}


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``macmujoco train: error: argument
    --algo: invalid choice: 'ppo' (choose from ...)``, like every other input error of the
    console script (no usage block); its subcommands' parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="macmujoco",
        description="Macro-action multi-robot RL in MuJoCo: train, evaluate, render, test controllers.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in SUBCOMMANDS.values():
        mod = importlib.import_module(module)
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        # Bad user input: a clear one-line message, no traceback.
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"macmujoco {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
