"""The abstract Capture Target torus pins the reference rules of DOMAINS.md ("The
reference rules, exactly"): tick order and the two capture checks, the Move_to_Target
planner (flat-grid distance, random ties, slip), its goal memory, independent start
draws, the observation scales, flicker, noise and the horizon.

Constructed situations use the test-only hook ``env.place(...)`` (cells, what each robot
saw in its latest look, its goal memory); statistical checks use 4.5 sigma bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bitwise import bitwise_equal

import macmujoco
from macmujoco.abstract.canvas import RED, ROBOT_COLORS
from macmujoco.domains.capture_target.abstract import AbstractCaptureTargetEnv
from macmujoco.domains.capture_target.spec import (
    DOWN,
    LEFT,
    RIGHT,
    STAY,
    UP,
    greedy_moves,
    obs_scale,
)
from macmujoco.policies import make_policy, run_episode
from macmujoco.status import describe_status

A = ("robot_0", "robot_1")
MOVE_TO_TARGET, MSTAY = 0, 1
STEP = {UP: (0, 1), DOWN: (0, -1), LEFT: (-1, 0), RIGHT: (1, 0), STAY: (0, 0)}


def make(**kw) -> AbstractCaptureTargetEnv:
    return macmujoco.make("CaptureTarget-v0", backend="abstract", **kw)


def wrap_delta(a: int, b: int, n: int) -> int:
    d = (b - a) % n
    return d - n if d > n // 2 else d


def near(count: int, total: int, p: float) -> bool:
    """``count`` successes of ``total`` are within 4.5 sigma of rate ``p``."""
    return abs(count - total * p) <= 4.5 * math.sqrt(total * p * (1 - p))


def acts(a0: int, a1: int) -> dict[str, int]:
    return {"robot_0": a0, "robot_1": a1}


# ------------------------------------------------------------------ construction
def test_defaults_and_validation():
    env = make()
    assert env.horizon == 60 and env.flicker == 0.3 and env.noise == 0.1
    assert env.action_names[0] == ["Move_to_Target", "Stay"]
    assert make(actions="primitive").action_names[0] == ["up", "down", "left", "right", "stay"]
    space = env.observation_space("robot_0")
    assert space.shape == (4,) and space.low.min() == -1.0 and space.high.max() == 1.0
    space = make(actions="primitive").observation_space("robot_0")
    assert space.low.min() == -1.0 and space.high.max() == 2.0
    for name in ("flicker", "noise"):
        for bad in (-0.1, 1.5, "0.3", None):
            with pytest.raises(ValueError, match=name):
                make(**{name: bad})
    for bad in (2, 31, 4.0):
        with pytest.raises(ValueError, match="grid_size"):
            make(grid_size=bad)
    with pytest.raises(ValueError, match="actions"):
        obs_scale(4, "joint")


def test_place_validates_and_needs_an_episode():
    env = make(grid_size=5)
    with pytest.raises(RuntimeError, match="reset"):
        env.place(robot_0=(0, 0))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="cell x"):
        env.place(robot_0=(5, 0))
    with pytest.raises(ValueError, match="goal y"):
        env.place(goals=((0, 0), (0, -1)))


# ------------------------------------------------------------------ start draws
def test_start_cells_are_independent_uniform_draws_that_may_coincide():
    n, seeds = 3, 4000
    env = make(grid_size=n)
    same01 = same0t = same1t = all3 = 0
    cell_counts = np.zeros(n * n)
    for seed in range(seeds):
        env.reset(seed=seed)
        p = env.positions()
        same01 += p["robot_0"] == p["robot_1"]
        same0t += p["robot_0"] == p["target"]
        same1t += p["robot_1"] == p["target"]
        all3 += p["robot_0"] == p["robot_1"] == p["target"]
        cell_counts[p["target"][0] + n * p["target"][1]] += 1
    for count in (same01, same0t, same1t):
        assert near(count, seeds, 1 / n**2), count
    assert all3 > 0 and near(all3, seeds, 1 / n**4), all3
    assert all(near(int(c), seeds, 1 / n**2) for c in cell_counts), cell_counts


# ------------------------------------------------------------------ observations
@pytest.mark.parametrize("kind, scale", [("macro", 7.0), ("primitive", 3.0)])
def test_observation_scales_macro_vs_primitive(kind, scale):
    env = make(grid_size=7, actions=kind)
    assert env.obs_scale == obs_scale(7, kind) == scale
    env.reset(seed=0)
    obs = env.place(robot_0=(6, 1), robot_1=(0, 6), target=(3, 5), seen=(True, False))
    f = np.float32
    assert obs["robot_0"].dtype == np.float32
    assert obs["robot_0"].tolist() == [f(6 / scale), f(1 / scale), f(3 / scale), f(5 / scale)]
    assert obs["robot_1"].tolist() == [f(0.0), f(6 / scale), -1.0, -1.0]  # hidden: -1, -1
    assert env.state().tolist() == [f(v / scale) for v in (6, 1, 0, 6, 3, 5)]
    space = env.observation_space("robot_0")
    for o in obs.values():
        assert space.contains(o)
    # the extreme cell fits the space: (N-1)/N for macro, 2 for primitive
    obs = env.place(robot_0=(6, 6), target=(6, 6), seen=(True, True))
    assert space.contains(obs["robot_0"]) and obs["robot_0"].max() == f(6 / scale)


def test_observation_matches_the_cells_every_tick():
    for kind in ("macro", "primitive"):
        env = make(grid_size=5, actions=kind, flicker=0.5)
        s = env.obs_scale
        obs, infos = env.reset(seed=4)
        checked = 0
        for _ in range(300):
            if not env.agents:
                obs, infos = env.reset()
            pos = env.positions()
            for i, a in enumerate(A):
                if not infos[a]["mac_done"]:
                    continue
                checked += 1
                o = obs[a]
                assert tuple(np.round(o[:2] * s).astype(int)) == pos[a]
                if env.sees_target(i):
                    assert tuple(np.round(o[2:] * s).astype(int)) == pos["target"]
                else:
                    assert o[2:].tolist() == [-1.0, -1.0]
            np.testing.assert_allclose(env.state() * s, np.array(
                [*pos["robot_0"], *pos["robot_1"], *pos["target"]]), atol=1e-5)
            rng_a = (env.tick * 7 + 3) % env.n_actions[0]
            obs, _, _, _, infos = env.step(acts(rng_a, (rng_a + 1) % env.n_actions[0]))
        assert checked > 300


def test_flicker_rate():
    env = make(grid_size=10, actions="primitive", horizon=10**6)
    obs, _ = env.reset(seed=1)
    hidden = total = 0
    for _ in range(10000):
        if not env.agents:
            obs, _ = env.reset()
        obs, *_ = env.step(acts(STAY, STAY))
        for a in A:
            hidden += bool(obs[a][2] < 0)
            total += 1
    assert total == 20000 and near(hidden, total, 0.3)
    env = make(grid_size=10, actions="primitive", flicker=0.0)
    obs, _ = env.reset(seed=1)
    assert all(obs[a][2] >= 0 for a in A)
    env = make(grid_size=10, actions="primitive", flicker=1.0)
    obs, _ = env.reset(seed=1)
    assert all(obs[a][2:].tolist() == [-1.0, -1.0] for a in A)


# ------------------------------------------------------------------ target motion
def test_target_moves_uniformly_among_five():
    env = make(grid_size=10, actions="primitive", horizon=10**6)
    counts = np.zeros(5)
    env.reset(seed=0)
    env.place(robot_0=(0, 0), robot_1=(5, 5))  # robots apart and staying: no capture
    for _ in range(10000):
        before = env.positions()["target"]
        _, _, term, _, _ = env.step(acts(STAY, STAY))
        assert not term["robot_0"]
        after = env.positions()["target"]
        dx, dy = wrap_delta(before[0], after[0], 10), wrap_delta(before[1], after[1], 10)
        counts[{v: k for k, v in STEP.items()}[dx, dy]] += 1
    assert counts.sum() == 10000
    assert all(near(int(c), 10000, 0.2) for c in counts), counts


# ------------------------------------------------------------------ tick order
def test_captured_before_the_target_moves_the_target_stays():
    """Robots step onto the target's cell: captured at once, whatever the target drew."""
    for seed in range(200):
        env = make(grid_size=5, actions="primitive", noise=0.0)
        env.reset(seed=seed)
        env.place(robot_0=(1, 2), robot_1=(2, 3), target=(2, 2))
        _, rew, term, trunc, _ = env.step(acts(RIGHT, DOWN))
        assert env.positions() == {"robot_0": (2, 2), "robot_1": (2, 2), "target": (2, 2)}
        assert rew["robot_0"] == rew["robot_1"] == 1.0
        assert term["robot_0"] and not trunc["robot_0"] and env.tick == 1
        assert env.agents == [] and env.episode_return == 1.0


