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
    TorchRLOptions,
    check_options,
)

if TYPE_CHECKING:  # pragma: no cover
    from macmujoco.integrations.benchmarl_task import MacMujocoTask
    from macmujoco.integrations.torchrl_env import MacTorchRLEnv

__all__ = ["ACTION_TYPES", "GROUP", "TorchRLOptions", "check_options", "get_task",
           "make_torchrl_env"]

#: the pip line that installs the tested TorchRL and BenchMARL (``pip install -e .[benchmarl]``)
TORCHRL_PIP = ("pip install torchrl==0.11.1 tensordict==0.11.0 torchvision==0.28.0 "
               "benchmarl==1.5.2")


def make_torchrl_env(env_id: str, backend: str = "abstract", *, actions: str = "macro",
                     num_envs: int = 1, seed: int | None = 0, action_type: str = "categorical",
                     agent_id: bool | None = None, mask_running: bool = True,
                     device: str = "cpu", **env_options: Any) -> MacTorchRLEnv:
    """A TorchRL environment of ``num_envs`` worlds of ``env_id`` (see
    :class:`~macmujoco.integrations.torchrl_env.MacTorchRLEnv` for the keys).

    Args:
        env_id: a registered domain (``"BoxPushing-v0"``, ``"CaptureTarget-v0"``,
            ``"WarehouseToolDelivery-v0"``).
        backend: ``"abstract"`` (reference dynamics) or ``"mujoco"`` (physics).
        actions: ``"macro"`` or ``"primitive"`` (where the domain has it).
        num_envs: worlds stepped together (the env's batch size), >= 1.
        seed: base seed; world k's episodes draw their seeds from ``(seed, k)`` (None:
            unseeded).
        action_type: ``"categorical"`` (an index per agent) or ``"one_hot"``; our
            domains have no continuous actions.
        agent_id: append a one-hot agent id to every observation (None: only where the
            agents differ, the Warehouse).
        mask_running: a running agent's ``action_mask`` allows only its running action
            (the env option of :class:`~macmujoco.envs.base.MacroEnv`; on by default
            here, so a learner records the actions that ran).
        device: torch device of the tensors.
        **env_options: the domain's constructor options (``grid_size=6``, ...).
    """
    opts = check_options(env_id, backend, actions=actions, num_envs=num_envs, seed=seed,
                         action_type=action_type, agent_id=agent_id,
                         mask_running=mask_running, env_options=env_options)
    try:
        from macmujoco.integrations.torchrl_env import MacTorchRLEnv
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(f"make_torchrl_env needs TorchRL ({exc}); install it with "
                          f"`{TORCHRL_PIP}` or `pip install -e .[benchmarl]`") from exc
    return MacTorchRLEnv(opts, device=device)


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
