"""A small run of ``eval.bench.contacts`` (issue 15): random-policy episodes show no
tilted robot, no deep contact and no instability."""

from __future__ import annotations

import pytest

from eval.bench.contacts import main, measure


@pytest.mark.parametrize("env_id,episodes", [("BoxPushing-v0", 12), ("CaptureTarget-v0", 12),
                                             ("WarehouseToolDelivery-v0", 2)])
def test_random_episodes_have_no_contact_artefacts(env_id, episodes):
    r = measure(env_id, episodes, grid_size=4)
    assert r["episodes"] == episodes and r["ticks"] > 0
    assert (r["tilted"], r["deep"], r["robot_deep"], r["unstable"]) == (0, 0, 0, 0), r
    assert r["worst_tilt_deg"] < 30.0 and r["worst_depth_m"] < 0.01
    # robots do touch things in these episodes, and those contacts are shallow
    assert 0.0 < r["worst_robot_depth_m"] <= r["worst_depth_m"], r


def test_a_deep_tool_contact_is_not_counted_as_a_robot_one():
    """Random Warehouse episode 12 (the 1000-episode run): a tool the Fetch lost falls
    onto the floor and overlaps it 12 mm; no robot contact is that deep."""
    from eval.bench import contacts

    r = contacts.measure("WarehouseToolDelivery-v0", 13)
    assert r["deep"] >= 1 and [12, 0.0122, "floor", "tool2/bar"] in r["deep_seeds"], r
    assert r["robot_deep"] == 0 and r["worst_robot_depth_m"] < 0.01, r


def test_cli_rejects_no_episodes():
    with pytest.raises(SystemExit):
        main(["--episodes", "0"])


def test_warehouse_with_the_servo_hand():
    """``--human-hand servo`` builds the Warehouse with the servo-driven hand."""
    r = measure("WarehouseToolDelivery-v0", 1, human_hand="servo")
    assert r["episodes"] == 1 and (r["tilted"], r["deep"], r["unstable"]) == (0, 0, 0), r
    with pytest.raises(SystemExit):
        main(["--human-hand", "robot"])
