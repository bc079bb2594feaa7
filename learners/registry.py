"""The learners by name: ``cfg.algo`` -> the algorithm's class (:func:`make_learner`).

It stands above the algorithms (:mod:`learners.dec_hddrqn`, :mod:`learners.cen_ddrqn`,
:mod:`learners.dec_hdrqn`, the actor-critics ``learners.mac_*`` over
:mod:`learners.actor_critic`), which stand above their shared base
(:mod:`learners.base`), so that the base never imports what is built on it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from learners.base import EnvSpec, Learner
from learners.cen_ddrqn import CenDDRQN
from learners.dec_hddrqn import DecHDDRQN
from learners.dec_hdrqn import DecHDRQN
from learners.mac_cac import MacCAC
from learners.mac_iac import MacIAC, MacIAISC
from learners.mac_iaicc import MacIAICC
from learners.mac_naive_iacc import MacNaiveIACC, MacNaiveIASC
from learners.macdec_ddrqn import MacDecDDRQN, ParallelMacDecDDRQN

#: ``cfg.algo`` -> ``(cfg, spec) -> Learner``
LEARNERS: dict[str, Callable[[Any, EnvSpec], Learner]] = {
    "dec-hddrqn": DecHDDRQN,
    "cen-ddrqn": lambda cfg, spec: CenDDRQN(cfg, spec, target="conditional"),
    "cen-ddrqn-uncond": lambda cfg, spec: CenDDRQN(cfg, spec, target="unconditional"),
    "dec-hdrqn": DecHDRQN,
    # the on-policy macro-action actor-critics (learners.actor_critic)
    "mac-iac": MacIAC,
    "mac-cac": MacCAC,
    "mac-naive-iacc": MacNaiveIACC,
    "mac-iaicc": MacIAICC,
    "mac-iaisc": MacIAISC,
    "mac-naive-iasc": MacNaiveIASC,
    # decentralised Q-nets with a centralised Q-net's targets (learners.macdec_ddrqn)
    "macdec-ddrqn": MacDecDDRQN,
    "parallel-macdec-ddrqn": ParallelMacDecDDRQN,
}


def make_learner(cfg: Any, spec: EnvSpec) -> Learner:
    """The learner named by ``cfg.algo``: ``"dec-hddrqn"``, ``"cen-ddrqn"`` (conditional
    target, eq. 6), ``"cen-ddrqn-uncond"`` (eq. 5), ``"dec-hdrqn"`` (primitive actions),
    or an actor-critic: ``"mac-iac"``, ``"mac-cac"``, ``"mac-naive-iacc"``, ``"mac-iaicc"``,
    ``"mac-iaisc"``, ``"mac-naive-iasc"``; or ``"macdec-ddrqn"``,
    ``"parallel-macdec-ddrqn"``."""
    if cfg.algo not in LEARNERS:
        raise ValueError(f"algo={cfg.algo!r} is not allowed; choose one of {sorted(LEARNERS)}")
    return LEARNERS[cfg.algo](cfg, spec)
