"""``python -m eval.reproduce``: training into the archive, the report from it, verdicts
computed from the archived metrics, bad input. The experiments are shrunk to a few dozen
episodes of Box Pushing 4x4 (the protocol's settings otherwise)."""

from __future__ import annotations

import csv
import gzip
import json
from pathlib import Path

import pytest

from eval import reproduce as rp

TINY = ("grid_size=4", "horizon=30", "episodes=40", "eps_decay_episodes=30", "eval_every=5",
        "batch_size=8", "replay_capacity=3000", "mlp_sizes=[16,16]", "rnn_hidden=16",
        "head_size=16", "checkpoint_every=20")


@pytest.fixture
def tiny(monkeypatch):
    """The anchor claim's experiments at a tiny budget (same presets and rules)."""
    small = {}
    for name in rp.CLAIMS["A"].experiments:
        e = rp.EXPERIMENTS[name]
        over = tuple(o for o in e.overrides if not o.startswith("episodes=")) + TINY
        small[name] = rp.Experiment(e.name, e.label, e.preset, over, seeds=2)
    monkeypatch.setattr(rp, "EXPERIMENTS", {**rp.EXPERIMENTS, **small})
    return small


def test_train_archives_finished_runs_and_the_report_reads_them(tiny, tmp_path):
    out, archive, report = tmp_path / "out", tmp_path / "archive", tmp_path / "report"
    names = ["bp10_dec_authors", "bp10_dec_authors_minus_drop_unfinished"]
    new = rp.train([rp.CLAIMS["A"]], seeds=None, launcher="batch", workers=1,
                   seeds_per_process=2, out=out, archive=archive, experiments=names,
                   progress=False)
    assert sorted(p.relative_to(archive).as_posix() for p in new) == sorted(
        f"{n}/seed_{s}" for n in names for s in (0, 1))
    for p in new:      # metrics, config, optimum; never a checkpoint
        assert sorted(f.name for f in p.iterdir()) == ["config.yaml", "machine.json",
                                                        "metrics.csv.gz", "optimal.json"]
    # a run whose end-of-run output did not write its optimum gets one when archived
    import shutil
    (out / names[0] / "seed_1" / "optimal.json").unlink()
    shutil.rmtree(archive / names[0] / "seed_1")
    assert rp.archive_runs(rp.EXPERIMENTS[names[0]], out, archive) == [
        archive / names[0] / "seed_1"]
    assert (archive / names[0] / "seed_1" / "optimal.json").read_text() == \
        (archive / names[0] / "seed_0" / "optimal.json").read_text()
    # a second call trains nothing and archives nothing new
    assert rp.train([rp.CLAIMS["A"]], seeds=None, launcher="batch", workers=1,
                    seeds_per_process=2, out=out, archive=archive, experiments=names,
                    progress=False) == []
    rows = rp.report_claims(archive, report, [rp.CLAIMS["A"]], full_reports=False)
    v = rows[0]["verdict"]
    assert v.verdict in ("holds", "does not hold")
    # the verdict's counts are the archived final evaluations, recounted here
    opt = json.loads((archive / names[0] / "seed_0" / "optimal.json").read_text())["discounted"]
    last = []
    for s in (0, 1):
        with gzip.open(archive / names[0] / f"seed_{s}" / "metrics.csv.gz", "rt",
                       newline="") as f:
            ev = [r for r in csv.DictReader(f) if r["eval_return"]]
        last.append((float(ev[-1]["eval_return_reset"]), float(ev[-1]["eval_return"])))
    assert v.numbers["reset_final_at_95"] == sum(r >= 0.95 * opt for r, _ in last)
    assert v.numbers["carried_final_at_95"] == sum(c >= 0.95 * opt for _, c in last)
    assert list(v.numbers["ablations"]) == [names[1]]
    saved = json.loads((report / "A" / "verdict.json").read_text())
    assert saved["verdict"] == v.verdict and saved["numbers"]["n"] == 2
    text = (report / "README.md").read_text()
    assert "| A: The authors' code explains" in text and f"**{v.verdict}**" in text
    assert "| bp10_dec_authors | authors'-code Dec-HDDRQN |" in text
    assert any(report.glob("A/paper_*.png"))


