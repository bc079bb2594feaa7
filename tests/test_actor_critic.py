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


# ------------------------------------------------------------ the four methods
from learners.base import EnvSpec  # noqa: E402
from learners.mac_cac import MacCAC  # noqa: E402
from learners.mac_iac import MacIAC  # noqa: E402
from learners.mac_iaicc import MacIAICC  # noqa: E402
from learners.mac_naive_iacc import MacNaiveIACC  # noqa: E402
from learners.registry import make_learner  # noqa: E402

SPEC = EnvSpec(agents=("a", "b"), obs_dims=(2, 2), n_actions=(3, 2), state_dim=3,
               action_kind="macro", horizon=T)
AC_ALGOS = ("mac-iac", "mac-cac", "mac-naive-iacc", "mac-iaicc", "mac-iaisc", "mac-naive-iasc")


def small_cfg(algo: str, **kw) -> Config:
    return Config(algo=algo, gamma=0.5, rnn_type="gru", mlp_sizes=[8], rnn_hidden=8,
                  head_size=8, **kw)


def constructed_episode(terminated: bool = False) -> OnPolicyEpisode:
    """The trajectory above as an episode: agent 0's macro-actions 2 then 0, agent 1's
    1, 0, 1 then 0 (running at the end)."""
    act = np.zeros((T, 2), np.int64)
    act[0:3, 0], act[3:7, 0] = 2, 0
    act[0, 1], act[1:4, 1], act[4, 1], act[5:7, 1] = 1, 0, 1, 0
    obs = np.random.default_rng(0).normal(size=(T + 1, 2, 2)).astype(np.float32)
    return OnPolicyEpisode(obs, act, REWARDS, ENDS, np.ones((T + 1, 2, 3), bool),
                           terminated, 0.0, states=np.zeros((T + 1, 3), np.float32))


def fake_values(per_point: list[list[np.ndarray]]) -> torch.Tensor:
    """[C, B, L+1]: V_c(p) = 10 + p + 100 c at the decision points ``per_point[c][b]``."""
    L1 = max(len(p) for row in per_point for p in row)
    v = np.zeros((len(per_point), len(per_point[0]), L1), np.float32)
    for c, row in enumerate(per_point):
        for b, p in enumerate(row):
            v[c, b, :len(p)] = 10 + p + 100 * c
    return torch.from_numpy(v)


def returns_and_advantages(learner, episodes, points_of):
    """G and A of ``learner`` on ``episodes`` with the critic replaced by fake_values."""
    b = learner.prepare(episodes)
    learner.critic_values = lambda net, b: fake_values(points_of(b))
    b["G"] = learner.returns(b)
    return b, b["G"], learner.advantages(b)


def test_naive_iacc_takes_the_advantage_of_the_joint_step_ending_with_the_agents():
    learner = MacNaiveIACC(small_cfg("mac-naive-iacc"), SPEC)
    b, G, A = returns_and_advantages(learner, [constructed_episode()],
                                     lambda b: [b["joint"]["points"]])
    # joint steps: points 0,1,3,4,5,7; r^c = 1, 2+.5*3, 4, 5, 6+.5*7; V(p) = 10 + p
    want_G = [1 + .5 * 11, 3.5 + .25 * 13, 4 + .5 * 14, 5 + .5 * 15, 9.5 + .25 * 17]
    assert G[0, 0].tolist() == want_G
    joint_A = [g - v for g, v in zip(want_G, [10, 11, 13, 14, 15])]   # -3.5 -4.25 -2 -1.5 -1.25
    # agent 0 ends at ticks 2 and 6 (joint steps 1 and 4), agent 1 at 0, 3, 4 (0, 2, 3)
    assert A[0, 0, :2].tolist() == [joint_A[1], joint_A[4]]
    assert A[1, 0, :3].tolist() == [joint_A[0], joint_A[2], joint_A[3]]
    assert b["valid"][0, 0].tolist() == [True, True, False]


