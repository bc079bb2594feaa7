"""What every learner shares: :class:`EnvSpec` and the :class:`Learner` base.

The algorithms live one per module: :mod:`learners.dec_hddrqn` (Dec-HDDRQN with
Mac-CERTs, paper eq. 1-2), :mod:`learners.cen_ddrqn` (Cen-DDRQN with Mac-JERTs,
eq. 3-6) and :mod:`learners.dec_hdrqn` (the primitive-action Dec-HDRQN baseline);
:func:`learners.registry.make_learner` builds one by name.

Learner interface
=================

A learner is built from a :class:`learners.config.Config` and an :class:`EnvSpec` and
offers ``reset_episode()``, ``act(obs, infos, epsilon, rng=None)`` (epsilon-greedy
macro-actions of the ready agents; running agents send ``cur_mac``; ``rng`` is the
stream of the exploration draws, the learner's training stream by default, and
``epsilon=0`` draws nothing), ``record(...)`` / ``end_episode()`` (experience into the
replay), ``train_step(hysteresis)`` (one gradient update, or None while the replay is
too small), ``sync_target()``, and ``state_dict()`` / ``load_state_dict()`` (networks,
targets, optimisers, RNG states and replay: resume is exact).

Recurrent state of a training trace (``cfg.trace_state``; acting and evaluation carry
the state through the whole episode from zero, except under ``"memoryless"`` and in the
exploring decisions of ``"reference"``):

* whole episodes (``trace_len=0``): every sequence starts at its episode's start from
  the zero state, exactly as acting does;
* ``"stored"`` (default): the replay keeps, at every tick, the recurrent state each
  network held as its input at the decision the running macro-action came from, as it
  was when acting; a trace starts its squeezed sequence from that state (R2D2); the
  target network starts from the same state. ``burn_in`` K > 0 runs the first K
  decision points of each sequence only to refresh that state (no loss, no gradient);
* ``"zero"``: the reference's rule, a trace starts from the zero state wherever it
  lies in its episode (training then sees states acting never has);
* ``"memoryless"``: every decision's Q-values come from the zero state and that
  decision's macro-observation alone, when acting, evaluating and training (each
  squeezed step is run as a sequence of one). This is the rule of the reference's
  exploration rollouts (DOMAINS.md: they reset the recurrent state at every decision)
  made consistent: the policy is reactive, and training computes the acting Q-values;
* ``"reference"``: the reference code's rules, inconsistent as they are there (DOMAINS.md,
  "Known defects"), kept only to check this learner against the reference's own
  behaviour: an exploring ``act`` (``epsilon > 0``) takes each decision from the zero
  state and leaves the state unchanged, as the reference's exploration rollouts reset
  it at every decision; training traces start from the zero state (as ``"zero"``); a
  greedy ``act`` (``epsilon == 0``: evaluation, videos) carries the state through the
  episode. So the evaluated policy is not the one that explored. The reference's other
  rules are switched on one at a time by ``cfg.authors_rules`` (decentralised learners
  only; see :data:`learners.config.AUTHORS_RULES`): the next-state values of a squeezed
  sequence from a second pass from the zero state (:func:`squeezed_q`), undiscounted
  macro-action rewards with a single-gamma bootstrap, no sample for a macro-action still
  running at the episode's end, and the authors' weight initialisation. With all of them
  and ``trace_state="reference"`` this is the authors'-code learner, kept only to
  explain the paper's figures.

Evaluation with the state reset at every decision (``cfg.eval_reset_state``; the
authors' training rollouts act so): :meth:`Learner.reset_each_decision` makes every
``act`` start from the zero state and leave the state unchanged while it is on.

Notes on this implementation
----------------------------
* ``state_dict()`` holds only tensors, Python scalars, strings, lists and dicts (the
  replay's arrays become tensors), so it loads with ``weights_only=True`` as it is.
* ``record`` checks that ``actions`` equal ``next_infos[a]["cur_mac"]`` (a loop that
  passes the ignored actions of running agents would corrupt the replay).
* A macro-action still running at the episode's end is closed there, with its partial
  discounted reward (see :mod:`learners.replay`, "End-of-episode rule").
* Hysteresis (``cfg.hysteresis_form``): ``"scaled_td"`` (the reference) scales a
  negative TD error by h before squaring, ``loss = max(h*delta, delta)^2``, so a negative
  error weighs h^2 (the 0.2 -> 0.4 ramp: 0.04 -> 0.16); ``"weighted_loss"`` weights the
  squared error by h instead (a different, milder learner: 0.2 -> 0.4).
"""

