"""MacDec-DDRQN: decentralised Q-nets trained with a centralised Q-net's conditional
targets (Xiao, Hoffman, Xia & Amato, ICRA 2020; ACTOR_CRITIC.md, "MacDec-DDRQN").

Networks: one recurrent ``Q_i(h_i, m)`` per agent (:class:`learners.dec_hddrqn.DecHDDRQN`'s)
and one ``Q(h, m)`` over the joint history and the joint macro-actions
(:class:`learners.cen_ddrqn.CenDDRQN`'s, conditional target), each with its target copy.
One update on one batch of traces (the same ticks for both):

1. the centralised Q, squeezed at the joint endings (Mac-JERTs), minimises
   ``(y - Q(h, m))^2`` with ``y = r^c + gamma^tau Q^-(h', a') (1 - done)``, ``a'`` the
   *conditional* argmax of the online centralised Q at ``h'`` (agents whose
   macro-action did not end keep their running one; paper eq. 6);
2. ``a'`` is recomputed with the *updated* centralised Q (:meth:`MacDecDDRQN.joint_next`);
3. each ``Q_i``, squeezed at agent i's own endings (Mac-CERTs), minimises
   ``max(h delta, delta)^2`` (h = 1 in the ICRA settings) with
   ``y_i = r^c_i + gamma^{tau_i} Q_i^-(h_i', a'_i) (1 - done)``, ``a'_i`` agent i's entry of
   ``a'`` at the same joint tick (every own ending is a joint ending):
   :meth:`MacDecDDRQN.agent_targets`.

Macro rewards are discounted inside the macro-action and the bootstrap by the true
duration, ``gamma^tau`` (the ICRA code's single gamma is a defect, not followed).

Acting: epsilon-greedy with the centralised Q's conditional argmax when ``cen_explore``
(the joint choice of the ready agents, the running ones fixed), else decentralised
epsilon-greedy; greedy acting (``epsilon = 0``: evaluation) is always decentralised. Both
networks advance their recurrent state at their decision points whichever acts (the
other one's ``act`` with epsilon 0 draws nothing), so that each replay keeps its own
network's acting states.

Parallel-MacDec-DDRQN (:class:`ParallelMacDecDDRQN`): a centralised-exploration buffer
``B_cen`` and a decentralised-exploration buffer ``B_dec``; the centralised Q trains on
``B_cen`` only, the ``Q_i`` on ``B_dec`` with ``a'`` from the centralised Q on ``B_dec``'s
histories. The authors step two environment copies together; here the trainer's
training episodes alternate between the two (even episodes explore centrally into
``B_cen``, odd ones decentrally into ``B_dec``: the same 1:1 share of experience, one
environment), so it runs in-process only (``num_envs`` 1: a collector worker does not
know its episode's index).

Implementation: the two learners are held whole (``self.dec``, ``self.cen``), each with
its own replay of the same episodes (each keeps its own network's acting states); the
two replays are seeded alike and sample the same traces (checked at every update).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from learners.actor_critic import MAX_JOINT_ACTIONS
from learners.base import EnvSpec, Learner, masked_argmax, unroll
from learners.cen_ddrqn import CenDDRQN
from learners.dec_hddrqn import DecHDDRQN
from learners.mac_cac import joint_action_count
from learners.replay import _rng_state, _set_rng_state


class MacDecDDRQN(Learner):
    """Decentralised Q-nets with targets from a centralised Q-net's conditional argmax."""

    algo = "macdec-ddrqn"

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:  # the parts hold the replays
        if spec.action_kind != "macro":
            raise ValueError(f"algo={cfg.algo!r} learns over macro-actions; the env's action "
                             f"kind is {spec.action_kind!r}")
        J = joint_action_count(spec.n_actions)
        if J > MAX_JOINT_ACTIONS:
            raise ValueError(f"algo={cfg.algo!r} needs a centralised Q-net over "
                             f"prod{list(spec.n_actions)} = {J} joint macro-actions, more "
                             f"than the {MAX_JOINT_ACTIONS} allowed")
        self.cfg, self.spec = cfg, spec
        self.dec = DecHDDRQN(cfg, spec)
        cen_cfg = cfg.replace(rnn_hidden=int(cfg.cen_rnn_hidden or cfg.rnn_hidden),
                              cen_rnn_hidden=None)
        self.cen = CenDDRQN(cen_cfg, spec, target="conditional")
        self.cen_explore = bool(cfg.cen_explore)
        self.stores_state = self.dec.stores_state
        self.memoryless, self.explores_memoryless = self.dec.memoryless, False
        self.force_from_zero = False
        self.rules: frozenset[str] = frozenset()
        act_seed = np.random.SeedSequence(int(cfg.seed)).generate_state(3)[0]
        self.rng = np.random.default_rng(int(act_seed))
        self.replay = self.dec.replay
        self.updates = 0
        self._acting = torch.nn.ModuleDict({"dec": self.dec.nets, "cen": self.cen.net})

    def _build(self) -> None:  # the parts build their networks
        raise NotImplementedError

    # ------------------------------------------------------------------ acting
    def reset_episode(self) -> None:
        self.dec.reset_episode()
        self.cen.reset_episode()

    def _n_recurrent(self) -> int:
        return self.spec.n_agents + 1

    def _acting_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.dec._acting_state(), self.cen._acting_state()

    def explores_centrally(self) -> bool:
        """Whether an exploring ``act`` takes the centralised Q's choice."""
        return self.cen_explore

    @torch.no_grad()
    def act(self, obs: dict[str, np.ndarray], infos: dict[str, dict], epsilon: float,
            rng: np.random.Generator | None = None) -> dict[str, int]:
        """Epsilon-greedy macro-actions of the ready agents: the centralised conditional
        argmax when exploring centrally, else each agent's own ``Q_i``."""
        rng = self.rng if rng is None else rng
        for part in (self.dec, self.cen):
            part.force_from_zero = self.force_from_zero
        if epsilon > 0 and self.explores_centrally():
            self.dec.act(obs, infos, 0.0)            # advances the Q_i's states only
            return self.cen.act(obs, infos, epsilon, rng)
        self.cen.act(obs, infos, 0.0)                # advances the joint state only
        return self.dec.act(obs, infos, epsilon, rng)

    # -------------------------------------------------------------- recording
    def record(self, obs: dict[str, np.ndarray], actions: dict[str, int], reward: Any,
               next_obs: dict[str, np.ndarray], terminated: Any, truncated: Any,
               next_infos: dict[str, dict], hidden: Any = None) -> None:
        """The tick into both replays, each with its own network's acting state."""
        h_dec, h_cen = (None, None) if hidden is None else hidden
        self.dec.record(obs, actions, reward, next_obs, terminated, truncated, next_infos,
                        hidden=h_dec)
        self.cen.record(obs, actions, reward, next_obs, terminated, truncated, next_infos,
                        hidden=h_cen)

    def end_episode(self) -> None:
        self.dec.end_episode()
        self.cen.end_episode()

    def ready_to_train(self) -> bool:
        return self.dec.ready_to_train()

    # ---------------------------------------------------------------- training
    def sample_pair(self, dec: DecHDDRQN, cen: CenDDRQN) -> tuple[dict, dict]:
        """The same traces from two replays of the same episodes, squeezed for ``dec``
        (each agent's endings) and for ``cen`` (the joint endings)."""
        tb = dec.replay.sample(self.dec.batch_size, self.dec.trace_len)
        tb_c = cen.replay.sample(self.dec.batch_size, self.dec.trace_len)
        if not np.array_equal(tb.row, tb_c.row) or not np.array_equal(tb.act, tb_c.act):
            raise RuntimeError("the decentralised and centralised replays drew different "
                               "traces (they must hold the same episodes and draws)")
        return dec.squeeze(tb), cen.squeeze(tb_c)

    @torch.no_grad()
    def joint_next(self, bc: dict[str, Any]) -> torch.Tensor:
        """``a'`` [B, K]: the conditional argmax of the online centralised Q at the next
        decision of every joint kept tick (running agents keep their macro-action)."""
        q = unroll(self.cen.net, bc["x"], bc["h0"], 0, self.cen.memoryless)
        return masked_argmax(q[:, 1:, :], bc["allowed_next"])

    def agent_targets(self, bd: dict[str, Any], bc: dict[str, Any], a_joint: torch.Tensor
                      ) -> torch.Tensor:
        """``a'_i`` [G, B, Kd]: agent i's component of ``a'`` at the joint kept tick of the
        same ring row as each of i's own kept ticks (-1 where a padded tick has none)."""
        comps = torch.from_numpy(self.cen.table).to(a_joint.device)[a_joint]   # [B, K, N]
        G, B, Kd = bd["valid"].shape
        out = torch.full((G, B, Kd), -1, dtype=torch.long)
        valid_d, valid_c = bd["valid"].cpu().numpy(), bc["valid"].cpu().numpy()
        for b in range(B):
            at = {int(r): k for k, r in enumerate(bc["row"][b]) if valid_c[b, k]}
            for g in range(G):
                for k in np.flatnonzero(valid_d[g, b]):
                    kc = at.get(int(bd["row"][g, b, k]))
                    if kc is None:
                        raise RuntimeError(f"agent {g}'s ending at ring row "
                                           f"{int(bd['row'][g, b, k])} is not a joint ending")
                    out[g, b, k] = comps[b, kc, g]
        return out.to(bd["valid"].device)

    def train_step(self, hysteresis: float = 1.0) -> dict[str, float] | None:
        """Steps 1-3 of the module docstring on one batch of traces."""
        if not self.ready_to_train():
            return None
        return self._update(self.sample_pair(self.dec, self.cen), None, hysteresis)

    def _update(self, pair: tuple[dict, dict], dec_pair: tuple[dict, dict] | None,
                hysteresis: float) -> dict[str, float]:
        """Centralised step on ``pair[1]``; decentralised step on ``dec_pair`` (default
        ``pair``) with ``a'`` from the updated centralised Q on its joint histories."""
        bd, bc = pair
        loss_c, _ = self.cen.batch_loss(bc, 1.0)
        self.cen._optimise(loss_c, self.cen.optimiser)
        if dec_pair is not None:
            bd, bc = dec_pair
        a_next = self.agent_targets(bd, bc, self.joint_next(bc))
        n = self.dec.nets.n_actions
        keep = torch.arange(n, device=a_next.device) == a_next.clamp(min=0).unsqueeze(-1)
        bd = {**bd, "allowed_next": torch.where((a_next >= 0).unsqueeze(-1), keep,
                                                bd["allowed_next"])}
        loss_d, stats = self.dec.batch_loss(bd, hysteresis)
        self.dec._optimise(loss_d, self.dec.optimiser)
        self.updates += 1
        c, d = float(loss_c.detach()), float(loss_d.detach())
        return {"loss": c + d, "cen_loss": c, "dec_loss": d, **stats}

    def sync_target(self) -> None:
        self.dec.sync_target()
        self.cen.sync_target()

    # --------------------------------------------------- the abstract base API
    def squeeze(self, tb: Any) -> dict[str, Any]:
        return self.dec.squeeze(tb)

    def batch_loss(self, b: dict[str, Any], hysteresis: float
                   ) -> tuple[torch.Tensor, dict[str, float]]:
        raise NotImplementedError(f"{self.algo}: see train_step (two networks, two steps)")

    def _optimiser(self) -> torch.optim.Optimizer:
        return self.dec.optimiser

    def _clip_gradients(self, max_norm: float) -> None:
        self.dec._clip_gradients(max_norm)

    # ------------------------------------------------------------ checkpoints
    def _online_net(self) -> torch.nn.Module:
        return self._acting

    def _nets_state(self) -> dict:
        return {"dec": self.dec.state_dict(), "cen": self.cen.state_dict()}

    def _load_nets_state(self, d: dict) -> None:
        self.dec.load_state_dict(d["dec"])
        self.cen.load_state_dict(d["cen"])

    def _load_weights(self, nets: dict) -> None:
        self.dec.load_weights(nets["dec"])
        self.cen.load_weights(nets["cen"])

    def state_dict(self) -> dict:
        return {"algo": self.algo, "nets": self._nets_state(), "rng": _rng_state(self.rng),
                "updates": self.updates}

    def load_state_dict(self, d: dict) -> None:
        self._check_algo(d)
        self._load_nets_state(d["nets"])
        _set_rng_state(self.rng, d["rng"])
        self.updates = int(d["updates"])


