"""The options of the library adapters, checked before any library is imported (so a
bad request fails fast, with the allowed values, whether TorchRL is installed or not)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macmujoco.checks import INT_TYPES
from macmujoco.domains import DOMAINS
from macmujoco.envs.spec import BACKENDS

#: the pip line that installs the tested TorchRL and BenchMARL (``pip install -e .[benchmarl]``)
TORCHRL_PIP = ("pip install torchrl==0.11.1 tensordict==0.11.0 torchvision==0.28.0 "
               "benchmarl==1.5.2")

#: the action encodings a TorchRL env offers (our domains' actions are discrete)
ACTION_TYPES = ("categorical", "one_hot")
#: the one group that holds every agent (heterogeneous agents padded)
GROUP = "agents"
_CONTINUOUS = ("continuous", "box", "real")


@dataclass(frozen=True)
class TorchRLOptions:
    """A checked request for a TorchRL env (see ``make_torchrl_env``)."""

    env_id: str
    backend: str
    actions: str
    num_envs: int
    seed: int | None
    action_type: str
    agent_id: bool | None
    mask_running: bool
    env_options: dict[str, Any] = field(default_factory=dict)

    def env_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``macmujoco.make`` for one world."""
        return {"backend": self.backend, "actions": self.actions,
                "mask_running": self.mask_running, **self.env_options}


def check_options(env_id: str, backend: str, *, actions: str, num_envs: int,
                  seed: int | None, action_type: str, agent_id: bool | None,
                  mask_running: bool, env_options: dict[str, Any]) -> TorchRLOptions:
    """ValueError naming the bad value and what is allowed; else the checked options."""
    if env_id not in DOMAINS:
        raise ValueError(f"unknown domain {env_id!r}; available: {sorted(DOMAINS)}")
    domain = DOMAINS[env_id]
    have = [b for b in BACKENDS if domain.backends.get(b)]
    if backend not in have:
        raise ValueError(f"{env_id} has no backend {backend!r}; available: {have}")
    if actions not in domain.action_kinds:
        raise ValueError(f"{env_id} has no actions={actions!r}; available: "
                         f"{list(domain.action_kinds)}")
    if action_type not in ACTION_TYPES:
        why = (" (macmujoco's actions are discrete: macro-actions or primitive moves; "
               "use a discrete-action algorithm, e.g. MAPPO, IPPO, QMIX, VDN, IQL)"
               if str(action_type).lower() in _CONTINUOUS else "")
        raise ValueError(f"action_type={action_type!r} is not available{why}; allowed: "
                         f"{list(ACTION_TYPES)}")
    if isinstance(num_envs, bool) or not isinstance(num_envs, INT_TYPES) or num_envs < 1:
        raise ValueError(f"num_envs={num_envs!r} must be an integer >= 1")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, INT_TYPES)
                             or seed < 0):
        raise ValueError(f"seed={seed!r} must be a non-negative integer or None")
    if agent_id not in (None, True, False):
        raise ValueError(f"agent_id={agent_id!r} must be True, False or None")
    if not isinstance(mask_running, bool):
        raise ValueError(f"mask_running={mask_running!r} must be True or False")
    for bad in ("actions", "mask_running", "backend"):
        if bad in env_options:  # pragma: no cover - Python already refuses duplicates
            raise ValueError(f"{bad} is an argument of its own, not an env option")
    return TorchRLOptions(env_id, backend, actions, int(num_envs),
                          None if seed is None else int(seed), action_type, agent_id,
                          mask_running, dict(env_options))
