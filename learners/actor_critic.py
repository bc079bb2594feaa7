"""What the asynchronous macro-action actor-critics share (Xiao, Tan & Amato, NeurIPS 2022).

The four methods (:mod:`learners.mac_iac`, :mod:`learners.mac_cac`,
:mod:`learners.mac_naive_iacc`, :mod:`learners.mac_iaicc`, with the state-critic
variants beside their history-critic counterparts) differ only in their critics and
advantages; the macro-action bookkeeping, the on-policy episode buffer, the exploring
policy and the update schedule live here once (``../shared/ACTOR_CRITIC.md``).

Macro-action bookkeeping of one episode of T ticks
==================================================

``ends[t]`` (bool): the relevant macro-action ended at tick t (an agent's own, or, for a
*joint* sequence, any agent's). The **decision points** of the sequence are
(:func:`decision_points`)

    P = [0] + [t + 1 for every tick t with ends[t]]          (K + 1 points, in [0, T])

and its K kept **macro-steps** are k = 0..K-1, step k running from tick ``P[k]`` to tick
``P[k+1] - 1`` (inclusive), ``tau_k = P[k+1] - P[k]`` ticks. This is the *squeezing*: a
step is kept only where its macro-action ended, so a macro-action still running at the
horizon (after the last point) is dropped. The history after step k is the one at point
``P[k+1]``, so a recurrent network run over the inputs at the K + 1 points gives the
value of every step's start (positions 0..K-1) and of its bootstrap (1..K). Per step:

* the macro reward (:func:`macro_rewards`), discounted inside the macro-action,
  ``r^c_k = sum_{u < tau_k} gamma^u r_{P[k] + u}``;
* the step discount ``gamma^{tau_k}`` (the true duration, not one gamma);
* the actor weight ``gamma^{t_k}``, ``t_k = P[k+1] - 1`` the 0-based tick at which step
  k ends (the spec's rule, :func:`actor_weights`);
* ``done_k``: the step ends at the episode's last tick and the episode terminated (no
  bootstrap; a truncated episode bootstraps).

Returns (:func:`n_step_returns`), ``n <= 1``:
``G_k = r^c_k + gamma^{tau_k} V^-(h_{k+1}) (1 - done_k)``; n > 1: with
``m = min(n, K - k)`` steps ahead,
``G_k = sum_{j < m} gamma^{tau_k + .. + tau_{k+j-1}} r^c_{k+j}
+ gamma^{tau_k + .. + tau_{k+m-1}} V^-(h_{k+m}) (1 - done_{k+m-1})``, so near the end of
the sequence it falls back to the Monte-Carlo return, bootstrapped at the last kept step
unless that step is terminal.

On-policy updates
=================

Every training episode is kept whole in memory (:class:`OnPolicyEpisode`); after the
``train_freq``-th one since the last update the learner updates once on exactly those
episodes and forgets them (:meth:`ActorCriticLearner.episode_update`, called by the
trainer after every training episode). The critic takes one Adam step on
``mean (G - V)^2`` (``G`` from the target critic, no gradient), then the advantage
``A = G - V`` is computed with the *updated* critic and the actor takes one Adam step on
``-sum_k gamma^{t_k} log pi_eps(a_k | h_k) A_k / N`` (per actor, N its valid steps; no
entropy bonus, no clipping). The target critic is copied every ``target_update_episodes``
episodes.

Exploration mixes the policy with the uniform one over the allowed actions,
``pi_eps = (1 - eps) pi + eps / |A_allowed|``, eps from the trainer's epsilon schedule;
sampling and the loss both use ``pi_eps`` with the eps of the episode (the learner
recomputes it from its episode count, :func:`episode_epsilon`). ``act(..., epsilon=0)``
(evaluation, ``eval``, videos) samples from ``pi`` itself with the stream it is given,
as the authors evaluate; inside :meth:`ActorCriticLearner.greedy_actions` it takes the
most probable allowed action instead.

With K collector workers (``num_envs``) the episodes of a synchronous round all act with
the round's start weights, so a round (``round_episodes``, default K) must divide
``train_freq``: an update then always falls at a round's end and consumes only episodes
of the weights it updates (the config refuses anything else, and asynchronous
collection). A run is reproducible for its (seed, K): the in-process loop (K = 1) draws
from the learner's stream, workers from each episode's own stream.

The decision's action mask of tick 0 is taken as all allowed (every domain's reset
allows every macro-action; the trainer's record does not carry the reset infos).
"""

from __future__ import annotations

import abc
import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np
import torch
from torch import nn

