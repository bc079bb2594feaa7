"""Environment registry and :func:`make`.

Each domain has up to two backends behind one API: ``"mujoco"`` (physics) and
``"abstract"`` (the paper's reference dynamics). An entry names the class by import
path so that importing macmujoco stays cheap.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

#: env id -> backend -> "module:Class" (None: not available yet).
ENVS: dict[str, dict[str, str | None]] = {
    "BoxPushing-v0": {
        "mujoco": "macmujoco.domains.box_pushing.mujoco_env:BoxPushingEnv",
        "abstract": "macmujoco.domains.box_pushing.abstract:AbstractBoxPushingEnv",
    },
    "CaptureTarget-v0": {
        "mujoco": "macmujoco.domains.capture_target.mujoco_env:CaptureTargetEnv",
        "abstract": "macmujoco.domains.capture_target.abstract:AbstractCaptureTargetEnv",
    },
    "WarehouseToolDelivery-v0": {
        "mujoco": "macmujoco.domains.warehouse.mujoco_env:WarehouseEnv",
        "abstract": "macmujoco.domains.warehouse.abstract:AbstractWarehouseEnv",
    },
}

BACKENDS = ("mujoco", "abstract")


def has_backend(env_id: str, backend: str) -> bool:
    """Whether ``env_id`` has ``backend`` registered and its module is installed (the
    module is found, not imported)."""
    target = ENVS.get(env_id, {}).get(backend)
    if target is None:
        return False
    try:
        return importlib.util.find_spec(target.split(":")[0]) is not None
    except ModuleNotFoundError:
        return False


def env_class(env_id: str, backend: str = "mujoco") -> type:
    """Return the environment class for ``env_id`` and ``backend``."""
    if env_id not in ENVS:
        raise ValueError(f"unknown environment {env_id!r}; available: {sorted(ENVS)}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; available: {list(BACKENDS)}")
    target = ENVS[env_id][backend]
    if target is None:
        have = [b for b, t in ENVS[env_id].items() if t is not None]
        raise ValueError(
            f"{env_id} has no {backend!r} backend yet; only {have} is available "
            f"(use backend={have[0]!r})"
        )
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)


#: env options of the physics clocks (s); the abstract backends (whose tick is the unit)
#: do not take them.
CLOCK_OPTIONS = ("physics_timestep", "control_period", "decision_tick")


def portable_options(env_id: str, backend: str, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` for ``env_id`` on ``backend``: the physics clock options
    (:data:`CLOCK_OPTIONS`) dropped where that backend's env does not take them (a policy
    trained with a 2 s tick runs on the abstract grid as it is); every other option is
    kept, so that the env names a bad one."""
    import inspect

    takes = inspect.signature(env_class(env_id, backend)).parameters
    return {k: v for k, v in options.items() if k not in CLOCK_OPTIONS or k in takes}


def make(env_id: str, backend: str = "mujoco", **kwargs: Any):
    """Create a PettingZoo ``ParallelEnv``: ``make("BoxPushing-v0", grid_size=10)``.

    ``backend``: ``"mujoco"`` (default, physics) or ``"abstract"`` (reference
    dynamics of the paper). Other keyword arguments are the domain's options; unknown
    ones raise a TypeError naming them.
    """
    return env_class(env_id, backend)(**kwargs)
