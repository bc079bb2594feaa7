"""The paper's claims at the paper's protocol: ``python -m eval.reproduce``.

Every claim of the experiments section of Xiao, Hoffman & Amato (CoRL 2019) is a
:class:`Claim` over named :class:`Experiment` s (a preset, the overrides that make the
setting, the protocol's seeds). The command has two halves:

* **training** (``--claims C2,C3 --seeds 0-39 --launcher batch``): every experiment of
  the claims is swept (:func:`learners.sweep.sweep`, seed batches on the abstract
  backends) into ``--out DIR/<experiment>/seed_<s>``, ``--seeds-per-process`` seeds at a
  time; re-running continues (finished runs are skipped, cut ones resume from their
  checkpoints). As each group of seeds finishes, its runs' ``metrics.csv`` (gzipped),
  ``config.yaml`` and ``optimal.json`` (never a checkpoint) are copied to
  ``--archive DIR/<experiment>/seed_<s>`` (default ``docs/results/paper/runs``), with
  the evaluations a claim needs of the final networks (``derived.json``: the Warehouse
  policy at 0.8 m/tick, grid-trained policies run in physics), so that a reproduction
  spread over sessions loses nothing that finished;
* **the report** (always, after training; alone with ``--from-runs DIR``): per claim the
  report of ``macmujoco report`` over its experiments (IQM and mean with 95 % bootstrap
  intervals, probability of improvement, curves), the curves drawn as the paper draws
  them (mean over seeds with a standard-error band, 10-neighbour smoothing, the scripted
  optimum dash-dot: ``paper_<task>.png``), and a verdict with the numbers behind it;
  then ``--report-dir/README.md`` (default ``docs/results/paper``): one row per claim.
  From committed runs it takes well under a minute (no training, no checkpoint).

Per run the measures are: *final* = the mean of its last 10 greedy evaluations
(discounted return); *first hit* = the first evaluation at or above 95 % of the scripted
optimum; *held* = the fraction of the evaluations after the first hit that are at or
above it (a policy that finds the optimum and loses it scores low); for runs with
``eval_reset_state`` the same on ``eval_return_reset`` (the state reset at every
decision). A claim with an experiment that has no finished run is *pending*.
"""

from __future__ import annotations

import argparse
import gzip
import json
import platform
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from learners.config import Config

#: the fraction of the optimum that counts as reaching it.
HIT = 0.95
#: evaluations averaged into a run's final score.
LAST = 10
#: bootstrap resamples of the intervals.
REPS = 2000
DEFAULT_OUT = Path("runs/paper")
DEFAULT_ARCHIVE = Path("docs/results/paper/runs")
DEFAULT_REPORT = Path("docs/results/paper")
VERDICTS = ("holds", "partly", "does not hold", "pending")


# ------------------------------------------------------------------ experiments
@dataclass(frozen=True)
class Experiment:
    """One setting trained over seeds: ``preset`` with ``overrides`` (``key=value``).

    ``seeds``: the protocol's seed count (the paper's 40 on the abstract backends);
    ``cut``: why a smaller count or budget is used where it is (said in the report);
    ``derived``: evaluations of each finished run's final networks (see :data:`DERIVED`).
    """

    name: str
    label: str
    preset: str
    overrides: tuple[str, ...] = ()
    seeds: int = 40
    cut: str = ""
    derived: tuple[str, ...] = ()

    def config(self, seed: int = 0) -> Config:
        return Config.from_yaml(self.preset, [*self.overrides, f"seed={seed}"])


def _bp(n: int) -> tuple[str, ...]:
    return (f"grid_size={n}",)


def _cen_bp(n: int) -> tuple[str, ...]:
    # DOMAINS.md: Cen 32-neuron MLPs and H = 64 below 10x10, 64-neuron MLPs above
    return (f"grid_size={n}", *(("mlp_sizes=[64,64]",) if n > 10 else ()))


SIZES = (4, 6, 8, 10, 20, 30)
AUTHORS = ("next_state_from_zero", "undiscounted_macro_reward", "drop_unfinished",
           "xavier_init")
PHYSICS_CUT = "physics: the budget of the physics preset, 5 seeds (the brief's minimum)"

