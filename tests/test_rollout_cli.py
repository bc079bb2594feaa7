"""``macmujoco rollout`` on tiny test environments registered for the test, and on the
real abstract Box Pushing."""

from __future__ import annotations

import json
import re

import imageio.v3 as iio
import numpy as np
import pytest

import macmujoco
from macmujoco import registry
from macmujoco.cli import main
from macmujoco.cli.options import parse_env_options, parse_value
from macmujoco.envs.base import MacroEnv
from macmujoco.policies import POLICIES, Policy, discounted_return, make_policy
from macmujoco.policies.recording import FrameSink, frames_per_tick, record_episode
from macmujoco.status import Status

BLUE = (0, 0, 200)
INC, WAIT = 0, 1


class TinyEnv(MacroEnv):
    """Two agents raise a counter: ``Inc`` takes 2 ticks and adds 1, ``Wait`` 1 tick.

    Reward -0.1 per tick, +10 in the tick the counter reaches ``target`` (terminates).
    Renders a 120x90 blue frame with a white bar (rows 50-55) 20 px per counter unit.
    """

    env_id = "Tiny-v0"
    backend = "abstract"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4, "name": "tiny"}

    def __init__(self, target: int = 4, horizon: int = 100, render_mode: str | None = None):
        super().__init__(horizon=horizon, render_mode=render_mode)
        self.target = target
        self.possible_agents = ["a0", "a1"]
        self._setup([["Inc", "Wait"], ["Inc", "Wait"]], [1, 1], 1)
        self.size = (120, 90)

    def _world_reset(self, rng):
        self._np_random = rng
        self.count = 0
        self.left = [0, 0]

    def _world_step(self, chosen):
        for i, a in enumerate(chosen):
            if a is not None:
                self.left[i] = 2 if a == INC else 1
            self.left[i] -= 1
            done = self.left[i] == 0
            if done and self._cur_mac[i] == INC:
                self.count += 1
            self._mac_done[i] = done
            self._mac_status[i] = Status.SUCCEEDED if done else Status.RUNNING
            self._mac_reason[i] = "done" if done else "working"
        reward = -0.1
        if self.count >= self.target:
            self._terminated = True
            reward += 10.0
        self._sub = 0
        return reward

    def _observe(self, i):
        return np.array([min(self.count, 10) / 10], np.float32)

    def _global_state(self):
        return np.array([self.count], np.float32)

    def _render_frame(self):
        w, h = self.size
        img = np.empty((h, w, 3), np.uint8)
        img[:] = BLUE
        img[50:56, 10: 10 + 20 * min(self.count, 5)] = 255
        return img


class TinySizedEnv(TinyEnv):
    """Renders at the size it is given (``render_size``), like the MuJoCo envs."""

    def __init__(self, target: int = 4, horizon: int = 100, render_mode: str | None = None,
                 render_size: tuple[int, int] = (120, 90)):
        super().__init__(target=target, horizon=horizon, render_mode=render_mode)
        self.size = tuple(render_size)


class _Sim:
    def __init__(self):
        self.control_hooks = []
        self.controls_per_tick = 4
        self.decision_tick = 0.5


class TinySimEnv(TinyEnv):
    """Runs 4 control updates per tick through ``sim.control_hooks``; the frame shows the
    control update index as a red block."""

    backend = "mujoco"

    def __init__(self, target: int = 4, horizon: int = 100, render_mode: str | None = None):
        super().__init__(target=target, horizon=horizon, render_mode=render_mode)
        self.sim = _Sim()
        self._sub = 0

    def _world_step(self, chosen):
        for sub in range(1, self.sim.controls_per_tick + 1):
            self._sub = sub
            for hook in self.sim.control_hooks:
                hook(self.sim)
        return super()._world_step(chosen)

    def _render_frame(self):
        img = super()._render_frame()
        img[62:70, 10 * self._sub: 10 * self._sub + 8] = (255, 0, 0)
        return img


