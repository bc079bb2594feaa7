"""The descriptor of one domain: everything the registry, the tools and the tests need
to know about it, in one value (in the spirit of Gymnasium's ``EnvSpec``).

Each package ``macmujoco/domains/<domain>/`` exposes one :class:`DomainSpec` as
``DOMAIN`` in its ``__init__``; :data:`macmujoco.domains.DOMAINS` lists them, and every
table that used to be kept by hand reads from it: the env registry
(:data:`macmujoco.registry.ENVS`, ``make``, the Gymnasium ids), the scripted policies
(:data:`macmujoco.policies.POLICIES`), the reference returns (``eval.bench.optimal``),
the speed benchmarks (``eval.bench.sim``, ``eval.bench.abstract_speed``), the learners'
matching presets (``learners.cli``) and the conformance tests.

Classes are named by ``"module:attribute"`` and imported on demand, so that reading a
descriptor (and ``import macmujoco``) never loads MuJoCo or a domain's code.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

#: the backends a domain may have: physics, and the paper's reference dynamics.
BACKENDS = ("mujoco", "abstract")

#: one reference-return case: (action kind, size label, constructor options)
ReferenceCase = tuple[str, str, dict[str, Any]]
#: one speed case: (label, constructor options)
SpeedCase = tuple[str, dict[str, Any]]


def load(target: str) -> Any:
    """The attribute ``"module:attribute"`` names (the module is imported)."""
    module, attr = target.split(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class DomainSpec:
    """One domain, as its package describes it.

    Attributes:
        env_id: the registry id, e.g. ``"BoxPushing-v0"`` (``macmujoco.make(env_id)``,
            ``gymnasium.make("macmujoco/" + env_id)``).
        backends: backend (``"mujoco"``, ``"abstract"``) -> ``"module:Class"`` of its
            :class:`~macmujoco.envs.base.MacroEnv`.
        policies: scripted policy name -> ``"module:Class"`` (the class takes the env);
            ``"random"`` is offered for every domain besides these.
        action_kinds: the values its ``actions=`` option accepts.
        gammas: discount factors of its reference returns.
        stochastic: whether an episode of its scripted policy depends on the seed (the
            reference returns then average over seeds).
        reference_cases: (action kind, size label, options) of its reference returns.
        speed_cases: (label, options) of the abstract backend's tick-rate benchmark.
        bench: ``"module:function(args) -> dict"`` of its MuJoCo tick-rate benchmark
            (``python -m eval.bench.sim --env ENV_ID``), or None.
        presets: learning algorithm -> the learner preset with the authors' settings.
        test_options: backend -> small, fast constructor options for the conformance
            tests (``actions`` is added per case).
    """

    env_id: str
    backends: Mapping[str, str]
    policies: Mapping[str, str] = field(default_factory=dict)
    action_kinds: tuple[str, ...] = ("macro", "primitive")
    gammas: tuple[float, ...] = (0.95, 0.98)
    stochastic: bool = False
    reference_cases: tuple[ReferenceCase, ...] = ()
    speed_cases: tuple[SpeedCase, ...] = ()
    bench: str | None = None
    presets: Mapping[str, str] = field(default_factory=dict)
    test_options: Mapping[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = set(self.backends) - set(BACKENDS)
        if unknown:
            raise ValueError(f"{self.env_id}: unknown backends {sorted(unknown)}; "
                             f"available: {list(BACKENDS)}")