from __future__ import annotations

import abc
import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from learners.networks import Hidden
from learners.replay import EpisodeReplay, TickBatch, _rng_state, _set_rng_state

#: Adam options: the fused kernel (one call for all parameters) where this torch has it on
#: the CPU, else the multi-tensor ("foreach") one; both compute the same update.
ADAM_KW: dict[str, bool] = (
    {"fused": True} if tuple(int(v) for v in torch.__version__.split(".")[:2]) >= (2, 4)
    else {"foreach": True})


def resolve_device(name: str) -> torch.device:
    """The torch device of config ``device``: ``"cpu"``, ``"cuda"`` (ValueError where
    torch sees no GPU) or ``"auto"`` (cuda where available, else cpu)."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device='cuda' was asked but torch.cuda.is_available() is False "
                         f"(torch {torch.__version__}); use device 'cpu' or 'auto'")
    if name not in ("cpu", "cuda"):
        raise ValueError(f"device={name!r} is not allowed; choose one of "
                         "['cpu', 'cuda', 'auto']")
    return torch.device(name)


@dataclass(frozen=True)
class EnvSpec:
    """The shapes a learner needs from an environment (agents in ``possible_agents`` order).

    ``horizon``: the longest episode in ticks (sizes the replay's episode slots).
    """

    agents: tuple[str, ...]
    obs_dims: tuple[int, ...]
    n_actions: tuple[int, ...]
    state_dim: int
    action_kind: str
    horizon: int

    @classmethod
    def from_env(cls, env: Any) -> EnvSpec:
        """Read the spec from a :class:`macmujoco.envs.base.MacroEnv` (or a wrapper of one)."""
        env = getattr(env, "unwrapped", env)
        agents = tuple(env.possible_agents)
        return cls(
            agents=agents,
            obs_dims=tuple(int(np.prod(env.observation_space(a).shape)) for a in agents),
            n_actions=tuple(int(env.action_space(a).n) for a in agents),
            state_dim=int(np.prod(env.state_space.shape)),
            action_kind=str(env.action_kind),
            horizon=int(env.horizon),
        )

    @property
    def n_agents(self) -> int:
        return len(self.agents)


class Learner(abc.ABC):
    """Base of the learners: seeding, replay, ``record``/``end_episode``, checkpoint plumbing.

    Subclasses build their networks in ``_build()`` (called with the torch RNG seeded
    from ``cfg.seed``) and implement ``reset_episode``, ``act``, ``train_step``,
    ``sync_target``, ``_nets_state``/``_load_nets_state`` and ``_load_weights``.
    """

    algo: str = ""

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:
        self.cfg, self.spec = cfg, spec
        self.gamma = float(cfg.gamma)
        self.batch_size, self.trace_len = int(cfg.batch_size), int(cfg.trace_len)
        self.grad_clip = float(cfg.grad_clip)
        self.device = resolve_device(str(cfg.device))
        self.trace_state = str(getattr(cfg, "trace_state", "stored"))
        self.burn_in = int(getattr(cfg, "burn_in", 0))
        self.hysteresis_form = str(getattr(cfg, "hysteresis_form", "scaled_td"))
        #: the replay keeps the acting recurrent states (traces shorter than episodes
        #: under the "stored" rule); else every trace starts from the zero state.
        self.stores_state = self.trace_len > 0 and self.trace_state == "stored"
        #: every decision from the zero state (acting and training).
        self.memoryless = self.trace_state == "memoryless"
        #: the squeezed sequences of a batch are at least this many steps (a seed batch
        #: fixes it, see :mod:`learners.seed_batch`; 0: as long as the batch needs)
        self.squeeze_width = 0
        #: exploring decisions (epsilon > 0) from the zero state ("reference" rule).
        self.explores_memoryless = self.trace_state == "reference"
        #: the authors' code's rules in force (``cfg.authors_rules``).
        self.rules = frozenset(getattr(cfg, "authors_rules", ()))
        #: every ``act`` from the zero state, leaving the state as it is (set by
        #: :meth:`reset_each_decision`, for the reset-state evaluation).
        self.force_from_zero = False
        act_seed, replay_seed, init_seed = np.random.SeedSequence(int(cfg.seed)).generate_state(3)
        self.rng = np.random.default_rng(int(act_seed))
        self.replay = EpisodeReplay(list(spec.obs_dims), list(spec.n_actions),
                                    max_len=spec.horizon, capacity=int(cfg.replay_capacity),
                                    gamma=1.0 if "undiscounted_macro_reward" in self.rules
                                    else self.gamma, seed=int(replay_seed),
                                    hidden_shape=self._state_shape() if self.stores_state
                                    else None)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(init_seed))
            self._build()
        self.updates = 0

    @abc.abstractmethod
    def _build(self) -> None:
        """Implemented by each algorithm."""

    def _state_shape(self) -> tuple[int, int]:
        """Shape of the recurrent state kept per tick: (networks, values per network),
        values = ``h`` then ``c`` for an LSTM, ``h`` for a GRU."""
        k = 2 if self.cfg.rnn_type == "lstm" else 1
        return (self._n_recurrent(), k * int(self.cfg.rnn_hidden))

    @abc.abstractmethod
    def _n_recurrent(self) -> int:
        """Recurrent networks whose state is kept (agents for Dec, 1 for Cen)."""

    @abc.abstractmethod
    def _acting_state(self) -> np.ndarray:
        """[networks, values]: each network's input state at its latest decision."""

    def net_kwargs(self) -> dict[str, Any]:
        """Network sizes from the config (see :class:`learners.networks.RecurrentQNet`)."""
        c = self.cfg
        kw = {"mlp_sizes": tuple(c.mlp_sizes), "rnn_hidden": int(c.rnn_hidden),
              "rnn_type": str(c.rnn_type), "head_size": int(getattr(c, "head_size", 32))}
        if "xavier_init" in self.rules:
            kw["init"] = "xavier"
        return kw

    # ------------------------------------------------------------------ acting
    @abc.abstractmethod
    def reset_episode(self) -> None:
        """Implemented by each algorithm."""

    @abc.abstractmethod
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict],
            epsilon: float) -> dict[str, int]:
        """Implemented by each algorithm."""

    def _from_zero(self, epsilon: float) -> bool:
        """Whether a decision taken with ``epsilon`` starts from the zero state and leaves
        the recurrent state as it is ("memoryless"; "reference" when exploring)."""
        return self.memoryless or self.force_from_zero or \
            (self.explores_memoryless and epsilon > 0)

    @contextlib.contextmanager
    def reset_each_decision(self) -> Iterator[None]:
        """While open, every decision starts from the zero state and leaves the recurrent
        state unchanged (a reactive policy of the latest macro-observation)."""
        before, self.force_from_zero = self.force_from_zero, True
        try:
            yield
        finally:
            self.force_from_zero = before

    # -------------------------------------------------------------- recording
    def record(self, obs: dict[str, np.ndarray], actions: dict[str, int], reward: Any,
               next_obs: dict[str, np.ndarray], terminated: Any, truncated: Any,
               next_infos: dict[str, dict], hidden: np.ndarray | None = None) -> None:
        """Store one tick of joint experience (``reward``/``terminated``/``truncated`` may be
        the env's per-agent dicts or plain values). ``truncated`` needs no storage: an
        episode not terminated is bootstrapped at its end, unless the config's
        ``bootstrap_truncation`` is False, which stores a truncation as a termination."""
        agents = self.spec.agents
        ran = actions_that_ran(agents, actions, next_infos)
        self.replay.add(
            obs=np.concatenate([np.asarray(obs[a], np.float32).ravel() for a in agents]),
            act=ran, reward=float(_first(reward)),
            next_obs=np.concatenate([np.asarray(next_obs[a], np.float32).ravel()
                                     for a in agents]),
            done=np.array([bool(next_infos[a]["mac_done"]) for a in agents]),
            next_mask=np.concatenate([action_mask(next_infos[a], n)
                                      for a, n in zip(agents, self.spec.n_actions)]),
            terminated=bool(_first(terminated))
            or (not self.cfg.bootstrap_truncation and bool(_first(truncated))),
            hidden=(self._acting_state() if hidden is None else hidden)
            if self.stores_state else None)

    def end_episode(self) -> None:
        """Close the current episode in the replay (call once after its last ``record``)."""
        self.replay.end_episode()

    def ready_to_train(self) -> bool:
        """At least ``batch_size`` ticks of complete episodes are stored."""
        return self.replay.n_ticks >= self.batch_size

    def train_step(self, hysteresis: float = 1.0) -> dict[str, float] | None:
        """One gradient update on a sampled batch (None while the replay is too small)."""
        if not self.ready_to_train():
            return None
        b = self.batch()
        loss, stats = self.batch_loss(b, hysteresis)
        self._optimise(loss, self._optimiser())
        return stats

    def batch(self) -> dict[str, Any]:
        """A sampled batch of traces, squeezed (see the algorithm's ``squeeze``)."""
        return self.squeeze(self.replay.sample(self.batch_size, self.trace_len))

    def squeeze_steps(self) -> int:
        """The fewest kept ticks of a squeezed batch: ``burn_in + 1``, or
        :attr:`squeeze_width` where that is more."""
        return max(self.burn_in + 1, self.squeeze_width)

    @abc.abstractmethod
    def squeeze(self, tb: TickBatch) -> dict[str, Any]:
        """Implemented by each algorithm."""

    @abc.abstractmethod
    def batch_loss(self, b: dict[str, Any], hysteresis: float
                   ) -> tuple[torch.Tensor, dict[str, float]]:
        """Implemented by each algorithm: the loss to minimise on batch ``b`` and its
        statistics (``"loss"``: the loss per network, as logged)."""

    @abc.abstractmethod
    def _optimiser(self) -> torch.optim.Optimizer:
        """Implemented by each algorithm."""

    def start_state(self, rows: np.ndarray, n: int) -> torch.Tensor | None:
        """The stored acting state at ring ``rows`` ([n * B], network-major) as
        [n, B, values] (None: the zero state, when the replay keeps none)."""
        if not self.stores_state:
            return None
        B = len(rows) // n
        h = self.replay.hidden[rows.reshape(n, B), np.arange(n)[:, None]]   # [n, B, S]
        return torch.from_numpy(h).to(self.device)

    @abc.abstractmethod
    def sync_target(self) -> None:
        """Implemented by each algorithm."""

    # ------------------------------------------------------------ checkpoints
    @abc.abstractmethod
    def _nets_state(self) -> dict:
        """Implemented by each algorithm."""

    @abc.abstractmethod
    def _load_nets_state(self, d: dict) -> None:
        """Implemented by each algorithm."""

    def state_dict(self) -> dict:
        """Everything needed to resume exactly (``torch.load(weights_only=True)``-safe)."""
        return {"algo": self.algo, "nets": self._nets_state(), "rng": _rng_state(self.rng),
                "replay": self.replay.state_dict(), "updates": self.updates}

    def load_state_dict(self, d: dict) -> None:
        self._check_algo(d)
        self._load_nets_state(d["nets"])
        _set_rng_state(self.rng, d["rng"])
        self.replay.load_state_dict(d["replay"])
        self.updates = int(d["updates"])

    def load_weights(self, d: dict) -> None:
        """Start from the network weights of a saved :meth:`state_dict` ``d``: the online
        and target networks only (not the optimiser, replay, RNG or counters)."""
        self._check_algo(d)
        try:
            self._load_weights(d["nets"])
        except RuntimeError as exc:  # torch: missing keys / size mismatch
            raise ValueError(f"the saved {self.algo} networks do not fit this learner's "
                             f"(network sizes or env dimensions differ): {exc}") from None

    def acting_weights(self) -> dict[str, np.ndarray]:
        """The online network's parameters as CPU NumPy arrays: all that acting needs
        (what a collector worker loads with :meth:`load_acting_weights`)."""
        return {k: v.detach().cpu().numpy().copy()
                for k, v in self._online_net().state_dict().items()}

    def load_acting_weights(self, w: dict[str, np.ndarray]) -> None:
        """Load :meth:`acting_weights` (of a learner of the same shapes) into the online
        network (the target, optimiser, replay and RNG are left alone)."""
        self._online_net().load_state_dict(
            {k: torch.from_numpy(np.asarray(v)) for k, v in w.items()})

    @abc.abstractmethod
    def _online_net(self) -> torch.nn.Module:
        """The network that acts (implemented by each algorithm)."""

    def _check_algo(self, d: dict) -> None:
        if d.get("algo") != self.algo:
            raise ValueError(f"state of algo {d.get('algo')!r} cannot load into a "
                             f"{self.algo!r} learner")

    @abc.abstractmethod
    def _load_weights(self, nets: dict) -> None:
        """Load the online and target networks from ``state_dict()["nets"]``."""

    # ----------------------------------------------------------------- helpers
    def _optimise(self, loss: torch.Tensor, optimiser: torch.optim.Optimizer) -> None:
        """One Adam step, with gradient-norm clipping (``grad_clip`` > 0) per network."""
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        if self.grad_clip > 0:
            self._clip_gradients(self.grad_clip)
        optimiser.step()
        self.updates += 1

    @abc.abstractmethod
    def _clip_gradients(self, max_norm: float) -> None:
        """Implemented by each algorithm."""

    def _explore_or_greedy(self, q: torch.Tensor, allowed: np.ndarray, epsilon: float,
                           rng: np.random.Generator | None = None) -> int:
        """Epsilon-greedy index over the ``allowed`` entries of ``q`` (1-D); the draws come
        from ``rng`` (default: the training stream); ``epsilon <= 0`` draws nothing."""
        explored = explore_draw(allowed, epsilon, self.rng if rng is None else rng)
        if explored is not None:
            return explored
        return int(torch.where(torch.from_numpy(allowed), q, -torch.inf).argmax())


