"""``macmujoco controller list`` / ``macmujoco controller run NAME --scene SCENE ...``.

Runs one macro-action controller standalone in a scene until it terminates and prints
its status, reason, duration and final pose error. Angles on the command line are in
degrees; positions in metres.

Ticks and times are counted one way in the summary and in the ``--video`` overlay: the
tick shown is the number of decision ticks run so far, the one in progress included
(``tick 0`` only on the first frame, before the physics starts), and ``t`` is the
simulated time since the scene started (s). The run goes on to the end of the tick in
which the controller ended, so ``5 ticks, t = 5.00 s`` can end a controller that
finished at ``t = 4.40 s``; both are printed.
"""

from __future__ import annotations

import argparse
import inspect
import math
import re
from typing import Any

from macmujoco.checks import int_at_least

_RUN_HELP = "run one controller in a scene until it terminates"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("controller", help="list controllers or run one standalone",
                              description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="controller_command", metavar="{list,run}")
    sub.required = True
    sub.add_parser("list", help="list controllers, their goal formats and the scenes")
    r = sub.add_parser("run", help=_RUN_HELP, description=_RUN_HELP)
    r.add_argument("name", help="controller name (see `macmujoco controller list`)")
    r.add_argument("--scene", default="empty", help="scene name (default: empty)")
    r.add_argument("--robot", default=None, help="robot prefix (default: the scene's robot)")
    r.add_argument("--goal", default=None,
                   help="comma-separated goal numbers (see `controller list`; default: the "
                        "scene's default goal)")
    r.add_argument("--start", default=None,
                   help="robot start X,Y,YAW_DEG (m, m, degrees) or 'random' (from --seed)")
    r.add_argument("--seed", type=int_at_least(0), default=0, help="scene seed (default 0)")
    r.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="controller keyword option, e.g. cruise_speed=0.8 (repeatable)")
    r.add_argument("--max-ticks", type=int_at_least(1), default=None,
                   help="stop after this many decision ticks even if still running "
                        "(default: the controller's time limit)")
    r.add_argument("--video", default=None, help="write a video (.mp4 or .gif) of the run")
    r.add_argument("--camera", default="overview", help="camera for --video (default overview)")
    r.add_argument("--size", default="640x480", help="video frame size WxH (default 640x480)")
    r.add_argument("--rays", action="store_true", help="draw the rangefinder rays in the video")
    return p


def _numbers(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{what}={text!r} must be comma-separated numbers") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what}={text!r} must be finite comma-separated numbers")
    return vals


def _options(pairs: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, val = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"--option {pair!r} must look like KEY=VALUE")
        low = val.lower()
        if low in ("none", "null"):
            out[key] = None
        elif low in ("true", "false"):
            out[key] = low == "true"
        else:
            try:
                out[key] = int(val) if val.lstrip("-").isdigit() else float(val)
            except ValueError:
                out[key] = val
    return out


def _first_sentence(doc: str) -> str:
    """The docstring's first sentence on one line, reST markup removed (the description
    of a controller without a ``summary``)."""
    para = " ".join(doc.strip().split("\n\n")[0].split())
    text = re.sub(r":\w+:`~?([^`]*)`", r"\1", para).replace("``", "")
    return re.split(r"(?<=[.!?])\s", text, maxsplit=1)[0]


