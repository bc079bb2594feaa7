"""Acceptance test of the reference dynamics: every recorded episode of the authors' code
(``tests/data/reference_episodes``) replays tick for tick through ``backend="abstract"``."""

from __future__ import annotations

import pytest
from reference_replay import FILES, load, replay_file


def test_every_recorded_setting_is_present() -> None:
    assert FILES == [
        "lockstep_bp_macro_N10", "lockstep_bp_macro_N4", "lockstep_bp_macro_N6",
        "lockstep_bp_primitive_N4", "lockstep_bp_primitive_N6",
        "lockstep_warehouse_v0.6", "lockstep_warehouse_v0.8",
    ]
    for name in FILES:
        assert len(load(name)["episodes"]) == 60


@pytest.mark.parametrize("name", FILES)
def test_reference_episodes_replay_exactly(name: str) -> None:
    errors = replay_file(name)
    assert not errors, f"{len(errors)} mismatches, first ones:\n" + "\n".join(errors[:10])
