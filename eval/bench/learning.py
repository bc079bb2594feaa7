"""Learner benchmark: update speed, conditional-argmax speed, learning to the optimum.

    python -m eval.bench.learning --json out/learning.json            # everything
    python -m eval.bench.learning --speed-only --json out/speed.json  # seconds
    python -m eval.bench.learning --seeds 3 --episodes 4000 --max-seconds 600
    python -m eval.bench.learning --learning-only --backend mujoco --grid 6 --target 0.9 \
        --algos dec-hddrqn,cen-ddrqn --seeds 3 --workers 2 --json out/mujoco6.json

Sections of the JSON report:

* ``speed``: milliseconds per gradient update (wall and process CPU time; median of
  repeats) and updates per second with ``torch.set_num_threads(1)`` for the Dec setting
  (Dec-HDDRQN, 32 traces x 4 ticks) and the Cen setting (Cen-DDRQN conditional, 128 x
  15), on a replay filled with random-policy episodes of abstract Box Pushing 10x10; a
  breakdown into sampling, squeeze and forward/backward/optimiser step; the speed-up
  over the paper's code measured on this machine (270 ms Cen, 18 ms Dec per update).
* ``argmax``: the vectorised conditional argmax (eq. 6) over one Cen batch of squeezed
  steps against a per-sample Python loop over the joint actions, and their ratio.
* ``learning`` (unless ``--speed-only``): abstract Box Pushing ``--grid`` (10) with the
  authors' presets (Dec-HDDRQN gamma 0.95, Cen-DDRQN conditional gamma 0.98, the
  primitive Dec-HDRQN) under the trace rule ``--traces`` (``TRACE_RULES``: ``stored``,
  the presets' traces from the state stored while acting; ``whole``, whole episodes;
  ``zero``, the reference's; ``memoryless``, every decision from the zero state;
  ``--set`` changes more), ``--seeds`` seeds each: the training episodes and wall-clock
  seconds until a greedy evaluation first reaches ``--target`` (0.95) of the scripted
  optimal discounted return, or that it was not reached within ``--episodes`` /
  ``--max-seconds``. ``--backend mujoco``: the same on the physics backend with the
  ``MUJOCO_PRESETS`` (Box Pushing 6x6, gamma 0.95), the optimum computed in physics too.
  ``--hold N`` trains N more episodes after reaching the target and reports whether the
  greedy return stays there; ``--workers`` runs the seeds in parallel processes (their
  wall-clock seconds then share the machine); ``--learning-only`` skips the speed parts;
  ``--runs-dir DIR`` trains every run for all ``--episodes`` as a full run directory
  (:func:`train_figure`) and reads the same figures from its metrics.
  ``--init-from PATTERN`` starts every run from another run's network weights (config
  ``init_from``; ``PATTERN`` may hold ``{algo}`` and ``{seed}``, e.g. abstract-trained
  runs continued in physics).

:func:`run_until` (the trainer's loop, stopped at the target) is also what
``tests/test_learners.py`` uses to check that the learners really learn Box Pushing 4x4.
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import platform
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn.utils.rnn import pack_sequence, pad_packed_sequence

import macmujoco
from eval.optimal import optimal_for_config
from eval.plot import run_curve
from learners.base import EnvSpec, Learner
from learners.cen_ddrqn import conditional_argmax, joint_table
from learners.config import Config
from learners.registry import make_learner
from learners.rollout import TRAIN_STREAM, derive_seed, recorded_episode
from learners.train import METRIC_COLUMNS, Trainer

#: the paper's code on this machine, one core (issue 5): ms per update.
REFERENCE_MS = {"cen": 270.0, "dec": 18.0}
PRESETS = {"dec-hddrqn": "boxpushing_dec", "cen-ddrqn": "boxpushing_cen",
           "cen-ddrqn-uncond": "boxpushing_cen", "dec-hdrqn": "boxpushing_primitive"}
#: the recurrent-state rule of the training traces (``--traces``), as config changes to
#: the presets: ``stored`` = the presets' own traces (the authors' 32 x 4 Dec, 128 x 15
#: Cen) starting from the state stored while acting; ``whole`` = whole episodes, 16 per
#: batch (exact: every sequence starts at its episode's start); ``zero`` = the presets'
#: traces from the zero state, the reference's rule (on 10x10 Dec-HDDRQN seed 0 stayed
#: at 14.1 / 62.2 after 4000 episodes with it); ``memoryless`` = the presets' traces,
#: every decision from the zero state when acting and training (a reactive policy);
#: ``reference`` = the reference code's rules (exploring decisions from the zero state,
#: traces from the zero state, greedy evaluation carrying the state).
TRACE_RULES = {"stored": ["trace_state=stored"], "whole": ["trace_len=0", "batch_size=16"],
               "zero": ["trace_state=zero"], "memoryless": ["trace_state=memoryless"],
               "reference": ["trace_state=reference"]}
#: the former default of the abstract learning runs (``--traces whole``).
LEARNING_SETTINGS = TRACE_RULES["whole"]
#: presets of the ``--backend mujoco`` learning runs (Box Pushing 6x6 in physics, gamma
#: 0.95 for both learners; they hold their settings, LEARNING_SETTINGS is not applied).
MUJOCO_PRESETS = {"dec-hddrqn": "boxpushing6_mujoco_dec", "cen-ddrqn": "boxpushing6_mujoco_cen",
                  "cen-ddrqn-uncond": "boxpushing6_mujoco_cen",
                  "dec-hdrqn": "boxpushing_primitive"}
BACKENDS = ("abstract", "mujoco")


def learning_config(algo: str, backend: str, grid: int, overrides: list[str],
                    preset: str | None = None, traces: str = "stored") -> Config:
    """The config of a learning run: ``algo``'s preset for ``backend`` (PRESETS on
    abstract, MUJOCO_PRESETS on mujoco) or the named ``preset``, then the trace rule
    ``traces`` (:data:`TRACE_RULES`), then ``overrides`` (``key=value``), then
    ``backend``, ``grid`` (only where the preset's domain has a grid: ``grid_size`` not
    null; the Warehouse keeps its layout) and ``algo``."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {list(BACKENDS)}")
    if algo not in PRESETS:
        raise ValueError(f"unknown algo {algo!r}; choose from {sorted(PRESETS)}")
    if traces not in TRACE_RULES:
        raise ValueError(f"traces={traces!r} is not allowed; choose one of {list(TRACE_RULES)}")
    if preset is None:
        preset = PRESETS[algo] if backend == "abstract" else MUJOCO_PRESETS[algo]
    overrides = [*TRACE_RULES[traces], *overrides]
    cfg = Config.from_yaml(preset, overrides)
    if cfg.grid_size is None:  # a domain without a grid (the Warehouse): its own layout
        return cfg.replace(backend=backend, algo=algo)
    return cfg.replace(backend=backend, grid_size=grid, algo=algo)


