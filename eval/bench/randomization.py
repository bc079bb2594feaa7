"""The scripted policies under domain randomisation: success rates per domain.

``python -m eval.bench.randomization [--episodes 20] [--randomize default] [--json PATH]``

Per case, the domain's scripted reference policy (:func:`macmujoco.policies.reference_policy`)
runs ``--episodes`` MuJoCo episodes with ``randomize=`` (default ``"default"``: +-20%
masses, friction and actuator strength, small sensor noise, start-pose jitter; see
:mod:`macmujoco.sim.randomize`), seeds 0, 1, ...; success means:

* Box Pushing 6x6 and 10x10 (macro actions): the big box delivered (the +100 tick);
* Warehouse: all three tools delivered (the episode terminates);
* Capture Target 4x4 (macro actions): the target captured.

For each it reports the success rate, the mean episode length (ticks), the failures'
seeds and their last failure reasons (``env.reason``) per agent, and the same policy's result without
randomisation (seed 0) for reference. Units: ticks; wall time in seconds.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco
from macmujoco.domains.box_pushing.spec import BIG_BOX_REWARD
from macmujoco.policies import make_policy, reference_policy, run_episode
from macmujoco.status import Status

_FAILED = Status.FAILED.code

#: (label, env id, constructor options, success test name)
CASES: list[tuple[str, str, dict[str, Any], str]] = [
    ("BoxPushing 6x6", "BoxPushing-v0", {"grid_size": 6}, "big_box"),
    ("BoxPushing 10x10", "BoxPushing-v0", {"grid_size": 10}, "big_box"),
    ("Warehouse", "WarehouseToolDelivery-v0", {}, "terminated"),
    ("CaptureTarget 4x4", "CaptureTarget-v0", {"grid_size": 4}, "terminated"),
]


def episode(env: Any, policy: Any, seed: int, success: str) -> dict[str, Any]:
    """Run one episode; returns its ticks, success and each agent's last failure reasons."""
    reasons: dict[str, list[str]] = {a: [] for a in env.possible_agents}

    def note(result: Any, infos: dict) -> None:
        for a, info in infos.items():
            if info["mac_done"] and info["mac_status"] == _FAILED:
                reasons[a].append(env.reason(a))

    result = run_episode(env, policy, seed, on_step=note)
    ok = (max(result.rewards) >= BIG_BOX_REWARD - 10) if success == "big_box" \
        else result.terminated
    return {"seed": seed, "ticks": result.ticks, "success": bool(ok),
            "failed_reasons": {a: r[-3:] for a, r in reasons.items() if r}}


def measure(label: str, env_id: str, options: dict[str, Any], success: str, episodes: int,
            randomize: str) -> dict[str, Any]:
    """Success rate of the scripted policy with and without ``randomize``."""
    t0 = time.perf_counter()
    nominal_env = macmujoco.make(env_id, backend="mujoco", **options)
    nominal = episode(nominal_env, make_policy(reference_policy(env_id), nominal_env), 0, success)
    env = macmujoco.make(env_id, backend="mujoco", randomize=randomize, **options)
    policy = make_policy(reference_policy(env_id), env)
    runs = [episode(env, policy, s, success) for s in range(episodes)]
    wins = [r["success"] for r in runs]
    out = {"case": label, "env": env_id, "options": options, "policy": reference_policy(env_id),
           "randomize": randomize, "episodes": episodes,
           "success_rate": float(np.mean(wins)),
           "ticks_mean": float(np.mean([r["ticks"] for r in runs])),
           "nominal": {"success": nominal["success"], "ticks": nominal["ticks"]},
           "failures": [r for r in runs if not r["success"]],
           "wall_s": round(time.perf_counter() - t0, 1)}
    print(f"{label:18s} success {out['success_rate']:6.1%} of {episodes} "
          f"(mean {out['ticks_mean']:.1f} ticks; nominal: {'ok' if nominal['success'] else 'FAIL'} "
          f"in {nominal['ticks']} ticks) [{out['wall_s']:.0f} s]", flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=20, help="randomised episodes per case")
    p.add_argument("--randomize", default="default", help="the randomize= option")
    p.add_argument("--cases", default="", help="comma-separated labels (default: all)")
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes {args.episodes} must be >= 1")
    want = {c.strip() for c in args.cases.split(",") if c.strip()}
    unknown = want - {c[0] for c in CASES}
    if unknown:
        p.error(f"unknown --cases {sorted(unknown)}; known: {[c[0] for c in CASES]}")
    results = [measure(*c, args.episodes, args.randomize) for c in CASES
               if not want or c[0] in want]
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        doc = {"command": "python -m eval.bench.randomization " + " ".join(
                   sys.argv[1:] if argv is None else argv),
               "machine": platform.machine(), "results": results}
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
