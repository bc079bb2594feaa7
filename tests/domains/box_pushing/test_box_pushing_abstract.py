"""The abstract Box Pushing grid pins the reference rules of DOMAINS.md ("The reference
rules, exactly"): layouts, the greedy Move_to, Push, the joint push and its latch, the
observation, the primitive version, horizons, the odd-size extension, and the scripted
optimum against an exhaustive search. Each rule is set up in a constructed situation
(:meth:`AbstractBoxPushingEnv.place`) and checked for exact cells, headings, rewards
and tick counts. The recorded reference episodes are replayed in
``test_reference_replay.py``."""

from __future__ import annotations

import numpy as np
import pytest

import macmujoco
from macmujoco.abstract.canvas import BIG_BOX, GOAL, ROBOT_COLORS, SMALL_BOX
from macmujoco.domains.box_pushing.abstract import AbstractBoxPushingEnv
from macmujoco.domains.box_pushing.policies import macro_plan, plan_ticks
from macmujoco.domains.box_pushing.spec import (
    BIG,
    BOUNDARY,
    EAST,
    EMPTY,
    FRONT_BITS,
    FRONT_ONEHOT,
    NORTH,
    OBS_NAMES,
    SMALL,
    SOUTH,
    TEAMMATE,
    WALL,
    WEST,
    layout,
    observation_of,
)
from macmujoco.policies import discounted_return, make_policy, run_episode
from macmujoco.status import describe_status

M2S0, M2S1, M2B0, M2B1, PUSH, LEFT, RIGHT, STAY = range(8)
P_FWD, P_LEFT, P_RIGHT, P_STAY = range(4)
A = ("robot_0", "robot_1")


def make(n: int = 10, **kw) -> AbstractBoxPushingEnv:
    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=n, **kw)
    env.reset(seed=0)
    return env


def step(env, a0: int, a1: int):
    obs, rew, term, trunc, infos = env.step({"robot_0": a0, "robot_1": a1})
    return obs, rew["robot_0"], term["robot_0"], trunc["robot_0"], infos


def run_macro(env, a0: int, a1: int = STAY, agent: int = 0, max_ticks: int = 60):
    """Start ``a0``/``a1`` and step until agent ``agent``'s macro-action ends."""
    ticks, total = 0, 0.0
    acts = (a0, a1)
    while True:
        obs, r, term, trunc, infos = step(env, *acts)
        ticks += 1
        total += r
        acts = (STAY, STAY)
        if infos[A[agent]]["mac_done"] or term or trunc or ticks >= max_ticks:
            return ticks, total, obs, infos, term


def trace(env, a0: int, agent: int = 0, max_ticks: int = 40):
    """Run macro-action ``a0`` of ``agent`` (the other Stays); the robot's
    (x, y, heading) after every tick until it ends."""
    out = []
    acts = [STAY, STAY]
    acts[agent] = a0
    for _ in range(max_ticks):
        *_, infos = step(env, *acts)
        acts = [STAY, STAY]
        out.append(env.positions()[A[agent]])
        if infos[A[agent]]["mac_done"]:
            return out
    raise AssertionError(f"did not end in {max_ticks} ticks: {out[-5:]}")


def obs_of(*classes):
    return np.eye(5, dtype=np.float32)[list(classes)].sum(0).tolist()


def centre(cell):
    return tuple(c + 0.5 for c in cell[:2])


# ---------------------------------------------------------------- layouts
@pytest.mark.parametrize("n", [8, 10, 14, 30])
def test_layout_large(n):
    lay = layout(n)
    (r0, r1) = lay.robots
    assert centre(r0) == (1.5, 1.5) and r0[2] == EAST
    assert centre(r1) == (n - 1.5, 1.5) and r1[2] == WEST
    h = n // 2
    assert [centre(b) for b in lay.small_boxes] == [(1.5, h + 0.5), (n - 1.5, h + 0.5)]
    assert centre(lay.big_box) == (h - 0.5, h + 0.5)  # left half; right half at x + 1
    assert [centre(w) for w in lay.waypoints()] == [
        (1.5, h - 0.5), (n - 1.5, h - 0.5), (h - 0.5, h - 0.5), (h + 0.5, h - 0.5)]