def test_captured_after_the_target_moves():
    """Robots on one cell next to the target: captured iff the target steps onto them."""
    captured = 0
    seeds = 1000
    for seed in range(seeds):
        env = make(grid_size=5, actions="primitive", noise=0.0)
        env.reset(seed=seed)
        env.place(robot_0=(1, 2), robot_1=(2, 3), target=(3, 2))
        _, rew, term, _, _ = env.step(acts(RIGHT, DOWN))  # both onto (2, 2)
        pos = env.positions()
        assert pos["robot_0"] == pos["robot_1"] == (2, 2)
        assert pos["target"] in {(2, 2), (3, 3), (3, 1), (4, 2), (3, 2)}
        if pos["target"] == (2, 2):
            captured += 1
            assert rew["robot_0"] == 1.0 and term["robot_0"] and env.tick == 1
        else:
            assert rew["robot_0"] == 0.0 and not term["robot_0"] and env.agents == list(A)
    assert near(captured, seeds, 0.2), captured


def test_one_robot_on_the_target_is_not_enough():
    env = make(grid_size=5, actions="primitive", noise=0.0)
    env.reset(seed=2)
    env.place(robot_0=(1, 2), robot_1=(4, 4), target=(2, 2))
    _, rew, term, _, _ = env.step(acts(RIGHT, STAY))
    assert env.positions()["robot_0"] == (2, 2)
    assert rew["robot_0"] == 0.0 and not term["robot_0"]


