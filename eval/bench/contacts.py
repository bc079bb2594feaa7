"""Contact artefacts under a random policy: ``python -m eval.bench.contacts``.

Per domain (``--envs``; Box Pushing at ``--grid-size``), ``--episodes`` random-policy
episodes (seeds 0, 1, ...), checked after every control update's physics:

``tilted``
    episodes in which a TurtleBot's up axis leaned more than ``--max-tilt`` degrees
    (30) from the vertical: nothing in these scenes pushes a robot but other robots
    and the objects it drives into, so such a tilt is an artefact;
``deep``
    episodes with a contact deeper than ``--max-depth`` m (0.01) between any two geoms;
``robot_deep``
    of those, episodes with such a contact involving a robot's geom (TurtleBot or
    Fetch: the robot-robot and robot-object contacts issue 15 names), with
    ``worst_robot_depth_m`` the deepest robot contact seen;
``unstable``
    episodes with a :class:`~macmujoco.errors.SimulationInstabilityError` (MuJoCo
    warnings such as ``mjWARN_BADQACC``, non-finite accelerations), which the env ends
    truncated with ``infos[agent]["unstable"]``;

with the worst tilt (degrees) and depth (m) seen, ``deep_seeds`` (seed, depth m and the
two geoms of each deep episode's deepest contact), the ticks run and the CPU seconds.
``--human-hand servo`` measures the Warehouse with its servo-driven human hand.
``--max-seconds`` stops a domain early (the episodes run are reported).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from typing import Any

import macmujoco
from eval.bench.report import header, print_table, write_json
from macmujoco.domains.warehouse.scene import HUMAN_HANDS
from macmujoco.errors import SimulationInstabilityError
from macmujoco.policies import make_policy
from macmujoco.policies.episode import run_episode

ENVS = ("BoxPushing-v0", "WarehouseToolDelivery-v0", "CaptureTarget-v0")


class _Watch:
    """A control hook recording the worst TurtleBot tilt (rad) and contact depth (m)."""

    def __init__(self, sim: Any) -> None:
        self.robots = [r for r in sim.robots.values() if r.kind == "turtlebot"]
        self.robot_geoms = frozenset().union(*(r.geom_ids for r in sim.robots.values()))
        self.tilt = 0.0
        self.depth = 0.0
        self.robot_depth = 0.0  # the deepest contact involving a robot's geom (m)
        self.pair = ("", "")  # names of the geoms of the deepest contact

    def __call__(self, sim: Any) -> None:
        for r in self.robots:
            t = r.tilt()
            if t > self.tilt:
                self.tilt = t
        d = sim.data
        n = d.ncon
        if n:
            dist = d.contact.dist[:n]
            k = int(dist.argmin())
            deepest = -float(dist[k])
            if deepest > self.depth:
                self.depth = deepest
                self.pair = tuple(sim.model.geom(int(g)).name for g in d.contact.geom[k])
            if deepest > self.robot_depth:  # only then can a robot contact beat it
                mine = self.robot_geoms
                for (a, b), depth in zip(d.contact.geom[:n].tolist(), (-dist).tolist()):
                    if depth > self.robot_depth and (a in mine or b in mine):
                        self.robot_depth = depth


def measure(env_id: str, episodes: int, *, grid_size: int = 6, max_tilt: float = 30.0,
            max_depth: float = 0.01, max_seconds: float = math.inf,
            human_hand: str = "mocap") -> dict[str, Any]:
    """The figures of the module docstring for one domain (tilt in degrees, depth in m);
    ``human_hand``: the Warehouse's (``WarehouseEnv(human_hand=...)``)."""
    kwargs: dict[str, Any] = {"grid_size": grid_size} if env_id == "BoxPushing-v0" else {}
    if env_id == "WarehouseToolDelivery-v0":
        kwargs["human_hand"] = human_hand
    env = macmujoco.make(env_id, **kwargs)
    policy = make_policy("random", env)
    out = {"env": env_id, **kwargs, "physics_timestep": env.sim.physics_timestep,
           "episodes": 0, "ticks": 0, "tilted": 0, "deep": 0, "robot_deep": 0, "unstable": 0,
           "worst_tilt_deg": 0.0, "worst_depth_m": 0.0, "worst_robot_depth_m": 0.0,
           "deep_seeds": []}
    t0 = time.process_time()
    for seed in range(episodes):
        if time.process_time() - t0 > max_seconds:
            break
        watch = _Watch(env.sim)
        env.sim.control_hooks.append(watch)
        unstable: list[str] = []

        def note(_result: Any, infos: dict, unstable: list[str] = unstable) -> None:
            unstable.extend(env.reason(a) for a, i in infos.items() if "unstable" in i)

        try:
            with warnings.catch_warnings():  # counted here, not printed per episode
                warnings.simplefilter("ignore", RuntimeWarning)
                out["ticks"] += run_episode(env, policy, seed, on_step=note).ticks
        except SimulationInstabilityError:  # pragma: no cover - the env ends such ticks
            unstable.append("raised")
        finally:
            env.sim.control_hooks.remove(watch)
        out["unstable"] += bool(unstable)
        tilt = math.degrees(watch.tilt)
        out["tilted"] += tilt > max_tilt
        if watch.depth > max_depth:
            out["deep"] += 1
            out["deep_seeds"].append([seed, round(watch.depth, 4), *watch.pair])
        out["robot_deep"] += watch.robot_depth > max_depth
        out["worst_robot_depth_m"] = max(out["worst_robot_depth_m"], watch.robot_depth)
        out["worst_tilt_deg"] = max(out["worst_tilt_deg"], tilt)
        out["worst_depth_m"] = max(out["worst_depth_m"], watch.depth)
        out["episodes"] += 1
    out["cpu_s"] = time.process_time() - t0
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench.contacts",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", default=",".join(ENVS), help="comma-separated env ids")
    p.add_argument("--episodes", type=int, default=1000, help="episodes per domain")
    p.add_argument("--grid-size", type=int, default=6, help="Box Pushing grid size")
    p.add_argument("--max-tilt", type=float, default=30.0, help="tilt limit (degrees)")
    p.add_argument("--max-depth", type=float, default=0.01, help="depth limit (m)")
    p.add_argument("--max-seconds", type=float, default=math.inf,
                   help="CPU seconds per domain after which no new episode starts")
    p.add_argument("--human-hand", choices=HUMAN_HANDS, default="mocap",
                   help="the Warehouse human's hand (default mocap, the env's default)")
    p.add_argument("--json", help="also write the figures to this JSON file")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error(f"--episodes={a.episodes} must be >= 1")
    results: dict[str, Any] = {**header(), "runs": []}
    for env_id in a.envs.split(","):
        r = measure(env_id, a.episodes, grid_size=a.grid_size, max_tilt=a.max_tilt,
                    max_depth=a.max_depth, max_seconds=a.max_seconds,
                    human_hand=a.human_hand)
        results["runs"].append(r)
        print_table(r)
        sys.stdout.flush()
    write_json(a.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