def test_layout_small_sizes():
    six = layout(6)
    assert [centre(r) for r in six.robots] == [(0.5, 1.5), (5.5, 1.5)]
    assert [centre(b) for b in six.small_boxes] == [(0.5, 3.5), (5.5, 3.5)]
    assert six.big_box[0] + 1.0 == 3.0 and six.big_box[1] + 0.5 == 3.5  # centred at x=3
    assert {w[1] + 0.5 for w in six.waypoints()} == {2.5}
    four = layout(4)
    assert [centre(r) for r in four.robots] == [(0.5, 0.5), (3.5, 0.5)]
    assert [centre(b)[0] for b in four.small_boxes] == [0.5, 3.5]
    assert four.big_box[0] + 1.0 == 2.0
    assert {b[1] + 0.5 for b in (*four.small_boxes, four.big_box)} == {2.5}


@pytest.mark.parametrize("bad", [3, 31, 0, -4, 10.0, "10", True, None])
def test_grid_size_validation(bad):
    with pytest.raises(ValueError, match=r"grid_size.*\[4, 30\]"):
        AbstractBoxPushingEnv(grid_size=bad)


def test_identity_defaults_horizons_and_state():
    env = make(10)
    assert env.horizon == 100 and env.backend == "abstract" and env.env_id == "BoxPushing-v0"
    assert env.action_names[0][PUSH] == "Push" and env.n_actions == [8, 8]
    prim = make(10, actions="primitive")
    assert prim.action_names[0] == ["Move_forward", "Turn_left", "Turn_right", "Stay"]
    assert prim.horizon == 50  # the reference's primitive default
    assert make(10, actions="primitive", horizon=60).horizon == 60
    s = env.state()
    np.testing.assert_allclose(s[:6], [0.15, 0.15, 0, 1, 0, 0])
    np.testing.assert_allclose(s[6:12], [0.85, 0.15, 0, 0, 0, 1])
    np.testing.assert_allclose(s[12:], [0.15, 0.55, 0.85, 0.55, 0.5, 0.55], rtol=1e-6)


def test_observation_order_and_reset_observation():
    assert OBS_NAMES == ("small box", "big box", "empty", "wall", "teammate")
    assert (SMALL, BIG, EMPTY, WALL, TEAMMATE) == (0, 1, 2, 3, 4) and BOUNDARY == WALL
    assert FRONT_ONEHOT[TEAMMATE].tolist() == [0, 0, 0, 0, 1]
    assert observation_of([SMALL, TEAMMATE]).tolist() == [1, 0, 0, 0, 1]
    assert observation_of([]) is FRONT_BITS[1 << EMPTY]
    for n in (4, 6, 10):
        for kind in ("macro", "primitive"):
            env = AbstractBoxPushingEnv(grid_size=n, actions=kind)
            obs, _ = env.reset(seed=3)
            assert all(obs[a].tolist() == obs_of(EMPTY) for a in A)
            assert not obs["robot_0"].flags.writeable


def test_horizon_truncates():
    env = make(6, horizon=7)
    for t in range(1, 8):
        _, r, term, trunc, _ = step(env, STAY, STAY)
        assert r == pytest.approx(-0.1) and not term
        assert trunc == (t == 7)
    prim = make(4, actions="primitive")
    for t in range(1, 51):
        *_, trunc, _ = step(prim, P_STAY, P_STAY)
        assert trunc == (t == 50)


# ------------------------------------------------------- Move_to (greedy planner)
def test_move_to_facing_east_two_cells_left_of_the_waypoint_takes_3_ticks():
    env = make(10)
    env.place(robot_0=(2, 4, EAST))  # waypoint of Move_to_big_box(0): (4, 4)
    # two moves east, arriving facing east, then one tick turning north
    assert trace(env, M2B0) == [(3, 4, EAST), (4, 4, EAST), (4, 4, NORTH)]
    assert env.last_waypoint(0) == 2


def test_move_to_180_degrees_turns_right_first():
    env = make(10)
    env.place(robot_0=(6, 4, EAST))  # waypoint (4, 4) is behind it
    # west scores 1 + 0.2 (a 180 degree turn): this tick it turns right (to south); then
    # west costs 0.1 and it turns to face it; two moves; the arrival turn north
    assert trace(env, M2B0) == [(6, 4, SOUTH), (6, 4, WEST), (5, 4, WEST), (4, 4, WEST),
                                (4, 4, NORTH)]


