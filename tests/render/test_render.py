"""Offscreen renderer, overlays, video writer and the render benchmark."""

from __future__ import annotations

import math

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401  (selects the headless GL backend before mujoco renders)
from macmujoco.render import (
    AgentLabel,
    OffscreenRenderer,
    VideoWriter,
    agent_labels,
    camera_names,
    draw_overlay,
    draw_text,
    measure_render_cost,
    measure_render_fps,
    parse_size,
    progress_bar,
    write_video,
)
from macmujoco.render.renderer import FAST_OFF_FLAGS
from macmujoco.status import Status

# A grey floor seen from straight above, with a red box in the middle of the view and a
# blue box in the +x (right-hand) part of the image.
SCENE = """
<mujoco>
  <visual><headlight ambient=".5 .5 .5" diffuse=".5 .5 .5"/></visual>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 .1" rgba=".5 .5 .5 1"/>
    <camera name="top" pos="0 0 3" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <camera name="side" pos="0 -4 1" xyaxes="1 0 0 0 0 1"/>
    <body name="red" pos="0 0 .1"><freejoint/>
      <geom type="box" size=".3 .3 .1" rgba="1 0 0 1"/></body>
    <body name="blue" pos="1.2 0 .1"><geom type="box" size=".2 .2 .1" rgba="0 0 1 1"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model_data():
    m = mujoco.MjModel.from_xml_string(SCENE)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


@pytest.fixture(scope="module")
def renderer(model_data):
    m, _ = model_data
    r = OffscreenRenderer(m, 320, 240, camera="top")
    yield r
    r.close()


def _is_red(px: np.ndarray) -> bool:
    r, g, b = (int(v) for v in px)
    return r > 150 and g < 0.6 * r and b < 0.6 * r


# ------------------------------------------------------------------- renderer
def test_frame_shape_dtype_and_content(renderer, model_data):
    _, d = model_data
    frame = renderer.render(d)
    assert frame.dtype == np.uint8 and frame.shape == (240, 320, 3)
    assert _is_red(frame[120, 160]), frame[120, 160]  # red box in the centre
    corner = frame[10, 10].astype(int)  # grey floor: no dominant channel
    assert corner.max() - corner.min() < 20 and corner.max() > 40
    # blue box right of centre (camera x axis = world +x)
    blue = frame[120, 240].astype(int)
    assert blue[2] > 100 and blue[0] < 0.6 * blue[2], blue


def test_frames_follow_the_state_and_are_deterministic(model_data):
    m, _ = model_data
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with OffscreenRenderer(m, 160, 120, camera="top") as r:
        a, b = r.render(d), r.render(d)
        assert np.array_equal(a, b)
        d.qpos[0] = -1.2  # move the red box to the left edge of the view
        mujoco.mj_forward(m, d)
        c = r.render(d)
    assert _is_red(a[60, 80]) and not _is_red(c[60, 80])
    assert _is_red(c[60, 36])  # x = -1.2 m is 44 px left of centre at 160x120


def test_named_free_and_id_cameras_differ(renderer, model_data):
    m, d = model_data
    top = renderer.render(d)
    side = renderer.render(d, camera="side")
    free = renderer.render(d, camera=None)
    by_id = renderer.render(d, camera=0)
    assert np.array_equal(top, by_id)
    assert not np.array_equal(top, side) and not np.array_equal(top, free)
    assert free.std() > 5  # something is in view of the default free camera
    assert camera_names(m) == ["top", "side"]


def test_out_buffer_is_filled(renderer, model_data):
    _, d = model_data
    out = np.zeros((240, 320, 3), np.uint8)
    got = renderer.render(d, out=out)
    assert got is out and np.array_equal(out, renderer.render(d))


def test_bad_camera_lists_valid_ones(model_data):
    m, d = model_data
    with pytest.raises(ValueError, match=r"unknown camera 'nope'.*\['top', 'side'\]"):
        OffscreenRenderer(m, 32, 24, camera="nope")
    with pytest.raises(ValueError, match="camera id 5 is out of range"):
        OffscreenRenderer(m, 32, 24, camera=5)
    with OffscreenRenderer(m, 32, 24) as r, pytest.raises(ValueError, match="'top', 'side'"):
        r.render(d, camera="front")


@pytest.mark.parametrize("size", [(0, 240), (320, -1), (320.0, 240), (True, 240), (320, 10**5)])
def test_bad_size(model_data, size):
    m, _ = model_data
    with pytest.raises(ValueError, match="width|height"):
        OffscreenRenderer(m, *size)


def test_parse_size():
    assert parse_size("320x240") == (320, 240)
    assert parse_size("64X48") == (64, 48)
    for bad in ("320", "320x", "axb", "0x10", "-3x4"):
        with pytest.raises(ValueError, match="size|width|height"):
            parse_size(bad)


def test_size_beyond_framebuffer_is_allowed_and_model_left_unchanged():
    m = mujoco.MjModel.from_xml_string(SCENE)
    assert m.vis.global_.offwidth == 640
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with OffscreenRenderer(m, 800, 602, camera="top") as r:
        frame = r.render(d)
    assert frame.shape == (602, 800, 3)
    assert (m.vis.global_.offwidth, m.vis.global_.offheight) == (640, 480)
    assert m.vis.quality.offsamples == 4
    assert _is_red(frame[301, 400])


def test_fast_flags_and_close(model_data):
    m, d = model_data
    fast = OffscreenRenderer(m, 32, 24)
    full = OffscreenRenderer(m, 32, 24, fast=False)
    for flag in FAST_OFF_FLAGS:
        assert fast.scene.flags[flag] == 0
    assert full.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] == 1
    # no multisampling in fast mode; the model keeps its own setting
    assert fast._renderer._mjr_context.offSamples == 0
    assert full._renderer._mjr_context.offSamples == m.vis.quality.offsamples == 4
    assert (m.vis.quality.numslices, m.vis.quality.numstacks) == (28, 16)
    fast.close()
    fast.close()  # idempotent
    with pytest.raises(RuntimeError, match="after close"):
        fast.render(d)
    full.close()


# -------------------------------------------------------------------- overlays
LABELS = [AgentLabel("robot_0", "Push", "running"), AgentLabel("robot_1", "Stay", "succeeded")]


def test_overlay_changes_label_region_only():
    frame = np.full((240, 320, 3), 100, np.uint8)
    out = draw_overlay(frame, LABELS, tick=7, episode_return=-0.7, lines=["extra"])
    assert np.all(frame == 100)  # copy=True leaves the input alone
    changed = np.any(out != frame, axis=2)
    assert changed[:40, :120].mean() > 0.3  # agent labels, top left
    assert changed[-20:, :80].mean() > 0.3  # tick / return line, bottom left
    assert not changed[80:200, 200:].any()  # the middle-right of the frame is untouched
    # the succeeded label (second line) has green text pixels
    second = out[16:30, :150].astype(int)
    assert np.any((second[..., 1] > 200) & (second[..., 0] < 150))


def test_overlay_text_depends_on_content():
    frame = np.full((120, 160, 3), 60, np.uint8)
    a = draw_overlay(frame, tick=1, episode_return=0.0)
    b = draw_overlay(frame, tick=2, episode_return=0.0)
    assert not np.array_equal(a, b)
    c = draw_overlay(frame, copy=False, tick=1, episode_return=0.0)
    assert c is frame and np.array_equal(c, a)


def test_agent_labels_from_env_infos():
    class Env:
        possible_agents = ["robot_0", "robot_1"]
        action_names = [["Go", "Push"], ["Go", "Push"]]

    infos = {"robot_0": {"cur_mac": 1, "mac_status": Status.RUNNING.code},
             "robot_1": {"cur_mac": -1, "mac_status": Status.IDLE.code}}
    labels = agent_labels(Env(), infos)
    assert [lab.text for lab in labels] == ["robot_0: Push [running]", "robot_1: - [idle]"]


def test_draw_text_clips_at_border():
    frame = np.zeros((20, 30, 3), np.uint8)
    w, h = draw_text(frame, "WIDE TEXT THAT DOES NOT FIT", 2, 10, color=(255, 0, 0))
    assert w > 30 and h > 5
    assert frame[10:, 2:, 0].max() > 200  # glyph pixels were drawn ...
    assert not frame[:10].any() and not frame[:, :2].any()  # ... only inside the box
    draw_text(frame, "off screen", 100, 100)  # entirely outside: no error
    with pytest.raises(ValueError, match="uint8"):
        draw_text(np.zeros((4, 4), np.uint8), "x", 0, 0)


def test_progress_bar_fill_fraction():
    frame = np.zeros((100, 200, 3), np.uint8)
    color = (0, 255, 0)
    progress_bar(frame, 2, 0.5, 4, x=20, y=40, width=160, height=10, color=color)
    row = frame[45, 20:180]
    green = np.all(row == color, axis=1)
    # 2.5 of 4 segments filled: 100 of 160 columns (minus border/separators)
    assert 95 <= green.sum() <= 100 and green[1:95].sum() >= 92 and not green[101:].any()
    assert frame[40, 100].tolist() == [255, 255, 255]  # border
    full = progress_bar(np.zeros((100, 200, 3), np.uint8), 4, 0.0, 4, x=0, y=0, width=80,
                        height=8, color=color)
    assert np.all(full[4, 1:79] == color, axis=1).sum() >= 75


@pytest.mark.parametrize("args", [(5, 0.0, 4), (-1, 0.0, 4), (1, 1.5, 4), (1, math.nan, 4),
                                  (0, 0.0, 0), (1.0, 0.0, 4)])
def test_progress_bar_bad_input(args):
    with pytest.raises(ValueError, match="done|current|total"):
        progress_bar(np.zeros((50, 50, 3), np.uint8), *args)


# ----------------------------------------------------------------------- video
def _frames(n: int, w: int, h: int) -> list[np.ndarray]:
    out = []
    for i in range(n):
        f = np.zeros((h, w, 3), np.uint8)
        f[..., i % 3] = 200  # red, green, blue, red, ...
        out.append(f)
    return out


def test_mp4_roundtrip(tmp_path):
    path = tmp_path / "sub" / "clip.mp4"
    with VideoWriter(path, fps=10) as video:
        for f in _frames(12, 64, 48):
            video.write(f)
    back = iio.imread(path, index=None)
    assert back.shape == (12, 48, 64, 3) and back.dtype == np.uint8
    for i in range(12):
        assert int(np.argmax(back[i].reshape(-1, 3).mean(0))) == i % 3
    meta = iio.immeta(path)
    assert meta["codec"] == "h264" and meta["fps"] == 10.0 and "yuv420p" in meta["pix_fmt"]
    assert [p.name for p in path.parent.iterdir()] == ["clip.mp4"]  # no temp file left


def test_mp4_odd_size_is_padded(tmp_path):
    path = write_video(tmp_path / "odd.mp4", _frames(5, 33, 21), fps=5)
    back = iio.imread(path, index=None)
    assert back.shape == (5, 22, 34, 3)


def test_gif_roundtrip(tmp_path):
    path = write_video(tmp_path / "clip.gif", _frames(7, 40, 30), fps=10)
    back = iio.imread(path, index=None)
    assert back.shape[:3] == (7, 30, 40)
    assert int(np.argmax(back[1][..., :3].reshape(-1, 3).mean(0))) == 1
    assert iio.immeta(path)["duration"] == 100  # ms per frame at 10 fps


@pytest.mark.parametrize("name", ["clip.avi", "clip", "clip.webm"])
def test_bad_extension(tmp_path, name):
    with pytest.raises(ValueError, match=r"\['.mp4', '.gif'\]"):
        VideoWriter(tmp_path / name)


def test_bad_frames_and_fps(tmp_path):
    with pytest.raises(ValueError, match="fps"):
        VideoWriter(tmp_path / "a.mp4", fps=0)
    with pytest.raises(ValueError, match="quality"):
        VideoWriter(tmp_path / "a.mp4", quality=11)
    with pytest.raises(ValueError, match="'quick'.*'ultrafast'"):
        VideoWriter(tmp_path / "a.mp4", preset="quick")
    video = VideoWriter(tmp_path / "a.gif")
    video.write(np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(ValueError, match="same size"):
        video.write(np.zeros((12, 10, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        video.write(np.zeros((10, 10, 3), np.float32))
    video.close()
    assert (tmp_path / "a.gif").exists()
    with pytest.raises(RuntimeError, match="closed"):
        video.write(np.zeros((10, 10, 3), np.uint8))


def test_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "x.mp4"
    with pytest.raises(ZeroDivisionError), VideoWriter(path) as video:
        video.write(np.zeros((16, 16, 3), np.uint8))
        1 / 0  # noqa: B018
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="no frames"):
        VideoWriter(tmp_path / "empty.gif").close()
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------- benchmark
def test_measure_render_fps(model_data):
    m, d = model_data
    qpos = d.qpos.copy()
    fps = measure_render_fps(m, d, 64, 48, 5, camera="top", steps_per_frame=2)
    raw = measure_render_fps(m, d, 64, 48, 5, with_overlay=False, encode=False)
    assert math.isfinite(fps) and fps > 0 and math.isfinite(raw) and raw > 0
    assert np.array_equal(d.qpos, qpos)  # the caller's data is not touched
    wall, cpu = measure_render_cost(m, d, 64, 48, 5, encode=False)
    assert 0 < wall < 10 and 0 < cpu < 20
    with pytest.raises(ValueError, match="n_frames"):
        measure_render_fps(m, d, 64, 48, 0)


def test_rangefinder_rays_drawn_only_on_request():
    xml = SCENE.replace(
        '<body name="blue"',
        '<site name="eye" pos="-1.5 0 .1" zaxis="1 0 0"/><body name="blue"',
    ).replace("</worldbody>", "</worldbody><sensor><rangefinder site='eye'/></sensor>")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.sensordata[0] > 0  # the ray hits the red box
    with OffscreenRenderer(m, 160, 120, camera="top") as plain, \
            OffscreenRenderer(m, 160, 120, camera="top", rangefinders=True) as rays:
        a, b = plain.render(d), rays.render(d)
    diff = np.any(a != b, axis=2)
    assert diff.any() and not diff[:, 90:].any()  # only the ray, left of the red box