def _list() -> int:
    from macmujoco.controllers import CONTROLLERS, controller_class
    from macmujoco.sim.scenes import SCENES

    print("controllers (NAME  --goal format):")
    for name in sorted(CONTROLLERS):
        cls = controller_class(name)
        doc = cls.summary or _first_sentence(cls.__doc__ or "")
        print(f"  {name:<14} {cls.goal_help}")
        print(f"  {'':<14} {doc}")
    print("scenes:")
    for name in sorted(SCENES):
        print(f"  {name}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.controller_command == "list":
        return _list()
    from macmujoco.controllers import controller_class  # physics: only when it runs
    from macmujoco.sim.geometry import wrap_angle
    from macmujoco.sim.scenes import make_scene

    cls = controller_class(args.name)
    start: Any = None
    if args.start is not None:
        if args.start == "random":
            start = "random"
        else:
            vals = _numbers(args.start, "--start")
            if len(vals) != 3:
                raise ValueError(f"--start={args.start!r} must be X,Y,YAW_DEG (3 numbers)")
            start = (vals[0], vals[1], math.radians(vals[2]))
    scene = make_scene(args.scene, seed=args.seed, start=start)
    sim = scene.sim
    robot = sim.robot(args.robot or scene.robot)
    goal = _numbers(args.goal, "--goal") if args.goal is not None else scene.default_goals.get(args.name)
    options = _options(args.option)
    params = inspect.signature(cls.__init__).parameters
    unknown = [k for k in options if k not in params]
    if unknown:
        allowed = [k for k, p in params.items() if p.kind is p.KEYWORD_ONLY]
        raise ValueError(f"unknown --option {unknown} for {args.name}; allowed: {allowed}")
    ctrl = cls.from_goal(robot, goal, **options)
    ctrl.start(sim)
    max_ticks = args.max_ticks or int(math.ceil(ctrl.max_duration / sim.decision_tick)) + 1

    video = _video_hook(args, sim, robot.prefix, ctrl) if args.video else None
    try:
        ticks = sim.run_until_done([ctrl], max_ticks)
    finally:
        if video is not None:
            sim.control_hooks.remove(video)
            path = video.close()
    x, y, yaw = robot.pose()
    print(f"controller  {args.name} on {robot.prefix} in scene {args.scene} (seed {args.seed})")
    print(f"status      {ctrl.status.value}")
    print(f"reason      {ctrl.reason}")
    print(f"duration    {ticks} ticks, t = {sim.time:.2f} s simulated; {_ended(ctrl)}")
    print(f"final pose  x={x:.3f} m  y={y:.3f} m  yaw={math.degrees(yaw):.1f} deg")
    target = ctrl.target_pose()
    if target is not None:
        tx, ty, tyaw = target
        err = math.hypot(tx - x, ty - y)
        head = "" if tyaw is None else f", heading {math.degrees(abs(wrap_angle(tyaw - yaw))):.2f} deg"
        print(f"pose error  position {err:.3f} m{head}")
    if video is not None:
        print(f"video       {path}")
    return 0 if ctrl.done else 1


def _ended(ctrl: Any) -> str:
    """``"ended at t = 4.40 s"`` (absolute simulated time, s) or ``"still running"``."""
    if not ctrl.done:
        return "still running"
    return f"ended at t = {ctrl.start_time + ctrl.elapsed:.2f} s"


def overlay_clock(sim: Any, ctrl: Any, *, in_tick: bool) -> tuple[int, list[str]]:
    """The overlay's tick and text lines of a frame: ticks run so far, the one in
    progress included (``in_tick``: the frame is drawn inside a tick, whose counter
    ``sim.tick`` is advanced only at its end), ``t = ... s`` and, once the controller has
    ended, when it did; counted and formatted as in the run's summary."""
    lines = [f"t = {sim.time:.2f} s"]
    if ctrl.done:
        lines.append(_ended(ctrl))
    return sim.tick + int(in_tick), lines


class _VideoHook:
    """A control hook rendering one frame per control period with an overlay."""

    def __init__(self, sim: Any, prefix: str, ctrl: Any, path: str, camera: str,
                 size: tuple[int, int], rays: bool = False) -> None:
        import mujoco

        from macmujoco.render import OffscreenRenderer, VideoWriter

        self.renderer = OffscreenRenderer(sim.model, size[0], size[1], camera=camera)
        self.renderer.option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = int(rays)
        self.writer = VideoWriter(path, fps=1.0 / sim.control_period)
        self.prefix, self.ctrl = prefix, ctrl
        self(sim, in_tick=False)

    def __call__(self, sim: Any, in_tick: bool = True) -> None:
        from macmujoco.render import AgentLabel, draw_overlay

        frame = self.renderer.render(sim.data)
        label = AgentLabel(self.prefix, self.ctrl.name, self.ctrl.status.value)
        tick, lines = overlay_clock(sim, self.ctrl, in_tick=in_tick)
        draw_overlay(frame, [label], tick=tick, lines=lines, copy=False)
        self.writer.write(frame)

    def close(self) -> Any:
        self.renderer.close()
        return self.writer.close()


def _video_hook(args: argparse.Namespace, sim: Any, prefix: str, ctrl: Any) -> _VideoHook:
    from macmujoco.render import check_video_path, parse_size

    check_video_path(args.video)
    hook = _VideoHook(sim, prefix, ctrl, args.video, args.camera, parse_size(args.size),
                      rays=args.rays)
    sim.control_hooks.append(hook)
    return hook