def test_move_to_greedy_zig_zag_from_the_start():
    env = make(10)
    # every 90 degree turn costs a tick: 6 moves and 3 turns
    assert trace(env, M2B0) == [(2, 1, EAST), (2, 1, NORTH), (2, 2, NORTH), (2, 3, NORTH),
                                (2, 3, EAST), (3, 3, EAST), (4, 3, EAST), (4, 3, NORTH),
                                (4, 4, NORTH)]
    assert env.positions()["robot_1"] == (8, 1, WEST)


def test_move_to_arriving_facing_north_ends_on_arrival():
    env = make(10)
    env.place(robot_0=(4, 2, NORTH))
    ticks, total, obs, infos, _ = run_macro(env, M2B0)
    assert ticks == 2 and total == pytest.approx(-0.2)
    assert env.positions()["robot_0"] == (4, 4, NORTH)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert obs["robot_0"].tolist() == obs_of(BIG)


@pytest.mark.parametrize("heading", [NORTH, EAST, SOUTH, WEST])
def test_move_to_when_already_there_turns_north_in_one_tick(heading):
    env = make(10)
    env.place(robot_0=(1, 4, heading))
    ticks, _, obs, infos, _ = run_macro(env, M2S0)
    assert ticks == 1 and env.positions()["robot_0"] == (1, 4, NORTH)
    assert obs["robot_0"].tolist() == obs_of(SMALL)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded" and env.last_waypoint(0) == 0


def test_move_to_excluded_cells_are_the_box_cells_of_small_box_0s_row():
    env = make(10)
    env.place(robot_0=(1, 6, SOUTH))  # just above small box 0 at (1, 5)
    # south (1, 5) is excluded; east (2, 6) is the first minimum; (2, 5) in the box row
    # is not a box cell, so the robot goes down beside the box and back under it
    assert trace(env, M2S0) == [(1, 6, EAST), (2, 6, EAST), (2, 6, SOUTH), (2, 5, SOUTH),
                                (2, 4, SOUTH), (2, 4, WEST), (1, 4, WEST), (1, 4, NORTH)]


def test_move_to_excluded_row_follows_small_box_0_only():
    env = make(10)
    # small box 0 one row up (row 6, where the robot stands): the big box's cells in
    # row 5 are no longer excluded and the greedy planner drives straight through it
    env.place(robot_0=(4, 6, SOUTH), small_box_0=(1, 6))
    assert trace(env, M2B0) == [(4, 5, SOUTH), (4, 4, SOUTH), (4, 4, NORTH)]
    assert env.positions()["big_box"] == (4, 5)


def test_move_to_does_not_consider_walls():
    env = make(6)
    # above small box 0 (at (0, 3)) facing west: south is excluded, and straight ahead
    # off the grid (distance sqrt 5, no turn) beats east (sqrt 5 + 0.2)
    env.place(robot_0=(0, 4, WEST))
    assert trace(env, M2S0) == [(-1, 4, WEST), (-1, 4, SOUTH), (-1, 3, SOUTH), (-1, 2, SOUTH),
                                (-1, 2, EAST), (0, 2, EAST), (0, 2, NORTH)]


def test_move_to_ignores_the_teammate_robots_share_cells():
    env = make(10)
    env.place(robot_1=(4, 4, NORTH))  # the teammate stands on robot 0's waypoint
    env.place(robot_0=(2, 4, EAST))
    ticks, _, obs, infos, _ = run_macro(env, M2B0)
    assert ticks == 3 and describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert env.positions()["robot_0"] == env.positions()["robot_1"] == (4, 4, NORTH)
    assert obs["robot_0"].tolist() == obs_of(BIG)  # the teammate is not in front


# ------------------------------------------------------------------ Push
def test_push_arriving_at_the_last_cell_ends_then_a_push_from_it_costs_5():
    env = make(10)
    env.place(robot_0=(1, 4, EAST))
    ticks, total, obs, infos, term = run_macro(env, PUSH)
    # (1,4) -> (9,4): 8 cells; the push ends on the last cell before the wall, no penalty
    assert ticks == 8 and total == pytest.approx(-0.8) and not term
    assert env.positions()["robot_0"] == (9, 4, EAST)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded"
    assert obs["robot_0"].tolist() == obs_of(WALL)
    ticks, total, obs, infos, _ = run_macro(env, PUSH)
    assert ticks == 1 and total == pytest.approx(-5.1)
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "wall" in env.reason("robot_0")
    assert env.positions()["robot_0"] == (9, 4, EAST)


