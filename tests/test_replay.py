"""Replay, Mac-CERTs / Mac-JERTs squeeze, semi-MDP accumulation, end-of-episode rule."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch

from learners.replay import EpisodeReplay, squeeze_positions, squeezed_inputs, take

# The example of the paper's Mac-CERTs / Mac-JERTs figures, rebuilt as data (the figures'
# images are not in the text; the Mac-JERTs text fixes its start: the first joint
# macro-action <m1, m4> lasts two ticks because Agent_2 finishes m4 at the second tick,
# then <m1, m5> runs). Ticks 0..6; macro-actions m1..m6 are indices 0..5.
#   Agent_1: m1 ticks 0-2, m2 ticks 3-4, m3 ticks 5-6   (observations z1, z2, z3, then z4)
#   Agent_2: m4 ticks 0-1, m5 ticks 2-3, m6 ticks 4-6   (observations 11, 12, 13, then 14)
M1, M2, M3, M4, M5, M6 = range(6)
ACT = [(M1, M4), (M1, M4), (M1, M5), (M2, M5), (M2, M6), (M3, M6), (M3, M6)]
DONE = [(0, 0), (0, 1), (1, 0), (0, 1), (1, 0), (0, 0), (1, 1)]
OBS = [(1, 11), (1, 11), (1, 12), (2, 12), (2, 13), (3, 13), (3, 13), (4, 14)]  # 8 = 7 + final
REW = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]


def figure_replay(gamma: float = 1.0, terminated: bool = True, capacity: int = 100,
                  ticks: int = 7) -> EpisodeReplay:
    rp = EpisodeReplay([1, 1], [6, 6], max_len=10, capacity=capacity, gamma=gamma)
    for t in range(ticks):
        done = np.array(DONE[t], bool)
        if t == ticks - 1 and ticks < 7:
            done[:] = [True, False]  # agent 1's macro-action is still running at the end
        rp.add(np.array(OBS[t], np.float32), np.array(ACT[t]), REW[t],
               np.array(OBS[t + 1], np.float32), done, np.ones(12, bool),
               terminated=terminated and t == ticks - 1)
    rp.end_episode()
    return rp


def whole(rp: EpisodeReplay, slot: int = 0):
    n = int(rp.length[slot])
    return rp.windows(np.array([slot]), np.array([0]), np.array([n]), n)


def squeezed(tb, boundary):
    pos, valid = squeeze_positions(boundary)
    return pos[0][valid[0]], squeezed_inputs(tb.obs, tb.next_obs, pos)[0]


def test_mac_certs_figure_each_agent_keeps_its_own_terminating_ticks():
    tb = whole(figure_replay(gamma=1.0))
    # Agent_1: <z1, m1, z2, r1+r2+r3>, <z2, m2, z3, r4+r5>, <z3, m3, z4, r6+r7>
    pos, x = squeezed(tb, tb.closed[..., 0])
    assert pos.tolist() == [2, 4, 6]
    assert x[:, 0].tolist() == [1, 2, 3, 4]            # z, then each z' (shift by one)
    assert tb.act[0, pos, 0].tolist() == [M1, M2, M3]
    assert tb.ret_dec[0, pos, 0].tolist() == [1 + 2 + 4, 8 + 16, 32 + 64]
    assert tb.tau_dec[0, pos, 0].tolist() == [3, 2, 2]
    # Agent_2: <11, m4, 12, r1+r2>, <12, m5, 13, r3+r4>, <13, m6, 14, r5+r6+r7>
    pos, x = squeezed(tb, tb.closed[..., 1])
    assert pos.tolist() == [1, 3, 6]
    assert x[:, 1].tolist() == [11, 12, 13, 14]
    assert tb.act[0, pos, 1].tolist() == [M4, M5, M6]
    assert tb.ret_dec[0, pos, 1].tolist() == [1 + 2, 4 + 8, 16 + 32 + 64]
    assert tb.tau_dec[0, pos, 1].tolist() == [2, 2, 3]
    assert tb.term[0, pos].tolist() == [False, False, True]


def test_mac_jerts_figure_joint_sequence_ends_at_any_termination():
    tb = whole(figure_replay(gamma=1.0))
    pos, x = squeezed(tb, tb.closed.any(-1))
    assert pos.tolist() == [1, 2, 3, 4, 6]
    joint = [tuple(a) for a in tb.act[0, pos].tolist()]
    assert joint == [(M1, M4), (M1, M5), (M2, M5), (M2, M6), (M3, M6)]
    assert tb.ret_cen[0, pos].tolist() == [1 + 2, 4, 8, 16, 32 + 64]   # r1 + r2 first
    assert tb.tau_cen[0, pos].tolist() == [2, 1, 1, 1, 2]
    # inputs: joint observation at the start, then after each kept tick
    assert [tuple(r) for r in x.tolist()] == [(1, 11), (1, 12), (2, 12), (2, 13), (3, 13),
                                             (4, 14)]
    # the undone agent of each step (it keeps running into the next joint macro-action)
    assert tb.done[0, pos].astype(int).tolist() == [[0, 1], [1, 0], [0, 1], [1, 0], [1, 1]]


def test_semi_mdp_discounting_inside_macro_actions():
    g = 0.9
    tb = whole(figure_replay(gamma=g))
    np.testing.assert_allclose(tb.ret_dec[0, [2, 4, 6], 0],
                               [1 + g * 2 + g**2 * 4, 8 + g * 16, 32 + g * 64], rtol=1e-6)
    np.testing.assert_allclose(tb.ret_dec[0, [1, 3, 6], 1],
                               [1 + g * 2, 4 + g * 8, 16 + g * 32 + g**2 * 64], rtol=1e-6)
    np.testing.assert_allclose(tb.ret_cen[0, [1, 2, 3, 4, 6]],
                               [1 + g * 2, 4, 8, 16, 32 + g * 64], rtol=1e-6)


def test_trace_starting_inside_a_macro_action_keeps_its_whole_reward():
    rp = figure_replay(gamma=1.0)
    tb = rp.windows(np.array([0]), np.array([1]), np.array([5]), 4)  # ticks 1..4
    pos, x = squeezed(tb, tb.closed[..., 0])
    assert pos.tolist() == [1, 3]                    # ticks 2 and 4
    assert tb.ret_dec[0, pos, 0].tolist() == [7, 24]  # r1 (before the window) included
    assert x[:3, 0].tolist() == [1, 2, 3]


@pytest.mark.parametrize("terminated", [False, True])
def test_end_of_episode_closes_running_macro_actions(terminated):
    # 3 ticks; at the last one agent 0 finishes m1 but agent 1's m5 (started at tick 2)
    # is still running: it is closed with its partial reward and 1 tick of duration.
    g = 0.5
    rp = figure_replay(gamma=g, terminated=terminated, ticks=3)
    assert rp.terminated[0] == terminated
    tb = whole(rp)
    assert tb.closed[0, 2].tolist() == [True, True] and tb.done[0, 2].tolist() == [True, False]
    pos, _ = squeezed(tb, tb.closed[..., 1])
    assert pos.tolist() == [1, 2]
    assert tb.ret_dec[0, 2, 1] == pytest.approx(4.0) and tb.tau_dec[0, 2, 1] == 1
    assert tb.term[0, 2] == terminated and not tb.term[0, :2].any()


def test_episode_closed_without_flag_counts_as_truncated():
    rp = EpisodeReplay([1], [2], max_len=5, capacity=50, gamma=1.0)
    rp.add(np.zeros(1), np.array([0]), 1.0, np.ones(1), np.array([False]), np.ones(2, bool),
           terminated=False)
    rp.end_episode()
    tb = whole(rp)
    assert tb.closed[0, 0, 0] and not tb.term[0, 0]
    rp.end_episode()  # nothing written: no-op
    assert rp.n_episodes == 1


def test_squeeze_positions_matches_a_loop():
    rng = np.random.default_rng(0)
    b = rng.random((64, 15)) < 0.3
    pos, valid = squeeze_positions(b)
    for row in range(64):
        kept = np.flatnonzero(b[row])
        assert pos[row][valid[row]].tolist() == kept.tolist()
        assert valid[row].sum() == len(kept)
    assert pos.shape[1] == max(1, b.sum(1).max())
    assert take(np.arange(15)[None].repeat(64, 0), pos)[valid].tolist() == \
        np.concatenate([np.flatnonzero(r) for r in b]).tolist()


def test_every_tick_is_covered_by_the_same_number_of_traces():
    # two episodes (10 and 7 ticks); observation = 100 * episode + tick identifies a tick
    rp = EpisodeReplay([1], [2], max_len=10, capacity=100, gamma=1.0, seed=3)
    for ep, n in enumerate((10, 7)):
        for t in range(n):
            rp.add(np.full(1, 100 * ep + t), np.array([0]), 0.0, np.full(1, 100 * ep + t + 1),
                   np.array([True]), np.ones(2, bool), terminated=False)
        rp.end_episode()
    counts = np.zeros(200)
    for _ in range(40):
        tb = rp.sample(256, 4)
        np.add.at(counts, tb.obs[..., 0][tb.valid].astype(int), 1)
        assert (tb.valid.sum(1) >= 1).all() and (tb.valid.sum(1) <= 4).all()
    ticks = np.r_[0:10, 100:107]
    assert counts[ticks].min() > 0 and counts.sum() == counts[ticks].sum()
    np.testing.assert_allclose(counts[ticks] / counts[ticks].mean(), 1.0, atol=0.08)


def fill(rp: EpisodeReplay, lengths: list[int]) -> None:
    """Episodes of the given lengths; obs = 1000 * episode + tick."""
    for ep, n in enumerate(lengths):
        for t in range(n):
            rp.add(np.full(1, 1000 * ep + t), np.array([0]), 1.0, np.full(1, 1000 * ep + t + 1),
                   np.array([True]), np.ones(2, bool), terminated=(t == n - 1))
        rp.end_episode()


def test_capacity_counts_ticks_with_short_and_long_episodes():
    """replay_capacity is ticks: 3-tick episodes fill all of it (not capacity // horizon
    episode slots), and with mixed lengths a full replay holds between capacity -
    horizon + 1 and capacity ticks, always the newest whole episodes."""
    rp = EpisodeReplay([1], [2], max_len=40, capacity=99, gamma=0.9)
    fill(rp, [3] * 50)
    assert rp.n_ticks == 99 and rp.n_episodes == 33          # episodes 17..49
    assert rp.sample(64, 0).obs[:, 0, 0].min() == 1000 * 17
    rng = np.random.default_rng(0)
    lengths = [int(n) for n in rng.choice([1, 3, 40, 17], size=200)]
    rp = EpisodeReplay([1], [2], max_len=40, capacity=99, gamma=0.9)
    for k in range(len(lengths)):
        fill_one = lengths[k]
        for t in range(fill_one):
            rp.add(np.full(1, 1000 * k + t), np.array([0]), 1.0, np.full(1, 0.0),
                   np.array([True]), np.ones(2, bool), terminated=False)
        rp.end_episode()
        kept = 0
        newest = []
        for j in range(k, -1, -1):          # the newest whole episodes that fit
            if kept + lengths[j] > 99:
                break
            kept += lengths[j]
            newest.append(j)
        assert rp.n_ticks == kept and rp.n_episodes == len(newest)
        if sum(lengths[:k + 1]) >= 99:
            assert 99 - 40 + 1 <= rp.n_ticks <= 99
    starts = sorted(int(v) // 1000 for v in rp.sample(500, 0).obs[:, 0, 0])
    assert set(starts) == set(newest)
    with pytest.raises(ValueError, match="capacity=30 ticks must hold at least one whole"):
        EpisodeReplay([1], [2], max_len=40, capacity=30, gamma=0.9)


def test_ring_overwrites_oldest_and_state_dict_round_trips():
    rp = EpisodeReplay([2], [3], max_len=4, capacity=8, gamma=0.9, seed=1)
    for ep in range(3):
        for t in range(ep + 2):
            rp.add(np.full(2, 10 * ep + t), np.array([t % 3]), float(t), np.full(2, 10 * ep + t + 1),
                   np.array([t % 2 == 1]), np.ones(3, bool), terminated=(t == ep + 1))
        rp.end_episode()
    assert rp.n_episodes == 2 and rp.n_ticks == 7     # 2 + 3 + 4 ticks > 8: episode 0 gone
    assert sorted(rp.length[rp.length > 0].tolist()) == [3, 4]
    assert rp.obs[0, 0] == 23                          # row 0 now holds episode 2's last tick
    rp.add(np.zeros(2), np.array([1]), 1.0, np.zeros(2), np.array([False]), np.ones(3, bool),
           terminated=False)                            # an episode in progress
    buf = io.BytesIO()
    torch.save(rp.state_dict(), buf)
    buf.seek(0)
    state = torch.load(buf, weights_only=True)
    other = EpisodeReplay([2], [3], max_len=4, capacity=8, gamma=0.9, seed=99)
    other.load_state_dict(state)
    a, b = rp.sample(16, 2), other.sample(16, 2)
    for k in ("obs", "act", "ret_dec", "closed", "valid"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    rp.end_episode()
    other.end_episode()
    np.testing.assert_array_equal(rp.ret_dec, other.ret_dec)
    with pytest.raises(ValueError, match="does not fit"):
        EpisodeReplay([2], [3], max_len=5, capacity=8, gamma=0.9).load_state_dict(state)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="max_len"):
        EpisodeReplay([1], [2], max_len=0, capacity=10, gamma=0.9)
    with pytest.raises(ValueError, match="gamma"):
        EpisodeReplay([1], [2], max_len=3, capacity=10, gamma=1.5)
    with pytest.raises(ValueError, match="keeps recurrent states"):
        EpisodeReplay([1], [2], max_len=3, capacity=10, gamma=0.9, hidden_shape=(1, 4)).add(
            np.zeros(1), np.array([0]), 0.0, np.zeros(1), np.array([True]), np.ones(2, bool),
            False)
    rp = EpisodeReplay([1], [2], max_len=1, capacity=10, gamma=0.9)
    rp.add(np.zeros(1), np.array([0]), 0.0, np.zeros(1), np.array([True]), np.ones(2, bool), False)
    with pytest.raises(ValueError, match="max_len=1"):
        rp.add(np.zeros(1), np.array([0]), 0.0, np.zeros(1), np.array([True]), np.ones(2, bool),
               False)
