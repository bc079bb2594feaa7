"""Fetch arm benchmark: ``python -m eval.bench.fetch_arm [--seeds N] [--json PATH]``.

A Warehouse-like tool station (7 m x 5 m room, the Fetch at (0.9, 1.8) facing east, the
table with three tools on their storage spots, TurtleBots ``tb0`` / ``tb1`` stopped at
the two pass spots) runs, per seed, the Fetch's Warehouse motions back to back:

``search``  Search_Tool(i): :class:`~macmujoco.controllers.arm.PickPlace` of tool i from
            its storage spot to a free waiting spot (tools 0 and 1, then tool 2);
``pass``    Pass_to_T(j): :class:`~macmujoco.controllers.arm.PassToBasket` of the first
            waiting tool into TurtleBot j's basket (j = 0 then 1).

Each seed jitters the tools on their spots (1 cm, 0.08 rad) and where each TurtleBot
stopped (3 cm, 0.1 rad). Reported: every motion's status and duration (simulated s and
decision ticks at 1 s, counting the tick in which it ends), their distribution per
kind, and the cost: process CPU time of the whole loop (controllers, checks) against a
replay of the same ``ctrl`` sequence with raw ``mj_step`` (``overhead_ratio``), and
simulated ticks per CPU second.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import mujoco
import numpy as np

import macmujoco  # noqa: F401
from eval.bench.env_speed import replay
from eval.bench.report import write_json
from macmujoco.controllers.arm import PassToBasket, PickPlace
from macmujoco.domains.warehouse.tool_table import add_tool_station, jitter_tools
from macmujoco.sim import WorldBuilder

FETCH_POSE = (0.9, 1.8, 0.0)


def build(**clocks: Any):
    """The benchmark station: (Simulation, ToolStation)."""
    builder = WorldBuilder(size=(7.0, 5.0), name="fetch_bench")
    station = add_tool_station(builder, FETCH_POSE)
    for j, (x, y, yaw) in enumerate(station.pass_spots):
        builder.add_robot(f"tb{j}", (x, y, yaw), kind="turtlebot")
    return builder.build(**clocks), station


def episode(sim, station, seed: int, record: list | None = None) -> list[dict]:
    """Run the five motions for ``seed``; returns one dict per motion."""
    rng = sim.reset(seed)
    jitter_tools(sim, station, rng)
    for j, (x, y, yaw) in enumerate(station.pass_spots):
        dx, dy = rng.uniform(-0.03, 0.03, 2)
        sim.set_robot_pose(f"tb{j}", x + dx, y + dy, yaw + rng.uniform(-0.1, 0.1))
    fetch = sim.robot(station.fetch)
    fetch.hold()  # reset zeroed the servo targets
    mujoco.mj_forward(sim.model, sim.data)
    if record is not None:
        record.append(sim.get_state())
    waiting: list[str | None] = [None, None]
    out = []

    def run(kind: str, ctrl) -> None:
        ctrl.start(sim)
        ticks = 0
        while not ctrl.done and ticks < 12:
            for _ in range(sim.controls_per_tick):
                if not ctrl.done:
                    ctrl.update(sim)
                if record is not None:
                    record.append(sim.data.ctrl.copy())
                sim.step_control()
            if not ctrl.done:
                ctrl.poll(sim)
            ticks += 1
        out.append({"kind": kind, "status": ctrl.status.value, "reason": ctrl.reason,
                    "seconds": round(ctrl.elapsed, 3), "ticks": ticks})

    def search(i: int) -> None:
        spot = waiting.index(None)
        x, y, _ = station.waiting[spot]
        run("search", PickPlace(fetch, station.tools[i], (x, y, station.rest_height(i))))
        waiting[spot] = station.tools[i]

    def pass_to(j: int) -> None:
        spot = next(k for k, t in enumerate(waiting) if t is not None)
        basket = sim.data.site_xpos[sim.index.id("site", f"tb{j}/basket")].copy()
        run("pass", PassToBasket(fetch, waiting[spot], basket))
        waiting[spot] = None

    search(0)
    search(1)
    pass_to(0)
    pass_to(1)
    search(2)
    return out


def replay_cost(sim, record: list) -> float:
    """CPU seconds of raw ``mj_step`` replaying a recorded episode: its start state, then
    its ``ctrl`` sequence, ``substeps`` physics steps per control period
    (:func:`eval.bench.env_speed.replay`)."""
    return replay(sim, [(record[0], record[1:])])[0]


def summarize(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {"n": int(a.size), "mean": round(float(a.mean()), 3), "std": round(float(a.std()), 3),
            "min": round(float(a.min()), 3), "p50": round(float(np.median(a)), 3),
            "max": round(float(a.max()), 3)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8, help="episodes (seeds 0..N-1)")
    ap.add_argument("--physics-timestep", type=float, default=0.01)
    ap.add_argument("--control-period", type=float, default=0.1)
    ap.add_argument("--json", default=None, help="write the results here")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        raise SystemExit(f"--seeds={args.seeds} must be >= 1")
    sim, station = build(physics_timestep=args.physics_timestep,
                         control_period=args.control_period)
    motions, loop_cpu, raw_cpu, sim_ticks = [], 0.0, 0.0, 0
    for seed in range(args.seeds):
        rec: list = []
        t = time.process_time()
        res = episode(sim, station, seed, rec)
        loop_cpu += time.process_time() - t
        raw_cpu += replay_cost(sim, rec)
        sim_ticks += (len(rec) - 1) // sim.controls_per_tick
        for r in res:
            r["seed"] = seed
        motions += res
    report: dict[str, Any] = {"clocks": {"physics_timestep": sim.physics_timestep,
                                         "control_period": sim.control_period,
                                         "decision_tick": sim.decision_tick}}
    for kind in ("search", "pass"):
        rows = [r for r in motions if r["kind"] == kind]
        ok = [r for r in rows if r["status"] == "succeeded"]
        report[kind] = {"succeeded": f"{len(ok)}/{len(rows)}",
                        "seconds": summarize([r["seconds"] for r in ok]) if ok else None,
                        "ticks": summarize([r["ticks"] for r in ok]) if ok else None,
                        "tick_histogram": {str(t): sum(r["ticks"] == t for r in ok)
                                           for t in sorted({r["ticks"] for r in ok})}}
    report["failures"] = [r for r in motions if r["status"] != "succeeded"]
    report["cost"] = {"sim_ticks": sim_ticks, "loop_cpu_s": round(loop_cpu, 3),
                      "raw_mj_step_cpu_s": round(raw_cpu, 3),
                      "ticks_per_cpu_s": round(sim_ticks / loop_cpu, 1),
                      "raw_ticks_per_cpu_s": round(sim_ticks / raw_cpu, 1),
                      "overhead_ratio": round(loop_cpu / raw_cpu, 3)}
    text = json.dumps(report, indent=2)
    print(text)
    write_json(args.json, report)
    return 0 if not report["failures"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