def test_capture_reward_iff_both_on_the_target():
    captured = 0
    for seed in range(60):
        env = make(grid_size=4)
        pol = make_policy("optimal", env)
        obs, infos = env.reset(seed=seed)
        pol.reset(seed)
        while env.agents:
            obs, rew, term, trunc, infos = env.step(pol.act(obs, infos))
            pos = env.positions()
            together = pos["robot_0"] == pos["robot_1"] == pos["target"]
            assert (rew["robot_0"] == 1.0) == together == term["robot_0"]
            assert rew["robot_0"] in (0.0, 1.0)
            if term["robot_0"]:
                captured += 1
            if trunc["robot_0"]:
                assert env.tick == 60
    assert captured >= 55  # the chase nearly always captures on 4 x 4


def test_horizon_truncates():
    env = make(grid_size=10, flicker=1.0, horizon=60)
    env.reset(seed=0)
    env.place(robot_0=(0, 0), robot_1=(5, 5))
    for t in range(1, 61):
        _, rew, term, trunc, _ = env.step(acts(MSTAY, MSTAY))
        assert rew["robot_0"] == 0.0 and not term["robot_0"]
        assert trunc["robot_0"] == (t == 60)
    assert env.tick == 60 and env.agents == []


# ------------------------------------------------------------------ noise
@pytest.mark.parametrize("move", [UP, DOWN, LEFT, RIGHT])
def test_transition_noise_slips_sideways(move):
    n = 12
    env = make(grid_size=n, actions="primitive", horizon=10**6)
    env.reset(seed=move)
    outcomes = {"ahead": 0, "side_a": 0, "side_b": 0}
    intended = STEP[move]
    sides = [(intended[1], intended[0]), (-intended[1], -intended[0])]
    for _ in range(6000):
        if not env.agents:
            env.reset()
        before = env.positions()["robot_0"]
        env.step(acts(move, STAY))
        after = env.positions()["robot_0"]
        d = (wrap_delta(before[0], after[0], n), wrap_delta(before[1], after[1], n))
        if d == intended:
            outcomes["ahead"] += 1
        elif d == sides[0]:
            outcomes["side_a"] += 1
        else:
            assert d == sides[1], d
            outcomes["side_b"] += 1
    total = sum(outcomes.values())
    assert total == 6000
    assert near(outcomes["side_a"], total, 0.05) and near(outcomes["side_b"], total, 0.05)