_EXPERIMENTS: list[Experiment] = [
    # C1 Capture Target, macro against primitive
    *(Experiment(f"ct{n}_macro", "Dec-HDDRQN (MA)", "capturetarget_dec", (f"grid_size={n}",))
      for n in (4, 10)),
    *(Experiment(f"ct{n}_primitive", "Dec-HDRQN (PA)", "capturetarget_dec",
                 (f"grid_size={n}", "algo=dec-hdrqn")) for n in (4, 10)),
    # C2 Box Pushing, macro against primitive
    *(Experiment(f"bp{n}_primitive", "Dec-HDRQN (PA)", "boxpushing_primitive", _bp(n))
      for n in (10, 30)),
    # C3 / C4 Box Pushing, Cen conditional / unconditional / Dec
    *(Experiment(f"bp{n}_dec", "Dec-HDDRQN (MA)", "boxpushing_dec", _bp(n)) for n in SIZES),
    *(Experiment(f"bp{n}_cen", "Cen-DDRQN (cond.)", "boxpushing_cen", _cen_bp(n),
                 derived=("mujoco",) if n == 6 else ()) for n in SIZES),
    *(Experiment(f"bp{n}_cen_uncond", "Cen-DDRQN (uncond.)", "boxpushing_cen",
                 (*_cen_bp(n), "algo=cen-ddrqn-uncond")) for n in SIZES),
    # beside C2: the hysteresis that makes the joint push found, the authors' own rules
    Experiment("bp10_dec_h01", "Dec-HDDRQN (MA), hysteresis 0.1 -> 0.2", "boxpushing_dec",
               ("hysteresis_start=0.1", "hysteresis_end=0.2")),
    Experiment("bp10_dec_authors", "authors'-code Dec-HDDRQN", "boxpushing_dec_authors",
               ("episodes=8000",), seeds=10,
               cut="the anchor's protocol: 10 seeds x 8000 episodes (as measured with the "
                   "authors' code)"),
    *(Experiment(f"bp10_dec_authors_minus_{r}", f"authors'-code, without {r}",
                 "boxpushing_dec_authors",
                 ("episodes=8000", f"authors_rules=[{','.join(x for x in AUTHORS if x != r)}]"),
                 seeds=10, cut="ablation of the anchor: 10 seeds x 8000 episodes")
      for r in AUTHORS),
    Experiment("bp10_dec_authors_minus_reference_acting",
               "authors'-code, exploring with the state carried", "boxpushing_dec_authors",
               ("episodes=8000", "trace_state=zero"), seeds=10,
               cut="ablation of the anchor: 10 seeds x 8000 episodes"),
    # C5 / C6 Warehouse
    Experiment("wh_cen", "Cen-DDRQN (cond.)", "warehouse_cen", derived=("speed_0.8", "mujoco")),
    Experiment("wh_dec", "Dec-HDDRQN (MA)", "warehouse_dec"),
    # physics
    Experiment("ct10_mujoco_macro", "Dec-HDDRQN (MA)", "capturetarget_dec",
               ("backend=mujoco", "episodes=2000"), seeds=5, cut=PHYSICS_CUT + ", 2000 episodes"),
    Experiment("ct10_mujoco_primitive", "Dec-HDRQN (PA)", "capturetarget_dec",
               ("backend=mujoco", "episodes=2000", "algo=dec-hdrqn"), seeds=5,
               cut=PHYSICS_CUT + ", 2000 episodes"),
    *(Experiment(f"bp{n}_mujoco_{kind}", label, preset, (f"grid_size={n}", *extra), seeds=5,
                 cut=PHYSICS_CUT)
      for n in (6, 8)
      for kind, label, preset, extra in (
          ("cen", "Cen-DDRQN (cond.)", "boxpushing6_mujoco_cen", ()),
          ("cen_uncond", "Cen-DDRQN (uncond.)", "boxpushing6_mujoco_cen",
           ("algo=cen-ddrqn-uncond",)),
          ("dec", "Dec-HDDRQN (MA)", "boxpushing6_mujoco_dec", ()))),
    Experiment("wh_mujoco_cen", "Cen-DDRQN (cond.)", "warehouse_mujoco_cen", seeds=3,
               derived=("speed_0.8",),
               cut="physics: 3 seeds (one seed takes over 30 minutes), the preset's 1600 "
                   "episodes"),
    Experiment("wh_mujoco_dec", "Dec-HDDRQN (MA)", "warehouse_mujoco_dec", seeds=3,
               cut="physics: 3 seeds (one seed takes over 30 minutes), the preset's 1200 "
                   "episodes"),
]
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in _EXPERIMENTS}

#: evaluations of a finished run's final networks written to ``derived.json``:
#: name -> (evaluate_run keyword arguments, greedy episodes).
DERIVED: dict[str, tuple[dict[str, Any], int]] = {
    "speed_0.8": ({"env_options": {"turtlebot_speed": 0.8}}, 10),
    "mujoco": ({"backend": "mujoco"}, 10),
}


# ------------------------------------------------------------------ the runs
@dataclass
class Run:
    """One archived run: its evaluation points and what was derived from it."""

    seed: int
    config: dict[str, Any]
    episodes: np.ndarray
    carried: np.ndarray
    reset: np.ndarray | None
    wall_time: float
    optimal: float | None
    derived: dict[str, Any] = field(default_factory=dict)

    def final(self, reset: bool = False) -> float:
        y = self.reset if reset else self.carried
        return float(np.mean(y[-LAST:]))

    def first_hit(self, reset: bool = False) -> int | None:
        """The first evaluated episode at or above HIT x optimum (None: never)."""
        y = self.reset if reset else self.carried
        if not self.optimal or y is None:
            return None
        idx = np.flatnonzero(y >= HIT * self.optimal)
        return int(self.episodes[idx[0]]) if len(idx) else None

    def held(self, reset: bool = False) -> float | None:
        """Of the evaluations after the first hit, the fraction at or above it."""
        y = self.reset if reset else self.carried
        if not self.optimal or y is None:
            return None
        idx = np.flatnonzero(y >= HIT * self.optimal)
        if not len(idx):
            return None
        after = y[idx[0] + 1:]
        return float(np.mean(after >= HIT * self.optimal)) if len(after) else 1.0


def read_archived(run_dir: Path) -> Run:
    """An archived run directory (``metrics.csv.gz``, ``config.yaml``, ``optimal.json``,
    optionally ``derived.json``)."""
    import csv

    import yaml

    from eval.plot import open_metrics
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    eps, car, res, wall = [], [], [], 0.0
    with open_metrics(run_dir) as f:
        for row in csv.DictReader(f):
            wall = float(row["wall_time"])
            if row.get("eval_return"):
                eps.append(int(row["episode"]))
                car.append(float(row["eval_return"]))
                if row.get("eval_return_reset"):
                    res.append(float(row["eval_return_reset"]))
    opt = None
    if (run_dir / "optimal.json").is_file():
        opt = json.loads((run_dir / "optimal.json").read_text()).get("discounted")
    derived = {}
    if (run_dir / "derived.json").is_file():
        derived = json.loads((run_dir / "derived.json").read_text())
    return Run(int(config["seed"]), config, np.asarray(eps), np.asarray(car),
               np.asarray(res) if res else None, wall, opt, derived)


