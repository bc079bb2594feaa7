"""``macmujoco report`` on constructed runs (config.yaml + metrics.csv written here):
the IQM by hand, intervals around their estimate that shrink with more seeds, the
probability of improvement, the best-checkpoint metric on a real tiny run, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from eval.plot import read_run
from eval.report import (
    best_checkpoint,
    bootstrap_ci,
    iqm,
    load_groups,
    probability_of_improvement,
    report,
)
from learners.config import Config
from macmujoco.cli import main

OPT = 80.0


def fake_run(d: Path, seed: int, returns: list[float], algo: str = "dec-hddrqn",
             optimal: float | None = OPT, **cfg) -> Path:
    """A run directory with evaluations every 10 episodes."""
    d.mkdir(parents=True)
    Config(seed=seed, algo=algo, grid_size=4, backend="abstract", **cfg).to_yaml(
        d / "config.yaml")
    with open(d / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "eval_return"])
        for k, r in enumerate(returns):
            w.writerow([10 * k + 5, ""])
            w.writerow([10 * (k + 1), r])
    if optimal is not None:
        (d / "optimal.json").write_text(json.dumps({"discounted": optimal}))
    return d


def sweep_of(root: Path, finals: list[float], algo: str = "dec-hddrqn", points: int = 12,
             **cfg) -> Path:
    """Seeds whose curves ramp up to ``finals[s]`` (constant over the last 10 evals)."""
    for s, v in enumerate(finals):
        fake_run(root / f"seed_{s}", s, list(np.linspace(0, v, points - 10)) + [v] * 10,
                 algo=algo, **cfg)
    return root


def test_iqm_and_intervals_by_hand(tmp_path):
    finals = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 100.0]
    sweep_of(tmp_path / "dec", finals)
    doc = report([tmp_path / "dec"], tmp_path / "rep", absolute=False, reps=500)
    (g,) = doc["groups"]
    # n = 8: floor(8/4) = 2 runs cut at each end -> mean(3, 4, 5, 6)
    assert g["final"]["iqm"]["point"] == pytest.approx(4.5)
    assert g["final"]["mean"]["point"] == pytest.approx(np.mean(finals))
    assert g["final_normalised"]["iqm"]["point"] == pytest.approx(4.5 / OPT)
    for est in ("iqm", "mean"):
        lo, hi = g["final"][est]["ci"]
        assert lo <= g["final"][est]["point"] <= hi and lo < hi
    assert g["n_runs"] == 8 and g["optimal"] == OPT
    for name in ("report.json", "report.md", "curves_boxpushing_v0_4x4_abstract.png",
                 "profile_boxpushing_v0_4x4_abstract.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    assert "| 4.50 [" in (tmp_path / "rep" / "report.md").read_text()


def test_iqm_of_few_values_and_last_n(tmp_path):
    assert iqm(np.array([1.0, 2.0, 3.0])) == pytest.approx(2.0)  # floor(3/4) = 0 cut
    fake_run(tmp_path / "r", 0, [0.0, 10.0, 20.0, 30.0])
    (g,) = load_groups([tmp_path / "r"], last=3)
    assert g.runs[0].final == pytest.approx(20.0) and g.runs[0].n_final == 3
    (g,) = load_groups([tmp_path / "r"], last=10)  # fewer evaluations than asked: all
    assert g.runs[0].final == pytest.approx(15.0) and g.runs[0].n_final == 4


def test_intervals_shrink_with_more_seeds():
    rng = np.random.default_rng(1)
    widths = []
    for n in (5, 40):
        x = rng.normal(50.0, 10.0, n)
        p, lo, hi = bootstrap_ci([x], iqm, reps=1000, seed=0)
        assert lo <= p <= hi
        widths.append(hi - lo)
    assert widths[1] < 0.6 * widths[0]


def test_probability_of_improvement(tmp_path):
    assert probability_of_improvement(np.array([2.0, 3.0]), np.array([1.0, 2.0])) == \
        pytest.approx((1 + 1 + 1 + 0.5) / 4)
    rng = np.random.default_rng(0)
    sweep_of(tmp_path / "cen", list(70 + rng.random(10)), algo="cen-ddrqn")
    sweep_of(tmp_path / "dec", list(10 + rng.random(10)), algo="dec-hddrqn")
    sweep_of(tmp_path / "dec2", list(10 + rng.random(10)), algo="dec-hddrqn", lr=5e-4)
    doc = report([tmp_path / "*"], tmp_path / "rep", absolute=False, reps=500)
    assert len(doc["groups"]) == 3
    poi = {(p["x"].split(" [")[0], p["y"].split(" [")[0], "lr=0.0005" in p["x"],
            "lr=0.0005" in p["y"]): p for p in doc["probability_of_improvement"]}
    cen_dec = next(p for k, p in poi.items() if k[0].startswith("Cen") and not k[3])
    assert cen_dec["point"] == 1.0 and cen_dec["ci"] == [1.0, 1.0]
    dec_cen = next(p for k, p in poi.items() if k[1].startswith("Cen") and not k[2])
    assert dec_cen["point"] == 0.0
    # two Dec groups from the same distribution: about even, and the interval holds 0.5
    dd = next(p for k, p in poi.items() if k[0].startswith("Dec") and k[1].startswith("Dec"))
    assert 0.2 < dd["point"] < 0.8 and dd["ci"][0] < 0.5 < dd["ci"][1]
    # equal scores: exactly one half
    assert probability_of_improvement(np.ones(5), np.ones(7)) == pytest.approx(0.5)


def test_best_checkpoint_and_absolute_metric_on_a_real_run(tmp_path):
    from learners.train import Trainer

    cfg = Config(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30,
                 algo="dec-hddrqn", episodes=20, eval_every=5, eval_episodes=2,
                 checkpoint_every=5, batch_size=8, replay_capacity=3000,
                 eps_decay_episodes=10, mlp_sizes=(16,), rnn_hidden=16, head_size=16)
    run = tmp_path / "runs" / "seed_0"
    Trainer(cfg, run, progress=False, tensorboard=False, keep_checkpoints=0).train()
    curve = read_run(run)
    path, ep, logged, cands = best_checkpoint(run, curve)
    assert cands == 4 and logged == curve.returns.max()
    # ties go to the later checkpoint
    assert ep == max(e for e, r in zip(curve.episodes, curve.returns) if r == logged)
    doc = report([tmp_path / "runs"], tmp_path / "rep", reps=200)
    a = doc["groups"][0]["runs"][0]["absolute"]
    assert a["episode"] == ep and a["episodes"] == 20 and a["candidates"] == 4
    from eval.evaluate import evaluate_run

    assert a["value"] == evaluate_run(run, episodes=20, checkpoint=path).mean_discounted
    # one checkpoint left: that one
    from learners import checkpoint as ckpt

    for _, p in ckpt.list_checkpoints(run)[:-1]:
        p.unlink()
    assert best_checkpoint(run, curve)[1:] == (20, curve.returns[-1], 1)


@pytest.mark.parametrize("make, needle", [
    (lambda t: [], "no run directories"),
    (lambda t: [str(t / "nothing")], "holds no metrics.csv"),
    (lambda t: [str((t / "empty").mkdir() or t / "empty")], "holds no metrics.csv"),
    (lambda t: [str(fake_run(t / "noeval", 0, []))], "without evaluation rows"),
])
def test_bad_input_gives_a_clear_error(tmp_path, make, needle, capsys):
    argv = ["report", *make(tmp_path), "--out", str(tmp_path / "rep"), "--no-absolute"]
    if len(argv) == 4:  # no runs: argparse refuses (nargs="+")
        with pytest.raises(SystemExit):
            main(argv)
        with pytest.raises(FileNotFoundError, match=needle):
            report([], tmp_path / "rep")
        return
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_report_cli(tmp_path, capsys):
    sweep_of(tmp_path / "s", [40.0, 50.0, 60.0])
    assert main(["report", str(tmp_path / "s"), "--out", str(tmp_path / "rep"),
                 "--no-absolute", "--reps", "200", "--last", "5"]) == 0
    assert "final IQM 50.000" in capsys.readouterr().out
    assert json.loads((tmp_path / "rep" / "report.json").read_text())["settings"]["last"] == 5