# -------------------------------------------------------------- learning loop
def run_until(cfg: Config, *, target: float, max_episodes: int | None = None,
              max_seconds: float = float("inf"), optimal: float | None = None,
              hold_episodes: int = 0) -> dict[str, Any]:
    """Train ``cfg`` (the training loop of :class:`learners.train.Trainer`, in a
    throw-away run directory) until a greedy evaluation (every ``cfg.eval_every``
    episodes, ``cfg.eval_episodes`` episodes) reaches ``target * optimal`` (``optimal``:
    the scripted optimal discounted return, computed when None), or ``max_episodes``
    (default ``cfg.episodes``) / ``max_seconds`` of training pass.

    Returns :func:`figures`: ``reached``, ``episodes`` (trained when it was reached or
    stopped), ``seconds`` (the trainer's wall clock, evaluation included), ``ticks``,
    ``updates``, ``best_eval``, ``last_eval`` and ``optimal``, all at that point.

    ``hold_episodes`` > 0: once reached, training goes on for that many more episodes
    (outside ``max_episodes`` / ``max_seconds``) to see whether the greedy return stays
    there; then also ``hold``: ``episodes`` (the last one trained), ``final_eval`` (the
    last evaluation), ``min_eval`` (the lowest evaluation after reaching), ``held`` (the
    fraction of those evaluations at or above the target) and ``seconds`` (total wall).
    """
    if hold_episodes < 0:
        raise ValueError(f"hold_episodes must be >= 0, got {hold_episodes}")
    if optimal is None:
        optimal = optimal_for_config(cfg)
    if optimal is None:
        raise ValueError(f"{cfg.env} has no scripted optimal policy to compare with")
    max_episodes = cfg.episodes if max_episodes is None else max_episodes
    eval_col = METRIC_COLUMNS.index("eval_return")
    reached_at: list[int] = []

    def until(trainer: Trainer) -> bool:
        if reached_at:
            return trainer.episode >= reached_at[0] + hold_episodes
        value = trainer.rows[-1][eval_col]
        if value is not None and value >= target * optimal:
            reached_at.append(trainer.episode)
            return hold_episodes == 0
        return trainer.episode >= max_episodes or trainer.wall_time >= max_seconds

    # checkpoint_every/_minutes and episodes do not change the trajectory
    # (RESUMABLE_CHANGES); `until` always stops the run, so it writes no checkpoint at all
    run_cfg = cfg.replace(episodes=max_episodes + hold_episodes, checkpoint_every=0,
                          checkpoint_minutes=0.0)
    with tempfile.TemporaryDirectory(prefix="run_until_") as run_dir:
        trainer = Trainer(run_cfg, run_dir, progress=False, tensorboard=False)
        trainer.train(until=until)
    rows = [dict(zip(METRIC_COLUMNS, r)) for r in trainer.rows]
    return figures(rows, target=target, optimal=optimal, hold=hold_episodes > 0)


