"""Domain randomisation (``randomize=``): parsing, seeded draws, ranges, nominal when off."""

from __future__ import annotations

import numpy as np
import pytest

import macmujoco
from macmujoco.sim.randomize import DEFAULT, Randomization, parse_randomization


def _model_arrays(env):
    m = env.sim.model
    return [m.body_mass.copy(), m.body_inertia.copy(), m.geom_friction.copy(),
            m.actuator_forcerange.copy(), m.dof_invweight0.copy()]


def test_parse_forms_and_defaults():
    assert parse_randomization(None) is None
    assert parse_randomization("off") is None
    assert parse_randomization("default") == DEFAULT
    r = parse_randomization("mass:0.8-1.2,friction:0.9-1.1")
    assert r.mass == (0.8, 1.2) and r.friction == (0.9, 1.1) and r.strength == (1.0, 1.0)
    assert r.jitter == 0.0
    r = parse_randomization("default,mass:0.5-1.5,jitter:0")
    assert r.mass == (0.5, 1.5) and r.jitter == 0.0 and r.friction == DEFAULT.friction
    assert parse_randomization({"strength": [0.9, 1.1], "pose_noise": 0.01}) == \
        Randomization(strength=(0.9, 1.1), pose_noise=0.01)
    assert parse_randomization("mass:1") is None  # a range that changes nothing: off


@pytest.mark.parametrize("spec, words", [
    ("heavy", "not NAME:VALUE"),
    ("weight:0.8-1.2", "unknown range 'weight'"),
    ("mass:1.2-0.8", "0 < LO <= HI"),
    ("mass:0-1", "0 < LO <= HI"),
    ("mass:a-b", "is not a number"),
    ("jitter:-0.1", "must be >= 0"),
    ("mass:0.8-1.2-1.4", "is not a number"),
    (3, "must be a string or a dict"),
])
def test_bad_specs_raise_clearly(spec, words):
    with pytest.raises(ValueError, match="randomize=") as e:
        macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4, randomize=spec)
    assert words in str(e.value)
    assert "\n" not in str(e.value)


def test_same_seed_same_draw_different_seeds_differ_inside_the_ranges():
    env = macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4, randomize="default")
    nominal = macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4)
    nom = _model_arrays(nominal)
    _, infos = env.reset(seed=5)
    draw, arrays = infos["robot_0"]["randomization"], _model_arrays(env)
    obs_state = env.state().copy()
    env.reset(seed=6)
    other = env.randomization
    assert other["mass"] != draw["mass"] and other["jitter"] != draw["jitter"]
    _, infos = env.reset(seed=5)
    assert infos["robot_1"]["randomization"] == draw
    for a, b in zip(_model_arrays(env), arrays):
        assert np.array_equal(a, b)  # bitwise the same model
    assert np.array_equal(env.state(), obs_state)  # and the same jittered start
    for what in ("mass", "friction", "strength"):
        vals = list(draw[what].values())
        assert vals and all(0.8 <= v <= 1.2 for v in vals), (what, vals)
    # the model carries the draw: the big box's mass is its nominal times its factor
    b = env.sim.index.id("body", "bb/box")
    assert env.sim.model.body_mass[b] == pytest.approx(nom[0][b] * draw["mass"]["bb"])
    wheel = env.sim.index.id("actuator", "tb0/wheel_left")
    assert env.sim.model.actuator_forcerange[wheel, 1] == pytest.approx(
        nom[3][wheel, 1] * draw["strength"]["tb0/wheel_left"])
    for dx, dy, dyaw in draw["jitter"].values():
        assert abs(dx) <= 0.02 and abs(dy) <= 0.02 and abs(dyaw) <= 0.03
    x, y, _ = env.robots[0].pose()
    x0, y0, _ = nominal.robots[0].pose()
    assert (x - x0, y - y0) == pytest.approx(tuple(draw["jitter"]["tb0"][:2]), abs=1e-9)


def test_draws_never_compound_and_off_is_nominal_bitwise():
    env = macmujoco.make("CaptureTarget-v0", backend="mujoco", grid_size=4,
                         randomize="mass:0.5-1.5")
    off = macmujoco.make("CaptureTarget-v0", backend="mujoco", grid_size=4)
    nom = _model_arrays(off)
    for seed in range(4):
        env.reset(seed=seed)
    env._randomizer.restore()
    for a, b in zip(_model_arrays(env), nom):
        assert np.array_equal(a, b)
    # off: no key in infos, the model untouched by resets
    _, infos = off.reset(seed=1)
    assert "randomization" not in infos["robot_0"] and off.randomization is None
    for a, b in zip(_model_arrays(off), nom):
        assert np.array_equal(a, b)


def test_sensor_noise_is_seeded_and_constant_within_a_control_period():
    env = macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4,
                         randomize="pose_noise:0.05,range_noise:0.02")
    env.reset(seed=2)
    r = env.robots[0]
    a, b = r.localise(), r.localise()
    assert a == b and a != r.pose()
    assert abs(a[0] - r.pose()[0]) < 0.25
    first = a
    env.step({"robot_0": 7, "robot_1": 7})
    assert r.localise() != first
    env.reset(seed=2)
    assert r.localise() == first
    assert r.front_range() == min(r.ranges())


def test_warehouse_randomised_leaves_tables_alone_and_records_the_draw():
    env = macmujoco.make("WarehouseToolDelivery-v0", backend="mujoco", randomize="default")
    _, infos = env.reset(seed=0)
    draw = infos["fetch_0"]["randomization"] if "fetch_0" in infos else \
        next(iter(infos.values()))["randomization"]
    assert "table" not in draw["mass"] and {"tb0", "tb1", "tool0"} <= set(draw["mass"])
    assert set(draw["jitter"]) == {"tb0", "tb1"}  # the Fetch is bolted down
