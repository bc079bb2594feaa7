"""Statistics over seeds that a reviewer accepts: ``macmujoco report RUNS... --out DIR``.

Runs (directories with ``config.yaml`` and ``metrics.csv``, as :mod:`learners.train`
writes them; sweep directories expand to their runs) are grouped by their config minus
the seed and the settings that do not change what is learned
(:func:`eval.plot.group_key`): one group per (env, backend, grid size, algorithm, and
any other differing setting such as a sweep's grid point). Per group:

* **final performance**: each run's score is the mean of its last ``last`` (N, default
  10) greedy evaluations (``eval_return``, the discounted return; fewer if the run has
  fewer); over the runs, the interquartile mean (IQM: the mean of the middle 50 %,
  ``scipy.stats.trim_mean(x, 0.25)``, which cuts ``floor(n / 4)`` runs at each end)
  and the mean, each with a 95 % percentile-bootstrap confidence interval over runs
  (``reps`` resamples). The bootstrap is stratified by task: runs are resampled with
  replacement within their group, and a group is one task, so it is the plain bootstrap
  over seeds (Agarwal et al. 2021, "Deep RL at the edge of the statistical precipice").
* **normalised score**: the same divided by the domain's scripted optimal return
  (``optimal.json`` of the run, else :func:`eval.optimal.optimal_for_config`), so 1 is
  the optimum; groups of one env with different gammas compare on this scale.
* **absolute metric** (unless ``absolute=False``): per run, of the checkpoints on disk
  the one whose logged evaluation (the ``eval_return`` at its episode, or the latest
  before it) is highest (ties: the later one) is re-evaluated on ``absolute_factor`` x
  the run's ``eval_episodes`` fresh greedy episodes (:func:`eval.evaluate.evaluate_run`,
  its own seed stream); IQM and mean with CIs as above. Training keeps only the newest
  checkpoints (``keep_checkpoints``, 2 by default; ``macmujoco sweep --keep-checkpoints
  0`` keeps all): the best is picked among those on disk, and where one checkpoint
  exists (e.g. a finished run that kept one) the metric is that checkpoint's (the final
  policy's) re-evaluation. ``candidates`` in the JSON says how many there were.
* **sample-efficiency curve**: at every evaluation point (runs cut to the shortest) the
  IQM over runs of the normalised (else raw) evaluation return, each run's curve first
  smoothed by :func:`eval.plot.smooth` over ``smooth`` points, with its bootstrap band;
  one PNG per task (env, backend, grid size).
* **performance profile**: the fraction of runs whose normalised final score exceeds
  tau, against tau, with a bootstrap band; one PNG per task (groups without an optimum
  are left out).
* **probability of improvement** between every pair of groups of the same task:
  P(X > Y) = the probability that a run of X scores higher than a run of Y (ties count
  half; the Mann-Whitney U statistic over n_X n_Y), on the normalised final scores
  (raw scores where an optimum is missing), with a bootstrap CI resampling both groups.

Why not rliable: its last release (1.2.0) needs ``arch < 8``; arch 7.2 does not import
with pandas 3 (``TypeError`` in ``deprecate_kwarg``) and arch 8 breaks rliable's
bootstrap (``random_state=None`` refused), so the same estimators are computed here
with ``scipy.stats.bootstrap`` (percentile method, as rliable). Outputs: ``report.json``
(everything, per run too), ``report.md`` (short tables), ``curves_<task>.png``,
``profile_<task>.png``. Torch is imported only for the absolute metric.
"""

from __future__ import annotations

import csv
import itertools
import json
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from eval.optimal import optimal_for_config
from eval.plot import (
    RunCurve,
    domain_title,
    expand_runs,
    group_curves,
    open_metrics,
    read_run,
    run_optimal,
    smooth,
)

CONFIDENCE = 0.95


# ------------------------------------------------------------------ estimators
def iqm(x: Any, axis: int = -1) -> Any:
    """Interquartile mean: ``scipy.stats.trim_mean(x, 0.25)`` (cuts floor(n/4) per end)."""
    return stats.trim_mean(x, 0.25, axis=axis)


def _mean(x: Any, axis: int = -1) -> Any:
    return np.mean(x, axis=axis)