def train_figure(cfg: Config, run_dir: str | Path, *, target: float,
                 optimal: float) -> dict[str, Any]:
    """Train ``cfg`` for all its ``cfg.episodes`` into ``run_dir`` (a full
    :class:`learners.train.Trainer` run: metrics.csv, curve.png, checkpoints; no video;
    ``macmujoco plot`` draws it) and read :func:`run_until`'s figures from its metrics:
    the first evaluation at or above ``target * optimal`` (``episodes``, ``seconds`` of
    wall clock since the start, ...) and ``hold``, the evaluations after it."""
    trainer = Trainer(cfg, run_dir, progress=False, tensorboard=False, overwrite=True)
    trainer.train(outputs={"curve": run_curve})
    return run_figure(run_dir, target=target, optimal=optimal)


def run_figure(run_dir: str | Path, *, target: float, optimal: float) -> dict[str, Any]:
    """:func:`train_figure`'s figures from the ``metrics.csv`` of a run directory (also a
    resumed one, whose ``wall_time`` goes on from its checkpoint)."""
    with open(Path(run_dir) / "metrics.csv", newline="") as f:
        rows = [{c: None if r[c] in (None, "") else float(r[c]) for c in METRIC_COLUMNS}
                for r in csv.DictReader(f)]
    if not rows:
        raise ValueError(f"{run_dir}: metrics.csv holds no episodes")
    return {**figures(rows, target=target, optimal=optimal, hold=True), "run_dir": str(run_dir)}


def figures(rows: list[dict[str, Any]], *, target: float, optimal: float,
            hold: bool) -> dict[str, Any]:
    """The learning figures of a run's metrics rows (dicts of :data:`METRIC_COLUMNS`):
    at the first evaluation at or above ``target * optimal`` (or, never reached, at the
    last episode trained) ``reached``, ``episodes``, ``seconds``, ``ticks``, ``updates``,
    ``best_eval`` and ``last_eval`` (over the evaluations up to there) and ``optimal``;
    with ``hold``, once reached, ``hold``: the evaluations after it (see :func:`run_until`)."""
    evals = [r for r in rows if r["eval_return"] is not None]
    first = next((k for k, r in enumerate(evals) if r["eval_return"] >= target * optimal), None)
    upto = evals if first is None else evals[:first + 1]
    row = rows[-1] if first is None else upto[-1]
    vals = [float(r["eval_return"]) for r in upto]
    out: dict[str, Any] = {
        "reached": first is not None, "episodes": int(row["episode"]),
        "seconds": float(row["wall_time"]), "ticks": int(row["ticks"]),
        "updates": int(row["updates"]), "best_eval": max(vals, default=-float("inf")),
        "last_eval": vals[-1] if vals else -float("inf"), "optimal": optimal}
    if hold and first is not None:
        after = [float(r["eval_return"]) for r in evals[first + 1:]]
        out["hold"] = {
            "episodes": int(rows[-1]["episode"]), "seconds": float(rows[-1]["wall_time"]),
            "final_eval": after[-1] if after else out["last_eval"],
            "min_eval": min(after) if after else out["last_eval"],
            "held": float(np.mean([v >= target * optimal for v in after])) if after else 1.0,
            "evaluations": len(after)}
    return out


