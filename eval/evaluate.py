"""Evaluate a saved run: greedy episodes of its policy, on either backend of its domain.

:func:`load_policy` rebuilds the learner of a run directory from its newest checkpoint
(or a given one). The learner is built for the env it will be evaluated in; that env
must have the same agents, observation sizes and action counts as the training env
(the backends of a domain share them), otherwise a ValueError names what differs.
:func:`evaluate_run` runs ``episodes`` greedy episodes with seeds
``derive_seed(seed, 2, k)`` and reports the mean discounted return (the paper's
measure, with the run's gamma), the undiscounted return and episode lengths.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from learners import checkpoint as ckpt
from learners.base import EnvSpec
from learners.config import Config
from learners.registry import make_learner
from learners.rollout import CLI_EVAL_STREAM, derive_seed, greedy_episode
from learners.run_env import make_env
from macmujoco.registry import portable_options


@dataclass
class EvalReport:
    """Results of :func:`evaluate_run`; returns are per episode."""

    run_dir: str
    checkpoint: str
    trained_episodes: int
    env: str
    backend: str
    env_options: dict
    episodes: int
    gamma: float
    discounted: list[float]
    returns: list[float]
    ticks: list[int]
    terminated: list[bool]

    @property
    def mean_discounted(self) -> float:
        return float(np.mean(self.discounted))

    @property
    def stderr_discounted(self) -> float:
        n = len(self.discounted)
        return float(np.std(self.discounted, ddof=1) / np.sqrt(n)) if n > 1 else 0.0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["mean_discounted"] = self.mean_discounted
        d["stderr_discounted"] = self.stderr_discounted
        d["mean_return"] = float(np.mean(self.returns))
        d["mean_ticks"] = float(np.mean(self.ticks))
        d["success_rate"] = float(np.mean(self.terminated))
        return d

    def summary(self) -> str:
        d = self.to_dict()
        return (f"{self.env} ({self.backend}) {self.episodes} greedy episodes of "
                f"{self.run_dir} after {self.trained_episodes} training episodes: "
                f"discounted return {d['mean_discounted']:.3f} +- {d['stderr_discounted']:.3f} "
                f"(gamma {self.gamma}), return {d['mean_return']:.3f}, "
                f"{d['mean_ticks']:.1f} ticks, terminated {100 * d['success_rate']:.0f}%")


def eval_config(run_cfg: Config, backend: str | None = None,
                env_options: dict | None = None) -> Config:
    """The run's config moved to another backend / with changed env options (``env_options``
    on top of the run's). Moving to another backend drops the physics clock options its
    env does not take (:func:`macmujoco.registry.portable_options`)."""
    changes: dict[str, Any] = {}
    options = dict(run_cfg.env_options)
    if backend is not None:
        changes["backend"] = backend
        if backend != run_cfg.backend:
            options = portable_options(run_cfg.env, backend, options)
    options.update(env_options or {})
    if options != run_cfg.env_options:
        changes["env_options"] = options
    return run_cfg.replace(**changes) if changes else run_cfg


def load_policy(run_dir: str | Path, *, checkpoint: str | Path | None = None,
                backend: str | None = None,
                env_options: dict | None = None) -> tuple[Config, Any, dict[str, Any]]:
    """(config for evaluation, learner with the saved weights, checkpoint counters)."""
    run_dir = Path(run_dir)
    path = Path(checkpoint) if checkpoint is not None else ckpt.latest_checkpoint(run_dir)
    state = ckpt.load(path)
    run_cfg = Config.from_dict(state["config"])
    cfg = eval_config(run_cfg, backend, env_options)
    train_spec = EnvSpec.from_env(make_env(run_cfg))
    spec = train_spec if cfg == run_cfg else EnvSpec.from_env(make_env(cfg))
    diffs = [k for k in ("agents", "obs_dims", "n_actions", "action_kind")
             if getattr(train_spec, k) != getattr(spec, k)]
    if diffs:
        raise ValueError(
            f"the policy of {str(run_dir)!r} was trained on {run_cfg.env} ({run_cfg.backend}); "
            f"the {cfg.backend} env differs in {diffs}: "
            + "; ".join(f"{k}: {getattr(train_spec, k)} vs {getattr(spec, k)}" for k in diffs)
        )
    # The replay is sized by the horizon; build the learner as trained (on the CPU,
    # wherever it trained), then act anywhere.
    learner = make_learner(run_cfg.replace(device="cpu"), train_spec)
    learner.load_state_dict(state["learner"])
    counters = dict(state["counters"], checkpoint=str(path))
    return cfg, learner, counters


def evaluate_run(run_dir: str | Path, *, episodes: int = 20, backend: str | None = None,
                 env_options: dict | None = None, seed: int | None = None,
                 checkpoint: str | Path | None = None, video: str | Path | None = None,
                 torch_threads: int = 1) -> EvalReport:
    """Run ``episodes`` greedy episodes of the saved policy (and optionally a video)."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes={episodes!r} must be an integer >= 1")
    torch.set_num_threads(torch_threads)
    cfg, learner, counters = load_policy(run_dir, checkpoint=checkpoint, backend=backend,
                                         env_options=env_options)
    seed = cfg.seed if seed is None else seed
    env = make_env(cfg)
    results = [greedy_episode(learner, env, derive_seed(seed, CLI_EVAL_STREAM, k))
               for k in range(episodes)]
    env.close()
    report = EvalReport(
        run_dir=str(run_dir), checkpoint=counters["checkpoint"],
        trained_episodes=int(counters["episode"]), env=cfg.env, backend=cfg.backend,
        env_options=dict(cfg.env_options), episodes=episodes, gamma=cfg.gamma,
        discounted=[r.discounted(cfg.gamma) for r in results],
        returns=[r.episode_return for r in results],
        ticks=[r.ticks for r in results], terminated=[r.terminated for r in results],
    )
    if video is not None:
        from eval.video import record_greedy_video  # the renderer

        record_greedy_video(learner, cfg, video, seed=derive_seed(seed, CLI_EVAL_STREAM, 0))
    return report


def write_report(report: EvalReport, path: str | Path) -> Path:
    """Write the report as JSON."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report.to_dict(), indent=2))
    return path
