"""``macmujoco controller list|run``: output, exit codes, errors, video."""

from __future__ import annotations

import re

import pytest

import macmujoco  # noqa: F401
from macmujoco.cli import main
from macmujoco.sim.scenes import SCENES, make_scene


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["controller", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_list_shows_controllers_goal_formats_and_scenes(capsys):
    rc, out, _ = cli(capsys, "list")
    assert rc == 0
    for name in ("go_to_pose", "turn", "push", "drive_forward", "wait", "stay", "empty"):
        assert name in out
    assert "X,Y[,YAW_DEG]" in out


def test_list_describes_every_controller_in_one_whole_line(capsys):
    from macmujoco.controllers import CONTROLLERS, controller_class

    _, out, _ = cli(capsys, "list")
    lines = out.splitlines()
    for name in CONTROLLERS:
        summary = controller_class(name).summary
        assert summary, f"{name} has no summary"
        i = next(k for k, line in enumerate(lines) if line.split()[:1] == [name])
        assert lines[i + 1].strip() == summary
        # no reST markup or keyword-argument names of the Python API
        assert "`" not in summary and not re.search(r"\b(obj|quat|target)\b", summary)


def test_run_go_to_pose_reports_status_reason_duration_and_error(capsys):
    rc, out, _ = cli(capsys, "run", "go_to_pose", "--goal", "1.5,2.5,90")
    assert rc == 0
    assert "status      succeeded" in out
    assert "reason      reached the goal" in out
    m = re.search(r"duration    (\d+) ticks, t = ([\d.]+) s simulated; ended at t = ([\d.]+) s",
                  out)
    assert m and 1 <= int(m.group(1)) <= 10 and float(m.group(2)) == int(m.group(1))
    assert int(m.group(1)) - 1 < float(m.group(3)) <= float(m.group(2))
    err = float(re.search(r"pose error  position ([\d.]+) m", out).group(1))
    assert err <= 0.05
    final = re.search(r"x=([\d.]+) m  y=([\d.]+) m  yaw=([-\d.]+) deg", out)
    assert abs(float(final.group(1)) - 1.5) < 0.05 and abs(float(final.group(2)) - 2.5) < 0.05
    assert abs(float(final.group(3)) - 90) < 3


def test_run_defaults_start_and_seed(capsys):
    rc, out, _ = cli(capsys, "run", "turn", "--goal", "-90", "--start", "2,2,0")
    assert rc == 0 and "succeeded" in out and ("yaw=-89" in out or "yaw=-90" in out)
    rc, out1, _ = cli(capsys, "run", "push", "--start", "random", "--seed", "4")
    rc2, out2, _ = cli(capsys, "run", "push", "--start", "random", "--seed", "4")
    assert rc == rc2 == 0 and out1 == out2  # deterministic
    rc, out, _ = cli(capsys, "run", "wait")
    assert rc == 0 and "2 ticks, t = 2.00 s simulated; ended at t = 2.00 s" in out
    rc, out, _ = cli(capsys, "run", "go_to_pose", "--goal", "3,3", "--max-ticks", "2")
    assert rc == 1 and "2 ticks, t = 2.00 s simulated; still running" in out


def test_blocked_run_ends_with_a_reason(capsys):
    # the light box sits between the default start and this goal: it stops short, fails
    rc, out, _ = cli(capsys, "run", "go_to_pose", "--goal", "2.5,1.0,0")
    assert rc == 0 and "status      failed" in out and "blocked" in out
    # facing the west wall from 0.6 m: the drive ends on contact, it does not hang
    rc, out, _ = cli(capsys, "run", "drive_forward", "--goal", "3", "--start", "0.8,2,180")
    assert rc == 0 and "touched wall_west" in out


@pytest.mark.parametrize("argv, message", [
    (["run", "teleport"], "valid controllers"),
    (["run", "turn", "--scene", "moon"], "valid scenes: ['empty'"),
    (["run", "turn", "--robot", "tb5"], "robots in this scene: ['tb0']"),
    (["run", "go_to_pose", "--goal", "9,9"], "outside the arena"),
    (["run", "go_to_pose", "--goal", "nan,1"], "finite"),
    (["run", "go_to_pose", "--goal", "1,2,3,4"], "X,Y[,YAW_DEG]"),
    (["run", "go_to_pose", "--goal", "a,b"], "comma-separated numbers"),
    (["run", "turn", "--start", "1,2"], "X,Y,YAW_DEG"),
    (["run", "turn", "--start", "9,2,0"], "outside the arena"),
    (["run", "turn", "--option", "speed=3"], "allowed:"),
    (["run", "turn", "--video", "out.avi"], "allowed"),
])
def test_bad_input_gives_exit_code_2_and_a_message(capsys, argv, message):
    rc, _, err = cli(capsys, *argv)
    assert rc == 2
    assert message in err


def test_video_is_written(capsys, tmp_path):
    path = tmp_path / "turn.mp4"
    rc, out, _ = cli(capsys, "run", "turn", "--goal", "45", "--video", str(path), "--size", "160x120")
    assert rc == 0 and path.exists() and path.stat().st_size > 1000
    import imageio.v3 as iio

    frames = iio.imread(path)
    assert frames.shape[1:] == (120, 160, 3) and len(frames) >= 5
    assert frames[0].std() > 5  # not a blank frame


def test_video_overlay_counts_ticks_and_time_like_the_summary(capsys, tmp_path, monkeypatch):
    import macmujoco.render

    drawn = []
    real = macmujoco.render.draw_overlay

    def spy(frame, labels=(), *, tick=None, lines=(), **kw):
        drawn.append((tick, list(lines)))
        return real(frame, labels, tick=tick, lines=lines, **kw)

    monkeypatch.setattr(macmujoco.render, "draw_overlay", spy)
    rc, out, _ = cli(capsys, "run", "go_to_pose", "--goal", "1.5,2.5,90",
                     "--video", str(tmp_path / "g.mp4"), "--size", "96x64")
    assert rc == 0
    m = re.search(r"(\d+) ticks, t = ([\d.]+) s simulated; (ended at t = [\d.]+ s)", out)
    assert drawn[0] == (0, ["t = 0.00 s"])
    assert drawn[1][0] == 1  # the first tick is tick 1 from its first control period
    assert drawn[-1] == (int(m.group(1)), [f"t = {m.group(2)} s", m.group(3)])
    assert len(drawn) == 1 + 10 * int(m.group(1))  # 10 control periods per tick


def test_scene_registry():
    assert "empty" in SCENES
    scene = make_scene("empty", seed=1)
    assert scene.robot == "tb0" and "go_to_pose" in scene.default_goals
    with pytest.raises(KeyError, match="valid scenes"):
        make_scene("nope")
