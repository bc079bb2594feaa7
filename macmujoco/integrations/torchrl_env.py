"""A batched TorchRL environment over N worlds of one macmujoco domain (imports torch,
tensordict and torchrl; build it with :func:`macmujoco.integrations.make_torchrl_env`).

Keys (``B`` = ``num_envs``, ``A`` = agents, ``D`` = the largest observation size, plus
``A`` when an agent id is appended, ``K`` = the largest action count):

``("agents", "observation")`` float32 [B, A, D]
    each agent's macro-observation, zero-padded to ``D``, then its one-hot id.
``("agents", "action")`` int64 [B, A] (one-hot: [B, A, K])
    the action spec's mask is the current ``action_mask``; actions an agent does not
    have (padding) are never allowed.
``("agents", "action_mask")`` bool [B, A, K]
``("agents", "ready")`` bool [B, A, 1]
    the agent decides at this step (its action starts); others ignore theirs.
``("agents", "reward")`` float32 [B, A, 1]
    the team reward of the tick, the same for every agent.
``("agents", "done" | "terminated" | "truncated")`` bool [B, A, 1], and the same at the
root [B, 1]; ``"state"`` float32 [B, S]: the global state (a critic's or a mixer's input).

Worlds are stepped one after another in-process; each keeps its episode until TorchRL
resets it (``"_reset"``). World k's episode seeds are drawn from
``numpy.random.default_rng((seed, k))``: different worlds start from different states,
and the same ``seed`` gives the same episodes bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Categorical, Composite, OneHot, Unbounded
from torchrl.envs import EnvBase

import macmujoco
from macmujoco.integrations.options import GROUP, TorchRLOptions

_SEED_HIGH = 2**31 - 1


class MacTorchRLEnv(EnvBase):
    """N worlds of one domain as one TorchRL env (see the module docstring)."""

    def __init__(self, opts: TorchRLOptions, device: str = "cpu") -> None:
        super().__init__(device=device, batch_size=torch.Size([opts.num_envs]))
        self.opts = opts
        self.worlds = [macmujoco.make(opts.env_id, **opts.env_kwargs())
                       for _ in range(opts.num_envs)]
        w = self.worlds[0]
        self.agent_names = list(w.possible_agents)
        self.group_map = {GROUP: list(self.agent_names)}
        n_agents = len(self.agent_names)
        obs_dims = [w.observation_space(a).shape[0] for a in self.agent_names]
        self.n_actions = [w.action_space(a).n for a in self.agent_names]
        hetero = len(set(obs_dims)) > 1 or len(set(self.n_actions)) > 1
        self.agent_id = hetero if opts.agent_id is None else opts.agent_id
        self._obs_dims = obs_dims
        d_obs = max(obs_dims) + (n_agents if self.agent_id else 0)
        k = max(self.n_actions)
        b = opts.num_envs
        self._max_obs = max(obs_dims)
        # numpy buffers written in place each tick (copied into fresh tensors)
        self._obs = np.zeros((b, n_agents, d_obs), np.float32)
        if self.agent_id:
            self._obs[:, :, self._max_obs:] = np.eye(n_agents, dtype=np.float32)
        self._mask = np.zeros((b, n_agents, k), bool)
        self._ready = np.ones((b, n_agents, 1), bool)
        self._reward = np.zeros((b, 1), np.float32)
        self._term = np.zeros((b, 1), bool)
        self._trunc = np.zeros((b, 1), bool)
        self._state = np.zeros((b, w.state_space.shape[0]), np.float32)
        self._rngs = [np.random.default_rng(None if opts.seed is None else (opts.seed, i))
                      for i in range(b)]
        self._make_specs(n_agents, d_obs, k)

    # ------------------------------------------------------------------ specs
    def _make_specs(self, n_agents: int, d_obs: int, k: int) -> None:
        b, dev = self.batch_size, self.device
        ba = (*b, n_agents)
        mask = torch.zeros((*ba, k), dtype=torch.bool, device=dev)
        for j, n in enumerate(self.n_actions):
            mask[..., j, :n] = True
        if self.opts.action_type == "one_hot":
            act = OneHot(k, shape=(*ba, k), device=dev, mask=mask)
        else:
            act = Categorical(k, shape=ba, device=dev, mask=mask)
        self.full_action_spec = Composite(
            {GROUP: Composite({"action": act}, shape=ba)}, shape=b)
        self.full_observation_spec = Composite(
            {GROUP: Composite({
                "observation": Unbounded((*ba, d_obs), dtype=torch.float32, device=dev),
                "action_mask": Binary(n=k, shape=(*ba, k), dtype=torch.bool, device=dev),
                "ready": Binary(n=1, shape=(*ba, 1), dtype=torch.bool, device=dev),
            }, shape=ba),
             "state": Unbounded((*b, self._state.shape[1]), dtype=torch.float32,
                                device=dev)},
            shape=b)
        self.full_reward_spec = Composite(
            {GROUP: Composite({"reward": Unbounded((*ba, 1), device=dev)}, shape=ba)},
            shape=b)
        flags = {key: Binary(n=1, shape=(*ba, 1), dtype=torch.bool, device=dev)
                 for key in ("done", "terminated", "truncated")}
        root = {key: Binary(n=1, shape=(*b, 1), dtype=torch.bool, device=dev)
                for key in ("done", "terminated", "truncated")}
        self.full_done_spec = Composite({**root, GROUP: Composite(flags, shape=ba)},
                                        shape=b)
        self._mask_spec = self.input_spec["full_action_spec", GROUP, "action"]
        self._on_cpu = self.device == torch.device("cpu")

    # ----------------------------------------------------------------- worlds
    def _fill(self, i: int, obs: dict[str, np.ndarray], infos: dict[str, dict]) -> None:
        """Write world ``i``'s observations, masks, ready flags and state."""
        ob, mk, rd = self._obs[i], self._mask[i], self._ready[i]
        for j, a in enumerate(self.agent_names):
            d = self._obs_dims[j]
            ob[j, :d] = obs[a]
            info = infos[a]
            mk[j, :self.n_actions[j]] = info["action_mask"]
            rd[j, 0] = info["ready"]
        self._state[i] = self.worlds[i].state()

    def _reset_world(self, i: int) -> None:
        rng = self._rngs[i]
        seed = None if self.opts.seed is None else int(rng.integers(_SEED_HIGH))
        obs, infos = self.worlds[i].reset(seed=seed)
        self._fill(i, obs, infos)
        self._term[i] = self._trunc[i] = False

    def _output(self, reward: bool) -> TensorDictBase:
        n = len(self.agent_names)
        b = self.batch_size
        term = torch.from_numpy(self._term.copy())
        trunc = torch.from_numpy(self._trunc.copy())
        done = term | trunc
        mask = torch.from_numpy(self._mask.copy())
        shape = (*b, n, 1)
        group: dict[str, torch.Tensor] = {
            "observation": torch.from_numpy(self._obs.copy()),
            "action_mask": mask,
            "ready": torch.from_numpy(self._ready.copy()),
            "done": done.unsqueeze(-2).expand(shape).clone(),
            "terminated": term.unsqueeze(-2).expand(shape).clone(),
            "truncated": trunc.unsqueeze(-2).expand(shape).clone(),
        }
        if reward:
            r = torch.from_numpy(self._reward.copy())
            group["reward"] = r.unsqueeze(-2).expand(shape).clone()
        self._mask_spec.update_mask(mask)
        # every entry is built here with the specs' shapes and dtypes: no checks needed
        # the device is set (a td of no device would be moved to the env's every step)
        dev = self.device
        out = TensorDict._new_unsafe(
            {GROUP: TensorDict._new_unsafe(group, batch_size=torch.Size((*b, n)),
                                           device=dev),
             "state": torch.from_numpy(self._state.copy()),
             "done": done, "terminated": term, "truncated": trunc},
            batch_size=b, device=dev)
        return out if self._on_cpu else out.to(dev)

    # -------------------------------------------------------------- EnvBase
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        which = range(len(self.worlds))
        if tensordict is not None:
            flag = tensordict.get("_reset", None)
            if flag is None:
                flag = tensordict.get((GROUP, "_reset"), None)
                if flag is not None:
                    flag = flag.any(-2)
            if flag is not None:
                which = np.flatnonzero(flag.reshape(len(self.worlds), -1).any(-1).cpu().numpy())
        for i in which:
            self._reset_world(int(i))
        return self._output(reward=False)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        act = tensordict.get((GROUP, "action"))
        if self.opts.action_type == "one_hot":
            act = act.to(torch.uint8).argmax(-1)
        acts = act.cpu().numpy().tolist()
        names = self.agent_names
        for i, world in enumerate(self.worlds):
            if not world.agents:  # ended and not reset yet: leave it as it is
                continue
            obs, rew, term, trunc, infos = world.step(dict(zip(names, acts[i])))
            self._fill(i, obs, infos)
            a0 = names[0]
            self._reward[i, 0] = rew[a0]
            self._term[i, 0] = term[a0]
            self._trunc[i, 0] = trunc[a0]
        return self._output(reward=True)

    def _step_proc_data(self, next_tensordict_out: TensorDictBase) -> TensorDictBase:
        """``EnvBase``'s completion of missing done keys and reward reshaping: nothing to
        do, :meth:`_step` returns every key in its spec's shape (saves ~0.1 ms a step)."""
        return next_tensordict_out

    def _set_seed(self, seed: int | None) -> None:
        """Seed every world's episode seeds from ``(seed, k)`` (None: unseeded)."""
        self._rngs = [np.random.default_rng(None if seed is None else (int(seed), i))
                      for i in range(len(self.worlds))]

    def close(self, *, raise_if_closed: bool = True) -> None:
        for w in getattr(self, "worlds", ()):
            w.close()
        super().close(raise_if_closed=raise_if_closed)
