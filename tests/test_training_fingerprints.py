"""Same seed, same training run, bit for bit, before and after a behaviour-preserving
change: the fingerprints of ``tests/training_fingerprints.py`` against the recorded ones."""

from __future__ import annotations

import json

import pytest
import torch
from training_fingerprints import CASES, DATA, run_fingerprint

RECORDED = json.loads(DATA.read_text())


def test_every_case_is_recorded():
    assert sorted(RECORDED["runs"]) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_training_run_is_bitwise_unchanged(name):
    if torch.__version__ != RECORDED["torch"]:
        pytest.skip(f"recorded with torch {RECORDED['torch']}, this is {torch.__version__}")
    got, want = run_fingerprint(name), RECORDED["runs"][name]
    assert got == want, (
        f"{name}: the training run changed ({got} vs recorded {want}); if that is intended, "
        "record again with `python -m tests.training_fingerprints --write`")