def explore_draw(allowed: np.ndarray, epsilon: float, rng: np.random.Generator) -> int | None:
    """Epsilon-greedy's random branch: with probability ``epsilon`` a uniform index among
    the ``allowed`` entries (two draws from ``rng``), else None (take the greedy one);
    ``epsilon <= 0`` draws nothing."""
    if epsilon > 0 and rng.random() < epsilon:
        idx = np.flatnonzero(allowed)
        return int(idx[rng.integers(len(idx))])
    return None


HYSTERESIS_FORMS = ("scaled_td", "weighted_loss")


def hysteretic_square(td: torch.Tensor, hysteresis: float,
                      form: str = "scaled_td") -> torch.Tensor:
    """The per-sample hysteretic squared TD error (``td = y - Q``).

    * ``"scaled_td"`` (the reference): ``max(h * td, td)^2``: a negative error is scaled
      by h before squaring, so it weighs ``h**2`` (h = 0.2 -> 0.04);
    * ``"weighted_loss"``: ``h * td^2`` for a negative error (it weighs h).

    Positive and zero errors weigh 1 in both; h = 1 is plain squared error.
    """
    if form == "scaled_td":
        return torch.maximum(hysteresis * td, td).square()
    if form == "weighted_loss":
        w = torch.where(td.detach() < 0, torch.full_like(td, hysteresis), torch.ones_like(td))
        return w * td.square()
    raise ValueError(f"hysteresis_form={form!r} is not allowed; choose one of "
                     f"{list(HYSTERESIS_FORMS)}")


