"""Adapters to other RL libraries (issue 30). Nothing here is imported by
``import macmujoco``, and each adapter imports its library (and torch) only when called.

* :func:`make_torchrl_env`: a batched TorchRL ``EnvBase`` over N worlds of any domain,
  backend and action kind, all agents in one group (``"agents"``; heterogeneous agents
  padded, with an agent id and action masks), distinct seeds per world.
* :func:`get_task`: the same env as a BenchMARL task (MAPPO, IPPO, QMIX, VDN, IQL, ...).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from macmujoco.integrations.options import (
    ACTION_TYPES,
    GROUP,
    TORCHRL_PIP,
    TorchRLOptions,
    check_options,
)
from macmujoco.integrations.torchrl_factory import make_torchrl_env

if TYPE_CHECKING:  # pragma: no cover
    from macmujoco.integrations.benchmarl_task import MacMujocoTask

__all__ = ["ACTION_TYPES", "GROUP", "TorchRLOptions", "check_options", "get_task",
           "make_torchrl_env"]

def get_task(env_id: str, backend: str = "abstract", *, actions: str = "macro",
             mask_running: bool = True, agent_id: bool | None = None,
             **env_options: Any) -> MacMujocoTask:
    """A BenchMARL task of ``env_id`` (the arguments as :func:`make_torchrl_env`'s;
    BenchMARL chooses the number of worlds, the seed and the device)."""
    check_options(env_id, backend, actions=actions, num_envs=1, seed=0,
                  action_type="categorical", agent_id=agent_id, mask_running=mask_running,
                  env_options=env_options)
    try:
        from macmujoco.integrations.benchmarl_task import MacMujocoTask
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(f"get_task needs BenchMARL ({exc}); install it with "
                          f"`{TORCHRL_PIP}` or `pip install -e .[benchmarl]`") from exc
    # the name goes into BenchMARL's folder names: no "/" or "="
    opts = "".join(f"_{k}{v}" for k, v in sorted(env_options.items()))
    name = f"{env_id.split('-')[0].lower()}_{backend}_{actions}{opts}".replace("/", "-")
    return MacMujocoTask(name=name, config={
        "env_id": env_id, "backend": backend, "actions": actions,
        "mask_running": mask_running, "agent_id": agent_id, "options": dict(env_options)})