def test_push_passes_through_the_teammate():
    env = make(4)  # robots face each other along row 0
    cells = []
    for _ in range(3):
        obs, r, term, _, infos = step(env, PUSH, PUSH)
        cells.append((env.positions()["robot_0"][:2], env.positions()["robot_1"][:2]))
        assert r == pytest.approx(-0.1)
    assert cells == [((1, 0), (2, 0)), ((2, 0), (1, 0)), ((3, 0), (0, 0))]
    assert all(infos[a]["mac_done"] and describe_status(infos[a]["mac_status"]) == "succeeded" for a in A)
    assert obs["robot_0"].tolist() == obs["robot_1"].tolist() == obs_of(WALL)


def test_small_box_pushed_to_goal_gives_10_and_ends():
    env = make(10)
    ticks, *_ = run_macro(env, M2S0)
    assert ticks == 4  # turn north, three moves
    ticks, total, obs, infos, term = run_macro(env, PUSH)
    # the box goes from row 5 to the goal row 9 in 4 ticks
    assert term and ticks == 4 and total == pytest.approx(10 - 0.4)
    assert env.positions()["small_box_0"] == (1, 9)
    assert env.positions()["robot_0"][:2] == (1, 8)
    assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded" and env.agents == []


def test_small_box_push_checks_nothing_beyond_the_box():
    env = make(10)
    # the teammate above small box 0 neither stops the box nor the robot
    env.place(robot_0=(1, 4, NORTH), robot_1=(1, 7, SOUTH))
    ticks, total, _, _, term = run_macro(env, PUSH)
    assert term and ticks == 4 and total == pytest.approx(9.6)
    assert env.positions()["robot_1"] == (1, 7, SOUTH)


@pytest.mark.parametrize("kind,fwd,stay", [("macro", PUSH, STAY), ("primitive", P_FWD, P_STAY)])
def test_small_box_from_the_side_costs_5_and_is_undone(kind, fwd, stay):
    env = make(10, actions=kind)
    env.place(robot_0=(0, 5, EAST))  # west of small box 0 at (1, 5)
    obs, r, _, _, infos = step(env, fwd, stay)
    assert r == pytest.approx(-5.1) and "side" in env.reason("robot_0")
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed" and infos["robot_0"]["mac_ticks"] == 1
    assert env.positions()["small_box_0"] == (1, 5)
    assert env.positions()["robot_0"] == (0, 5, EAST)
    assert obs["robot_0"].tolist() == obs_of(SMALL)


def test_big_box_alone_costs_5_and_does_not_move():
    env = make(10)
    env.place(robot_0=(4, 4, NORTH), last_waypoints=(2, -1))
    ticks, total, obs, infos, term = run_macro(env, PUSH)
    assert ticks == 1 and total == pytest.approx(-5.1) and not term
    assert describe_status(infos["robot_0"]["mac_status"]) == "failed"
    assert "big box alone" in env.reason("robot_0")
    assert env.positions()["big_box"] == (4, 5)
    assert env.positions()["robot_0"] == (4, 4, NORTH)


# ------------------------------------------------------- joint push and latch
def test_joint_push_needs_both_pushing_at_the_same_tick():
    env = make(10)
    run_macro(env, M2B0, M2B1)  # both arrive after 9 ticks
    assert env.positions()["robot_1"] == (5, 4, NORTH)
    assert (env.last_waypoint(0), env.last_waypoint(1)) == (2, 3)
    # robot 0 pushes one tick before robot 1: both get -5, the box stays
    _, r, *_ = step(env, PUSH, STAY)
    _, r2, *_ = step(env, STAY, PUSH)
    assert r == pytest.approx(-5.1) and r2 == pytest.approx(-5.1)
    assert env.positions()["big_box"] == (4, 5) and not env.pushing_big_box
    # together: the box and both robots move north every tick until the goal row
    rows = []
    obs, r, term, _, infos = step(env, PUSH, PUSH)
    first = obs["robot_0"]
    rows.append(env.positions()["big_box"][1])
    while not term:
        assert r == pytest.approx(-0.1) and env.pushing_big_box
        assert all(not infos[a]["mac_done"] for a in A)
        assert all(describe_status(infos[a]["mac_status"]) == "running" and infos[a]["cur_mac"] == PUSH
                   for a in A)
        assert obs["robot_0"] is first  # frozen
        obs, r, term, _, infos = step(env, STAY, STAY)
        rows.append(env.positions()["big_box"][1])
    assert rows == [6, 7, 8, 9] and r == pytest.approx(100 - 0.1)
    assert env.positions()["robot_0"][:2] == (4, 8) and env.positions()["robot_1"][:2] == (5, 8)
    assert all(infos[a]["mac_done"] and describe_status(infos[a]["mac_status"]) == "succeeded" for a in A)
    assert infos["robot_0"]["mac_ticks"] == 4