# --------------------------------------------------------------------- speed
def filled_learner(cfg: Config, episodes: int) -> Learner:
    """A learner for ``cfg`` whose replay holds ``episodes`` random-policy episodes."""
    env = macmujoco.make(cfg.env, **cfg.env_kwargs())
    learner = make_learner(cfg, EnvSpec.from_env(env))
    for e in range(episodes):
        recorded_episode(learner, env, derive_seed(cfg.seed, TRAIN_STREAM, e), 1.0)
    return learner


def _timed(fn, n: int, repeats: int) -> tuple[float, float]:
    """Median (wall ms, CPU ms) per call of ``fn`` over ``repeats`` runs of ``n`` calls."""
    walls, cpus = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        for _ in range(n):
            fn()
        walls.append((time.perf_counter() - w) / n * 1e3)
        cpus.append((time.process_time() - c) / n * 1e3)
    return float(np.median(walls)), float(np.median(cpus))


def bench_update(algo: str, batch: int, trace: int, *, n: int = 50, repeats: int = 5,
                 fill_episodes: int = 60, grid: int = 10) -> dict[str, Any]:
    """Per-update cost of ``algo`` with ``batch`` traces of ``trace`` ticks."""
    preset = Config.from_yaml(PRESETS[algo])
    cfg = preset.replace(grid_size=grid, batch_size=batch, trace_len=trace, seed=0)
    learner = filled_learner(cfg, fill_episodes)
    for _ in range(10):  # warm-up (allocator, Adam state)
        learner.train_step(0.5)
    wall, cpu = _timed(lambda: learner.train_step(0.5), n, repeats)
    rp = learner.replay
    sample_ms, _ = _timed(lambda: rp.sample(batch, trace), n, repeats)
    tb = rp.sample(batch, trace)
    squeeze = learner.squeeze_agents if algo.startswith("dec") else learner.squeeze_joint
    squeeze_ms, _ = _timed(lambda: squeeze(tb), n, repeats)
    return {"algo": algo, "batch": batch, "trace_len": trace, "ms_per_update": wall,
            "cpu_ms_per_update": cpu, "updates_per_s": 1e3 / wall,
            "sample_ms": sample_ms, "squeeze_ms": squeeze_ms,
            "forward_backward_step_ms": wall - sample_ms - squeeze_ms,
            "replay_ticks": rp.n_ticks}


