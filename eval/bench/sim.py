"""Simulation benchmarks: ``python -m eval.bench.sim [--json PATH]``.

Default (no ``--env``): the simulation core, in one process on one core, with two
TurtleBots patrolling an arena under :class:`~macmujoco.controllers.mobile.GoToPose`:

``mj_steps_per_s``, ``real_time_factor``
    raw physics: the recorded wheel commands of the controller run replayed with
    ``k`` physics steps per control period (``mj_step2``, ``mj_step(nstep=k - 1)``,
    ``mj_step1``: :func:`eval.bench.env_speed.replay`; same trajectory, no
    controllers, no checks);
``overhead_ratio``
    wall time of the full loop (``Simulation.run_tick`` with both controllers,
    instability checks, controller restarts at tick boundaries) divided by the raw
    replay's wall time for the same simulated time (goal: <= 1.3);
``render_fps_320x240``, ``render_fps_640x480``
    offscreen frames per second from the ``overview`` camera including the overlay
    and H.264 encoding (:func:`macmujoco.render.measure_render_fps`).

Physics and controller timings are process CPU time (one thread, so the wall time of
an unloaded core; the machine is shared), best of ``--repeats`` runs; render timings
are wall time (software OpenGL may use several threads). With
``--env ENV_ID`` the tick rate of an environment is measured instead, by the function
registered for ``--backend`` and the env in :data:`ENV_BENCHES` (each domain's benchmark
lives in its own module and receives the parsed arguments), e.g.
``python -m eval.bench.sim --env BoxPushing-v0 --grid-size 10`` or
``python -m eval.bench.sim --env BoxPushing-v0 --backend abstract``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

import macmujoco  # noqa: F401  (selects the headless GL backend before mujoco loads)
from eval.bench.env_speed import Recorder, replay
from eval.bench.report import header, print_table, write_json
from macmujoco.controllers.mobile import GoToPose
from macmujoco.domains import DOMAINS
from macmujoco.sim import DEFAULT_CLOCKS, Simulation, WorldBuilder

#: backend -> env id ("*": any) -> "module:function(args) -> dict" measuring the tick
#: rate of ``--env`` (each domain's descriptor names its MuJoCo benchmark).
ENV_BENCHES: dict[str, dict[str, str]] = {
    "abstract": {"*": "eval.bench.abstract_speed:measure"},
    "mujoco": {env_id: d.bench for env_id, d in DOMAINS.items() if d.bench},
}
#: per backend: default ``--ticks`` and ``--repeats`` of the environment benchmarks.
ENV_DEFAULTS = {"abstract": (200_000, 3), "mujoco": (500, 3)}

#: the clocks of the core benchmark (s): the defaults of macmujoco.sim.Simulation.
CLOCKS = dict(DEFAULT_CLOCKS)

#: patrol loops (x m, y m, final yaw rad) of the two robots in a 5 m x 5 m arena.
PATROLS = (
    [(1.0, 1.0, 0.0), (4.0, 1.0, math.pi / 2), (4.0, 2.0, math.pi), (1.0, 2.0, -math.pi / 2)],
    [(4.0, 4.0, math.pi), (1.0, 4.0, -math.pi / 2), (1.0, 3.0, 0.0), (4.0, 3.0, math.pi / 2)],
)


def bench_world(**clocks: float) -> Simulation:
    """The benchmark scene: a 5 m x 5 m arena with TurtleBots ``tb0`` and ``tb1``."""
    world = WorldBuilder(size=(5.0, 5.0))
    world.add_robot("tb0", PATROLS[0][-1])
    world.add_robot("tb1", PATROLS[1][-1])
    return world.build(**{**CLOCKS, **clocks})


class _Patrol:
    """Restarts a GoToPose to the next waypoint whenever the last one ended."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        self.robots = [sim.robot("tb0"), sim.robot("tb1")]
        self.next = [0, 0]
        self.controllers = [self._new(i) for i in range(2)]
        self.finished = 0

    def _new(self, i: int) -> GoToPose:
        wp = PATROLS[i][self.next[i]]
        self.next[i] = (self.next[i] + 1) % len(PATROLS[i])
        return GoToPose(self.robots[i], wp, cruise_speed=0.6).start(self.sim)

    def after_tick(self) -> None:
        for i, c in enumerate(self.controllers):
            if c.done:
                self.finished += 1
                self.controllers[i] = self._new(i)


#: CPU time of this process (s): unlike wall time it does not count the time other
#: processes on the shared machine take from us; physics and controllers run on one
#: thread, so for them it equals the wall time of an unloaded core.
_clock = time.process_time


def measure_core(seconds: float = 30.0, repeats: int = 15) -> dict[str, Any]:
    """Raw physics rate, real-time factor and controller-loop overhead (see module doc)."""
    sim = bench_world()
    ticks = max(1, round(seconds / sim.decision_tick))
    d = sim.data
    n_ctrl = ticks * sim.controls_per_tick
    k = sim.substeps

    loop_times, raw_times, identical = [], [], True
    for _ in range(repeats):
        sim.reset(0)
        patrol = _Patrol(sim)
        initial = sim.get_state()
        # full loop: controllers, checks, restarts
        t0 = _clock()
        for _ in range(ticks):
            sim.run_tick(patrol.controllers)
            patrol.after_tick()
        loop_times.append(_clock() - t0)
        final = d.qpos.copy()
        goals = patrol.finished

        # record the commands of the same run (untimed) for the raw replay
        sim.set_state(initial)
        patrol = _Patrol(sim)
        recorder = Recorder(sim)
        sim.control_hooks.append(recorder)
        for _ in range(ticks):
            sim.run_tick(patrol.controllers)
            patrol.after_tick()
        sim.control_hooks.clear()

        # raw: the same commands, k physics steps per control period
        raw, qpos = replay(sim, [(initial, recorder.rows)])
        raw_times.append(raw)
        identical &= bool(np.allclose(qpos, final, atol=1e-6))

    n_steps = n_ctrl * k
    loop, raw = min(loop_times), min(raw_times)
    return {
        "mj_steps_per_s": n_steps / raw,
        "real_time_factor": ticks * sim.decision_tick / raw,
        "overhead_ratio": loop / raw,
        "loop_real_time_factor": ticks * sim.decision_tick / loop,
        "python_us_per_control_update": 1e6 * (loop - raw) / n_ctrl,
        "simulated_s": ticks * sim.decision_tick,
        "goals_reached_per_run": goals,
        "replay_matches_loop": identical,
        **CLOCKS,
    }


