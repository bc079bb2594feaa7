"""Rendering throughput: frames per second including overlays and video encoding."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from macmujoco.render.overlay import AgentLabel, draw_overlay
from macmujoco.render.renderer import OffscreenRenderer
from macmujoco.render.video import VideoWriter
from macmujoco.sim.compose import WorldBuilder


def measure_render_fps(model: mujoco.MjModel, data: mujoco.MjData, width: int, height: int,
                       n_frames: int, with_overlay: bool = True, encode: bool = True, *,
                       camera: str | int | None = None, steps_per_frame: int = 0,
                       fast: bool = True) -> float:
    """Frames per second (wall clock) of render [+ overlay] [+ MP4 encoding].

    See :func:`measure_render_cost` for the arguments.
    """
    return n_frames / measure_render_cost(
        model, data, width, height, n_frames, with_overlay, encode, camera=camera,
        steps_per_frame=steps_per_frame, fast=fast)[0]


def _cpu_seconds() -> float:
    t = os.times()  # children (ffmpeg) at clock-tick resolution; this process precisely
    return time.process_time() + t.children_user + t.children_system


def measure_render_cost(model: mujoco.MjModel, data: mujoco.MjData, width: int, height: int,
                        n_frames: int, with_overlay: bool = True, encode: bool = True, *,
                        camera: str | int | None = None, steps_per_frame: int = 0,
                        fast: bool = True) -> tuple[float, float]:
    """(wall seconds, CPU seconds) to render [+ overlay] [+ encode] ``n_frames`` frames.

    CPU seconds count every thread of this process (the Mesa llvmpipe rasteriser
    threads included) and the ffmpeg encoder process: unlike the wall time, they barely
    change when other processes compete for the cores.

    The timed loop renders ``n_frames`` frames of ``width`` x ``height`` pixels from
    ``camera`` (None: the free camera), draws a two-robot overlay (labels, tick, return)
    when ``with_overlay``, and streams them to an H.264 MP4 in a temporary directory
    when ``encode``; the time to finish the file is included. Context creation and one
    warm-up frame are not timed. ``data`` is not modified: frames come from a copy,
    which is advanced by ``steps_per_frame`` ``mj_step`` calls between frames (untimed)
    so that a moving scene is encoded; 0 renders the given state every time.
    """
    if isinstance(n_frames, bool) or not isinstance(n_frames, int) or n_frames < 1:
        raise ValueError(f"n_frames={n_frames!r} must be an integer >= 1")
    if isinstance(steps_per_frame, bool) or not isinstance(steps_per_frame, int) \
            or steps_per_frame < 0:
        raise ValueError(f"steps_per_frame={steps_per_frame!r} must be an integer >= 0")
    d = mujoco.MjData(model)
    mujoco.mj_copyData(d, model, data)
    mujoco.mj_forward(model, d)
    labels = [AgentLabel("robot_0", "Move_to_big_box(0)", "running"),
              AgentLabel("robot_1", "Push", "succeeded")]
    with OffscreenRenderer(model, width, height, camera=camera, fast=fast) as renderer, \
            tempfile.TemporaryDirectory(prefix="macmujoco_renderbench_") as tmp:
        frame = np.empty((renderer.height, renderer.width, 3), np.uint8)
        renderer.render(d, out=frame)  # warm-up: first draw uploads meshes/textures
        video = VideoWriter(Path(tmp) / "bench.mp4", fps=30) if encode else None
        untimed = untimed_cpu = 0.0
        start, start_cpu = time.perf_counter(), _cpu_seconds()
        for i in range(n_frames):
            if steps_per_frame:
                t, c = time.perf_counter(), _cpu_seconds()
                mujoco.mj_step(model, d, nstep=steps_per_frame)
                untimed += time.perf_counter() - t
                untimed_cpu += _cpu_seconds() - c
            renderer.render(d, out=frame)
            out = frame
            if with_overlay:
                out = draw_overlay(frame, labels, tick=i, episode_return=-0.1 * i, copy=False)
            if video is not None:
                video.write(out)
        if video is not None:
            video.close()
        elapsed = time.perf_counter() - start - untimed
        cpu = _cpu_seconds() - start_cpu - untimed_cpu
    return elapsed, cpu


def _arena() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Two TurtleBots in a 4 m x 4 m walled arena (the sim benchmark's scene)."""
    builder = WorldBuilder(size=(4.0, 4.0))
    builder.add_robot("tb0", (1.0, 1.0, 0.0))
    builder.add_robot("tb1", (3.0, 1.5, 1.57))
    model = builder.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def main(argv: list[str] | None = None) -> int:
    """``python -m macmujoco.render``: render fps of the two-TurtleBot arena (JSON)."""
    p = argparse.ArgumentParser(prog="python -m macmujoco.render",
                                description="Offscreen render fps (render + overlay + MP4).")
    p.add_argument("--frames", type=int, default=200, help="frames per measurement")
    p.add_argument("--repeats", type=int, default=3, help="measurements per setting (median)")
    p.add_argument("--camera", default="overview", help="arena camera (overview, perspective)")
    args = p.parse_args(argv)
    model, data = _arena()
    out: dict[str, float] = {"cpu_cores": float(os.cpu_count() or 0),
                             "load_average_1min": round(os.getloadavg()[0], 2)}
    n = args.frames
    for w, h in ((320, 240), (640, 480)):
        for key, ov, enc in (("_render_only", False, False), ("", True, True)):
            runs = [measure_render_cost(model, data, w, h, n, ov, enc, camera=args.camera)
                    for _ in range(args.repeats)]
            fps = sorted(n / wall for wall, _ in runs)
            name = f"render_fps_{w}x{h}{key}"
            out[name] = round(float(np.median(fps)), 1)
            out[name + "_max"] = round(fps[-1], 1)
            out[f"render_cpu_ms_per_frame_{w}x{h}{key}"] = round(
                float(np.median([1e3 * cpu / n for _, cpu in runs])), 2)
    print(json.dumps(out, indent=2))
    return 0
