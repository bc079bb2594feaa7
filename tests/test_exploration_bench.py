"""eval.bench.exploration: random-policy coordination statistics of Box Pushing."""

from __future__ import annotations

import json

import pytest

import macmujoco
from eval.bench import exploration as ex
from macmujoco.policies import RandomPolicy, run_episode


def test_abstract_statistics_match_a_plain_random_rollout():
    r = ex.measure("abstract", 6, 300, seed=0, horizon=60)
    assert r["episodes"] == 300 and r["horizon"] == 60
    assert sum(r["ended"].values()) == pytest.approx(1.0)
    # the same seeds through the library's own random policy end the same way
    env = macmujoco.make("BoxPushing-v0", backend="abstract", grid_size=6, horizon=60)
    eps = [run_episode(env, RandomPolicy(env), k) for k in range(300)]
    big = sum(e.terminated and max(e.rewards) > 50 for e in eps) / 300
    assert r["ended"]["big box"] == pytest.approx(big) == pytest.approx(r["joint_pushes"])
    assert r["ticks"] == pytest.approx(sum(e.ticks for e in eps) / 300)
    assert r["ended"]["horizon"] == pytest.approx(sum(not e.terminated for e in eps) / 300)
    # one joint push holds one push of each robot at the big box
    assert r["p_joined"] == pytest.approx(r["joint_pushes"] / r["pushes_at_big_box"])
    assert 0.0 < r["p_joined"] < 1.0
    assert r["hysteresis_bound"] == pytest.approx(15 * r["p_joined"] / (1 - r["p_joined"]))
    assert r["hysteresis_bound_scaled_td"] ** 2 == pytest.approx(r["hysteresis_bound"])
    # abstract turns and Stay take one tick; moves and pushes longer on average
    assert r["duration"]["Turn_left"] == r["duration"]["Stay"] == 1.0
    assert r["duration"]["Move_to_small_box(0)"] > 1.0


def test_mujoco_run_and_json(tmp_path, capsys):
    out = tmp_path / "x.json"
    assert ex.main(["--backends", "mujoco", "--episodes", "2", "--decision-tick", "2.0",
                    "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    m = data["backends"]["mujoco"]
    assert m["episodes"] == 2 and 1 <= m["ticks"] <= 60 and m["decision_tick"] == 2.0
    assert "p_joined" in capsys.readouterr().out


@pytest.mark.parametrize("argv, bad", [(["--backends", "physics"], "physics"),
                                       (["--episodes", "0"], "--episodes=0")])
def test_bad_arguments_are_named(argv, bad):
    with pytest.raises(SystemExit, match=bad):
        ex.main(argv)