class ReferenceStyleLoop:
    """The reference code's way of doing one update, rewritten here to time it on the
    same machine in the same run (not its code): per agent (or the one joint network)
    a Python list of per-tick tensors per episode; a batch is ``batch`` random traces of
    ``trace`` ticks gathered tick by tick with ``torch.cat``, squeezed with a boolean
    mask and ``split_with_sizes``, run as packed sequences through an ``nn.LSTM``
    (online on the observations and on the next observations, target on the next
    ones, each from the zero state), with the hysteretic loss and one Adam step per
    network. ``joint``: one network over joint actions (Cen, 128 x 15)."""

    def __init__(self, learner: Learner, batch: int, trace: int, joint: bool,
                 seed: int = 0) -> None:
        self.batch, self.trace, self.rng = batch, trace, np.random.default_rng(seed)
        rp = learner.replay
        eps = rp._episodes()
        G = 1 if joint else rp.n_agents
        n_out = (int(np.prod(rp.n_actions)),) if joint else tuple(rp.n_actions)
        dims = (sum(rp.obs_dims),) if joint else tuple(rp.obs_dims)
        H = int(learner.cfg.rnn_hidden)
        self.nets, self.targets, self.opts, self.episodes = [], [], [], []
        for g in range(G):
            enc = nn.Sequential(nn.Linear(dims[g], 32), nn.LeakyReLU(), nn.Linear(32, 32),
                                nn.LeakyReLU())
            net = nn.ModuleDict({"enc": enc, "rnn": nn.LSTM(32, H, batch_first=True),
                                 "head": nn.Sequential(nn.Linear(H, 32), nn.LeakyReLU(),
                                                       nn.Linear(32, n_out[g]))})
            self.nets.append(net)
            self.targets.append(copy.deepcopy(net))
            self.opts.append(torch.optim.Adam(net.parameters(), lr=1e-3))
            sl = slice(None) if joint else rp.obs_slices[g]
            per_ep = []
            for e in eps:
                rows = (rp.start[e] + np.arange(rp.length[e])) % rp.capacity
                act = (joint_index_np(rp.act[rows], rp.n_actions) if joint else rp.act[rows, g])
                done = rp.done[rows].any(1) if joint else rp.done[rows, g]
                done[-1] = True
                ret = rp.ret_cen[rows] if joint else rp.ret_dec[rows, g]
                per_ep.append([(torch.tensor(rp.obs[r, sl]).view(1, -1),
                                torch.tensor([[int(a)]]), torch.tensor([[float(x)]]),
                                torch.tensor(rp.next_obs[r, sl]).view(1, -1),
                                torch.tensor([[float(t == len(rows) - 1)]]),
                                torch.tensor([bool(d)]))
                               for t, (r, a, x, d) in enumerate(zip(rows, act, ret, done))])
            self.episodes.append(per_ep)

    def _run(self, net: Any, seqs: list[torch.Tensor]) -> torch.Tensor:
        packed = pack_sequence([net["enc"](x) for x in seqs], enforce_sorted=False)
        out, _ = net["rnn"](packed)
        z, lens = pad_packed_sequence(out, batch_first=True)
        return torch.cat([net["head"](z[i, :n]) for i, n in enumerate(lens)])

    def update(self, hysteresis: float = 0.5, gamma: float = 0.95) -> None:
        B, L = self.batch, self.trace
        for net, target, opt, per_ep in zip(self.nets, self.targets, self.opts, self.episodes):
            ticks = []
            for _ in range(B):
                ep = per_ep[self.rng.integers(len(per_ep))]
                s = int(self.rng.integers(max(1, len(ep) - L + 1)))
                trace = ep[s:s + L]
                pad = (trace[-1][0] * 0, trace[-1][1] * 0, trace[-1][2] * 0,
                       trace[-1][3] * 0, trace[-1][4] * 0, torch.tensor([False]))
                ticks += trace + [pad] * (L - len(trace))
            s_b, a_b, r_b, n_b, t_b, v_b = zip(*ticks)
            v = torch.cat(v_b).view(B, L)
            keep = v.sum(1) > 0
            lens = [int(n) for n in v.sum(1)[keep]]
            sel = v[keep]
            obs = torch.split_with_sizes(torch.cat(s_b).view(B, L, -1)[keep][sel], lens)
            nxt = torch.split_with_sizes(torch.cat(n_b).view(B, L, -1)[keep][sel], lens)
            a = torch.cat(a_b).view(B, L, 1)[keep][sel]
            r = torch.cat(r_b).view(B, L, 1)[keep][sel]
            t = torch.cat(t_b).view(B, L, 1)[keep][sel]
            q = self._run(net, list(obs)).gather(1, a)
            q_next = self._run(net, list(nxt))
            with torch.no_grad():
                qt = self._run(target, list(nxt)).gather(1, q_next.max(1)[1].view(-1, 1))
            y = r + gamma * qt * (1 - t)
            td = y - q
            loss = torch.max(hysteresis * td, td).square().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()


def joint_index_np(act: np.ndarray, n_actions: list[int]) -> np.ndarray:
    return np.ravel_multi_index(tuple(act.T), tuple(n_actions)).astype(np.int64)


def bench_reference_style(algo: str, batch: int, trace: int, *, n: int = 10,
                          repeats: int = 3, fill_episodes: int = 60,
                          grid: int = 10) -> dict[str, float]:
    """Per-update cost of :class:`ReferenceStyleLoop` on the replay :func:`bench_update`
    fills (same episodes)."""
    cfg = Config.from_yaml(PRESETS[algo]).replace(grid_size=grid, batch_size=batch,
                                                  trace_len=trace, seed=0)
    loop = ReferenceStyleLoop(filled_learner(cfg, fill_episodes), batch, trace,
                              joint=algo.startswith("cen"))
    for _ in range(2):
        loop.update()
    wall, cpu = _timed(loop.update, n, repeats)
    return {"ms_per_update": wall, "cpu_ms_per_update": cpu}


