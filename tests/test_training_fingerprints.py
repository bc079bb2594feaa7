"""Same seed, same training run, before and after a behaviour-preserving change, on any
x86-64 machine: the portable fingerprints of ``tests/training_fingerprints.py`` (the
discrete trajectory exactly, the floats within ``RTOL``) against the recorded ones; and
the negative controls, changes to training that the comparison must catch.

Measured drift, control effects and the choice of ``RTOL``: the docstring of
``tests/training_fingerprints.py`` (``python -m tests.fingerprint_drift`` measures them).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from training_fingerprints import (
    CASES,
    CONTROL_CASE,
    CONTROLS,
    DATA,
    MIN_RELATIVE_GAP,
    RTOL,
    compare,
    control_fingerprint,
    max_relative_error,
    run_fingerprint,
)

RECORDED = json.loads(DATA.read_text())
ROOT = Path(__file__).resolve().parent.parent


def _same_torch() -> None:
    if torch.__version__ != RECORDED["torch"]:
        pytest.skip(f"recorded with torch {RECORDED['torch']}, this is {torch.__version__}")


def _explain(name: str, got: dict, mismatches: list) -> str:
    lines = "\n  ".join(str(m) for m in mismatches[:20])
    return (f"{name}: the training run changed:\n  {lines}\n(nearest greedy tie of this "
            f"run: {got['greedy_gap']}); if that is intended, record again with "
            "`python -m tests.training_fingerprints --write`")


def test_every_case_is_recorded():
    assert sorted(RECORDED["runs"]) == sorted(CASES)
    assert RECORDED["rtol"] == RTOL


@pytest.mark.parametrize("name", sorted(CASES))
def test_training_run_matches_the_recorded_fingerprint(name):
    _same_torch()
    got, want = run_fingerprint(name), RECORDED["runs"][name]
    mismatches = compare(got, want)
    assert not mismatches, _explain(name, got, mismatches)


@pytest.mark.parametrize("name", sorted(CASES))
def test_no_recorded_greedy_decision_is_a_near_tie(name):
    """The exact part holds across CPUs only while no greedy decision flips: the recorded
    runs keep every one far from a tie (their Q-values differ across CPU code paths by
    ~1e-7)."""
    g = RECORDED["runs"][name]["greedy_gap"]
    assert g["min"] > MIN_RELATIVE_GAP * max(g["max_abs_q"], 1.0), g


@pytest.mark.parametrize("control", sorted(CONTROLS))
def test_a_change_to_training_fails_the_comparison(control, monkeypatch):
    """Negative controls: each change fails the comparison, in every part that
    CONTROLS says catches it (each part alone would), by far more than the tolerance."""
    _same_torch()
    got = control_fingerprint(control, monkeypatch)
    mismatches = compare(got, RECORDED["runs"][CONTROL_CASE])
    assert mismatches, f"{control}: the comparison did not notice the change"
    parts = {m.part for m in mismatches}
    for part in CONTROLS[control][1]:
        assert part in parts, f"{control}: the {part} part did not notice it ({mismatches})"
    if "tolerant" in CONTROLS[control][1]:
        assert max_relative_error(got, RECORDED["runs"][CONTROL_CASE]) > 10 * RTOL


def test_the_comparison_allows_rounding_and_nothing_more():
    """A perturbation of the recorded floats below RTOL passes; one above it, or any
    change to the exact part, fails."""
    want = RECORDED["runs"][CONTROL_CASE]

    def scaled(f: float) -> dict:
        got = json.loads(json.dumps(want))
        for p, s in got["tolerant"]["tensors"].items():
            got["tolerant"]["tensors"][p] = [s[0] * (1 + f)] + s[1:]
        got["tolerant"]["loss"] = [None if x is None else x * (1 + f)
                                   for x in got["tolerant"]["loss"]]
        return got

    assert compare(want, want) == []
    assert compare(scaled(RTOL / 10), want) == []
    assert {m.part for m in compare(scaled(RTOL * 10), want)} == {"tolerant"}
    got = json.loads(json.dumps(want))
    got["exact"]["actions"]["sha"] = "0" * 32
    assert [m.key for m in compare(got, want)] == ["actions.sha"]


def test_training_run_matches_under_the_generic_cpu_kernels(tmp_path):
    """Another CPU code path in every suite run: one case in a process with ATen's
    generic (non-vector) kernels and MKL's compatible mode matches the recorded
    fingerprint (recorded with the machine's own)."""
    _same_torch()
    name = "box_pushing_cen-ddrqn"
    env = {**os.environ, "ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE",
           "PYTHONPATH": os.pathsep.join([str(ROOT / "tests"), str(ROOT)])}
    code = ("import json, torch, training_fingerprints as tf; "
            f"print(json.dumps([torch.backends.cpu.get_cpu_capability(), "
            f"tf.run_fingerprint({name!r})]))")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True)
    capability, got = json.loads(out.stdout.splitlines()[-1])
    assert capability == "DEFAULT"
    mismatches = compare(got, RECORDED["runs"][name])
    assert not mismatches, _explain(name, got, mismatches)
