"""What every learner shares: :class:`EnvSpec`, the :class:`Learner` base and :func:`make_learner`.

The algorithms live one per module: :mod:`learners.dec_hddrqn` (Dec-HDDRQN with
Mac-CERTs, paper eq. 1-2), :mod:`learners.cen_ddrqn` (Cen-DDRQN with Mac-JERTs,
eq. 3-6) and :mod:`learners.dec_hdrqn` (the primitive-action Dec-HDRQN baseline).

Learner interface (agreed between the two learner engineers; both must follow it)
==================================================================================

Files: ``learners/config.py`` (owned by the TRAINING engineer, committed first, within
~15 min) defines a flat dataclass ``Config`` with validation (unknown field or wrong type
-> ValueError naming the field and the expected type/allowed values), YAML loading
(``Config.from_yaml(path)``), overrides from ``key=value`` strings and CLI flags. Fields
(at least): ``env`` (str, e.g. "BoxPushing-v0"), ``backend`` ("mujoco"|"abstract"),
``grid_size`` (int|None), ``env_options`` (dict), ``algo``
("dec-hddrqn"|"cen-ddrqn"|"cen-ddrqn-uncond"|"dec-hdrqn"), ``episodes``, ``seed``,
``gamma``, ``lr``, ``batch_size`` (traces per batch), ``trace_len`` (ticks per trace;
0 = whole episodes), ``replay_capacity`` (in ticks stored), ``train_every`` (ticks),
``target_update_every`` (ticks), ``eps_start``, ``eps_end``, ``eps_decay_episodes``,
``hysteresis_start``, ``hysteresis_end`` (the hysteretic factor: the multiplier on the
learning rate for negative TD errors; 1.0 = none; the schedule from DOMAINS.md: 0.2 -> 0.4
over the eps decay span for Dec), ``mlp_sizes`` (tuple, e.g. (32, 32) before the RNN; the
output head has ``head_size``=32), ``rnn_hidden`` (e.g. 64), ``rnn_type``
("lstm"|"gru"), ``grad_clip`` (float, 0 = off), ``eval_every`` (episodes, 10),
``eval_episodes``, ``checkpoint_every`` (episodes), ``horizon`` (int|None = env default),
``torch_threads`` (1), ``device`` ("cpu").

``learners/base.py`` + algorithm modules (owned by the ALGORITHMS engineer):

- ``EnvSpec.from_env(env)`` -> agents, obs_dims, n_actions, state_dim, action_kind
  ("macro"|"primitive").
- ``make_learner(cfg: Config, spec: EnvSpec) -> Learner`` dispatching on ``cfg.algo``.
- ``Learner`` methods (the training loop calls only these):

  - ``reset_episode() -> None``: new episode: recurrent states to zero.
  - ``act(obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float) ->
    dict[str, int]``: epsilon-greedy (greedy when epsilon == 0). Uses the learner's own
    torch/numpy RNG (seeded). Recurrent-state rule, the SAME in acting, training and
    evaluation: an agent's (Dec) or the joint (Cen) recurrent state advances only at its
    decision points (ticks where it reads a new macro-observation, i.e.
    ``infos[agent]["mac_done"]`` from the previous step/reset), exactly as the squeezed
    training sequences see it. For Cen, the conditional restriction applies when acting:
    agents whose macro-action is still running keep it (their component of the joint
    action is fixed) and the argmax is over the others. Agents not ready get any valid
    action (the env ignores it): send their ``cur_mac``.
  - ``record(obs, actions, reward, next_obs, terminated, truncated, next_infos) ->
    None``: store one tick of joint experience into the learner's replay (actions = what
    ran this tick, i.e. ``next_infos[a]["cur_mac"]``; per-agent ``mac_done`` from
    next_infos); ``end_episode()`` closes the episode in the replay.
  - ``train_step(hysteresis: float) -> dict[str, float] | None``: one gradient update
    from a sampled batch (None if the replay has too little data); returns at least
    {"loss": ...}.
  - ``sync_target() -> None``: copy online -> target network(s).
  - ``state_dict() -> dict`` / ``load_state_dict(d) -> None``: networks, target networks,
    optimisers, the learner's RNG states and replay contents (numpy arrays / tensors /
    python scalars only, so ``torch.save`` + ``torch.load(weights_only=True)``
    round-trips; replay included so that resume is exact).
  - ``greedy_policy()`` or equivalent used by evaluation: evaluation calls ``act(...,
    epsilon=0.0)`` after ``reset_episode()`` on a separate learner state? -> To keep the
    training recurrent state intact, evaluation uses ``learner.act(...)`` only between
    episodes (the loop evaluates after an episode ends, then calls reset_episode() before
    the next training episode), so a single recurrent state is fine.

Notes on this implementation
----------------------------
* ``state_dict()`` holds only tensors, Python scalars, strings, lists and dicts (the
  replay's arrays become tensors), so it loads with ``weights_only=True`` as it is.
* ``record`` checks that ``actions`` equal ``next_infos[a]["cur_mac"]`` (a loop that
  passes the ignored actions of running agents would corrupt the replay).
* A macro-action still running at the episode's end is closed there, with its partial
  discounted reward (see :mod:`learners.replay`, "End-of-episode rule").
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from learners.networks import Hidden
from learners.replay import EpisodeReplay, _rng_state, _set_rng_state

#: Adam options: the fused kernel (one call for all parameters) where this torch has it on
#: the CPU, else the multi-tensor ("foreach") one; both compute the same update.
ADAM_KW: dict[str, bool] = (
    {"fused": True} if tuple(int(v) for v in torch.__version__.split(".")[:2]) >= (2, 4)
    else {"foreach": True})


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
        self.device = torch.device(cfg.device)
        act_seed, replay_seed, init_seed = np.random.SeedSequence(int(cfg.seed)).generate_state(3)
        self.rng = np.random.default_rng(int(act_seed))
        self.replay = EpisodeReplay(list(spec.obs_dims), list(spec.n_actions),
                                    max_len=spec.horizon, capacity=int(cfg.replay_capacity),
                                    gamma=self.gamma, seed=int(replay_seed))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(init_seed))
            self._build()
        self.updates = 0

    @abc.abstractmethod
    def _build(self) -> None:
        """Implemented by each algorithm."""

    def net_kwargs(self) -> dict[str, Any]:
        """Network sizes from the config (see :class:`learners.networks.RecurrentQNet`)."""
        c = self.cfg
        return {"mlp_sizes": tuple(c.mlp_sizes), "rnn_hidden": int(c.rnn_hidden),
                "rnn_type": str(c.rnn_type), "head_size": int(getattr(c, "head_size", 32))}

    # ------------------------------------------------------------------ acting
    @abc.abstractmethod
    def reset_episode(self) -> None:
        """Implemented by each algorithm."""

    @abc.abstractmethod
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict],
            epsilon: float) -> dict[str, int]:
        """Implemented by each algorithm."""

    # -------------------------------------------------------------- recording
    def record(self, obs: dict[str, np.ndarray], actions: dict[str, int], reward: Any,
               next_obs: dict[str, np.ndarray], terminated: Any, truncated: Any,
               next_infos: dict[str, dict]) -> None:
        """Store one tick of joint experience (``reward``/``terminated``/``truncated`` may be
        the env's per-agent dicts or plain values). ``truncated`` needs no storage: an
        episode not terminated is bootstrapped at its end, unless the config's
        ``bootstrap_truncation`` is False, which stores a truncation as a termination."""
        agents = self.spec.agents
        ran = np.array([int(next_infos[a]["cur_mac"]) for a in agents], np.int64)
        sent = np.array([int(actions[a]) for a in agents], np.int64)
        if not np.array_equal(ran, sent):
            raise ValueError(f"record(actions={dict(zip(agents, sent.tolist()))}) must be what "
                             f"ran this tick, next_infos cur_mac={dict(zip(agents, ran.tolist()))}")
        self.replay.add(
            obs=np.concatenate([np.asarray(obs[a], np.float32).ravel() for a in agents]),
            act=ran, reward=float(_first(reward)),
            next_obs=np.concatenate([np.asarray(next_obs[a], np.float32).ravel()
                                     for a in agents]),
            done=np.array([bool(next_infos[a]["mac_done"]) for a in agents]),
            next_mask=np.concatenate([action_mask(next_infos[a], n)
                                      for a, n in zip(agents, self.spec.n_actions)]),
            terminated=bool(_first(terminated))
            or (not self.cfg.bootstrap_truncation and bool(_first(truncated))))

    def end_episode(self) -> None:
        """Close the current episode in the replay (call once after its last ``record``)."""
        self.replay.end_episode()

    def ready_to_train(self) -> bool:
        """At least ``batch_size`` ticks of complete episodes are stored."""
        return self.replay.n_ticks >= self.batch_size

    @abc.abstractmethod
    def train_step(self, hysteresis: float = 1.0) -> dict[str, float] | None:
        """Implemented by each algorithm."""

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

    def _explore_or_greedy(self, q: torch.Tensor, allowed: np.ndarray, epsilon: float) -> int:
        """Epsilon-greedy index over the ``allowed`` entries of ``q`` (1-D)."""
        explore = self.rng.random() < epsilon
        if explore:
            idx = np.flatnonzero(allowed)
            return int(idx[self.rng.integers(len(idx))])
        return int(torch.where(torch.from_numpy(allowed), q, -torch.inf).argmax())


def hysteretic_weight(td: torch.Tensor, hysteresis: float) -> torch.Tensor:
    """Hysteretic learning as a per-sample loss weight: ``hysteresis`` (the smaller rate
    beta/alpha) where the TD error ``y - Q`` is negative, 1 where it is positive or zero."""
    return torch.where(td < 0, torch.full_like(td, hysteresis), torch.ones_like(td))


def masked_argmax(q: torch.Tensor, allowed: torch.Tensor) -> torch.Tensor:
    """``argmax`` over the last axis restricted to ``allowed`` (bool, same shape)."""
    return q.masked_fill(~allowed, -torch.inf).argmax(-1)


def semi_mdp_double_q_loss(q: torch.Tensor, q_target: torch.Tensor, act: torch.Tensor,
                           ret: torch.Tensor, tau: torch.Tensor, boot: torch.Tensor,
                           allowed_next: torch.Tensor, valid: torch.Tensor, gamma: float,
                           hysteresis: float) -> tuple[torch.Tensor, dict[str, float]]:
    """Per-sample losses of eq. 2 (Dec) and eq. 4-6 (Cen) over a squeezed batch.

    ``q``/``q_target`` [..., K+1, A]: online/target Q over the squeezed inputs (one pass,
    so step k+1 carries the history of step k); per kept tick [..., K]: ``act`` the
    (joint) macro-action taken, ``ret`` the discounted reward ``r^c`` over it, ``tau``
    its duration (ticks), ``boot`` 0 after termination, ``valid``; ``allowed_next``
    [..., K, A] restricts the next-action argmax (action masks; agents still running
    held to their macro-action where the target asks for it).

    ``y = r^c + boot * gamma^tau * Q^-(h', argmax_{m' allowed} Q(h', m'))`` (Double DQN);
    returns ``w * (y - Q(h, m))^2 * valid`` [..., K] with the hysteretic weight ``w``
    (the caller averages) and statistics.
    """
    q_taken = q[..., :-1, :].gather(-1, act.unsqueeze(-1)).squeeze(-1)
    with torch.no_grad():
        best = masked_argmax(q[..., 1:, :].detach(), allowed_next)
        q_next = q_target[..., 1:, :].gather(-1, best.unsqueeze(-1)).squeeze(-1)
        y = ret + boot * gamma ** tau * q_next
    td = y - q_taken
    w = hysteretic_weight(td.detach(), hysteresis) * valid
    n = valid.sum().clamp(min=1)
    stats = {"q": float((q_taken.detach() * valid).sum() / n),
             "td_abs": float((td.detach().abs() * valid).sum() / n),
             "samples": float(valid.sum())}
    return w * td.square(), stats


def make_learner(cfg: Any, spec: EnvSpec) -> Learner:
    """The learner named by ``cfg.algo``: ``"dec-hddrqn"``, ``"cen-ddrqn"`` (conditional
    target, eq. 6), ``"cen-ddrqn-uncond"`` (eq. 5) or ``"dec-hdrqn"`` (primitive actions)."""
    from learners.cen_ddrqn import CenDDRQN
    from learners.dec_hddrqn import DecHDDRQN
    from learners.dec_hdrqn import DecHDRQN

    table = {
        "dec-hddrqn": lambda: DecHDDRQN(cfg, spec),
        "cen-ddrqn": lambda: CenDDRQN(cfg, spec, target="conditional"),
        "cen-ddrqn-uncond": lambda: CenDDRQN(cfg, spec, target="unconditional"),
        "dec-hdrqn": lambda: DecHDRQN(cfg, spec),
    }
    if cfg.algo not in table:
        raise ValueError(f"algo={cfg.algo!r} is not allowed; choose one of {sorted(table)}")
    return table[cfg.algo]()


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