def load_runs(archive: Path, name: str) -> list[Run]:
    """The finished runs of experiment ``name`` in ``archive`` (by seed)."""
    d = archive / name
    runs = [read_archived(p) for p in sorted(d.glob("seed_*"))
            if (p / "config.yaml").is_file() and (p / "metrics.csv.gz").is_file()]
    return sorted(runs, key=lambda r: r.seed)


def finished(run_dir: Path, episodes: int) -> bool:
    from learners import checkpoint as ckpt
    lst = ckpt.list_checkpoints(run_dir)
    return bool(lst) and lst[-1][0] >= episodes


def archive_runs(exp: Experiment, out: Path, archive: Path) -> list[Path]:
    """Copy the finished runs of ``exp`` from ``out`` to ``archive`` (metrics, config,
    optimum; never a checkpoint), first computing its derived evaluations (and the
    optimum where the run's end-of-run output did not write it); returns the archived
    run directories that are new."""
    new = []
    budget = exp.config().episodes
    for run_dir in sorted((out / exp.name).glob("seed_*")):
        if not finished(run_dir, budget):
            continue
        dest = archive / exp.name / run_dir.name
        if (dest / "metrics.csv.gz").is_file() and all(
                k in _derived_of(dest) for k in exp.derived):
            continue
        if not (run_dir / "optimal.json").is_file():   # its end-of-run output missing
            from eval.optimal import write_optimal
            write_optimal(Config.from_yaml(run_dir / "config.yaml"), run_dir)
        if exp.derived:
            _write_derived(run_dir, exp.derived)
        dest.mkdir(parents=True, exist_ok=True)
        for name in ("config.yaml", "optimal.json", "derived.json"):
            if (run_dir / name).is_file():
                shutil.copy2(run_dir / name, dest / name)
        # metrics gzipped (a fifth of the size; eval.plot and macmujoco report read it);
        # mtime 0 so that the same run archives to the same bytes
        with open(run_dir / "metrics.csv", "rb") as f, open(dest / "metrics.csv.gz", "wb") as g, \
                gzip.GzipFile(filename="metrics.csv", mode="wb", fileobj=g, mtime=0) as z:
            shutil.copyfileobj(f, z)
        if not (dest / "machine.json").is_file():   # where it trained (archived at its end)
            (dest / "machine.json").write_text(json.dumps(machine()) + "\n")
        new.append(dest)
    return new


def _derived_of(run_dir: Path) -> dict[str, Any]:
    p = run_dir / "derived.json"
    return json.loads(p.read_text()) if p.is_file() else {}


def _write_derived(run_dir: Path, names: Sequence[str]) -> None:
    from eval.evaluate import evaluate_run
    from eval.optimal import optimal_for_config
    got = _derived_of(run_dir)
    for name in names:
        if name in got:
            continue
        kw, episodes = DERIVED[name]
        rep = evaluate_run(run_dir, episodes=episodes, **kw)
        cfg = Config.from_yaml(run_dir / "config.yaml")
        there = cfg.replace(backend=kw.get("backend", cfg.backend),
                            env_options={**cfg.env_options, **kw.get("env_options", {})})
        got[name] = {"mean_discounted": rep.mean_discounted, "discounted": rep.discounted,
                     "returns": rep.returns, "ticks": rep.ticks,
                     "terminated": rep.terminated, "optimal": optimal_for_config(there),
                     "episodes": episodes}
    (run_dir / "derived.json").write_text(json.dumps(got, indent=1) + "\n")


# ------------------------------------------------------------------ statistics
def estimate(x: Sequence[float], seed: int = 0) -> dict[str, Any] | None:
    """IQM and mean with 95 % bootstrap intervals (None for no values)."""
    from eval.report import _estimate
    x = np.asarray([v for v in x if v is not None], np.float64)
    return _estimate(x, REPS, seed) if len(x) else None


def p_improve(x: Sequence[float], y: Sequence[float], seed: int = 0) -> dict[str, Any]:
    """P(a run of X scores above a run of Y), with its bootstrap interval."""
    from eval.report import bootstrap_ci, probability_of_improvement
    p, lo, hi = bootstrap_ci([np.asarray(x, float), np.asarray(y, float)],
                             probability_of_improvement, reps=REPS, seed=seed)
    return {"point": float(p), "ci": [float(lo), float(hi)]}


def fmt(e: dict[str, Any] | None, key: str = "iqm", digits: int = 2) -> str:
    if not e:
        return "n/a"
    v = e[key] if key in e else e
    return f"{v['point']:.{digits}f} [{v['ci'][0]:.{digits}f}, {v['ci'][1]:.{digits}f}]"


def summary(runs: list[Run], reset: bool = False) -> dict[str, Any]:
    """The per-experiment figures a verdict reads (see the module docstring)."""
    opt = runs[0].optimal
    finals = [r.final(reset) for r in runs]
    hits = [r.first_hit(reset) for r in runs]
    held = [r.held(reset) for r in runs]
    reached = [h for h in hits if h is not None]
    return {
        "n": len(runs), "seeds": [r.seed for r in runs], "optimal": opt,
        "episodes": int(runs[0].episodes[-1]) if len(runs[0].episodes) else 0,
        "final": estimate(finals),
        "final_normalised": estimate([f / opt for f in finals]) if opt else None,
        "finals": finals, "first_hit": hits, "reached": len(reached),
        "median_first_hit": float(np.median(reached)) if reached else None,
        "held": [h for h in held if h is not None],
        "held_median": float(np.median([h for h in held if h is not None]))
        if reached else None,
        "wall_time_s": float(np.median([r.wall_time for r in runs])),
    }


