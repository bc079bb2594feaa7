"""A BenchMARL task family over every macmujoco domain (imports BenchMARL and TorchRL;
use :func:`macmujoco.integrations.get_task`), with no edits inside BenchMARL::

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig
    from macmujoco.integrations import get_task

    task = get_task("BoxPushing-v0", backend="abstract", grid_size=6)
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
               model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
               seed=0, config=ExperimentConfig.get_from_yaml()).run()

The env is :func:`~macmujoco.integrations.make_torchrl_env` (already batched: BenchMARL's
``num_envs`` worlds, each seeded apart). Every agent is in the one group ``"agents"``, so
QMIX and VDN mix over the whole team and MAPPO's critic sees every agent and ``"state"``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

from benchmarl.environments.common import TaskClass
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import EnvBase

from macmujoco.integrations.options import GROUP


class MacMujocoTask(TaskClass):
    """One domain, backend, action kind and options as a BenchMARL task; ``config`` holds
    ``env_id``, ``backend``, ``actions``, ``mask_running``, ``agent_id`` and ``options``
    (the domain's constructor options)."""

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device: Any) -> Callable[[], EnvBase]:
        if continuous_actions:
            raise ValueError(
                f"{self.config['env_id']} has discrete actions only (macro-actions or "
                "primitive moves): use a discrete-action algorithm (MAPPO, IPPO, QMIX, VDN, "
                "IQL, ...), not a continuous one (MADDPG, MASAC, ...)")
        from macmujoco.integrations.torchrl_factory import make_torchrl_env

        cfg = copy.deepcopy(self.config)
        return lambda: make_torchrl_env(
            cfg["env_id"], cfg["backend"], actions=cfg["actions"], num_envs=num_envs,
            seed=seed, device=device, mask_running=cfg["mask_running"],
            agent_id=cfg["agent_id"], **cfg["options"])

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def has_render(self, env: EnvBase) -> bool:
        return False  # videos: macmujoco's own recorder (``macmujoco rollout --video``)

    def max_steps(self, env: EnvBase) -> int:
        return int(_base(env).worlds[0].horizon)

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return dict(_base(env).group_map)

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        del spec["state"]
        del spec[GROUP, "action_mask"]
        del spec[GROUP, "ready"]
        return spec

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def state_spec(self, env: EnvBase) -> Composite | None:
        spec = env.full_observation_spec_unbatched
        return Composite({"state": spec["state"].clone()})

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        spec = env.full_observation_spec_unbatched
        group = spec[GROUP]
        return Composite({GROUP: Composite({"action_mask": group["action_mask"].clone()},
                                           shape=group.shape)})

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    @staticmethod
    def log_info(batch: TensorDictBase) -> dict[str, float]:
        """The fraction of agent-ticks that were decisions (``ready``)."""
        ready = batch.get((GROUP, "ready"), None)
        if ready is None:
            return {}
        return {"collection/info/decision_fraction": ready.float().mean().item()}

    @staticmethod
    def env_name() -> str:
        return "macmujoco"

    def __repr__(self) -> str:
        # BenchMARL's refusal of a continuous-action algorithm prints the task: say why
        return super().__repr__() + " [discrete actions only: MAPPO, IPPO, QMIX, VDN, IQL, ...]"


def _base(env: EnvBase) -> Any:
    """The :class:`MacTorchRLEnv` under BenchMARL's transforms."""
    while not hasattr(env, "worlds"):
        env = env.base_env
    return env
