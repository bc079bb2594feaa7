"""Mac-CAC: one centralised macro-action actor-critic (NeurIPS 2022; ACTOR_CRITIC.md).

One recurrent joint policy ``pi(m | h)`` over the product of the agents' macro-action
sets (``J = prod_i |M_i|`` outputs; joint index as in :mod:`learners.cen_ddrqn`, agent 0
most significant) and one recurrent critic ``V(h)``, both on the joint history (all
agents' macro-observations, concatenated) and squeezed to the joint macro-steps (a joint
step ends whenever any agent's macro-action ends). For joint step j (started at joint
decision point ``P[j]``, ``tau_j`` ticks, joint macro reward ``r^c_j``):

    G_j = r^c_j + gamma^{tau_j} V^-(h_{j+1}) (1 - done_j)          (n-step: n_step_returns)
    critic:  mean_j (G_j - V(h_j))^2
    A_j   =  G_j - V(h_j)                                          (updated critic)
    actor:  -sum_j gamma^{t_j} log pi_eps(m_j | h_j) A_j / N

``m_j`` the joint macro-action running at the step's start. Acting samples a new joint
action whenever any agent is ready, with the logits *masked* so that the agents still
running keep their macro-action (and the ready ones pick among their allowed ones); the
loss uses the *unmasked* log-probability (the availability masks only: the running
agents' restriction is not applied), as the authors' code does.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from learners.actor_critic import (
    MAX_JOINT_ACTIONS,
    ActorCriticLearner,
    OnPolicyEpisode,
    mixed_log_probs,
)
from learners.base import EnvSpec, action_mask
from learners.cen_ddrqn import conditional_allowed, joint_allowed, joint_index, joint_table
from learners.networks import RecurrentQNet


def joint_action_count(n_actions: tuple[int, ...] | list[int]) -> int:
    """``prod_i |M_i|``: the joint macro-actions a centralised policy ranges over."""
    return int(np.prod([int(n) for n in n_actions], dtype=object))


class MacCAC(ActorCriticLearner):
    """A centralised joint actor and critic over the joint macro-action history."""

    algo = "mac-cac"

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:
        J = joint_action_count(spec.n_actions)
        if J > MAX_JOINT_ACTIONS:
            params = J * (int(cfg.head_size) + 1)
            raise ValueError(
                f"algo='mac-cac' needs a joint policy over prod{list(spec.n_actions)} = {J} "
                f"joint macro-actions (an output layer of about {params:,} weights and a "
                f"softmax over {J} entries at every decision); more than the "
                f"{MAX_JOINT_ACTIONS} allowed: use a decentralised actor (mac-iaicc, "
                "mac-naive-iacc, mac-iac)")
        self.table = joint_table(spec.n_actions)
        self.n_joint = J
        super().__init__(cfg, spec)

    def _build_nets(self) -> None:
        self.actor = RecurrentQNet(sum(self.spec.obs_dims), self.n_joint,
                                   **self.rnn_kwargs()).to(self.device)
        self.critic = self.joint_value_net()
        self.critic_target = copy.deepcopy(self.critic)
        self._table_t = torch.from_numpy(self.table).to(self.device)

    def _n_recurrent(self) -> int:
        return 1

    # ------------------------------------------------------------------ acting
    def acting_allowed(self, infos: dict[str, dict]) -> np.ndarray:
        """The joint mask [J] of a decision: running agents keep their macro-action,
        ready agents choose among their allowed ones."""
        agents = self.spec.agents
        fixed = np.array([-1 if infos[a]["mac_done"] else int(infos[a]["cur_mac"])
                          for a in agents])
        masks = [action_mask(infos[a], n) for a, n in zip(agents, self.spec.n_actions)]
        return conditional_allowed(fixed, masks, self.table)

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float,
            rng: np.random.Generator | None = None) -> dict[str, int]:
        """A joint macro-action from ``pi_eps`` whenever any agent is ready (the joint
        recurrent state steps then only); running agents keep theirs."""
        agents = self.spec.agents
        ready = [bool(infos[a]["mac_done"]) for a in agents]
        if not any(ready):
            return {a: int(infos[a]["cur_mac"]) for a in agents}
        x = np.concatenate([np.asarray(obs[a], np.float32).ravel() for a in agents])
        logits, h = self.actor(torch.from_numpy(x).to(self.device).view(1, 1, -1),
                               None if self.force_from_zero else self.hidden[0])
        if not self.force_from_zero:
            self.hidden[0] = h
        j = self._choose(logits.view(-1).cpu(), self.acting_allowed(infos), epsilon, rng)
        comps = self.table[j]
        return {a: int(comps[i]) if ready[i] else int(infos[a]["cur_mac"])
                for i, a in enumerate(agents)}

    # ---------------------------------------------------------------- training
    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """The joint sequences, with ``joint_act`` [1, B, L] (joint index of the step's
        macro-actions) and ``allowed`` [1, B, L, J] (the loss's unmasked availability)."""
        jt = self.joint_sequences(episodes)
        masks = jt["masks"]                                          # [B, L, N, A]
        allowed = joint_allowed([masks[..., i, :n] for i, n in enumerate(self.spec.n_actions)],
                                self._table_t)
        act = jt["act"].cpu().numpy()
        return {**jt, "joint_act": torch.from_numpy(joint_index(act, self.spec.n_actions)
                                                    ).to(self.device)[None],
                "allowed": allowed[None], "targets": [jt["targets"]],
                "valid": jt["valid"][None], "critic_valid": jt["valid"][None],
                "weight": jt["weight"][None], "eps": jt["eps"][None]}

    def critic_values(self, net: torch.nn.Module, b: dict[str, Any]) -> torch.Tensor:
        return net(b["x"])[0][..., 0][None]                           # [1, B, L+1]

    def values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic, b)[:, :, :-1]

    def next_values(self, b: dict[str, Any]) -> torch.Tensor:
        return self.critic_values(self.critic_target, b)[:, :, 1:]

    def joint_logits(self, b: dict[str, Any]) -> torch.Tensor:
        return self.actor(b["x"])[0][:, :-1][None]                    # [1, B, L, J]

    def actor_logp(self, b: dict[str, Any]) -> torch.Tensor:
        """``log pi_eps(m_j | h_j)``, unmasked: over all available joint actions, the
        running agents' components free."""
        lp = mixed_log_probs(self.joint_logits(b), b["allowed"], b["eps"])
        out = lp.gather(-1, b["joint_act"].unsqueeze(-1)).squeeze(-1)
        return out.masked_fill(~b["valid"], 0.0)