def mean_curve_hit(runs: list[Run], level: float, window: int = 10) -> int | None:
    """The first episode at which the paper's curve (the mean over seeds, smoothed over
    ``window`` neighbours) reaches ``level`` (None: never)."""
    from eval.plot import smooth
    n = min(len(r.carried) for r in runs)
    y = smooth(np.mean([r.carried[:n] for r in runs], axis=0), window)
    idx = np.flatnonzero(y >= level)
    return int(runs[0].episodes[idx[0]]) if len(idx) else None


# ------------------------------------------------------------------ the claims
@dataclass
class Verdict:
    verdict: str
    ours: str
    numbers: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: its statement, the paper's figure, its experiments and the
    rule that turns their runs into a verdict."""

    id: str
    title: str
    statement: str
    paper: str
    experiments: tuple[str, ...]
    judge: Callable[[dict[str, list[Run]]], Verdict]


def _s(runs: list[Run], reset: bool = False) -> dict[str, Any]:
    return summary(runs, reset)


def judge_c1(data: dict[str, list[Run]], sizes: Sequence[str] = ("ct4", "ct10")) -> Verdict:
    """Per size: X = the primitive learner's final mean (what it converges to); the
    episode at which each learner's mean curve first reaches 0.95 X; holds where the
    macro learner gets there in at most half the primitive's episodes."""
    parts, nums, ok = [], {}, []
    for sz in sizes:
        mac, prim = data[f"{sz}_macro"], data[f"{sz}_primitive"]
        x = float(np.mean([r.final() for r in prim]))
        em, ep = mean_curve_hit(mac, 0.95 * x), mean_curve_hit(prim, 0.95 * x)
        fast = em is not None and (ep is None or em <= 0.5 * ep)
        ok.append(fast)
        sm, sp = _s(mac), _s(prim)
        nums[sz] = {"primitive_final_mean": x, "macro_episode": em, "primitive_episode": ep,
                    "macro": sm, "primitive": sp,
                    "p_macro_gt_primitive": p_improve(sm["finals"], sp["finals"])}
        parts.append(f"{sz}: primitive converges to {x:.3f}; mean curve at 95% of it: macro "
                     f"episode {em}, primitive {ep}; final IQM macro {fmt(sm['final'])}, "
                     f"primitive {fmt(sp['final'])} ({sm['n']}/{sp['n']} seeds)")
    return Verdict(_all_some(ok), "; ".join(parts), nums)


def _all_some(ok: Sequence[bool]) -> str:
    return "holds" if all(ok) else "partly" if any(ok) else "does not hold"


def judge_c2(data: dict[str, list[Run]]) -> Verdict:
    """Per size: the macro learner near-optimal (final normalised IQM >= 0.9) and the
    primitive one on the small boxes (final normalised IQM below 0.5)."""
    parts, nums, ok = [], {}, []
    for n in (10, 30):
        m, p = _s(data[f"bp{n}_dec"]), _s(data[f"bp{n}_primitive"])
        near = m["final_normalised"]["iqm"]["point"] >= 0.9
        small = p["final_normalised"]["iqm"]["point"] < 0.5
        ok.append(near and small)
        nums[f"bp{n}"] = {"macro": m, "primitive": p}
        parts.append(f"{n}x{n}: macro final normalised IQM {fmt(m['final_normalised'], 'iqm', 3)} "
                     f"({m['reached']}/{m['n']} seeds reach 95%, held median "
                     f"{_pct(m['held_median'])}), primitive "
                     f"{fmt(p['final_normalised'], 'iqm', 3)} ({p['n']} seeds)")
    return Verdict(_all_some(ok), "; ".join(parts), nums)


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.0f}%"


def judge_c3(data: dict[str, list[Run]]) -> Verdict:
    """P(conditional > unconditional) on the final scores per size: as good at 4x4 (the
    interval reaches 0.5 or above), better at the largest grid (interval above 0.5)."""
    parts, nums = [], {}
    for n in SIZES:
        c, u = _s(data[f"bp{n}_cen"]), _s(data[f"bp{n}_cen_uncond"])
        p = p_improve(c["finals"], u["finals"])
        nums[f"bp{n}"] = {"cond": c, "uncond": u, "p_cond_gt_uncond": p}
        parts.append(f"{n}x{n}: P(cond > uncond) {fmt(p)}")
    small = nums["bp4"]["p_cond_gt_uncond"]["ci"][1] >= 0.5
    large = nums["bp30"]["p_cond_gt_uncond"]["ci"][0] > 0.5
    return Verdict(_all_some([small, large]), "; ".join(parts), nums)


def judge_c4(data: dict[str, list[Run]]) -> Verdict:
    """Per size: Cen (conditional) final normalised IQM >= 0.95, and its mean curve at
    95 % of the optimum before Dec's (or Dec's never)."""
    parts, nums, ok = [], {}, []
    for n in SIZES:
        cen, dec = data[f"bp{n}_cen"], data[f"bp{n}_dec"]
        c, d = _s(cen), _s(dec)
        opt = c["optimal"]
        ec, ed = mean_curve_hit(cen, HIT * opt), mean_curve_hit(dec, HIT * dec[0].optimal)
        good = c["final_normalised"]["iqm"]["point"] >= HIT and ec is not None and \
            (ed is None or ec < ed)
        ok.append(good)
        nums[f"bp{n}"] = {"cen": c, "dec": d, "cen_episode": ec, "dec_episode": ed}
        parts.append(f"{n}x{n}: Cen {fmt(c['final_normalised'], 'iqm', 3)} (curve at 95% by "
                     f"{ec}), Dec {fmt(d['final_normalised'], 'iqm', 3)} (by {ed})")
    return Verdict(_all_some(ok), "; ".join(parts), nums)


