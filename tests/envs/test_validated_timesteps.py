"""Each MuJoCo domain declares the physics timesteps it was validated at (issue 15)."""

from __future__ import annotations

import pytest

import macmujoco
from macmujoco.domains import DOMAINS
from macmujoco.envs.spec import load

MUJOCO = [env_id for env_id, d in DOMAINS.items() if "mujoco" in d.backends]


@pytest.mark.parametrize("env_id", MUJOCO)
@pytest.mark.parametrize("dt", [0.02, 0.05, 0.1])
def test_unvalidated_timestep_is_refused_naming_the_range(env_id, dt):
    cls = load(DOMAINS[env_id].backends["mujoco"])
    lo, hi = cls.validated_timesteps
    assert lo <= 0.01 <= hi and not lo <= dt <= hi
    with pytest.raises(ValueError, match=rf"physics_timestep={dt} .*validated at .*{hi:g} s"):
        macmujoco.make(env_id, physics_timestep=dt, control_period=0.1 if dt <= 0.1 else dt)


def test_unvalidated_timestep_runs_with_a_warning_when_asked():
    with pytest.warns(UserWarning, match="physics_timestep=0.02"):
        env = macmujoco.make("BoxPushing-v0", grid_size=4, physics_timestep=0.02,
                             allow_unvalidated_timestep=True)
    assert env.sim.physics_timestep == 0.02