def test_joint_push_uses_the_last_reached_waypoints_not_the_cells():
    env = make(10)
    run_macro(env, M2B0, M2B1)
    # robot 0 leaves its spot: west along row 4 to the last cell, then turns north;
    # its last-reached waypoint is still big-box spot 0
    ticks, total, *_ = run_macro(env, LEFT)
    ticks, total, *_ = run_macro(env, PUSH)
    assert ticks == 4 and total == pytest.approx(-0.4)
    step(env, RIGHT, STAY)
    assert env.positions()["robot_0"] == (0, 4, NORTH) and env.last_waypoint(0) == 2
    total, ticks = 0.0, 0
    obs, r, term, _, infos = step(env, PUSH, PUSH)
    while True:
        total += r
        ticks += 1
        if term:
            break
        obs, r, term, _, infos = step(env, STAY, STAY)
    assert ticks == 4 and total == pytest.approx(100 - 0.4)
    assert env.positions()["big_box"] == (4, 9)
    assert env.positions()["robot_0"] == (0, 8, NORTH)  # carried north with the box
    assert env.positions()["robot_1"] == (5, 8, NORTH)


def test_robots_on_the_spots_without_reaching_them_push_alone():
    env = make(10)
    env.place(robot_0=(4, 4, NORTH), robot_1=(5, 4, NORTH))  # no last-reached waypoint
    obs, r, term, _, infos = step(env, PUSH, PUSH)
    assert r == pytest.approx(-10.1) and not term and not env.pushing_big_box
    assert env.positions()["big_box"] == (4, 5)
    assert all(describe_status(infos[a]["mac_status"]) == "failed" for a in A)
    # both must face north
    env.place(robot_1=(5, 4, EAST), last_waypoints=(2, 3))
    _, r, *_ = step(env, PUSH, PUSH)
    assert r == pytest.approx(-5.1) and not env.pushing_big_box
    assert env.positions()["robot_1"] == (6, 4, EAST)  # robot 1 just drove east


def test_the_latch_continues_whatever_actions_are_sent():
    env = make(10)
    env.place(robot_0=(4, 4, NORTH), robot_1=(5, 4, NORTH), last_waypoints=(3, 2))
    rng = np.random.default_rng(0)
    obs, r, term, _, infos = step(env, PUSH, PUSH)
    n = 1
    while not term:
        a0, a1 = (int(v) for v in rng.integers(0, 8, 2))
        obs, r, term, _, infos = step(env, a0, a1)
        n += 1
        assert all(infos[a]["cur_mac"] == PUSH for a in A)
    assert n == 4 and r == pytest.approx(99.9)
    assert env.positions()["robot_0"] == (4, 8, NORTH)


def test_a_latch_can_carry_a_robot_off_the_grid():
    env = make(10)
    # a stale waypoint: robot 0 stands in row 8, so 4 rows later it is off the grid
    env.place(robot_0=(0, 8, NORTH), robot_1=(5, 4, NORTH), last_waypoints=(2, 3))
    for _ in range(4):
        obs, r, term, _, infos = step(env, PUSH, PUSH)
    assert term and env.positions()["robot_0"] == (0, 12, NORTH)
    assert obs["robot_0"].tolist() == obs_of(WALL)


