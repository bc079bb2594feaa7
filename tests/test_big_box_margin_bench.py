"""``python -m eval.bench.big_box_margin``: the probes measure what the tests hold."""

from __future__ import annotations

import json

import pytest

from eval.bench import big_box_margin


def test_probe_reports_each_push_and_its_goal():
    r = big_box_margin.probe(1.0, 1.0, 1.0, seconds=1.0)
    assert r["alone_from_contact"]["goal"] and r["alone_from_contact"]["moved_m"] < 0.02
    assert r["two_from_contact"]["goal"] and r["two_from_contact"]["moved_m"] > 0.2
    assert r["push_alone"]["status"] == "FAILED" and r["push_alone"]["penalised"]
    # the run-up hits the box at speed: measured, not assumed
    assert r["alone_run_up"]["moved_m"] > r["alone_from_contact"]["moved_m"]


def test_main_writes_json(tmp_path, monkeypatch):
    monkeypatch.setattr(big_box_margin, "SCENES", ((1.0, 1.0, 1.0),))
    out = tmp_path / "m.json"
    big_box_margin.main(["--seconds", "0.5", "--json", str(out)])
    d = json.loads(out.read_text())
    assert d["seconds"] == 0.5 and len(d["results"]) == 1
    assert set(d["results"][0]) >= {"alone_run_up", "push_alone", "two_from_contact"}


def test_bad_seconds_is_refused():
    with pytest.raises(SystemExit):
        big_box_margin.main(["--seconds", "0"])
