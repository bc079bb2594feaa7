"""Mac-IAC: independent macro-action actor-critics (NeurIPS 2022; ACTOR_CRITIC.md).

Each agent i has its own recurrent actor ``pi_i(m | h_i)`` and its own recurrent critic
``V_i(h_i)``, both over its own macro-observations; both are squeezed to the ticks where
agent i's *own* macro-action ended (:mod:`learners.actor_critic`). For i's step k (its
macro-action started at decision point ``P_i[k]``, ran ``tau_k`` ticks):

    G_k = r^c_{i,k} + gamma^{tau_k} V_i^-(h_{i,k+1}) (1 - done_k)    (n-step: n_step_returns)
    critic:  mean_k (G_k - V_i(h_{i,k}))^2
    A_k   =  G_k - V_i(h_{i,k})                                       (updated critic)
    actor:  -sum_k gamma^{t_k} log pi_eps,i(m_k | h_{i,k}) A_k / N_i

with ``r^c_{i,k} = sum_{u<tau_k} gamma^u r_{P_i[k]+u}``. Fully decentralised: nothing of
another agent enters agent i's update.

Mac-IAISC (:class:`MacIAISC`, the authors' state-critic variant): the same actors, with a
feed-forward per-agent critic ``V_i(s)`` of the global state at i's own decision points
(its start and its end) on i's own trajectory.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from learners.actor_critic import ActorCriticLearner, OnPolicyEpisode, StateMLPs
from learners.networks import AgentQNets


class MacIAC(ActorCriticLearner):
    """Independent actors, each with its own history critic ``V_i(h_i)``."""

    algo = "mac-iac"

    def _build_nets(self) -> None:
        self.actor = self.agent_actors()
        self.critic = AgentQNets(self.spec.obs_dims, [1] * self.spec.n_agents,
                                 **self.rnn_kwargs(self.critic_hidden())).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)

    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """Every agent's own squeezed sequences (actor and critic alike)."""
        b = self.own_sequences(episodes)
        b["critic_valid"] = b["valid"]
        return b

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        """``V_i`` [G, B, L+1] of ``net`` at every one of agent i's decision points."""
        return net(b["x"])[0][..., 0]

    def values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic, b)[:, :, :-1]

    def next_values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic_target, b)[:, :, 1:]

    def actor_logp(self, b: dict[str, Any]) -> torch.Tensor:
        return self.own_logp(b)


class MacIAISC(MacIAC):
    """Mac-IAC's actors with per-agent feed-forward state critics ``V_i(s)``, evaluated
    at agent i's own decision points."""

    algo = "mac-iaisc"
    needs_state = True

    def _build_nets(self) -> None:
        self.actor = self.agent_actors()
        self.critic = StateMLPs(self.spec.n_agents, self.spec.state_dim,
                                tuple(self.cfg.mlp_sizes), int(self.cfg.head_size)
                                ).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)

    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        b = super().prepare(episodes)
        L1 = b["x"].shape[2]
        s = np.zeros((self.spec.n_agents, len(episodes), L1, self.spec.state_dim), np.float32)
        for g, row in enumerate(b["points"]):
            for e, (ep, p) in enumerate(zip(episodes, row)):
                s[g, e, :len(p)] = ep.states[p]
        b["s"] = torch.from_numpy(s).to(self.device)
        return b

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        return net(b["s"])[..., 0]