def judge_warehouse(data: dict[str, list[Run]], cen: str = "wh_cen", dec: str = "wh_dec"
                    ) -> Verdict:
    """Cen above Dec (P(Cen > Dec) interval above 0.5) and near the optimum (final
    normalised IQM >= 0.9)."""
    c, d = _s(data[cen]), _s(data[dec])
    p = p_improve(c["finals"], d["finals"])
    better, near = p["ci"][0] > 0.5, c["final_normalised"]["iqm"]["point"] >= 0.9
    return Verdict(_all_some([better, near]),
                   f"P(Cen > Dec) {fmt(p)}; Cen final normalised IQM "
                   f"{fmt(c['final_normalised'], 'iqm', 3)} ({c['n']} seeds), Dec "
                   f"{fmt(d['final_normalised'], 'iqm', 3)} ({d['n']} seeds)",
                   {"cen": c, "dec": d, "p_cen_gt_dec": p})


def judge_speed(data: dict[str, list[Run]], name: str = "wh_cen") -> Verdict:
    """The Cen policies trained at 0.6 run at 0.8: normalised by the 0.8 optimum, IQM
    >= 0.9 holds; the episode length at both speeds says how the behaviour changed."""
    runs = [r for r in data[name] if "speed_0.8" in r.derived]
    if not runs:
        return Verdict("pending", "no finished run has its 0.8 m/tick evaluation yet")
    at = [r.derived["speed_0.8"] for r in runs]
    norm = [a["mean_discounted"] / a["optimal"] for a in at]
    ticks = [float(np.mean(a["ticks"])) for a in at]
    e = estimate(norm)
    return Verdict("holds" if e["iqm"]["point"] >= 0.9 else "does not hold",
                   f"at 0.8 m/tick: normalised IQM {fmt(e, 'iqm', 3)} of the 0.8 optimum "
                   f"({len(runs)} seeds), {np.mean(ticks):.1f} ticks per episode",
                   {"normalised": e, "ticks": ticks})


def judge_transfer(data: dict[str, list[Run]]) -> Verdict:
    """Grid-trained final policies run in physics: the return kept, normalised by each
    backend's scripted optimum (kept where the physics IQM is >= 0.9 of the grid's)."""
    parts, nums, ok = [], {}, []
    for name in ("bp6_cen", "wh_cen"):
        runs = [r for r in data[name] if "mujoco" in r.derived]
        if not runs:
            continue
        grid = [r.final() / r.optimal for r in runs]
        phys = [r.derived["mujoco"]["mean_discounted"] / r.derived["mujoco"]["optimal"]
                for r in runs]
        eg, ep = estimate(grid), estimate(phys)
        ok.append(ep["iqm"]["point"] >= 0.9 * eg["iqm"]["point"])
        nums[name] = {"grid": eg, "physics": ep}
        parts.append(f"{name}: grid {fmt(eg, 'iqm', 3)}, physics {fmt(ep, 'iqm', 3)} "
                     f"({len(runs)} seeds)")
    if not parts:
        return Verdict("pending", "no finished run has its physics evaluation yet")
    return Verdict(_all_some(ok), "; ".join(parts), nums)


def judge_anchor(data: dict[str, list[Run]]) -> Verdict:
    """The authors'-code learner: the final reset-state evaluation at 95 % of the
    optimum on most seeds, the carried-state one on few; then each ablation's count."""
    runs = data["bp10_dec_authors"]
    opt = runs[0].optimal
    reset_ok = sum(r.reset[-1] >= HIT * opt for r in runs)
    carried_ok = sum(r.carried[-1] >= HIT * opt for r in runs)
    n = len(runs)
    holds = reset_ok > n / 2 and carried_ok <= n / 2
    s, sr = _s(runs), _s(runs, reset=True)
    nums = {"reset_final_at_95": reset_ok, "carried_final_at_95": carried_ok, "n": n,
            "carried": s, "reset": sr, "ablations": {}}
    parts = [f"final networks at 95% of the optimum: reset state {reset_ok}/{n}, carried "
             f"state {carried_ok}/{n}; reset-state final IQM {fmt(sr['final'])}, first hit on "
             f"{sr['reached']}/{n} (median episode {sr['median_first_hit']}), held median "
             f"{_pct(sr['held_median'])}"]
    for name in sorted(data):
        if not name.startswith("bp10_dec_authors_minus") or not data[name]:
            continue
        ab = data[name]
        k = sum(r.reset[-1] >= HIT * opt for r in ab)
        nums["ablations"][name] = {"reset_final_at_95": k, "n": len(ab),
                                   "reset": _s(ab, reset=True)}
        parts.append(f"{name.removeprefix('bp10_dec_authors_minus_')}: {k}/{len(ab)}")
    return Verdict("holds" if holds else "does not hold", "; ".join(parts), nums)