from learners.base import (
    ADAM_KW,
    EnvSpec,
    Learner,
    action_mask,
    actions_that_ran,
    resolve_device,
)
from learners.networks import AgentQNets, RecurrentQNet
from learners.replay import _rng_state, _set_rng_state

#: the largest joint action space Mac-CAC's joint policy is built for (its output layer
#: and every decision's softmax grow with it).
MAX_JOINT_ACTIONS = 50_000


# ------------------------------------------------------------ macro bookkeeping
def decision_points(ends: np.ndarray) -> np.ndarray:
    """``ends`` [T] bool (the macro-action ended at tick t) -> the decision points
    ``[0] + [t + 1 for t with ends[t]]`` [K + 1] int64 (see the module docstring)."""
    ends = np.asarray(ends, bool)
    if ends.ndim != 1:
        raise ValueError(f"ends must be one sequence [T], got shape {ends.shape}")
    return np.concatenate([[0], np.flatnonzero(ends) + 1]).astype(np.int64)


def macro_rewards(rewards: np.ndarray, points: np.ndarray, gamma: float) -> np.ndarray:
    """``r^c_k = sum_{u < tau_k} gamma^u r_{P[k]+u}`` [K] for the steps between
    ``points`` [K + 1] (ticks) of the per-tick team rewards ``rewards`` [T]."""
    rewards = np.asarray(rewards, np.float64)
    points = np.asarray(points, np.int64)
    if len(points) < 1 or points[0] != 0 or np.any(np.diff(points) < 1) or \
            points[-1] > len(rewards):
        raise ValueError(f"points={points.tolist()} must start at 0, increase and stay "
                         f"within the episode's {len(rewards)} ticks")
    out = np.empty(len(points) - 1)
    for k, (s, e) in enumerate(zip(points[:-1], points[1:])):
        out[k] = np.dot(rewards[s:e], gamma ** np.arange(e - s, dtype=np.float64))
    return out


def step_done(points: np.ndarray, n_ticks: int, terminated: bool) -> np.ndarray:
    """[K] bool: step k ends at the episode's last tick (``P[k+1] == T``) of an episode
    that terminated (its return has no bootstrap)."""
    points = np.asarray(points, np.int64)
    return (points[1:] == n_ticks) & bool(terminated)


def actor_weights(points: np.ndarray, gamma: float) -> np.ndarray:
    """``gamma^{t_k}`` [K], ``t_k = P[k+1] - 1`` the 0-based tick at which step k ends."""
    return gamma ** (np.asarray(points, np.float64)[1:] - 1.0)


def n_step_returns(rc: np.ndarray, tau: np.ndarray, v_next: np.ndarray, done: np.ndarray,
                   gamma: float, n: int) -> np.ndarray:
    """The (n-macro-step) returns ``G`` [K] of one squeezed sequence.

    ``rc`` [K] macro rewards, ``tau`` [K] durations (ticks), ``v_next`` [K] the target
    value of the history after each step (``V^-(h_{k+1})``), ``done`` [K] no bootstrap
    after that step; ``n`` <= 1: the one-step target. Within n steps of the end it falls
    back to the Monte-Carlo return bootstrapped at the last step (module docstring).
    """
    rc, tau, v_next = (np.asarray(a, np.float64) for a in (rc, tau, v_next))
    done = np.asarray(done, bool)
    K = len(rc)
    if not len(tau) == len(v_next) == len(done) == K:
        raise ValueError(f"rc, tau, v_next, done must have one entry per step; got lengths "
                         f"{[len(rc), len(tau), len(v_next), len(done)]}")
    if K and np.any(tau < 1):
        raise ValueError(f"tau={tau.tolist()} must be >= 1 tick per macro-step")
    n = max(1, int(n))
    G = np.empty(K)
    for k in range(K):
        m = min(n, K - k)
        g, disc = 0.0, 1.0
        for j in range(m):
            g += disc * rc[k + j]
            disc *= gamma ** tau[k + j]
        last = k + m - 1
        G[k] = g + disc * v_next[last] * (0.0 if done[last] else 1.0)
    return G


