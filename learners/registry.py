"""The learners by name: ``cfg.algo`` -> the algorithm's class (:func:`make_learner`).

It stands above the algorithms (:mod:`learners.dec_hddrqn`, :mod:`learners.cen_ddrqn`,
:mod:`learners.dec_hdrqn`), which stand above their shared base (:mod:`learners.base`),
so that the base never imports what is built on it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from learners.base import EnvSpec, Learner
from learners.cen_ddrqn import CenDDRQN
from learners.dec_hddrqn import DecHDDRQN
from learners.dec_hdrqn import DecHDRQN

#: ``cfg.algo`` -> ``(cfg, spec) -> Learner``
LEARNERS: dict[str, Callable[[Any, EnvSpec], Learner]] = {
    "dec-hddrqn": DecHDDRQN,
    "cen-ddrqn": lambda cfg, spec: CenDDRQN(cfg, spec, target="conditional"),
    "cen-ddrqn-uncond": lambda cfg, spec: CenDDRQN(cfg, spec, target="unconditional"),
    "dec-hdrqn": DecHDRQN,
}


def make_learner(cfg: Any, spec: EnvSpec) -> Learner:
    """The learner named by ``cfg.algo``: ``"dec-hddrqn"``, ``"cen-ddrqn"`` (conditional
    target, eq. 6), ``"cen-ddrqn-uncond"`` (eq. 5) or ``"dec-hdrqn"`` (primitive actions)."""
    if cfg.algo not in LEARNERS:
        raise ValueError(f"algo={cfg.algo!r} is not allowed; choose one of {sorted(LEARNERS)}")
    return LEARNERS[cfg.algo](cfg, spec)