def hysteretic_weight(td: torch.Tensor, hysteresis: float,
                      form: str = "scaled_td") -> torch.Tensor:
    """The factor on the squared error of each sample: ``h**2`` (``"scaled_td"``) or h
    (``"weighted_loss"``) where ``td`` is negative, 1 elsewhere."""
    neg = hysteresis ** 2 if form == "scaled_td" else hysteresis
    if form not in HYSTERESIS_FORMS:
        raise ValueError(f"hysteresis_form={form!r} is not allowed; choose one of "
                         f"{list(HYSTERESIS_FORMS)}")
    return torch.where(td < 0, torch.full_like(td, neg), torch.ones_like(td))


def masked_argmax(q: torch.Tensor, allowed: torch.Tensor) -> torch.Tensor:
    """``argmax`` over the last axis restricted to ``allowed`` (bool, same shape)."""
    return q.masked_fill(~allowed, -torch.inf).argmax(-1)


def semi_mdp_double_q_loss(q_now: torch.Tensor, q_next: torch.Tensor, q_next_target: torch.Tensor,
                           act: torch.Tensor, ret: torch.Tensor, tau: torch.Tensor,
                           boot: torch.Tensor, allowed_next: torch.Tensor, valid: torch.Tensor,
                           gamma: float, hysteresis: float, form: str = "scaled_td"
                           ) -> tuple[torch.Tensor, dict[str, float]]:
    """Per-sample losses of eq. 2 (Dec) and eq. 4-6 (Cen) over a squeezed batch.

    ``q_now`` [..., K, A]: the online Q at each kept tick's decision (with gradient);
    ``q_next``/``q_next_target`` [..., K, A]: online/target Q at the next decision (see
    :func:`squeezed_q`); per kept tick [..., K]: ``act`` the (joint) macro-action taken,
    ``ret`` the discounted reward ``r^c`` over it, ``tau`` its duration (ticks), ``boot``
    0 after termination, ``valid``; ``allowed_next`` [..., K, A] restricts the
    next-action argmax (action masks; agents still running held to their macro-action
    where the target asks for it).

    ``y = r^c + boot * gamma^tau * Q^-(h', argmax_{m' allowed} Q(h', m'))`` (Double DQN);
    returns the hysteretic squared error of ``delta = y - Q(h, m)`` times ``valid``
    [..., K] (:func:`hysteretic_square`, ``form``; the caller averages) and statistics.
    """
    q_taken = q_now.gather(-1, act.unsqueeze(-1)).squeeze(-1)
    with torch.no_grad():
        best = masked_argmax(q_next.detach(), allowed_next)
        q_next_val = q_next_target.gather(-1, best.unsqueeze(-1)).squeeze(-1)
        y = ret + boot * gamma ** tau * q_next_val
    td = y - q_taken
    n = valid.sum().clamp(min=1)
    stats = {"q": float((q_taken.detach() * valid).sum() / n),
             "td_abs": float((td.detach().abs() * valid).sum() / n),
             "samples": float(valid.sum())}
    return hysteretic_square(td, hysteresis, form) * valid, stats