# ------------------------------------------------------------ observations
def test_teammate_observations_and_multi_hot_cases():
    env = make(4)
    env.place(robot_0=(0, 1, NORTH), robot_1=(0, 2, SOUTH))  # robot 1 inside small box 0
    obs, *_ = step(env, STAY, STAY)
    assert obs["robot_0"].tolist() == obs_of(SMALL, TEAMMATE)
    assert obs["robot_1"].tolist() == obs_of(TEAMMATE)
    env.place(robot_0=(0, 0, WEST), robot_1=(-1, 0, EAST))  # robot 1 off the grid
    obs, *_ = step(env, STAY, STAY)
    assert obs["robot_0"].tolist() == obs_of(WALL, TEAMMATE)
    assert obs["robot_1"].tolist() == obs_of(TEAMMATE)
    env.place(robot_0=(1, 1, NORTH), robot_1=(1, 2, WEST))  # robot 1 inside the big box
    obs, *_ = step(env, STAY, STAY)
    assert obs["robot_0"].tolist() == obs_of(BIG, TEAMMATE)
    assert obs["robot_1"].tolist() == obs_of(SMALL)


def test_robots_sharing_a_cell_do_not_see_each_other():
    env = make(4, actions="primitive")
    obs, r, *_ = step(env, P_FWD, P_FWD)
    assert obs["robot_0"].tolist() == obs["robot_1"].tolist() == obs_of(TEAMMATE)
    obs, r, *_ = step(env, P_FWD, P_STAY)  # into the teammate's cell: no block, no cost
    assert r == pytest.approx(-0.1)
    assert env.positions()["robot_0"][:2] == env.positions()["robot_1"][:2] == (2, 0)
    assert obs["robot_0"].tolist() == obs_of(EMPTY) and obs["robot_1"].tolist() == obs_of(EMPTY)
    obs, *_ = step(env, P_FWD, P_STAY)  # through it
    assert env.positions()["robot_0"][:2] == (3, 0)
    assert obs["robot_0"].tolist() == obs_of(WALL) and obs["robot_1"].tolist() == obs_of(EMPTY)


# --------------------------------------------------------------- primitive
def test_primitive_moves_turns_hits_and_the_joint_push_without_latch():
    env = make(6, actions="primitive")
    assert env.positions()["robot_0"] == (0, 1, EAST)
    _, r, *_ = step(env, P_RIGHT, P_LEFT)  # both face south
    _, r, *_ = step(env, P_FWD, P_FWD)
    assert r == pytest.approx(-0.1) and env.positions()["robot_0"] == (0, 0, SOUTH)
    obs, r, _, _, infos = step(env, P_FWD, P_FWD)  # into the wall: undone, -5 each
    assert r == pytest.approx(-10.1) and env.positions()["robot_1"] == (5, 0, SOUTH)
    assert all(describe_status(infos[a]["mac_status"]) == "failed" for a in A)
    assert obs["robot_0"].tolist() == obs_of(WALL)
    env.place(robot_0=(2, 2, NORTH), robot_1=(3, 2, NORTH))  # the cells below the box
    obs, r, term, _, infos = step(env, P_FWD, P_FWD)
    assert r == pytest.approx(-0.1) and not term and env.positions()["big_box"] == (2, 4)
    assert env.positions()["robot_0"] == (2, 3, NORTH)
    assert all(infos[a]["mac_done"] for a in A)
    _, r, *_ = step(env, P_STAY, P_STAY)  # no latch: the box waits
    assert env.positions()["big_box"] == (2, 4)
    _, r, *_ = step(env, P_FWD, P_STAY)  # alone: -5, undone
    assert r == pytest.approx(-5.1) and env.positions()["robot_0"] == (2, 3, NORTH)
    obs, r, term, *_ = step(env, P_FWD, P_FWD)
    assert term and r == pytest.approx(99.9) and env.positions()["big_box"] == (2, 5)


def test_primitive_joint_push_needs_the_cells_not_the_waypoints():
    env = make(6, actions="primitive")
    env.place(robot_0=(2, 1, NORTH), robot_1=(3, 2, NORTH), last_waypoints=(2, 3))
    _, r, *_ = step(env, P_FWD, P_FWD)
    # robot 0 moves up to (2, 2); robot 1 walks into the big box alone: -5, undone
    assert r == pytest.approx(-5.1) and env.positions()["big_box"] == (2, 3)
    assert env.positions()["robot_0"] == (2, 2, NORTH)


def test_primitive_small_box_pushed_into_the_goal():
    env = make(4, actions="primitive")
    env.place(robot_0=(0, 1, NORTH))
    obs, r, term, *_ = step(env, P_FWD, P_STAY)
    assert term and r == pytest.approx(9.9)
    assert env.positions()["small_box_0"] == (0, 3) and env.positions()["robot_0"][:2] == (0, 2)


