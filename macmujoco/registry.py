"""Environment registry and :func:`make`.

Each domain has up to two backends behind one API: ``"mujoco"`` (physics) and
``"abstract"`` (the paper's reference dynamics). The table is read from the domains'
descriptors, which name the classes by import path so that importing macmujoco stays
cheap.
"""

from __future__ import annotations

import importlib.util
import inspect
from typing import Any

from macmujoco.checks import check_choice
from macmujoco.domains import DOMAINS
from macmujoco.envs.joint import JointEnv
from macmujoco.envs.spec import BACKENDS, load

#: env id -> backend -> "module:Class" (None: not available yet), read from the
#: domains' descriptors (:data:`macmujoco.domains.DOMAINS`).
ENVS: dict[str, dict[str, str | None]] = {
    env_id: {b: d.backends.get(b) for b in BACKENDS} for env_id, d in DOMAINS.items()
}

__all__ = ["BACKENDS", "CLOCK_OPTIONS", "DOMAINS", "ENVS", "env_class", "has_backend",
           "make", "make_joint", "portable_options"]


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
    return load(target)


#: env options of the physics clocks (s); the abstract backends (whose tick is the unit)
#: do not take them.
CLOCK_OPTIONS = ("physics_timestep", "control_period", "decision_tick")


def portable_options(env_id: str, backend: str, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` for ``env_id`` on ``backend``: the physics clock options
    (:data:`CLOCK_OPTIONS`) dropped where that backend's env does not take them (a policy
    trained with a 2 s tick runs on the abstract grid as it is); every other option is
    kept, so that the env names a bad one."""
    takes = inspect.signature(env_class(env_id, backend)).parameters
    return {k: v for k, v in options.items() if k not in CLOCK_OPTIONS or k in takes}


def make(env_id: str, backend: str = "mujoco", **kwargs: Any):
    """Create a PettingZoo ``ParallelEnv``: ``make("BoxPushing-v0", grid_size=10)``.

    ``backend``: ``"mujoco"`` (default, physics) or ``"abstract"`` (reference
    dynamics of the paper). Other keyword arguments are the domain's options; unknown
    ones raise a TypeError naming them.
    """
    return env_class(env_id, backend)(**kwargs)


def make_joint(env_id: str, backend: str = "mujoco", flatten: bool = False, **kwargs: Any):
    """The joint-action Gymnasium view (:class:`~macmujoco.envs.joint.JointEnv`) of
    ``make(env_id, backend, **kwargs)``: the entry point of ``gymnasium.make(
    "macmujoco/" + env_id)``. ``flatten=True``: one ``Box`` observation (the agents'
    concatenated) for single-agent libraries such as Stable-Baselines3."""
    check_choice("flatten", flatten, (False, True))  # before building the env
    return JointEnv(make(env_id, backend=backend, **kwargs), flatten=flatten)
