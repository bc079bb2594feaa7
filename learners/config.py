"""The flat training configuration shared by every learner, the training loop and the CLI.

:class:`Config` is one dataclass of plain fields (no nesting except ``env_options``),
validated on construction: an unknown field, a value of the wrong type or a value out of
range raises a :class:`ValueError` that names the field and what is allowed. Configs come
from YAML files (:meth:`Config.from_yaml`; a preset name such as ``"boxpushing_dec"``
is looked up in ``learners/presets/``), from ``key=value`` override strings
(:meth:`Config.with_overrides`) and are written back with :meth:`Config.to_yaml`.

Units: ``*_every``/``*_len``/``replay_capacity``/``horizon`` in ticks (decision steps)
unless the name says episodes.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

#: the on-policy macro-action actor-critics (NeurIPS 2022; ../shared/ACTOR_CRITIC.md):
#: no replay, one update per ``train_freq`` fresh episodes (see learners.actor_critic).
ACTOR_CRITIC_ALGOS = ("mac-iac", "mac-cac", "mac-naive-iacc", "mac-iaicc", "mac-iaisc",
                      "mac-naive-iasc")
#: decentralised Q-nets trained with a centralised Q-net's targets (ICRA 2020).
MACDEC_ALGOS = ("macdec-ddrqn", "parallel-macdec-ddrqn")
ALGOS = ("dec-hddrqn", "cen-ddrqn", "cen-ddrqn-uncond", "dec-hdrqn", *ACTOR_CRITIC_ALGOS,
         *MACDEC_ALGOS)
#: the replay learners' options, which an actor-critic refuses when set away from their
#: defaults (it has no replay, no per-tick updates, no hysteresis, no gradient clipping).
REPLAY_OPTIONS = ("batch_size", "trace_len", "trace_state", "burn_in", "replay_capacity",
                  "train_every", "target_update_every", "hysteresis_start", "hysteresis_end",
                  "hysteresis_form", "grad_clip")
#: the actor-critics' own options, which the replay learners refuse away from their defaults.
ACTOR_CRITIC_OPTIONS = ("train_freq", "critic_lr", "n_step", "target_update_episodes",
                        "critic_rnn_hidden")
BACKENDS = ("mujoco", "abstract")
RNN_TYPES = ("lstm", "gru")
#: where a training trace shorter than its episode starts its recurrent state
#: ("memoryless": every decision from the zero state, acting and training alike;
#: "reference": the reference code's three rules at once, inconsistent by design).
TRACE_STATES = ("stored", "zero", "memoryless", "reference")
#: the authors' code's own learning rules (AUTHORS_DEC_LEARNER.md, sections 1, 2, 3 and 5),
#: each a departure from the paper's equations that ``authors_rules`` switches on alone
#: (section 4, the replay's size, is ``replay_capacity``):
#: "next_state_from_zero" (1): the online Q of a squeezed sequence and its next-state
#: values come from two passes, each from the zero state ([z_0, z'_0, ...] and
#: [z'_0, z'_1, ...]), so the next state at position j sees j observations, not j + 1;
#: "undiscounted_macro_reward" (2): r^c is the plain sum of a macro-action's rewards and
#: the bootstrap is discounted by one gamma whatever the duration (not gamma^tau);
#: "drop_unfinished" (3): a macro-action still running when the episode ends gives no
#: sample (the paper's learner closes it with its partial reward);
#: "xavier_init" (5): linear weights Xavier-uniform with gain sqrt(2) (the output layer
#: gain 1) and zero biases, as the authors' networks start.
AUTHORS_RULES = ("next_state_from_zero", "undiscounted_macro_reward", "drop_unfinished",
                 "xavier_init")
#: the learners the authors' rules are written for (the decentralised ones).
AUTHORS_RULE_ALGOS = ("dec-hddrqn", "dec-hdrqn")
#: how the hysteretic factor h enters the loss (see learners.base.hysteretic_square).
HYSTERESIS_FORMS = ("scaled_td", "weighted_loss")
#: the hysteresis ramp of each algorithm when the config leaves it out (None): the
#: authors' 0.2 -> 0.4 for the decentralised learners, none (1.0) for Cen-DDRQN.
DEFAULT_HYSTERESIS = {"dec-hddrqn": (0.2, 0.4), "dec-hdrqn": (0.2, 0.4),
                      "cen-ddrqn": (1.0, 1.0), "cen-ddrqn-uncond": (1.0, 1.0),
                      **{a: (1.0, 1.0) for a in ACTOR_CRITIC_ALGOS + MACDEC_ALGOS}}
#: the learner's torch device; "auto" = cuda where torch sees a GPU, else cpu.
DEVICES = ("cpu", "cuda", "auto")
#: how collector workers (``num_envs`` > 1) run: reproducible rounds, or as fast as they can.
COLLECT_MODES = ("sync", "async")

#: algorithms whose agents act with primitive actions (every tick is a decision point).
PRIMITIVE_ALGOS = ("dec-hdrqn",)

PRESET_DIR = Path(__file__).resolve().parent / "presets"


@dataclass(frozen=True)
class Config:
    """All settings of one training run (see DOMAINS.md, "Learner settings")."""

    # --- environment
    env: str = "BoxPushing-v0"
    backend: str = "abstract"
    grid_size: int | None = 4
    #: extra keyword arguments for ``macmujoco.make`` (e.g. ``{"turtlebot_speed": 0.8}``).
    env_options: dict = field(default_factory=dict)
    #: episode length in ticks; None = the domain's default.
    horizon: int | None = None

    # --- algorithm and run length
    algo: str = "dec-hddrqn"
    episodes: int = 2000
    seed: int = 0

    # --- optimisation
    gamma: float = 0.95
    lr: float = 1e-3
    #: traces per batch.
    batch_size: int = 32
    #: ticks per sampled trace; 0 = whole episodes (each starts at its episode's start
    #: from the zero state, as acting does: exact).
    trace_len: int = 4
    #: the recurrent state a trace shorter than its episode starts from: "stored" = the
    #: state each network held when acting at the trace's first decision, kept in the
    #: replay (R2D2; training then computes the acting Q-values); "zero" = the zero
    #: state mid-episode, as the reference does (trained nearly memoryless, acts with
    #: memory; no effect with trace_len 0); "memoryless" = every decision's Q from the
    #: zero state, when acting, evaluating and training (the reference's exploration
    #: rollouts made consistent: a reactive policy of the latest macro-observation);
    #: "reference" = the reference code as it runs: exploring acts (epsilon > 0) from the
    #: zero state at every decision, traces from the zero state, greedy acts (epsilon 0,
    #: evaluation) carry the state through the episode. It breaks the one-rule
    #: requirement of DOMAINS.md on purpose, to check our learner against the
    #: reference's own behaviour; never a default.
    trace_state: str = "stored"
    #: the authors' code's rules to follow instead of the paper's equations (a subset of
    #: AUTHORS_RULES, any order; empty = none, the default): kept only to explain the
    #: paper's figures, each one alone so that they can be ablated one at a time.
    authors_rules: tuple[str, ...] = ()
    #: decision points at the start of each trace (per agent for Dec, joint for Cen) that
    #: only advance the recurrent state from its start value: no loss, no gradient.
    burn_in: int = 0
    #: replay size in ticks of joint experience (one trace start per tick, as the
    #: reference counts it), whatever the episode lengths: the oldest whole episode is
    #: dropped to make room, so a full replay holds between replay_capacity - horizon + 1
    #: and replay_capacity ticks. Must be at least the horizon.
    replay_capacity: int = 100_000
    #: ticks between gradient updates.
    train_every: int = 5
    #: ticks between target-network syncs.
    target_update_every: int = 5000
    #: gradient-norm clip (0 = off).
    grad_clip: float = 0.0
    #: how the horizon (truncation) is learnt: True = a time limit, the last tick
    #: bootstraps from the last observation; False = the end of a finite-horizon task,
    #: the last tick's target is its reward alone (as after termination). False suits
    #: gamma = 1 tasks whose observations do not show the time (Warehouse): bootstrapping
    #: there values the horizon as if the -1 per tick went on for ever.
    bootstrap_truncation: bool = True

    # --- the actor-critics (ACTOR_CRITIC_ALGOS; the replay learners refuse these)
    #: fresh training episodes per update (the authors' n_env); with num_envs K > 1 a
    #: collection round (round_episodes, default K) must divide it.
    train_freq: int = 1
    #: the critic's Adam learning rate (the actor's is ``lr``).
    critic_lr: float = 3e-3
    #: macro-steps of the critic's return (0 or 1: the one-step target); near the episode
    #: end it falls back to the Monte-Carlo return.
    n_step: int = 1
    #: training episodes between copies of the critic into its target.
    target_update_episodes: int = 32
    #: the critic's recurrent size; null = rnn_hidden.
    critic_rnn_hidden: int | None = None

    # --- MacDec-DDRQN (MACDEC_ALGOS; the other learners refuse these)
    #: the centralised Q-net's recurrent size; null = rnn_hidden (ICRA: 64 beside 32).
    cen_rnn_hidden: int | None = None
    #: explore with the centralised Q's conditional argmax (else decentralised
    #: epsilon-greedy); the parallel variant explores both ways, one buffer each.
    cen_explore: bool = True

    # --- exploration and hysteresis (held for ``eps_hold_episodes`` episodes, then
    # linear over ``eps_decay_episodes`` episodes)
    eps_start: float = 1.0
    eps_end: float = 0.1
    eps_decay_episodes: int = 4000
    #: episodes at ``eps_start`` (and ``hysteresis_start``) before the decay begins.
    eps_hold_episodes: int = 0
    #: hysteretic factor h on negative TD errors (1.0 = none); null = the algorithm's
    #: default (DEFAULT_HYSTERESIS: 0.2 -> 0.4 for Dec, none for Cen).
    hysteresis_start: float | None = None
    hysteresis_end: float | None = None
    #: "scaled_td" (the reference): loss = max(h*delta, delta)^2, a negative TD error
    #: weighs h^2 (0.2 -> 0.4 means 0.04 -> 0.16); "weighted_loss": h * delta^2, it
    #: weighs h.
    hysteresis_form: str = "scaled_td"

    # --- networks: MLP(mlp_sizes) -> RNN(rnn_hidden) -> MLP(head_size) -> Q(actions)
    mlp_sizes: tuple = (32, 32)
    rnn_hidden: int = 64
    rnn_type: str = "lstm"
    head_size: int = 32

    # --- evaluation, checkpoints, resources
    #: training episodes between evaluations.
    eval_every: int = 10
    #: greedy episodes per evaluation.
    eval_episodes: int = 1
    #: also evaluate every time with the recurrent state reset at every decision (the
    #: acting rule of the authors' training rollouts): metrics column ``eval_return_reset``
    #: beside ``eval_return`` (the state carried through the episode).
    eval_reset_state: bool = False
    #: training episodes between checkpoints (0 = only at the end).
    checkpoint_every: int = 500
    #: wall-clock minutes between checkpoints, besides ``checkpoint_every`` (whichever
    #: comes first; 0 = off). The first one comes after at most one minute, so that even
    #: a run killed early can be resumed.
    checkpoint_minutes: float = 10.0
    torch_threads: int = 1
    #: the learner's torch device (networks, batches, updates): "cpu", "cuda" or "auto"
    #: (cuda where available). Acting in collector workers is always on the CPU.
    device: str = "cpu"
    #: experience collectors: 1 = the in-process loop; K > 1 = K worker processes, each
    #: with its own env, acting with the learner's weights of the round's start (see
    #: :mod:`learners.collector`; reproducible for a given seed and K).
    num_envs: int = 1
    #: "sync": rounds of num_envs episodes with the round's start weights, reproducible;
    #: "async": each worker's next episode with the weights of the moment, the learner
    #: consuming episodes as they arrive (faster; not reproducible).
    collect_mode: str = "sync"
    #: episodes per synchronous round (all acting with the round's start weights, each
    #: handed to whichever worker is free); 0 = num_envs. More than num_envs keeps the
    #: workers busy when episodes differ in length, at the price of staler weights
    #: (another value is another run).
    round_episodes: int = 0
    #: backend of the final greedy video (``final.mp4``); None = the training backend.
    video_backend: str | None = None
    #: start from the network weights (online and target; not the optimiser, replay or
    #: counters) of another run: its directory (newest checkpoint) or a checkpoint file.
    #: Same domain and algorithm, same network sizes; the backend and env options may
    #: differ (e.g. abstract-trained weights continued in physics). None = fresh weights.
    init_from: str | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = _coerce(f.name, getattr(self, f.name), _field_types()[f.name])
            object.__setattr__(self, f.name, value)
        self._check_ranges()

    # ------------------------------------------------------------ validation
    def _check_ranges(self) -> None:
        _choice("algo", self.algo, ALGOS)
        _choice("backend", self.backend, BACKENDS)
        _choice("rnn_type", self.rnn_type, RNN_TYPES)
        _choice("device", self.device, DEVICES)
        _choice("collect_mode", self.collect_mode, COLLECT_MODES)
        _choice("trace_state", self.trace_state, TRACE_STATES)
        _choice("hysteresis_form", self.hysteresis_form, HYSTERESIS_FORMS)
        if self.trace_state == "memoryless" and self.burn_in:
            raise ValueError(f"burn_in={self.burn_in} needs a recurrent state to advance; "
                             "trace_state='memoryless' has none (use burn_in 0)")
        self._check_authors_rules()
        self._check_actor_critic()
        self._check_macdec()
        if self.video_backend is not None:
            _choice("video_backend", self.video_backend, BACKENDS)
        if self.init_from is not None and not self.init_from.strip():
            raise ValueError("init_from='' must be a run directory or checkpoint file, or null")
        if not self.env:
            raise ValueError("env='' must name an environment, e.g. 'BoxPushing-v0'")
        for name in ("episodes", "batch_size", "replay_capacity", "train_every",
                     "target_update_every", "eval_every", "eval_episodes", "rnn_hidden",
                     "head_size", "torch_threads", "num_envs"):
            _at_least(name, getattr(self, name), 1)
        for name in ("seed", "trace_len", "burn_in", "eps_decay_episodes",
                     "eps_hold_episodes", "checkpoint_every", "round_episodes"):
            _at_least(name, getattr(self, name), 0)
        if self.round_episodes and (self.num_envs == 1 or self.collect_mode != "sync"):
            raise ValueError(f"round_episodes={self.round_episodes} is for synchronous "
                             f"collection with num_envs > 1 (got num_envs={self.num_envs}, "
                             f"collect_mode={self.collect_mode!r}); 0 = num_envs")
        if 0 < self.round_episodes < self.num_envs:
            raise ValueError(f"round_episodes={self.round_episodes} must be 0 or >= "
                             f"num_envs={self.num_envs}")
        if self.grid_size is not None:
            _at_least("grid_size", self.grid_size, 1)
        if self.horizon is not None:
            _at_least("horizon", self.horizon, 1)
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma={self.gamma!r} must be in [0, 1]")
        if not self.lr > 0.0:
            raise ValueError(f"lr={self.lr!r} must be > 0")
        if not self.checkpoint_minutes >= 0.0:
            raise ValueError(f"checkpoint_minutes={self.checkpoint_minutes!r} must be >= 0 "
                             "(0 = off)")
        if self.grad_clip < 0.0:
            raise ValueError(f"grad_clip={self.grad_clip!r} must be >= 0 (0 = off)")
        for name in ("eps_start", "eps_end", "hysteresis_start", "hysteresis_end"):
            v = getattr(self, name)
            if v is not None and not 0.0 <= v <= 1.0:
                raise ValueError(f"{name}={v!r} must be in [0, 1]")
        if not self.mlp_sizes or any(s < 1 for s in self.mlp_sizes):
            raise ValueError(
                f"mlp_sizes={self.mlp_sizes!r} must be a non-empty list of positive integers"
            )
        for key in self.env_options:
            if not isinstance(key, str):
                raise ValueError(f"env_options key {key!r} must be a string")
            if key in ("backend", "grid_size", "horizon", "actions"):
                raise ValueError(
                    f"env_options[{key!r}] is set by the Config field "
                    f"{'actions (derived from algo)' if key == 'actions' else key!r}; "
                    "set that field instead"
                )

    def _check_authors_rules(self) -> None:
        rules = self.authors_rules
        for r in rules:
            if not isinstance(r, str) or r not in AUTHORS_RULES:
                raise ValueError(f"authors_rules entry {r!r} is not allowed; choose from "
                                 f"{list(AUTHORS_RULES)}")
        if len(set(rules)) != len(rules):
            raise ValueError(f"authors_rules={list(rules)} names a rule twice")
        if rules and self.algo not in AUTHORS_RULE_ALGOS:
            raise ValueError(f"authors_rules={list(rules)} are the authors' decentralised "
                             f"learner's rules; algo={self.algo!r} cannot take them (allowed: "
                             f"{list(AUTHORS_RULE_ALGOS)})")
        if "next_state_from_zero" in rules:
            if self.trace_state not in ("zero", "reference") or self.trace_len == 0:
                raise ValueError(
                    "authors_rules 'next_state_from_zero' runs traces from the zero state: it "
                    f"needs trace_state 'zero' or 'reference' and trace_len > 0 (got "
                    f"trace_state={self.trace_state!r}, trace_len={self.trace_len})")
            if self.burn_in:
                raise ValueError(f"burn_in={self.burn_in} cannot be combined with authors_rules "
                                 "'next_state_from_zero' (both passes start from zero; use 0)")

    def _check_macdec(self) -> None:
        defaults = {f.name: f.default for f in fields(Config)}
        if self.algo not in MACDEC_ALGOS:
            asked = [n for n in ("cen_rnn_hidden", "cen_explore")
                     if getattr(self, n) != defaults[n]]
            if asked:
                raise ValueError(f"{asked} are options of {list(MACDEC_ALGOS)}; "
                                 f"algo={self.algo!r} does not take them")
            return
        if self.cen_rnn_hidden is not None:
            _at_least("cen_rnn_hidden", self.cen_rnn_hidden, 1)
        if self.algo == "parallel-macdec-ddrqn" and self.num_envs != 1:
            raise ValueError(f"algo='parallel-macdec-ddrqn' alternates its training episodes "
                             f"between its two buffers, which a collector worker cannot "
                             f"know: it runs in-process (num_envs=1, got {self.num_envs})")

    def _check_actor_critic(self) -> None:
        defaults = {f.name: f.default for f in fields(Config)}
        if self.algo not in ACTOR_CRITIC_ALGOS:
            asked = [n for n in ACTOR_CRITIC_OPTIONS if getattr(self, n) != defaults[n]]
            if asked:
                raise ValueError(f"{asked} are options of the actor-critics "
                                 f"{list(ACTOR_CRITIC_ALGOS)}; algo={self.algo!r} does not take "
                                 "them (leave them at their defaults)")
            return
        asked = {n: getattr(self, n) for n in REPLAY_OPTIONS if getattr(self, n) != defaults[n]}
        if asked:
            raise ValueError(f"algo={self.algo!r} is an on-policy actor-critic (no replay: each "
                             f"update consumes train_freq fresh episodes); it takes no replay "
                             f"option, got {asked} (leave them at their defaults)")
        for name in ("train_freq", "target_update_episodes"):
            _at_least(name, getattr(self, name), 1)
        _at_least("n_step", self.n_step, 0)
        if self.critic_rnn_hidden is not None:
            _at_least("critic_rnn_hidden", self.critic_rnn_hidden, 1)
        if not self.critic_lr > 0.0:
            raise ValueError(f"critic_lr={self.critic_lr!r} must be > 0")
        if self.num_envs > 1:
            if self.collect_mode != "sync":
                raise ValueError(f"algo={self.algo!r} is on-policy: collect_mode='async' would "
                                 "mix episodes of older weights into an update; use 'sync'")
            rnd = self.round_episodes or self.num_envs
            if self.train_freq % rnd:
                raise ValueError(
                    f"algo={self.algo!r} is on-policy: a collection round of {rnd} episodes "
                    f"(round_episodes, default num_envs={self.num_envs}) must divide "
                    f"train_freq={self.train_freq}, so that every update falls at a round's "
                    "end and consumes only episodes of the weights it updates")

    # ------------------------------------------------------------- derived
    @property
    def hysteresis_schedule(self) -> tuple[float, float]:
        """(start, end) of the hysteretic factor: the fields, or where null the
        algorithm's default (:data:`DEFAULT_HYSTERESIS`)."""
        start, end = DEFAULT_HYSTERESIS[self.algo]
        return (start if self.hysteresis_start is None else self.hysteresis_start,
                end if self.hysteresis_end is None else self.hysteresis_end)

    @property
    def action_kind(self) -> str:
        """``"primitive"`` for the primitive-action baseline, else ``"macro"``."""
        return "primitive" if self.algo in PRIMITIVE_ALGOS else "macro"

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``macmujoco.make(self.env, **kwargs)``."""
        kw: dict[str, Any] = {"backend": self.backend, "actions": self.action_kind}
        if self.grid_size is not None:
            kw["grid_size"] = self.grid_size
        if self.horizon is not None:
            kw["horizon"] = self.horizon
        kw.update(self.env_options)
        return kw

    # ------------------------------------------------------------ (de)serialise
    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict (tuples as lists) suitable for YAML."""
        d = dataclasses.asdict(self)
        d["mlp_sizes"] = list(self.mlp_sizes)
        d["authors_rules"] = list(self.authors_rules)
        d["env_options"] = dict(self.env_options)
        return d

    def to_yaml(self, path: str | Path | None = None) -> str:
        """The config as YAML text; also written to ``path`` when given."""
        text = yaml.safe_dump(self.to_dict(), sort_keys=False)
        if path is not None:
            Path(path).write_text(text)
        return text

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Config:
        """Build from a mapping; unknown keys raise a ValueError naming them."""
        if not isinstance(d, dict):
            raise ValueError(f"a config must be a mapping of field: value, got {type(d).__name__}")
        unknown = sorted(set(d) - set(field_names()))
        if unknown:
            raise ValueError(
                f"unknown config field(s) {unknown}; known fields: {field_names()}"
            )
        return cls(**d)

    @classmethod
    def from_yaml(cls, path: str | Path, overrides: list[str] | None = None) -> Config:
        """Load a YAML file or a preset name (``learners/presets/<name>.yaml``)."""
        p = resolve_preset(path)
        try:
            data = yaml.safe_load(p.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ValueError(f"config file {p} is not valid YAML: {exc}") from None
        if not isinstance(data, dict):
            raise ValueError(f"config file {p} must hold a mapping of field: value")
        base = cls.from_dict(data)
        return base.with_overrides(overrides or [])

    def replace(self, **changes: Any) -> Config:
        """A copy with some fields changed (validated; unknown names raise ValueError)."""
        unknown = sorted(set(changes) - set(field_names()))
        if unknown:
            raise ValueError(f"unknown config field(s) {unknown}; known fields: {field_names()}")
        return dataclasses.replace(self, **changes)

    def with_overrides(self, overrides: list[str]) -> Config:
        """Apply ``key=value`` strings; values are parsed as YAML (``mlp_sizes=[64,64]``,
        ``grid_size=null``, ``env_options.turtlebot_speed=0.8``)."""
        changes: dict[str, Any] = {}
        options = dict(self.env_options)
        for item in overrides:
            key, value = parse_override(item)
            if key == "env_options":
                if not isinstance(value, dict):
                    raise ValueError(
                        f"env_options={value!r} must be a mapping, "
                        "e.g. env_options={turtlebot_speed: 0.8}"
                    )
                options = dict(value)
            elif key.startswith("env_options."):
                options[key.split(".", 1)[1]] = value
            else:
                changes[key] = value
        changes["env_options"] = options
        return self.replace(**changes)


# ---------------------------------------------------------------- helpers
def field_names() -> list[str]:
    """Names of all Config fields, in declaration order."""
    return [f.name for f in fields(Config)]


def _field_types() -> dict[str, Any]:
    return typing.get_type_hints(Config)


def field_type_name(name: str) -> str:
    """Human-readable type of field ``name`` (for error messages and --help)."""
    return _type_name(_field_types()[name])


def _type_name(tp: Any) -> str:
    if tp is type(None):
        return "null"
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if tp is tuple:
        return "list of int"
    if typing.get_origin(tp) is tuple:
        return "list of str"
    return getattr(tp, "__name__", str(tp))


def _coerce(name: str, value: Any, tp: Any) -> Any:
    """Check ``value`` against annotation ``tp``; allow int -> float and list -> tuple."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(name, value, a)
            except ValueError:
                pass
        raise ValueError(f"{name}={value!r} has the wrong type; expected {_type_name(tp)}")
    if tp is bool:
        ok = isinstance(value, bool)
    elif tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif tp is float:
        if isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        ok = isinstance(value, float)
    elif tp is str:
        ok = isinstance(value, str)
    elif tp is dict:
        ok = isinstance(value, dict)
        if ok:
            return dict(value)
    elif typing.get_origin(tp) is tuple:   # tuple[str, ...]: a list of names
        if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
            return tuple(value)
        ok = False
    elif tp is tuple:
        if isinstance(value, (list, tuple)) and all(
            isinstance(v, int) and not isinstance(v, bool) for v in value
        ):
            return tuple(int(v) for v in value)
        ok = False
    else:  # pragma: no cover - only the annotations above are used
        raise TypeError(f"unsupported annotation {tp!r} for field {name}")
    if not ok:
        raise ValueError(
            f"{name}={value!r} has the wrong type ({type(value).__name__}); "
            f"expected {_type_name(tp)}"
        )
    return value


def _choice(name: str, value: Any, allowed: tuple) -> None:
    if value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {list(allowed)}")


def _at_least(name: str, value: int, lo: int) -> None:
    if value < lo:
        raise ValueError(f"{name}={value!r} must be >= {lo}")


def parse_override(item: str) -> tuple[str, Any]:
    """Split ``"key=value"``; the value is parsed as YAML (so ``1e-3`` -> float).

    Raises ValueError for a missing ``=`` or an unknown key.
    """
    if "=" not in item:
        raise ValueError(f"override {item!r} must look like key=value, e.g. lr=5e-4")
    key, raw = item.split("=", 1)
    key = key.strip()
    base = key.split(".", 1)[0]
    if base not in field_names() or ("." in key and base != "env_options"):
        raise ValueError(f"unknown config field {key!r} in override {item!r}; "
                         f"known fields: {field_names()}")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    # YAML reads "1e-3" as a string (no dot): accept it as a float.
    if isinstance(value, str):
        try:
            value = float(value) if any(c in value for c in "eE.") else value
        except ValueError:
            pass
    return key, value


def preset_names() -> list[str]:
    """Names of the shipped presets (``learners/presets/*.yaml`` without the suffix)."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def resolve_preset(path_or_name: str | Path) -> Path:
    """A YAML path, or a preset name, to an existing file path."""
    p = Path(path_or_name)
    if p.is_file():
        return p
    q = PRESET_DIR / f"{path_or_name}.yaml"
    if q.is_file():
        return q
    raise FileNotFoundError(
        f"config {str(path_or_name)!r} is neither a YAML file nor a preset; "
        f"presets: {preset_names()}"
    )