class IncPolicy(Policy):
    def act(self, obs, infos):
        return {a: INC for a in self.env.possible_agents}


@pytest.fixture
def tiny(monkeypatch):
    here = __name__
    monkeypatch.setitem(registry.ENVS, "Tiny-v0",
                        {"mujoco": f"{here}:TinySimEnv", "abstract": f"{here}:TinyEnv"})
    monkeypatch.setitem(registry.ENVS, "TinySized-v0",
                        {"mujoco": None, "abstract": f"{here}:TinySizedEnv"})
    monkeypatch.setitem(POLICIES, "Tiny-v0", {"optimal": f"{here}:IncPolicy"})
    monkeypatch.setitem(POLICIES, "TinySized-v0", {"optimal": f"{here}:IncPolicy"})


# Tiny-v0, target 4, both agents Inc: the counter reaches 2 at tick 2 and 4 at tick 4.
TINY_REWARDS = [-0.1, -0.1, -0.1, 9.9]


def _run_json(tmp_path, *args: str, name: str = "r.json") -> dict:
    path = tmp_path / name
    assert main(["rollout", *args, "--json", str(path)]) == 0
    return json.loads(path.read_text())


def test_returns_and_discounted_returns(tiny, tmp_path, capsys):
    out = _run_json(tmp_path, "Tiny-v0", "--backend", "abstract", "--episodes", "2")
    printed = capsys.readouterr().out
    assert "episode 0  seed 0  ticks    4  return    9.600" in printed
    assert "episode 1  seed 1" in printed and "mean over 2 episodes" in printed
    ep = out["episodes"][0]
    assert ep["ticks"] == 4 and ep["terminated"] is True
    assert ep["episode_return"] == pytest.approx(9.6)
    for g in (0.95, 0.98):
        expect = -0.1 - 0.1 * g - 0.1 * g**2 + 9.9 * g**3
        assert ep["discounted"][str(g)] == pytest.approx(expect)
    assert out["mean"]["return"] == pytest.approx(9.6)


def test_env_options_and_truncation(tiny, tmp_path):
    out = _run_json(tmp_path, "Tiny-v0", "--backend", "abstract",
                    "--env-option", "target=100", "--env-option", "horizon=3")
    ep = out["episodes"][0]
    assert ep["ticks"] == 3 and ep["terminated"] is False
    assert ep["episode_return"] == pytest.approx(-0.3)
    assert out["options"] == {"target": 100, "horizon": 3}


def test_video_one_frame_per_tick_with_overlay(tiny, tmp_path, capsys):
    video = tmp_path / "tiny.mp4"
    assert main(["rollout", "Tiny-v0", "--backend", "abstract", "--video", str(video)]) == 0
    assert f"video: {video} (9 frames at 4 fps)" in capsys.readouterr().out
    frames = iio.imread(video, index=None)
    # reset + 4 ticks + the last frame held for 1 s at 4 fps
    assert frames.shape == (9, 90, 120, 3)
    assert iio.immeta(video)["fps"] == 4.0
    first = frames[0].astype(int)
    blue_px = (first[..., 2] > 150) & (first[..., 0] < 60)
    assert blue_px[58:70, 20:].mean() > 0.95  # the env's frame ...
    assert blue_px[:10, :60].mean() < 0.8  # ... with the overlay drawn over the top left
    # the counter bar (white, rows 50-55) is empty at reset and 80 px long at the end
    bar0, bar1 = frames[0][52, 12:88].astype(int), frames[-1][52, 12:88].astype(int)
    assert (bar0[:, 0] < 60).all() and (bar1.min(axis=1) > 200).all()


