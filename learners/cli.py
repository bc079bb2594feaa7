"""The command-line surface of the learners: the parsers of ``macmujoco train``, ``eval``,
``plot``, ``sweep`` and ``report`` and how their arguments resolve to a
:class:`~learners.config.Config`.

Parsers are built without importing torch (``macmujoco --help`` stays fast). The
subcommands that run them (and join the learners with :mod:`eval`) are
``macmujoco/cli/{train,eval,plot,sweep,report}.py``.

Config resolution for ``train``/``sweep`` (later steps win):

1. the base: ``--config`` (a YAML path or a preset name from ``learners/presets``); else
   the authors' preset matching ``--env``/``--algo`` (see :data:`MATCHING_PRESETS`);
   with no argument at all, the ``quick`` preset (the README's main job);
2. the common flags (``--env --grid-size --algo --backend --episodes --seed``) and the
   flag of every other Config field (``--lr 5e-4``, ``--mlp-sizes [64,64]``, ...);
3. ``--set key=value`` (repeatable), then ``--env-option key=value`` (repeatable).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from learners.config import (
    ALGOS,
    BACKENDS,
    Config,
    field_names,
    field_type_name,
    parse_override,
    preset_names,
)
from macmujoco.checks import int_at_least
from macmujoco.domains import DOMAINS

#: (env, algo) -> the preset holding the authors' settings for it (from the domains'
#: descriptors).
MATCHING_PRESETS: dict[tuple[str, str], str] = {
    (env_id, algo): preset for env_id, d in DOMAINS.items() for algo, preset in d.presets.items()
}
DEFAULT_PRESET = "quick"
#: fields with their own short flags (in the "common" group).
COMMON = ("env", "grid_size", "algo", "backend", "episodes", "seed")


# ------------------------------------------------------------------ parsers
def _add_config_args(p: argparse.ArgumentParser, *, seed: bool = True) -> None:
    g = p.add_argument_group("configuration")
    g.add_argument("--config", metavar="YAML|PRESET",
                   help=f"base config: a YAML file or a preset ({', '.join(preset_names())})")
    g.add_argument("--env", dest="cfg_env", metavar="ID", help="environment id, e.g. BoxPushing-v0")
    g.add_argument("--grid-size", dest="cfg_grid_size", metavar="N", help="grid size N (N x N)")
    g.add_argument("--algo", dest="cfg_algo", choices=ALGOS, help="learning algorithm")
    g.add_argument("--backend", dest="cfg_backend", choices=BACKENDS, help="env backend")
    g.add_argument("--episodes", dest="cfg_episodes", metavar="N", type=int_at_least(1),
                   help="training episodes")
    if seed:
        g.add_argument("--seed", dest="cfg_seed", metavar="S", type=int_at_least(0),
                       help="run seed (any integer >= 0)")
    else:  # taken (so that argparse does not read it as --seeds) and refused, not listed
        g.add_argument("--seed", dest="cfg_seed", help=argparse.SUPPRESS)
    g.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config field (repeatable), e.g. --set lr=5e-4")
    g.add_argument("--env-option", dest="env_options", action="append", default=[],
                   metavar="KEY=VALUE", help="extra env constructor option (repeatable)")
    f = p.add_argument_group("every other config field (values parsed as YAML)")
    for name in field_names():
        if name in COMMON or name == "env_options":
            continue
        f.add_argument(f"--{name.replace('_', '-')}", dest=f"cfg_{name}", metavar="V",
                       help=field_type_name(name))


def _add_output_args(p: argparse.ArgumentParser) -> None:
    keeps = "; a resumed run keeps its own choice unless given"
    p.add_argument("--video", action=argparse.BooleanOptionalAction, default=None,
                   help=f"render final.mp4 (default: yes{keeps})")
    p.add_argument("--plot", action=argparse.BooleanOptionalAction, default=None,
                   help=f"draw curve.png and optimal.json (default: yes{keeps})")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_train_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "train", help="train a learner (no arguments: the short default run)",
        description="Train a macro-action learner into a run directory (config.yaml, "
                    "metrics.csv, tb/, checkpoints/, curve.png, final.mp4). With no "
                    "arguments: the 'quick' preset, a few minutes on 2 cores.")
    _add_config_args(p)
    p.add_argument("--out", metavar="DIR", help="run directory (default: runs/<name>)")
    p.add_argument("--resume", metavar="DIR",
                   help="continue a stopped or killed run from its last checkpoint "
                        "(only --episodes, --checkpoint-every, --checkpoint-minutes, "
                        "--video-backend may change)")
    p.add_argument("--overwrite", action="store_true",
                   help="reuse an existing --out directory (its checkpoints are deleted)")
    _add_output_args(p)
    return p


def add_eval_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("eval", help="evaluate a saved run with greedy episodes",
                       description="Run the saved greedy policy of a run directory, also on "
                                   "the other backend of its domain.")
    p.add_argument("run", help="run directory")
    p.add_argument("--episodes", type=int_at_least(1), default=20,
                   help="greedy episodes (default 20)")
    p.add_argument("--backend", choices=BACKENDS, help="evaluate on this backend")
    p.add_argument("--env-option", dest="env_options", action="append", default=[],
                   metavar="KEY=VALUE", help="change an env option, e.g. turtlebot_speed=0.8")
    p.add_argument("--seed", type=int_at_least(0),
                   help="evaluation seed (default: the run's seed)")
    p.add_argument("--checkpoint", help="a checkpoint file (default: the newest)")
    p.add_argument("--video", metavar="OUT.mp4", help="also render one greedy episode")
    p.add_argument("--json", metavar="PATH", help="write the per-episode report as JSON")
    return p


def add_plot_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("plot", help="learning curves of runs in the paper's format",
                       description="Mean over seeds with a standard-error band, smoothed "
                                   "over neighbouring points, scripted optimal return "
                                   "dash-dot; runs are grouped by their config.")
    p.add_argument("runs", nargs="+", help="run directories, globs or sweep directories")
    p.add_argument("--out", default="curves.png",
                   help="output image (.png/.pdf/.svg; default curves.png)")
    p.add_argument("--smooth", type=int_at_least(1), default=10,
                   help="moving-average window in evaluation points (default 10; 1: none)")
    p.add_argument("--title", help="figure title (default: the domain)")
    p.add_argument("--no-optimal", action="store_true", help="leave out the optimal line")
    return p


def add_sweep_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sweep", help="train several seeds (x a grid of settings) in processes or on Ray",
        description="Each seed (and grid point) trains into OUT/seed_<S> (OUT/<point>/"
                    "seed_<S> with --grid) in a spawned process (--launcher process) or a "
                    "Ray task (--launcher ray, local or --address of a cluster; lost "
                    "workers' runs are retried from their checkpoints). Running the same "
                    "sweep again skips finished runs and resumes partial ones. Ends with "
                    "OUT/curves.png.")
    p.add_argument("--seeds", default="0-7",
                   help="seeds: a range 0-39, a list 0,3,5 or one seed 7 (default 0-7)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                   help="also sweep a config field over these values (repeatable: the "
                        "product), e.g. --grid lr=1e-3,6e-4 --grid gamma=0.95,0.98")
    p.add_argument("--launcher", choices=("process", "ray", "batch"), default="process",
                   help="process pool on this machine (default), Ray tasks, or seed batches "
                        "(many seeds per process, their arithmetic batched; see "
                        "docs/SCALING.md)")
    p.add_argument("--seeds-per-process", type=int_at_least(1), default=None, metavar="S",
                   help="batch / ray: train S seeds per process as one seed batch (default "
                        "with --launcher batch: all seeds of a grid point in one batch)")
    p.add_argument("--workers", type=int_at_least(1), default=2,
                   help="parallel runs on this machine (default 2; with --address the "
                        "cluster's CPUs decide)")
    p.add_argument("--address", metavar="ADDR",
                   help="Ray: join this running cluster (e.g. auto or HOST:6379) instead of "
                        "starting a local instance; OUT must be on a filesystem all nodes see")
    p.add_argument("--cpus-per-run", type=float, default=1.0, metavar="N",
                   help="Ray: CPUs each run declares (default 1)")
    p.add_argument("--max-retries", type=int, default=3, metavar="N",
                   help="Ray: retries of a run whose worker or node is lost (default 3)")
    p.add_argument("--keep-checkpoints", type=int, default=2, metavar="N",
                   help="newest checkpoints kept per run (default 2; 0 keeps all, for the "
                        "best-checkpoint metric of macmujoco report)")
    _add_config_args(p, seed=False)
    p.add_argument("--out", metavar="DIR", help="sweep directory (default: runs/<name>_sweep)")
    p.add_argument("--video", action="store_true", help="also render final.mp4 per run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def add_report_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "report", help="statistics over seeds: IQM, bootstrap CIs, profiles, P(improvement)",
        description="Group runs by (env, backend, grid size, algorithm and any other "
                    "differing setting) and write OUT/report.json, OUT/report.md and PNGs: "
                    "final performance (IQM and mean over seeds of the last N greedy "
                    "evaluations, 95%% stratified bootstrap CIs), the best checkpoint "
                    "re-evaluated, sample-efficiency curves, performance profiles and the "
                    "probability of improvement between algorithms.")
    p.add_argument("runs", nargs="+", help="run directories, globs or sweep directories")
    p.add_argument("--out", required=True, metavar="DIR", help="report directory")
    p.add_argument("--last", type=int, default=10, metavar="N",
                   help="final performance: mean of each run's last N evaluations (default 10)")
    p.add_argument("--reps", type=int, default=2000, metavar="N",
                   help="bootstrap resamples (default 2000)")
    p.add_argument("--no-absolute", action="store_true",
                   help="skip re-evaluating the best checkpoint (no torch needed)")
    p.add_argument("--absolute-factor", type=int, default=10, metavar="K",
                   help="best checkpoint re-evaluated on K x the run's eval_episodes "
                        "(default 10)")
    p.add_argument("--smooth", type=int, default=10, metavar="N",
                   help="curves: each run smoothed over N evaluations first (default 10)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--note", metavar="TEXT", help="a paragraph for report.md (e.g. the budget)")
    return p


# --------------------------------------------------------- config handling
def parse_seeds(text: str) -> list[int]:
    """``"0-7"`` -> [0..7], ``"0,3,5"`` -> [0, 3, 5], ``"2"`` -> [2] (parts combine:
    ``"0-3,9"``)."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                a, b = part.split("-", 1)
                lo, hi = int(a), int(b)
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            elif part:
                seeds.append(int(part))
    except ValueError:
        raise ValueError(f"--seeds {text!r} must look like 0-39, 0,3,5 or 7 "
                         "(non-negative integers)") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r} must list distinct non-negative integers")
    return seeds


