"""The authors'-code learner's rules (``Config.authors_rules``) and the reset-state
evaluation, pinned on constructed trajectories with answers worked out by hand.

The episode is the figure episode of ``test_replay`` cut after tick 5, so that each
agent's last macro-action is still running when it ends:

    tick       0    1    2    3    4    5
    reward     1    2    4    8   16   32
    a done     .    .    x    .    x    .     (a's third macro-action runs at the end)
    b done     .    x    .    x    .    .
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
import torch
from test_learners import SPEC, cfg, infos_at, obs_at
from test_replay import ACT

from learners.base import squeezed_q
from learners.config import AUTHORS_RULES, Config
from learners.networks import AgentQNets
from learners.registry import make_learner
from learners.train import RESET_EVAL_COLUMN, Trainer

REW = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0]
ALL = list(AUTHORS_RULES)


def learner(*rules: str, **kw):
    return make_learner(cfg(trace_len=6, trace_state="reference", authors_rules=list(rules),
                            **kw), SPEC)


def record_cut_episode(lr) -> None:
    """The figure episode's ticks 0-5, the last one a termination."""
    for t in range(6):
        acts = {a: ACT[t][i] for i, a in enumerate(SPEC.agents)}
        lr.record(obs_at(t), acts, {a: REW[t] for a in SPEC.agents}, obs_at(t + 1),
                  t == 5, False, infos_at(t))
    lr.end_episode()


def squeezed(lr) -> dict:
    record_cut_episode(lr)
    return lr.squeeze(lr.replay.windows(np.array([0]), np.array([0]), np.array([6]), 6))


def kept(b: dict, g: int) -> list[tuple[float, float]]:
    """(r^c, tau) of agent g's valid squeezed samples."""
    v = b["valid"][g, 0].numpy()
    return list(zip(b["ret"][g, 0].numpy()[v].astype(np.float64).round(4).tolist(),
                    b["tau"][g, 0].numpy()[v].tolist()))


def test_paper_rule_closes_the_running_macro_action_with_its_discounted_reward():
    b = squeezed(learner())
    g = 0.9
    # a: ticks 0-2 (1, 2, 4), ticks 3-4 (8, 16), tick 5 still running (32): closed
    assert kept(b, 0) == [(round(1 + g * 2 + g * g * 4, 4), 3.0), (round(8 + g * 16, 4), 2.0),
                          (32.0, 1.0)]
    # b: ticks 0-1, ticks 2-3, ticks 4-5 (running at the end: closed)
    assert kept(b, 1) == [(round(1 + g * 2, 4), 2.0), (round(4 + g * 8, 4), 2.0),
                          (round(16 + g * 32, 4), 2.0)]


def test_undiscounted_macro_reward_sums_plainly_and_bootstraps_with_one_gamma():
    b = squeezed(learner("undiscounted_macro_reward"))
    assert kept(b, 0) == [(7.0, 1.0), (24.0, 1.0), (32.0, 1.0)]
    assert kept(b, 1) == [(3.0, 1.0), (12.0, 1.0), (48.0, 1.0)]


def test_drop_unfinished_gives_no_sample_to_a_macro_action_running_at_the_end():
    b = squeezed(learner("drop_unfinished"))
    g = 0.9
    assert kept(b, 0) == [(round(1 + g * 2 + g * g * 4, 4), 3.0), (round(8 + g * 16, 4), 2.0)]
    assert kept(b, 1) == [(round(1 + g * 2, 4), 2.0), (round(4 + g * 8, 4), 2.0)]
    both = squeezed(learner("drop_unfinished", "undiscounted_macro_reward"))
    assert kept(both, 0) == [(7.0, 1.0), (24.0, 1.0)]


def test_next_state_from_zero_runs_two_passes_from_the_zero_state():
    torch.manual_seed(0)
    net = AgentQNets([3, 3], [4, 4], mlp_sizes=(5,), rnn_hidden=6, head_size=5)
    target = AgentQNets([3, 3], [4, 4], mlp_sizes=(5,), rnn_hidden=6, head_size=5)
    x = torch.randn(2, 2, 4, 3)                      # [G, B, K+1 = 4, D]
    now, nxt, nxt_t = squeezed_q(net, target, x, None, 0, next_from_zero=True)
    assert now.shape == nxt.shape == nxt_t.shape == (2, 2, 3, 4)
    torch.testing.assert_close(now, net(x[..., :3, :])[0])
    torch.testing.assert_close(nxt, net(x[..., 1:, :])[0])
    torch.testing.assert_close(nxt_t, target(x[..., 1:, :])[0])
    # kept tick 0's next state is the memoryless Q of z'_0 ...
    torch.testing.assert_close(nxt[..., 0, :], net(x[..., 1:2, :])[0][..., 0, :])
    # ... where the paper's single pass gives it the two-observation history (z_0, z'_0)
    now_p, nxt_p, nxt_tp = squeezed_q(net, target, x, None, 0)
    torch.testing.assert_close(now_p, now)           # the decisions are the same pass
    torch.testing.assert_close(nxt_p[..., 0, :], net(x[..., :2, :])[0][..., 1, :])
    assert not torch.allclose(nxt_p, nxt)
    assert now.requires_grad and not nxt.requires_grad and not nxt_t.requires_grad


