"""Mac-IAICC: independent actors with individual centralised critics (NeurIPS 2022; the
authors' proposal).

Agent i's critic ``V_i(h)`` reads the *joint* history: its recurrent state steps at
every joint decision point (whenever any agent's macro-action ends), so it sees every
joint macro-observation. Its update and agent i's policy gradient follow i's *own*
macro-actions: for i's step k, started at the joint decision point ``P_i[k]`` and ended
at tick ``P_i[k+1] - 1``,

    G_{i,k} = r^c_{i,k} + gamma^{tau_{i,k}} V_i^-(h_{P_i[k+1]}) (1 - done_k)    (n-step likewise)
    critic:   mean_k (G_{i,k} - V_i(h_{P_i[k]}))^2
    A_{i,k} = G_{i,k} - V_i(h_{P_i[k]})                                  (updated critic)
    actor:   -sum_k gamma^{t_k} log pi_eps,i(m_k | h_{i,k}) A_{i,k} / N_i

with ``h_p`` the joint history at joint decision point p and i's own accumulated reward
``r^c_{i,k}`` over its whole macro-action. Against Naive Mac-IACC
(:mod:`learners.mac_naive_iacc`), the advantage spans exactly i's macro-action, from the
joint decision where it started to the one where it ended. A macro-action start with no
matching end (running at the horizon) is dropped.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from learners.actor_critic import ActorCriticLearner, OnPolicyEpisode
from learners.networks import AgentQNets


class MacIAICC(ActorCriticLearner):
    """Independent actors, one joint-history critic per agent, own-macro-action
    advantages."""

    algo = "mac-iaicc"

    def _build_nets(self) -> None:
        N = self.spec.n_agents
        self.actor = self.agent_actors()
        self.critic = AgentQNets([sum(self.spec.obs_dims)] * N, [1] * N,
                                 **self.rnn_kwargs(self.critic_hidden())).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)

    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """Actors and critic targets: every agent's own sequences; critic inputs: the
        joint sequences; ``start_at`` / ``next_at`` [G, B, L] the joint decision indices
        where agent i's step k starts and where the one after it starts."""
        b = self.own_sequences(episodes)
        jt = self.joint_sequences(episodes)
        b["joint"] = jt
        b["critic_valid"] = b["valid"]
        G, B, L = b["valid"].shape
        start, nxt = np.zeros((G, B, L), np.int64), np.zeros((G, B, L), np.int64)
        for g in range(G):
            for e in range(B):
                own, joint = b["points"][g][e], jt["points"][e]
                at = np.searchsorted(joint, own)
                if not np.array_equal(joint[np.minimum(at, len(joint) - 1)], own):
                    raise ValueError(f"agent {g}'s decision points {own.tolist()} are not all "
                                     f"joint decision points {joint.tolist()}")
                start[g, e, :len(own) - 1], nxt[g, e, :len(own) - 1] = at[:-1], at[1:]
        b["start_at"] = torch.from_numpy(start).to(self.device)
        b["next_at"] = torch.from_numpy(nxt).to(self.device)
        return b

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        """``V_i`` [G, B, Lj+1] of ``net`` at every joint decision point, for every i."""
        x = b["joint"]["x"]
        return net(x.unsqueeze(0).expand(self.spec.n_agents, -1, -1, -1))[0][..., 0]

    def values(self, b: dict[str, Any]) -> torch.Tensor:
        return torch.gather(self.critic_values(self.critic, b), 2, b["start_at"])

    def next_values(self, b: dict[str, Any]) -> torch.Tensor:
        return torch.gather(self.critic_values(self.critic_target, b), 2, b["next_at"])

    def actor_logp(self, b: dict[str, Any]) -> torch.Tensor:
        return self.own_logp(b)