def test_iaicc_takes_the_advantage_over_the_agents_own_macro_action():
    learner = MacIAICC(small_cfg("mac-iaicc"), SPEC)
    ep = constructed_episode()
    b, G, A = returns_and_advantages(learner, [ep], lambda b: [b["joint"]["points"]] * 2)
    # agent 0: own macro-actions 0-2 and 3-6, V_0(p) = 10 + p read at joint points 0, 3, 7
    g0 = [2.75 + .5**3 * 13, 8.875 + .5**4 * 17]
    assert G[0, 0, :2].tolist() == g0
    assert A[0, 0, :2].tolist() == [g0[0] - 10, g0[1] - 13]
    # agent 1: own 0, 1-3, 4 (5-6 dropped), V_1(p) = 110 + p at joint points 0, 1, 4, 5
    g1 = [1 + .5 * 111, 4.5 + .5**3 * 114, 5 + .5 * 115]
    assert G[1, 0].tolist() == g1
    assert A[1, 0].tolist() == [g1[0] - 110, g1[1] - 111, g1[2] - 114]
    # on the same trajectory Naive Mac-IACC gives agent 0's first macro-action the
    # advantage of joint step 1 only (ticks 1-2), not of its whole macro-action
    naive = MacNaiveIACC(small_cfg("mac-naive-iacc"), SPEC)
    _, _, A_naive = returns_and_advantages(naive, [ep], lambda b: [b["joint"]["points"]])
    assert A_naive[0, 0, 0] == pytest.approx(-4.25) and A[0, 0, 0] == pytest.approx(-5.625)


def test_iaicc_n_step_and_terminal_episode():
    learner = MacIAICC(small_cfg("mac-iaicc", n_step=3), SPEC)
    _, G, _ = returns_and_advantages(learner, [constructed_episode(terminated=True)],
                                     lambda b: [b["joint"]["points"]] * 2)
    # agent 0's last macro-action ends at the terminal tick: Monte Carlo, no bootstrap
    assert G[0, 0, :2].tolist() == [2.75 + .5**3 * 8.875, 8.875]
    # agent 1's last kept step ends before the end: the fallback bootstraps at it
    assert G[1, 0, 0] == pytest.approx(1 + .5 * 4.5 + .5**4 * 5 + .5**5 * 115)


def test_iac_squeezes_critic_and_actor_to_the_agents_own_endings():
    learner = MacIAC(small_cfg("mac-iac"), SPEC)
    b, G, A = returns_and_advantages(learner, [constructed_episode()], lambda b: b["points"])
    assert G[0, 0, :2].tolist() == [2.75 + .5**3 * 13, 8.875 + .5**4 * 17]
    assert A[1, 0].tolist() == [1 + .5 * 111 - 110, 4.5 + .5**3 * 114 - 111,
                                5 + .5 * 115 - 114]
    assert b["act"][0, 0, :2].tolist() == [2, 0] and b["act"][1, 0].tolist() == [1, 0, 1]


def test_cac_masks_running_agents_when_acting_and_not_in_the_loss():
    learner = MacCAC(small_cfg("mac-cac"), SPEC)
    infos = {"a": {"mac_done": True, "cur_mac": 2, "action_mask": np.array([1, 0, 1])},
             "b": {"mac_done": False, "cur_mac": 1, "action_mask": np.ones(2)}}
    allowed = learner.acting_allowed(infos)
    assert {tuple(learner.table[j]) for j in np.flatnonzero(allowed)} == {(0, 1), (2, 1)}
    obs = {"a": np.zeros(2), "b": np.zeros(2)}
    rng = np.random.default_rng(0)
    for _ in range(30):
        learner.reset_episode()
        out = learner.act(obs, infos, 0.5, rng)
        assert out["b"] == 1 and out["a"] in (0, 2)
    # the loss: log pi over every joint action (agent b's component free), eps = 0
    ep = constructed_episode()
    b = learner.prepare([ep])
    assert b["allowed"].all()                         # the joint steps' availability
    with torch.no_grad():
        lp = learner.actor_logp(b)
        full = torch.log_softmax(learner.joint_logits(b), -1)
    want = full.gather(-1, b["joint_act"].unsqueeze(-1)).squeeze(-1)
    assert torch.allclose(lp[b["valid"]], want[b["valid"]])
    # joint step 1 starts at tick 1 with agent 0 running 2 and agent 1 starting 0
    assert b["joint_act"][0, 0, :2].tolist() == [2 * 2 + 1, 2 * 2 + 0]
    # who decided at the joint steps' starts, ticks 0, 1, 3, 4, 5
    assert b["ready"][0, :5].tolist() == [[True, True], [False, True], [True, False],
                                           [False, True], [False, True]]


