"""The macro-action actor-critics (learners.actor_critic and learners.mac_*): the maths on
constructed trajectories with known answers, bad input, and a learning signal each."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from learners.actor_critic import (
    OnPolicyEpisode,
    actor_weights,
    decision_points,
    episode_epsilon,
    macro_rewards,
    mixed_log_probs,
    n_step_returns,
    sample_index,
    step_done,
)
from learners.config import Config
from learners.train import exploration

# ------------------------------------------------------- a constructed trajectory
# Two agents, T = 7 ticks, overlapping macro-actions of different lengths:
#   agent 0: ticks 0-2 (tau 3), 3-6 (tau 4)
#   agent 1: tick 0 (tau 1), 1-3 (tau 3), 4 (tau 1), 5-6 still running at the end
#   joint (any agent ends): ends at 0, 2, 3, 4, 6
T = 7
ENDS = np.zeros((T, 2), bool)
ENDS[[2, 6], 0] = True
ENDS[[0, 3, 4], 1] = True
REWARDS = np.arange(1.0, T + 1)          # r_t = t + 1


def test_decision_points_squeeze_each_agents_endings_and_the_joint_ones():
    assert decision_points(ENDS[:, 0]).tolist() == [0, 3, 7]
    # agent 1's macro-action running at the horizon (ticks 5-6) is dropped
    assert decision_points(ENDS[:, 1]).tolist() == [0, 1, 4, 5]
    joint = decision_points(ENDS.any(1))
    assert joint.tolist() == [0, 1, 3, 4, 5, 7]
    assert np.diff(joint).tolist() == [1, 2, 1, 1, 2]           # joint durations tau


def test_macro_rewards_are_discounted_inside_the_macro_action():
    g = 0.5
    assert macro_rewards(REWARDS, decision_points(ENDS[:, 0]), g).tolist() == \
        [1 + g * 2 + g**2 * 3, 4 + g * 5 + g**2 * 6 + g**3 * 7]
    assert macro_rewards(REWARDS, decision_points(ENDS[:, 1]), g).tolist() == \
        [1.0, 2 + g * 3 + g**2 * 4, 5.0]
    assert macro_rewards(REWARDS, decision_points(ENDS.any(1)), g).tolist() == \
        [1.0, 2 + g * 3, 4.0, 5.0, 6 + g * 7]


def test_actor_weights_discount_by_the_tick_each_step_ends():
    assert actor_weights(decision_points(ENDS[:, 0]), 0.5).tolist() == [0.5**2, 0.5**6]
    assert actor_weights(decision_points(ENDS[:, 1]), 0.5).tolist() == [1.0, 0.5**3, 0.5**4]


def test_step_done_only_at_a_terminal_last_tick():
    p = decision_points(ENDS[:, 0])
    assert step_done(p, T, True).tolist() == [False, True]
    assert step_done(p, T, False).tolist() == [False, False]
    # agent 1's last kept step ends before the episode's end: bootstrapped even if terminal
    assert step_done(decision_points(ENDS[:, 1]), T, True).tolist() == [False] * 3


def test_one_step_returns_discount_by_the_true_duration():
    rc, tau, v = [1.0, 2.0, 3.0], [1, 2, 1], [10.0, 20.0, 30.0]
    g = 0.5
    G = n_step_returns(rc, tau, v, [False] * 3, g, 1)
    assert G.tolist() == [1 + g * 10, 2 + g**2 * 20, 3 + g * 30]
    assert n_step_returns(rc, tau, v, [False] * 3, g, 0).tolist() == G.tolist()


def test_n_step_returns_fall_back_to_monte_carlo_at_the_end():
    rc, tau, v = [1.0, 2.0, 3.0], [1, 2, 1], [10.0, 20.0, 30.0]
    g = 0.5
    G2 = n_step_returns(rc, tau, v, [False] * 3, g, 2)
    assert G2.tolist() == [1 + g * 2 + g**3 * 20,      # two macro-steps: gamma^(1+2)
                           2 + g**2 * 3 + g**3 * 30,   # two steps, to the end
                           3 + g * 30]                  # only one left: one-step
    # n past the end: the Monte-Carlo return bootstrapped at the last step ...
    G5 = n_step_returns(rc, tau, v, [False] * 3, g, 5)
    assert G5[0] == 1 + g * 2 + g**3 * 3 + g**4 * 30
    # ... unless that step is terminal
    G5t = n_step_returns(rc, tau, v, [False, False, True], g, 5)
    assert G5t.tolist() == [1 + g * 2 + g**3 * 3, 2 + g**2 * 3, 3.0]


def test_bad_bookkeeping_input_is_refused():
    with pytest.raises(ValueError, match="one sequence"):
        decision_points(ENDS)
    with pytest.raises(ValueError, match="start at 0"):
        macro_rewards(REWARDS, np.array([1, 3]), 0.9)
    with pytest.raises(ValueError, match="within the episode"):
        macro_rewards(REWARDS, np.array([0, 3, 9]), 0.9)
    with pytest.raises(ValueError, match="one entry per step"):
        n_step_returns([1.0, 2.0], [1], [0.0, 0.0], [False, False], 0.9, 1)
    with pytest.raises(ValueError, match=">= 1 tick"):
        n_step_returns([1.0], [0], [0.0], [False], 0.9, 1)
    with pytest.raises(ValueError, match="disagree"):
        OnPolicyEpisode(np.zeros((T, 2, 3)), np.zeros((T, 2), np.int64), REWARDS, ENDS,
                        np.ones((T + 1, 2, 2), bool), False, 0.0)


def test_mixed_policy_is_the_epsilon_mixture_over_allowed_actions():
    logits = torch.tensor([[1.0, 2.0, 3.0, 0.5]], requires_grad=True)
    allowed = torch.tensor([[True, False, True, True]])
    lp = mixed_log_probs(logits, allowed, 0.3)
    pi = torch.softmax(torch.tensor([1.0, 3.0, 0.5]), -1)
    want = 0.7 * pi + 0.3 / 3
    assert torch.allclose(lp[0, [0, 2, 3]].exp(), want)
    assert lp[0, 1] == -torch.inf
    assert torch.allclose(mixed_log_probs(logits, allowed, 0.0)[0, [0, 2, 3]], pi.log())
    lp[0, 2].backward()                        # a disallowed entry gives no NaN gradient
    assert torch.isfinite(logits.grad).all() and logits.grad[0, 1] == 0


def test_sample_index_draws_once_from_the_probabilities():
    rng = np.random.default_rng(0)
    draws = [sample_index(np.array([0.2, 0.0, 0.8]), rng) for _ in range(2000)]
    assert 1 not in draws and abs(np.mean(np.array(draws) == 2) - 0.8) < 0.03
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    sample_index(np.array([0.5, 0.5]), a)
    b.random()
    assert a.random() == b.random()


def test_episode_epsilon_is_the_trainers_schedule():
    cfg = Config(eps_start=1.0, eps_end=0.05, eps_decay_episodes=10,
                 eps_hold_episodes=3)
    for e in range(20):
        assert episode_epsilon(cfg, e) == exploration(cfg, e)[0]