def test_stay_never_slips_and_the_torus_wraps():
    env = make(grid_size=5, actions="primitive", noise=1.0, horizon=1000)
    env.reset(seed=0)
    env.place(robot_0=(0, 0), robot_1=(3, 3))
    for _ in range(30):
        env.step(acts(STAY, STAY))
        assert env.positions()["robot_0"] == (0, 0) and env.positions()["robot_1"] == (3, 3)
    env = make(grid_size=5, actions="primitive", noise=0.0, horizon=1000)
    env.reset(seed=0)
    env.place(robot_0=(0, 4), robot_1=(2, 2))  # robot 0's path never meets robot 1
    path = []
    for move in (LEFT, UP, RIGHT, DOWN):
        env.step(acts(move, STAY))
        path.append(env.positions()["robot_0"])
    assert path == [(4, 4), (4, 0), (0, 0), (0, 4)]


# ------------------------------------------------------------------ planner
def test_greedy_moves_is_the_flat_distance_argmin_over_wrapped_candidates():
    # brute force: straight-line distance on the flat grid from each wrapped candidate
    n = 6
    for x in range(n):
        for y in range(n):
            for gx in range(n):
                for gy in range(n):
                    cand = {d: ((x + dx) % n, (y + dy) % n) for d, (dx, dy) in STEP.items()}
                    dist = {d: math.hypot(c[0] - gx, c[1] - gy) for d, c in cand.items()}
                    best = min(dist.values())
                    want = tuple(d for d in (UP, DOWN, LEFT, RIGHT, STAY)
                                 if math.isclose(dist[d], best))
                    assert greedy_moves(x, y, gx, gy, n) == want
    assert greedy_moves(1, 5, 9, 5, 10) == (RIGHT,)  # the wrap shortcut is not taken
    assert greedy_moves(0, 5, 8, 5, 10) == (LEFT,)  # the wrapped cell (9, 5) is flat-closer
    assert greedy_moves(2, 2, 4, 4, 10) == (UP, RIGHT)  # a tie
    assert greedy_moves(0, 0, 9, 9, 10) == (DOWN, LEFT)  # a tie across both borders
    assert greedy_moves(3, 3, 3, 3, 10) == (STAY,)
    assert greedy_moves(0, 0, 9, 0, 10, wrap=False) == (RIGHT,)  # walled: no wrap at all
    assert greedy_moves(0, 5, 0, 6, 10, wrap=False) == (UP,)


def _chase(env, start, goal, ticks_max=30):
    """Robot 0 runs Move_to_Target from ``start`` towards a remembered ``goal`` that it
    no longer sees (flicker 1); returns its cells tick by tick and the last infos."""
    env.reset(seed=0)
    env.place(robot_0=start, robot_1=(5, 0), seen=(False, False), goals=(goal, None))
    path = []
    for _ in range(ticks_max):
        _, _, term, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
        assert not term["robot_0"]
        path.append(env.positions()["robot_0"])
        if infos["robot_0"]["mac_done"]:
            return path, infos
    raise AssertionError("Move_to_Target did not end")


