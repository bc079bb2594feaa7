"""Cen-DDRQN with Mac-JERTs and conditional target prediction (paper section 4.2, eq. 3-6).

One recurrent Q-network ``Q_phi(h, m)`` over the concatenated macro-observations of all
agents with one output per *joint* macro-action (``prod(n_actions)``; joint index
``j = ravel_multi_index(m_1, ..., m_N)``, agent 0 most significant) and a target copy
``Q_phi-``. The joint macro-action ends whenever *any* agent's macro-action terminates;
a batch of joint traces is squeezed to those ticks (Mac-JERTs) and eq. 4 is minimised
there, with the joint reward accumulated in between,
``r^c = sum_{t=t_m}^{t_m+tau-1} gamma^(t-t_m) r_t`` (eq. 3), and the target

* eq. 5 (``target="unconditional"``):
  ``y = r^c + gamma^tau Q_phi-(h', argmax_{m'} Q_phi(h', m'))``;
* eq. 6 (``target="conditional"``): the argmax runs only over the joint macro-actions
  in which every agent whose macro-action keeps running (``m^undone``) keeps it.

No bootstrap after termination. Acting uses the conditional restriction for both
variants (the running agents' components are fixed by the world; the argmax is over the
ready agents'), so the two variants differ in the target only, as in the paper's
ablation. The joint recurrent state advances at the ticks where any agent is ready,
which are exactly the steps of the squeezed joint sequence; a training sequence starts
from the state the network held at its first step (zero for whole episodes, the stored
acting state under ``trace_state="stored"``, zero mid-episode only under ``"zero"``
and ``"reference"``, every decision from the zero state, acting too, under
``"memoryless"``;
see :mod:`learners.base`). No hysteresis in any default (the paper's Cen has none).

The restriction is a boolean mask ``[M, J]`` built by broadcasting each agent's allowed
set through a precomputed joint-index table (:func:`joint_allowed`); the restricted
argmax is then one ``masked_fill`` + ``argmax`` over the whole batch.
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
    masked_argmax,
    save_hidden,
    semi_mdp_double_q_loss,
    split_state,
    squeezed_q,
    to_tensors,
    unroll,
)
from learners.networks import RecurrentQNet
from learners.replay import TickBatch, squeeze_positions, squeezed_inputs, take

TARGETS = ("conditional", "unconditional")


def joint_table(n_actions: tuple[int, ...] | list[int]) -> np.ndarray:
    """``[J, N]`` int64: row j holds each agent's component of joint action j."""
    J = int(np.prod(n_actions))
    return np.stack(np.unravel_index(np.arange(J), tuple(n_actions)), axis=1).astype(np.int64)


def joint_index(components: np.ndarray, n_actions: tuple[int, ...] | list[int]) -> np.ndarray:
    """Per-agent components ``[..., N]`` -> joint indices ``[...]``."""
    comps = np.moveaxis(np.asarray(components), -1, 0)
    return np.ravel_multi_index(tuple(comps), tuple(n_actions)).astype(np.int64)


def joint_allowed(per_agent: list[torch.Tensor] | list[np.ndarray],
                  table: torch.Tensor | np.ndarray) -> torch.Tensor | np.ndarray:
    """Joint mask ``[..., J]``: agent i's allowed set ``per_agent[i]`` ``[..., n_i]``
    broadcast through column i of the joint table, AND-ed over agents."""
    out = per_agent[0][..., table[:, 0]]
    for i in range(1, len(per_agent)):
        out = out & per_agent[i][..., table[:, i]]
    return out


def conditional_allowed(fixed: np.ndarray, masks: list[np.ndarray],
                        table: np.ndarray) -> np.ndarray:
    """Eq. 6's restriction as a joint mask ``[..., J]``.

    ``fixed`` [..., N]: each agent's running macro-action (it keeps it), or -1 where the
    agent is free; ``masks[i]`` [..., n_i]: the free agents' allowed actions.
    """
    per_agent = []
    for i, m in enumerate(masks):
        f = fixed[..., i, None]
        keep = np.arange(m.shape[-1]) == f
        per_agent.append(np.where(f >= 0, keep, m))
    return joint_allowed(per_agent, table)


def conditional_argmax(q: torch.Tensor, fixed: torch.Tensor, table: torch.Tensor) -> torch.Tensor:
    """Vectorised eq. 6 argmax: ``q`` [M, J], ``fixed`` [M, N] (-1 = free) -> [M] joint index
    of the best joint action whose fixed components equal ``fixed``."""
    allowed = ((fixed[:, None, :] < 0) | (table[None, :, :] == fixed[:, None, :])).all(-1)
    return masked_argmax(q, allowed)


