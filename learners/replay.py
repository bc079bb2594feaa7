"""Replay of per-tick joint experience (Mac-CERTs / Mac-JERTs) and the "squeeze".

Storage
-------
One ring of ``capacity`` ticks (preallocated arrays, one row per tick); episodes lie in
it one after the other, and when a new tick needs the room of the oldest episode that
whole episode is dropped. ``capacity`` is therefore what it says, ticks of joint
experience (the reference counts its replay in traces, one per tick): with short and
long episodes alike, a full replay holds between ``capacity - max_len + 1`` and
``capacity`` ticks of complete episodes. For tick ``t`` of an episode (0-based;
``obs[t]`` is what the agents held when tick ``t`` started):

* ``obs[t]``, ``next_obs[t]``: all agents' observations (concatenated) before / after it;
* ``act[t, i]``: the (macro-)action agent i ran during tick t (``infos["cur_mac"]``);
* ``rew[t]``: the team reward of tick t;
* ``done[t, i]``: agent i's macro-action terminated at tick t (``infos["mac_done"]``);
* ``next_mask[t]``: the action masks of the next choice (all agents, concatenated);
* ``ret_dec[t, i]``, ``tau_dec[t, i]``: the discounted reward accumulated by agent i's
  current macro-action up to and including tick t, and its duration so far (ticks):
  ``r^c = sum_{u=t_m}^{t} gamma^(u - t_m) r_u`` (paper eq. 1, Mac-CERTs);
* ``ret_cen[t]``, ``tau_cen[t]``: the same for the joint macro-action, which ends at
  any agent's termination (Mac-JERTs, eq. 3);
* ``hidden[t]`` (only with ``hidden_shape``): the recurrent state each network held *as
  its input* at the decision that chose the macro-action running at tick t, as it was
  when acting (the "stored state" rule: a trace starts from it, as in R2D2);
* per episode: ``start`` (ring row of tick 0), ``length`` (ticks; 0 = gone or empty),
  ``terminated`` (task solved) or else truncated.

The accumulators are what the paper has each agent "maintain" while acting; they are
updated in O(agents) per recorded tick, so sampling needs no per-sample work.

End-of-episode rule (macro-actions still running when the episode ends)
------------------------------------------------------------------------
The last tick of an episode *closes* every macro-action (``closed = done | last``), so
none is dropped: its experience is the partial discounted reward ``r^c`` over the ticks
it ran, with ``tau`` = those ticks.

* termination (the task was solved): no bootstrap, ``y = r^c``;
* truncation (the horizon, or an episode closed without either flag): bootstrap
  ``gamma^tau Q^-(h', m')`` from the last observation ``h' = <h, z_last>``, where an
  agent whose macro-action was still running is held to that macro-action in ``m'``
  (it would have continued it); agents whose macro-action did finish choose freely.
  (A learner with ``bootstrap_truncation=False`` records the horizon as a termination.)

The squeeze
-----------
:func:`squeeze_positions` moves the kept ticks of each sampled trace (a boolean
``boundary [B, L]``: an agent's own closing ticks for Dec, any agent's for Cen) to the
front, in order, with one stable argsort; :func:`take` gathers any per-tick field at
those positions and :func:`squeezed_inputs` builds the network inputs of the squeezed
sequence, ``[z_0, z'_0, z'_1, ...]`` (``K + 1`` steps for ``K`` kept ticks), so that one
pass over it gives ``Q(h_k, .)`` at step k and the next-state values at step k + 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

#: per-tick arrays saved by :meth:`EpisodeReplay.state_dict` (with ``hidden`` if kept).
_TICK_ARRAYS = ("obs", "next_obs", "next_mask", "act", "rew", "done", "ret_dec", "tau_dec",
                "ret_cen", "tau_cen", "owner")
#: per-episode arrays saved by :meth:`EpisodeReplay.state_dict`.
_EPISODE_ARRAYS = ("start", "length", "terminated")


@dataclass
class TickBatch:
    """Sampled traces ``[B, L, ...]`` (numpy); padded ticks have ``valid`` False."""

    obs: np.ndarray        # [B, L, D] float32, observations when the tick started
    next_obs: np.ndarray   # [B, L, D] float32, observations after the tick
    next_mask: np.ndarray  # [B, L, sum(n_actions)] bool, masks of the next choice
    act: np.ndarray        # [B, L, N] int64, what ran
    done: np.ndarray       # [B, L, N] bool, the env's mac_done
    closed: np.ndarray     # [B, L, N] bool, done or the episode's last tick (and valid)
    term: np.ndarray       # [B, L] bool, last tick of a terminated episode
    valid: np.ndarray      # [B, L] bool
    ret_dec: np.ndarray    # [B, L, N] float32
    tau_dec: np.ndarray    # [B, L, N] int64
    ret_cen: np.ndarray    # [B, L] float32
    tau_cen: np.ndarray    # [B, L] int64
    row: np.ndarray        # [B, L] int64, ring row of each tick (padding: the last valid)


class EpisodeReplay:
    """Ring of ``capacity`` ticks of joint per-tick experience (see the module docstring).

    ``obs_dims``/``n_actions``: per agent; ``max_len``: the longest episode (ticks, the
    env horizon; ``capacity >= max_len``); ``capacity``: ticks stored; ``gamma``: the
    discount of the accumulated rewards; ``hidden_shape``: the shape of the recurrent
    state kept per tick (e.g. ``(agents, 2 * rnn_hidden)`` for LSTMs), None = none kept.
    """

    def __init__(self, obs_dims: list[int], n_actions: list[int], *, max_len: int,
                 capacity: int, gamma: float, seed: int = 0,
                 hidden_shape: tuple[int, ...] | None = None) -> None:
        if max_len < 1:
            raise ValueError(f"max_len={max_len!r} must be a positive number of ticks")
        if capacity < max_len:
            raise ValueError(f"capacity={capacity!r} ticks must hold at least one whole "
                             f"episode (max_len={max_len} ticks, the env horizon)")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma={gamma!r} must be in [0, 1]")
        self.obs_dims, self.n_actions = list(obs_dims), list(n_actions)
        self.n_agents = n = len(obs_dims)
        self.max_len, self.gamma = int(max_len), float(gamma)
        self.capacity = C = int(capacity)
        D, A = sum(obs_dims), sum(n_actions)
        self.obs_slices = _slices(obs_dims)
        self.mask_slices = _slices(n_actions)
        self.obs = np.zeros((C, D), np.float32)
        self.next_obs = np.zeros((C, D), np.float32)
        self.next_mask = np.zeros((C, A), bool)
        self.act = np.zeros((C, n), np.int64)
        self.rew = np.zeros(C, np.float32)
        self.done = np.zeros((C, n), bool)
        self.ret_dec = np.zeros((C, n), np.float32)
        self.tau_dec = np.zeros((C, n), np.int64)
        self.ret_cen = np.zeros(C, np.float32)
        self.tau_cen = np.zeros(C, np.int64)
        self.owner = np.full(C, -1, np.int64)          # episode id of each row (-1: none)
        self.hidden_shape = None if hidden_shape is None else tuple(int(s) for s in hidden_shape)
        self.hidden = (None if self.hidden_shape is None
                       else np.zeros((C, *self.hidden_shape), np.float32))
        # episodes: ids in a ring of C (an episode has at least one tick)
        self.start = np.zeros(C, np.int64)
        self.length = np.zeros(C, np.int64)
        self.terminated = np.zeros(C, bool)
        self.rng = np.random.default_rng(seed)
        self._row = 0            # ring row of the next tick
        self._ep = 0             # id of the episode being written
        self._t = 0              # its ticks so far
        self._ticks = 0          # ticks of complete episodes stored
        self._acc_dec = np.zeros(n, np.float64)
        self._k_dec = np.zeros(n, np.int64)
        self._acc_cen, self._k_cen = 0.0, 0
        self._ended = False
        self._live: np.ndarray | None = None  # cached ids of the stored episodes

    # ----------------------------------------------------------------- writing
    def add(self, obs: np.ndarray, act: np.ndarray, reward: float, next_obs: np.ndarray,
            done: np.ndarray, next_mask: np.ndarray, terminated: bool,
            hidden: np.ndarray | None = None) -> None:
        """Store one tick: joint ``obs``/``next_obs`` [D], ``act``/``done`` [N],
        ``next_mask`` [sum(n_actions)]; ``terminated`` marks the task solved; ``hidden``
        [*hidden_shape]: the recurrent state of the decision the running macro-action(s)
        came from (required when the replay keeps states, else ignored)."""
        t = self._t
        if t >= self.max_len:
            raise ValueError(f"episode longer than max_len={self.max_len} ticks (the "
                             f"replay's horizon); create the learner for the env's horizon")
        r, e = self._row, self._ep
        if t == 0:
            self.start[e], self.length[e], self.terminated[e] = r, 0, False
        old = self.owner[r]
        if old >= 0 and old != e and self.length[old] > 0:   # drop the oldest episode
            self._ticks -= int(self.length[old])
            self.length[old] = 0
            self._live = None
        done = np.asarray(done, bool)
        self.owner[r] = e
        self.obs[r] = obs
        self.next_obs[r] = next_obs
        self.act[r] = act
        self.rew[r] = reward
        self.done[r] = done
        self.next_mask[r] = next_mask
        if self.hidden is not None:
            if hidden is None:
                raise ValueError("this replay keeps recurrent states (trace_state='stored'): "
                                 "add(..., hidden=...) needs the acting state")
            self.hidden[r] = hidden
        # semi-MDP accumulation: r^c += gamma^k r_t, k = ticks already in the macro-action
        g = self.gamma
        self._acc_dec += g ** self._k_dec * reward
        self._k_dec += 1
        self.ret_dec[r] = self._acc_dec
        self.tau_dec[r] = self._k_dec
        self._acc_cen += g ** self._k_cen * reward
        self._k_cen += 1
        self.ret_cen[r] = self._acc_cen
        self.tau_cen[r] = self._k_cen
        self._acc_dec[done] = 0.0
        self._k_dec[done] = 0
        if done.any():
            self._acc_cen, self._k_cen = 0.0, 0
        self._t = t + 1
        self._row = (r + 1) % self.capacity
        self._ended = bool(terminated)

    def end_episode(self) -> None:
        """Close the episode being written (no-op if it has no tick). It counts as
        terminated if its last :meth:`add` said so, else as truncated (bootstrapped)."""
        if self._t == 0:
            return
        e = self._ep
        self.length[e] = self._t
        self.terminated[e] = self._ended
        self._ticks += self._t
        self._ep = (e + 1) % self.capacity
        self._t = 0
        self._acc_dec[:] = 0.0
        self._k_dec[:] = 0
        self._acc_cen, self._k_cen = 0.0, 0
        self._ended = False
        self._live = None

    @property
    def n_episodes(self) -> int:
        """Complete episodes stored."""
        return len(self._episodes())

    @property
    def n_ticks(self) -> int:
        """Ticks of complete episodes stored (at most ``capacity``)."""
        return self._ticks

    def _episodes(self) -> np.ndarray:
        if self._live is None:
            self._live = np.flatnonzero(self.length > 0)
        return self._live

    # ----------------------------------------------------------------- sampling
    def sample(self, batch: int, trace_len: int, width: int | None = None
               ) -> TickBatch | None:
        """``batch`` traces of ``trace_len`` consecutive ticks (0: whole episodes).

        Every stored tick is covered by the same number of trace windows: a window's
        first tick ``s`` is drawn uniformly from ``[-(L-1), len-1]`` over all episodes
        and the window is the part of ``[s, s+L)`` inside the episode (right-padded), so
        the first and last ticks of an episode (the start decision, the final reward) are
        sampled as often as the middle ones. Whole episodes are uniform over episodes.
        All agents see the same window (concurrent sampling). None if nothing is stored.
        ``width``: the batch's columns (at least the longest trace; default: the longest
        trace drawn), so that a seed batch's shapes do not depend on what was drawn.
        """
        eps = self._episodes()
        if len(eps) == 0:
            return None
        lens = self.length[eps]
        if trace_len > 0:
            L = int(trace_len)
            # window k of all (episode, first tick) pairs, uniformly: episode by cumsum
            ends = np.cumsum(lens + L - 1)                          # windows per episode
            k = (self.rng.random(batch) * ends[-1]).astype(np.int64)
            e_i = np.searchsorted(ends, k, side="right")
            e = eps[e_i]
            first = k - (ends[e_i] - (lens[e_i] + L - 1)) - (L - 1)
            start = np.maximum(first, 0)
            stop = np.minimum(first + L, lens[e_i])
            L = L if width is None else int(width)
        else:
            e_i = self.rng.integers(len(eps), size=batch)
            e = eps[e_i]
            L = int(lens[e_i].max()) if width is None else int(width)
            start = np.zeros(batch, np.int64)
            stop = lens[e_i]
        return self.windows(e, start, stop, L)

    def windows(self, episodes: np.ndarray, start: np.ndarray, stop: np.ndarray,
                width: int) -> TickBatch:
        """Ticks ``[start_b, stop_b)`` of stored episode ``episodes_b`` for each row b, as
        a right-padded :class:`TickBatch` of ``width`` columns (``stop - start <= width``)."""
        e = np.asarray(episodes, np.int64)
        start, stop = np.asarray(start, np.int64), np.asarray(stop, np.int64)
        ticks = start[:, None] + np.arange(width)[None, :]         # [B, L]
        length = self.length[e][:, None]
        valid = ticks < np.minimum(stop, self.length[e])[:, None]
        t = np.minimum(ticks, length - 1)                          # clamp the padding
        r = (self.start[e][:, None] + t) % self.capacity           # ring rows
        last = valid & (ticks == length - 1)
        done = self.done[r]
        closed = (done | last[..., None]) & valid[..., None]
        return TickBatch(
            obs=self.obs[r], next_obs=self.next_obs[r], next_mask=self.next_mask[r],
            act=self.act[r], done=done & valid[..., None], closed=closed,
            term=last & self.terminated[e][:, None], valid=valid,
            ret_dec=self.ret_dec[r], tau_dec=self.tau_dec[r],
            ret_cen=self.ret_cen[r], tau_cen=self.tau_cen[r], row=r)

    # ---------------------------------------------------------------- checkpoint
    def state_dict(self) -> dict:
        """Contents as tensors and Python scalars (``torch.load(weights_only=True)``-safe)."""
        names = (*_TICK_ARRAYS, *_EPISODE_ARRAYS) + (("hidden",) if self.hidden is not None
                                                      else ())
        d = {k: torch.from_numpy(getattr(self, k).copy()) for k in names}
        d.update(row=self._row, ep=self._ep, t=self._t, ticks=self._ticks,
                 acc_dec=torch.from_numpy(self._acc_dec.copy()),
                 k_dec=torch.from_numpy(self._k_dec.copy()), acc_cen=self._acc_cen,
                 k_cen=self._k_cen, ended=self._ended, rng=_rng_state(self.rng),
                 shape=self._shape())
        return d

    def _shape(self) -> list:
        return [self.capacity, self.max_len, self.n_agents,
                None if self.hidden_shape is None else list(self.hidden_shape)]

    def load_state_dict(self, d: dict) -> None:
        if list(d.get("shape", [])) != self._shape():
            raise ValueError(f"replay state of shape {d.get('shape')} (capacity, max_len, "
                             f"agents, hidden) does not fit this replay's {self._shape()}")
        for k in (*_TICK_ARRAYS, *_EPISODE_ARRAYS):
            getattr(self, k)[...] = d[k].numpy()
        if self.hidden is not None:
            self.hidden[...] = d["hidden"].numpy()
        self._row, self._ep, self._t = int(d["row"]), int(d["ep"]), int(d["t"])
        self._ticks = int(d["ticks"])
        self._acc_dec[:] = d["acc_dec"].numpy()
        self._k_dec[:] = d["k_dec"].numpy()
        self._acc_cen, self._k_cen = float(d["acc_cen"]), int(d["k_cen"])
        self._ended = bool(d["ended"])
        self._live = None
        _set_rng_state(self.rng, d["rng"])


# ------------------------------------------------------------------- the squeeze
def squeeze_positions(boundary: np.ndarray, min_steps: int = 1
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Kept ticks of each row moved to the front, in order (vectorised, no loops).

    ``boundary`` [B, L] bool -> (``pos`` [B, K] int64, the tick index in the trace of
    the k-th kept tick; ``valid`` [B, K] bool), ``K = max(min_steps, most kept ticks in
    a row)``; positions past a row's count are padding (``valid`` False).
    """
    boundary = np.asarray(boundary, bool)
    count = boundary.sum(1)
    K = max(1, int(min_steps), int(count.max()) if count.size else 1)
    # a stable sort on "not kept" brings the kept ticks first, keeping their order
    order = np.argsort(~boundary, axis=1, kind="stable")
    if K > order.shape[1]:   # pad by repeating the last column (masked out anyway)
        order = np.concatenate([order, np.repeat(order[:, -1:], K - order.shape[1], 1)], 1)
    pos = order[:, :K]
    valid = np.arange(K)[None, :] < count[:, None]
    return pos.astype(np.int64), valid