def test_the_learner_trains_on_the_two_pass_targets():
    """Dec-HDDRQN's loss under the rule is the hysteretic error of y computed from the
    zero-state next-observation passes, by hand on one squeezed batch."""
    lr = learner("next_state_from_zero", hysteresis_start=1.0, hysteresis_end=1.0)
    b = squeezed(lr)
    loss, _ = lr.batch_loss(b, 1.0)
    with torch.no_grad():
        x = b["x"]
        q_now = lr.nets(x[..., :-1, :])[0]
        q_next = lr.nets(x[..., 1:, :])[0]
        q_tgt = lr.targets(x[..., 1:, :])[0]
    best = q_next.argmax(-1, keepdim=True)
    y = b["ret"] + b["boot"] * 0.9 ** b["tau"] * q_tgt.gather(-1, best).squeeze(-1)
    td = y - q_now.gather(-1, b["act"].unsqueeze(-1)).squeeze(-1)
    v = b["valid"].float()
    want = ((td.square() * v).sum((1, 2)) / v.sum((1, 2))).sum()
    assert float(loss.detach()) == pytest.approx(float(want), rel=1e-6)
    paper = learner(hysteresis_start=1.0, hysteresis_end=1.0)
    assert float(paper.batch_loss(squeezed(paper), 1.0)[0].detach()) != pytest.approx(float(want))


def test_xavier_init_zero_biases_and_bounded_weights():
    torch.manual_seed(1)
    net = AgentQNets([5, 5], [8, 8], mlp_sizes=(32, 64), rnn_hidden=64, init="xavier")
    for b in (*net.enc_b, net.head_b, net.out_b):
        assert torch.count_nonzero(b) == 0
    w = net.enc_w[1]                                     # 32 -> 64, gain sqrt(2)
    bound = 2 ** 0.5 * (6 / (32 + 64)) ** 0.5
    assert float(w.abs().max()) <= bound and float(w.abs().max()) > 0.9 * bound
    assert float(net.out_w.abs().max()) <= (6 / (32 + 8)) ** 0.5      # gain 1
    lr = learner("xavier_init")
    assert lr.nets.init == "xavier" and learner().nets.init == "torch"
    with pytest.raises(ValueError, match="init='he'.*torch.*xavier"):
        AgentQNets([5], [8], init="he")


def test_reset_each_decision_acts_from_zero_and_leaves_the_state():
    lr = make_learner(cfg(trace_len=0), SPEC)            # carries its state when greedy
    lr.reset_episode()
    lr.act(obs_at(0), infos_at(-1), 0.0)
    kept_h = [tuple(t.clone() for t in h) for h in lr.hidden]
    with lr.reset_each_decision():
        lr.act(obs_at(1), infos_at(-1), 0.0)
        assert lr.force_from_zero
    assert not lr.force_from_zero
    for h, k in zip(lr.hidden, kept_h):
        assert all(torch.equal(a, b) for a, b in zip(h, k))
    lr.act(obs_at(1), infos_at(-1), 0.0)                 # outside: the state advances
    assert not all(torch.equal(a, b) for a, b in zip(lr.hidden[0], kept_h[0]))


@pytest.mark.parametrize("trace_state", ["memoryless", "reference"])
def test_the_reset_state_evaluation_is_logged_beside_the_carried_one(trace_state, tmp_path):
    c = Config(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30, episodes=30,
               batch_size=8, trace_len=4, replay_capacity=3000, eps_decay_episodes=20,
               mlp_sizes=(16,), rnn_hidden=16, head_size=16, eval_every=10, eval_episodes=1,
               checkpoint_every=0, trace_state=trace_state, eval_reset_state=True,
               authors_rules=ALL if trace_state == "reference" else [])
    t = Trainer(c, tmp_path / "r", progress=False, tensorboard=False)
    t.train()
    with open(tmp_path / "r" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[-1] == RESET_EVAL_COLUMN
    ev = [(float(r["eval_return"]), float(r[RESET_EVAL_COLUMN])) for r in rows
          if r["eval_return"]]
    assert len(ev) == 3 and all(r[RESET_EVAL_COLUMN] == "" for r in rows if not r["eval_return"])
    if trace_state == "memoryless":           # nothing to reset: the two are one policy
        assert all(a == b for a, b in ev)
    # the logged reset-state value is that policy's return, replayed by hand
    with t.learner.reset_each_decision():
        assert t.evaluate(29) == ev[-1][1]
    assert t.evaluate(29) == ev[-1][0]


def test_bad_rules_are_refused_by_name():
    with pytest.raises(ValueError, match="'zero_hidden' is not allowed.*next_state_from_zero"):
        cfg(authors_rules=["zero_hidden"])
    with pytest.raises(ValueError, match="algo='cen-ddrqn' cannot take them.*dec-hddrqn"):
        cfg(algo="cen-ddrqn", authors_rules=["drop_unfinished"])
    with pytest.raises(ValueError, match="needs trace_state 'zero' or 'reference'.*'stored'"):
        cfg(trace_len=4, trace_state="stored", authors_rules=["next_state_from_zero"])
    with pytest.raises(ValueError, match="burn_in=1 cannot be combined"):
        cfg(trace_len=4, trace_state="zero", burn_in=1, authors_rules=["next_state_from_zero"])
    with pytest.raises(ValueError, match="names a rule twice"):
        cfg(authors_rules=["drop_unfinished", "drop_unfinished"])
    with pytest.raises(ValueError, match="expected list of str"):
        cfg(authors_rules="drop_unfinished")
    assert Config.from_yaml("boxpushing_dec_authors").authors_rules == tuple(ALL)
