"""Dec-HDDRQN, Cen-DDRQN (conditional / unconditional), Dec-HDRQN: targets, acting, state."""

from __future__ import annotations

import io
import itertools

import numpy as np
import pytest
import torch
from test_replay import ACT, DONE, M1, M2, M3, M4, M5, M6, OBS, REW

from learners.base import (
    EnvSpec,
    hysteretic_square,
    hysteretic_weight,
    semi_mdp_double_q_loss,
)
from learners.cen_ddrqn import (
    conditional_allowed,
    conditional_argmax,
    joint_index,
    joint_table,
)
from learners.config import Config
from learners.networks import FUSED_MIN_STEPS, AgentQNets, RecurrentQNet
from learners.registry import make_learner

SPEC = EnvSpec(agents=("a", "b"), obs_dims=(1, 1), n_actions=(6, 6), state_dim=2,
               action_kind="macro", horizon=10)


def cfg(**kw) -> Config:
    base = dict(algo="dec-hddrqn", gamma=0.9, batch_size=4, trace_len=0, replay_capacity=100,
                mlp_sizes=(8,), rnn_hidden=8, head_size=8, seed=0)
    base.update(kw)
    return Config(**base)


def infos_at(t: int) -> dict:
    """infos after tick t (t = -1: reset) of the figure episode."""
    if t < 0:
        return {a: {"mac_done": True, "cur_mac": -1, "action_mask": np.ones(6, np.int8)}
                for a in SPEC.agents}
    return {a: {"mac_done": bool(DONE[t][i]), "cur_mac": ACT[t][i],
                "action_mask": np.ones(6, np.int8)} for i, a in enumerate(SPEC.agents)}


def obs_at(t: int) -> dict:
    return {a: np.array([OBS[t][i]], np.float32) for i, a in enumerate(SPEC.agents)}


def record_figure(learner, episodes: int = 1) -> None:
    for _ in range(episodes):
        for t in range(7):
            acts = {a: ACT[t][i] for i, a in enumerate(SPEC.agents)}
            learner.record(obs_at(t), acts, {a: REW[t] for a in SPEC.agents}, obs_at(t + 1),
                           t == 6, False, infos_at(t))
        learner.end_episode()


def whole_episode(learner):
    n = int(learner.replay.length[0])
    return learner.replay.windows(np.array([0]), np.array([0]), np.array([n]), n)


# ------------------------------------------------------------------ the target
def one_pass_loss(q, qt, *args, **kw):
    """:func:`semi_mdp_double_q_loss` over the [K+1] outputs of one pass each (the
    paper's rule: step k + 1 holds the next-state values of kept tick k)."""
    return semi_mdp_double_q_loss(q[..., :-1, :], q[..., 1:, :], qt[..., 1:, :], *args, **kw)


def test_semi_mdp_double_q_target_by_hand():
    # one squeezed sequence of 2 kept ticks, 3 actions
    q = torch.tensor([[[1.0, 2.0, 3.0], [0.0, 5.0, 4.0], [7.0, 1.0, 2.0]]], requires_grad=True)
    qt = torch.tensor([[[9.0, 9.0, 9.0], [10.0, 20.0, 30.0], [40.0, 50.0, 60.0]]])
    act = torch.tensor([[2, 0]])
    ret = torch.tensor([[1.5, -1.0]])
    tau = torch.tensor([[3.0, 1.0]])
    boot = torch.tensor([[1.0, 0.0]])
    allowed = torch.ones(1, 2, 3, dtype=torch.bool)
    valid = torch.ones(1, 2, dtype=torch.bool)
    per, _ = one_pass_loss(q, qt, act, ret, tau, boot, allowed, valid, 0.9, 1.0)
    # tick 0: online argmax at step 1 is action 1 -> target Q 20; y = 1.5 + 0.9^3 * 20
    y0 = 1.5 + 0.9**3 * 20.0
    # tick 1: terminated, y = r^c = -1
    np.testing.assert_allclose(per.detach()[0].numpy(), [(y0 - 3.0) ** 2, (-1.0 - 0.0) ** 2],
                               rtol=1e-6)
    # the argmax restricted to action 2 -> target Q 30
    allowed[0, 0] = torch.tensor([False, False, True])
    per, _ = one_pass_loss(q, qt, act, ret, tau, boot, allowed, valid, 0.9, 1.0)
    assert per[0, 0].item() == pytest.approx((1.5 + 0.9**3 * 30.0 - 3.0) ** 2, rel=1e-6)


def test_hysteresis_reference_form_scales_the_td_error_before_squaring():
    """The reference: loss = max(h*delta, delta)^2, so a negative error weighs h^2 (its
    gradient too); the "weighted_loss" option weighs it h."""
    td = torch.tensor([-2.0, -0.1, 0.0, 0.5])
    assert hysteretic_square(td, 0.2).tolist() == pytest.approx([0.16, 0.0004, 0.0, 0.25])
    assert hysteretic_square(td, 0.2, "weighted_loss").tolist() == pytest.approx(
        [0.8, 0.002, 0.0, 0.25])
    assert hysteretic_weight(td, 0.2).tolist() == pytest.approx([0.04, 0.04, 1.0, 1.0])
    assert hysteretic_weight(td, 0.2, "weighted_loss").tolist() == pytest.approx(
        [0.2, 0.2, 1.0, 1.0])
    q = torch.tensor([[[5.0], [0.0]], [[-5.0], [0.0]]], requires_grad=True)  # 1 kept tick
    zeros = torch.zeros(2, 1)
    args = (torch.zeros(2, 1, dtype=torch.long), zeros, torch.ones(2, 1), zeros,
            torch.ones(2, 1, 1, dtype=torch.bool), torch.ones(2, 1, dtype=torch.bool), 0.9, 0.25)
    per, _ = one_pass_loss(q, q.detach(), *args)
    # y = 0: TD -5 (negative, scaled by 0.25 then squared) and +5 (weight 1)
    assert per[:, 0].tolist() == pytest.approx([0.0625 * 25.0, 25.0])
    per.sum().backward()
    g = q.grad[:, 0, 0]
    assert (g[0] / -g[1]).item() == pytest.approx(0.25 ** 2)      # gradients: h^2 : 1
    per, _ = one_pass_loss(q, q.detach(), *args, form="weighted_loss")
    assert per[:, 0].tolist() == pytest.approx([0.25 * 25.0, 25.0])
    with pytest.raises(ValueError, match="hysteresis_form='huber'.*scaled_td"):
        hysteretic_square(td, 0.2, "huber")


