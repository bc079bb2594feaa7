"""The vectorised env: per-world macro-action termination, per-world reset, and each world
bitwise the single env it wraps."""

from __future__ import annotations

import numpy as np
import pytest

import macmujoco
from macmujoco.envs.vector import SequentialVectorEnv
from macmujoco.errors import EpisodeOverError


def make() -> object:
    return macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=4, horizon=12)


def first_allowed(infos: dict) -> dict:
    return {a: int(np.flatnonzero(i["action_mask"])[-1]) for a, i in infos.items()}


def test_worlds_step_independently_and_match_the_single_env():
    vec = SequentialVectorEnv(make, 2)
    ref = make()
    assert vec.num_worlds == 2 and vec.possible_agents == ref.possible_agents
    obs, infos = vec.reset([0, 1], [7, 8])
    ref_obs, ref_infos = ref.reset(seed=8)
    for a in ref.possible_agents:
        assert np.array_equal(obs[1][a], ref_obs[a])
    assert vec.ready().all() and vec.active().all()
    w1_infos = infos[1]
    # step world 1 only, as the single env; world 0 stays where it is
    state0 = vec.envs[0].state().copy()
    for _ in range(3):
        acts = first_allowed(w1_infos)
        step = vec.step([None, acts])
        r_obs, r_rew, r_term, r_trunc, r_infos = ref.step(acts)
        assert list(step.stepped) == [False, True] and step.obs[0] is None
        for a in ref.possible_agents:
            assert np.array_equal(step.obs[1][a], r_obs[a])
            assert step.rewards[1][a] == r_rew[a]
        assert vec.ready()[1].tolist() == ref.ready()
        w1_infos = step.infos[1]
    assert np.array_equal(vec.envs[0].state(), state0)
    assert vec.envs[0].tick == 0 and vec.envs[1].tick == 3


def test_per_world_macro_action_termination():
    """ready() is per world and per agent: after a multi-tick macro-action starts in one
    world, that world's agents are not ready while the other world's are."""
    vec = SequentialVectorEnv(make, 2)
    vec.reset([0, 1], [1, 1])
    names = vec.envs[0].action_names[0]
    long = dict.fromkeys(vec.possible_agents, names.index("Move_to_small_box(0)"))
    vec.step([long, None])
    ready = vec.ready()
    assert ready.shape == (2, len(vec.possible_agents))
    assert ready[1].all()
    assert ready[0].tolist() == vec.envs[0].ready()
    assert not ready[0].all(), "a multi-tick macro-action should keep an agent busy"


def test_finished_world_stays_done_until_its_reset():
    vec = SequentialVectorEnv(make, 2)
    _, infos = vec.reset([0, 1], [3, 4])
    ended = False
    for _ in range(12):
        step = vec.step([first_allowed(vec.envs[0]._infos()), None])
        if step.done[0]:
            ended = True
            break
    assert ended
    assert vec.active().tolist() == [False, True]
    assert not vec.ready()[0].any()
    with pytest.raises(EpisodeOverError, match="world 0"):
        vec.step([first_allowed(infos[0]), None])
    vec.reset([0], [3])
    assert vec.active().all() and vec.envs[0].tick == 0


def test_bad_arguments_name_the_problem():
    with pytest.raises(ValueError, match="num_worlds=0"):
        SequentialVectorEnv(make, 0)
    vec = SequentialVectorEnv(make, 2)
    with pytest.raises(ValueError, match="world id 2"):
        vec.reset([2])
    with pytest.raises(ValueError, match="twice"):
        vec.reset([1, 1])
    with pytest.raises(ValueError, match="one entry per world"):
        vec.step([None])