def flag_overrides(args: argparse.Namespace) -> list[str]:
    out = []
    for name in field_names():
        v = getattr(args, f"cfg_{name}", None)
        if v is not None:
            out.append(f"{name}={v}")
    return out


def config_from_args(args: argparse.Namespace) -> tuple[Config, str]:
    """The resolved Config and a short name for it (the preset or YAML stem)."""
    flags = flag_overrides(args)
    overrides = flags + list(args.overrides)
    env_opts = [f"env_options.{o}" if "=" in o else o for o in args.env_options]
    for o in args.env_options:
        if "=" not in o:
            raise ValueError(f"--env-option {o!r} must look like key=value")
    if args.config:
        base = Config.from_yaml(args.config)
        name = Path(args.config).stem
    elif not overrides and not env_opts:
        base, name = Config.from_yaml(DEFAULT_PRESET), DEFAULT_PRESET
    else:
        given = dict(parse_override(o) for o in overrides)
        env = given.get("env", Config.env)
        algo = given.get("algo", Config.algo)
        name = MATCHING_PRESETS.get((env, algo))
        base = Config.from_yaml(name) if name else Config()
        if name is None:
            name = algo
    cfg = base.with_overrides(overrides + env_opts)
    return cfg, name


def resolve_train_config(argv: list[str]) -> tuple[Config, str]:
    """The Config (and base name) that ``macmujoco train ARGV`` would train."""
    parser = argparse.ArgumentParser(prog="macmujoco")
    add_train_parser(parser.add_subparsers())
    return config_from_args(parser.parse_args(["train", *argv]))


def default_run_name(cfg: Config, name: str, *, with_seed: bool = True) -> str:
    """E.g. ``quick_s0`` or ``boxpushing_dec_dec-hddrqn_10x10_abstract_s3``."""
    seed = f"_s{cfg.seed}" if with_seed else ""
    if name == DEFAULT_PRESET:
        return f"{name}{seed}"
    grid = f"_{cfg.grid_size}x{cfg.grid_size}" if cfg.grid_size else ""
    return f"{name}_{cfg.algo}{grid}_{cfg.backend}{seed}"


def unique_dir(path: Path) -> Path:
    """``path``, or ``path-2``, ``path-3``... whichever does not exist yet."""
    if not path.exists():
        return path
    k = 2
    while Path(f"{path}-{k}").exists():
        k += 1
    return Path(f"{path}-{k}")
