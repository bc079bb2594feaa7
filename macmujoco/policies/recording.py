"""Videos of episodes: any policy's episode rendered with the standard overlay.

:func:`record_video` runs one episode (:func:`macmujoco.policies.run_episode`, the loop
every rollout runs) with frames from ``env.render()`` (the env is created with
``render_mode="rgb_array"``), each agent's macro-action and status, the tick and the
return so far drawn on them (:func:`~macmujoco.render.overlay.draw_overlay`). For
MuJoCo environments whose simulation exposes control hooks (``env.sim.control_hooks``)
frames are also captured inside each decision tick (about 10 per tick,
:func:`frames_per_tick`), so the video plays in simulated real time; otherwise one frame
per tick at the env's ``render_fps``. The last frame is held for :data:`HOLD_LAST_S`.
Used by ``macmujoco rollout`` (scripted policies) and :mod:`eval.video` (learners).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from macmujoco.policies.episode import EpisodeResult, run_episode
from macmujoco.render.overlay import AgentLabel, agent_labels, draw_overlay
from macmujoco.render.video import VideoWriter

#: seconds the last frame of a video is held
HOLD_LAST_S = 1.0


def fit_frame(frame: np.ndarray, size: tuple[int, int],
              background: tuple[int, int, int] = (40, 40, 40)) -> np.ndarray:
    """Scale ``frame`` to fit ``size`` (width, height px) keeping its aspect ratio,
    centred on a ``background`` canvas (letterbox)."""
    w, h = size
    fh, fw = frame.shape[:2]
    if (fw, fh) == (w, h):
        return frame
    from PIL import Image

    scale = min(w / fw, h / fh)
    nw, nh = max(1, int(round(fw * scale))), max(1, int(round(fh * scale)))
    resample = Image.Resampling.BILINEAR if scale < 1 else Image.Resampling.NEAREST
    scaled = np.asarray(Image.fromarray(frame).resize((nw, nh), resample))
    out = np.empty((h, w, 3), np.uint8)
    out[:] = background
    y0, x0 = (h - nh) // 2, (w - nw) // 2
    out[y0:y0 + nh, x0:x0 + nw] = scaled
    return out


class FrameSink:
    """Overlays frames and streams them to a video; one instance per recorded episode."""

    def __init__(self, env: Any, path: Path, fps: float, size: tuple[int, int] | None,
                 title: str) -> None:
        self.env, self.size, self.title = env, size, title
        self.writer = VideoWriter(path, fps=fps)
        self.last: np.ndarray | None = None

    def emit(self, labels: list, tick: int, ret: float) -> None:
        frame = self.env.render()
        if frame is None:
            raise RuntimeError("env.render() returned None although render_mode='rgb_array'")
        frame = np.asarray(frame)
        if self.size is not None:
            frame = fit_frame(frame, self.size)
        frame = draw_overlay(frame, labels, tick=tick, episode_return=ret, lines=[self.title])
        self.writer.write(frame)
        self.last = frame

    def close(self, hold_frames: int) -> Path:
        for _ in range(hold_frames):
            self.writer.write(self.last)
        return self.writer.close()


def sim_of(env: Any) -> Any | None:
    """The env's simulation when it offers control hooks (MuJoCo backends), else None."""
    sim = getattr(env, "sim", None)
    if sim is not None and isinstance(getattr(sim, "control_hooks", None), list) \
            and int(getattr(sim, "controls_per_tick", 0)) >= 1:
        return sim
    return None


def frames_per_tick(env: Any, requested: int | None) -> int:
    """Frames recorded per decision tick: 1 without sim hooks, else a divisor of the
    control updates per tick (default: as close to 10 as possible)."""
    sim = sim_of(env)
    n = int(sim.controls_per_tick) if sim is not None else 1
    if requested is not None:
        if requested < 1 or n % requested:
            divisors = [k for k in range(1, n + 1) if n % k == 0]
            raise ValueError(
                f"--frames-per-tick {requested} is not allowed for this env; choose one of "
                f"{divisors} (divisors of its {n} control updates per tick)"
            )
        return requested
    return min((k for k in range(1, n + 1) if n % k == 0), key=lambda k: (abs(k - 10), k))


def record_episode(env: Any, policy: Any, seed: int, *, sink: FrameSink,
                   per_tick: int = 1) -> EpisodeResult:
    """Run one episode of ``policy`` from ``env.reset(seed=seed)`` into ``sink``: frames
    at reset, ``per_tick - 1`` times inside every tick (through ``env.sim.control_hooks``)
    and after every tick."""
    agents = list(env.possible_agents)
    sim = sim_of(env)
    in_tick = sim is not None and per_tick > 1
    every = int(sim.controls_per_tick) // per_tick if in_tick else 0
    counter = {"n": 0}
    running: list = []
    current: list[EpisodeResult] = []  # the episode being run, once reset

    def hook(_sim: Any) -> None:
        counter["n"] += 1
        if counter["n"] % every == 0 and counter["n"] < every * per_tick:
            sink.emit(running, current[0].ticks, current[0].episode_return)

    def on_step(result: EpisodeResult, infos: dict) -> None:
        sink.emit(agent_labels(env, infos), result.ticks, result.episode_return)
        if not current:  # just reset: frames inside the ticks from now on
            current.append(result)
            if in_tick:
                sim.control_hooks.append(hook)

    def on_act(actions: dict, infos: dict) -> None:
        counter["n"] = 0
        running[:] = [
            AgentLabel(a, env.action_names[i][
                int(actions[a]) if infos[a]["mac_done"] else int(infos[a]["cur_mac"])
            ], "running")
            for i, a in enumerate(agents)
        ]

    try:
        return run_episode(env, policy, seed, on_step=on_step,
                           on_act=on_act if in_tick else None)
    finally:
        if in_tick and hook in sim.control_hooks:
            sim.control_hooks.remove(hook)


@dataclass(frozen=True)
class Video:
    """A written video: its path, frame count and playback rate."""

    path: Path
    frames: int
    fps: float


def record_video(env: Any, policy: Any, seed: int, path: str | Path, *, title: str,
                 fps: float | None = None, size: tuple[int, int] | None = None,
                 per_tick: int | None = None) -> tuple[EpisodeResult, Video]:
    """Render one episode of ``policy`` in ``env`` (created with
    ``render_mode="rgb_array"``) into ``path`` (.mp4/.gif).

    ``fps``: playback rate (default: simulated real time, or the env's ``render_fps``);
    ``size``: scale the env's frames to (width, height) px; ``per_tick``: frames per
    decision tick (:func:`frames_per_tick`). An episode that raises leaves no file.
    """
    per_tick = frames_per_tick(env, per_tick)
    if fps is None:
        sim = sim_of(env)
        fps = per_tick / float(sim.decision_tick) if sim is not None else \
            float(env.metadata.get("render_fps", 4))
    sink = FrameSink(env, Path(path), float(fps), size, title)
    try:
        result = record_episode(env, policy, seed, sink=sink, per_tick=per_tick)
    except BaseException:
        sink.writer.abort()
        raise
    written = sink.close(max(1, int(round(HOLD_LAST_S * sink.writer.fps))))
    return result, Video(written, sink.writer.n_frames, sink.writer.fps)