def split_state(h: torch.Tensor | None, rnn_type: str) -> Any:
    """A stored state ``[..., values]`` as the network's recurrent state: ``(h, c)`` for
    an LSTM (values = ``h`` then ``c``), ``h`` for a GRU; None stays None (zero state)."""
    if h is None:
        return None
    if rnn_type == "lstm":
        a, b = h.chunk(2, -1)
        return a.contiguous(), b.contiguous()
    return h.contiguous()


def join_state(h: Any, size: int) -> np.ndarray:
    """A network's recurrent state (None = zero) as values ``[..., size]`` (``h`` then ``c``)."""
    if h is None:
        return np.zeros(size, np.float32)
    parts = h if isinstance(h, tuple) else (h,)
    return torch.cat([p.reshape(-1) for p in parts]).cpu().numpy()


def unroll(net: torch.nn.Module, x: torch.Tensor, h0: Any, burn_in: int,
           memoryless: bool = False) -> torch.Tensor:
    """Q over the steps ``burn_in..`` of the squeezed sequence ``x`` [..., K+1, D] from
    the start state ``h0``: the first ``burn_in`` steps only advance the state (no
    gradient flows through them). ``memoryless``: every step from the zero state."""
    if memoryless:
        return each_step_from_zero(net, x)
    if burn_in <= 0:
        return net(x, h0)[0]
    with torch.no_grad():
        _, h = net(x[..., :burn_in, :], h0)
    return net(x[..., burn_in:, :], h)[0]


