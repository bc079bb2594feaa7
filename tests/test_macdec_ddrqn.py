"""MacDec-DDRQN and Parallel-MacDec-DDRQN (learners.macdec_ddrqn): the recomputed
conditional argmax, the per-agent targets taken from it, the parallel variant's two
buffers, resume, and a learning signal."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import torch

from learners.base import EnvSpec
from learners.config import Config
from learners.macdec_ddrqn import MacDecDDRQN, ParallelMacDecDDRQN
from learners.train import Trainer

# the constructed trajectory of tests/test_actor_critic.py: agent 0 runs 2 (ticks 0-2)
# then 0 (3-6); agent 1 runs 1 (0), 0 (1-3), 1 (4), 0 (5-6, closed by the episode's end)
T = 7
ENDS = np.zeros((T, 2), bool)
ENDS[[2, 6], 0] = True
ENDS[[0, 3, 4], 1] = True
ACT = np.zeros((T, 2), np.int64)
ACT[0:3, 0], ACT[3:7, 0] = 2, 0
ACT[0, 1], ACT[1:4, 1], ACT[4, 1], ACT[5:7, 1] = 1, 0, 1, 0
SPEC = EnvSpec(agents=("a", "b"), obs_dims=(2, 2), n_actions=(3, 2), state_dim=3,
               action_kind="macro", horizon=T)


def cfg(algo: str = "macdec-ddrqn", **kw) -> Config:
    base = dict(algo=algo, gamma=0.5, mlp_sizes=[8], rnn_hidden=8, head_size=8,
                batch_size=1, trace_len=0, replay_capacity=50)
    return Config(**{**base, **kw})


def record_constructed(learner, episodes: int = 1) -> None:
    rng = np.random.default_rng(0)
    for _ in range(episodes):
        learner.reset_episode()
        obs = {a: rng.normal(size=2).astype(np.float32) for a in SPEC.agents}
        for t in range(T):
            nxt = {a: rng.normal(size=2).astype(np.float32) for a in SPEC.agents}
            infos = {a: {"mac_done": bool(ENDS[t, i]), "cur_mac": int(ACT[t, i]),
                         "action_mask": np.ones(SPEC.n_actions[i], np.int8)}
                     for i, a in enumerate(SPEC.agents)}
            learner.record(obs, {a: int(ACT[t, i]) for i, a in enumerate(SPEC.agents)},
                           float(t + 1), nxt, False, t == T - 1, infos)
            obs = nxt
        learner.end_episode()


def test_the_conditional_argmax_keeps_the_running_agents_macro_actions():
    learner = MacDecDDRQN(cfg(), SPEC)
    record_constructed(learner)
    bd, bc = learner.sample_pair(learner.dec, learner.cen)
    a = learner.joint_next(bc)[0]
    comps = learner.cen.table[a.numpy()]
    # joint kept ticks 0, 2, 3, 4, 6; who keeps running after each: at 0 agent 0 (2),
    # at 2 agent 1 (0), at 3 agent 0 (0), at 4 agent 0 (0), at 6 (the episode's end, agent
    # 0's macro-action ended there) agent 1 (0, closed by the end while running)
    assert comps[0, 0] == 2 and comps[1, 1] == 0 and comps[2, 0] == 0 and comps[3, 0] == 0
    assert comps[4, 1] == 0
    # it is the unrestricted argmax among the joint actions that keep them
    q = learner.cen.net(bc["x"])[0][0, 1:].detach()
    for k, (fixed_agent, action) in enumerate([(0, 2), (1, 0), (0, 0), (0, 0)]):
        ok = learner.cen.table[:, fixed_agent] == action
        assert a[k] == int(np.flatnonzero(ok)[q[k, torch.from_numpy(ok)].argmax()])


def test_each_agents_target_action_is_its_entry_of_the_joint_argmax_at_its_ending():
    learner = MacDecDDRQN(cfg(), SPEC)
    record_constructed(learner)
    bd, bc = learner.sample_pair(learner.dec, learner.cen)
    a_joint = torch.tensor([[0, 1, 2, 3, 4]])        # a' at joint kept ticks 0, 2, 3, 4, 6
    comps = learner.cen.table[a_joint.numpy()[0]]     # [5, 2]
    got = learner.agent_targets(bd, bc, a_joint)
    # agent 0 ends at ticks 2, 6 (joint kept 1, 4); agent 1 at 0, 3, 4, 6 (0, 2, 3, 4)
    assert got[0, 0, :2].tolist() == [comps[1, 0], comps[4, 0]]
    assert got[1, 0, :4].tolist() == [comps[0, 1], comps[2, 1], comps[3, 1], comps[4, 1]]


def test_the_agents_step_uses_the_argmax_of_the_updated_centralised_q(monkeypatch):
    learner = MacDecDDRQN(cfg(), SPEC)
    record_constructed(learner)
    before = [p.detach().clone() for p in learner.cen.net.parameters()]
    seen = {}
    joint_next = learner.joint_next

    def spy_joint_next(bc):
        seen["cen_updated"] = any(not torch.equal(p, b) for p, b in
                                  zip(learner.cen.net.parameters(), before))
        seen["a"] = joint_next(bc)
        return seen["a"]

    dec_loss = learner.dec.batch_loss

    def spy_dec_loss(bd, h):
        seen["allowed"] = bd["allowed_next"]
        seen["valid"] = bd["valid"]
        return dec_loss(bd, h)

    monkeypatch.setattr(learner, "joint_next", spy_joint_next)
    monkeypatch.setattr(learner.dec, "batch_loss", spy_dec_loss)
    assert learner.train_step(1.0) is not None
    assert seen["cen_updated"]
    allowed, valid = seen["allowed"], seen["valid"]
    assert (allowed.sum(-1)[valid] == 1).all()        # one target action per agent step
    comps = torch.from_numpy(learner.cen.table)[seen["a"][0]]
    assert allowed[0, 0, :2].int().argmax(-1).tolist() == comps[[1, 4], 0].tolist()
    assert learner.updates == 1


def test_parallel_variant_fills_two_buffers_and_trains_each_net_on_its_own(tmp_path):
    learner = ParallelMacDecDDRQN(cfg("parallel-macdec-ddrqn"), SPEC)
    record_constructed(learner, episodes=3)          # episodes 0, 2 -> B_cen; 1 -> B_dec
    assert learner.cen.replay.n_episodes == 2 and learner.dec.replay.n_episodes == 1
    assert learner.cen_on_dec.replay.n_episodes == 1
    assert learner.cen_on_dec.net is learner.cen.net
    sampled = []
    for part in (learner.cen, learner.dec, learner.cen_on_dec):
        orig = part.replay.sample
        part.replay.sample = (lambda o, name: lambda *a, **k: (sampled.append(name),
                                                               o(*a, **k))[1])(orig, part)
    assert learner.train_step(1.0) is not None
    assert sampled == [learner.cen, learner.dec, learner.cen_on_dec]
    with pytest.raises(ValueError, match="runs in-process"):
        Config(algo="parallel-macdec-ddrqn", num_envs=2)


def test_bad_input_names_the_problem():
    big = EnvSpec(agents=("a", "b", "c"), obs_dims=(2, 2, 2), n_actions=(50, 40, 30),
                  state_dim=3, action_kind="macro", horizon=10)
    with pytest.raises(ValueError, match="60000 joint macro-actions"):
        MacDecDDRQN(cfg(), big)
    prim = EnvSpec(agents=("a",), obs_dims=(2,), n_actions=(2,), state_dim=3,
                   action_kind="primitive", horizon=10)
    with pytest.raises(ValueError, match="action kind is 'primitive'"):
        MacDecDDRQN(cfg(), prim)


def test_macdec_options_are_refused_by_the_other_learners():
    with pytest.raises(ValueError, match="cen_rnn_hidden"):
        Config(algo="dec-hddrqn", cen_rnn_hidden=64)
    assert MacDecDDRQN(cfg(cen_rnn_hidden=16), SPEC).cen.net.rnn.hidden_size == 16


def rows(run) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


@pytest.mark.parametrize("algo", ["macdec-ddrqn", "parallel-macdec-ddrqn"])
def test_a_resumed_run_is_the_uninterrupted_one(algo, tmp_path):
    c = Config(algo=algo, env="BoxPushing-v0", grid_size=4, horizon=15, episodes=8,
               eval_every=4, checkpoint_every=4, checkpoint_minutes=0.0, batch_size=4,
               trace_len=4, mlp_sizes=[8], rnn_hidden=8, head_size=8, train_every=3,
               target_update_every=20, eps_decay_episodes=8)
    Trainer(c, tmp_path / "a", progress=False, tensorboard=False).train()
    Trainer(c, tmp_path / "b", progress=False, tensorboard=False).train(stop_after=4)
    Trainer.resume(tmp_path / "b", progress=False, tensorboard=False).train()
    a = rows(tmp_path / "a")
    assert a == rows(tmp_path / "b") and int(a[-1]["updates"]) > 0


LEARN_SEEDS = (0, 1, 2)


@pytest.mark.parametrize("algo", ["macdec-ddrqn", "parallel-macdec-ddrqn"])
def test_beats_the_uniform_policy_on_a_small_box_pushing(algo, tmp_path):
    """Box Pushing 4x4, horizon 20, 120 episodes: the greedy decentralised policy's mean
    discounted return over 10 evaluation seeds beats the uniform policy's by at least 1
    (seeds tried in turn; measured after 200 episodes: 8.7 against about 0.5)."""
    import sys
    from pathlib import Path

    from learners.rollout import greedy_episode

    sys.path.insert(0, str(Path(__file__).parent))
    from test_actor_critic import uniform_return

    tried = []
    for seed in LEARN_SEEDS:
        c = Config(algo=algo, env="BoxPushing-v0", grid_size=4, horizon=20, episodes=120,
                   seed=seed, eval_every=1000, eps_decay_episodes=60, eps_end=0.05,
                   checkpoint_every=0, checkpoint_minutes=0.0, batch_size=16, trace_len=8,
                   mlp_sizes=[32], rnn_hidden=32, head_size=32, target_update_every=200)
        tr = Trainer(c, tmp_path / f"{seed}", progress=False, tensorboard=False)
        tr.train()
        seeds = range(1000, 1010)
        trained = np.mean([greedy_episode(tr.learner, tr.eval_env, s).discounted(c.gamma)
                           for s in seeds])
        uniform = uniform_return(tr.eval_env, range(1000, 1030), c.gamma)
        tried.append((seed, round(float(trained), 2), round(uniform, 2)))
        if trained > uniform + 1.0:
            break
    assert trained > uniform + 1.0, f"(seed, trained, uniform): {tried}"


def test_presets_hold_the_icra_settings():
    bp, wh = Config.from_yaml("boxpushing_macdec"), Config.from_yaml("warehouse_macdec")
    assert (bp.horizon, bp.batch_size, bp.trace_len, bp.rnn_hidden, bp.cen_rnn_hidden,
            bp.train_every, bp.episodes, bp.replay_capacity, bp.lr, bp.gamma,
            bp.eps_decay_episodes, bp.eps_end) == \
        (100, 128, 15, 32, 64, 15, 15000, 80000, 1e-3, 0.98, 4000, 0.1)
    assert (wh.horizon, wh.batch_size, wh.trace_len, wh.rnn_hidden, wh.cen_rnn_hidden,
            wh.train_every, wh.episodes, wh.replay_capacity, wh.lr, wh.gamma,
            wh.eps_decay_episodes) == (150, 16, 0, 64, 64, 30, 40000, 150000, 6e-4, 1.0, 6000)
    assert bp.rnn_type == wh.rnn_type == "gru" and bp.cen_explore and wh.cen_explore
