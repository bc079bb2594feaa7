"""Bitwise fingerprints of short training runs, per algorithm and domain.

A behaviour-preserving change to the training loop, the learners or the episode loop
must leave a run unchanged for its seed: :func:`run_fingerprint` trains one tiny
configuration (abstract backends, one torch thread) and hashes every row of its
``metrics.csv`` but the ``wall_time`` (training and evaluation returns, epsilon, losses,
ticks, updates) and the final learner ``state_dict()`` (networks, targets, optimisers,
RNG states, replay). ``tests/data/training_fingerprints.json`` holds the fingerprints of
the code they were recorded on; ``tests/test_training_fingerprints.py`` checks them.
After a change that is *meant* to change training, record them again (and say so in the
commit):

    python -m tests.training_fingerprints --write

They are bitwise only for one torch version (recorded with them; the test skips under
another) on one CPU architecture (x86-64 here).
"""

from __future__ import annotations

import csv
import hashlib
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

from learners.config import Config
from learners.train import Trainer

DATA = Path(__file__).parent / "data" / "training_fingerprints.json"

TINY = dict(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30, episodes=30,
            seed=3, batch_size=8, trace_len=4, replay_capacity=5000, train_every=5,
            target_update_every=50, eps_decay_episodes=20, mlp_sizes=(16,), rnn_hidden=16,
            head_size=16, eval_every=5, eval_episodes=2, checkpoint_every=10)
#: case name -> changes to TINY
CASES: dict[str, dict[str, Any]] = {
    "box_pushing_dec-hddrqn": dict(algo="dec-hddrqn"),
    "box_pushing_cen-ddrqn": dict(algo="cen-ddrqn"),
    "box_pushing_cen-ddrqn-uncond_whole": dict(algo="cen-ddrqn-uncond", trace_len=0),
    "box_pushing_dec-hdrqn": dict(algo="dec-hdrqn"),
    "capture_target_dec-hddrqn": dict(env="CaptureTarget-v0", algo="dec-hddrqn"),
    "warehouse_cen-ddrqn": dict(env="WarehouseToolDelivery-v0", grid_size=None, horizon=None,
                                algo="cen-ddrqn", episodes=6, eval_every=3),
}


def _hash_state(state: Any) -> str:
    h = hashlib.sha256()

    def walk(v: Any) -> None:
        if isinstance(v, dict):
            for k in sorted(v, key=str):
                h.update(str(k).encode())
                walk(v[k])
        elif isinstance(v, (list, tuple)):
            for x in v:
                walk(x)
        elif isinstance(v, torch.Tensor):
            h.update(v.detach().cpu().numpy().tobytes())
        elif isinstance(v, np.ndarray):
            h.update(v.tobytes())
        else:
            h.update(repr(v).encode())

    walk(state)
    return h.hexdigest()


def run_fingerprint(name: str) -> dict[str, Any]:
    """Train case ``name`` in a temporary directory; its metrics and final state hashed."""
    torch.set_num_threads(1)
    cfg = Config(**{**TINY, **CASES[name]})
    with tempfile.TemporaryDirectory() as d:
        trainer = Trainer(cfg, Path(d) / "run", progress=False, tensorboard=False)
        trainer.train()
        with open(Path(d) / "run" / "metrics.csv", newline="") as f:
            rows = [[v for c, v in r.items() if c != "wall_time"] for r in csv.DictReader(f)]
    return {"episodes": len(rows), "last_eval": rows[-1][4],
            "metrics_sha256": hashlib.sha256(json.dumps(rows).encode()).hexdigest(),
            "state_sha256": _hash_state(trainer.learner.state_dict())}


def all_fingerprints() -> dict[str, Any]:
    return {"torch": torch.__version__, "runs": {name: run_fingerprint(name) for name in CASES}}


def main() -> None:
    # run as `python -m tests.<module>` from the repository root
    from tests.fingerprint_cli import record_cli

    record_cli(__doc__, DATA, all_fingerprints)


if __name__ == "__main__":
    main()