class ParallelMacDecDDRQN(MacDecDDRQN):
    """Two buffers: ``B_cen`` (centralised exploration) trains the centralised Q, ``B_dec``
    (decentralised exploration) the ``Q_i``, with ``a'`` from the centralised Q on
    ``B_dec``'s histories. Training episodes alternate: even ones into ``B_cen``, odd ones
    into ``B_dec``."""

    algo = "parallel-macdec-ddrqn"

    def __init__(self, cfg: Any, spec: EnvSpec) -> None:
        super().__init__(cfg, spec)
        # B_dec's joint histories, for a' (the centralised network's states on them)
        self.cen_on_dec = CenDDRQN(self.cen.cfg, spec, target="conditional")
        self.cen_on_dec.net = self.cen.net            # the same network, another replay
        self.episode = 0                              # training episodes recorded

    def buffer(self) -> str:
        """``"cen"`` or ``"dec"``: the buffer of the current training episode."""
        return "cen" if self.episode % 2 == 0 else "dec"

    def explores_centrally(self) -> bool:
        return self.buffer() == "cen"

    def record(self, obs: dict[str, np.ndarray], actions: dict[str, int], reward: Any,
               next_obs: dict[str, np.ndarray], terminated: Any, truncated: Any,
               next_infos: dict[str, dict], hidden: Any = None) -> None:
        """``B_cen`` gets the centralised-exploration episodes (the centralised replay),
        ``B_dec`` the others (the decentralised replay, and the centralised network's
        states on them)."""
        h_dec, h_cen = (None, None) if hidden is None else hidden
        args = (obs, actions, reward, next_obs, terminated, truncated, next_infos)
        if self.buffer() == "cen":
            self.cen.record(*args, hidden=h_cen)
        else:
            self.dec.record(*args, hidden=h_dec)
            if h_cen is None and self.cen.stores_state:   # the acting network's state
                h_cen = self.cen._acting_state()
            self.cen_on_dec.record(*args, hidden=h_cen)

    def end_episode(self) -> None:
        if self.buffer() == "cen":
            self.cen.end_episode()
        else:
            self.dec.end_episode()
            self.cen_on_dec.end_episode()
        self.episode += 1

    def ready_to_train(self) -> bool:
        return self.dec.ready_to_train() and self.cen.ready_to_train()

    def train_step(self, hysteresis: float = 1.0) -> dict[str, float] | None:
        """The centralised step on a ``B_cen`` batch, the decentralised one on a ``B_dec``
        batch with ``a'`` from the updated centralised Q on its histories."""
        if not self.ready_to_train():
            return None
        tb_c = self.cen.replay.sample(self.cen.batch_size, self.cen.trace_len)
        return self._update((None, self.cen.squeeze(tb_c)),
                            self.sample_pair(self.dec, self.cen_on_dec), hysteresis)

    def _nets_state(self) -> dict:
        return {**super()._nets_state(),
                "cen_on_dec_replay": self.cen_on_dec.replay.state_dict()}

    def _load_nets_state(self, d: dict) -> None:
        super()._load_nets_state(d)
        self.cen_on_dec.replay.load_state_dict(d["cen_on_dec_replay"])

    def state_dict(self) -> dict:
        return {**super().state_dict(), "episode": self.episode}

    def load_state_dict(self, d: dict) -> None:
        super().load_state_dict(d)
        self.episode = int(d["episode"])
