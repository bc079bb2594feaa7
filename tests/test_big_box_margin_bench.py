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


def test_a_002_s_step_loses_the_margin_that_001_s_holds():
    """Why Box Pushing is validated at 0.01 s only: at the 0.8 box-mass / 0.8 robot-mass
    corner one robot at full torque cannot move the big box with 0.01 s physics steps,
    but moves it with 0.02 s steps (measured; not from the contacts' time constant being
    held at two steps: doubling it at 0.01 s leaves the box in place)."""
    at_01 = big_box_margin.probe(0.8, 1.0, 0.8, seconds=3.0)["alone_from_contact"]
    with pytest.warns(UserWarning, match="physics_timestep=0.02"):
        at_02 = big_box_margin.probe(0.8, 1.0, 0.8, seconds=3.0,
                                     physics_timestep=0.02)["alone_from_contact"]
    assert at_01["goal"] and at_01["moved_m"] < 0.02, at_01
    assert not at_02["goal"] and at_02["moved_m"] > 0.1, at_02


@pytest.mark.parametrize("bad", ["0", "-0.01", "0.5"])
def test_bad_physics_timestep_is_refused(bad):
    with pytest.raises(SystemExit):
        big_box_margin.main(["--physics-timestep", bad])
