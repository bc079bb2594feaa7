"""The recurrent Q-network of the paper (DOMAINS.md, "Learner settings").

``MLP(mlp_sizes[0]) -> ... -> MLP(mlp_sizes[-1]) -> LSTM(rnn_hidden) (or GRU)
-> MLP(head_size) -> Linear(n_actions)``, leaky ReLU after every hidden linear layer.

Batches are right-padded ``[B, T, in_dim]`` tensors; the recurrence is causal, so the
outputs at the valid (leading) positions of a row never depend on its padding and no
packed sequences are needed: the losses mask the padded positions out.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

RNN_TYPES = ("lstm", "gru")
#: weight initialisations of the Q-networks (see AgentQNets).
INITS = ("torch", "xavier")

#: sequences at least this long go through the fused kernel in :class:`AgentQNets`
#: (measured: faster from ~12 steps on; below, the step loop has less overhead).
FUSED_MIN_STEPS = 12

#: recurrent state: ``(h, c)`` for an LSTM, ``h`` for a GRU; each ``[1, B, rnn_hidden]``.
Hidden = torch.Tensor | tuple[torch.Tensor, torch.Tensor]


class RecurrentQNet(nn.Module):
    """Q-values ``[B, T, n_actions]`` of a sequence of (macro-)observations ``[B, T, in_dim]``."""

    def __init__(self, in_dim: int, n_actions: int, *, mlp_sizes: tuple[int, ...] = (32, 32),
                 rnn_hidden: int = 64, rnn_type: str = "lstm", head_size: int = 32) -> None:
        super().__init__()
        if rnn_type not in RNN_TYPES:
            raise ValueError(f"rnn_type={rnn_type!r} is not allowed; choose one of {list(RNN_TYPES)}")
        for name, v in (("in_dim", in_dim), ("n_actions", n_actions), ("rnn_hidden", rnn_hidden),
                        ("head_size", head_size), *(("mlp_sizes", s) for s in mlp_sizes)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}={v!r} must be a positive integer")
        if len(mlp_sizes) < 1:
            raise ValueError(f"mlp_sizes={mlp_sizes!r} must name at least one layer")
        layers: list[nn.Module] = []
        d = in_dim
        for size in mlp_sizes:
            layers += [nn.Linear(d, size), nn.LeakyReLU()]
            d = size
        self.encoder = nn.Sequential(*layers)
        rnn_cls = nn.LSTM if rnn_type == "lstm" else nn.GRU
        self.rnn = rnn_cls(d, rnn_hidden, batch_first=True)
        self.head = nn.Sequential(nn.Linear(rnn_hidden, head_size), nn.LeakyReLU(),
                                  nn.Linear(head_size, n_actions))
        self.in_dim, self.n_actions, self.rnn_type = in_dim, n_actions, rnn_type

    def forward(self, x: torch.Tensor, hidden: Hidden | None = None
                ) -> tuple[torch.Tensor, Hidden]:
        """``x`` [B, T, in_dim] -> (Q [B, T, n_actions], recurrent state after step T).

        ``hidden`` None starts from the zero state.
        """
        z, hidden = self.rnn(self.encoder(x), hidden)
        return self.head(z), hidden


def _tanh_by_sigmoid(x: torch.Tensor) -> torch.Tensor:
    """``tanh(x) = 2 sigmoid(2x) - 1`` (absolute error ~1e-7): this torch build's CPU
    ``tanh`` is about ten times slower per element than its ``sigmoid``."""
    return torch.sigmoid(2.0 * x).mul(2.0).sub(1.0)


class AgentQNets(nn.Module):
    """``G`` independent recurrent Q-networks (one per agent) evaluated as one module.

    The same architecture as :class:`RecurrentQNet`, with every weight stacked over a
    leading agent axis ``[G, ...]`` and applied with batched matrix products, so one
    forward/backward serves all agents (the decentralised update is dominated by the
    per-operation overhead of tiny networks, not by arithmetic). Nothing is shared
    between agents: agent g's outputs and gradients depend only on agent g's weights and
    inputs. The recurrent cells are written out: PyTorch's LSTM/GRU equations, with the
    gate columns ordered (i, f, o, g) for the LSTM and (r, z, n) for the GRU.

    Agents with different observation sizes or action counts are padded: inputs with
    zero columns up to ``max(in_dims)`` (they contribute nothing), outputs past an
    agent's ``n_actions[g]`` are to be ignored (the learner masks them out).
    """

    def __init__(self, in_dims: list[int] | tuple[int, ...], n_actions: list[int] | tuple[int, ...],
                 *, mlp_sizes: tuple[int, ...] = (32, 32), rnn_hidden: int = 64,
                 rnn_type: str = "lstm", head_size: int = 32, init: str = "torch") -> None:
        super().__init__()
        if init not in INITS:
            raise ValueError(f"init={init!r} is not allowed; choose one of {list(INITS)}")
        #: "torch": nn.Linear's default U(+-1/sqrt(fan_in)), weights and biases;
        #: "xavier": the authors' networks, Xavier-uniform weights with gain sqrt(2)
        #: (leaky ReLU) on the hidden layers and 1 on the output layer, zero biases. The
        #: recurrent cell keeps PyTorch's U(+-1/sqrt(H)) in both.
        self.init = init
        if rnn_type not in RNN_TYPES:
            raise ValueError(f"rnn_type={rnn_type!r} is not allowed; choose one of {list(RNN_TYPES)}")
        if len(in_dims) != len(n_actions) or not in_dims:
            raise ValueError(f"in_dims={list(in_dims)} and n_actions={list(n_actions)} must "
                             "name the same (non-zero) number of agents")
        self.G, self.in_dim, self.n_actions = len(in_dims), max(in_dims), max(n_actions)
        self.in_dims, self.agent_actions = list(in_dims), list(n_actions)
        self.rnn_type, self.H = rnn_type, rnn_hidden
        #: the form seed batches run (their many slots make the elementwise work count;
        #: single runs keep the plain form): always the step loop (never the fused kernel,
        #: which is chosen by the slot count), tanh as 2 sigmoid(2x) - 1, and the LSTM's
        #: two biases added once for all steps
        self.batch_form = False
        sizes = [self.in_dim, *mlp_sizes]
        self.enc_w = nn.ParameterList()
        self.enc_b = nn.ParameterList()
        for d_in, d_out in zip(sizes[:-1], sizes[1:]):
            w, b = self._linear(d_in, d_out)
            self.enc_w.append(w)
            self.enc_b.append(b)
        k = 4 if rnn_type == "lstm" else 3   # gates: LSTM i, f, o, g; GRU r, z, n
        bound = rnn_hidden ** -0.5
        self.w_ih = self._uniform((self.G, sizes[-1], k * rnn_hidden), bound)
        self.b_ih = self._uniform((self.G, 1, k * rnn_hidden), bound)
        self.w_hh = self._uniform((self.G, rnn_hidden, k * rnn_hidden), bound)
        self.b_hh = self._uniform((self.G, 1, k * rnn_hidden), bound)
        self.head_w, self.head_b = self._linear(rnn_hidden, head_size)
        self.out_w, self.out_b = self._linear(head_size, self.n_actions, gain=1.0)

    def _uniform(self, shape: tuple[int, ...], bound: float) -> nn.Parameter:
        return nn.Parameter(torch.empty(shape).uniform_(-bound, bound))

    def _linear(self, d_in: int, d_out: int, gain: float = 2.0 ** 0.5
                ) -> tuple[nn.Parameter, nn.Parameter]:
        """One linear layer per agent: ``nn.Linear``'s default U(-1/sqrt(d_in),
        1/sqrt(d_in)) for weights and biases, or (``init="xavier"``) weights
        U(-b, b), b = gain sqrt(6 / (d_in + d_out)), and zero biases."""
        if self.init == "xavier":
            bound = gain * (6.0 / (d_in + d_out)) ** 0.5
            return (self._uniform((self.G, d_in, d_out), bound),
                    nn.Parameter(torch.zeros(self.G, 1, d_out)))
        bound = d_in ** -0.5
        return (self._uniform((self.G, d_in, d_out), bound),
                self._uniform((self.G, 1, d_out), bound))

    def forward(self, x: torch.Tensor, hidden: Hidden | None = None, agent: int | None = None
                ) -> tuple[torch.Tensor, Hidden]:
        """``x`` [G, B, T, in_dim] -> (Q [G, B, T, n_actions], state, each ``[G, B, H]``).

        ``agent=g`` runs agent g's network alone on ``x`` [1, B, T, in_dim].
        """
        def p(t: torch.Tensor) -> torch.Tensor:
            return t if agent is None else t[agent:agent + 1]

        g, b, steps, d = x.shape
        z = x.reshape(g, b * steps, d)
        for w, bias in zip(self.enc_w, self.enc_b):
            z = F.leaky_relu(torch.baddbmm(p(bias), z, p(w)))
        weights = [p(self.w_ih), p(self.b_ih), p(self.w_hh), p(self.b_hh)]
        if not self.batch_form and steps >= FUSED_MIN_STEPS:
            y, hidden = self._recur_fused(z.view(g, b, steps, -1), hidden, weights)
        else:
            y, hidden = self._recur_loop(z.view(g, b, steps, -1), hidden, weights)
        y = F.leaky_relu(torch.baddbmm(p(self.head_b), y.reshape(g, b * steps, -1),
                                       p(self.head_w)))
        q = torch.baddbmm(p(self.out_b), y, p(self.out_w)).view(g, b, steps, -1)
        return q, hidden

    def _recur_loop(self, z: torch.Tensor, hidden: Hidden | None,
                    weights: list[torch.Tensor]) -> tuple[torch.Tensor, Hidden]:
        """The recurrence step by step with batched products: z [g, b, T, D] -> [g, b, T, H]."""
        w_ih, b_ih, w_hh, b_hh = weights
        g, b, steps, d = z.shape
        H = self.H
        tanh = _tanh_by_sigmoid if self.batch_form else torch.tanh
        fold = self.batch_form and self.rnn_type == "lstm"
        gx = torch.baddbmm(b_ih + b_hh if fold else b_ih, z.reshape(g, b * steps, d),
                           w_ih).view(g, b, steps, -1)
        if self.rnn_type == "lstm":
            h, c = (z.new_zeros(g, b, H), z.new_zeros(g, b, H)) if hidden is None else hidden
        else:
            h = z.new_zeros(g, b, H) if hidden is None else hidden
        outs = []
        # unbind/split (not indexing) so that backward joins the pieces in one op each
        for xt in gx.unbind(2):
            if self.rnn_type == "lstm":
                # gate columns i, f, o (sigmoid) then g (tanh): one call per non-linearity
                pre = torch.baddbmm(xt, h, w_hh)
                sig, cand = (pre if fold else pre.add_(b_hh)).split([3 * H, H], -1)
                i, f, o = torch.sigmoid(sig).chunk(3, -1)
                c = torch.addcmul(f * c, i, tanh(cand))
                h = o * tanh(c)
            else:
                # gate columns r, z (sigmoid) then n: n = tanh(x_n + r * (W_hn h + b_hn))
                x_rz, x_n = xt.split([2 * H, H], -1)
                h_rz, h_n = torch.baddbmm(b_hh, h, w_hh).split([2 * H, H], -1)
                r, u = torch.sigmoid(x_rz + h_rz).chunk(2, -1)
                n = tanh(torch.addcmul(x_n, r, h_n))
                h = torch.lerp(n, h, u)          # (1 - u) * n + u * h
            outs.append(h)
        return torch.stack(outs, 2), ((h, c) if self.rnn_type == "lstm" else h)

    def _recur_fused(self, z: torch.Tensor, hidden: Hidden | None,
                     weights: list[torch.Tensor]) -> tuple[torch.Tensor, Hidden]:
        """The same recurrence through PyTorch's fused LSTM/GRU kernel (faster on long
        sequences): the agents' weights are assembled into one block-diagonal cell of
        ``g * H`` units, so agent g's units still see only agent g's inputs and state (the
        off-diagonal blocks are constant zeros, they receive no gradient)."""
        g, b, steps, d = z.shape
        H = self.H
        # our gate columns -> torch's gate rows: LSTM (i, f, o, g) -> (i, f, g, o)
        order = (0, 1, 3, 2) if self.rnn_type == "lstm" else (0, 1, 2)

        def block(w: torch.Tensor) -> torch.Tensor:      # [g, in, k*H] -> [k*g*H, g*in]
            return torch.cat([torch.block_diag(*w[..., j * H:(j + 1) * H].transpose(1, 2))
                              for j in order])

        def flat(bias: torch.Tensor) -> torch.Tensor:    # [g, 1, k*H] -> [k*g*H]
            return torch.cat([bias[:, 0, j * H:(j + 1) * H].reshape(-1) for j in order])

        w_ih, b_ih, w_hh, b_hh = weights
        params = {"weight_ih_l0": block(w_ih), "bias_ih_l0": flat(b_ih),
                  "weight_hh_l0": block(w_hh), "bias_hh_l0": flat(b_hh)}
        cell = self._fused_cell(g, d)
        x = z.permute(1, 2, 0, 3).reshape(b, steps, g * d)

        def joined(h: torch.Tensor) -> torch.Tensor:    # [g, b, H] -> [1, b, g*H]
            return h.permute(1, 0, 2).reshape(1, b, g * H)

        def parted(h: torch.Tensor) -> torch.Tensor:    # [1, b, g*H] -> [g, b, H]
            return h.view(b, g, H).permute(1, 0, 2)

        if hidden is not None:
            hidden = tuple(map(joined, hidden)) if self.rnn_type == "lstm" else joined(hidden)
        out, state = torch.func.functional_call(cell, params, (x, hidden))
        state = tuple(map(parted, state)) if self.rnn_type == "lstm" else parted(state)
        return out.view(b, steps, g, H).permute(2, 0, 1, 3), state

    def _fused_cell(self, g: int, d: int) -> nn.Module:
        """A torch LSTM/GRU of the block-diagonal size, cached and not registered: its own
        parameters are never used (``functional_call`` substitutes the assembled ones)."""
        cache = self.__dict__.setdefault("_cells", {})
        key = (g, d)
        if key not in cache:
            cls = nn.LSTM if self.rnn_type == "lstm" else nn.GRU
            with torch.random.fork_rng(devices=[]):   # leave the global stream alone
                cache[key] = cls(g * d, g * self.H, batch_first=True)
        return cache[key]