def test_size_letterboxes_or_is_passed_to_the_env(tiny, tmp_path):
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    assert main(["rollout", "Tiny-v0", "--backend", "abstract", "--video", str(a),
                 "--size", "240x90"]) == 0
    assert main(["rollout", "TinySized-v0", "--backend", "abstract", "--video", str(b),
                 "--size", "240x90"]) == 0
    fa, fb = iio.imread(a, index=None)[2], iio.imread(b, index=None)[2]
    assert fa.shape == fb.shape == (90, 240, 3)
    assert fa[62, 235].max() < 70 and fa[62, 120][2] > 150  # grey side bars, frame centred
    assert fb[62, 235][2] > 150  # the env itself rendered 240x90


def test_frames_inside_ticks_through_control_hooks(tiny, tmp_path, capsys):
    video = tmp_path / "sim.gif"
    assert main(["rollout", "Tiny-v0", "--video", str(video), "--frames-per-tick", "2"]) == 0
    # reset + 4 ticks x 2 frames + 1 s held at 2 frames / 0.5 s tick = 4 fps
    assert "(13 frames at 4 fps)" in capsys.readouterr().out
    env = macmujoco.make("Tiny-v0", render_mode="rgb_array")
    assert frames_per_tick(env, None) == 4  # divisor of 4 nearest to 10
    with pytest.raises(ValueError, match=r"choose one of \[1, 2, 4\]"):
        frames_per_tick(env, 3)
    seen = []

    class Sink(FrameSink):
        def emit(self, labels, tick, ret):
            seen.append((env._sub, tick, [lab.text for lab in labels]))

    sink = Sink(env, tmp_path / "x.mp4", 4, None, "t")
    stats = record_episode(env, make_policy("optimal", env), 0, sink=sink, per_tick=4)
    sink.writer.abort()
    assert stats.ticks == 4 and env.sim.control_hooks == []  # hook removed afterwards
    # per tick: control updates 1, 2, 3 inside the tick, then the end-of-tick frame
    assert [s for s, _, _ in seen[1:5]] == [1, 2, 3, 0]
    assert seen[1][2] == ["a0: Inc [running]", "a1: Inc [running]"]
    assert seen[4][2] == ["a0: Inc [running]", "a1: Inc [running]"]  # Inc lasts 2 ticks
    assert seen[8][2] == ["a0: Inc [succeeded]", "a1: Inc [succeeded]"]
    assert [t for _, t, _ in seen] == [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4]


def test_random_policy_is_reproducible(tiny, tmp_path):
    args = ["Tiny-v0", "--backend", "abstract", "--policy", "random", "--episodes", "3",
            "--seed", "7", "--env-option", "horizon=12"]
    a = _run_json(tmp_path, *args, name="a.json")
    b = _run_json(tmp_path, *args, name="b.json")
    assert a == b
    assert [e["seed"] for e in a["episodes"]] == [7, 8, 9]


