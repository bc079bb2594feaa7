"""``python -m eval.bench.tool_drop``: a dropped tool's first touch of the floor overlaps
up to one physics step's fall, so drops from a TurtleBot's basket height overlap by
more than the contacts benchmark's 1 cm (measured, not assumed)."""

from __future__ import annotations

import json

import pytest

from eval.bench import tool_drop


def test_the_overlap_of_a_drop_is_bounded_by_one_step_of_fall():
    r = tool_drop.sweep(0, 0.45, 0.01, phases=4)
    assert r["impact_speed_m_s"] == pytest.approx((2 * 9.81 * 0.45) ** 0.5, rel=0.05)
    assert r["depth_max_m"] <= r["step_fall_m"] + 0.001  # detection sees it a step late
    assert r["depth_max_m"] > tool_drop.DEEP_M and r["deep_share"] > 0
    low = tool_drop.sweep(0, 0.03, 0.01, phases=4)  # a short drop stays shallow
    assert low["depth_max_m"] < tool_drop.DEEP_M and low["deep_share"] == 0


def test_main_writes_json(tmp_path):
    out = tmp_path / "drop.json"
    assert tool_drop.main(["--heights", "0.1", "--timesteps", "0.01", "--phases", "1",
                           "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert len(d["drops"]) == 3 and {r["tool"] for r in d["drops"]} == {"tool0", "tool1", "tool2"}


@pytest.mark.parametrize("args", [["--heights", "0"], ["--timesteps", "0.03"],
                                  ["--timesteps", "0.007"], ["--phases", "0"]])
def test_bad_arguments_are_refused(args):
    with pytest.raises(SystemExit):
        tool_drop.main(args)
