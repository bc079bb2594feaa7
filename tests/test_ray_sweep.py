"""Seed sweeps on Ray (``macmujoco sweep --launcher ray``) on a simulated two-node cluster
(``ray.cluster_utils.Cluster``: a head with no CPUs and two worker nodes of one CPU
each, all processes on this machine): every run completes, a re-run skips them, and a
node lost mid-sweep costs only the run it held, which is retried on the other node and
resumes from its checkpoint (bitwise the uninterrupted run)."""

from __future__ import annotations

import csv
import threading
import time
from pathlib import Path

import pytest
import ray  # in the test extra (scripts/setup.sh installs it)
from ray.cluster_utils import Cluster

from learners import checkpoint as ckpt
from learners.config import Config
from learners.sweep import parse_grid, sweep

#: a tiny Dec-HDDRQN on abstract Box Pushing 4x4, ~30 ms an episode
TINY = Config(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30,
              algo="dec-hddrqn", episodes=10, eval_every=5, checkpoint_every=5, batch_size=8,
              replay_capacity=3000, eps_decay_episodes=10, mlp_sizes=(16,), rnn_hidden=16,
              head_size=16)


def rows(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def cluster():
    # quick detection of a dead node (the defaults take ~15 s)
    c = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 0, "_system_config": {"health_check_initial_delay_ms": 0,
                                          "health_check_period_ms": 200,
                                          "health_check_failure_threshold": 3}})
    nodes = [c.add_node(num_cpus=1) for _ in range(2)]
    c.wait_for_nodes()
    ray.init(address=c.address, logging_level="ERROR")
    try:
        yield c, nodes
    finally:
        ray.shutdown()
        c.shutdown()


def test_ray_sweep_completes_every_run_and_skips_them_again(cluster, tmp_path):
    out = tmp_path / "sweep"
    grid = parse_grid(["lr=1e-3,2e-3"])
    r = sweep(TINY, [0, 1], out, launcher="ray", grid=grid, progress=False)
    assert not r.failed and len(r.done) == 4
    dirs = sorted(p.relative_to(out).as_posix() for p in r.done)
    assert dirs == ["lr=1e-3/seed_0", "lr=1e-3/seed_1", "lr=2e-3/seed_0", "lr=2e-3/seed_1"]
    for s, d in zip(r.summaries, r.done):
        assert s["episodes"] == 10 and s["resumed_at"] is None and len(rows(d)) == 10
        assert ckpt.list_checkpoints(d)[-1][0] == 10
    lr = {p.relative_to(out).parts[0]: Config.from_yaml(p / "config.yaml").lr for p in r.done}
    assert lr == {"lr=1e-3": 1e-3, "lr=2e-3": 2e-3}
    # the same sweep again: every run is already done, nothing is trained
    again = sweep(TINY, [0, 1], out, launcher="ray", grid=grid, progress=False)
    assert [s["skipped"] for s in again.summaries] == [True] * 4
    assert [rows(d) for d in again.done] == [rows(d) for d in r.done]


def test_ray_tasks_train_seed_batches(cluster, tmp_path):
    """``--launcher ray --seeds-per-process 2``: each task trains a batch of two seeds
    (:mod:`learners.seed_batch`), the runs those of the same batch in this process."""
    from learners.seed_batch import SeedBatchTrainer

    out = tmp_path / "sweep"
    r = sweep(TINY, [0, 1, 2, 3], out, launcher="ray", seeds_per_process=2, progress=False)
    assert not r.failed and len(r.done) == 4
    for d in r.done:
        assert len(rows(d)) == 10 and ckpt.list_checkpoints(d)[-1][0] == 10
    here = SeedBatchTrainer([TINY.replace(seed=s) for s in (2, 3)],
                            [tmp_path / "here" / f"seed_{s}" for s in (2, 3)], progress=False)
    here.train()
    for s in (2, 3):
        assert rows(tmp_path / "here" / f"seed_{s}") == rows(out / f"seed_{s}")


def test_a_lost_node_costs_only_its_run_which_resumes_elsewhere(cluster, tmp_path):
    c, nodes = cluster
    cfg = TINY.replace(episodes=150, eval_every=10, checkpoint_every=5)
    out = tmp_path / "sweep"
    box: dict = {}
    thread = threading.Thread(target=lambda: box.update(r=sweep(
        cfg, [0, 1], out, launcher="ray", max_retries=2, progress=False)))
    thread.start()
    # both runs (one per node) have written a checkpoint: lose one node
    deadline = time.monotonic() + 60
    while not all(ckpt.list_checkpoints(out / f"seed_{s}") for s in (0, 1)):
        assert time.monotonic() < deadline, "no checkpoints within 60 s"
        time.sleep(0.05)
    c.remove_node(nodes[0], allow_graceful=False)
    thread.join(timeout=120)
    assert not thread.is_alive()
    r = box["r"]
    assert not r.failed and len(r.done) == 2
    resumed = [s for s in r.summaries if s["resumed_at"] is not None]
    assert len(resumed) == 1, r.lines  # the lost run, and only it
    lost = resumed[0]
    assert 5 <= lost["resumed_at"] < 150 and lost["episodes"] == 150
    # resumed from its checkpoint: the same rows as the uninterrupted run
    from learners.train import Trainer

    Trainer(cfg.replace(seed=lost["seed"]), tmp_path / "whole", progress=False,
            tensorboard=False).train()
    assert rows(Path(lost["run_dir"])) == rows(tmp_path / "whole")
    assert all(len(rows(d)) == 150 for d in r.done)
