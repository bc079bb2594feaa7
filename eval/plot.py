"""Learning curves in the paper's figure format, from run directories.

Each run directory holds ``config.yaml`` and ``metrics.csv`` (written by
:mod:`learners.train`). Runs are grouped by their configuration minus the seed (and
other settings that do not change what is learned, such as ``episodes`` or
``checkpoint_every``); each group becomes one curve: the mean over its seeds of the
evaluation return (the discounted return of greedy episodes, every ``eval_every``
training episodes), a band of one standard error of that mean, both smoothed by a moving
average over ``smooth`` (10) neighbouring evaluation points (the window shrinks
symmetrically at the ends, and the unsmoothed mean is drawn thinly underneath), and the scripted optimal
discounted return of the domain as a dash-dot line.

Torch-free: only numpy, yaml and matplotlib (Agg) are imported.
"""

from __future__ import annotations

import csv
import glob
import gzip
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from eval.optimal import optimal_for_config, write_optimal
from learners.config import PRIMITIVE_ALGOS

#: config fields that do not define a curve (runs differing only here are pooled).
POOLED_FIELDS = ("seed", "episodes", "checkpoint_every", "checkpoint_minutes",
                 "torch_threads", "device", "eval_episodes", "video_backend")

ALGO_LABELS = {
    "dec-hddrqn": "Dec-HDDRQN (MA)",
    "cen-ddrqn": "Cen-DDRQN (cond.)",
    "cen-ddrqn-uncond": "Cen-DDRQN (uncond.)",
    "dec-hdrqn": "Dec-HDRQN (PA)",
}


@dataclass
class RunCurve:
    """The evaluation points of one run: ``episodes`` (training episodes done) and
    ``returns`` (mean discounted greedy return at that point)."""

    run_dir: Path
    config: dict[str, Any]
    episodes: np.ndarray
    returns: np.ndarray


#: a run's metrics file names: as training writes it, or gzipped (archived runs).
METRICS_FILES = ("metrics.csv", "metrics.csv.gz")


def metrics_file(run_dir: str | Path) -> Path | None:
    """The run's ``metrics.csv`` or, where only that exists, ``metrics.csv.gz``."""
    for name in METRICS_FILES:
        p = Path(run_dir) / name
        if p.is_file():
            return p
    return None


def open_metrics(run_dir: str | Path) -> IO[str]:
    """The run's metrics as a text file for ``csv`` (gzipped or not)."""
    p = metrics_file(run_dir)
    if p is None:
        raise FileNotFoundError(f"{str(Path(run_dir) / 'metrics.csv')!r} is missing: is "
                                f"{str(run_dir)!r} a run directory?")
    return gzip.open(p, "rt", newline="") if p.suffix == ".gz" else open(p, newline="")


def expand_runs(patterns: Sequence[str | Path]) -> list[Path]:
    """Run directories from paths/globs; a directory of runs (a sweep) expands to its
    sub-directories holding ``metrics.csv``. Raises FileNotFoundError if none match."""
    out: list[Path] = []
    for pat in patterns:
        matches = sorted(glob.glob(str(pat))) or [str(pat)]
        for m in matches:
            p = Path(m)
            if metrics_file(p) is not None:
                out.append(p)
            elif p.is_dir():
                out.extend(sorted({q.parent for name in METRICS_FILES
                                   for q in p.glob(f"*/{name}")}))
    seen: dict[Path, None] = {}
    for p in out:
        seen.setdefault(p.resolve(), None)
    if not seen:
        raise FileNotFoundError(
            f"no run directories (with a metrics.csv) match {[str(p) for p in patterns]}"
        )
    return list(seen)