CLAIMS: dict[str, Claim] = {c.id: c for c in [
    Claim("C1", "Capture Target: macro-actions learn faster",
          "Dec-HDDRQN with macro-actions reaches the return the primitive Dec-HDRQN "
          "converges to in far fewer episodes (4x4 and 10x10).",
          "Fig. 4a (sec. 5.1)",
          ("ct4_macro", "ct4_primitive", "ct10_macro", "ct10_primitive"), judge_c1),
    Claim("C2", "Box Pushing: macro near-optimal, primitive on the small boxes",
          "On 10x10 and 30x30 the macro-action learner is near-optimal (both robots push "
          "the big box); the primitive learner settles on the small boxes.",
          "Fig. 4b (sec. 5.1)",
          ("bp10_dec", "bp10_primitive", "bp30_dec", "bp30_primitive"), judge_c2),
    Claim("C3", "Conditional target prediction",
          "Cen-DDRQN with the conditional target is as good as the unconditional one at "
          "4x4 and better as the grid grows (30x30).", "Fig. 5 (sec. 5.2)",
          tuple(f"bp{n}_{k}" for n in SIZES for k in ("cen", "cen_uncond")), judge_c3),
    Claim("C4", "Centralised reaches the optimum, faster than decentralised",
          "Cen-DDRQN (conditional) reaches the optimum on every grid size, faster than "
          "Dec-HDDRQN.", "Fig. 6 (sec. 5.2)",
          tuple(f"bp{n}_{k}" for n in SIZES for k in ("cen", "dec")), judge_c4),
    Claim("C5", "Warehouse: centralised above decentralised, near the optimum",
          "Cen-DDRQN outperforms Dec-HDDRQN and converges near the optimum.",
          "Fig. 7 (sec. 5.3)", ("wh_cen", "wh_dec"), judge_warehouse),
    Claim("C6", "Warehouse: a faster TurtleBot without retraining",
          "The Cen policy trained at 0.6 m/tick, run at 0.8 m/tick, delivers all tools "
          "near the 0.8 optimum.", "Fig. 9 (sec. 5.3)", ("wh_cen",), judge_speed),
    Claim("A", "The authors' code explains the paper's Dec curve",
          "(The reproduction's anchor, not a claim of the paper.) The authors'-code "
          "learner's final networks are optimal when the state is reset at every decision "
          "and not when it is carried; the ablations say which rules that needs.",
          "issue anchor: MacDeepMARL, 3 seeds",
          ("bp10_dec_authors", *(f"bp10_dec_authors_minus_{r}" for r in AUTHORS),
           "bp10_dec_authors_minus_reference_acting"), judge_anchor),
    Claim("P1", "Physics: Capture Target macro against primitive",
          "C1 on the MuJoCo Capture Target 10x10.", "(not in the paper)",
          ("ct10_mujoco_macro", "ct10_mujoco_primitive"),
          lambda d: judge_c1({k.replace("_mujoco", ""): v for k, v in d.items()},
                             sizes=("ct10",))),
    Claim("P2", "Physics: Box Pushing Cen and Dec",
          "C3-C4 on MuJoCo Box Pushing 6x6 and 8x8.", "(not in the paper)",
          tuple(f"bp{n}_mujoco_{k}" for n in (6, 8) for k in ("cen", "cen_uncond", "dec")),
          lambda d: _physics_bp(d)),
    Claim("P3", "Physics: Warehouse", "C5-C6 on the MuJoCo Warehouse.", "(not in the paper)",
          ("wh_mujoco_cen", "wh_mujoco_dec"),
          lambda d: _merge(judge_warehouse(d, "wh_mujoco_cen", "wh_mujoco_dec"),
                           judge_speed(d, "wh_mujoco_cen"))),
    Claim("P4", "Grid-trained policies in physics",
          "Policies trained on the reference dynamics keep their return in MuJoCo.",
          "(not in the paper)", ("bp6_cen", "wh_cen"), judge_transfer),
]}


def _physics_bp(data: dict[str, list[Run]]) -> Verdict:
    parts, nums, ok = [], {}, []
    for n in (6, 8):
        c, u, d = (_s(data[f"bp{n}_mujoco_{k}"]) for k in ("cen", "cen_uncond", "dec"))
        p = p_improve(c["finals"], d["finals"])
        ok.append(c["final_normalised"]["iqm"]["point"] >= 0.9 and p["ci"][0] > 0.5)
        nums[f"bp{n}"] = {"cen": c, "cen_uncond": u, "dec": d, "p_cen_gt_dec": p,
                          "p_cond_gt_uncond": p_improve(c["finals"], u["finals"])}
        parts.append(f"{n}x{n}: Cen {fmt(c['final_normalised'], 'iqm', 3)}, uncond "
                     f"{fmt(u['final_normalised'], 'iqm', 3)}, Dec "
                     f"{fmt(d['final_normalised'], 'iqm', 3)}, P(Cen > Dec) {fmt(p)}")
    return Verdict(_all_some(ok), "; ".join(parts), nums)


def _merge(a: Verdict, b: Verdict) -> Verdict:
    order = {v: i for i, v in enumerate(VERDICTS)}
    worst = max(a.verdict, b.verdict, key=lambda v: order[v])
    v = worst if worst != "pending" else "partly" if a.verdict != "pending" else "pending"
    return Verdict(v, f"{a.ours}; {b.ours}", {"a": a.numbers, "b": b.numbers})


# ------------------------------------------------------------------ the command
def parse_seeds(text: str) -> list[int]:
    """``0-39``, ``0,3,5`` or ``7``."""
    from learners.cli import parse_seeds as parse
    return parse(text)


def select(claims: str | None) -> list[Claim]:
    if not claims:
        return list(CLAIMS.values())
    ids = [c.strip() for c in claims.split(",") if c.strip()]
    bad = [c for c in ids if c not in CLAIMS]
    if bad:
        raise ValueError(f"unknown claim(s) {bad}; choose from {list(CLAIMS)}")
    return [CLAIMS[c] for c in ids]


