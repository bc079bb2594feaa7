"""A small run of ``eval.bench.solver_options`` (issue 15's speed question): the nominal
options are their own reference, variants set what they name, bad input is refused."""

from __future__ import annotations

import pytest

from eval.bench.solver_options import VARIANTS, main, make_variant, measure


def test_nominal_is_its_own_reference():
    r = measure("BoxPushing-v0", grid_size=4, ticks=20, repeats=1, seeds=1,
                variants={k: VARIANTS[k] for k in ("nominal", "tolerance_1e-6")})
    nominal, tol = r["variants"]["nominal"], r["variants"]["tolerance_1e-6"]
    assert nominal["speedup"] == 1.0 and nominal["same_result"]
    assert nominal["physics_timestep"] == 0.01 and nominal["us_per_mj_step"] > 0
    ticks, ret, terminated = nominal["episodes"][0]
    assert terminated and ticks > 0 and ret > 0  # the scripted policy delivers a box
    assert tol["changes"] == {"tolerance": 1e-6} and "same_result" in tol


def test_variants_apply_options_and_timesteps():
    env = make_variant("BoxPushing-v0", VARIANTS["solver_cg"], grid_size=4)
    assert env.sim.model.opt.solver == VARIANTS["solver_cg"]["solver"]
    env.close()
    env = make_variant("BoxPushing-v0", VARIANTS["timestep_0.02"], grid_size=4)
    assert env.sim.physics_timestep == 0.02
    env.close()
    with pytest.raises(ValueError, match="unknown MuJoCo option 'iterationz'"):
        make_variant("BoxPushing-v0", {"iterationz": 3}, grid_size=4)


def test_cli_rejects_unknown_variants_and_counts(capsys):
    with pytest.raises(SystemExit):
        main(["--variants", "nominal,warp"])
    assert "warp" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--seeds", "0"])