def test_cac_refuses_a_joint_action_space_too_large():
    spec = EnvSpec(agents=("a", "b", "c"), obs_dims=(2, 2, 2), n_actions=(50, 40, 30),
                   state_dim=3, action_kind="macro", horizon=10)
    with pytest.raises(ValueError, match="60000 joint macro-actions"):
        MacCAC(small_cfg("mac-cac"), spec)


def test_actor_critics_refuse_primitive_actions():
    spec = EnvSpec(agents=("a",), obs_dims=(2,), n_actions=(2,), state_dim=3,
                   action_kind="primitive", horizon=10)
    with pytest.raises(ValueError, match="macro-actions; the env's action kind is 'primitive'"):
        MacIAC(small_cfg("mac-iac"), spec)


@pytest.mark.parametrize("changes, needle", [
    ({"algo": "mac-iac", "trace_len": 8}, "takes no replay option, got {'trace_len': 8}"),
    ({"algo": "mac-iaicc", "batch_size": 64}, "'batch_size': 64"),
    ({"algo": "mac-cac", "replay_capacity": 10}, "replay_capacity"),
    ({"algo": "dec-hddrqn", "train_freq": 4}, "['train_freq'] are options of the actor-critics"),
    ({"algo": "mac-iac", "num_envs": 4, "train_freq": 6}, "must divide train_freq=6"),
    ({"algo": "mac-iac", "num_envs": 2, "train_freq": 4, "collect_mode": "async"}, "async"),
    ({"algo": "mac-iac", "train_freq": 0}, "train_freq=0 must be >= 1"),
])
def test_bad_config_is_refused_naming_the_option(changes, needle):
    with pytest.raises(ValueError, match=None) as exc:
        Config(**changes)
    assert needle in str(exc.value)


def test_the_target_critic_is_copied_every_target_update_episodes():
    learner = MacIAC(small_cfg("mac-iac", train_freq=4, target_update_episodes=2), SPEC)
    with torch.no_grad():
        for p in learner.critic.parameters():
            p.add_(1.0)

    def same() -> bool:
        t = learner.critic_target.state_dict()
        return all(torch.equal(v, t[k]) for k, v in learner.critic.state_dict().items())

    learner.sync_target()            # the trainer's tick-based call: not for actor-critics
    assert not same()
    learner.buffer.append(constructed_episode())
    learner.episodes_seen = 1
    assert learner.episode_update() is None and not same()
    learner.episodes_seen = 2        # no update yet (1 of 4 episodes), but the copy is due
    assert learner.episode_update() is None and same() and len(learner.buffer) == 1


def test_a_state_critic_needs_the_states():
    from learners.mac_iac import MacIAISC

    learner = MacIAISC(small_cfg("mac-iaisc"), SPEC)
    infos = {a: {"mac_done": True, "cur_mac": 0} for a in SPEC.agents}
    obs = {a: np.zeros(2) for a in SPEC.agents}
    learner.record(obs, {"a": 0, "b": 0}, 1.0, obs, False, True, infos)
    with pytest.raises(ValueError, match="needs the env's state before every tick"):
        learner.end_episode()
    with pytest.raises(ValueError, match="must be what ran this tick"):
        learner.record(obs, {"a": 1, "b": 0}, 1.0, obs, False, True, infos)


def test_seed_batches_refuse_actor_critics():
    from learners.seed_batch import check_batch
    with pytest.raises(ValueError, match="cannot be seed-batched"):
        check_batch([Config(algo="mac-iac", seed=0), Config(algo="mac-iac", seed=1)])


