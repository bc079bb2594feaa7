"""The TorchRL environment constructor (its own module, so that the BenchMARL task can
import it without importing the package that imports the task)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from macmujoco.integrations.options import TORCHRL_PIP, check_options

if TYPE_CHECKING:  # pragma: no cover
    from macmujoco.integrations.torchrl_env import MacTorchRLEnv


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
