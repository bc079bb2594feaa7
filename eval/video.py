"""Videos of greedy episodes of a trained learner, with the standard rollout overlay.

The episode is recorded by :func:`macmujoco.policies.recording.record_video` (the same
code as ``macmujoco rollout``) with the learner acting greedily as a policy
(:class:`learners.rollout.GreedyPolicy`). On MuJoCo backends frames are also captured
inside every decision tick and the video plays in simulated real time; on abstract
backends one frame per tick at the env's ``render_fps``. :func:`final_video` is the
end-of-run output that ``macmujoco train`` hands the trainer (``final.mp4``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from learners.config import Config
from learners.rollout import VIDEO_STREAM, GreedyPolicy, derive_seed
from learners.run_env import make_env
from macmujoco.policies.recording import record_video
from macmujoco.render.video import check_video_path


def record_greedy_video(learner: Any, cfg: Config, path: str | Path, *,
                        seed: int | None = None, backend: str | None = None,
                        env_options: dict | None = None, fps: float | None = None,
                        title: str | None = None) -> Path:
    """Render one greedy episode of ``learner`` into ``path`` (.mp4/.gif); return the path.

    ``seed``: the episode's env seed (default ``derive_seed(cfg.seed, 3, 0)``);
    ``backend``/``env_options``: run on another backend or with changed options;
    ``fps``: playback rate (default: simulated real time, or the env's ``render_fps``).
    """
    path = check_video_path(path)
    env = make_env(cfg, backend=backend, env_options=env_options, render_mode="rgb_array")
    try:
        s = derive_seed(cfg.seed, VIDEO_STREAM, 0) if seed is None else seed
        record_video(env, GreedyPolicy(learner), s, path, fps=fps,
                     title=title or f"{cfg.algo} greedy [{backend or cfg.backend}]")
    finally:
        env.close()
    return path


def final_video(trainer: Any) -> Path:
    """End-of-run output of a :class:`learners.train.Trainer`: ``final.mp4``, a greedy
    episode of the final policy (on ``cfg.video_backend`` when set)."""
    return record_greedy_video(trainer.learner, trainer.cfg, trainer.run_dir / "final.mp4",
                               backend=trainer.cfg.video_backend)
