"""Bitwise fingerprints of whole episodes, per domain, backend and policy.

A behaviour-preserving change (a restructuring, a speed-up) must leave every tick of
every environment unchanged: :func:`episode_hash` hashes, tick by tick, every
observation, reward, termination, truncation, every ``infos`` entry (in its recorded
form: :func:`recorded_infos`) and ``state()`` of one episode run with a scripted or a seeded random policy. ``tests/data/
behaviour_hashes.json`` holds the fingerprints of the code they were recorded on;
``tests/test_behaviour_hashes.py`` checks them. After a change that is *meant* to change
behaviour, record them again (and say so in the commit):

    python -m tests.behaviour_hashes --write

MuJoCo fingerprints are bitwise only for one MuJoCo build on one CPU architecture
(x86-64 here); the abstract ones hold everywhere.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

import macmujoco
from macmujoco.policies import make_policy
from macmujoco.status import UNSTABLE, describe_status, reason_code

DATA = Path(__file__).parent / "data" / "behaviour_hashes.json"

#: (env id, backend, options, policy, seed): small, fast episodes of every domain/backend
CASES: list[tuple[str, str, dict[str, Any], str, int]] = [
    ("BoxPushing-v0", "abstract", {"grid_size": 10}, "optimal", 0),
    ("BoxPushing-v0", "abstract", {"grid_size": 6}, "random", 1),
    ("BoxPushing-v0", "abstract", {"grid_size": 6, "actions": "primitive"}, "random", 2),
    ("BoxPushing-v0", "abstract", {"grid_size": 7}, "random", 3),
    ("CaptureTarget-v0", "abstract", {"grid_size": 10}, "optimal", 4),
    ("CaptureTarget-v0", "abstract", {"grid_size": 6}, "random", 5),
    ("CaptureTarget-v0", "abstract", {"grid_size": 6, "actions": "primitive"}, "random", 6),
    ("WarehouseToolDelivery-v0", "abstract", {}, "scripted", 7),
    ("WarehouseToolDelivery-v0", "abstract", {"turtlebot_speed": 0.8}, "random", 8),
    ("BoxPushing-v0", "mujoco", {"grid_size": 4}, "optimal", 0),
    ("BoxPushing-v0", "mujoco", {"grid_size": 6, "horizon": 12}, "random", 1),
    ("CaptureTarget-v0", "mujoco", {"grid_size": 4, "horizon": 12}, "optimal", 2),
    ("CaptureTarget-v0", "mujoco", {"grid_size": 4, "horizon": 8, "actions": "primitive"},
     "random", 3),
    ("WarehouseToolDelivery-v0", "mujoco", {"horizon": 14}, "scripted", 4),
    ("WarehouseToolDelivery-v0", "mujoco", {"horizon": 10}, "random", 5),
]


def case_name(env_id: str, backend: str, options: dict[str, Any], policy: str,
              seed: int) -> str:
    """A readable key of one case."""
    opts = ",".join(f"{k}={v}" for k, v in sorted(options.items()))
    return f"{env_id}/{backend}/{opts}/{policy}/seed{seed}"


def feed(h: Any, x: Any) -> None:
    """Feed ``x`` (nested dicts, lists and tuples of arrays, torch tensors and scalars)
    into hash ``h``, its structure, dtypes and shapes included (shared with
    ``tests/training_fingerprints.py``)."""
    if isinstance(x, dict):
        for k in sorted(x, key=str):
            h.update(str(k).encode())
            feed(h, x[k])
    elif isinstance(x, (list, tuple)):
        h.update(b"[")
        for v in x:
            feed(h, v)
        h.update(b"]")
    elif hasattr(x, "detach"):  # a torch tensor (no env output is one)
        feed(h, x.detach().cpu().numpy())
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode() + str(x.shape).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    else:
        h.update(f"{type(x).__name__}:{x!r}".encode())


def recorded_infos(env: Any, infos: dict[str, dict]) -> dict[str, dict]:
    """``infos`` in the form the fingerprints were recorded in (issue 30 made the status
    and reason integer codes and added ``ready``): the status by name, the reason in
    words (``env.reason``), without ``ready``. The hash still covers every entry: the
    codes follow from the names and words, and ``ready`` is ``mac_done``."""
    out = {}
    for a, info in infos.items():
        assert info["ready"] is info["mac_done"]
        old = {k: v for k, v in info.items() if k != "ready"}
        old["mac_status"] = describe_status(info["mac_status"])
        old["mac_reason"] = env.reason(a)
        assert info["mac_reason"] == reason_code(env.status(a), env.reason(a))
        if "unstable" in info:
            old["unstable"] = env.reason(a).removeprefix(UNSTABLE + ": ")
        out[a] = old
    return out


def episode_hash(env_id: str, backend: str, options: dict[str, Any], policy: str,
                 seed: int) -> dict[str, Any]:
    """SHA-256 of one whole episode (every tick's outputs) and its length in ticks."""
    env = macmujoco.make(env_id, backend=backend, **options)
    try:
        pol = make_policy(policy, env)
        pol.reset(seed)
        obs, infos = env.reset(seed=seed)
        h = hashlib.sha256()
        feed(h, (obs, recorded_infos(env, infos), env.state()))
        ticks = 0
        while env.agents:
            out = env.step(pol.act(obs, infos))
            obs, infos = out[0], out[4]
            feed(h, (*out[:4], recorded_infos(env, infos), env.state()))
            ticks += 1
    finally:
        env.close()
    return {"sha256": h.hexdigest(), "ticks": ticks}


def all_hashes() -> dict[str, dict[str, Any]]:
    """The fingerprint of every case."""
    return {case_name(*c): episode_hash(*c) for c in CASES}


def main() -> None:
    # run as `python -m tests.<module>` from the repository root
    from tests.fingerprint_cli import record_cli

    record_cli(__doc__, DATA, all_hashes)


if __name__ == "__main__":
    main()
