"""TorchRL (issue 30): TorchRL's own ``PettingZooWrapper`` takes our envs as they are,
and :func:`macmujoco.integrations.make_torchrl_env` passes ``check_env_specs`` on every
domain, backend and action kind; one group of padded heterogeneous agents; distinct,
reproducible seeds per world; bad requests named. Tests that need TorchRL are skipped
only where it is not installed (``pip install -e .[benchmarl]``)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import warnings

import numpy as np
import pytest

import macmujoco
from macmujoco.domains import DOMAINS
from macmujoco.integrations import make_torchrl_env

needs_torchrl = pytest.mark.skipif(importlib.util.find_spec("torchrl") is None,
                                   reason="torchrl is not installed")

#: small, fast options per (domain, backend)
SMALL = {
    ("BoxPushing-v0", "abstract"): {"grid_size": 6, "horizon": 20},
    ("BoxPushing-v0", "mujoco"): {"grid_size": 4, "horizon": 4},
    ("CaptureTarget-v0", "abstract"): {"grid_size": 4, "horizon": 20},
    ("CaptureTarget-v0", "mujoco"): {"grid_size": 4, "horizon": 4},
    ("WarehouseToolDelivery-v0", "abstract"): {"horizon": 20},
    ("WarehouseToolDelivery-v0", "mujoco"): {"horizon": 4},
}
CASES = [(e, b, k) for (e, b) in SMALL for k in DOMAINS[e].action_kinds]


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # TorchRL's version notices
        yield


@needs_torchrl
@pytest.mark.parametrize("env_id, backend, kind", CASES,
                         ids=[f"{e}-{b}-{k}" for e, b, k in CASES])
def test_check_env_specs_through_the_constructor(env_id, backend, kind):
    from torchrl.envs.utils import check_env_specs

    n = 2 if backend == "abstract" else 1
    env = make_torchrl_env(env_id, backend, actions=kind, num_envs=n,
                           **SMALL[(env_id, backend)])
    check_env_specs(env, seed=0)
    td = env.rollout(3, break_when_any_done=False)
    assert td.batch_size == (n, 3)
    env.close()


@needs_torchrl
@pytest.mark.parametrize("backend", ["abstract", "mujoco"])
def test_torchrls_own_pettingzoo_wrapper_takes_the_env_as_it_is(backend):
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    env = PettingZooWrapper(env=macmujoco.make("BoxPushing-v0", backend=backend,
                                               **SMALL[("BoxPushing-v0", backend)]),
                            use_mask=True, categorical_actions=True, return_state=True)
    check_env_specs(env)
    info = env.reset()["robot", "info"]
    assert set(info.keys()) == {"mac_done", "ready", "cur_mac", "mac_status", "mac_reason",
                                "mac_ticks"}


@needs_torchrl
def test_heterogeneous_agents_in_one_padded_group_with_ids_and_masks():
    env = make_torchrl_env("WarehouseToolDelivery-v0", num_envs=2, seed=3)
    assert env.group_map == {"agents": ["turtlebot_0", "turtlebot_1", "fetch"]}
    td = env.reset()
    obs = td["agents", "observation"]
    world = macmujoco.make("WarehouseToolDelivery-v0", backend="abstract")
    dims = [world.observation_space(a).shape[0] for a in world.possible_agents]
    assert obs.shape == (2, 3, max(dims) + 3)
    np.testing.assert_array_equal(obs[..., max(dims):].numpy(), np.broadcast_to(np.eye(3), (2, 3, 3)))
    assert not obs[:, 0, dims[0]:max(dims)].any()  # the TurtleBots' padding
    mask = td["agents", "action_mask"]
    assert mask.shape == (2, 3, 6)
    assert mask[:, :2, :3].all() and not mask[:, :2, 3:].any() and mask[:, 2].all()
    for _ in range(20):  # random actions never pick a padded action
        act = env.full_action_spec["agents", "action"].rand()
        assert (act[:, :2] < 3).all()


@needs_torchrl
def test_a_running_agent_is_not_ready_and_may_only_continue():
    import torch

    env = make_torchrl_env("BoxPushing-v0", grid_size=6)  # mask_running on by default
    td = env.reset()
    assert td["agents", "ready"].all()
    td["agents", "action"] = torch.tensor([[0, 7]])  # Move_to_small_box(0), Stay
    out = env.step(td)["next"]
    assert out["agents", "ready"][0, :, 0].tolist() == [False, True]
    assert out["agents", "action_mask"][0, 0].tolist() == [True] + [False] * 7
    assert out["agents", "action_mask"][0, 1].all()
    off = make_torchrl_env("BoxPushing-v0", grid_size=6, mask_running=False)
    td = off.reset()
    td["agents", "action"] = torch.tensor([[0, 7]])
    assert off.step(td)["next", "agents", "action_mask"].all()


@needs_torchrl
def test_worlds_get_distinct_reproducible_seeds():
    def starts(seed):
        env = make_torchrl_env("CaptureTarget-v0", grid_size=6, num_envs=4, seed=seed)
        return env.reset()["state"].numpy()

    a, b, c = starts(0), starts(0), starts(1)
    np.testing.assert_array_equal(a, b)
    assert len({row.tobytes() for row in a}) == 4  # every world its own start
    assert not np.array_equal(a, c)


@needs_torchrl
def test_a_partial_reset_resets_only_the_named_worlds():
    import torch

    env = make_torchrl_env("CaptureTarget-v0", grid_size=6, num_envs=3, seed=0)
    env.reset()
    td = env.rand_step(env.reset())
    before = [w.tick for w in env.worlds]
    env.reset(td["next"].exclude("_reset").set("_reset", torch.tensor([[True], [False], [False]])))
    assert [w.tick for w in env.worlds] == [0, *before[1:]] and before[1] == 1


@needs_torchrl
def test_one_hot_actions():
    from torchrl.envs.utils import check_env_specs

    env = make_torchrl_env("WarehouseToolDelivery-v0", action_type="one_hot", horizon=10)
    check_env_specs(env)
    assert env.full_action_spec["agents", "action"].shape == (1, 3, 6)


@pytest.mark.parametrize("kwargs, words", [
    ({"env_id": "Foo-v0"}, ["'Foo-v0'", "BoxPushing-v0", "WarehouseToolDelivery-v0"]),
    ({"env_id": "BoxPushing-v0", "action_type": "continuous"},
     ["'continuous'", "discrete", "'categorical'", "'one_hot'"]),
    ({"env_id": "WarehouseToolDelivery-v0", "actions": "primitive"}, ["'primitive'", "'macro'"]),
    ({"env_id": "BoxPushing-v0", "backend": "warp"}, ["'warp'", "'abstract'", "'mujoco'"]),
    ({"env_id": "BoxPushing-v0", "num_envs": 0}, ["num_envs=0", ">= 1"]),
    ({"env_id": "BoxPushing-v0", "seed": -1}, ["seed=-1"]),
])
def test_bad_requests_name_the_value_and_what_is_allowed(kwargs, words):
    with pytest.raises(ValueError) as err:
        make_torchrl_env(**kwargs)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_importing_macmujoco_and_the_integrations_imports_no_torch():
    code = ("import sys, macmujoco, macmujoco.integrations; "
            "assert 'torch' not in sys.modules and 'torchrl' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
