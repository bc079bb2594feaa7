"""Naive Mac-IACC: independent actors with one shared centralised critic (NeurIPS 2022).

The critic ``V(h)`` reads the *joint* history (all agents' macro-observations,
concatenated) and is trained exactly as Mac-CAC's (:mod:`learners.mac_cac`), squeezed to
the *joint* macro-steps (a joint step ends whenever any agent's macro-action ends):

    G_j = r^c_j + gamma^{tau_j} V^-(h_{j+1}) (1 - done_j),    critic: mean_j (G_j - V(h_j))^2

with the joint macro reward ``r^c_j`` over joint step j. Each actor ``pi_i(m | h_i)`` is
squeezed to agent i's own macro-actions; the *naive* part is its advantage: for i's step
k, which ends at tick ``t_k``, it takes the advantage of the joint step that ends at that
same tick,

    A_{i,k} = G_{j(t_k)} - V(h_{j(t_k)}),

and that joint step starts at the last joint decision before ``t_k`` (whichever agent
decided there), not at i's own start ``P_i[k]``: the reward and the history the
advantage is measured over can be a fraction of i's macro-action. Mac-IAICC
(:mod:`learners.mac_iaicc`) is the fix.

Naive Mac-IASC (:class:`MacNaiveIASC`, the authors' state-critic variant): the same, with
one shared feed-forward critic ``V(s)`` of the global state at the joint decisions.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from learners.actor_critic import ActorCriticLearner, OnPolicyEpisode, StateMLPs


def joint_step_of_ending(own_points: np.ndarray, joint_points: np.ndarray) -> np.ndarray:
    """For every own step k (ending at tick ``own_points[k+1] - 1``), the index j of the
    joint step that ends at that tick (every own ending is a joint ending)."""
    j = np.searchsorted(joint_points, own_points[1:]) - 1
    if len(j) and not np.array_equal(joint_points[j + 1], own_points[1:]):
        raise ValueError(f"own decision points {own_points.tolist()} are not all joint "
                         f"decision points {joint_points.tolist()}")
    return j


class MacNaiveIACC(ActorCriticLearner):
    """Independent actors, one shared joint-history critic, joint-step advantages."""

    algo = "mac-naive-iacc"

    def _build_nets(self) -> None:
        self.actor = self.agent_actors()
        self.critic = self.joint_value_net()
        self.critic_target = copy.deepcopy(self.critic)

    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """Actors: every agent's own sequences; critic: the joint sequences; ``joint_of``
        [G, B, L] maps each own step to the joint step ending with it."""
        b = self.own_sequences(episodes)
        jt = self.joint_sequences(episodes)
        b["joint"] = jt
        b["targets"] = [jt["targets"]]
        b["critic_valid"] = jt["valid"][None]
        G, B, L = b["valid"].shape
        idx = np.zeros((G, B, L), np.int64)
        for g in range(G):
            for e in range(B):
                j = joint_step_of_ending(b["points"][g][e], jt["points"][e])
                idx[g, e, :len(j)] = j
        b["joint_of"] = torch.from_numpy(idx).to(self.device)
        return b

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        """``V`` [1, B, L+1] of ``net`` at every joint decision point."""
        return net(b["joint"]["x"])[0][..., 0][None]

    def values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic, b)[:, :, :-1]

    def next_values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic_target, b)[:, :, 1:]

    def joint_advantages(self, b: dict[str, Any]) -> torch.Tensor:
        """``G_j - V(h_j)`` [B, Lj] of every joint step (the updated critic)."""
        return (b["G"] - self.values(b))[0]

    def advantages(self, b: dict[str, Any]) -> torch.Tensor:
        """Agent i's step k gets the advantage of the joint step ending with it."""
        A = self.joint_advantages(b)                                    # [B, Lj]
        G = b["joint_of"].shape[0]
        return torch.gather(A.unsqueeze(0).expand(G, -1, -1), 2, b["joint_of"])

    def actor_logp(self, b: dict[str, Any]) -> torch.Tensor:
        return self.own_logp(b)


class MacNaiveIASC(MacNaiveIACC):
    """Naive Mac-IACC with one shared feed-forward state critic ``V(s)`` at the joint
    decision points."""

    algo = "mac-naive-iasc"
    needs_state = True

    def _build_nets(self) -> None:
        self.actor = self.agent_actors()
        self.critic = StateMLPs(1, self.spec.state_dim, tuple(self.cfg.mlp_sizes),
                                int(self.cfg.head_size)).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)

    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        b = super().prepare(episodes)
        L1 = b["joint"]["x"].shape[1]
        s = np.zeros((1, len(episodes), L1, self.spec.state_dim), np.float32)
        for e, (ep, p) in enumerate(zip(episodes, b["joint"]["points"])):
            s[0, e, :len(p)] = ep.states[p]
        b["s"] = torch.from_numpy(s).to(self.device)
        return b

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        return net(b["s"])[..., 0]