# -------------------------------------------------------------------- argmax
def conditional_argmax_loop(q: np.ndarray, fixed: np.ndarray,
                            n_actions: tuple[int, ...]) -> np.ndarray:
    """Per-sample reference of eq. 6's argmax (the paper code's approach): for each
    sample, enumerate the joint actions that keep the fixed components and take the best."""
    out = np.empty(len(q), np.int64)
    for m in range(len(q)):
        choices = [range(n) if f < 0 else [int(f)] for f, n in zip(fixed[m], n_actions)]
        best, best_j = -np.inf, -1
        for comps in np.array(np.meshgrid(*choices, indexing="ij")).reshape(len(n_actions), -1).T:
            j = int(np.ravel_multi_index(tuple(comps), n_actions))
            if q[m, j] > best:
                best, best_j = q[m, j], j
        out[m] = best_j
    return out


def bench_argmax(samples: int = 128 * 15, n_actions: tuple[int, ...] = (8, 8),
                 seed: int = 0, repeats: int = 5) -> dict[str, Any]:
    """Vectorised vs looped conditional argmax over ``samples`` squeezed steps."""
    rng = np.random.default_rng(seed)
    table = joint_table(n_actions)
    q = rng.normal(size=(samples, len(table))).astype(np.float32)
    fixed = np.stack([np.where(rng.random(samples) < 0.5, -1, rng.integers(n, size=samples))
                      for n in n_actions], 1)
    tq, tf, tt = torch.from_numpy(q), torch.from_numpy(fixed), torch.from_numpy(table)
    vec_ms, _ = _timed(lambda: conditional_argmax(tq, tf, tt), 20, repeats)
    loop_ms, _ = _timed(lambda: conditional_argmax_loop(q, fixed, n_actions), 1, 3)
    same = bool(np.array_equal(conditional_argmax(tq, tf, tt).numpy(),
                               conditional_argmax_loop(q, fixed, n_actions)))
    assert same, "vectorised conditional argmax differs from the loop"
    return {"samples": samples, "n_actions": list(n_actions), "vectorised_ms": vec_ms,
            "loop_ms": loop_ms, "speedup": loop_ms / vec_ms, "identical": same}


