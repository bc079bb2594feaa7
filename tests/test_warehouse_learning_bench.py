"""eval.bench.warehouse_learning: figures read from run directories, cross-backend evals."""

from __future__ import annotations

import json

import pytest

from eval.bench import warehouse_learning as wl
from learners.train import Trainer


def test_report_from_a_saved_abstract_run(tmp_path):
    cfg = wl.run_config("abstract_cen-ddrqn").replace(
        episodes=10, eval_every=5, checkpoint_every=10, batch_size=2, replay_capacity=3000,
        mlp_sizes=(8,), rnn_hidden=8, head_size=8)
    run = tmp_path / "abstract_cen-ddrqn_s0"
    Trainer(cfg, run, progress=False, tensorboard=False).train()
    out = tmp_path / "wh.json"
    rep = wl.main(["--runs-dir", str(tmp_path), "--from-runs", "--runs", "abstract_cen-ddrqn",
                   "--eval-episodes", "1", "--json", str(out)])
    assert json.loads(out.read_text()) == json.loads(json.dumps(rep))
    # the scripted policy's returns: all three tools delivered on both backends
    assert rep["scripted_return"]["abstract"] == pytest.approx(260.0)
    assert rep["scripted_return"]["mujoco_speed_0.6"] == pytest.approx(254.0)
    assert rep["scripted_return"]["mujoco_speed_0.8"] > 254.0      # faster robots
    entry = rep["runs"]["abstract_cen-ddrqn"]
    (r,) = entry["seeds"]
    assert r["config"]["episodes"] == 10 and r["scripted_return"] == pytest.approx(260.0)
    assert r["reached"] == (r["best_eval"] >= 0.9 * 260.0)
    assert entry["reached"] == int(r["reached"])
    assert r["eval_abstract"]["backend"] == "abstract"
    assert r["eval_mujoco"]["backend"] == "mujoco" and r["eval_mujoco"]["trained_episodes"] == 10
    assert "eval_mujoco_speed_0.8" not in r                        # only for physics runs


def test_bad_arguments_are_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        wl.main(["--runs-dir", str(tmp_path), "--runs", "bogus"])
    assert "bogus" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        wl.main(["--runs-dir", str(tmp_path), "--seeds", "0"])
    assert "--seeds must be >= 1" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown run 'x'"):
        wl.run_config("x")


def test_abstract_dec_run_is_the_cen_budget_with_the_dec_preset():
    dec, cen = wl.run_config("abstract_dec-hddrqn", seed=3), wl.run_config("abstract_cen-ddrqn")
    assert (dec.algo, dec.backend, dec.seed) == ("dec-hddrqn", "abstract", 3)
    assert (dec.episodes, dec.eps_decay_episodes) == (cen.episodes, cen.eps_decay_episodes)
    assert (dec.episodes, dec.eps_decay_episodes) == (2000, 1500)
    assert dec.hysteresis_start == pytest.approx(0.2) and cen.hysteresis_start == 1.0
