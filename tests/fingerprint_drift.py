"""How far the training fingerprints drift across CPU code paths, and how far the negative
controls move them: the measurements behind ``RTOL`` in ``tests/training_fingerprints.py``.

    python -m tests.fingerprint_drift            # every setting of SETTINGS, every case
    python -m tests.fingerprint_drift --controls # the negative controls' effects
    python -m tests.fingerprint_drift --settings 'ATEN_CPU_CAPABILITY=default'

Each setting runs in its own process (the variables must be set before torch loads) and
its fingerprints are compared with the recorded ones (``tests/data/
training_fingerprints.json``): per case, the exact entries that differ and the largest
relative error of a tolerant statistic, and the smallest greedy Q-gap.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: environment settings (a space-separated list of VAR=value; "" = none).
SETTINGS = [""] + [
    " ".join(p for p in (f"ATEN_CPU_CAPABILITY={a}" if a else "",
                         f"MKL_CBWR={m}" if m else "") if p)
    for a in ("", "default", "avx2", "avx512") for m in ("", "COMPATIBLE", "AVX2", "AVX512")
    if a or m
] + ["ONEDNN_MAX_CPU_ISA=AVX2", "ATEN_CPU_CAPABILITY=default MKL_CBWR=COMPATIBLE "
     "ONEDNN_MAX_CPU_ISA=SSE41"]


def _child(what: str) -> None:
    """In the subprocess: print the fingerprints (cases, or the controls) as JSON."""
    import numpy as np
    import pytest
    import torch
    import training_fingerprints as tf

    if what == "cases":
        out = {}
        for name in tf.CASES:
            run = tf.run_case(name)
            out[name] = tf.fingerprint(*run)
            out[name]["q"] = np.concatenate(run[3].q).tolist()
    else:
        out = {}
        for c in tf.CONTROLS:
            with pytest.MonkeyPatch.context() as mp:
                out[c] = tf.control_fingerprint(c, mp)
    print(json.dumps({"capability": torch.backends.cpu.get_cpu_capability(), "runs": out}))


def _cpu_lacks(setting: str) -> str | None:
    """Why this CPU cannot run ``setting`` (an AVX-512 path on a CPU without it), or None."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    if "avx512" in setting.lower() and "avx512f" not in flags:
        return "this CPU has no AVX-512"
    return None


def _run(setting: str, what: str) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("ATEN_CPU_CAPABILITY", "MKL_CBWR", "ONEDNN_MAX_CPU_ISA")}
    env.update(dict(p.split("=", 1) for p in setting.split()))
    env["PYTHONPATH"] = str(ROOT / "tests") + os.pathsep + str(ROOT)
    out = subprocess.run([sys.executable, "-m", "fingerprint_drift", "--child", what],
                         cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controls", action="store_true", help="the negative controls' effects")
    ap.add_argument("--settings", nargs="*", help="settings to run (default SETTINGS)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.child)
        return
    sys.path.insert(0, str(ROOT / "tests"))
    import training_fingerprints as tf

    recorded = json.loads(tf.DATA.read_text())["runs"]
    if args.controls:
        got = _run("", "controls")["runs"]
        for c, fp in got.items():
            want = recorded[tf.CONTROL_CASE]
            exact = sorted({m.key for m in tf.compare(fp, want) if m.part == "exact"})
            print(f"{c:34s} tolerant max rel err {tf.max_relative_error(fp, want):9.3g}  "
                  f"exact differs: {', '.join(exact) or '-'}")
        return
    import numpy as np

    q0: dict[str, np.ndarray] = {}
    for setting in args.settings if args.settings is not None else SETTINGS:
        why = _cpu_lacks(setting)
        if why:
            print(f"[{setting}] not run: {why}")
            continue
        t0 = time.perf_counter()
        res = _run(setting, "cases")
        print(f"[{setting or 'no setting'}] capability {res['capability']} "
              f"({time.perf_counter() - t0:.0f} s)")
        for name, fp in res["runs"].items():
            want = recorded[name]
            exact = sorted({m.key for m in tf.compare(fp, want) if m.part == "exact"})
            errs = tf.relative_errors(fp, want)
            worst = max(errs, key=errs.get) if errs else "-"
            g, q = fp["greedy_gap"], np.array(fp["q"])
            q0.setdefault(name, q)   # the Q-values of the first setting run
            dq = float(np.abs(q - q0[name]).max()) if q.shape == q0[name].shape else np.inf
            print(f"  {name:36s} max rel err {errs.get(worst, 0.0):9.3g} ({worst})  "
                  f"Q differs by {dq:.2g}  min greedy gap {g['min']:.3g} (|Q| "
                  f"{g['q_at_min']:.3g}, max {g['max_abs_q']:.3g})  exact differs: "
                  f"{', '.join(exact) or '-'}")


if __name__ == "__main__":
    main()