# ------------------------------------------------------ odd sizes (extension)
@pytest.mark.parametrize("n", [5, 7, 9, 11])
def test_odd_sizes_move_to_ends_on_the_waypoint_cells(n):
    env = make(n)
    lay = layout(n)
    assert lay.small_boxes[0][1] == n // 2 and lay.big_box == (n // 2 - 1, n // 2)
    for k in range(4):
        env.reset(seed=0)
        ticks, _, _, infos, _ = run_macro(env, k, max_ticks=3 * n)
        assert describe_status(infos["robot_0"]["mac_status"]) == "succeeded", (n, k)
        assert env.positions()["robot_0"] == (*lay.waypoints()[k], NORTH)
        assert env.last_waypoint(0) == k


# ---------------------------------------------------------- scripted optimum
def _search(n: int, kind: str, max_depth: int = 30) -> dict[str, int]:
    """Breadth-first search over every penalty-free joint action sequence from the
    start: the fewest ticks to a small box and to the big box in the goal."""
    env = AbstractBoxPushingEnv(grid_size=n, actions=kind)
    env.reset(seed=0)
    na = env.n_actions[0]
    frontier, seen, first = [env.snapshot()], set(), {}
    for depth in range(1, max_depth + 1):
        nxt = []
        for snap in frontier:
            env.restore(snap)
            ready = env.ready()
            for a0 in (range(na) if ready[0] else (0,)):
                for a1 in (range(na) if ready[1] else (0,)):
                    env.restore(snap)
                    _, r, term, _, _ = step(env, a0, a1)
                    if r < -0.1 - 1e-9:
                        continue  # a penalty
                    if term:
                        first.setdefault("big" if r > 50 else "small", depth)
                        continue
                    s = env.snapshot()
                    # world, last waypoints, latch, and what each robot still runs
                    key = (s[:9], tuple(-1 if d else c for d, c in zip(env.ready(), s[12])))
                    if key not in seen:
                        seen.add(key)
                        nxt.append(s)
        frontier = nxt
        if "big" in first:
            return first
    raise AssertionError(f"no big-box solution within {max_depth} ticks")


def _best_return(first: dict[str, int], gamma: float) -> float:
    def ret(ticks, reward):
        return discounted_return([-0.1] * (ticks - 1) + [reward - 0.1], gamma)
    return max(ret(first["big"], 100.0), ret(first.get("small", 10**6), 10.0))


@pytest.mark.parametrize("kind", ["macro", "primitive"])
@pytest.mark.parametrize("n", [4, 6])
def test_scripted_policy_is_optimal_by_exhaustive_search(n, kind):
    first = _search(n, kind)
    env = AbstractBoxPushingEnv(grid_size=n, actions=kind)
    ep = run_episode(env, make_policy("optimal", env), 0)
    assert ep.terminated and ep.ticks == first["big"]
    for gamma in (0.95, 0.98):
        assert discounted_return(ep.rewards, gamma) == pytest.approx(_best_return(first, gamma))


def _fastest_spot_plan(n: int, robot: int, spot: int, max_depth: int = 40) -> int:
    """Fewest ticks for ``robot`` alone (the teammate stays) to end a macro-action on
    big-box spot ``spot`` facing north, over every penalty-free macro-action sequence."""
    env = AbstractBoxPushingEnv(grid_size=n)
    env.reset(seed=0)
    frontier, seen = [env.snapshot()], set()
    for depth in range(1, max_depth + 1):
        nxt = []
        for snap in frontier:
            env.restore(snap)
            for a in (range(8) if env.ready()[robot] else (STAY,)):
                env.restore(snap)
                acts = [STAY, STAY]
                acts[robot] = a
                _, r, term, _, infos = step(env, *acts)
                if r < -0.1 - 1e-9 or term:
                    continue
                x, y, h = env.positions()[A[robot]]
                if infos[A[robot]]["mac_done"] and h == NORTH and env.last_waypoint(robot) == spot:
                    return depth
                key = (x, y, h, env.last_waypoint(robot), env.ready()[robot],
                       infos[A[robot]]["cur_mac"])
                if key not in seen:
                    seen.add(key)
                    nxt.append(env.snapshot())
        frontier = nxt
    raise AssertionError("not found")