def test_move_to_target_does_not_take_the_wrap_around_shortcut():
    env = make(grid_size=10, flicker=1.0, noise=0.0, horizon=100)
    path, infos = _chase(env, (1, 5), (9, 5))
    assert path == [(x, 5) for x in range(2, 10)]  # 8 ticks east, not 2 west
    assert infos["robot_0"]["mac_ticks"] == 8 and describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    path, infos = _chase(env, (0, 5), (8, 5))  # the wrapped neighbour is flat-closer
    assert path == [(9, 5), (8, 5)] and infos["robot_0"]["mac_ticks"] == 2
    assert env.last_seen(0) == (8, 5)


def test_move_to_target_runs_frozen_and_ends_on_the_goal_cell():
    env = make(grid_size=10, flicker=1.0, noise=0.0, horizon=100)
    env.reset(seed=3)
    obs0 = env.place(robot_0=(2, 6), robot_1=(9, 9), seen=(False, False),
                     goals=((5, 2), None))["robot_0"]
    cells = []
    for t in range(1, 8):
        obs, _, term, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
        x, y = env.positions()["robot_0"]
        px, py = cells[-1] if cells else (2, 6)
        assert abs(x - px) + abs(y - py) == 1 and 2 <= x <= 5 and 2 <= y <= 6  # monotone
        cells.append((x, y))
        assert infos["robot_0"]["mac_ticks"] == t and not term["robot_0"]
        if t < 7:
            assert describe_status(infos["robot_0"]["mac_status"]) == "running"
            assert not infos["robot_0"]["mac_done"] and obs["robot_0"] is obs0  # frozen
    assert cells[-1] == (5, 2) and infos["robot_0"]["mac_done"]  # 7 ticks = Manhattan
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert obs["robot_0"].tolist()[:2] == [np.float32(0.5), np.float32(0.2)]  # fresh
    # started on the goal cell: one tick, no move, succeeded
    _, _, _, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert infos["robot_0"]["mac_ticks"] == 1 and infos["robot_0"]["mac_done"]
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert env.positions()["robot_0"] == (5, 2)


def test_move_to_target_ties_are_broken_at_random():
    for start, goal, tied in (((2, 2), (4, 4), {(2, 3), (3, 2)}),
                              ((0, 0), (9, 9), {(9, 0), (0, 9)})):
        counts = {c: 0 for c in tied}
        seeds = 400
        for seed in range(seeds):
            env = make(grid_size=10, flicker=1.0, noise=0.0)
            env.reset(seed=seed)
            env.place(robot_0=start, robot_1=(5, 0), seen=(False, False), goals=(goal, None))
            env.step(acts(MOVE_TO_TARGET, MSTAY))
            cell = env.positions()["robot_0"]
            assert cell in tied  # never a non-minimal candidate
            counts[cell] += 1
        assert all(near(c, seeds, 0.5) for c in counts.values()), counts


def test_move_to_target_slip_applies_after_the_choice_but_not_to_stay():
    env = make(grid_size=10, flicker=1.0, noise=1.0)
    sides = set()
    for seed in range(40):
        env.reset(seed=seed)
        env.place(robot_0=(2, 2), robot_1=(9, 9), seen=(False, False), goals=((2, 5), None))
        _, _, _, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))  # UP, always slips
        cell = env.positions()["robot_0"]
        assert cell in {(1, 2), (3, 2)}
        assert describe_status(infos["robot_0"]["mac_status"]) == "running"
        sides.add(cell)
        # on the goal: the stay candidate, no slip, ends
        env.place(robot_0=(2, 5))
        _, _, _, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
        assert env.positions()["robot_0"] == (2, 5)
        assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded" and infos["robot_0"]["mac_done"]
    assert sides == {(1, 2), (3, 2)}
    env = make(grid_size=12, flicker=1.0, noise=0.1)
    slips = 0
    for seed in range(3000):
        env.reset(seed=seed)
        env.place(robot_0=(5, 2), robot_1=(0, 0), seen=(False, False), goals=((5, 9), None))
        env.step(acts(MOVE_TO_TARGET, MSTAY))
        slips += env.positions()["robot_0"] != (5, 3)
    assert near(slips, 3000, 0.1), slips