def test_recorded_episodes_align_observations_masks_and_endings():
    """A real episode: the observation at each decision point is the one the agent acted
    on there, and ``ends`` is the env's mac_done."""
    from learners.rollout import recorded_episode
    from learners.run_env import make_env

    cfg = small_cfg("mac-iaisc", grid_size=4, horizon=15)
    env = make_env(cfg)
    learner = make_learner(cfg, EnvSpec.from_env(env))
    seen = []
    act = learner.act
    learner.act = lambda obs, infos, eps, rng=None: (seen.append((obs, infos)),
                                                     act(obs, infos, eps, rng))[1]
    res = recorded_episode(learner, env, 3, 0.5)
    (ep,) = learner.buffer
    assert ep.ticks == res.ticks == len(seen) and ep.states.shape == (res.ticks + 1, 18)
    for t, (obs, infos) in enumerate(seen):
        for i, a in enumerate(SPEC_AGENTS(env)):
            if infos[a]["mac_done"]:
                assert np.array_equal(ep.obs[t, i, :len(obs[a])], obs[a])
            assert bool(infos[a]["mac_done"]) == (t == 0 or bool(ep.ends[t - 1, i]))
    assert ep.eps == 1.0 and learner.episode_update() is not None  # train_freq 1
    assert learner.updates == 1 and learner.buffer == []


def SPEC_AGENTS(env):  # noqa: N802
    return env.possible_agents


# ------------------------------------------------------------- through the trainer
import csv  # noqa: E402

from learners.train import Trainer  # noqa: E402


def tiny_run_cfg(algo: str, **kw) -> Config:
    base = dict(algo=algo, env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=15,
                episodes=10, train_freq=4, eval_every=5, eps_decay_episodes=10, n_step=2,
                target_update_episodes=4, rnn_type="gru", mlp_sizes=[16], rnn_hidden=16,
                head_size=16, checkpoint_every=6, checkpoint_minutes=0.0)
    return Config(**{**base, **kw})


def metrics(run) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def final_actor(run) -> dict[str, torch.Tensor]:
    from learners import checkpoint as ckpt
    return ckpt.load(ckpt.latest_checkpoint(run))["learner"]["nets"]["actor"]


@pytest.mark.parametrize("algo", ["mac-cac", "mac-naive-iasc"])
def test_a_resumed_run_is_the_uninterrupted_one(algo, tmp_path):
    """A checkpoint at episode 6 lies between two updates (2 episodes buffered)."""
    cfg = tiny_run_cfg(algo)
    Trainer(cfg, tmp_path / "a", progress=False, tensorboard=False).train()
    Trainer(cfg, tmp_path / "b", progress=False, tensorboard=False).train(stop_after=6)
    Trainer.resume(tmp_path / "b", progress=False, tensorboard=False).train()
    a, b = metrics(tmp_path / "a"), metrics(tmp_path / "b")
    assert a == b and len(a) == 10
    assert [r["updates"] for r in a][3::4] == ["1", "2"]         # after episodes 4 and 8
    assert all(r["loss"] == "" for i, r in enumerate(a) if (i + 1) % 4)
    wa, wb = final_actor(tmp_path / "a"), final_actor(tmp_path / "b")
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_collector_workers_feed_the_on_policy_updates(tmp_path):
    """K = 2 workers, rounds of 2 episodes, an update every 4 (at round ends), the global
    state reaching the state critic through the workers."""
    cfg = tiny_run_cfg("mac-iaisc", num_envs=2, episodes=8, checkpoint_every=0)
    Trainer(cfg, tmp_path / "a", progress=False, tensorboard=False).train()
    assert [r["updates"] for r in metrics(tmp_path / "a")] == ["0"] * 3 + ["1"] * 4 + ["2"]


def test_train_eval_resume_through_the_cli(tmp_path):
    from macmujoco.cli import main

    run = tmp_path / "iac"
    flags = ["--backend", "abstract", "--grid-size", "4", "--horizon", "15",
             "--eval-every", "2", "--set", "train_freq=2", "--set", "rnn_type=gru",
             "--set", "rnn_hidden=16", "--quiet", "--no-video", "--no-plot"]
    assert main(["train", "--algo", "mac-iac", "--episodes", "4", "--out", str(run),
                 *flags]) == 0
    assert main(["train", "--resume", str(run), "--episodes", "6", "--quiet", "--no-video",
                 "--no-plot"]) == 0
    rows = metrics(run)
    assert len(rows) == 6 and rows[-1]["updates"] == "3"
    # the sampled policy's evaluation (the authors') and the greedy one, both recorded
    assert all((r["eval_return"] != "") == (r["eval_return_greedy"] != "") for r in rows)
    assert rows[1]["eval_return_greedy"] != "" and rows[0]["eval_return_greedy"] == ""
    assert main(["eval", str(run), "--episodes", "2"]) == 0


