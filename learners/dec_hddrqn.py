"""Dec-HDDRQN with Mac-CERTs (paper section 4.1, eq. 1-2).

Each agent i has its own recurrent Q-network ``Q_{theta_i}(h, m)`` over its own
macro-observations and a target copy ``Q_{theta_i^-}``. A batch is a set of concurrent
traces (the same episodes and ticks for every agent, Mac-CERTs); each agent *squeezes*
it to the ticks where its own macro-action terminated (or the episode ended) and
minimises eq. 2 there only:

    y_i = r^c + gamma^tau * Q_{theta_i^-}(h', argmax_{m'} Q_{theta_i}(h', m'))

with ``r^c = sum_{t=t_m}^{t_m+tau-1} gamma^(t-t_m) r_t`` (eq. 1's accumulated reward,
kept by the replay) and no bootstrap after termination. Hysteretic learning, as the
reference computes it (``hysteresis_form="scaled_td"``): the TD error ``delta = y - Q``
is scaled by the factor h when negative, then squared, ``loss = max(h*delta, delta)^2``,
so negative errors weigh h^2 (``"weighted_loss"``: h).

Recurrent-state rule (acting = training = evaluation): agent i's LSTM state advances
only at its decision points, i.e. the ticks it reads a new macro-observation; the
squeezed training sequence is exactly that sequence of macro-observations, started
from the state the agent held at the first of them: the zero state for whole episodes
(``trace_len=0``), the state stored while acting for shorter traces
(``trace_state="stored"``, optionally with ``burn_in``), or, only where asked for, the
zero state in mid-episode as the reference does (``trace_state="zero"``). Under
``trace_state="memoryless"`` the state does not advance at all: every decision, when
acting and in training, is computed from the zero state (a reactive policy). Under
``trace_state="reference"`` exploring decisions are taken from the zero state (the
reference's rollouts), greedy ones carry the state, and traces start from zero: see
:mod:`learners.base`.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from learners.base import (
    ADAM_KW,
    EnvSpec,
    Learner,
    action_mask,
    join_state,
    load_hidden,
    save_hidden,
    semi_mdp_double_q_loss,
    split_state,
    squeezed_q,
    to_tensors,
    unroll,
)
from learners.networks import AgentQNets, Hidden
from learners.replay import TickBatch, squeeze_positions, squeezed_inputs, take


class DecHDDRQN(Learner):
    """Decentralised hysteretic double recurrent Q-learning over macro-actions."""

    algo = "dec-hddrqn"

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:
        super().__init__(cfg, spec)
        self.reset_episode()

    def _build(self) -> None:
        # one network per agent, held as one batched module (see AgentQNets)
        self.nets = AgentQNets(self.spec.obs_dims, self.spec.n_actions,
                               **self.net_kwargs()).to(self.device)
        self.targets = copy.deepcopy(self.nets).requires_grad_(False)
        self.optimiser = torch.optim.Adam(self.nets.parameters(), lr=float(self.cfg.lr),
                                          **ADAM_KW)

    # ------------------------------------------------------------------ acting
    def reset_episode(self) -> None:
        self.hidden: list[Hidden | None] = [None] * self.spec.n_agents
        self._h_in = np.zeros(self._state_shape(), np.float32)

    def _n_recurrent(self) -> int:
        return self.spec.n_agents

    def _acting_state(self) -> np.ndarray:
        return self._h_in.copy()

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float,
            rng: np.random.Generator | None = None) -> dict[str, int]:
        """Epsilon-greedy macro-actions of the ready agents; the others send ``cur_mac``."""
        out: dict[str, int] = {}
        D = self.nets.in_dim
        from_zero = self._from_zero(epsilon)
        for i, a in enumerate(self.spec.agents):
            info = infos[a]
            if not info["mac_done"]:  # still running: no decision, no recurrent step
                out[a] = int(info["cur_mac"])
                continue
            if self.stores_state:     # the state this decision starts from
                self._h_in[i] = join_state(self.hidden[i], self._h_in.shape[1])
            x = np.zeros(D, np.float32)
            x[:self.spec.obs_dims[i]] = np.asarray(obs[a], np.float32).ravel()
            q, hidden = self.nets(torch.from_numpy(x).to(self.device).view(1, 1, 1, D),
                                  None if from_zero else self.hidden[i], agent=i)
            if not from_zero:
                self.hidden[i] = hidden
            n = self.spec.n_actions[i]
            out[a] = self._explore_or_greedy(q.view(-1)[:n].cpu(), action_mask(info, n),
                                             epsilon, rng)
        return out

    # ---------------------------------------------------------------- training
    def squeeze(self, tb: TickBatch) -> dict[str, torch.Tensor]:
        """Every agent's squeezed sequences (Mac-CERTs), stacked on a leading agent axis.

        Agent g keeps the ticks where its own macro-action closed (terminated, or the
        episode ended), moved to the front of each trace (one squeeze for all agents).
        Returns ``x`` [G, B, K+1, obs_dim], per kept tick [G, B, K] ``act``, ``ret``
        (r^c), ``tau``, ``boot``, ``valid``, ``allowed_next`` [G, B, K, n_actions] and
        ``row`` (ring rows, numpy), and ``h0`` (the start state of each sequence, see
        the module docstring; None = zero). A macro-action closed by a truncation while
        still running keeps itself in the bootstrap (``allowed_next`` = that
        macro-action only). Observation and action axes are zero-padded to the widest
        agent.
        """
        G, (B, L) = self.spec.n_agents, tb.valid.shape
        rp, nets = self.replay, self.nets

        def agent_major(a: np.ndarray) -> np.ndarray:   # [B, L, G, ...] -> [G*B, L, ...]
            return np.moveaxis(a, 2, 0).reshape(G * B, L, *a.shape[3:])

        # kept: the ticks where the agent's macro-action closed (terminated, or the episode
        # ended); under the authors' "drop_unfinished" only those where it terminated
        kept = tb.done if "drop_unfinished" in self.rules else tb.closed
        pos, valid = squeeze_positions(agent_major(kept), self.squeeze_steps())
        obs = agent_major(_split_pad(tb.obs, rp.obs_slices, nets.in_dim))
        next_obs = agent_major(_split_pad(tb.next_obs, rp.obs_slices, nets.in_dim))
        act = take(agent_major(tb.act), pos)
        done = take(agent_major(tb.done), pos)
        masks = take(agent_major(_split_pad(tb.next_mask, rp.mask_slices, nets.n_actions)), pos)
        keep = np.arange(nets.n_actions) == act[..., None]
        K = pos.shape[1]
        rows = np.tile(tb.row, (G, 1))
        out = {"x": squeezed_inputs(obs, next_obs, pos), "act": act,
               "ret": take(agent_major(tb.ret_dec), pos),
               # the authors' "undiscounted_macro_reward": one gamma per macro-action
               "tau": np.ones_like(act) if "undiscounted_macro_reward" in self.rules
               else take(agent_major(tb.tau_dec), pos),
               "boot": ~take(np.repeat(tb.term[None], G, 0).reshape(G * B, L), pos),
               "allowed_next": np.where(done[..., None], masks, keep), "valid": valid}
        out = {k: v.reshape(G, B, K + (k == "x"), *v.shape[2:]) for k, v in out.items()}
        b = to_tensors(self.device, **out)
        b["row"] = take(rows, pos).reshape(G, B, K)
        h0 = self.start_state(b["row"][:, :, 0].reshape(-1), G)
        b["h0"] = split_state(h0, self.nets.rnn_type)
        return b

    #: the former name of :meth:`squeeze`.
    squeeze_agents = squeeze

    def q_values(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """Online and target Q [G, B, K+1-burn_in, A] of the squeezed batch ``b`` from
        its start states (the first ``burn_in`` steps only advance the state)."""
        q = unroll(self.nets, b["x"], b["h0"], self.burn_in, self.memoryless)
        with torch.no_grad():
            q_target = unroll(self.targets, b["x"], b["h0"], self.burn_in, self.memoryless)
        return q, q_target

    def batch_loss(self, b: dict[str, torch.Tensor], hysteresis: float
                   ) -> tuple[torch.Tensor, dict[str, float]]:
        """Eq. 2 for every agent on one concurrent batch: each agent's loss is the mean
        over its own squeezed samples, the total their sum."""
        k = self.burn_in
        per_sample, stats = semi_mdp_double_q_loss(
            *squeezed_q(self.nets, self.targets, b["x"], b["h0"], k, self.memoryless,
                        "next_state_from_zero" in self.rules),
            *(b[n][:, :, k:] for n in ("act", "ret", "tau", "boot",
                                                      "allowed_next", "valid")),
            self.gamma, hysteresis, self.hysteresis_form)
        valid = b["valid"][:, :, k:]
        per_agent = per_sample.sum((1, 2)) / valid.sum((1, 2)).clamp(min=1)
        return per_agent.sum(), {"loss": float(per_agent.detach().mean()), **stats}

    def _optimiser(self) -> torch.optim.Optimizer:
        return self.optimiser

    def _clip_gradients(self, max_norm: float) -> None:
        """Clip each agent's gradient norm on its own (its slice of every stacked weight)."""
        grads = [p.grad for p in self.nets.parameters() if p.grad is not None]
        norms = torch.stack([g.flatten(1).square().sum(1) for g in grads]).sum(0).sqrt()  # [G]
        scale = (max_norm / (norms + 1e-6)).clamp(max=1.0)
        for g in grads:
            g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))

    def sync_target(self) -> None:
        self.targets.load_state_dict(self.nets.state_dict())

    # ------------------------------------------------------------ checkpoints
    def _online_net(self) -> torch.nn.Module:
        return self.nets

    def _nets_state(self) -> dict:
        return {"nets": self.nets.state_dict(), "targets": self.targets.state_dict(),
                "optimiser": self.optimiser.state_dict(),
                "hidden": [save_hidden(h) for h in self.hidden]}

    def _load_weights(self, d: dict) -> None:
        self.nets.load_state_dict(d["nets"])
        self.targets.load_state_dict(d["targets"])

    def _load_nets_state(self, d: dict) -> None:
        self._load_weights(d)
        self.optimiser.load_state_dict(d["optimiser"])
        self.hidden = [load_hidden(h) for h in d["hidden"]]


def _split_pad(a: np.ndarray, slices: list[slice], width: int) -> np.ndarray:
    """Concatenated per-agent columns ``[B, L, sum]`` -> ``[B, L, G, width]`` (zero-padded)."""
    sizes = {sl.stop - sl.start for sl in slices}
    if sizes == {width}:                                  # all agents alike: a reshape
        return a.reshape(*a.shape[:2], len(slices), width)
    out = np.zeros((*a.shape[:2], len(slices), width), a.dtype)
    for g, sl in enumerate(slices):
        out[:, :, g, :sl.stop - sl.start] = a[..., sl]
    return out