def pad(seqs: list[np.ndarray], length: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Right-pad sequences ``[L_b, ...]`` to ``[B, L, ...]`` (zeros) and their valid mask
    ``[B, L]``; ``L`` = the longest, or ``length``."""
    L = max([len(s) for s in seqs] + [1]) if length is None else length
    first = np.asarray(seqs[0])
    out = np.zeros((len(seqs), L, *first.shape[1:]), first.dtype)
    valid = np.zeros((len(seqs), L), bool)
    for b, s in enumerate(seqs):
        out[b, :len(s)] = s
        valid[b, :len(s)] = True
    return out, valid


def _pad_true(seqs: list[np.ndarray], length: int) -> np.ndarray:
    """:func:`pad` of boolean masks with True on the padding (a padded step then still
    allows an action, so its softmax stays finite)."""
    out, valid = pad(seqs, length)
    out[~valid] = True
    return out


def episode_epsilon(cfg: Any, episode: int) -> float:
    """The exploration eps of training episode ``episode`` (0-based): the trainer's
    schedule (:func:`learners.train.exploration`), held ``eps_hold_episodes`` then
    linear from ``eps_start`` to ``eps_end`` over ``eps_decay_episodes``."""
    e = max(0, episode - int(cfg.eps_hold_episodes))
    span = int(cfg.eps_decay_episodes)
    if span <= 0:
        return float(cfg.eps_end)
    frac = min(1.0, e / span)
    return float(cfg.eps_start + (cfg.eps_end - cfg.eps_start) * frac)


def mixed_log_probs(logits: torch.Tensor, allowed: torch.Tensor, eps: torch.Tensor | float
                    ) -> torch.Tensor:
    """``log pi_eps`` [..., A]: ``pi`` the softmax of ``logits`` over the ``allowed``
    entries (bool [..., A], at least one per row), ``pi_eps = (1 - eps) pi + eps /
    |allowed|``; ``eps`` a float or a tensor broadcasting to ``logits[..., 0]``.
    Disallowed entries give -inf (and no NaN gradient: the mixture is taken in log space
    on finite stand-ins)."""
    logpi = torch.log_softmax(logits.masked_fill(~allowed, -torch.inf), -1)
    eps = torch.as_tensor(eps, dtype=logits.dtype, device=logits.device)
    eps = eps.unsqueeze(-1) if eps.dim() else eps
    log_u = -torch.log(allowed.sum(-1, keepdim=True).clamp(min=1).to(logits.dtype))
    zero = torch.zeros((), dtype=logits.dtype, device=logits.device)
    mixed = torch.logaddexp(torch.log1p(-eps) + torch.where(allowed, logpi, zero),
                            torch.log(eps) + log_u)
    return torch.where(allowed, mixed, torch.full_like(mixed, -torch.inf))


def sample_index(probs: np.ndarray, rng: np.random.Generator) -> int:
    """One index drawn from ``probs`` (one uniform draw from ``rng``)."""
    c = np.cumsum(np.asarray(probs, np.float64))
    return int(min(np.searchsorted(c, rng.random() * c[-1], side="right"), len(c) - 1))


# ------------------------------------------------------------------ networks
class StateMLPs(nn.Module):
    """``G`` feed-forward value networks of the global state (the state critics):
    ``MLP(mlp_sizes) -> MLP(head_size) -> 1`` each, leaky ReLU; ``x`` [G, ..., S] ->
    [G, ..., 1]."""

    def __init__(self, n: int, state_dim: int, mlp_sizes: tuple[int, ...], head_size: int
                 ) -> None:
        super().__init__()

        def mlp() -> nn.Sequential:
            layers: list[nn.Module] = []
            d = state_dim
            for s in (*mlp_sizes, head_size):
                layers += [nn.Linear(d, s), nn.LeakyReLU()]
                d = s
            return nn.Sequential(*layers, nn.Linear(d, 1))

        self.nets = nn.ModuleList(mlp() for _ in range(n))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.stack([net(x[g]) for g, net in enumerate(self.nets)])


# --------------------------------------------------------------- the episodes
class OnPolicyEpisode:
    """One training episode as the actor-critics need it (N agents, T ticks).

    ``obs`` [T+1, N, D] each agent's macro-observation at the start of tick t (t = T:
    after the last tick; zero-padded to the widest agent), ``act`` [T, N] the
    macro-actions that ran, ``rew`` [T] the team reward, ``ends`` [T, N] the agent's
    macro-action ended at tick t, ``masks`` [T+1, N, A] the action masks of a decision
    at tick t (tick 0: all allowed), ``terminated``, ``eps`` the exploration of its
    episode and ``states`` [T+1, S] the global state before tick t (state critics only,
    else None).
    """

    KEYS = ("obs", "act", "rew", "ends", "masks")

    def __init__(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, ends: np.ndarray,
                 masks: np.ndarray, terminated: bool, eps: float,
                 states: np.ndarray | None = None) -> None:
        self.obs, self.act, self.rew = obs, act, rew
        self.ends, self.masks = ends, masks
        self.terminated, self.eps, self.states = bool(terminated), float(eps), states
        T = len(rew)
        if not (obs.shape[0] == masks.shape[0] == T + 1 and act.shape[0] == ends.shape[0] == T):
            raise ValueError(f"episode arrays disagree on its {T} ticks: obs {obs.shape}, "
                             f"act {act.shape}, ends {ends.shape}, masks {masks.shape}")
        if states is not None and states.shape[0] != T + 1:
            raise ValueError(f"states {states.shape} must hold T + 1 = {T + 1} states")

    @property
    def ticks(self) -> int:
        return len(self.rew)

    def points(self, agent: int | None = None) -> np.ndarray:
        """The decision points of ``agent``'s own macro-actions, or (None) of the joint
        macro-steps (any agent's ending)."""
        ends = self.ends.any(1) if agent is None else self.ends[:, agent]
        return decision_points(ends)

    def state_dict(self) -> dict:
        d = {k: torch.from_numpy(np.ascontiguousarray(getattr(self, k))) for k in self.KEYS}
        d.update(terminated=self.terminated, eps=self.eps,
                 states=None if self.states is None else torch.from_numpy(self.states))
        return d

    @classmethod
    def from_state(cls, d: dict) -> OnPolicyEpisode:
        arrays = {k: d[k].numpy() for k in cls.KEYS}
        return cls(**arrays, terminated=bool(d["terminated"]), eps=float(d["eps"]),
                   states=None if d["states"] is None else d["states"].numpy())


class Targets:
    """Per-step training quantities of one squeezed sequence (numpy, length K):
    ``rc``, ``tau``, ``done``, ``weight`` (actor ``gamma^{t_k}``)."""

    def __init__(self, ep: OnPolicyEpisode, points: np.ndarray, gamma: float) -> None:
        self.points = points
        self.rc = macro_rewards(ep.rew, points, gamma)
        self.tau = np.diff(points).astype(np.float64)
        self.done = step_done(points, ep.ticks, ep.terminated)
        self.weight = actor_weights(points, gamma)

    def returns(self, v_next: np.ndarray, gamma: float, n: int) -> np.ndarray:
        return n_step_returns(self.rc, self.tau, v_next, self.done, gamma, n)


# ---------------------------------------------------------------- the learner
class ActorCriticLearner(Learner):
    """Base of the macro-action actor-critics: acting with ``pi_eps``, the on-policy
    buffer, the update schedule and the checkpoint plumbing.

    A subclass builds ``self.actor`` (the acting module), ``self.critic`` and
    ``self.critic_target`` in :meth:`_build_nets` and implements :meth:`prepare`,
    :meth:`values`, :meth:`next_values`, :meth:`actor_logp` (and :meth:`advantages`
    where the actor's steps are not the critic's; :meth:`act` for a joint actor).
    """

    #: whether the critic reads the environment's global state (then the trainer hands
    #: the learner ``env.state()`` before every tick and after the last one).
    needs_state: bool = False

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:  # no replay: on-policy
        if spec.action_kind != "macro":
            raise ValueError(f"algo={cfg.algo!r} learns over macro-actions; the env's action "
                             f"kind is {spec.action_kind!r}")
        self.cfg, self.spec = cfg, spec
        self.gamma = float(cfg.gamma)
        self.device = resolve_device(str(cfg.device))
        self.train_freq = int(cfg.train_freq)
        self.n_step = int(cfg.n_step)
        self.target_every = int(cfg.target_update_episodes)
        self.stores_state = self.memoryless = self.explores_memoryless = False
        self.force_from_zero = self.greedy = False
        self.rules: frozenset[str] = frozenset()
        self.burn_in, self.squeeze_width = 0, 0
        act_seed, _, init_seed = np.random.SeedSequence(int(cfg.seed)).generate_state(3)
        self.rng = np.random.default_rng(int(act_seed))
        self.obs_dim = max(spec.obs_dims)
        self.n_act = max(spec.n_actions)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(init_seed))
            self._build()
        self.updates = 0
        self.episodes_seen = 0            # training episodes recorded (the episode index)
        self.buffer: list[OnPolicyEpisode] = []
        self._new_episode()
        self.reset_episode()

    # ---------------------------------------------------------------- networks
    def _build(self) -> None:
        self._build_nets()
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=float(self.cfg.lr),
                                          **ADAM_KW)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(),
                                           lr=float(self.cfg.critic_lr), **ADAM_KW)

    @abc.abstractmethod
    def _build_nets(self) -> None:
        """Build ``actor``, ``critic`` and ``critic_target`` (same shape as ``critic``)."""

    def rnn_kwargs(self, hidden: int | None = None) -> dict[str, Any]:
        """Sizes of a recurrent network: ``MLP(mlp_sizes) -> RNN -> MLP(head_size)``."""
        c = self.cfg
        return {"mlp_sizes": tuple(c.mlp_sizes), "rnn_hidden": int(hidden or c.rnn_hidden),
                "rnn_type": str(c.rnn_type), "head_size": int(c.head_size)}

    def critic_hidden(self) -> int:
        return int(self.cfg.critic_rnn_hidden or self.cfg.rnn_hidden)

    def agent_actors(self) -> AgentQNets:
        """One recurrent policy per agent (logits over its own macro-actions)."""
        return AgentQNets(self.spec.obs_dims, self.spec.n_actions,
                          **self.rnn_kwargs()).to(self.device)

    def joint_value_net(self) -> RecurrentQNet:
        """``V(joint history)``: one recurrent value over the concatenated observations."""
        return RecurrentQNet(sum(self.spec.obs_dims), 1,
                             **self.rnn_kwargs(self.critic_hidden())).to(self.device)

    # ------------------------------------------------------------------ acting
    def reset_episode(self) -> None:
        self.hidden: list[Any] = [None] * self.spec.n_agents

    def _n_recurrent(self) -> int:
        return self.spec.n_agents

    def _acting_state(self) -> np.ndarray:
        return np.zeros((0,), np.float32)

    def _state_shape(self) -> tuple[int, int]:
        return (0, 0)

    @contextlib.contextmanager
    def greedy_actions(self) -> Iterator[None]:
        """While open, ``act(..., epsilon=0)`` takes the most probable allowed action
        (the greedy evaluation) instead of sampling ``pi``."""
        before, self.greedy = self.greedy, True
        try:
            yield
        finally:
            self.greedy = before

    def _choose(self, logits: torch.Tensor, allowed: np.ndarray, epsilon: float,
                rng: np.random.Generator | None) -> int:
        """Sample from ``pi_eps`` over ``allowed`` (one draw), or the argmax under
        :meth:`greedy_actions` with ``epsilon == 0`` (no draw)."""
        allowed_t = torch.from_numpy(np.asarray(allowed, bool))
        if self.greedy and epsilon <= 0:
            return int(logits.masked_fill(~allowed_t, -torch.inf).argmax())
        p = mixed_log_probs(logits.double(), allowed_t, float(epsilon)).exp().numpy()
        return sample_index(p, self.rng if rng is None else rng)

    def _obs_row(self, i: int, obs: np.ndarray) -> np.ndarray:
        x = np.zeros(self.obs_dim, np.float32)
        x[:self.spec.obs_dims[i]] = np.asarray(obs, np.float32).ravel()
        return x

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float,
            rng: np.random.Generator | None = None) -> dict[str, int]:
        """Each ready agent samples its macro-action from its own ``pi_eps`` (its GRU
        steps at its own decisions only); running agents send ``cur_mac``."""
        out: dict[str, int] = {}
        D = self.actor.in_dim
        for i, a in enumerate(self.spec.agents):
            info = infos[a]
            if not info["mac_done"]:
                out[a] = int(info["cur_mac"])
                continue
            x = torch.from_numpy(self._obs_row(i, obs[a])).to(self.device).view(1, 1, 1, D)
            logits, h = self.actor(x, None if self.force_from_zero else self.hidden[i],
                                   agent=i)
            if not self.force_from_zero:
                self.hidden[i] = h
            n = self.spec.n_actions[i]
            out[a] = self._choose(logits.view(-1)[:n].cpu(), action_mask(info, n), epsilon, rng)
        return out

    # -------------------------------------------------------------- recording
    def _new_episode(self) -> None:
        self._ticks: dict[str, list] = {"obs": [], "act": [], "rew": [], "ends": [],
                                        "masks": [], "term": []}
        self._states: list[np.ndarray] = []

    def observe_state(self, state: np.ndarray) -> None:
        """The env's global state before the next tick (after reset, after every tick;
        the last one after the episode's last tick). Kept only by state critics."""
        if self.needs_state:
            self._states.append(np.asarray(state, np.float32).ravel().copy())

    def record(self, obs: dict[str, np.ndarray], actions: dict[str, int], reward: Any,
               next_obs: dict[str, np.ndarray], terminated: Any, truncated: Any,
               next_infos: dict[str, dict], hidden: np.ndarray | None = None) -> None:
        """Store one tick of the current episode (``hidden`` is ignored: nothing is
        replayed, every update runs whole episodes from the zero state)."""
        agents = self.spec.agents
        ran = actions_that_ran(agents, actions, next_infos)
        t = self._ticks
        if not t["obs"]:
            t["obs"].append(self._obs_matrix(obs))
            t["masks"].append(np.ones((len(agents), self.n_act), bool))
        t["obs"].append(self._obs_matrix(next_obs))
        t["masks"].append(self._mask_matrix(next_infos))
        t["act"].append(ran)
        t["rew"].append(float(next(iter(reward.values())) if isinstance(reward, dict)
                              else reward))
        t["ends"].append(np.array([bool(next_infos[a]["mac_done"]) for a in agents]))
        first = lambda v: next(iter(v.values())) if isinstance(v, dict) else v  # noqa: E731
        # a truncation is an end without bootstrap where bootstrap_truncation is False
        t["term"].append(bool(first(terminated)) or
                         (not self.cfg.bootstrap_truncation and bool(first(truncated))))

    def _obs_matrix(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.stack([self._obs_row(i, obs[a]) for i, a in enumerate(self.spec.agents)])

    def _mask_matrix(self, infos: dict[str, dict]) -> np.ndarray:
        m = np.zeros((self.spec.n_agents, self.n_act), bool)
        for i, (a, n) in enumerate(zip(self.spec.agents, self.spec.n_actions)):
            m[i, :n] = action_mask(infos[a], n)
        return m

    def end_episode(self) -> None:
        """Close the current episode into the on-policy buffer (the update itself is
        :meth:`episode_update`)."""
        t = self._ticks
        if not t["rew"]:
            raise ValueError("end_episode() with no recorded tick")
        states = None
        if self.needs_state:
            if len(self._states) != len(t["rew"]) + 1:
                raise ValueError(f"{type(self).__name__} needs the env's state before every "
                                 f"tick and after the last ({len(t['rew']) + 1}); got "
                                 f"{len(self._states)} (observe_state)")
            states = np.stack(self._states)
        ep = OnPolicyEpisode(np.stack(t["obs"]), np.stack(t["act"]),
                             np.asarray(t["rew"], np.float64), np.stack(t["ends"]),
                             np.stack(t["masks"]), t["term"][-1],
                             episode_epsilon(self.cfg, self.episodes_seen), states)
        self.buffer.append(ep)
        self.episodes_seen += 1
        self._new_episode()

    # ---------------------------------------------------------------- updates
    def ready_to_train(self) -> bool:
        return len(self.buffer) >= self.train_freq

    def train_step(self, hysteresis: float = 1.0) -> dict[str, float] | None:
        """Nothing per tick: the on-policy update comes at an episode's end
        (:meth:`episode_update`)."""
        return None

    def episode_update(self) -> dict[str, float] | None:
        """After a training episode: the update on the ``train_freq`` buffered episodes
        when they are complete (then they are dropped), and the target critic's copy
        every ``target_update_episodes`` episodes. Returns the update's statistics
        (``"loss"``: critic loss + actor loss) or None."""
        stats = None
        if self.ready_to_train():
            episodes, self.buffer = self.buffer, []
            stats = self.update(episodes)
            self.updates += 1
        if self.episodes_seen % self.target_every == 0:
            self.copy_target()
        return stats

    def update(self, episodes: list[OnPolicyEpisode]) -> dict[str, float]:
        """One critic step on ``mean (G - V)^2``, then one actor step with the advantages
        of the updated critic, on ``episodes`` (shapes: a leading axis of critics or
        actors, then [B episodes, L steps])."""
        b = self.prepare(episodes)
        with torch.no_grad():
            b["G"] = self.returns(b)
        critic_loss = self.value_loss(b["G"], self.values(b), b["critic_valid"])
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        with torch.no_grad():
            adv = self.advantages(b)
        actor_loss = self.policy_loss(self.actor_logp(b), adv, b["weight"], b["valid"])
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()
        c, a = float(critic_loss.detach()), float(actor_loss.detach())
        n = b["valid"].float().sum().clamp(min=1)
        return {"loss": c + a, "critic_loss": c, "actor_loss": a,
                "advantage": float((adv * b["valid"]).sum() / n)}

    @abc.abstractmethod
    def prepare(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """The squeezed batch: the actor's inputs (``weight``, ``valid`` [actors, B, L]
        and what :meth:`actor_logp` reads) and the critic's (``targets[c][b]``
        :class:`Targets`, ``critic_valid`` [critics, B, L] and what :meth:`values` reads)."""

    @abc.abstractmethod
    def values(self, b: dict[str, Any]) -> torch.Tensor:
        """``V`` [critics, B, L] of the online critic at every step's start (gradient)."""

    @abc.abstractmethod
    def next_values(self, b: dict[str, Any]) -> torch.Tensor:
        """``V^-(h_{k+1})`` [critics, B, L] of the target critic after every step."""

    @abc.abstractmethod
    def actor_logp(self, b: dict[str, Any]) -> torch.Tensor:
        """``log pi_eps(a_k | h_k)`` [actors, B, L] of the macro-actions taken (0 on padding)."""

    def returns(self, b: dict[str, Any]) -> torch.Tensor:
        """The critic's targets ``G`` [critics, B, L] (:func:`n_step_returns` per sequence)."""
        v_next = self.next_values(b).double().cpu().numpy()
        G = np.stack([self.returns_of(tg, v) for tg, v in zip(b["targets"], v_next)])
        return torch.from_numpy(G).float().to(self.device)

    def advantages(self, b: dict[str, Any]) -> torch.Tensor:
        """``A = G - V`` [actors, B, L] at the actors' steps (here the critics' own)."""
        return b["G"] - self.values(b)

    # ------------------------------------------------------- shared loss parts
    def own_sequences(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """Every agent's own squeezed sequences, padded: ``x`` [G, B, K+1, D] (inputs at
        the decision points), per step [G, B, K] ``act``, ``valid``, ``weight``, ``eps``,
        ``allowed`` [G, B, K, A] the decision masks, and ``targets[g][b]``
        (:class:`Targets`), ``points[g][b]``."""
        G, B = self.spec.n_agents, len(episodes)
        pts = [[ep.points(g) for ep in episodes] for g in range(G)]
        K = max(len(p) - 1 for row in pts for p in row)
        L = max(K, 1)
        x = np.zeros((G, B, L + 1, self.obs_dim), np.float32)
        act = np.zeros((G, B, L), np.int64)
        valid = np.zeros((G, B, L), bool)
        weight = np.zeros((G, B, L))
        allowed = np.ones((G, B, L, self.n_act), bool)
        eps = np.zeros((G, B, L))
        targets: list[list[Targets]] = []
        for g in range(G):
            row = []
            for b, ep in enumerate(episodes):
                p = pts[g][b]
                k = len(p) - 1
                x[g, b, :k + 1] = ep.obs[p, g]
                act[g, b, :k] = ep.act[p[:-1], g]
                valid[g, b, :k] = True
                tg = Targets(ep, p, self.gamma)
                weight[g, b, :k] = tg.weight
                allowed[g, b, :k] = ep.masks[p[:-1], g]
                eps[g, b, :k] = ep.eps
                row.append(tg)
            targets.append(row)
        t = lambda a: torch.from_numpy(a).to(self.device)  # noqa: E731
        return {"x": t(x), "act": t(act), "valid": t(valid), "weight": t(weight).float(),
                "allowed": t(allowed), "eps": t(eps).float(), "targets": targets,
                "points": pts}

    def joint_sequences(self, episodes: list[OnPolicyEpisode]) -> dict[str, Any]:
        """The joint squeezed sequences (a joint step ends where any agent's ends):
        ``x`` [B, K+1, sum(obs_dims)] the concatenated observations at the joint decision
        points, per step [B, K] ``act`` [B, K, N] (the macro-actions running at the
        step's start), ``valid``, ``weight``, ``eps``, ``masks`` [B, K, N, A] (each agent's
        availability at the step's start), ``ready`` [B, K, N] (the agent decided at the
        step's start), ``targets[b]`` and ``points[b]``."""
        N = self.spec.n_agents
        pts = [ep.points(None) for ep in episodes]
        L = max(max(len(p) - 1 for p in pts), 1)
        cols = [np.arange(d) for d in self.spec.obs_dims]
        xs, acts, readys, masks, weights, epss, targets = [], [], [], [], [], [], []
        for ep, p in zip(episodes, pts):
            xs.append(np.concatenate([ep.obs[p, i][:, c] for i, c in enumerate(cols)], -1))
            acts.append(ep.act[p[:-1]])
            before = np.vstack([np.ones((1, N), bool), ep.ends[:-1]])  # ready at tick t
            readys.append(before[p[:-1]])
            masks.append(ep.masks[p[:-1]])
            tg = Targets(ep, p, self.gamma)
            weights.append(tg.weight)
            epss.append(np.full(len(p) - 1, ep.eps))
            targets.append(tg)
        x, _ = pad(xs, L + 1)
        act, valid = pad(acts, L)
        t = lambda a: torch.from_numpy(a).to(self.device)  # noqa: E731
        return {"x": t(x.astype(np.float32)), "act": t(act), "valid": t(valid),
                "ready": t(pad(readys, L)[0]), "masks": t(_pad_true(masks, L)),
                "weight": t(pad(weights, L)[0]).float(), "eps": t(pad(epss, L)[0]).float(),
                "targets": targets, "points": pts}

    def returns_of(self, targets: list[Targets], v_next: np.ndarray) -> np.ndarray:
        """Padded returns [B, L] of the sequences ``targets`` with target values
        ``v_next`` [B, L] (entry k: V^-(h_{k+1}))."""
        G = np.zeros(v_next.shape)
        for b, tg in enumerate(targets):
            k = len(tg.rc)
            G[b, :k] = tg.returns(v_next[b, :k], self.gamma, self.n_step)
        return G

    @staticmethod
    def policy_loss(logp: torch.Tensor, adv: torch.Tensor, weight: torch.Tensor,
                    valid: torch.Tensor) -> torch.Tensor:
        """``-sum_k gamma^{t_k} log pi_eps(a_k|h_k) A_k / N`` per actor (the leading axis;
        N its valid steps), summed over actors."""
        v = valid.float()
        per = -(weight * logp * adv.detach() * v).sum((1, 2)) / v.sum((1, 2)).clamp(min=1)
        return per.sum()

    @staticmethod
    def value_loss(g: torch.Tensor, v: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        """``mean (G - V)^2`` over the valid steps per critic (the leading axis), summed
        over critics."""
        m = valid.float()
        return (((g - v) ** 2 * m).sum((1, 2)) / m.sum((1, 2)).clamp(min=1)).sum()

    def own_logp(self, s: dict[str, Any]) -> torch.Tensor:
        """``log pi_eps(a_k | h_k)`` [G, B, K] of every agent's own actor."""
        logits = self.actor(s["x"])[0][:, :, :-1]                     # [G, B, K, A]
        lp = mixed_log_probs(logits, s["allowed"], s["eps"])
        return lp.gather(-1, s["act"].unsqueeze(-1)).squeeze(-1).masked_fill(~s["valid"], 0.0)

    def copy_target(self) -> None:
        """The critic into its target (every ``target_update_episodes`` episodes)."""
        self.critic_target.load_state_dict(self.critic.state_dict())

    def sync_target(self) -> None:
        """Nothing: the trainer's tick-based sync (``target_update_every``) is the replay
        learners'; the actor-critics copy their target by episodes (:meth:`copy_target`)."""

    # --------------------------------------------------- the abstract base API
    def squeeze(self, tb: Any) -> dict[str, Any]:
        raise NotImplementedError(f"{self.algo} is on-policy: it squeezes whole episodes "
                                  "(own_sequences / joint_sequences), not replay batches")

    def batch_loss(self, b: dict[str, Any], hysteresis: float
                   ) -> tuple[torch.Tensor, dict[str, float]]:
        raise NotImplementedError(f"{self.algo} is on-policy: see update()")

    def _optimiser(self) -> torch.optim.Optimizer:
        return self.actor_opt

    def _clip_gradients(self, max_norm: float) -> None:  # the spec: no gradient clipping
        pass

    # ------------------------------------------------------------ checkpoints
    def _online_net(self) -> torch.nn.Module:
        return self.actor

    def _nets_state(self) -> dict:
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "critic_target": self.critic_target.state_dict(),
                "actor_opt": self.actor_opt.state_dict(),
                "critic_opt": self.critic_opt.state_dict()}

    def _load_weights(self, d: dict) -> None:
        self.actor.load_state_dict(d["actor"])
        self.critic.load_state_dict(d["critic"])
        self.critic_target.load_state_dict(d["critic_target"])

    def _load_nets_state(self, d: dict) -> None:
        self._load_weights(d)
        self.actor_opt.load_state_dict(d["actor_opt"])
        self.critic_opt.load_state_dict(d["critic_opt"])

    def state_dict(self) -> dict:
        """Networks, optimisers, the RNG, the counters and the buffered episodes (a
        checkpoint between two updates resumes exactly)."""
        return {"algo": self.algo, "nets": self._nets_state(), "rng": _rng_state(self.rng),
                "updates": self.updates, "episodes_seen": self.episodes_seen,
                "buffer": [ep.state_dict() for ep in self.buffer]}

    def load_state_dict(self, d: dict) -> None:
        self._check_algo(d)
        self._load_nets_state(d["nets"])
        _set_rng_state(self.rng, d["rng"])
        self.updates = int(d["updates"])
        self.episodes_seen = int(d["episodes_seen"])
        self.buffer = [OnPolicyEpisode.from_state(e) for e in d["buffer"]]
        self._new_episode()


__all__ = ["ActorCriticLearner", "OnPolicyEpisode", "Targets", "StateMLPs", "decision_points",
           "macro_rewards", "step_done", "actor_weights", "n_step_returns", "pad",
           "episode_epsilon", "mixed_log_probs", "sample_index", "MAX_JOINT_ACTIONS"]