def perturb(net: torch.nn.Module, seed: int = 1) -> None:
    """Make a target network differ from its online network (a swap is then caught)."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in net.parameters():
            p.add_(0.5 * torch.randn(p.shape, generator=g))


def reference_targets(q, qt, act, ret, tau, boot, allowed, gamma):
    """y and Q(h, m) of every kept step by plain loops: the online network picks the
    next action (over the allowed ones), the target network values it."""
    ys, qs = {}, {}
    for idx in itertools.product(*(range(n) for n in act.shape)):
        k = idx[-1]
        lead = idx[:-1]
        nq = q[(*lead, k + 1)]
        choices = [j for j in range(nq.shape[-1]) if allowed[idx][j]]
        best = max(choices, key=lambda j: float(nq[j]))
        ys[idx] = float(ret[idx]) + float(boot[idx]) * gamma ** float(tau[idx]) * \
            float(qt[(*lead, k + 1)][best])
        qs[idx] = float(q[(*lead, k)][int(act[idx])])
    return ys, qs


@pytest.mark.parametrize("form", ["scaled_td", "weighted_loss"])
def test_dec_train_step_loss_equals_a_per_sample_reference(form):
    learner = make_learner(cfg(algo="dec-hddrqn", batch_size=3, hysteresis_form=form), SPEC)
    record_figure(learner, episodes=2)
    perturb(learner.targets)
    tb = learner.replay.sample(3, 0)
    b = learner.squeeze_agents(tb)
    with torch.no_grad():
        q, _ = learner.nets(b["x"])
        qt, _ = learner.targets(b["x"])

    def expected(q, qt):
        allowed = b["allowed_next"].clone()
        allowed[..., 6:] = False
        ys, qs = reference_targets(q, qt, b["act"], b["ret"], b["tau"], b["boot"], allowed, 0.9)
        per_agent = []
        for g in range(2):
            errs = []
            for idx in ys:
                if idx[0] != g or not b["valid"][idx]:
                    continue
                td = ys[idx] - qs[idx]
                errs.append((max(0.3 * td, td) ** 2) if form == "scaled_td"
                            else (0.3 if td < 0 else 1.0) * td * td)
            per_agent.append(np.mean(errs))
        return float(np.mean(per_agent))

    # both stored episodes are the same, so the batch train_step samples is this one
    out = learner.train_step(hysteresis=0.3)
    assert out["loss"] == pytest.approx(expected(q, qt), rel=1e-5)
    assert abs(expected(qt, q) - out["loss"]) > 1e-3 * out["loss"]   # a swap would show


def figure_masks(t: int) -> dict:
    """Partly closed action masks after tick t (agent a: m(t), m(t+1) closed; b: m(t+3))."""
    ma, mb = np.ones(6, np.int8), np.ones(6, np.int8)
    ma[[t % 6, (t + 1) % 6]] = 0
    mb[(t + 3) % 6] = 0
    return {"a": ma, "b": mb}


@pytest.mark.parametrize("algo", ["cen-ddrqn", "cen-ddrqn-uncond"])
def test_cen_train_step_with_partly_closed_masks_equals_a_brute_force_reference(algo):
    """Eq. 6 (running agents keep their macro-action, finished ones choose among their
    allowed ones) or eq. 5 (running agents may switch), checked joint action by joint
    action, with a target network that differs from the online one."""
    learner = make_learner(cfg(algo=algo, batch_size=2), SPEC)
    for _ in range(2):
        for t in range(7):
            info = infos_at(t)
            for a, m in figure_masks(t).items():
                info[a]["action_mask"] = m
            learner.record(obs_at(t), {a: ACT[t][i] for i, a in enumerate(SPEC.agents)},
                           REW[t], obs_at(t + 1), t == 6, False, info)
        learner.end_episode()
    perturb(learner.target_net)
    b = learner.squeeze(whole_episode(learner))
    table = joint_table((6, 6))
    closing = [t for t in range(7) if any(DONE[t]) or t == 6]
    assert b["valid"][0].sum() == len(closing) == 5
    for k, t in enumerate(closing):
        masks = figure_masks(t)
        for j, (ma, mb) in enumerate(table):
            ok = []
            for i, (m, agent) in enumerate(((ma, "a"), (mb, "b"))):
                if DONE[t][i] or algo == "cen-ddrqn-uncond" and t < 6:
                    ok.append(bool(masks[agent][m]) if DONE[t][i] else True)
                else:
                    ok.append(m == ACT[t][i])     # running: held to its macro-action
            assert bool(b["allowed_next"][0, k, j]) == all(ok), (t, ma, mb)
    closed = b["allowed_next"][0, :4]
    assert 0 < closed.sum() < closed.numel()            # restricted, not all or nothing
    with torch.no_grad():
        q, _ = learner.net(b["x"])
        qt, _ = learner.target_net(b["x"])
    tb = learner.replay.sample(2, 0)                    # the same episode twice
    bs = learner.squeeze(tb)
    ys, qs = reference_targets(q[:1], qt[:1], bs["act"][:1], bs["ret"][:1], bs["tau"][:1],
                               bs["boot"][:1], bs["allowed_next"][:1], 0.9)
    want = np.mean([(ys[i] - qs[i]) ** 2 for i in ys if bs["valid"][:1][i]])
    out = learner.train_step(hysteresis=1.0)
    assert out["loss"] == pytest.approx(want, rel=1e-5)
    ys_swapped, _ = reference_targets(qt[:1], q[:1], bs["act"][:1], bs["ret"][:1], bs["tau"][:1],
                                      bs["boot"][:1], bs["allowed_next"][:1], 0.9)
    assert any(abs(ys_swapped[i] - ys[i]) > 1e-3 for i in ys if bs["valid"][:1][i])


def test_sync_target_copies_the_weights_and_keeps_them_apart():
    for algo in ("dec-hddrqn", "cen-ddrqn"):
        learner = make_learner(cfg(algo=algo, lr=1e-2), SPEC)
        record_figure(learner, episodes=2)
        online, target = ((learner.nets, learner.targets) if algo == "dec-hddrqn"
                          else (learner.net, learner.target_net))
        before = {k: v.clone() for k, v in target.state_dict().items()}
        for _ in range(3):
            learner.train_step(0.5)
        assert all(torch.equal(before[k], v) for k, v in target.state_dict().items())
        assert not all(torch.equal(before[k], v) for k, v in online.state_dict().items())
        learner.sync_target()
        assert all(torch.equal(online.state_dict()[k], v) for k, v in target.state_dict().items())
        synced = {k: v.clone() for k, v in target.state_dict().items()}
        learner.train_step(0.5)                           # a copy, not the same tensors
        assert all(torch.equal(synced[k], v) for k, v in target.state_dict().items())
        assert not all(torch.equal(synced[k], v) for k, v in online.state_dict().items())


def test_cen_squeeze_and_conditional_vs_unconditional_targets():
    cond = make_learner(cfg(algo="cen-ddrqn"), SPEC)
    uncond = make_learner(cfg(algo="cen-ddrqn-uncond"), SPEC)
    for L in (cond, uncond):
        record_figure(L)
    tb = whole_episode(cond)
    bc, bu = cond.squeeze_joint(tb), uncond.squeeze_joint(tb)
    table = joint_table((6, 6))
    assert bc["act"][0].tolist() == joint_index(
        np.array([[M1, M4], [M1, M5], [M2, M5], [M2, M6], [M3, M6]]), (6, 6)).tolist()
    assert bc["ret"][0].tolist() == pytest.approx([1 + 0.9 * 2, 4.0, 8.0, 16.0, 32 + 0.9 * 64])
    assert bc["tau"][0].tolist() == [2.0, 1.0, 1.0, 1.0, 2.0]
    assert bc["boot"][0].tolist() == [1.0, 1.0, 1.0, 1.0, 0.0]
    # after tick 1 agent a keeps running m1: eq. 6 allows only joint actions <m1, *>
    allowed = bc["allowed_next"][0, 0].numpy()
    assert set(np.flatnonzero(allowed)) == set(np.flatnonzero(table[:, 0] == M1))
    # after tick 2 agent b keeps m5
    assert set(np.flatnonzero(bc["allowed_next"][0, 1].numpy())) == \
        set(np.flatnonzero(table[:, 1] == M5))
    assert bu["allowed_next"][0, :4].all()        # eq. 5: every joint action
    # a constructed case: the unrestricted best next joint action <m2, m5> changes the
    # running agent's macro-action; the conditional one is the best <m1, *> = <m1, m6>
    K = bc["act"].shape[1]
    q = torch.zeros(1, K + 1, 36)
    q[0, 1, joint_index(np.array([M2, M5]), (6, 6))] = 10.0
    q[0, 1, joint_index(np.array([M1, M6]), (6, 6))] = 5.0
    qt = torch.arange(36.0).repeat(1, K + 1, 1)
    yc = _targets(q, qt, bc, 0.9)
    yu = _targets(q, qt, bu, 0.9)
    assert yc[0] == pytest.approx(2.8 + 0.9**2 * joint_index(np.array([M1, M6]), (6, 6)))
    assert yu[0] == pytest.approx(2.8 + 0.9**2 * joint_index(np.array([M2, M5]), (6, 6)))


def _targets(q, qt, b, gamma):
    per, _ = one_pass_loss(q, qt, b["act"], b["ret"], b["tau"], b["boot"],
                                    b["allowed_next"], b["valid"], gamma, 1.0)
    # loss = (y - 0)^2 with q zero at the taken actions -> y = sqrt(loss) for y >= 0
    return per[0].sqrt().tolist()


def test_truncation_holds_a_running_macro_action_in_the_bootstrap():
    learner = make_learner(cfg(algo="dec-hddrqn"), SPEC)
    for t in range(3):  # truncated after tick 2, agent b's m5 still running
        info = infos_at(t)
        if t == 2:
            info["a"]["mac_done"], info["b"]["mac_done"] = True, False
        learner.record(obs_at(t), {a: ACT[t][i] for i, a in enumerate(SPEC.agents)},
                       REW[t], obs_at(t + 1), False, t == 2, info)
    learner.end_episode()
    sq = learner.squeeze_agents(whole_episode(learner))
    assert sq.pop("h0") is None                  # whole episodes start from the zero state
    b = {k: v[1] for k, v in sq.items()}         # agent b
    assert b["valid"][0].tolist() == [True, True]
    assert b["ret"][0].tolist() == pytest.approx([1.0 + 0.9 * 2.0, 4.0])
    assert b["tau"][0].tolist() == [2, 1]
    assert b["boot"][0].tolist() == [1.0, 1.0]
    assert torch.nonzero(b["allowed_next"][0, 1]).flatten().tolist() == [M5]
    assert b["allowed_next"][0, 0].all()
    a = {k: v[0] for k, v in sq.items()}         # agent a
    assert a["valid"][0].tolist() == [True, False]          # m1 closed at tick 2 only
    assert a["ret"][0, 0].item() == pytest.approx(1 + 0.9 * 2 + 0.81 * 4)
    assert a["allowed_next"][0, 0].all()                    # a finished: chooses freely


@pytest.mark.parametrize("algo", ["dec-hddrqn", "cen-ddrqn"])
def test_truncation_as_the_task_end_does_not_bootstrap(algo):
    """``bootstrap_truncation=False`` (finite-horizon tasks, gamma 1): the horizon's last
    tick is stored like a termination, so only its target loses the bootstrap."""
    boots = {}
    for flag in (True, False):
        learner = make_learner(cfg(algo=algo, bootstrap_truncation=flag), SPEC)
        for t in range(3):
            learner.record(obs_at(t), {a: ACT[t][i] for i, a in enumerate(SPEC.agents)},
                           REW[t], obs_at(t + 1), False, t == 2, infos_at(t))
        learner.end_episode()
        tb = whole_episode(learner)
        sq = learner.squeeze_agents(tb) if algo == "dec-hddrqn" else learner.squeeze_joint(tb)
        boot, valid = sq["boot"], sq["valid"]
        rows = boot[:, 0] if algo == "dec-hddrqn" else boot[0:1]
        oks = valid[:, 0] if algo == "dec-hddrqn" else valid[0:1]
        boots[flag] = [r[m].tolist() for r, m in zip(rows, oks)]
    assert boots[True] and all(r and r[-1] == 1.0 for r in boots[True])
    for with_boot, without in zip(boots[True], boots[False]):
        assert without[-1] == 0.0                  # the horizon's tick: reward alone
        assert without[:-1] == with_boot[:-1]      # earlier macro-actions unchanged


# ------------------------------------------------------------ conditional argmax
def test_vectorised_conditional_argmax_equals_brute_force():
    rng = np.random.default_rng(0)
    n_actions = (3, 4, 2)
    table = joint_table(n_actions)
    M = 200
    q = rng.normal(size=(M, len(table)))
    fixed = np.stack([np.where(rng.random(M) < 0.5, -1, rng.integers(n, size=M))
                      for n in n_actions], 1)
    got = conditional_argmax(torch.from_numpy(q), torch.from_numpy(fixed),
                             torch.from_numpy(table)).numpy()
    masks = [np.ones((M, n), bool) for n in n_actions]
    got2 = np.where(conditional_allowed(fixed, masks, table), q, -np.inf).argmax(1)
    for m in range(M):
        best, best_j = -np.inf, None
        for comps in itertools.product(*(range(n) for n in n_actions)):
            if any(f >= 0 and c != f for c, f in zip(comps, fixed[m])):
                continue
            j = int(joint_index(np.array(comps), n_actions))
            if q[m, j] > best:
                best, best_j = q[m, j], j
        assert got[m] == best_j and got2[m] == best_j


# ----------------------------------------------------------------- networks
@pytest.mark.parametrize("steps", [6, FUSED_MIN_STEPS + 2])   # step loop / fused kernel
@pytest.mark.parametrize("rnn_type", ["lstm", "gru"])
def test_agent_qnets_equal_independent_torch_networks(rnn_type, steps):
    torch.manual_seed(0)
    group = AgentQNets([3, 2], [4, 5], mlp_sizes=(6, 7), rnn_hidden=5, rnn_type=rnn_type,
                       head_size=4)
    nets = [RecurrentQNet(d, n, mlp_sizes=(6, 7), rnn_hidden=5, rnn_type=rnn_type, head_size=4)
            for d, n in ((3, 4), (2, 5))]
    H = 5
    # ours: gate columns (i, f, o, g); torch's LSTM rows (i, f, g, o); GRU (r, z, n) both
    order = (torch.cat([torch.arange(0, 2 * H), torch.arange(3 * H, 4 * H),
                        torch.arange(2 * H, 3 * H)]) if rnn_type == "lstm" else
             torch.arange(3 * H))
    with torch.no_grad():
        for g, net in enumerate(nets):
            lin = [m for m in net.encoder if isinstance(m, torch.nn.Linear)]
            for k, m in enumerate(lin):
                m.weight.copy_(group.enc_w[k][g, :m.in_features].T)
                m.bias.copy_(group.enc_b[k][g, 0])
            net.rnn.weight_ih_l0.copy_(group.w_ih[g].T[order])
            net.rnn.bias_ih_l0.copy_(group.b_ih[g, 0][order])
            net.rnn.weight_hh_l0.copy_(group.w_hh[g].T[order])
            net.rnn.bias_hh_l0.copy_(group.b_hh[g, 0][order])
            net.head[0].weight.copy_(group.head_w[g].T)
            net.head[0].bias.copy_(group.head_b[g, 0])
            net.head[2].weight.copy_(group.out_w[g, :, :net.n_actions].T)
            net.head[2].bias.copy_(group.out_b[g, 0, :net.n_actions])
    x = torch.randn(2, 4, steps, 3)
    x[1, ..., 2] = 0.0  # agent 1 has 2 inputs: the padding column is zero
    q, state = group(x)
    for g, net in enumerate(nets):
        ref, ref_state = net(x[g, ..., :net.in_dim])
        torch.testing.assert_close(q[g, ..., :net.n_actions], ref, rtol=1e-5, atol=1e-6)
        for s, r in zip(state if rnn_type == "lstm" else [state],
                        ref_state if rnn_type == "lstm" else [ref_state]):
            torch.testing.assert_close(s[g], r[0], rtol=1e-5, atol=1e-6)
        one, _ = group(x[g:g + 1], agent=g)
        torch.testing.assert_close(one[0], q[g], rtol=1e-5, atol=1e-6)
    # carrying the state across two calls equals one call over the whole sequence
    q1, s1 = group(x[:, :, :3])
    q2, _ = group(x[:, :, 3:], s1)
    torch.testing.assert_close(torch.cat([q1, q2], 2), q, rtol=1e-5, atol=1e-6)
    # independence: agent 0's output has no gradient on agent 1's weights
    q[0].sum().backward()
    assert group.w_hh.grad[1].abs().max() == 0 and group.w_hh.grad[0].abs().max() > 0


# ------------------------------------------------------------------- acting
def test_dec_recurrent_state_advances_only_at_decision_points():
    learner = make_learner(cfg(algo="dec-hddrqn"), SPEC)
    learner.reset_episode()
    learner.act(obs_at(0), infos_at(-1), 0.0)
    h_b = [t.clone() for t in learner.hidden[1]]
    out = learner.act(obs_at(1), infos_at(0), 0.0)        # after tick 0 nobody is done
    assert out == {"a": M1, "b": M4}                       # running agents send cur_mac
    assert all(torch.equal(a, b) for a, b in zip(learner.hidden[1], h_b))
    learner.act(obs_at(2), infos_at(1), 0.0)               # b decides, a keeps running
    assert not all(torch.equal(a, b) for a, b in zip(learner.hidden[1], h_b))
    # the acting recurrent state equals one pass over the squeezed sequence of b
    x = torch.tensor([[[[11.0], [12.0]]]])
    _, h = learner.nets(x, None, agent=1)
    assert all(torch.allclose(a, b) for a, b in zip(learner.hidden[1], h))


def test_cen_act_keeps_running_agents_and_restricts_the_argmax():
    learner = make_learner(cfg(algo="cen-ddrqn"), SPEC)
    learner.reset_episode()
    learner.act(obs_at(0), infos_at(-1), 0.0)
    h0 = [t.clone() for t in learner.hidden]
    assert learner.act(obs_at(1), infos_at(0), 0.0) == {"a": M1, "b": M4}
    assert all(torch.equal(a, b) for a, b in zip(learner.hidden, h0))   # nobody decided
    x = torch.from_numpy(np.concatenate([obs_at(2)[a] for a in SPEC.agents])).view(1, 1, -1)
    q, _ = learner.net(x, tuple(h0))
    q = q.view(6, 6)                                   # [m_a, m_b]
    for _ in range(5):                                 # greedy: b's best given a keeps m1
        learner.hidden = tuple(t.clone() for t in h0)
        out = learner.act(obs_at(2), infos_at(1), 0.0)
        assert out == {"a": M1, "b": int(q[M1].argmax())}
    learner.hidden = tuple(t.clone() for t in h0)
    explored = {learner.act(obs_at(2), infos_at(1), 1.0)["a"] for _ in range(20)}
    assert explored == {M1}                            # even exploring, a keeps m1


def test_action_masks_are_respected_when_acting():
    learner = make_learner(cfg(algo="cen-ddrqn"), SPEC)
    infos = infos_at(-1)
    infos["a"]["action_mask"] = np.array([0, 0, 1, 0, 0, 0], np.int8)
    for eps in (0.0, 1.0):
        for _ in range(10):
            learner.reset_episode()
            assert learner.act(obs_at(0), infos, eps)["a"] == 2
    dec = make_learner(cfg(algo="dec-hddrqn"), SPEC)
    for _ in range(10):
        dec.reset_episode()
        assert dec.act(obs_at(0), infos, 1.0)["a"] == 2


# --------------------------------------------------------------- state dicts
@pytest.mark.parametrize("algo", ["dec-hddrqn", "cen-ddrqn"])
def test_state_dict_round_trip_is_exact(algo):
    a = make_learner(cfg(algo=algo, seed=5), SPEC)
    record_figure(a, episodes=3)
    for _ in range(3):
        a.train_step(0.5)
    a.sync_target()
    a.train_step(0.5)
    a.reset_episode()
    a.act(obs_at(0), infos_at(-1), 0.5)
    buf = io.BytesIO()
    torch.save(a.state_dict(), buf)
    buf.seek(0)
    b = make_learner(cfg(algo=algo, seed=6), SPEC)
    b.load_state_dict(torch.load(buf, weights_only=True))
    for _ in range(3):
        oa, ob = a.train_step(0.5), b.train_step(0.5)
        assert oa == ob
        assert a.act(obs_at(2), infos_at(1), 0.5) == b.act(obs_at(2), infos_at(1), 0.5)
    sa, sb = a.state_dict()["nets"], b.state_dict()["nets"]
    key = "nets" if algo == "dec-hddrqn" else "net"
    for k in sa[key]:
        assert torch.equal(sa[key][k], sb[key][k])
    with pytest.raises(ValueError, match="cannot load"):
        make_learner(cfg(algo="cen-ddrqn-uncond"), SPEC).load_state_dict(a.state_dict())


def test_same_seed_same_learning():
    outs = []
    for _ in range(2):
        learner = make_learner(cfg(algo="dec-hddrqn", seed=3, trace_len=3), SPEC)
        record_figure(learner, episodes=2)
        outs.append([learner.train_step(0.2)["loss"] for _ in range(4)])
    assert outs[0] == outs[1]


# ------------------------------------------------------------------ errors
def test_make_learner_errors_name_the_problem():
    with pytest.raises(ValueError, match="primitive"):
        make_learner(cfg(algo="dec-hdrqn"), SPEC)
    prim = EnvSpec(("a", "b"), (1, 1), (4, 4), 2, "primitive", 10)
    assert make_learner(cfg(algo="dec-hdrqn"), prim).algo == "dec-hdrqn"
    learner = make_learner(cfg(), SPEC)
    with pytest.raises(ValueError, match="cur_mac"):
        learner.record(obs_at(0), {"a": 3, "b": 3}, 0.0, obs_at(1), False, False, infos_at(0))
    assert learner.train_step(0.2) is None                 # nothing stored yet


# --------------------------------------------------------- a run that learns
#: settings that learn abstract Box Pushing 4x4 (the joint big-box push) in a few
#: hundred episodes: the paper's rules (reference hysteresis, horizon as terminal,
#: stored-state traces for Dec, whole episodes for Cen); gamma 0.95 for both. 95% of the
#: optimum (85.37, 4 ticks) is reached only by pushing the big box together: one tick
#: later already gives 81.1 (a small box is worth at most ~10).
LEARN_4X4 = {
    "dec-hddrqn": dict(gamma=0.95, batch_size=32, trace_len=4, train_every=5,
                       hysteresis_start=0.2, hysteresis_end=0.4, bootstrap_truncation=False),
    "cen-ddrqn": dict(gamma=0.95, batch_size=16, trace_len=0, train_every=5,
                      hysteresis_start=1.0, hysteresis_end=1.0),
}


#: the seeds tried in turn until one learns. A single seed is not a portable test: about
#: one run in four of either learner settles on the small boxes within the budget, and
#: which seeds do depends on the CPU's float paths (measured: Cen seed 0 reaches the
#: optimum at episode 780 on one setting and stays at 16.8 under
#: ATEN_CPU_CAPABILITY=default MKL_CBWR=COMPATIBLE; Dec seed 1 the other way round).
#: Five tries leave a learner that works as often as ours failing about once in 1000;
#: a broken learner (none of five) still fails.
LEARN_SEEDS = (0, 1, 2, 3, 4)


@pytest.mark.parametrize("algo", sorted(LEARN_4X4))
def test_learns_abstract_box_pushing_4x4_to_the_optimum(algo):
    from eval.bench.learning import run_until

    torch.set_num_threads(1)
    config = Config(env="BoxPushing-v0", backend="abstract", grid_size=4, algo=algo, seed=0,
                    episodes=1500, eps_decay_episodes=1500, target_update_every=500,
                    replay_capacity=100_000, mlp_sizes=(32, 32), rnn_hidden=64,
                    **LEARN_4X4[algo])
    tried = []
    for seed in LEARN_SEEDS:
        r = run_until(config.replace(seed=seed), target=0.95, max_seconds=240)
        tried.append((seed, r["episodes"], round(r["best_eval"], 2)))
        if r["reached"]:
            break
    # the scripted optimum under the reference dynamics: both robots to the big box (3
    # ticks: move, turn, move), one joint push (4 ticks)
    assert r["optimal"] == pytest.approx(
        -0.1 - 0.1 * 0.95 - 0.1 * 0.95**2 + 99.9 * 0.95**3, abs=1e-6)
    assert r["reached"], (f"{algo} reached 95% of the optimum on none of the seeds "
                          f"{LEARN_SEEDS} ((seed, episodes, best greedy return): {tried})")
    assert r["last_eval"] >= 0.95 * r["optimal"]


def test_gradient_clipping_is_per_agent():
    learner = make_learner(cfg(algo="dec-hddrqn", grad_clip=1.0), SPEC)
    params = list(learner.nets.parameters())
    for k, p in enumerate(params):
        p.grad = torch.zeros_like(p)
        p.grad[0] = 100.0 if k == 0 else 0.0      # agent 0: norm far above the clip
        p.grad[1] = 1e-3                           # agent 1: tiny, must stay unchanged
    before = [p.grad[1].clone() for p in params]
    learner._clip_gradients(1.0)
    norm0 = torch.sqrt(sum(p.grad[0].square().sum() for p in params))
    assert norm0.item() == pytest.approx(1.0, rel=1e-4)
    assert all(torch.equal(p.grad[1], b) for p, b in zip(params, before))


# --------------------------------------------- the learning benchmark's options
def test_learning_benchmark_backend_presets_and_hold(tmp_path):
    import json

    from eval.bench.learning import learning_config, main, run_until

    mj = learning_config("dec-hddrqn", "mujoco", 6, ["seed=4"])
    assert (mj.backend, mj.grid_size, mj.algo, mj.seed) == ("mujoco", 6, "dec-hddrqn", 4)
    ab = learning_config("cen-ddrqn", "abstract", 4, [])
    assert (ab.backend, ab.trace_len, ab.batch_size, ab.trace_state) == (
        "abstract", 15, 128, "stored")                      # the paper's traces, stored state
    whole = learning_config("dec-hddrqn", "abstract", 4, [], traces="whole")
    assert (whole.trace_len, whole.batch_size, whole.bootstrap_truncation) == (0, 16, False)
    assert learning_config("dec-hddrqn", "mujoco", 6, [], traces="zero").trace_state == "zero"
    with pytest.raises(ValueError, match="traces='r2d2'"):
        learning_config("dec-hddrqn", "abstract", 4, [], traces="r2d2")
    # a named preset, then the overrides
    t2 = learning_config("dec-hddrqn", "mujoco", 6, ["seed=2"], "boxpushing6_mujoco_dec_tick2")
    assert (t2.env_options, t2.eps_hold_episodes, t2.hysteresis_end, t2.seed) == (
        {"decision_tick": 2.0}, 3000, 0.05, 2)
    assert learning_config("dec-hddrqn", "abstract", 6, [], "boxpushing_dec").trace_len == 4
    with pytest.raises(ValueError, match="'gpu'"):
        learning_config("dec-hddrqn", "gpu", 6, [])
    with pytest.raises(SystemExit):
        main(["--backend", "gpu"])
    # a target every evaluation meets: reached at the first one (episode 10), then held
    small = ab.replace(eval_every=10, batch_size=2, replay_capacity=2000)
    r = run_until(small, target=-1e9, max_episodes=50, hold_episodes=20, optimal=1.0)
    assert r["reached"] and r["episodes"] == 10
    assert r["hold"]["episodes"] == 30 and r["hold"]["evaluations"] == 2
    assert r["hold"]["held"] == 1.0 and r["hold"]["seconds"] >= r["seconds"]
    out = tmp_path / "l.json"
    main(["--learning-only", "--grid", "4", "--algos", "cen-ddrqn", "--seeds", "1",
          "--episodes", "10", "--target=-1e9", "--set", "batch_size=2", "--json", str(out)])
    rep = json.loads(out.read_text())
    assert "speed" not in rep and rep["learning"]["backend"] == "abstract"
    # --init-from reaches the learner of every run (a missing source is named)
    with pytest.raises(ValueError, match="init_from='.*nope_s0' does not exist"):
        main(["--learning-only", "--grid", "4", "--algos", "cen-ddrqn", "--seeds", "1",
              "--episodes", "10", "--init-from", str(tmp_path / "nope_s{seed}")])
    run = rep["learning"]["cen-ddrqn"]["runs"][0]
    assert run["reached"] and run["episodes"] == 10 and run["seed"] == 0
    # --runs-dir: full Trainer runs (same trajectory as run_until), figures from metrics
    main(["--learning-only", "--grid", "4", "--algos", "cen-ddrqn", "--seeds", "1",
          "--episodes", "20", "--target=-1e9", "--set", "batch_size=2", "--json", str(out),
          "--runs-dir", str(tmp_path / "runs")])
    full = json.loads(out.read_text())["learning"]["cen-ddrqn"]["runs"][0]
    assert (tmp_path / "runs" / "cen-ddrqn_s0" / "metrics.csv").is_file()
    assert full["episodes"] == 10 and full["last_eval"] == run["last_eval"]
    assert full["hold"]["episodes"] == 20 and full["hold"]["evaluations"] == 1
    # --seed-list runs exactly those seeds (e.g. rerunning two of three)
    main(["--learning-only", "--grid", "4", "--algos", "cen-ddrqn", "--seed-list", "2,0",
          "--episodes", "10", "--target=-1e9", "--set", "batch_size=2", "--json", str(out)])
    listed = json.loads(out.read_text())["learning"]
    assert listed["seeds"] == [2, 0]
    assert [r["seed"] for r in listed["cen-ddrqn"]["runs"]] == [2, 0]
    for bad in ("0,0", "-1", "a,b", ""):
        with pytest.raises(SystemExit):
            main(["--learning-only", "--seed-list", bad])
    # a preset of a domain without a grid keeps its layout (--grid is for grid domains)
    wh = learning_config("cen-ddrqn", "mujoco", 6, ["num_envs=2"], "warehouse_mujoco_cen")
    assert (wh.env, wh.grid_size, wh.num_envs) == ("WarehouseToolDelivery-v0", None, 2)


# -------------------------------------------- acting and training see the same Q
def acting_q_values(learner, env, episodes: int, seed: int = 0) -> dict:
    """Run random-policy episodes through ``learner.act``/``record`` and note the
    Q-values the acting network computed at every decision: {(network, tick): Q}, ticks
    counted over all episodes (= replay rows while the replay does not wrap)."""
    from learners.rollout import derive_seed

    agents, dec = env.possible_agents, learner.algo.startswith("dec")
    out, tick = {}, 0
    for e in range(episodes):
        obs, infos = env.reset(seed=derive_seed(seed, 0, e))
        learner.reset_episode()
        done = False
        while not done:
            with torch.no_grad():
                for i, a in enumerate(agents):
                    if dec and infos[a]["mac_done"]:
                        x = torch.zeros(1, 1, 1, learner.nets.in_dim)
                        x[..., :len(obs[a])] = torch.tensor(np.asarray(obs[a], np.float32))
                        q, _ = learner.nets(x, learner.hidden[i], agent=i)
                        out[(i, tick)] = q.view(-1)[:learner.spec.n_actions[i]]
                if not dec and any(infos[a]["mac_done"] for a in agents):
                    x = torch.from_numpy(np.concatenate([obs[a] for a in agents]).astype(
                        np.float32)).view(1, 1, -1)
                    out[(0, tick)] = learner.net(x, learner.hidden)[0].view(-1)
            nxt, rew, terms, truncs, ninfos = env.step(learner.act(obs, infos, 1.0))
            ran = {a: ninfos[a]["cur_mac"] for a in agents}
            learner.record(obs, ran, rew[agents[0]], nxt, terms[agents[0]], truncs[agents[0]],
                           ninfos)
            obs, infos, done = nxt, ninfos, terms[agents[0]] or truncs[agents[0]]
            tick += 1
        learner.end_episode()
    return out


def training_vs_acting(learner, acting: dict) -> tuple[float, int]:
    """Largest |Q_train - Q_act| over every valid step of a sampled batch (the taken
    step and the next-state step), and how many steps were compared."""
    b = learner.batch()
    q = learner.q_values(b)[0].detach()
    dec = learner.algo.startswith("dec")
    b.pop("h0")
    if not dec:                                          # one network: a leading axis of 1
        q, b = q[None], {k: v[None] for k, v in b.items()}
    worst, n = 0.0, 0
    decisions = {}
    for g, t in acting:
        decisions.setdefault(g, []).append(t)
    for g, row, k in zip(*np.nonzero(b["valid"].numpy())):
        r = int(b["row"][g, row, k])
        d = max(t for t in decisions[g] if t <= r)      # the decision that chose it
        nA = acting[(g, d)].numel()
        worst = max(worst, float((q[g, row, k, :nA] - acting[(g, d)]).abs().max()))
        n += 1
        if (g, r + 1) in acting and bool(b["boot"][g, row, k]) and \
                learner.replay.owner[r + 1] == learner.replay.owner[r]:
            worst = max(worst, float((q[g, row, k + 1, :nA] - acting[(g, r + 1)]).abs().max()))
            n += 1
    return worst, n


@pytest.mark.parametrize("algo", ["dec-hddrqn", "cen-ddrqn"])
def test_training_computes_the_acting_q_values_with_stored_states(algo):
    """Traces of 3 ticks (episodes run up to 30): under the stored-state rule (and with
    whole episodes) the Q-values the training pass computes for a decision equal those
    the acting network computed for it, and under the memoryless rule; the reference's
    zero state does not."""
    import macmujoco

    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=4, horizon=30)
    spec = EnvSpec.from_env(env)
    results = {}
    for rule, trace_len in (("stored", 3), ("zero", 3), ("stored", 0), ("memoryless", 3),
                            ("memoryless", 0)):
        learner = make_learner(cfg(algo=algo, trace_len=trace_len, trace_state=rule,
                                   batch_size=64, replay_capacity=5000, rnn_hidden=16,
                                   mlp_sizes=(16,), head_size=16), spec)
        acting = acting_q_values(learner, env, episodes=6)
        assert learner.replay.n_ticks < 5000
        results[(rule, trace_len)] = training_vs_acting(learner, acting)
    for key, (_, n) in results.items():
        assert n > 64, key
    assert results[("stored", 3)][0] < 1e-5
    assert results[("stored", 0)][0] < 1e-5
    assert results[("memoryless", 3)][0] < 1e-5
    assert results[("memoryless", 0)][0] < 1e-5
    assert results[("zero", 3)][0] > 1e-3               # trained on states acting never has


def test_burn_in_only_advances_the_state():
    """burn_in K: the first K squeezed steps run from the stored state without loss and
    without gradient; the Q-values after them equal those of the full pass."""
    import macmujoco

    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=4, horizon=30)
    spec = EnvSpec.from_env(env)
    for algo in ("dec-hddrqn", "cen-ddrqn"):
        full = make_learner(cfg(algo=algo, trace_len=8, batch_size=16, replay_capacity=5000), spec)
        burn = make_learner(cfg(algo=algo, trace_len=8, batch_size=16, replay_capacity=5000,
                                burn_in=2), spec)
        acting_q_values(full, env, episodes=3)
        acting_q_values(burn, env, episodes=3)
        bf, bb = full.batch(), burn.batch()
        assert torch.equal(bf["x"][..., :bb["x"].shape[-2], :], bb["x"][..., :bf["x"].shape[-2], :])
        qf, _ = full.q_values(bf)
        qb, _ = burn.q_values(bb)
        steps = min(qf.shape[-2], qb.shape[-2] + 2)
        torch.testing.assert_close(qb[..., :steps - 2, :], qf[..., 2:steps, :], rtol=1e-5, atol=1e-6)
        loss, stats = burn.batch_loss(bb, 0.5)
        valid = bb["valid"][..., 2:]
        assert stats["samples"] == float(valid.sum()) < float(bb["valid"].sum())
        loss.backward()
        net = burn.nets if algo == "dec-hddrqn" else burn.net
        assert all(p.grad is not None for p in net.parameters())


@pytest.mark.parametrize("algo", ["dec-hddrqn", "cen-ddrqn"])
def test_reference_rule_explores_memoryless_and_evaluates_with_memory(algo):
    """trace_state "reference": an exploring act (epsilon > 0) is the memoryless rule's
    act (the same weights, the same draws: the same actions and no state carried), a
    greedy act is the carried-state act of the "zero" rule; and the two greedy
    policies differ somewhere, so the check can fail."""
    import macmujoco

    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=4, horizon=30)
    spec = EnvSpec.from_env(env)
    kw = dict(algo=algo, trace_len=3, batch_size=8, replay_capacity=500, rnn_hidden=16,
              mlp_sizes=(16,), head_size=16)
    ref, ml, zero = (make_learner(cfg(trace_state=r, **kw), spec)
                     for r in ("reference", "memoryless", "zero"))
    net = ref.net if algo == "cen-ddrqn" else ref.nets
    with torch.no_grad():           # larger weights: a history that changes the argmax
        for p in net.parameters():
            p.mul_(4.0)
    for other in (ml, zero):        # the same weights in all three
        other.load_state_dict(ref.state_dict())

    def episode(a, b, epsilon: float, seed: int) -> tuple[bool, bool]:
        """Run ``a`` and ``b`` side by side (same observations, ``a``'s actions); whether
        they always agreed, and whether ``a`` ever carried a recurrent state."""
        ra, rb = np.random.default_rng(seed), np.random.default_rng(seed)
        obs, infos = env.reset(seed=seed)
        a.reset_episode()
        b.reset_episode()
        same, carried = True, False
        for _ in range(30):
            acts = a.act(obs, infos, epsilon, rng=ra)
            same &= acts == b.act(obs, infos, epsilon, rng=rb)
            hidden = a.hidden if algo == "cen-ddrqn" else next(
                (h for h in a.hidden if h is not None), None)
            carried |= hidden is not None
            obs, _, terms, truncs, infos = env.step(acts)
            if any(terms.values()) or any(truncs.values()):
                break
        return same, carried

    for seed in range(4):
        assert episode(ref, ml, 0.3, seed) == (True, False)    # exploring: memoryless
        assert episode(ref, zero, 0.0, seed) == (True, True)   # greedy: state carried
    assert not all(episode(ref, ml, 0.0, s)[0] for s in range(20))