def test_from_runs_reports_every_claim_and_marks_missing_ones_pending(tiny, tmp_path, capsys):
    archive = tmp_path / "archive"
    rp.train([rp.CLAIMS["A"]], seeds=[0], launcher="batch", workers=1, seeds_per_process=1,
             out=tmp_path / "out", archive=archive, experiments=["bp10_dec_authors"],
             progress=False)
    assert rp.main(["--from-runs", str(archive), "--report-dir", str(tmp_path / "r"),
                    "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    by_id = {ln.split(":")[0]: ln for ln in lines}
    assert set(by_id) == set(rp.CLAIMS)
    assert "pending" in by_id["C3"] and "pending" in by_id["C5"]
    assert "pending" not in by_id["A"].split(":")[1]
    assert (tmp_path / "r" / "README.md").is_file()


def test_run_measures_on_a_constructed_curve():
    import numpy as np
    r = rp.Run(0, {}, np.arange(10, 110, 10), np.array([0, 5, 10, 9.6, 2, 10, 10, 3, 10, 10.]),
               None, 1.0, 10.0)
    assert r.first_hit() == 30                      # 10 >= 9.5 first at episode 30
    assert r.held() == pytest.approx(5 / 7)         # of the 7 after it, 5 are >= 9.5
    assert r.final() == pytest.approx(np.mean(r.carried))
    assert rp.Run(0, {}, np.arange(3), np.zeros(3), None, 1.0, 10.0).first_hit() is None


def test_bad_input_is_refused_by_name(tmp_path, capsys):
    assert rp.main(["--claims", "C9"]) == 2
    assert "unknown claim(s) ['C9']" in capsys.readouterr().err
    assert rp.main(["--from-runs", str(tmp_path / "nope")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"unknown experiment\(s\) \['bp99'\]"):
        rp.train([rp.CLAIMS["C2"]], seeds=[0], launcher="batch", workers=1,
                 seeds_per_process=1, out=tmp_path, archive=tmp_path, experiments=["bp99"])
    assert rp.main(["--workers", "0", "--from-runs", str(tmp_path)]) == 2


def test_every_experiment_is_a_valid_config():
    for e in rp.EXPERIMENTS.values():
        c = e.config()
        assert c.episodes >= 1, e.name
    assert set(n for c in rp.CLAIMS.values() for n in c.experiments) <= set(rp.EXPERIMENTS)
    assert rp.EXPERIMENTS["bp10_dec_authors"].config().authors_rules == rp.AUTHORS
    # the running anchor's command: the preset at 8000 episodes
    assert rp.EXPERIMENTS["bp10_dec_authors"].config().episodes == 8000
    assert Path(rp.DEFAULT_ARCHIVE).as_posix() == "docs/results/paper/runs"


def test_the_committed_report_is_what_the_committed_runs_give(tmp_path):
    """``--from-runs`` on ``docs/results/paper/runs`` regenerates, in under a minute,
    the verdicts committed beside them (``docs/results/paper/<claim>/verdict.json``)."""
    import time
    root = Path(__file__).resolve().parents[1] / "docs" / "results" / "paper"
    t0 = time.perf_counter()
    assert rp.main(["--from-runs", str(root / "runs"), "--report-dir", str(tmp_path),
                    "--quiet"]) == 0
    assert time.perf_counter() - t0 < 60
    committed = sorted(root.glob("*/verdict.json"))
    assert committed, "no committed verdicts"
    for path in committed:
        want = json.loads(path.read_text())
        got = json.loads((tmp_path / path.parent.name / "verdict.json").read_text())
        assert got["verdict"] == want["verdict"] and got["ours"] == want["ours"], path
    assert (tmp_path / "README.md").read_text() == (root / "README.md").read_text()
