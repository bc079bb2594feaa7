"""The torch-free episode helper, the reference-policy names and ``registry.has_backend``."""

from __future__ import annotations

import pytest

import macmujoco
from macmujoco.policies import (
    discounted_return,
    make_policy,
    reference_policy,
    run_episode,
)
from macmujoco.registry import has_backend


def test_reference_policy_names():
    assert reference_policy("BoxPushing-v0") == "optimal"
    assert reference_policy("CaptureTarget-v0") == "optimal"
    assert reference_policy("WarehouseToolDelivery-v0") == "scripted"
    with pytest.raises(ValueError, match="Nope-v0"):
        reference_policy("Nope-v0")


def test_discounted_return_counts_from_tick_zero():
    assert discounted_return([1.0, 2.0, 4.0], 0.5) == 1.0 + 1.0 + 1.0
    assert discounted_return([], 0.9) == 0.0


def test_run_episode_solves_box_pushing_and_reports_every_step():
    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=10)
    steps, acts = [], []
    res = run_episode(env, make_policy("optimal", env), 0,
                      on_step=lambda r, infos: steps.append((r.ticks, r.episode_return)),
                      on_act=lambda actions, infos: acts.append(sorted(actions)))
    assert res.terminated and res.ticks == 13 and res.seed == 0  # 9 to the spots, 4 pushing
    assert res.episode_return == pytest.approx(-0.1 * 13 + 100.0)
    assert res.episode_return == sum(res.rewards)
    assert [t for t, _ in steps] == list(range(14))  # after the reset, then every tick
    assert steps[-1][1] == res.episode_return
    assert acts == [sorted(env.possible_agents)] * 13


def test_run_episode_truncates_at_the_horizon_and_is_reproducible():
    env = macmujoco.make("CaptureTarget-v0", backend="abstract", grid_size=10, horizon=3)
    policy = make_policy("random", env)
    a, b = run_episode(env, policy, 5), run_episode(env, policy, 5)
    assert a.ticks == 3 and not a.terminated
    assert a.rewards == b.rewards


def test_has_backend():
    assert has_backend("BoxPushing-v0", "mujoco") and has_backend("BoxPushing-v0", "abstract")
    assert not has_backend("Nope-v0", "mujoco")
    assert not has_backend("BoxPushing-v0", "quantum")
