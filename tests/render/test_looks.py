"""How the scenes look: robots that do not read as boxes, a Fetch whose head sits on its
torso at the published heights, cameras that frame what matters (the visual geometry
is checked here; that it leaves the dynamics alone is test_behaviour_hashes.py's job)."""

from __future__ import annotations

import colorsys
import inspect
import math

import mujoco
import numpy as np
import pytest

import macmujoco  # noqa: F401  (selects the headless GL backend before mujoco renders)
from macmujoco.domains.box_pushing.scene import (
    BIG_BOX_PREFIX,
    SMALL_BOX_PREFIXES,
    build_scene,
    scene_spec,
)
from macmujoco.domains.warehouse import scene as wscene
from macmujoco.render import OffscreenRenderer
from macmujoco.sim.compose import ROBOT_ACCENTS, fit_camera


def _rgba(m: mujoco.MjModel, g: int) -> np.ndarray:
    mat = int(m.geom_matid[g])
    return m.mat_rgba[mat] if mat >= 0 else m.geom_rgba[g]


def _hue_deg(rgba) -> tuple[float, float]:
    h, _, s = colorsys.rgb_to_hls(*(float(v) for v in rgba[:3]))
    return 360.0 * h, s


def _hue_gap(a: float, b: float) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _visible_geoms(m: mujoco.MjModel, prefix: str) -> list[int]:
    return [g for g in range(m.ngeom) if m.geom(g).name.startswith(prefix)
            and m.geom_group[g] <= 2 and _rgba(m, g)[3] > 0]


@pytest.fixture(scope="module")
def box_pushing():
    sim = build_scene(scene_spec(6)).build()
    mujoco.mj_forward(sim.model, sim.data)
    return sim


def test_turtlebot_colours_differ_from_every_box(box_pushing):
    m = box_pushing.model
    boxes = [_hue_deg(_rgba(m, g))[0]
             for p in (*SMALL_BOX_PREFIXES, BIG_BOX_PREFIX) for g in _visible_geoms(m, f"{p}/")]
    assert len(boxes) == 3
    accents = []
    for p in ("tb0", "tb1"):
        coloured = [_hue_deg(_rgba(m, g)) for g in _visible_geoms(m, f"{p}/")]
        coloured = [h for h, s in coloured if s >= 0.3]  # greys and blacks have no hue
        assert coloured, p
        for h in coloured:
            assert min(_hue_gap(h, b) for b in boxes) >= 40.0, (p, h, boxes)
        accents.append(_hue_deg(m.mat_rgba[m.material(f"{p}/accent").id])[0])
    assert _hue_gap(*accents) >= 40.0  # the two robots are told apart by colour
    assert len(set(ROBOT_ACCENTS)) == len(ROBOT_ACCENTS)


def test_turtlebot_heading_reads_from_above(box_pushing):
    """Rendered from the top-down camera, the robot's white arrow lies ahead of its
    centre, along its heading (each robot faces another way at the start)."""
    sim = box_pushing
    m, d = sim.model, sim.data
    cam = m.camera("overview").id
    with OffscreenRenderer(m, 480, 480, camera="overview") as r:
        frame = r.render(d).astype(int)
    f = 240.0 / math.tan(math.radians(float(m.cam_fovy[cam])) / 2)

    def project(p):
        v = d.cam_xmat[cam].reshape(3, 3).T @ (np.asarray(p) - d.cam_xpos[cam])
        return 240.0 + f * v[0] / -v[2], 240.0 - f * v[1] / -v[2]

    white = (frame.min(axis=2) > 225)
    for p in ("tb0", "tb1"):
        robot = sim.robot(p)
        x, y, yaw = robot.pose()
        cu, cv = project((x, y, 0.22))
        r_px = abs(project((x + 0.16, y, 0.22))[0] - cu)
        vs, us = np.nonzero(white)
        near = (us - cu) ** 2 + (vs - cv) ** 2 < r_px ** 2
        assert near.sum() > 20, p  # the arrow is drawn and seen
        du, dv = us[near].mean() - cu, -(vs[near].mean() - cv)  # image v points down
        ahead = du * math.cos(yaw) + dv * math.sin(yaw)
        assert ahead > 0.1 * r_px, (p, ahead, r_px)