# ---------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m eval.bench.learning", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", type=Path, help="write the report here")
    p.add_argument("--speed-only", action="store_true", help="skip the learning runs")
    p.add_argument("--learning-only", action="store_true", help="skip the speed sections")
    p.add_argument("--backend", choices=BACKENDS, default="abstract",
                   help="backend of the learning runs and of their scripted optimum "
                        "(mujoco: MUJOCO_PRESETS)")
    p.add_argument("--hold", type=int, default=0, metavar="EPISODES",
                   help="after reaching the target, train this many more episodes and "
                        "report whether the greedy return stays there")
    p.add_argument("--runs-dir", type=Path, metavar="DIR",
                   help="instead of stopping at the target, train every run for all "
                        "--episodes into DIR/ALGO_sSEED (metrics.csv, curve.png; for "
                        "`macmujoco plot`) and read the figures from its metrics")
    p.add_argument("--from-runs", action="store_true",
                   help="with --runs-dir: train nothing, read the figures of the run "
                        "directories already there (e.g. continued with macmujoco train "
                        "--resume DIR --episodes N)")
    p.add_argument("--workers", type=int, default=1,
                   help="learning runs in parallel processes (one torch thread each)")
    p.add_argument("--seeds", type=int, default=3,
                   help="seeds per learner (learning runs): 0 .. SEEDS-1")
    p.add_argument("--seed-list", type=parse_seed_list, metavar="S,S,...",
                   help="exactly these seeds instead of --seeds (e.g. 0,2: rerun two seeds)")
    p.add_argument("--episodes", type=int, default=2000, help="episode budget per run")
    p.add_argument("--max-seconds", type=float, default=600.0, help="wall budget per run")
    p.add_argument("--grid", type=int, default=10,
                   help="grid size of grid domains (Box Pushing); ignored where the "
                        "preset's domain has none (the Warehouse)")
    p.add_argument("--target", type=float, default=0.95, help="fraction of the optimum")
    p.add_argument("--algos", default="dec-hddrqn,cen-ddrqn,dec-hdrqn",
                   help=f"comma-separated, from {sorted(PRESETS)}")
    p.add_argument("--init-from", metavar="PATTERN",
                   help="start each run from this run directory's weights; {algo} and "
                        "{seed} are filled in (e.g. runs/abs/{algo}_s{seed})")
    p.add_argument("--preset", metavar="NAME",
                   help="preset of every learning run instead of the defaults "
                        "(PRESETS + LEARNING_SETTINGS, MUJOCO_PRESETS)")
    p.add_argument("--traces", choices=sorted(TRACE_RULES), default="stored",
                   help="recurrent state of the training traces: stored (the presets' "
                        "traces from the state stored while acting; default), whole "
                        "(whole episodes, 16 per batch), zero (the reference's rule)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override for every learning run, after --traces "
                        "(repeatable; e.g. --set trace_len=8)")
    args = p.parse_args(argv)
    algos = [a for a in args.algos.split(",") if a]
    bad = [a for a in algos if a not in PRESETS]
    if bad:
        p.error(f"unknown --algos {bad}; choose from {sorted(PRESETS)}")
    if args.speed_only and args.learning_only:
        p.error("--speed-only and --learning-only exclude each other")
    for name in ("seeds", "episodes", "workers"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.from_runs and args.runs_dir is None:
        p.error("--from-runs needs --runs-dir")
    if args.hold < 0:
        p.error(f"--hold must be >= 0, got {args.hold}")
    torch.set_num_threads(1)
    report: dict[str, Any] = {"machine": {"platform": platform.platform(),
                                          "processor": platform.processor(),
                                          "torch": torch.__version__, "torch_threads": 1}}
    if not args.learning_only:
        dec = bench_update("dec-hddrqn", 32, 4)
        cen = bench_update("cen-ddrqn", 128, 15)
        dec["speedup_vs_paper_code"] = REFERENCE_MS["dec"] / dec["ms_per_update"]
        cen["speedup_vs_paper_code"] = REFERENCE_MS["cen"] / cen["ms_per_update"]
        for s, (algo, b, t) in ((dec, ("dec-hddrqn", 32, 4)), (cen, ("cen-ddrqn", 128, 15))):
            ref = bench_reference_style(algo, b, t)
            s["reference_style"] = ref
            s["speedup_vs_reference_style"] = ref["ms_per_update"] / s["ms_per_update"]
            s["cpu_speedup_vs_reference_style"] = (ref["cpu_ms_per_update"]
                                                   / s["cpu_ms_per_update"])
        report["speed"] = {"dec": dec, "cen": cen, "paper_code_ms": REFERENCE_MS}
        report["argmax"] = bench_argmax()
        _print_speed(report)
    if not args.speed_only:
        report["learning"] = _learning(args, algos)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
    return report


def _learning_run(cfg: Config, target: float, episodes: int, max_seconds: float,
                  optimal: float, hold: int, runs_dir: Path | None = None,
                  from_runs: bool = False) -> dict[str, Any]:
    """One seed's :func:`run_until`, or with ``runs_dir`` its :func:`train_figure` (a
    process-pool task: one torch thread)."""
    torch.set_num_threads(1)
    if runs_dir is not None and from_runs:
        r = run_figure(runs_dir / f"{cfg.algo}_s{cfg.seed}", target=target, optimal=optimal)
    elif runs_dir is not None:
        r = train_figure(cfg.replace(episodes=episodes, torch_threads=1),
                         runs_dir / f"{cfg.algo}_s{cfg.seed}", target=target, optimal=optimal)
    else:
        r = run_until(cfg, target=target, max_episodes=episodes, max_seconds=max_seconds,
                      optimal=optimal, hold_episodes=hold)
    r["seed"] = cfg.seed
    return r


def _learning(args: argparse.Namespace, algos: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {"backend": args.backend, "grid": args.grid, "target": args.target,
                           "episodes": args.episodes, "max_seconds": args.max_seconds,
                           "hold": args.hold,
                           "runs_dir": None if args.runs_dir is None else str(args.runs_dir),
                           "from_runs": args.from_runs, "init_from": args.init_from,
                           "preset": args.preset, "traces": args.traces,
                           "seeds": run_seeds(args),
                           "overrides": [*TRACE_RULES[args.traces], *args.set]}
    bases = {a: learning_config(a, args.backend, args.grid, list(args.set), args.preset,
                                args.traces) for a in algos}
    optima = {a: optimal_for_config(bases[a]) for a in algos}
    seeds = run_seeds(args)
    tasks = [(a, seed) for a in algos for seed in seeds]
    results: dict[tuple[str, int], dict[str, Any]] = {}

    def config(algo: str, seed: int) -> Config:
        cfg = bases[algo].replace(seed=seed)
        if args.init_from:
            cfg = cfg.replace(init_from=args.init_from.format(algo=algo, seed=seed))
        return cfg

    def submit(run: Any) -> None:
        for a, seed in tasks:
            results[(a, seed)] = run(config(a, seed), args.target, args.episodes,
                                     args.max_seconds, optima[a], args.hold, args.runs_dir,
                                     args.from_runs)

    if args.workers == 1:
        def run_now(*a: Any) -> dict[str, Any]:
            r = _learning_run(*a)
            _print_run(a[0].algo, r)
            return r
        submit(run_now)
    else:
        with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
            submit(lambda *a: pool.submit(_learning_run, *a))
            for key in tasks:
                results[key] = results[key].result()
                _print_run(key[0], results[key])
    for algo in algos:
        runs = [results[(algo, seed)] for seed in seeds]
        if args.init_from:
            for seed, r in zip(seeds, runs):
                r["init_from"] = args.init_from.format(algo=algo, seed=seed)
        reached = [r for r in runs if r["reached"]]
        preset = args.preset or (PRESETS[algo] if args.backend == "abstract"
                                 else MUJOCO_PRESETS[algo])
        out[algo] = {"preset": preset, "config": bases[algo].to_dict(),
                     "optimal": optima[algo], "runs": runs,
                     "reached": len(reached),
                     "median_episodes": median_of_reached([r["episodes"] for r in reached], len(runs)),
                     "median_seconds": median_of_reached([r["seconds"] for r in reached], len(runs))}
    return out


def run_seeds(args: argparse.Namespace) -> list[int]:
    """The seeds of the learning runs: ``--seed-list`` where given, else ``0 ..
    --seeds - 1``."""
    return list(args.seed_list) if args.seed_list else list(range(args.seeds))


def parse_seed_list(text: str) -> list[int]:
    """``"0,2"`` -> ``[0, 2]``: distinct seeds >= 0 (argparse type)."""
    try:
        seeds = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of integer seeds, e.g. 0,2") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(
            f"{text!r}: give distinct seeds >= 0, comma-separated, e.g. 0,2")
    return seeds


def _print_run(algo: str, r: dict[str, Any]) -> None:
    line = (f"{algo} seed {r['seed']}: reached={r['reached']} episodes={r['episodes']} "
            f"seconds={r['seconds']:.1f} best={r['best_eval']:.2f}/{r['optimal']:.2f}")
    if "hold" in r:
        h = r["hold"]
        line += (f"; then to episode {h['episodes']}: final={h['final_eval']:.2f} "
                 f"min={h['min_eval']:.2f} held={h['held']:.0%}")
    print(line, flush=True)


def median_of_reached(values: list[float], n: int) -> float | None:
    """Median over ``n`` runs where the missing ones (not reached) count as +inf."""
    v = sorted(values) + [float("inf")] * (n - len(values))
    m = float(np.median(v)) if v else None
    return None if m is None or not np.isfinite(m) else m


def _print_speed(report: dict[str, Any]) -> None:
    for key in ("dec", "cen"):
        s = report["speed"][key]
        print(f"{s['algo']} {s['batch']}x{s['trace_len']}: {s['ms_per_update']:.2f} ms/update "
              f"({s['updates_per_s']:.0f}/s; cpu {s['cpu_ms_per_update']:.2f} ms; sample "
              f"{s['sample_ms']:.2f}, squeeze {s['squeeze_ms']:.2f}); "
              f"{s['speedup_vs_paper_code']:.1f}x the paper code's recorded time; "
              f"reference-style loop in this run {s['reference_style']['ms_per_update']:.1f} "
              f"ms (cpu {s['reference_style']['cpu_ms_per_update']:.1f}): "
              f"{s['speedup_vs_reference_style']:.1f}x wall, "
              f"{s['cpu_speedup_vs_reference_style']:.1f}x cpu")
    a = report["argmax"]
    print(f"conditional argmax over {a['samples']} steps: vectorised {a['vectorised_ms']:.3f} ms, "
          f"loop {a['loop_ms']:.1f} ms, {a['speedup']:.0f}x")


if __name__ == "__main__":
    main()