def take(arr: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """``arr`` [B, L, ...] gathered at ``pos`` [B, K] -> [B, K, ...]."""
    return arr[np.arange(arr.shape[0])[:, None], pos]


def squeezed_inputs(obs: np.ndarray, next_obs: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Inputs of a squeezed sequence, [B, K + 1, D]: ``[z_0, z'_0, ..., z'_{K-1}]``.

    ``z_0`` is the observation the first kept macro-action was chosen from (frozen while
    it runs, so the one at the trace tick equals the one at its start); ``z'_k``, the
    observation after kept tick k, is where the next macro-action is chosen. Step k of
    one pass gives ``Q(h_k, .)``; step k + 1 gives the next-state values of tick k.
    """
    first = take(obs, pos[:, :1])
    return np.concatenate([first, take(next_obs, pos)], axis=1)


def _slices(dims: list[int]) -> list[slice]:
    ends = np.cumsum([0, *dims])
    return [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]


def _rng_state(rng: np.random.Generator) -> dict:
    """A numpy Generator's state as nested dicts of str/int (weights_only-safe)."""
    st = rng.bit_generator.state
    return {"bit_generator": st["bit_generator"],
            "state": {k: int(v) for k, v in st["state"].items()},
            "has_uint32": int(st["has_uint32"]), "uinteger": int(st["uinteger"])}


def _set_rng_state(rng: np.random.Generator, state: dict) -> None:
    rng.bit_generator.state = {
        "bit_generator": state["bit_generator"], "state": dict(state["state"]),
        "has_uint32": state["has_uint32"], "uinteger": state["uinteger"]}