def _world_z_range(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> tuple[float, float]:
    """Lowest and highest world z (m) of geom g's bounding box."""
    centre, half = m.geom_aabb[g][:3], m.geom_aabb[g][3:]
    rot = d.geom_xmat[g].reshape(3, 3)
    z = d.geom_xpos[g][2] + rot[2] @ centre
    ext = np.abs(rot[2]) @ half
    return float(z - ext), float(z + ext)


@pytest.fixture(scope="module")
def warehouse():
    sim = wscene.build_scene().build()
    return sim


@pytest.mark.parametrize("lift", [0.0, 0.386])
def test_fetch_head_sits_on_the_torso_at_published_heights(warehouse, lift):
    m, d = warehouse.model, warehouse.data
    mujoco.mj_resetData(m, d)
    d.qpos[m.jnt_qposadr[m.joint("fetch/torso_lift_joint").id]] = lift
    mujoco.mj_forward(m, d)

    def geoms_of(body):
        b = m.body(f"fetch/{body}").id
        return [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and m.geom_group[g] <= 2]

    torso_top = max(_world_z_range(m, d, g)[1] for g in geoms_of("torso_lift_link"))
    head = [_world_z_range(m, d, g) for b in ("head_pan_link", "head_tilt_link")
            for g in geoms_of(b)]
    head_low, head_top = min(z for z, _ in head), max(z for _, z in head)
    assert abs(head_low - torso_top) <= 0.02, (head_low, torso_top)
    # Fetch data sheet: 1.096 .. 1.491 m tall, shoulder at 0.73 .. 1.11 m
    assert head_top == pytest.approx(1.096 + lift, abs=0.03)
    shoulder = d.xpos[m.body("fetch/shoulder_pan_link").id][2]
    assert shoulder == pytest.approx(0.726 + lift, abs=0.01)
    base = m.geom("fetch/base")
    assert 2 * base.size[0] == pytest.approx(0.56, abs=0.01)
    # the torso rises out of its shroud: no gap between base and torso at any lift
    low = min(_world_z_range(m, d, g)[0] for g in geoms_of("torso_lift_link"))
    shroud = _world_z_range(m, d, m.geom("fetch/torso_shroud").id)
    assert low < shroud[1] and shroud[0] <= _world_z_range(m, d, base.id)[1] + 0.01


def _projected_px(m, d, cam: str, p, q, height: int) -> tuple[float, tuple[float, float]]:
    """Pixel distance between world points p and q in camera ``cam`` of an image
    ``height`` px tall, and the image position (u, v) of p relative to the centre as a
    fraction of the half-height."""
    c = m.camera(cam).id
    f = 0.5 * height / math.tan(math.radians(float(m.cam_fovy[c])) / 2)
    rot = d.cam_xmat[c].reshape(3, 3)

    def px(x):
        v = rot.T @ (np.asarray(x, float) - d.cam_xpos[c])
        return np.array([f * v[0] / -v[2], f * v[1] / -v[2]])

    a, b = px(p), px(q)
    return float(np.linalg.norm(a - b)), (float(a[0]) / (0.5 * height), float(a[1]) / (0.5 * height))


def test_warehouse_default_views_show_the_tools_and_the_human(warehouse):
    from macmujoco.domains.warehouse.mujoco_env import INSET_FRACTION, WarehouseEnv

    m, d = warehouse.model, warehouse.data
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    params = inspect.signature(WarehouseEnv).parameters
    assert params["camera"].default == "perspective" and params["inset"].default is True
    w, h = params["render_size"].default
    # the room-wide view sees the whole room and the standing human's head
    hx, hy = wscene.HUMAN_XY
    sx, sy = wscene.ROOM
    for pt in ((hx, hy, 1.78), (0, 0, 0), (sx, 0, 0), (0, sy, 0), (sx, sy, 0.4)):
        _, (u, v) = _projected_px(m, d, "perspective", pt, pt, h)
        assert abs(u) <= w / h and abs(v) <= 1.0, pt
    # the human stands: head well above the feet in the image
    tall, _ = _projected_px(m, d, "perspective", (hx, hy, 0.0), (hx, hy, 1.78), h)
    assert tall > 60
    # in the station inset every 0.12 m tool is at least 20 px long (from the
    # straight-down overview it is ~11 px at 640 x 480)
    inset_h = (3 * int(round(INSET_FRACTION * w))) // 4
    lay = wscene.layout()
    for k, (x, y, z) in enumerate(lay.storage):
        c, s = math.cos(lay.tool_yaw), math.sin(lay.tool_yaw)
        a, b = (x - 0.06 * c, y - 0.06 * s, z), (x + 0.06 * c, y + 0.06 * s, z)
        length, (u, v) = _projected_px(m, d, "station", a, b, inset_h)
        assert length >= 20.0, (k, length)
        assert abs(u) <= 4 / 3 and abs(v) <= 1.0
        overview, _ = _projected_px(m, d, "overview", a, b, h)
        assert length > 1.8 * overview, (length, overview)


def test_warehouse_frame_has_the_station_inset():
    from macmujoco.domains.warehouse.mujoco_env import WarehouseEnv

    frames = {}
    for inset in (True, False):
        env = WarehouseEnv(render_mode="rgb_array", render_size=(320, 240), inset=inset)
        env.reset(seed=0)
        frames[inset] = env.render().astype(int)
        env.close()
    diff = np.abs(frames[True] - frames[False]).max(axis=2) > 0
    ys, xs = np.nonzero(diff)
    assert xs.max() < 0.45 * 320 and ys.min() > 0.3 * 240  # only the bottom-left corner
    assert diff.sum() > 0.5 * (0.4 * 320) * (0.3 * 240)
    with pytest.raises(ValueError, match="inset"):
        WarehouseEnv(inset="yes")


def test_fit_camera_frames_every_point_tightly():
    pts = [(x, y, z) for x in (0.0, 7.0) for y in (0.0, 5.0) for z in (0.0, 0.4)]
    for aspect, az in ((1.0, 90.0), (4 / 3, 90.0), (4 / 3, 250.0)):
        pos, xy = fit_camera(pts, 55.0, 45.0, aspect=aspect, margin=0.0, azimuth=az)
        right, up = np.array(xy[:3]), np.array(xy[3:])
        back = np.cross(right, up)
        t = math.tan(math.radians(22.5))
        us, vs = [], []
        for p in pts:
            v = np.asarray(p) - pos
            depth = -(v @ back)
            assert depth > 0
            us.append((v @ right) / (depth * t * aspect))
            vs.append((v @ up) / (depth * t))
        assert max(map(abs, us)) <= 1 + 1e-9 and max(map(abs, vs)) <= 1 + 1e-9
        assert max(max(map(abs, us)), max(map(abs, vs))) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="elevation"):
        fit_camera(pts, 90.0, 45.0)