@pytest.mark.parametrize("args, message", [
    (["--env-option", "target"], "must look like key=value"),
    (["--env-option", "colour=red"], r"unknown option\(s\) \['colour'\].*'target'"),
    (["--env-option", "target=2", "--env-option", "target=3"], "given twice"),
    (["--video", "out.avi"], r"allowed: \['.mp4', '.gif'\]"),
    (["--policy", "clever"], r"unknown policy 'clever'.*\['optimal', 'random'\]"),
    (["--video", "v.mp4", "--camera", "top"], "has no camera option"),
    (["--video", "v.mp4", "--size", "0x5"], "width"),
    (["--video", "v.mp4", "--size", "big"], "WIDTHxHEIGHT"),
    (["--grid-size", "5", "--env-option", "grid_size=5"], "grid size once"),
])
def test_bad_input_gives_clear_error(tiny, tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(["rollout", "Tiny-v0", "--backend", "abstract", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("macmujoco rollout: error:")
    assert re.search(message, err), err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_unknown_env_and_backend(capsys):
    assert main(["rollout", "Nope-v0"]) == 2
    assert "unknown environment 'Nope-v0'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["rollout", "BoxPushing-v0", "--backend", "toy"])
    err = capsys.readouterr().err  # one line (the choices are quoted on some Pythons)
    assert err.count("\n") == 1 and "mujoco" in err and "abstract" in err
    assert err.startswith("macmujoco rollout: error: argument --backend: invalid choice: 'toy'")


def test_parse_values():
    assert parse_value("3") == 3 and isinstance(parse_value("3"), int)
    assert parse_value("0.5") == 0.5 and parse_value("1e-3") == 0.001
    assert parse_value("True") is True and parse_value("false") is False
    assert parse_value("none") is None and parse_value("abc") == "abc"
    assert parse_value("[160,120]") == [160, 120] and parse_value("{a: 1}") == {"a": 1}
    assert parse_env_options(["a=1", "b=x=y"]) == {"a": 1, "b": "x=y"}
    with pytest.raises(ValueError, match="key=value"):
        parse_env_options(["=3"])
    assert discounted_return([1.0, 1.0, 1.0], 0.5) == 1.75


# ------------------------------------------------------- real abstract Box Pushing
def test_abstract_box_pushing_optimal(tmp_path, capsys):
    video = tmp_path / "bp.gif"
    out = _run_json(tmp_path, "BoxPushing-v0", "--backend", "abstract", "--grid-size", "6",
                    "--policy", "optimal", "--video", str(video), "--size", "96x96")
    ep = out["episodes"][0]
    assert ep["terminated"] is True and ep["episode_return"] > 90  # the big box (+100)
    assert 0 < ep["discounted"]["0.95"] < ep["discounted"]["0.98"] < ep["episode_return"]
    frames = iio.imread(video, index=None)
    assert frames.shape[1:3] == (96, 96) and len(frames) >= ep["ticks"] + 1
    assert f"video: {video}" in capsys.readouterr().out


def test_abstract_box_pushing_random_runs_to_the_horizon_or_goal(tmp_path):
    out = _run_json(tmp_path, "BoxPushing-v0", "--backend", "abstract", "--grid-size", "8",
                    "--policy", "random", "--episodes", "2", "--env-option", "horizon=30")
    for ep in out["episodes"]:
        assert ep["terminated"] or ep["ticks"] == 30


# ------------------------------------------------------------ real MuJoCo Box Pushing
def test_mujoco_box_pushing_video_with_frames_inside_ticks(tmp_path, capsys):
    video = tmp_path / "bp.mp4"
    out = _run_json(tmp_path, "BoxPushing-v0", "--grid-size", "4", "--policy", "optimal",
                    "--video", str(video), "--size", "96x72", "--frames-per-tick", "2",
                    "--camera", "perspective")
    ep = out["episodes"][0]
    assert ep["terminated"] is True and ep["episode_return"] > 90
    n = 1 + 2 * ep["ticks"] + 2  # reset, 2 per tick, 1 s held at 2 fps
    assert f"({n} frames at 2 fps)" in capsys.readouterr().out
    frames = iio.imread(video, index=None)
    assert frames.shape == (n, 72, 96, 3)
    # the robots move between the frame inside tick 1 and the one at its end
    assert np.abs(frames[1].astype(int) - frames[2].astype(int)).sum() > 0


def test_mujoco_box_pushing_bad_camera(tmp_path, capsys):
    assert main(["rollout", "BoxPushing-v0", "--grid-size", "4", "--video", str(tmp_path / "x.mp4"),
                 "--camera", "bogus"]) == 2
    err = capsys.readouterr().err
    assert "bogus" in err and "overview" in err


def test_default_policy():
    from macmujoco.policies import default_policy

    assert default_policy(["optimal", "random"]) == "optimal"
    assert default_policy(["random", "scripted"]) == "scripted"
    assert default_policy(["greedy", "random"]) == "greedy"
    assert default_policy(["random"]) == "random"


def test_default_policy_of_the_warehouse_is_scripted(tmp_path):
    out = _run_json(tmp_path, "WarehouseToolDelivery-v0", "--backend", "abstract",
                    "--env-option", "horizon=15")
    assert out["policy"] == "scripted" and out["episodes"][0]["ticks"] <= 15