def squeezed_q(online: Any, target: Any, x: torch.Tensor, h0: Any, burn_in: int,
               memoryless: bool = False, next_from_zero: bool = False
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The Q-values eq. 2/4 needs over squeezed inputs ``x`` [..., K+1, D]: the online Q
    at the K kept decisions (with gradient) and the online and target Q at the next
    decision of each (no gradient), each [..., K - burn_in, A].

    The paper's rule: one pass of each network over ``x`` from ``h0`` (:func:`unroll`),
    step k + 1 giving the next-state values of step k, so the next state carries the
    whole history. ``next_from_zero`` (the authors' code, rule "next_state_from_zero"):
    the decisions from one pass over ``x[..., :-1]`` and the next states from another
    over ``x[..., 1:]``, both from the zero state (no burn-in): the next state of kept
    tick j sees the j observations z'_0..z'_{j-1}, at j = 0 the memoryless Q of z'_0.
    """
    if next_from_zero:
        q_now = unroll(online, x[..., :-1, :], None, 0)
        with torch.no_grad():
            q_next = unroll(online, x[..., 1:, :], None, 0)
            q_next_target = unroll(target, x[..., 1:, :], None, 0)
        return q_now, q_next, q_next_target
    q = unroll(online, x, h0, burn_in, memoryless)
    with torch.no_grad():
        q_target = unroll(target, x, h0, burn_in, memoryless)
    return q[..., :-1, :], q[..., 1:, :], q_target[..., 1:, :]


def each_step_from_zero(net: torch.nn.Module, x: torch.Tensor) -> torch.Tensor:
    """Q [..., B, T, A] of the sequences ``x`` [..., B, T, D] with every step run alone
    from the zero state (the ``"memoryless"`` rule): the B * T steps as sequences of one."""
    q = net(x.flatten(-3, -2).unsqueeze(-2))[0]
    return q.reshape(*x.shape[:-1], q.shape[-1])


def actions_that_ran(agents: tuple[str, ...], actions: dict[str, int],
                     next_infos: dict[str, dict]) -> np.ndarray:
    """The macro-actions that ran this tick (``next_infos[a]["cur_mac"]``) as int64 [agents];
    ValueError where ``actions`` (what ``record`` was handed) differ from them (a loop that
    passes the ignored actions of running agents would corrupt what is stored)."""
    ran = np.array([int(next_infos[a]["cur_mac"]) for a in agents], np.int64)
    sent = np.array([int(actions[a]) for a in agents], np.int64)
    if not np.array_equal(ran, sent):
        raise ValueError(f"record(actions={dict(zip(agents, sent.tolist()))}) must be what "
                         f"ran this tick, next_infos cur_mac={dict(zip(agents, ran.tolist()))}")
    return ran


def _first(v: Any) -> Any:
    """The value of a per-agent dict (all agents share it), or ``v`` itself."""
    return next(iter(v.values())) if isinstance(v, dict) else v


def action_mask(info: dict, n: int) -> np.ndarray:
    """An agent's ``infos["action_mask"]`` as bool [n] (all allowed when absent)."""
    m = info.get("action_mask")
    return np.ones(n, bool) if m is None else np.asarray(m).astype(bool).reshape(n)


def to_tensors(device: torch.device, **arrays: np.ndarray) -> dict[str, torch.Tensor]:
    """numpy -> torch for a squeezed batch: ``x``/``ret``/``tau``/``boot`` as float32,
    the others (``act`` long, ``allowed_next``/``valid`` bool) keep their dtype."""
    out = {}
    for k, v in arrays.items():
        t = torch.from_numpy(np.ascontiguousarray(v))
        if k in ("x", "ret", "tau", "boot"):
            t = t.float()
        out[k] = t.to(device)
    return out


def save_hidden(h: Hidden | None) -> Any:
    """A recurrent state as None, a tensor or a list of tensors (checkpoint-safe copy)."""
    if h is None:
        return None
    return [t.clone() for t in h] if isinstance(h, tuple) else h.clone()


def load_hidden(h: Any) -> Hidden | None:
    if h is None:
        return None
    return tuple(t.clone() for t in h) if isinstance(h, (list, tuple)) else h.clone()