def read_run(run_dir: str | Path) -> RunCurve:
    """Read ``config.yaml`` and the evaluation rows of ``metrics.csv``."""
    run_dir = Path(run_dir)
    cfg_path = run_dir / "config.yaml"
    if not cfg_path.is_file():
        raise FileNotFoundError(f"{str(cfg_path)!r} is missing: is {str(run_dir)!r} a run "
                                "directory?")
    config = yaml.safe_load(cfg_path.read_text()) or {}
    eps, rets = [], []
    with open_metrics(run_dir) as f:
        for row in csv.DictReader(f):
            if row.get("eval_return"):
                eps.append(int(row["episode"]))
                rets.append(float(row["eval_return"]))
    return RunCurve(run_dir, config, np.asarray(eps, np.int64), np.asarray(rets, np.float64))


def smooth(y: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` neighbouring points.

    Point ``i`` averages ``y[i - window // 2 : i + window - window // 2]``. Where that
    span would reach past either end, the window shrinks symmetrically around ``i``
    (to ``y[i - h : i + h + 1]`` with ``h`` the distance to the nearer end), so the
    first and last points are the raw values: a curve is never drawn flat at its ends
    from points far from them.
    """
    y = np.asarray(y, np.float64)
    n = len(y)
    if window <= 1 or n == 0:
        return y.copy()
    c = np.concatenate([[0.0], np.cumsum(y)])
    idx = np.arange(n)
    left, right = window // 2, window - 1 - window // 2
    lo, hi = idx - left, idx + right + 1
    cut = (lo < 0) | (hi > n)
    h = np.minimum(np.minimum(idx, n - 1 - idx), left)
    lo = np.where(cut, idx - h, lo)
    hi = np.where(cut, idx + h + 1, hi)
    return (c[hi] - c[lo]) / (hi - lo)


def group_key(config: dict[str, Any]) -> str:
    """The part of a config that defines a curve, as a canonical string."""
    d = {k: v for k, v in config.items() if k not in POOLED_FIELDS}
    return json.dumps(d, sort_keys=True, default=str)


@dataclass
class GroupCurve:
    """Mean and standard error over the seeds of one group (unsmoothed)."""

    label: str
    config: dict[str, Any]
    runs: list[Path]
    episodes: np.ndarray
    mean: np.ndarray
    stderr: np.ndarray


def group_curves(curves: Sequence[RunCurve]) -> list[GroupCurve]:
    """Pool runs with equal :func:`group_key`; curves are cut to the shortest run."""
    groups: dict[str, list[RunCurve]] = {}
    for c in curves:
        groups.setdefault(group_key(c.config), []).append(c)
    configs = [g[0].config for g in groups.values()]
    out = []
    for runs in groups.values():
        n = min(len(r.returns) for r in runs)
        y = np.stack([r.returns[:n] for r in runs])
        eps = runs[0].episodes[:n]
        se = y.std(axis=0, ddof=1) / np.sqrt(len(runs)) if len(runs) > 1 else np.zeros(n)
        out.append(GroupCurve(_label(runs[0].config, configs), runs[0].config,
                              [r.run_dir for r in runs], eps, y.mean(axis=0), se))
    return out


def _label(config: dict[str, Any], all_configs: list[dict[str, Any]]) -> str:
    label = ALGO_LABELS.get(config.get("algo"), str(config.get("algo")))
    differing = []
    for key in ("env", "backend", "grid_size", "gamma", "lr", "rnn_hidden"):
        if len({json.dumps(c.get(key), default=str) for c in all_configs}) > 1:
            differing.append(f"{key}={config.get(key)}")
    # any other difference between configs of the same algorithm
    same_algo = [c for c in all_configs if c.get("algo") == config.get("algo")]
    if len(same_algo) > 1 and not differing:
        keys = sorted({k for c in same_algo for k in c} - set(POOLED_FIELDS))
        for key in keys:
            if len({json.dumps(c.get(key), default=str) for c in same_algo}) > 1:
                differing.append(f"{key}={config.get(key)}")
    return label + (f" [{', '.join(differing)}]" if differing else "")


def domain_title(config: dict[str, Any]) -> str:
    """E.g. ``BoxPushing-v0 10x10 (abstract), gamma 0.95``."""
    grid = config.get("grid_size")
    size = f" {grid}x{grid}" if grid else ""
    return f"{config.get('env')}{size} ({config.get('backend')}), gamma {config.get('gamma')}"


def run_optimal(run_dir: Path) -> float | None:
    """The scripted optimal return stored with a run (``optimal.json``), if any."""
    p = Path(run_dir) / "optimal.json"
    if p.is_file():
        return json.loads(p.read_text()).get("discounted")
    return None


def plot_groups(groups: Sequence[GroupCurve], out: str | Path, *, window: int = 10,
                optimal: dict[str, float] | None = None, title: str | None = None) -> Path:
    """Draw the groups into ``out`` (PNG/PDF/SVG by extension) and return its path.

    ``optimal`` maps a line label to a return value (each drawn dash-dot).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ValueError(f"plot file {str(out)!r} must end in .png, .pdf or .svg")
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, g in enumerate(groups):
        col = colors[i % len(colors)]
        m, s = smooth(g.mean, window), smooth(g.stderr, window)
        n = len(g.runs)
        if window > 1:  # the unsmoothed mean under the smoothed line
            ax.plot(g.episodes, g.mean, color=col, lw=0.6, alpha=0.35)
        ax.plot(g.episodes, m, color=col, lw=1.6, label=f"{g.label} ({n} seed{'s' * (n > 1)})")
        if n > 1:
            ax.fill_between(g.episodes, m - s, m + s, color=col, alpha=0.25, lw=0)
    for j, (name, value) in enumerate((optimal or {}).items()):
        ax.axhline(value, color="black" if j == 0 else colors[(len(groups) + j) % len(colors)],
                   ls="-.", lw=1.2, label=name)
    ax.set_xlabel("training episode")
    ax.set_ylabel("discounted return (greedy evaluation)")
    if title is None and groups:
        titles = sorted({domain_title(g.config) for g in groups})
        title = "; ".join(titles)
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def plot_runs(run_dirs: Sequence[str | Path], out: str | Path, *, window: int = 10,
              title: str | None = None, optimal: bool = True) -> Path:
    """Plot runs (paths or globs) grouped by configuration into ``out``.

    The optimal line of each domain comes from the runs' ``optimal.json`` (written at
    the end of training) or, when missing, is computed with the domain's scripted
    policy (:func:`eval.optimal.scripted_optimal_return`).
    """
    curves = [read_run(p) for p in expand_runs(run_dirs)]
    empty = [str(c.run_dir) for c in curves if len(c.returns) == 0]
    if len(empty) == len(curves):
        raise ValueError(f"no evaluation rows yet in {empty} (first evaluation after eval_every "
                         "episodes)")
    curves = [c for c in curves if len(c.returns)]
    groups = group_curves(curves)
    lines: dict[str, float] = {}
    if optimal:
        domains: dict[str, tuple[dict, Path]] = {}
        # the macro-action optimum is the reference line (as in the paper's MA-vs-PA plots)
        for c in sorted(curves, key=lambda c: c.config.get("algo") in PRIMITIVE_ALGOS):
            domains.setdefault(domain_title(c.config), (c.config, c.run_dir))
        for name, (config, run_dir) in domains.items():
            value = run_optimal(run_dir)
            if value is None:
                value = optimal_for_config(config)
            if value is not None:
                label = "optimal" if len(domains) == 1 else f"optimal: {name}"
                lines[label] = value
    return plot_groups(groups, out, window=window, optimal=lines, title=title)


def run_curve(trainer: Any) -> Path:
    """End-of-run output of a :class:`learners.train.Trainer`: the domain's scripted
    optimum into ``optimal.json`` (:func:`eval.optimal.write_optimal`), then the run's
    learning curve ``curve.png``."""
    write_optimal(trainer.cfg, trainer.run_dir)
    return plot_runs([trainer.run_dir], trainer.run_dir / "curve.png")
