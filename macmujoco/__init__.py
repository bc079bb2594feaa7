"""macmujoco: macro-action-based multi-robot RL benchmarks in MuJoCo physics.

``macmujoco.make("BoxPushing-v0", grid_size=10)`` returns a PettingZoo ParallelEnv;
``gymnasium.make("macmujoco/BoxPushing-v0")`` the joint-action Gymnasium view.
Importing this package selects a headless OpenGL backend when none is set (see
:mod:`macmujoco._gl`) and never imports torch.
"""

import gymnasium

from macmujoco import _gl  # noqa: F401  (must run before the first `import mujoco`)
from macmujoco.registry import ENVS, make
from macmujoco.status import Status

__version__ = "0.1.0"
__all__ = ["ENVS", "Status", "make", "__version__"]


def _register_gymnasium() -> None:
    for env_id in ENVS:
        name = f"macmujoco/{env_id}"
        if name not in gymnasium.registry:
            gymnasium.register(
                id=name,
                entry_point="macmujoco.registry:make_joint",
                kwargs={"env_id": env_id},
                disable_env_checker=True,
            )


_register_gymnasium()
