"""``macmujoco rollout``: run episodes of a scripted policy, print returns, record a video.

    macmujoco rollout BoxPushing-v0 --grid-size 10 --policy optimal --video out.mp4

Per episode it prints the ticks, the return and the discounted returns for gamma 0.95
and 0.98 (sum over decision ticks t = 0, 1, ... of gamma^t r_t); ``--json PATH`` writes
them. With ``--video`` the first episode is rendered (:func:`macmujoco.policies.recording.
record_video`) with the standard overlay: each agent's macro-action and status, the tick
and the return. For MuJoCo environments whose simulation exposes control hooks
(``env.sim.control_hooks``) frames are also captured inside each decision tick, so the
video plays in simulated real time; otherwise one frame per tick is written.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from macmujoco.checks import int_at_least
from macmujoco.cli.options import parse_env_options
from macmujoco.domains.box_pushing import spec as box_pushing_spec
from macmujoco.domains.capture_target import spec as capture_target_spec
from macmujoco.envs.spec import BACKENDS
from macmujoco.policies import default_policy, make_policy, policy_names, run_episode
from macmujoco.registry import env_class

GAMMAS = (0.95, 0.98)


# ------------------------------------------------------------------ environment
def _init_params(cls: type) -> dict[str, inspect.Parameter]:
    params: dict[str, inspect.Parameter] = {}
    for klass in reversed(cls.__mro__):
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        try:
            sig = inspect.signature(init)
        except (TypeError, ValueError):
            continue
        for name, p in sig.parameters.items():
            if name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                params[name] = p
    return params


def build_env(env_id: str, backend: str, options: dict[str, Any], *, render: bool,
              size: tuple[int, int] | None, camera: str | None) -> tuple[Any, bool]:
    """Create the environment; return it and whether it renders at ``size`` itself.

    ``size`` (width, height px) and ``camera`` are passed to the env when its constructor
    takes ``render_size`` and ``camera`` (the MuJoCo backends); a size the env cannot take
    is applied by scaling its frames (:func:`macmujoco.policies.recording.fit_frame`), a
    camera it cannot take raises. Unknown options raise a ValueError listing the env's
    options.
    """
    cls = env_class(env_id, backend)
    params = _init_params(cls)
    opts = dict(options)
    sized = False
    if render:
        opts["render_mode"] = "rgb_array"
        if size is not None and "render_size" in params:
            opts.setdefault("render_size", tuple(size))
            sized = True
        if camera is not None:
            if "camera" not in params:
                raise ValueError(
                    f"--camera {camera!r}: {env_id} ({backend}) has no camera option "
                    f"(its options: {sorted(params)})"
                )
            opts["camera"] = camera
    unknown = sorted(set(opts) - set(params))
    if unknown:
        raise ValueError(
            f"unknown option(s) {unknown} for {env_id} ({backend}); allowed: {sorted(params)}"
        )
    try:
        env = cls(**opts)
    except TypeError as exc:
        raise ValueError(f"bad options for {env_id} ({backend}): {exc}") from exc
    return env, sized


# ------------------------------------------------------------------------ CLI
def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "rollout",
        help="run a scripted policy, print returns, optionally record a video",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("env_id", metavar="ENV_ID", help="e.g. BoxPushing-v0")
    p.add_argument("--backend", default="mujoco", choices=BACKENDS,
                   help="mujoco (physics, default) or abstract (the paper's reference dynamics)")
    p.add_argument("--grid-size", type=int_at_least(1), default=None, metavar="N",
                   help=f"grid cells per side: Box Pushing {box_pushing_spec.MIN_SIZE}-"
                        f"{box_pushing_spec.MAX_SIZE}, Capture Target "
                        f"{capture_target_spec.MIN_SIZE}-{capture_target_spec.MAX_SIZE} "
                        "(4-30 in MuJoCo); default: the env's own (10); the Warehouse has "
                        "no grid")
    p.add_argument("--policy", default=None,
                   help="policy name: optimal, scripted, random, ... (default: the domain's "
                        "optimal or scripted policy)")
    p.add_argument("--episodes", type=int_at_least(1), default=1,
                   help="number of episodes (default 1)")
    p.add_argument("--seed", type=int_at_least(0), default=0,
                   help="seed of episode 0; episode k uses seed+k (default 0)")
    p.add_argument("--video", default=None, help="record episode 0 to this .mp4 or .gif")
    p.add_argument("--env-option", action="append", default=[], metavar="KEY=VALUE",
                   help="extra environment option (repeatable); values parse as int/float/bool/str")
    p.add_argument("--size", default=None, metavar="WxH", help="video frame size, e.g. 640x480")
    p.add_argument("--camera", default=None, help="camera name (MuJoCo envs)")
    p.add_argument("--fps", type=float, default=None,
                   help="video playback rate (default: simulated real time, or the env's render_fps)")
    p.add_argument("--frames-per-tick", type=int_at_least(1), default=None,
                   help="frames per decision tick for MuJoCo envs (default about 10)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the per-episode results")
    return p


def run(args: argparse.Namespace) -> int:
    from macmujoco.policies.recording import record_video
    from macmujoco.render.renderer import parse_size
    from macmujoco.render.video import check_video_path

    options = parse_env_options(args.env_option)
    if args.grid_size is not None:
        if "grid_size" in options:
            raise ValueError("give the grid size once: --grid-size or --env-option grid_size=")
        options["grid_size"] = args.grid_size
    video = check_video_path(args.video) if args.video else None
    size = parse_size(args.size) if args.size else None
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise ValueError(f"--fps {args.fps} must be a positive number")
    if args.policy is None:
        args.policy = default_policy(policy_names(args.env_id))
    env, env_sized = build_env(args.env_id, args.backend, options, render=video is not None,
                               size=size, camera=args.camera)
    try:
        policy = make_policy(args.policy, env, env_id=args.env_id)
        results = []
        for k in range(args.episodes):
            seed = args.seed + k
            if k == 0 and video is not None:
                title = f"{args.env_id} [{args.backend}] policy={args.policy} seed={args.seed}"
                res, written = record_video(env, policy, seed, video, title=title, fps=args.fps,
                                            size=None if env_sized else size,
                                            per_tick=args.frames_per_tick)
                print(f"video: {written.path} ({written.frames} frames at {written.fps:g} fps)")
            else:
                res = run_episode(env, policy, seed)
            results.append({"seed": res.seed, "ticks": res.ticks,
                            "episode_return": res.episode_return,
                            "discounted": {str(g): res.discounted(g) for g in GAMMAS},
                            "terminated": res.terminated})
            r = results[-1]
            disc = "  ".join(f"disc({g}) {v:8.3f}" for g, v in r["discounted"].items())
            end = "terminated" if r["terminated"] else "truncated"
            print(f"episode {k}  seed {r['seed']}  ticks {r['ticks']:4d}  "
                  f"return {r['episode_return']:8.3f}  {disc}  {end}")
    finally:
        env.close()
    rets = np.array([r["episode_return"] for r in results])
    ticks = np.array([r["ticks"] for r in results])
    mean_disc = {str(g): float(np.mean([r["discounted"][str(g)] for r in results]))
                 for g in GAMMAS}
    if len(results) > 1:
        print(f"mean over {len(results)} episodes: ticks {ticks.mean():.1f}  "
              f"return {rets.mean():.3f} +- {rets.std():.3f}  " + "  ".join(
                  f"disc({g}) {v:.3f}" for g, v in mean_disc.items()))
    if args.json:
        out = {
            "env_id": args.env_id, "backend": args.backend, "policy": args.policy,
            "options": options, "seed": args.seed, "episodes": results,
            "mean": {"ticks": float(ticks.mean()), "return": float(rets.mean()),
                     "discounted": mean_disc},
        }
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
        print(f"results: {args.json}", file=sys.stderr)
    return 0