# ------------------------------------------------------------------ goal memory
def test_move_to_target_with_no_target_ever_seen_ends_at_once():
    env = make(grid_size=10, flicker=1.0, noise=0.0)
    env.reset(seed=3)
    before = env.positions()
    _, rew, term, _, infos = env.step(acts(MOVE_TO_TARGET, MOVE_TO_TARGET))
    for i, a in enumerate(A):
        assert infos[a]["mac_done"] and infos[a]["mac_ticks"] == 1
        assert describe_status(infos[a]["mac_status"]) == "failed"
        assert "never seen" in env.reason(a)
        assert env.positions()[a] == before[a]  # no move
        assert env.last_seen(i) is None
    assert env.tick == 1


def test_goal_memory_updates_only_while_running_move_to_target_and_seeing():
    env = make(grid_size=10, flicker=1.0, noise=0.0, horizon=100)
    env.reset(seed=1)
    # both see the target at (7, 3); robot 0 stays, robot 1 runs Move_to_Target
    env.place(robot_0=(1, 3), robot_1=(9, 8), target=(7, 3), seen=(True, True))
    _, _, _, _, infos = env.step(acts(MSTAY, MOVE_TO_TARGET))
    assert env.last_seen(0) is None  # seen while staying: not remembered
    assert env.last_seen(1) == (7, 3)  # seen while running Move_to_Target
    assert env.positions()["robot_1"] == (9, 7)  # flat-closest neighbour of (9, 8)
    assert not env.sees_target(0)  # flicker 1 from now on
    # robot 0 saw the target while staying, but has no goal: Move_to_Target ends at once
    _, _, _, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed" and env.positions()["robot_0"] == (1, 3)
    # robot 0 sees the target now (at (4, 4)) while starting Move_to_Target: that is its goal
    env.place(target=(4, 4), seen=(True, False))
    env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert env.last_seen(0) == (4, 4)
    assert env.last_seen(1) == (7, 3)  # robot 1 stayed and did not see: unchanged
    # unseen from now on: it keeps heading to (4, 4) wherever the target goes, and ends there
    ticks = 1
    while not env.ready()[0]:
        env.place(target=(8, 8))  # far away; not seen
        _, _, term, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
        ticks += 1
        assert env.last_seen(0) == (4, 4) and not term["robot_0"]
    assert env.positions()["robot_0"] == (4, 4) and ticks == 4  # (1,3) -> (4,4): 4 moves
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    # seen again while running: the goal follows the sighting of that tick
    env.place(robot_0=(4, 4), target=(6, 4), seen=(True, False))
    env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert env.last_seen(0) == (6, 4) and env.positions()["robot_0"] == (5, 4)
    env.place(target=(5, 6), seen=(True, False))  # mid-run sighting
    _, _, _, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert env.last_seen(0) == (5, 6) and env.positions()["robot_0"] == (5, 5)
    assert describe_status(infos["robot_0"]["mac_status"]) == "running"
    # a Stay that sees the target elsewhere leaves the memory alone
    env.place(robot_0=(5, 6), target=(0, 0), seen=(True, True))
    env.step(acts(MOVE_TO_TARGET, MSTAY))  # still running, seen at (0, 0): new goal
    assert env.last_seen(0) == (0, 0)
    while not env.ready()[0]:
        env.step(acts(MOVE_TO_TARGET, MSTAY))
    env.place(target=(2, 9), seen=(True, True))
    env.step(acts(MSTAY, MSTAY))
    assert env.last_seen(0) == (0, 0) and env.last_seen(1) == (7, 3)


