"""eval.bench.reference_rule: the second (memoryless) score uses the evaluation's own
seeds and leaves training as it was."""

from __future__ import annotations

import json

import pytest

from eval.bench.learning import learning_config
from eval.bench.reference_rule import main, memoryless_return, scoring
from learners.train import METRIC_COLUMNS, Trainer


def small(trace_state: str, **kw):
    return learning_config("dec-hddrqn", "abstract", 4,
                           ["episodes=30", "eval_every=10", "batch_size=4",
                            "replay_capacity=2000", "rnn_hidden=8", f"trace_state={trace_state}",
                            *[f"{k}={v}" for k, v in kw.items()]])


def test_memoryless_score_is_the_evaluation_of_a_memoryless_run(tmp_path, monkeypatch):
    """For a run under the memoryless rule the second score is the run's own evaluation
    (the same episode seeds, the same policy), and scoring it changes no metric."""
    import eval.bench.reference_rule as rr
    import learners.train as train

    seeds = {"run": [], "bench": []}

    def recording(key, fn):
        def wrapped(learner, env, seed):
            seeds[key].append(seed)
            return fn(learner, env, seed)
        return wrapped

    monkeypatch.setattr(train, "greedy_episode", recording("run", train.greedy_episode))
    monkeypatch.setattr(rr, "greedy_episode", recording("bench", rr.greedy_episode))
    col = METRIC_COLUMNS.index("eval_return")
    scores = []

    def score(t: Trainer) -> bool:
        if t.rows[-1][col] is not None:
            scores.append((t.rows[-1][col], memoryless_return(t, t.episode - 1)))
        return False

    a = Trainer(small("memoryless"), tmp_path / "a", progress=False, tensorboard=False)
    a.train(until=score)
    assert len(scores) == 3 and all(c == m for c, m in scores)
    assert seeds["bench"] == seeds["run"] and len(set(seeds["run"])) == 3
    b = Trainer(small("memoryless"), tmp_path / "b", progress=False, tensorboard=False)
    b.train()
    assert [r[:-1] for r in a.rows] == [r[:-1] for r in b.rows]   # all but wall_time


def test_scoring_and_the_report(tmp_path):
    s = scoring([10, 20, 30, 40], [1.0, 5.0, 4.0, 6.0], 4.5)
    assert s["first_episode"] == 20 and s["held"] == pytest.approx(2 / 3)
    assert s["best"] == 6.0 and s["last10_mean"] == 4.0
    assert scoring([10], [1.0], 2.0)["first_episode"] is None
    out = tmp_path / "r.json"
    assert main(["--grid", "4", "--seeds", "1", "--episodes", "20", "--set", "eval_every=10",
                 "--set", "batch_size=4", "--runs-dir", str(tmp_path / "runs"),
                 "--json", str(out)]) == 0
    run = json.loads(out.read_text())["runs"][0]
    assert run["curves"]["episodes"] == [10, 20]
    assert (tmp_path / "runs" / "reference_s0" / "metrics.csv").exists()
    kept = json.loads((tmp_path / "runs" / "reference_s0" / "reference_rule.json").read_text())
    assert kept["curves"] == run["curves"]
    with pytest.raises(SystemExit):
        main(["--target", "1.5", "--runs-dir", str(tmp_path)])