class CenDDRQN(Learner):
    """Centralised double recurrent Q-learning over joint macro-actions."""

    algo = "cen-ddrqn"

    def __init__(self, cfg: Any, spec: EnvSpec, target: str = "conditional") -> None:
        if target not in TARGETS:
            raise ValueError(f"target={target!r} is not allowed; choose one of {list(TARGETS)}")
        self.target = target
        if target == "unconditional":
            self.algo = "cen-ddrqn-uncond"
        self.table = joint_table(spec.n_actions)
        self.n_joint = len(self.table)
        super().__init__(cfg, spec)
        self.reset_episode()

    def _build(self) -> None:
        self.net = RecurrentQNet(sum(self.spec.obs_dims), self.n_joint,
                                 **self.net_kwargs()).to(self.device)
        self.target_net = copy.deepcopy(self.net).requires_grad_(False)
        self.optimiser = torch.optim.Adam(self.net.parameters(), lr=float(self.cfg.lr), **ADAM_KW)

    # ------------------------------------------------------------------ acting
    def reset_episode(self) -> None:
        self.hidden = None
        self._h_in = np.zeros(self._state_shape(), np.float32)

    def _n_recurrent(self) -> int:
        return 1

    def _acting_state(self) -> np.ndarray:
        return self._h_in.copy()

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float,
            rng: np.random.Generator | None = None) -> dict[str, int]:
        """Epsilon-greedy joint macro-action over the ready agents, the running ones fixed."""
        agents = self.spec.agents
        ready = [bool(infos[a]["mac_done"]) for a in agents]
        running = {a: int(infos[a]["cur_mac"]) for a, r in zip(agents, ready) if not r}
        if not any(ready):  # nobody decides: the joint recurrent state does not advance
            return running
        if self.stores_state:    # the state this joint decision starts from
            self._h_in[0] = join_state(self.hidden, self._h_in.shape[1])
        x = np.concatenate([np.asarray(obs[a], np.float32).ravel() for a in agents])
        from_zero = self._from_zero(epsilon)
        q, hidden = self.net(torch.from_numpy(x).to(self.device).view(1, 1, -1),
                             None if from_zero else self.hidden)
        if not from_zero:
            self.hidden = hidden
        fixed = np.array([-1 if r else int(infos[a]["cur_mac"]) for a, r in zip(agents, ready)])
        masks = [action_mask(infos[a], n) for a, n in zip(agents, self.spec.n_actions)]
        allowed = conditional_allowed(fixed, masks, self.table)
        j = self._explore_or_greedy(q.view(-1).cpu(), allowed, epsilon, rng)
        comps = self.table[j]
        return {a: (int(comps[i]) if ready[i] else running[a]) for i, a in enumerate(agents)}

    # ---------------------------------------------------------------- training
    def squeeze(self, tb: TickBatch) -> dict[str, torch.Tensor]:
        """The squeezed joint sequences (Mac-JERTs): ticks where any agent's macro-action
        closed, moved to the front. Returns ``x`` [B, K+1, sum(obs_dims)] and per kept tick
        ``act`` (joint index), ``ret`` (joint r^c), ``tau``, ``boot``, ``allowed_next``
        [B, K, J] (eq. 6 or eq. 5 restriction), ``valid``, ``row`` (ring rows, numpy),
        and ``h0``, the start state of each sequence (None = zero)."""
        pos, valid = squeeze_positions(tb.closed.any(-1), self.squeeze_steps())
        x = squeezed_inputs(tb.obs, tb.next_obs, pos)
        act = take(tb.act, pos)                       # [B, K, N]
        done = take(tb.done, pos)                     # [B, K, N]
        nmask = take(tb.next_mask, pos)
        masks = [nmask[..., s] for s in self.replay.mask_slices]
        if self.target == "conditional":   # m^undone: agents not done keep their action
            fixed = np.where(done, -1, act)
        else:                               # eq. 5: every agent may switch
            fixed = np.full_like(act, -1)
            masks = [np.where(done[..., i, None], m, True) for i, m in enumerate(masks)]
        allowed = conditional_allowed(fixed, masks, self.table)
        b = to_tensors(self.device, x=x, act=joint_index(act, self.spec.n_actions),
                       ret=take(tb.ret_cen, pos), tau=take(tb.tau_cen, pos),
                       boot=~take(tb.term, pos), allowed_next=allowed, valid=valid)
        b["row"] = take(tb.row, pos)
        h0 = self.start_state(b["row"][:, 0], 1)
        b["h0"] = split_state(h0, self.cfg.rnn_type)
        return b

    #: the former name of :meth:`squeeze`.
    squeeze_joint = squeeze

    def q_values(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """Online and target Q [B, K+1-burn_in, J] of the squeezed batch ``b`` from its
        start states (the first ``burn_in`` steps only advance the state)."""
        q = unroll(self.net, b["x"], b["h0"], self.burn_in, self.memoryless)
        with torch.no_grad():
            q_target = unroll(self.target_net, b["x"], b["h0"], self.burn_in, self.memoryless)
        return q, q_target

    def batch_loss(self, b: dict[str, torch.Tensor], hysteresis: float
                   ) -> tuple[torch.Tensor, dict[str, float]]:
        """Eq. 4 with the target of eq. 5 or 6, the mean over the squeezed samples."""
        k = self.burn_in
        per_sample, stats = semi_mdp_double_q_loss(
            *squeezed_q(self.net, self.target_net, b["x"], b["h0"], k, self.memoryless),
            *(b[n][:, k:] for n in ("act", "ret", "tau", "boot", "allowed_next",
                                                  "valid")),
            self.gamma, hysteresis, self.hysteresis_form)
        loss = per_sample.sum() / b["valid"][:, k:].sum().clamp(min=1)
        return loss, {"loss": float(loss.detach()), **stats}

    def _optimiser(self) -> torch.optim.Optimizer:
        return self.optimiser

    def _clip_gradients(self, max_norm: float) -> None:
        torch.nn.utils.clip_grad_norm_(self.net.parameters(), max_norm)

    def sync_target(self) -> None:
        self.target_net.load_state_dict(self.net.state_dict())

    # ------------------------------------------------------------ checkpoints
    def _online_net(self) -> torch.nn.Module:
        return self.net

    def _nets_state(self) -> dict:
        return {"net": self.net.state_dict(), "target": self.target_net.state_dict(),
                "optimiser": self.optimiser.state_dict(), "hidden": save_hidden(self.hidden)}

    def _load_weights(self, d: dict) -> None:
        self.net.load_state_dict(d["net"])
        self.target_net.load_state_dict(d["target"])

    def _load_nets_state(self, d: dict) -> None:
        self._load_weights(d)
        self.optimiser.load_state_dict(d["optimiser"])
        self.hidden = load_hidden(d["hidden"])
