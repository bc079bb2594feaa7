"""The networks of S independent runs evaluated as one stacked module (seed batches).

Each run of a seed batch keeps its own learner (networks, targets, optimiser, replay,
RNGs: :mod:`learners.seed_batch`); only the arithmetic is batched. :class:`StackedNets`
gathers the S learners' online (or target) parameters onto one leading axis and runs
them as one :class:`~learners.networks.AgentQNets` through ``torch.func.functional_call``:

* Dec-HDDRQN / Dec-HDRQN: every learner already holds its N agents' networks stacked
  (``AgentQNets``, ``[N, ...]`` per weight); the batch concatenates them to
  ``[S * N, ...]`` (seed-major: slot ``s * N + i`` is agent i of run s);
* Cen-DDRQN: every learner holds one :class:`~learners.networks.RecurrentQNet`
  (``nn.Linear`` / ``nn.LSTM`` / ``nn.GRU``); its weights are laid out as one
  ``AgentQNets`` slot (transposed, LSTM gate rows (i, f, g, o) -> columns (i, f, o, g)),
  the same function, and stacked to ``[S, ...]``.

The stacking is differentiable: the gradients of a batched loss flow back into each
learner's own parameters, where its own optimiser steps them. Nothing crosses slots:
slot g's outputs and gradients depend only on slot g's weights and inputs (batched
matrix products and elementwise operations; the shapes of a batch never depend on the
data), which ``tests/test_seed_batch.py`` checks bit for bit.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from learners.networks import AgentQNets, Hidden


def _lstm_gate_rows(w: torch.Tensor, H: int) -> torch.Tensor:
    """torch's LSTM gate rows (i, f, g, o) -> AgentQNets' order (i, f, o, g)."""
    return torch.cat([w[:2 * H], w[3 * H:], w[2 * H:3 * H]])


def recurrent_as_slot(net: nn.Module) -> dict[str, torch.Tensor]:
    """A :class:`~learners.networks.RecurrentQNet`'s parameters in the layout of one
    ``AgentQNets`` slot (each ``[in, out]`` / ``[1, out]``; differentiable)."""
    out: dict[str, torch.Tensor] = {}
    linears = [m for m in net.encoder if isinstance(m, nn.Linear)]
    for k, lin in enumerate(linears):
        out[f"enc_w.{k}"] = lin.weight.t()
        out[f"enc_b.{k}"] = lin.bias.view(1, -1)
    rnn, H = net.rnn, net.rnn.hidden_size
    names = (("w_ih", "weight_ih_l0"), ("w_hh", "weight_hh_l0"))
    for ours, theirs in names:
        w = getattr(rnn, theirs)
        out[ours] = (_lstm_gate_rows(w, H) if net.rnn_type == "lstm" else w).t()
    for ours, theirs in (("b_ih", "bias_ih_l0"), ("b_hh", "bias_hh_l0")):
        b = getattr(rnn, theirs)
        out[ours] = (_lstm_gate_rows(b, H) if net.rnn_type == "lstm" else b).view(1, -1)
    out["head_w"], out["head_b"] = net.head[0].weight.t(), net.head[0].bias.view(1, -1)
    out["out_w"], out["out_b"] = net.head[2].weight.t(), net.head[2].bias.view(1, -1)
    return out


class StackedNets:
    """The online or target networks of ``learners`` (one algorithm, one spec) as one
    callable ``(x [G, B, T, D], hidden) -> (Q [G, B, T, A], hidden)`` with
    ``G = S * slots_per_run`` (see the module docstring).

    ``params(target=False)`` stacks the current weights (with autograd for the online
    ones); the stacked target weights are cached until :meth:`invalidate_target`.
    """

    def __init__(self, learners: list[Any]) -> None:
        if not learners:
            raise ValueError("a seed batch needs at least one learner")
        first = learners[0]
        self.learners = learners
        self.kind = "dec" if hasattr(first, "nets") else "cen"
        self.S = len(learners)
        self._spec, self._kw = first.spec, first.net_kwargs()
        self.per_run = self._spec.n_agents if self.kind == "dec" else 1
        self._templates: dict[int, AgentQNets] = {}
        self.template = self.template_for(self.S)
        self.G = self.S * self.per_run
        self.in_dim, self.n_actions = self.template.in_dim, self.template.n_actions
        self.rnn_type = self.template.rnn_type
        self._target: dict[str, torch.Tensor] | None = None

    def template_for(self, runs: int) -> AgentQNets:
        """The (weightless) module of ``runs`` runs' slots, in the batch form
        (``AgentQNets.batch_form``: the fused kernel, chosen by the slot count, would make
        a run's numbers depend on how many runs share its step)."""
        if runs not in self._templates:
            spec, first = self._spec, self.learners[0]
            if self.kind == "dec":
                in_dims, n_actions = list(spec.obs_dims) * runs, list(spec.n_actions) * runs
            else:
                in_dims, n_actions = [sum(spec.obs_dims)] * runs, [first.n_joint] * runs
            with torch.random.fork_rng(devices=[]):   # the template's own weights are unused
                t = AgentQNets(in_dims, n_actions, **self._kw).to(first.device)
            t.requires_grad_(False)
            t.batch_form = True
            self._templates[runs] = t
        return self._templates[runs]

    def _run_params(self, learner: Any, target: bool) -> dict[str, torch.Tensor]:
        if self.kind == "dec":
            net = learner.targets if target else learner.nets
            return dict(net.named_parameters())
        return recurrent_as_slot(learner.target_net if target else learner.net)

    def params(self, target: bool = False, runs: list[int] | None = None
               ) -> dict[str, torch.Tensor]:
        """The weights of ``runs`` (default all S, in order) stacked on the slot axis
        (online: differentiable; a run listed twice is differentiable only the first
        time, later copies are detached)."""
        if target:
            if self._target is None:
                self._target = {k: v.detach() for k, v in self._stack(range(self.S), True).items()}
            if runs is None:
                return self._target
            per = self.per_run
            idx = torch.tensor([s * per + i for s in runs for i in range(per)])
            return {k: v.index_select(0, idx) for k, v in self._target.items()}
        return self._stack(range(self.S) if runs is None else runs, False)

    def _stack(self, runs: Any, target: bool) -> dict[str, torch.Tensor]:
        seen: set[int] = set()
        per = []
        for s in runs:
            p = self._run_params(self.learners[s], target)
            per.append(p if s not in seen else {k: v.detach() for k, v in p.items()})
            seen.add(s)
        if self.kind == "dec":
            return {k: torch.cat([p[k] for p in per]) for k in per[0]}
        return {k: torch.stack([p[k] for p in per]) for k in per[0]}

    def detached(self) -> dict[str, torch.Tensor]:
        """The online weights stacked, without autograd (acting)."""
        with torch.no_grad():
            return self.params()         # stacking copies: later steps do not move them

    def invalidate_target(self) -> None:
        """A run synced its target network: restack at the next use."""
        self._target = None

    def __call__(self, x: torch.Tensor, hidden: Hidden | None = None, *,
                 params: dict[str, torch.Tensor] | None = None
                 ) -> tuple[torch.Tensor, Hidden]:
        params = params or self.params()
        runs = next(iter(params.values())).shape[0] // self.per_run
        return torch.func.functional_call(self.template_for(runs), params, (x, hidden))

    def bind(self, params: dict[str, torch.Tensor]) -> _Bound:
        """A callable ``net(x, hidden)`` over fixed stacked ``params`` (for ``unroll``)."""
        return _Bound(self, params)


class _Bound:
    def __init__(self, nets: StackedNets, params: dict[str, torch.Tensor]) -> None:
        self.nets, self.p = nets, params

    def __call__(self, x: torch.Tensor, hidden: Hidden | None = None
                 ) -> tuple[torch.Tensor, Hidden]:
        return self.nets(x, hidden, params=self.p)