def test_a_capture_during_a_running_move_to_target_leaves_it_running():
    """Robot 0 crosses the target's cell on the way to an older goal: captured, and its
    macro-action (and macro-observation) stays as it was (the reference)."""
    env = make(grid_size=6, flicker=1.0, noise=0.0)
    env.reset(seed=0)
    obs0 = env.place(robot_0=(1, 2), robot_1=(2, 2), target=(2, 2), seen=(False, False),
                     goals=((4, 2), None))["robot_0"]
    obs, rew, term, _, infos = env.step(acts(MOVE_TO_TARGET, MSTAY))
    assert env.positions() == {"robot_0": (2, 2), "robot_1": (2, 2), "target": (2, 2)}
    assert rew["robot_0"] == 1.0 and term["robot_0"] and env.tick == 1
    assert describe_status(infos["robot_0"]["mac_status"]) == "running" and not infos["robot_0"]["mac_done"]
    assert obs["robot_0"] is obs0  # frozen
    assert infos["robot_1"]["mac_done"] and obs["robot_1"][:2].tolist() == [
        np.float32(2 / 6)] * 2


# ------------------------------------------------------------------ policies
def test_macro_and_primitive_chases_agree_in_distribution():
    """Move_to_Target is the greedy chase: the scripted primitive chase (the same planner
    on primitive moves) captures at the same rate and as fast."""
    seeds = 600
    stats = {}
    for kind in ("macro", "primitive"):
        env = make(grid_size=6, actions=kind)
        pol = make_policy("optimal", env)
        eps = [run_episode(env, pol, seed) for seed in range(seeds)]
        stats[kind] = (np.array([e.terminated for e in eps], float),
                       np.array([e.ticks for e in eps], float))
    (wm, tm), (wp, tp) = stats["macro"], stats["primitive"]
    se_w = math.sqrt(wm.var(ddof=1) / seeds + wp.var(ddof=1) / seeds) + 1e-9
    se_t = math.sqrt(tm.var(ddof=1) / seeds + tp.var(ddof=1) / seeds)
    assert abs(wm.mean() - wp.mean()) < 4.5 * se_w + 0.01
    assert abs(tm.mean() - tp.mean()) < 4.5 * se_t
    assert wm.mean() > 0.9 and tm.mean() < 40


def test_primitive_policy_moves_like_the_planner():
    env = make(grid_size=10, actions="primitive", flicker=0.0, noise=0.0)
    pol = make_policy("optimal", env)
    obs, infos = env.reset(seed=0)
    pol.reset(0)
    obs = env.place(robot_0=(1, 5), robot_1=(0, 5), target=(9, 5), seen=(True, True))
    a = pol.act(obs, infos)
    assert a == {"robot_0": RIGHT, "robot_1": LEFT}  # flat-distance planner, wrapped cells
    obs = env.place(robot_0=(2, 2), robot_1=(9, 9), target=(4, 4), seen=(True, False))
    seen = {pol.act(obs, infos)["robot_0"] for _ in range(40)}
    assert seen == {UP, RIGHT}


def test_same_seed_same_actions_bitwise_identical():
    for kind in ("macro", "primitive"):
        def rollout(env, seed):
            rng = np.random.default_rng(seed + 100)
            out = [env.reset(seed=seed)]
            for _ in range(200):
                if not env.agents:
                    out.append(env.reset())
                out.append(env.step({a: int(rng.integers(env.action_space(a).n)) for a in A}))
                out.append(env.state())
            return out
        env = make(grid_size=4, actions=kind)
        a = rollout(env, 5)
        rollout(env, 9)
        assert bitwise_equal(a, rollout(env, 5))
        assert bitwise_equal(a, rollout(make(grid_size=4, actions=kind), 5))
        assert not bitwise_equal(a, rollout(env, 6))


def test_render():
    env = make(grid_size=8, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (480, 480, 3)
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {RED, ROBOT_COLORS[0], ROBOT_COLORS[1]} <= colours