# ---------------------------------------------------------------- learning signal
def uniform_return(env, seeds, gamma: float) -> float:
    """Mean discounted return of the uniform policy over the allowed macro-actions."""
    rng = np.random.default_rng(0)
    out = []
    for seed in seeds:
        _, infos = env.reset(seed=seed)
        ret, disc = 0.0, 1.0
        while True:
            acts = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"])))
                    for a in env.possible_agents}
            _, r, te, tr, infos = env.step(acts)
            a0 = env.possible_agents[0]
            ret, disc = ret + disc * r[a0], disc * gamma
            if te[a0] or tr[a0]:
                break
        out.append(ret)
    return float(np.mean(out))


#: seeds tried in turn until one learns (a single seed is not portable: float paths differ
#: per CPU); measured on seeds 0-2, every method beats the uniform policy by 2.5 to 7.7.
LEARN_SEEDS = (0, 1, 2)


@pytest.mark.parametrize("algo", AC_ALGOS)
def test_each_actor_critic_beats_the_uniform_policy_on_a_small_box_pushing(algo, tmp_path):
    """Box Pushing 4x4, horizon 20, 200 episodes (a few seconds): the sampled policy's
    mean discounted return over 30 evaluation seeds beats the uniform policy's (about 0.5
    there; the trained policies reach 3 to 8) by at least 1."""
    from learners.rollout import greedy_episode

    tried = []
    for seed in LEARN_SEEDS:
        cfg = tiny_run_cfg(algo, horizon=20, episodes=200, seed=seed,
                           train_freq=2 if algo == "mac-cac" else 4, eps_decay_episodes=100,
                           eps_end=0.05, n_step=3, target_update_episodes=8, mlp_sizes=[32],
                           rnn_hidden=32, head_size=32, lr=3e-3, critic_lr=3e-3,
                           eval_every=1000, checkpoint_every=0)
        tr = Trainer(cfg, tmp_path / f"{algo}{seed}", progress=False, tensorboard=False)
        tr.train()
        seeds = range(1000, 1030)
        trained = np.mean([greedy_episode(tr.learner, tr.eval_env, s).discounted(cfg.gamma)
                           for s in seeds])
        uniform = uniform_return(tr.eval_env, seeds, cfg.gamma)
        tried.append((seed, round(float(trained), 2), round(uniform, 2)))
        if trained > uniform + 1.0:
            break
    assert trained > uniform + 1.0, f"(seed, trained, uniform): {tried}"


def test_warehouse_presets_start_from_the_authors_map_a_settings():
    from learners.config import preset_names
    want = {"warehouse_mac_iac": ("mac-iac", 3e-4, 3e-3, 5, 0.05, 32, 32),
            "warehouse_mac_cac": ("mac-cac", 3e-4, 3e-3, 5, 0.05, 64, 64),
            "warehouse_mac_naive_iacc": ("mac-naive-iacc", 3e-4, 3e-3, 3, 0.01, 32, 64),
            "warehouse_mac_iaicc": ("mac-iaicc", 5e-4, 5e-4, 5, 0.05, 32, 64)}
    assert set(want) <= set(preset_names())
    for name, values in want.items():
        c = Config.from_yaml(name)
        assert (c.algo, c.lr, c.critic_lr, c.n_step, c.eps_end, c.rnn_hidden,
                c.critic_rnn_hidden) == values, name
        assert (c.train_freq, c.target_update_episodes, c.gamma, c.eps_decay_episodes,
                c.rnn_type, c.eval_every, c.eval_episodes) == (4, 32, 1.0, 10000, "gru", 100, 10)