def train(claims: Sequence[Claim], *, seeds: Sequence[int] | None, launcher: str,
          workers: int, seeds_per_process: int | None, out: Path, archive: Path,
          experiments: Sequence[str] | None = None, progress: bool = True) -> list[Path]:
    """Sweep every experiment of ``claims`` (or only ``experiments``), a group of
    ``seeds_per_process`` seeds at a time (the batch launcher's group; 1 run per
    group otherwise), archiving each group's finished runs as it ends."""
    from eval.optimal import optimal_output
    from learners.sweep import sweep
    names = list(dict.fromkeys(n for c in claims for n in c.experiments))
    if experiments:
        bad = [n for n in experiments if n not in EXPERIMENTS]
        if bad:
            raise ValueError(f"unknown experiment(s) {bad}; choose from {list(EXPERIMENTS)}")
        names = [n for n in names if n in experiments]
    archived: list[Path] = []
    for name in names:
        exp = EXPERIMENTS[name]
        todo = list(seeds) if seeds is not None else list(range(exp.seeds))
        size = seeds_per_process or (len(todo) if launcher == "batch" else workers)
        for k in range(0, len(todo), size):
            group = todo[k:k + size]
            sweep(exp.config(), group, out / name, launcher=launcher, workers=workers,
                  seeds_per_process=seeds_per_process if launcher != "process" else None,
                  outputs={"optimal": optimal_output}, progress=progress)
            archived += archive_runs(exp, out, archive)
    return archived


def report_claims(archive: Path, report_dir: Path, claims: Sequence[Claim],
                  full_reports: bool = True) -> list[dict[str, Any]]:
    """Per claim ``report_dir/<id>/`` (``macmujoco report``, paper-style curves,
    ``verdict.json``) and ``report_dir/README.md``; returns the rows."""
    rows = []
    for claim in claims:
        data = {n: load_runs(archive, n) for n in claim.experiments}
        cdir = report_dir / claim.id
        present = [n for n in claim.experiments if data[n]]
        missing = [n for n in claim.experiments if not data[n]]
        try:
            v = claim.judge(data) if not missing or claim.id in ("A", "C6", "P4") else \
                Verdict("pending", f"no finished runs yet for {', '.join(missing)}")
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            v = Verdict("pending", f"not judged ({type(exc).__name__}: {exc}); missing "
                        f"{', '.join(missing) or 'nothing'}")
        if present:
            cdir.mkdir(parents=True, exist_ok=True)
            _figures(archive, present, cdir, full_reports)
            (cdir / "verdict.json").write_text(json.dumps(
                {"claim": claim.id, "verdict": v.verdict, "ours": v.ours,
                 "numbers": v.numbers}, indent=1, default=_json) + "\n")
        rows.append({"claim": claim, "verdict": v, "runs": {n: data[n] for n in present},
                     "missing": missing})
    (report_dir / "README.md").write_text(readme(rows, _machines(rows, archive)))
    return rows