def measure_render(frames: int = 60, repeats: int = 3) -> dict[str, float]:
    """Render fps at 320x240 and 640x480: ``overview`` camera, overlay and H.264 encoding.

    The pipeline of :func:`macmujoco.render.measure_render_fps` (``OffscreenRenderer``,
    ``draw_overlay``, ``VideoWriter``) on the benchmark scene while the robots drive
    (one control period of physics between frames, untimed), with MuJoCo's rangefinder
    ray visualisation off as in rollout videos (the rays are a debugging aid). Wall
    clock (software OpenGL and the encoder use other threads/processes), best of
    ``repeats`` videos of ``frames`` frames each.
    """
    import tempfile

    from macmujoco.render import AgentLabel, OffscreenRenderer, VideoWriter, draw_overlay

    sim = bench_world()
    labels = [AgentLabel("tb0", "Go_to_WS", "running"), AgentLabel("tb1", "Get_Tool", "succeeded")]
    out = {}
    for w, h in ((320, 240), (640, 480)):
        best = 0.0
        with OffscreenRenderer(sim.model, w, h, camera="overview") as renderer:
            renderer.option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = 0
            frame = np.empty((h, w, 3), np.uint8)
            renderer.render(sim.data, out=frame)  # warm-up (context, textures)
            for _ in range(repeats):
                sim.reset(0)
                for r in sim.robots.values():
                    r.set_twist(0.5, 0.4)
                with tempfile.TemporaryDirectory(prefix="macmujoco_bench_") as tmp:
                    video = VideoWriter(Path(tmp) / "bench.mp4", fps=30)
                    untimed = 0.0
                    start = time.perf_counter()
                    for i in range(frames):
                        t = time.perf_counter()
                        sim.step_control()
                        untimed += time.perf_counter() - t
                        renderer.render(sim.data, out=frame)
                        draw_overlay(frame, labels, tick=i, episode_return=-0.1 * i, copy=False)
                        video.write(frame)
                    video.close()  # finishing the file is timed too
                    best = max(best, frames / (time.perf_counter() - start - untimed))
        out[f"render_fps_{w}x{h}"] = best
    return out


def _env_bench(backend: str, env_id: str) -> Callable[[argparse.Namespace], dict]:
    """The benchmark function registered for ``backend`` and ``env_id``."""
    if backend not in ENV_BENCHES:
        raise ValueError(f"unknown backend {backend!r}; available: {sorted(ENV_BENCHES)}")
    table = ENV_BENCHES[backend]
    target = table.get(env_id) or table.get("*")
    if target is None:
        raise ValueError(
            f"no {backend!r} benchmark for {env_id!r} yet; available: {sorted(table)}")
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m eval.bench.sim", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    p.add_argument("--seconds", type=float, default=30.0,
                   help="simulated seconds per core run (default 30)")
    p.add_argument("--repeats", type=int, default=None,
                   help="runs per timing, the best counts (default 15; --env: 3)")
    p.add_argument("--frames", type=int, default=60, help="frames per render video (3 videos)")
    p.add_argument("--no-render", action="store_true", help="skip the render measurements")
    g = p.add_argument_group("environment tick rates (instead of the core benchmark)")
    g.add_argument("--env", help="environment id, e.g. BoxPushing-v0")
    g.add_argument("--backend", default="mujoco", help="mujoco (default) or abstract")
    g.add_argument("--grid-size", type=int, default=None, help="domain grid size option")
    g.add_argument("--ticks", type=int, default=None,
                   help="ticks per policy measurement (default: 500 mujoco, 200000 abstract)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.env or args.backend == "abstract":
        ticks, repeats = ENV_DEFAULTS.get(args.backend, (500, 3))
        args.ticks = ticks if args.ticks is None else args.ticks
        args.repeats = repeats if args.repeats is None else args.repeats
    elif args.repeats is None:
        args.repeats = 15
    if args.seconds <= 0 or args.repeats < 1 or args.frames < 1 or (args.ticks or 1) < 1:
        print("error: --seconds must be > 0; --repeats, --frames, --ticks >= 1", file=sys.stderr)
        return 2
    results: dict[str, Any] = header()
    if args.backend == "abstract" and not args.env:
        # The reference dynamics have no physics to time: measure every abstract domain.
        from eval.bench.abstract_speed import measure_all

        results["abstract_ticks_per_s"] = measure_all(
            ticks=args.ticks or ENV_DEFAULTS["abstract"][0],
            repeats=args.repeats if args.repeats is not None else ENV_DEFAULTS["abstract"][1])
    elif args.env:
        try:
            results.update(_env_bench(args.backend, args.env)(args))
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    else:
        results.update(measure_core(args.seconds, args.repeats))
        if not args.no_render:
            results.update(measure_render(args.frames, min(args.repeats, 3)))
    print_table(results)
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
