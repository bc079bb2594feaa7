"""The multi-agent macro-action environment API shared by every domain and backend.

:class:`MacroEnv` is a PettingZoo ``ParallelEnv``. One ``step()`` is one decision tick
(one MacDec-POMDP time-step). Subclasses (a MuJoCo scene or the abstract reference
dynamics) implement the world through a handful of hooks; everything a user sees
(agent names, spaces, ``infos`` keys, validation, frozen macro-observations, episode
end) lives here once, so both backends of a domain behave identically.

Semantics of ``step(actions)``
------------------------------
* ``actions`` maps every live agent to an action index (a Python or NumPy integer).
* An agent is *ready* when its previous macro-action terminated in the last tick (or
  at reset). A ready agent starts the action it is sent; it must be allowed by its
  ``action_mask``. An agent whose macro-action is still running **ignores** the
  action it is sent (it is still validated for type and range).
* The macro-observation of an agent is refreshed only at the tick its macro-action
  terminates; otherwise the previous one is returned (frozen).
* ``rewards[agent]`` is the shared team reward of the tick (same for all agents).
* ``terminations`` (task solved) and ``truncations`` (horizon reached) are reported
  separately and are the same for every agent; after either, ``agents`` is empty and
  ``step()`` raises :class:`~macmujoco.errors.EpisodeOverError` until ``reset()``.

``infos[agent]`` after ``step``:

``mac_done`` (bool)
    its macro-action terminated in this tick; it reads a new action next step.
``cur_mac`` (int)
    the macro-action (or primitive action) that ran during this tick.
``ready`` (bool)
    the agent decides at the next step: the action it is sent there starts (equal to
    ``mac_done``; True for every agent after ``reset``). An agent not ready ignores
    the action it is sent.
``mac_status`` (int)
    status code (:data:`macmujoco.status.STATUS_NAMES` index: 0 ``"idle"``,
    1 ``"running"``, 2 ``"succeeded"``, 3 ``"failed"``, 4 ``"timed_out"``);
    :func:`macmujoco.status.describe_status` names it, ``env.status(agent)`` gives the
    :class:`~macmujoco.status.Status`.
``mac_reason`` (int)
    reason class code (:data:`macmujoco.status.REASON_NAMES` index, e.g. 9
    ``"blocked"``); :func:`macmujoco.status.describe_reason` names it, and
    ``env.reason(agent)`` gives the reason in words.
``mac_ticks`` (int)
    ticks the current macro-action has run, this tick included.
``action_mask`` (np.ndarray of int8, shape (n_actions,))
    1 for each action the agent may choose next step. With ``mask_running=True`` a
    running agent's mask allows only its running action (``cur_mac``), so a learner
    that records masked actions records what ran; by default (False) it is the mask
    of its next choice, which a running agent ignores.

Every ``infos`` value is a number or a NumPy array, so tensor libraries (TorchRL's
``PettingZooWrapper``, ...) take them as they are.

Observation and ``action_mask`` arrays may be shared between ticks (a frozen
macro-observation is the same object), so the base class marks every array returned
by ``_observe``/``_mask`` read-only: copy before modifying. (A subclass must therefore
return a new or cached array, never a buffer it later writes into.) The Gymnasium
joint view returns fresh writable copies.

After ``reset`` every agent is ready: ``mac_done=True``, ``cur_mac=-1``,
``ready=True``, ``mac_status=0`` (``"idle"``), ``mac_reason=0``
(``"episode start"``), ``mac_ticks=0``.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from macmujoco.checks import INT_TYPES, check_choice, check_int_range
from macmujoco.errors import EpisodeOverError
from macmujoco.status import STATUS_CODES, Status, reason_code

ACTION_KINDS = ("macro", "primitive")
_RUNNING = Status.RUNNING


def _only(n: int, a: int) -> np.ndarray:
    """The read-only int8 mask of ``n`` actions allowing only action ``a``."""
    m = np.zeros(n, np.int8)
    m[a] = 1
    m.flags.writeable = False
    return m


class MacroEnv(ParallelEnv, abc.ABC):
    """Base class of all macmujoco environments (see the module docstring).

    ``mask_running`` (bool, default False): a running agent's ``action_mask`` allows
    only its running action (see the module docstring).

    Subclasses must set, in ``__init__`` before calling :meth:`_setup`:
    ``possible_agents`` (list of names), and call ``_setup(action_names, obs_dim,
    state_dim, obs_low=0.0, obs_high=1.0)`` where ``action_names[i]`` lists agent i's
    action names and every agent's observation space is
    ``Box(obs_low, obs_high, (obs_dim[i],), float32)``. The current action of agent i
    is ``self._cur_mac[i]`` during ``_world_step`` (already set for ready agents).

    Hooks (``i`` is an agent index, ``rng`` the env's ``np.random.Generator``):

    * ``_world_reset(rng)``: put the world in its initial state.
    * ``_world_step(chosen)``: advance one tick. ``chosen[i]`` is the new action of a
      ready agent, or ``None`` when agent i's macro-action keeps running. Must report
      how every agent's macro-action stands with ``self._report(i, status, reason)``
      (a :class:`Status` and why), set ``self._terminated`` when the task is solved,
      and return the team reward of the tick (float).
    * ``_observe(i)``: the fresh macro-observation of agent i (float32 array; the base
      class makes it read-only, so return a new or cached array, not a buffer you
      write into later).
    * ``_global_state()``: the global state (float32 array of ``state_dim``).
    * ``_mask(i)``: action mask of agent i for its next choice (int8 array, made
      read-only like observations); the default allows everything.
    * ``_render_frame()``: an RGB ``uint8`` frame (H, W, 3).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 4,
        "name": "macro_env",
    }

    #: registry id of the domain, e.g. "BoxPushing-v0" (set by subclasses).
    env_id: ClassVar[str] = ""
    #: "mujoco" or "abstract" (set by subclasses).
    backend: ClassVar[str] = ""
    possible_agents: list[str]

    def __init__(self, *, actions: str = "macro", horizon: int = 100,
                 render_mode: str | None = None, mask_running: bool = False) -> None:
        check_choice("actions", actions, ACTION_KINDS)
        check_int_range("horizon", horizon, 1, 10**7)
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        if not isinstance(mask_running, (bool, np.bool_)):
            raise ValueError(f"mask_running={mask_running!r} must be True or False")
        #: a running agent's ``action_mask`` allows only its running action
        self.mask_running = bool(mask_running)
        self.action_kind = actions
        self.horizon = int(horizon)
        self.render_mode = render_mode
        self._rng: np.random.Generator | None = None
        self.agents: list[str] = []

    # ------------------------------------------------------------------ set-up
    def _setup(self, action_names: list[list[str]], obs_dim: list[int], state_dim: int,
               obs_low: float = 0.0, obs_high: float = 1.0) -> None:
        self.action_names = [list(a) for a in action_names]
        self.n_agents = len(self.possible_agents)
        self._n_actions = [len(a) for a in action_names]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._obs_spaces = {
            a: spaces.Box(obs_low, obs_high, (obs_dim[i],), np.float32)
            for i, a in enumerate(self.possible_agents)
        }
        self._act_spaces = {
            a: spaces.Discrete(self._n_actions[i]) for i, a in enumerate(self.possible_agents)
        }
        self.state_space = spaces.Box(-np.inf, np.inf, (state_dim,), np.float32)
        self._full_masks = [np.ones(n, np.int8) for n in self._n_actions]
        for m in self._full_masks:
            m.flags.writeable = False
        #: ``_only[i][a]``: the read-only mask allowing only action a (mask_running)
        self._only = [[_only(n, a) for a in range(n)] for n in self._n_actions]
        n = self.n_agents
        self._mac_done = [True] * n
        self._mac_status = [Status.IDLE] * n
        self._mac_reason = ["episode start"] * n
        self._cur_mac = [-1] * n
        self._mac_ticks = [0] * n
        self._obs: list[np.ndarray] = [np.zeros(d, np.float32) for d in obs_dim]
        self._masks: list[np.ndarray] = list(self._full_masks)
        self._terminated = False
        self._over = True
        self.tick = 0
        self.episode_return = 0.0

    def _episode_state(self) -> tuple:
        """The episode's state held here (macro-action bookkeeping, frozen observations
        and masks, tick, return), for a subclass's ``snapshot``."""
        return (tuple(self._mac_done), tuple(self._mac_status), tuple(self._mac_reason),
                tuple(self._cur_mac), tuple(self._mac_ticks), tuple(self._obs),
                tuple(self._masks), self._terminated, self._over, self.tick,
                self.episode_return, tuple(self.agents))

    def _restore_episode_state(self, state: tuple) -> None:
        """Put back what :meth:`_episode_state` returned."""
        (done, status, reason, cur, ticks, obs, masks, self._terminated, self._over,
         self.tick, self.episode_return, agents) = state
        self._mac_done, self._mac_status, self._mac_reason = list(done), list(status), list(reason)
        self._cur_mac, self._mac_ticks = list(cur), list(ticks)
        self._obs, self._masks, self.agents = list(obs), list(masks), list(agents)

    def observation_space(self, agent: str) -> spaces.Box:
        self._agent_index(agent)
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        self._agent_index(agent)
        return self._act_spaces[agent]

    def _agent_index(self, agent: str) -> int:
        try:
            return self._index[agent]
        except KeyError:
            raise KeyError(
                f"unknown agent {agent!r}; agents are {self.possible_agents}"
            ) from None

    # ----------------------------------------------------------------- hooks
    @abc.abstractmethod
    def _world_reset(self, rng: np.random.Generator) -> None:
        """Implemented by each domain (see the class docstring)."""

    @abc.abstractmethod
    def _world_step(self, chosen: list[int | None]) -> float:
        """Implemented by each domain (see the class docstring)."""

    @abc.abstractmethod
    def _observe(self, i: int) -> np.ndarray:
        """Implemented by each domain (see the class docstring)."""

    @abc.abstractmethod
    def _global_state(self) -> np.ndarray:
        """Implemented by each domain (see the class docstring)."""

    def _mask(self, i: int) -> np.ndarray:
        return self._full_masks[i]

    def _before_world_reset(self, seed: int | None) -> None:
        """Called by ``reset`` before ``_world_reset`` with the seed it was given (the
        MuJoCo envs draw their domain randomisation here); default: nothing."""

    def _after_world_reset(self) -> None:
        """Called by ``reset`` right after ``_world_reset``, before the first
        observations (the MuJoCo envs jitter the start poses here); default: nothing."""

    def _report(self, i: int, status: Status, reason: str) -> None:
        """``_world_step``'s report of agent ``i``'s macro-action after the tick:
        ``status`` is RUNNING or final (then it terminated: ``infos``' ``mac_done``),
        ``reason`` says why (``mac_reason``)."""
        self._mac_done[i] = status is not _RUNNING
        self._mac_status[i] = status
        self._mac_reason[i] = reason

    @abc.abstractmethod
    def _render_frame(self) -> np.ndarray:
        """Implemented by each domain (see the class docstring)."""

    # ------------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; ``seed`` (int >= 0) makes it reproducible bitwise."""
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, INT_TYPES) or seed < 0:
                raise ValueError(f"seed={seed!r} must be a non-negative integer or None")
            self._rng = np.random.default_rng(int(seed))
        elif self._rng is None:
            self._rng = np.random.default_rng()
        self._before_world_reset(seed)
        self._world_reset(self._rng)
        self._after_world_reset()
        n = self.n_agents
        self.agents = list(self.possible_agents)
        self._mac_done = [True] * n
        self._mac_status = [Status.IDLE] * n
        self._mac_reason = ["episode start"] * n
        self._cur_mac = [-1] * n
        self._mac_ticks = [0] * n
        self._terminated = False
        self._over = False
        self.tick = 0
        self.episode_return = 0.0
        self._obs = [self._observe(i) for i in range(n)]
        self._masks = [self._mask(i) for i in range(n)]
        for arr in (*self._obs, *self._masks):
            arr.flags.writeable = False
        obs = dict(zip(self.possible_agents, self._obs))
        return obs, self._infos()

    def step(self, actions: dict[str, int]):
        """Advance one decision tick. See the module docstring for the semantics.

        Running macro-actions ignore the action they are sent (it is still validated
        for type and range).
        """
        if self._over:
            raise EpisodeOverError(
                "step() called on an episode that has ended (or was never started); "
                "call reset() first"
            )
        agents = self.possible_agents
        if not isinstance(actions, dict):
            raise ValueError(
                f"actions must be a dict agent -> int, got {type(actions).__name__}"
            )
        n = self.n_agents
        if len(actions) != n:
            self._raise_bad_keys(actions)
        done, cur, ticks = self._mac_done, self._cur_mac, self._mac_ticks
        n_actions, masks, full = self._n_actions, self._masks, self._full_masks
        chosen: list[int | None] = [None] * n
        i = 0
        for agent in agents:
            try:
                a = actions[agent]
            except KeyError:
                self._raise_bad_keys(actions)
            if type(a) is not int:
                if isinstance(a, np.integer):
                    a = int(a)
                else:
                    self._raise_bad_action(i, a)
            if a < 0 or a >= n_actions[i]:
                self._raise_bad_action(i, a)
            if done[i]:
                mask = masks[i]
                if mask is not full[i] and not mask[a]:
                    allowed = np.flatnonzero(mask).tolist()
                    raise ValueError(
                        f"action {a} ({self.action_names[i][a]}) for agent {agent!r} is "
                        f"masked out; allowed now: {allowed}"
                    )
                chosen[i] = a
                cur[i] = a
                ticks[i] = 0
            i += 1
        reward = float(self._world_step(chosen))
        self.tick += 1
        self.episode_return += reward
        obs = self._obs
        observe, mask_of = self._observe, self._mask
        for i in range(n):
            ticks[i] += 1
            if done[i]:
                o = obs[i] = observe(i)
                o.flags.writeable = False
                m = masks[i] = mask_of(i)
                m.flags.writeable = False
            elif self.mask_running:
                masks[i] = self._only[i][cur[i]]
        term = self._terminated
        trunc = (not term) and self.tick >= self.horizon
        if term or trunc:
            self._over = True
            self.agents = []
        return (
            dict(zip(agents, obs)),
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, term),
            dict.fromkeys(agents, trunc),
            self._infos(),
        )

    def _raise_bad_keys(self, actions: dict) -> None:
        agents = self.possible_agents
        missing = [a for a in agents if a not in actions]
        unknown = [a for a in actions if a not in self._index]
        raise KeyError(
            f"actions must have exactly one entry per agent {agents}; "
            f"missing {missing}, unknown {unknown}"
        )

    def _raise_bad_action(self, i: int, a: Any) -> None:
        n = self._n_actions[i]
        raise ValueError(
            f"action {a!r} for agent {self.possible_agents[i]!r} is invalid; allowed: "
            f"integers in [0, {n - 1}] ({', '.join(self.action_names[i])})"
        )

    def _infos(self) -> dict[str, dict[str, Any]]:
        done, cur, status = self._mac_done, self._cur_mac, self._mac_status
        reason, ticks, masks = self._mac_reason, self._mac_ticks, self._masks
        codes = STATUS_CODES
        return {
            a: {
                "mac_done": done[i],
                "ready": done[i],
                "cur_mac": cur[i],
                "mac_status": codes[status[i]],
                "mac_reason": reason_code(status[i], reason[i]),
                "mac_ticks": ticks[i],
                "action_mask": masks[i],
            }
            for i, a in enumerate(self.possible_agents)
        }

    def status(self, agent: str) -> Status:
        """How ``agent``'s macro-action stands after the last tick (its code is
        ``infos[agent]["mac_status"]``)."""
        return self._mac_status[self._agent_index(agent)]

    def reason(self, agent: str) -> str:
        """Why ``agent``'s macro-action stands as it does, in words (its class is
        ``infos[agent]["mac_reason"]``)."""
        return self._mac_reason[self._agent_index(agent)]

    def state(self) -> np.ndarray:
        """Global state of the world (for centralized learners), float32."""
        return self._global_state()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self._render_frame()

    def close(self) -> None:
        pass

    # ---------------------------------------------------------- conveniences
    @property
    def episode_over(self) -> bool:
        return self._over

    @property
    def n_actions(self) -> list[int]:
        return list(self._n_actions)

    def ready(self) -> list[bool]:
        """Per agent (in ``possible_agents`` order): will it read a new action next step?"""
        return list(self._mac_done)