@pytest.mark.parametrize("n", [8, 10, 12])
def test_macro_plan_is_each_robots_fastest_way_to_its_spot(n):
    plans = macro_plan(n)
    for i in (0, 1):
        own = plan_ticks(n, i, plans[i])
        assert own == _fastest_spot_plan(n, i, 2 + i)
        assert own <= _fastest_spot_plan(n, i, 3 - i)  # the other spot is no faster


SCRIPTED_TICKS = {  # (macro, primitive) ticks of the scripted optimum, reference grid
    4: (4, 4), 5: (6, 6), 6: (6, 6), 7: (8, 8), 8: (10, 8), 10: (13, 11), 12: (16, 14),
    14: (19, 17), 20: (28, 26), 30: (43, 41)}


@pytest.mark.parametrize("kind", ["macro", "primitive"])
@pytest.mark.parametrize("n", sorted(SCRIPTED_TICKS))
def test_optimal_policy_pushes_the_big_box_at_every_size(n, kind):
    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=n, actions=kind)
    pol = make_policy("optimal", env)
    for seed in (0, 1):  # the same policy object over two episodes
        pol.reset(seed)
        obs, infos = env.reset(seed=seed)
        rewards = []
        while env.agents:
            obs, rew, term, trunc, infos = env.step(pol.act(obs, infos))
            rewards.append(rew["robot_0"])
        assert term["robot_0"] and env.positions()["big_box"][1] == n - 1
        assert len(rewards) == SCRIPTED_TICKS[n][kind == "primitive"]
        assert sum(rewards) == pytest.approx(100 - 0.1 * len(rewards))


# ------------------------------------------------------------ tools, render
def test_snapshot_restore_round_trip():
    env = make(6)
    step(env, M2B0, PUSH)
    snap = env.snapshot()
    a = [step(env, STAY, STAY)[1:4] for _ in range(5)]
    pos = env.positions()
    env.restore(snap)
    assert [step(env, STAY, STAY)[1:4] for _ in range(5)] == a and env.positions() == pos


def test_render_draws_the_scene():
    env = make(10, render_mode="rgb_array")
    img = env.render()
    assert img.shape == (480, 480, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {BIG_BOX, GOAL, SMALL_BOX, ROBOT_COLORS[0], ROBOT_COLORS[1]} <= colours
    # the goal row is the top 48 pixel rows
    assert tuple(img[5, 250]) == GOAL and tuple(img[60, 250]) != GOAL
    assert make(10).render() is None
    env.place(robot_0=(3, 3, NORTH), robot_1=(3, 3, EAST))  # sharing a cell: both drawn
    colours = {tuple(c) for c in env.render().reshape(-1, 3)}
    assert {ROBOT_COLORS[0], ROBOT_COLORS[1]} <= colours


@pytest.mark.parametrize("kind", ["macro", "primitive"])
def test_the_same_policy_runs_unchanged_on_the_mujoco_backend(kind):
    """Agents, actions, observation encoding and infos are shared: the scripted policy
    written against the abstract grid solves the MuJoCo Box Pushing too (smallest size,
    to stay fast)."""
    abstract = make(4, actions=kind)
    physical = macmujoco.make("BoxPushing-v0", backend="mujoco", grid_size=4, actions=kind)
    assert physical.possible_agents == abstract.possible_agents
    assert physical.action_names == abstract.action_names
    for a in A:
        assert physical.observation_space(a) == abstract.observation_space(a)
    pol = make_policy("optimal", physical)
    assert type(pol) is type(make_policy("optimal", abstract))
    obs, infos = physical.reset(seed=0)
    for a in A:  # one sensed value set, in the same order (physics senses at reset)
        assert obs[a].sum() == 1 and obs[a].shape == (5,)
    while physical.agents:
        obs, rew, term, trunc, infos = physical.step(pol.act(obs, infos))
    assert term["robot_0"] and not trunc["robot_0"]
    assert physical.episode_return > 90


def test_turns_and_stay_last_one_tick():
    env = make(10)
    for action, heading in ((LEFT, NORTH), (LEFT, WEST), (RIGHT, NORTH), (STAY, NORTH),
                            (RIGHT, EAST)):
        obs, r, term, _, infos = step(env, action, STAY)
        i0 = infos["robot_0"]
        assert i0["mac_done"] and i0["mac_ticks"] == 1 and describe_status(i0["mac_status"]) == "succeeded"
        assert i0["cur_mac"] == action and r == pytest.approx(-0.1)
        assert env.positions()["robot_0"] == (1, 1, heading)
