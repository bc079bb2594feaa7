"""Same seeds give the same episodes, bit for bit, before and after a behaviour-preserving
change: the fingerprints of ``tests/behaviour_hashes.py`` against the recorded ones."""

from __future__ import annotations

import json

import pytest
from behaviour_hashes import CASES, DATA, case_name, episode_hash

RECORDED = json.loads(DATA.read_text())


def test_every_case_is_recorded():
    assert sorted(RECORDED) == sorted(case_name(*c) for c in CASES)


@pytest.mark.parametrize("case", CASES, ids=[case_name(*c) for c in CASES])
def test_episode_is_bitwise_unchanged(case):
    got = episode_hash(*case)
    want = RECORDED[case_name(*case)]
    assert got["ticks"] == want["ticks"], (got, want)
    assert got["sha256"] == want["sha256"], (
        f"{case_name(*case)}: the episode changed ({got} vs recorded {want}); if that is "
        "intended, record again with `python -m tests.behaviour_hashes --write`")