def probability_of_improvement(x: Any, y: Any, axis: int = -1) -> Any:
    """P(X > Y) + P(X = Y) / 2 over all pairs of a run of ``x`` and a run of ``y``."""
    x, y = np.moveaxis(np.asarray(x), axis, -1), np.moveaxis(np.asarray(y), axis, -1)
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def bootstrap_ci(samples: Sequence[np.ndarray], statistic: Callable[..., Any], *,
                 reps: int, seed: int, axis: int = -1) -> tuple[Any, Any, Any]:
    """(point estimate, low, high) of ``statistic`` with a 95 % percentile-bootstrap
    interval resampling each sample independently along ``axis`` (``scipy.stats.
    bootstrap``). With fewer than 2 values in a sample the interval is the point."""
    samples = [np.asarray(s, np.float64) for s in samples]
    point = statistic(*samples, axis=axis)
    if min(s.shape[axis] for s in samples) < 2:
        return point, point, point
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # degenerate (all-equal) resamples are fine here
        res = stats.bootstrap(samples, statistic, n_resamples=reps, axis=axis,
                              confidence_level=CONFIDENCE, method="percentile",
                              vectorized=True, paired=False, rng=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    # a constant sample has a degenerate interval: the point itself
    return point, np.where(np.isnan(lo), point, lo), np.where(np.isnan(hi), point, hi)


def _estimate(x: np.ndarray, reps: int, seed: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, fn in (("iqm", iqm), ("mean", _mean)):
        p, lo, hi = bootstrap_ci([x], fn, reps=reps, seed=seed)
        out[name] = {"point": float(p), "ci": [float(lo), float(hi)]}
    return out


# ------------------------------------------------------------------ the runs
@dataclass
class RunStats:
    """One run's part of the report."""

    run_dir: Path
    seed: int
    curve: RunCurve
    final: float
    n_final: int
    last_episode: int
    absolute: dict[str, Any] | None = None


@dataclass
class Group:
    """Runs of one configuration (all seeds)."""

    label: str
    config: dict[str, Any]
    runs: list[RunStats]
    optimal: float | None

    @property
    def task(self) -> str:
        c = self.config
        return f"{c.get('env')} {c.get('grid_size')}x{c.get('grid_size')} ({c.get('backend')})" \
            if c.get("grid_size") else f"{c.get('env')} ({c.get('backend')})"

    def scale(self) -> float:
        """Divisor of the normalised scores (the optimum, or 1 where there is none)."""
        return self.optimal if self.optimal else 1.0


def find_runs(patterns: Sequence[str | Path]) -> list[Path]:
    """The run directories named by ``patterns`` (paths, globs, sweep directories).

    Raises FileNotFoundError naming a pattern that matches no run directory (one
    holding a ``metrics.csv``), or when none is given."""
    if not patterns:
        raise FileNotFoundError("no run directories given")
    found: dict[Path, None] = {}
    for pat in patterns:
        try:
            for p in expand_runs([pat]):
                found.setdefault(p, None)
        except FileNotFoundError:
            raise FileNotFoundError(
                f"{str(pat)!r} holds no metrics.csv: not a run directory, and no run "
                "directories in it") from None
    return list(found)


def _final(curve: RunCurve, last: int) -> tuple[float, int]:
    n = min(last, len(curve.returns))
    return float(np.mean(curve.returns[-n:])), n


def _last_episode(run_dir: Path) -> int:
    with open_metrics(run_dir) as f:
        last = 0
        for row in csv.DictReader(f):
            last = int(row["episode"])
    return last


def _group_optimal(runs: list[RunStats], config: dict[str, Any]) -> float | None:
    for r in runs:
        v = run_optimal(r.run_dir)
        if v is not None:
            return float(v)
    try:
        v = optimal_for_config(config)
    except Exception:  # a config the env code cannot build: no optimum, not an error
        return None
    return None if v is None else float(v)


def load_groups(patterns: Sequence[str | Path], *, last: int = 10) -> list[Group]:
    """Read and group the runs (see the module docstring). Raises ValueError for a run
    without evaluation rows or ``last`` < 1."""
    if last < 1:
        raise ValueError(f"last={last} must be >= 1 (evaluations per run's final score)")
    curves = [read_run(p) for p in find_runs(patterns)]
    empty = [str(c.run_dir) for c in curves if len(c.returns) == 0]
    if empty:
        raise ValueError(f"runs without evaluation rows (eval_return) yet: {empty}")
    by_dir = {c.run_dir: c for c in curves}
    groups = []
    for g in group_curves(curves):
        runs = []
        for d in g.runs:
            c = by_dir[d]
            final, n = _final(c, last)
            runs.append(RunStats(d, int(c.config.get("seed", 0)), c, final, n,
                                 _last_episode(d)))
        runs.sort(key=lambda r: r.seed)
        groups.append(Group(g.label, g.config, runs, _group_optimal(runs, g.config)))
    groups.sort(key=lambda g: (g.task, g.label))
    return groups


# --------------------------------------------------------- absolute metric
def best_checkpoint(run_dir: str | Path, curve: RunCurve) -> tuple[Path, int, float, int] | None:
    """(path, episode, logged eval, number of candidates) of the checkpoint on disk with
    the highest logged evaluation (the eval at its episode, else the latest before it;
    ties: the later checkpoint), or None if no checkpoint has an evaluation before it."""
    from learners import checkpoint as ckpt  # torch

    best = None
    cands = 0
    for ep, path in ckpt.list_checkpoints(run_dir):
        before = np.nonzero(curve.episodes <= ep)[0]
        if len(before) == 0:
            continue
        cands += 1
        logged = float(curve.returns[before[-1]])
        if best is None or logged >= best[2]:
            best = (path, ep, logged)
    return None if best is None else (*best, cands)


def absolute_metric(run: RunStats, factor: int) -> dict[str, Any] | None:
    """Re-evaluate the run's best checkpoint on ``factor`` x ``eval_episodes`` episodes."""
    from eval.evaluate import evaluate_run  # torch

    found = best_checkpoint(run.run_dir, run.curve)
    if found is None:
        return None
    path, ep, logged, cands = found
    episodes = factor * int(run.curve.config.get("eval_episodes", 1))
    rep = evaluate_run(run.run_dir, episodes=episodes, checkpoint=path)
    return {"checkpoint": _shown(path), "episode": ep, "logged_eval": logged,
            "candidates": cands, "episodes": episodes, "value": rep.mean_discounted}


# ----------------------------------------------------------------- figures
def _shown(path: str | Path) -> str:
    """``path`` relative to the working directory where it is below it (report files
    committed with a repository then hold no machine's absolute paths)."""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower()


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _curve_data(g: Group, window: int, normalise: bool) -> tuple[np.ndarray, np.ndarray]:
    n = min(len(r.curve.returns) for r in g.runs)
    y = np.stack([smooth(r.curve.returns[:n], window) for r in g.runs])
    return g.runs[0].curve.episodes[:n], y / (g.scale() if normalise else 1.0)


def plot_curves(groups: Sequence[Group], path: Path, *, window: int, reps: int,
                seed: int) -> dict[str, Any]:
    """IQM-over-runs learning curves of one task's groups, with bootstrap bands."""
    plt = _plt()
    normalise = all(g.optimal for g in groups)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    data = {}
    for i, g in enumerate(groups):
        x, y = _curve_data(g, window, normalise)
        p, lo, hi = bootstrap_ci([y], iqm, reps=reps, seed=seed + i, axis=0)
        col = f"C{i}"
        ax.plot(x, p, color=col, lw=1.6, label=f"{g.label} ({len(g.runs)} runs)")
        ax.fill_between(x, lo, hi, color=col, alpha=0.25, lw=0)
        data[g.label] = {"episodes": x.tolist(), "iqm": np.asarray(p).tolist(),
                         "ci_low": np.asarray(lo).tolist(), "ci_high": np.asarray(hi).tolist()}
    if normalise:
        ax.axhline(1.0, color="black", ls="-.", lw=1.2, label="scripted optimum")
    ax.set_xlabel("training episode")
    ax.set_ylabel("IQM of " + ("normalised score (return / optimum)" if normalise
                               else "discounted return") + " over runs")
    ax.set_title(f"{groups[0].task}: IQM, {int(CONFIDENCE * 100)}% bootstrap CI "
                 f"(runs smoothed over {window} evals)", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return {"normalised": normalise, "smooth": window, "groups": data}


def plot_profiles(groups: Sequence[Group], path: Path, *, reps: int, seed: int) -> \
        dict[str, Any] | None:
    """Performance profiles (fraction of runs with normalised final score > tau)."""
    groups = [g for g in groups if g.optimal]
    if not groups:
        return None
    scores = {g.label: np.array([r.final for r in g.runs]) / g.scale() for g in groups}
    lo_t = min(0.0, min(s.min() for s in scores.values()))
    hi_t = max(1.0, max(s.max() for s in scores.values()))
    taus = np.linspace(lo_t, hi_t, 101)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    data = {"tau": taus.tolist(), "groups": {}}
    for i, (label, s) in enumerate(scores.items()):
        pts, los, his = [], [], []
        for tau in taus:
            p, lo, hi = bootstrap_ci([s], lambda x, axis=-1, t=tau: np.mean(x > t, axis=axis),
                                     reps=reps, seed=seed + i)
            pts.append(float(p))
            los.append(float(lo))
            his.append(float(hi))
        ax.step(taus, pts, where="post", color=f"C{i}", lw=1.6, label=f"{label} ({len(s)} runs)")
        ax.fill_between(taus, los, his, step="post", color=f"C{i}", alpha=0.2, lw=0)
        data["groups"][label] = {"fraction": pts, "ci_low": los, "ci_high": his}
    ax.axvline(1.0, color="black", ls="-.", lw=1.0)
    ax.set_xlabel("normalised final score tau (1 = scripted optimum)")
    ax.set_ylabel("fraction of runs with score > tau")
    ax.set_title(f"{groups[0].task}: performance profile, {int(CONFIDENCE * 100)}% "
                 "bootstrap CI", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return data


# ------------------------------------------------------------------ report
def report(patterns: Sequence[str | Path], out: str | Path, *, last: int = 10,
           reps: int = 2000, seed: int = 0, absolute: bool = True, absolute_factor: int = 10,
           smooth_window: int = 10, note: str | None = None) -> dict[str, Any]:
    """Write ``out/report.json``, ``out/report.md`` and the PNGs for the runs named by
    ``patterns``; returns the report dict (see the module docstring)."""
    if reps < 100:
        raise ValueError(f"reps={reps} must be >= 100 (bootstrap resamples)")
    if absolute_factor < 1 or smooth_window < 1:
        raise ValueError(f"absolute_factor={absolute_factor} and smooth={smooth_window} "
                         "must be >= 1")
    groups = load_groups(patterns, last=last)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if absolute:
        for g in groups:
            for r in g.runs:
                r.absolute = absolute_metric(r, absolute_factor)
    doc: dict[str, Any] = {
        "settings": {"last": last, "reps": reps, "seed": seed, "confidence": CONFIDENCE,
                     "bootstrap": "percentile, runs resampled within each group "
                                  "(scipy.stats.bootstrap)",
                     "absolute_factor": absolute_factor if absolute else None,
                     "smooth": smooth_window},
        "note": note, "groups": [], "probability_of_improvement": [], "figures": {}}
    for k, g in enumerate(groups):
        finals = np.array([r.final for r in g.runs])
        entry: dict[str, Any] = {
            "label": g.label, "task": g.task, "env": g.config.get("env"),
            "backend": g.config.get("backend"), "grid_size": g.config.get("grid_size"),
            "algo": g.config.get("algo"), "gamma": g.config.get("gamma"),
            "episodes_budget": g.config.get("episodes"), "optimal": g.optimal,
            "n_runs": len(g.runs), "title": domain_title(g.config),
            "final": _estimate(finals, reps, seed + 100 * k),
            "final_normalised": (_estimate(finals / g.scale(), reps, seed + 100 * k)
                                 if g.optimal else None),
            "runs": [{"run_dir": _shown(r.run_dir), "seed": r.seed, "final": r.final,
                      "final_evals": r.n_final, "last_episode": r.last_episode,
                      "absolute": r.absolute} for r in g.runs],
        }
        values = [r.absolute["value"] for r in g.runs if r.absolute]
        entry["absolute"] = None
        if values:
            entry["absolute"] = {**_estimate(np.array(values), reps, seed + 100 * k + 1),
                                 "n_runs": len(values)}
        doc["groups"].append(entry)
    by_task: dict[str, list[int]] = {}
    for k, g in enumerate(groups):
        by_task.setdefault(g.task, []).append(k)
    for task, idx in by_task.items():
        tg = [groups[k] for k in idx]
        slug = _slug(task)
        curves = plot_curves(tg, out / f"curves_{slug}.png", window=smooth_window, reps=reps,
                             seed=seed)
        prof = plot_profiles(tg, out / f"profile_{slug}.png", reps=max(100, reps // 4),
                             seed=seed)
        doc["figures"][task] = {"curves": f"curves_{slug}.png", "curve_data": curves,
                                "profile": f"profile_{slug}.png" if prof else None,
                                "profile_data": prof}
        for a, b in itertools.combinations(tg, 2):
            norm = bool(a.optimal and b.optimal)
            xa = np.array([r.final for r in a.runs]) / (a.scale() if norm else 1.0)
            xb = np.array([r.final for r in b.runs]) / (b.scale() if norm else 1.0)
            for x, y, lx, ly in ((xa, xb, a.label, b.label), (xb, xa, b.label, a.label)):
                p, lo, hi = bootstrap_ci([x, y], probability_of_improvement, reps=reps,
                                         seed=seed)
                doc["probability_of_improvement"].append(
                    {"task": task, "x": lx, "y": ly, "normalised": norm, "point": float(p),
                     "ci": [float(lo), float(hi)]})
    (out / "report.json").write_text(json.dumps(doc, indent=2) + "\n")
    (out / "report.md").write_text(markdown(doc))
    return doc


def _fmt(e: dict[str, Any] | None, key: str, digits: int = 2) -> str:
    if not e:
        return "n/a"
    v = e[key]
    return f"{v['point']:.{digits}f} [{v['ci'][0]:.{digits}f}, {v['ci'][1]:.{digits}f}]"


def markdown(doc: dict[str, Any]) -> str:
    """The short markdown summary of a report dict."""
    s = doc["settings"]
    lines = ["# Report", ""]
    if doc.get("note"):
        lines += [doc["note"], ""]
    lines += [
        f"Final score of a run: the mean of its last {s['last']} greedy evaluations "
        "(discounted return). Over runs: IQM (mean of the middle 50%) and mean, "
        f"[{int(s['confidence'] * 100)}% percentile-bootstrap CI, {s['reps']} resamples]. "
        "Normalised: divided by the scripted optimum (1 = optimal)."
        + (f" Absolute: the best logged checkpoint on disk re-evaluated on "
           f"{s['absolute_factor']} x eval_episodes episodes." if s["absolute_factor"] else ""),
        "",
        "| group | task | runs | episodes (budget) | optimum | final IQM | final mean | "
        "normalised IQM | absolute IQM |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for g in doc["groups"]:
        eps = sorted({r["last_episode"] for r in g["runs"]})
        trained = str(eps[0]) if len(eps) == 1 else f"{eps[0]}-{eps[-1]}"
        opt = "n/a" if g["optimal"] is None else f"{g['optimal']:.2f}"
        lines.append(f"| {g['label']} | {g['task']} | {g['n_runs']} | {trained} "
                     f"({g['episodes_budget']}) | {opt} | {_fmt(g['final'], 'iqm')} | "
                     f"{_fmt(g['final'], 'mean')} | {_fmt(g['final_normalised'], 'iqm', 3)} | "
                     f"{_fmt(g['absolute'], 'iqm')} |")
    if doc["probability_of_improvement"]:
        lines += ["", "Probability of improvement P(X > Y) on the final scores "
                  "(normalised where both have an optimum):", "",
                  "| task | X | Y | P(X > Y) |", "|---|---|---|---|"]
        for p in doc["probability_of_improvement"]:
            lines.append(f"| {p['task']} | {p['x']} | {p['y']} | {p['point']:.2f} "
                         f"[{p['ci'][0]:.2f}, {p['ci'][1]:.2f}] |")
    figs = [f for t in doc["figures"].values() for f in (t["curves"], t["profile"]) if f]
    if figs:
        lines += ["", "Figures: " + ", ".join(f"`{f}`" for f in figs), ""]
        lines += [f"![{f}]({f})" for f in figs]
    return "\n".join(lines) + "\n"


__all__ = ["Group", "best_checkpoint", "bootstrap_ci", "find_runs", "iqm",
           "load_groups", "markdown", "probability_of_improvement", "report"]
