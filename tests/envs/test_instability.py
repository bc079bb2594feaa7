"""An unstable physics tick ends the episode truncated instead of raising (every MuJoCo
env): the state is put back to the tick's start, the reason is reported, and the next
episode is bitwise that of a fresh env."""

from __future__ import annotations

import math

import numpy as np
import pytest

import macmujoco
from macmujoco.errors import EpisodeOverError
from macmujoco.status import describe_reason, describe_status


def _one_shot_nan():
    """A control hook that makes the state non-finite once (MuJoCo then warns)."""
    fired = []

    def hook(s):
        if not fired:
            fired.append(True)
            s.data.qvel[0] = math.nan
    return hook


@pytest.mark.parametrize("env_id,kwargs", [("BoxPushing-v0", {"grid_size": 4}),
                                           ("CaptureTarget-v0", {"grid_size": 4})])
def test_unstable_tick_ends_the_episode_truncated(env_id, kwargs):
    env = macmujoco.make(env_id, **kwargs)
    obs, _ = env.reset(seed=3)
    stay = {a: 0 for a in env.possible_agents}
    obs, *_ = env.step(stay)
    start_qpos = env.sim.data.qpos.copy()
    hook = _one_shot_nan()
    env.sim.control_hooks.append(hook)
    with pytest.warns(RuntimeWarning, match="simulation unstable"):
        obs2, rew, term, trunc, infos = env.step(stay)
    assert all(trunc.values()) and not any(term.values())
    assert set(rew.values()) == {0.0} and env.agents == []
    for a in env.possible_agents:
        assert infos[a]["unstable"] is True
        assert "simulation unstable at tick" in env.reason(a)
        assert describe_reason(infos[a]["mac_reason"]) == "simulation unstable"
        assert describe_status(infos[a]["mac_status"]) == "failed" and infos[a]["mac_done"]
        assert env.reason(a).startswith("simulation unstable")
        np.testing.assert_array_equal(obs2[a], obs[a])
    # put back to the tick's start: finite, the state it had
    np.testing.assert_array_equal(env.sim.data.qpos, start_qpos)
    assert np.isfinite(env.state()).all()
    with pytest.raises(EpisodeOverError):
        env.step(stay)
    env.sim.control_hooks.remove(hook)
    # the next episode is bitwise that of a fresh env
    fresh = macmujoco.make(env_id, **kwargs)
    for e in (env, fresh):
        e.reset(seed=5)
    for _ in range(3):
        a, b = env.step(stay), fresh.step(stay)
        for k in env.possible_agents:
            np.testing.assert_array_equal(a[0][k], b[0][k])
    np.testing.assert_array_equal(env.sim.data.qpos, fresh.sim.data.qpos)