def _json(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(type(v).__name__)


def _figures(archive: Path, names: Sequence[str], cdir: Path, full: bool) -> None:
    from eval.plot import group_curves, plot_groups, read_run
    from eval.report import report
    dirs = [archive / n for n in names]
    if full:
        report([str(d) for d in dirs], cdir / "report", absolute=False, reps=REPS)
    curves = [read_run(p.parent) for d in dirs for p in sorted(d.glob("seed_*/metrics.csv.gz"))]
    by_task: dict[str, list[Any]] = {}
    for c in curves:
        g = c.config
        by_task.setdefault(f"{g['env']}_{g.get('grid_size')}_{g['backend']}", []).append(c)
    for task, cs in by_task.items():
        groups = group_curves(cs)
        opt = next((json.loads((p / "optimal.json").read_text())["discounted"]
                    for c in cs for p in [Path(c.run_dir)] if (p / "optimal.json").is_file()),
                   None)
        plot_groups(groups, cdir / f"paper_{task.lower().replace('-', '')}.png", window=10,
                    optimal={"scripted optimum": opt} if opt is not None else None)


def readme(rows: list[dict[str, Any]], machines: str) -> str:
    """``docs/results/paper/README.md``: the table, then per claim its experiments."""
    lines = [
        "# The paper's claims at the paper's protocol",
        "",
        "Generated by `python -m eval.reproduce --from-runs docs/results/paper/runs` from "
        "the committed runs (`runs/<experiment>/seed_<s>/`: metrics.csv.gz, config.yaml, "
        "optimal.json, derived.json; no checkpoints). Training: `python -m eval.reproduce "
        "--claims <ids> --launcher batch --seeds-per-process 10` (resumable; finished "
        "runs are copied here as they end). A run's final score is the mean of its last "
        f"{LAST} greedy evaluations; intervals are 95% percentile bootstraps over seeds "
        f"({REPS} resamples); 'at 95%' means at or above {HIT:.0%} of the scripted optimum.",
        "",
        f"Trained on: {machines}. Wall times are of the runs on those machines, two "
        "batches sharing the two cores.",
        "",
        "| claim | the paper says | paper's figure | ours | verdict |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        c, v = r["claim"], r["verdict"]
        lines.append(f"| {c.id}: {c.title} | {c.statement} | {c.paper} | {v.ours} | "
                     f"**{v.verdict}** |")
    lines += ["", "## Experiments", "",
              "Per experiment over its seeds: final score IQM [95% CI] (raw, then divided by "
              "the scripted optimum); how many seeds ever reach 95% of the optimum and the "
              "median episode of the first time; of the evaluations after that first time, "
              "the median fraction at 95% (*held*); for the authors'-code runs the same "
              "with the state reset at every decision. Wall time: the median over seeds of "
              "a run's training time; the runs of a seed batch share one process, so that "
              "is the batch's time, for all its seeds.", "",
              "| experiment | learner | config | seeds run (protocol) | episodes | final IQM | "
              "normalised IQM | at 95% (median first episode) | held | reset state: final "
              "IQM, at 95%, held | wall time (s, per run) | protocol cut |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    seen: set[str] = set()
    for r in rows:
        for name in r["claim"].experiments:
            if name in seen:
                continue
            seen.add(name)
            lines.append(_experiment_row(EXPERIMENTS[name], r["runs"].get(name, [])))
    return "\n".join(lines) + "\n"


def _experiment_row(e: Experiment, runs: list[Run]) -> str:
    over = " ".join(f"`{o}`" for o in e.overrides) or "-"
    head = f"| {e.name} | {e.label} | `{e.preset}` {over} | {len(runs)} ({e.seeds}) |"
    if not runs:
        return head + " - | - | - | - | - | - | - | " + (e.cut or "-") + " |"
    s = summary(runs)
    hit = f"{s['reached']}/{s['n']} ({s['median_first_hit']:.0f})" if s["reached"] else \
        f"0/{s['n']}"
    reset = "-"
    if all(x.reset is not None for x in runs):
        t = summary(runs, reset=True)
        reset = (f"{fmt(t['final'])}, {t['reached']}/{t['n']}"
                 + (f" ({t['median_first_hit']:.0f}), {_pct(t['held_median'])}"
                    if t["reached"] else ""))
    return (f"{head} {s['episodes']} | {fmt(s['final'])} | "
            f"{fmt(s['final_normalised'], 'iqm', 3)} | {hit} | {_pct(s['held_median'])} | "
            f"{reset} | {s['wall_time_s']:.0f} | {e.cut or '-'} |")


def machine() -> dict[str, Any]:
    """This machine: CPU model, cores, and whether it has AVX-512."""
    import os
    cpu, flags = platform.processor() or platform.machine(), ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
            elif line.startswith("flags"):
                flags = line
            if cpu and flags:
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "avx512": "avx512f" in flags}


def _machines(rows: list[dict[str, Any]], archive: Path) -> str:
    """The machines the archived runs trained on (their ``machine.json``)."""
    seen: dict[str, None] = {}
    for r in rows:
        for name in r["runs"]:
            for p in sorted((archive / name).glob("seed_*/machine.json")):
                m = json.loads(p.read_text())
                seen[f"{m['cpu']} ({m['cores']} cores, "
                     f"{'AVX-512' if m['avx512'] else 'no AVX-512'})"] = None
    return "; ".join(seen) or "none yet"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.reproduce", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--claims", help=f"comma-separated claim ids (default all: {list(CLAIMS)})")
    p.add_argument("--experiments", help="only these experiments of the claims "
                   "(comma-separated; see --list)")
    p.add_argument("--seeds", help="seeds of every experiment (default: each experiment's "
                   "protocol, e.g. 0-39)")
    p.add_argument("--launcher", default="batch", choices=("batch", "ray", "process"))
    p.add_argument("--workers", type=int, default=1,
                   help="parallel batches or runs on this machine (default 1)")
    p.add_argument("--seeds-per-process", type=int, default=10, metavar="S",
                   help="batch / ray: seeds per process, archived together (default 10)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"where runs train, with checkpoints (default {DEFAULT_OUT})")
    p.add_argument("--archive", type=Path, default=DEFAULT_ARCHIVE,
                   help=f"where finished runs are copied (default {DEFAULT_ARCHIVE})")
    p.add_argument("--report-dir", type=Path, default=DEFAULT_REPORT,
                   help=f"where the report goes (default {DEFAULT_REPORT})")
    p.add_argument("--from-runs", type=Path, metavar="DIR",
                   help="no training: the report from the archived runs in DIR")
    p.add_argument("--archive-only", action="store_true",
                   help="no training: copy the finished runs of --out to --archive, then "
                        "report")
    p.add_argument("--no-full-reports", action="store_true",
                   help="skip the per-claim `macmujoco report` (verdicts and curves only)")
    p.add_argument("--list", action="store_true", help="list claims and experiments")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        claims = select(a.claims)
        if a.list:
            for c in claims:
                print(f"{c.id}: {c.title}")
                for n in c.experiments:
                    e = EXPERIMENTS[n]
                    print(f"    {n}: {e.preset} {' '.join(e.overrides)} ({e.seeds} seeds)")
            return 0
        if a.workers < 1 or (a.seeds_per_process is not None and a.seeds_per_process < 1):
            raise ValueError(f"--workers {a.workers} and --seeds-per-process "
                             f"{a.seeds_per_process} must be >= 1")
        t0 = time.perf_counter()
        archive = a.from_runs if a.from_runs is not None else a.archive
        if a.from_runs is not None and not a.from_runs.is_dir():
            raise ValueError(f"--from-runs {str(a.from_runs)!r} is not a directory")
        if a.from_runs is None:
            exps = [x.strip() for x in a.experiments.split(",")] if a.experiments else None
            if a.archive_only:
                for n in dict.fromkeys(n for c in claims for n in c.experiments):
                    archive_runs(EXPERIMENTS[n], a.out, archive)
            else:
                train(claims, seeds=parse_seeds(a.seeds) if a.seeds else None,
                      launcher=a.launcher, workers=a.workers,
                      seeds_per_process=a.seeds_per_process, out=a.out, archive=archive,
                      experiments=exps, progress=not a.quiet)
        rows = report_claims(archive, a.report_dir, claims, not a.no_full_reports)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for r in rows:
        print(f"{r['claim'].id}: {r['verdict'].verdict}: {r['verdict'].ours}")
    if not a.quiet:
        print(f"report: {a.report_dir / 'README.md'} ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
