"""Seed batches (:mod:`learners.seed_batch`): S independent runs in one process.

* independence: replacing one run of a batch by another seed leaves every other run
  bit for bit as it was (metrics rows and the whole learner state: networks, targets,
  Adam, replay, RNGs), for every algorithm, trace rule and domain tried;
* S = 1 against the single run with the same rule (rounds of one episode acting with
  the round's start weights, collector exploration streams; written out here from the
  trainer's own pieces): every discrete quantity equal (episode lengths, ticks,
  updates, epsilon, hysteresis, the replay's actions, rewards, masks and counters), the
  floats (losses, returns, weights) equal to float32 rounding. Not bit for bit: the
  batch acts through the stacked networks (Cen-DDRQN's ``nn.LSTM`` as the stacked
  cell), and its Dec updates pad squeezed sequences to a fixed width and run the step
  loop (Cen runs take their own ``train_step``);
* an update step: a Dec run's update is the same bit for bit whichever runs share it;
* resume: a batch stopped mid-run, with one run's newest checkpoint lost (a kill
  between two runs' checkpoints), resumes to the uninterrupted batch; so does a batch
  process killed with SIGKILL;
* K collector workers give the same runs as K = 1 (physics);
* the sweep launcher writes the usual run directories; bad input is refused by name.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import multiprocessing as mp
import os
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from learners import checkpoint as ckpt
from learners.collector import actor_config, run_jobs
from learners.config import Config
from learners.registry import make_learner
from learners.seed_batch import SeedBatchTrainer, check_batch, train_batch
from learners.sweep import sweep
from learners.train import METRIC_COLUMNS, Trainer, exploration
from macmujoco.envs.vector import SequentialVectorEnv

TINY = dict(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30, episodes=24,
            batch_size=8, trace_len=4, replay_capacity=5000, train_every=5,
            target_update_every=50, eps_decay_episodes=20, mlp_sizes=(16,), rnn_hidden=16,
            head_size=16, eval_every=5, eval_episodes=2, checkpoint_every=10,
            algo="dec-hddrqn")
WAREHOUSE = dict(env="WarehouseToolDelivery-v0", grid_size=None, horizon=None, episodes=5,
                 eval_every=2, eval_episodes=1)

#: case -> changes to TINY
CASES: dict[str, dict[str, Any]] = {
    "dec-hddrqn_stored": {},
    "dec-hddrqn_whole": dict(trace_len=0),
    "dec-hddrqn_zero_gru": dict(trace_state="zero", rnn_type="gru"),
    "dec-hddrqn_burn_in_clip": dict(burn_in=1, grad_clip=1.0),
    "dec-hdrqn_reference": dict(algo="dec-hdrqn", trace_state="reference"),
    "dec-hddrqn_authors": dict(trace_state="reference", eval_reset_state=True,
                               authors_rules=["next_state_from_zero", "undiscounted_macro_reward",
                                              "drop_unfinished", "xavier_init"]),
    "cen-ddrqn_stored": dict(algo="cen-ddrqn"),
    "cen-ddrqn_memoryless": dict(algo="cen-ddrqn", trace_state="memoryless"),
    "cen-ddrqn-uncond_whole": dict(algo="cen-ddrqn-uncond", trace_len=0),
    "capture_target_dec-hddrqn": dict(env="CaptureTarget-v0"),
    "warehouse_dec-hddrqn": WAREHOUSE,
    "warehouse_cen-ddrqn": dict(WAREHOUSE, algo="cen-ddrqn"),
}


def cfg_of(case: str, seed: int, **kw: Any) -> Config:
    return Config(**{**TINY, **CASES[case], "seed": seed, **kw})


def state_hash(state: Any) -> str:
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
            h.update(v.detach().numpy().tobytes())
        else:
            h.update(repr(v).encode())

    walk(state)
    return h.hexdigest()


WALL = METRIC_COLUMNS.index("wall_time")


def no_wall(row: list) -> list:
    """A metrics row without its wall time (the columns after it kept)."""
    return [*row[:WALL], *row[WALL + 1:]]


def rows_of(run_dir: Path) -> list[list[str]]:
    """metrics.csv without the wall time."""
    with open(run_dir / "metrics.csv", newline="") as f:
        return [no_wall(r) for r in csv.reader(f)]


def batch(tmp: Path, case: str, seeds: list[int], name: str, **kw: Any) -> SeedBatchTrainer:
    b = SeedBatchTrainer([cfg_of(case, s, **kw) for s in seeds],
                         [tmp / name / f"seed_{s}" for s in seeds], progress=False)
    b.train()
    return b


def fingerprint(trainer: Trainer) -> tuple:
    return (state_hash(trainer.learner.state_dict()), [no_wall(r) for r in trainer.rows])


@pytest.mark.parametrize("case", sorted(CASES))
def test_no_data_crosses_runs(case, tmp_path):
    a = batch(tmp_path, case, [3, 4, 5], "a")
    b = batch(tmp_path, case, [3, 99, 5], "b")          # run 2 of 3 perturbed
    fa = [fingerprint(t) for t in a.trainers]
    fb = [fingerprint(t) for t in b.trainers]
    assert fa[0] == fb[0] and fa[2] == fb[2], "a run changed when another run's data did"
    assert fa[1] != fb[1]                                 # the perturbed run did change
    assert all(t.updates > 0 for t in a.trainers)
    assert rows_of(a.trainers[0].run_dir) == rows_of(b.trainers[0].run_dir)


@pytest.mark.parametrize("case", ["dec-hddrqn_stored", "dec-hddrqn_whole", "dec-hdrqn_reference",
                                  "warehouse_dec-hddrqn"])
def test_an_update_does_not_depend_on_who_shares_the_step(case, tmp_path):
    """A batched Dec step takes only the runs that owe an update (and one blank slot):
    run 2's step alone, second of two, or last of three gives the same loss and
    weights, bit for bit, from the same state (Cen runs update alone)."""
    b = batch(tmp_path, case, [3, 4, 5], "b", episodes=6)
    saved = [copy.deepcopy(lr.state_dict()) for lr in b.learners]

    def step(owing: list[int]) -> tuple[float, str]:
        for lr, d in zip(b.learners, saved):
            lr.load_state_dict(copy.deepcopy(d))
        b.nets.invalidate_target()
        loss = b._update(owing, 0.3)[2]
        return loss, state_hash(b.learners[2].state_dict())

    alone = step([2])
    assert step([0, 2]) == alone
    assert step([0, 1, 2]) == alone
    assert step([1, 2]) == alone


def single_rounds_run(cfg: Config, run_dir: Path) -> Trainer:
    """The single run under the batch's rule, from the trainer's own pieces: rounds of
    one episode run by a collector actor with the round's start weights (its
    exploration stream), consumed with the trainer's updates, evaluated when due."""
    t = Trainer(cfg, run_dir, progress=False, tensorboard=False)
    vec = SequentialVectorEnv.of([t.env])
    spec = t.learner.spec
    while t.episode < cfg.episodes:
        e = t.episode
        actor = make_learner(actor_config(cfg, spec.horizon), spec)
        actor.load_acting_weights(t.learner.acting_weights())
        got: list[Any] = []
        run_jobs(vec, [actor], [t._job(e)], got.append)
        eps, hyst = exploration(cfg, e)
        ret, n, loss = t._consume_episode(got[0], hyst)
        t.episode += 1
        due = t.episode % cfg.eval_every == 0
        ev = t.evaluate(e) if due else None
        t.rows.append([t.episode, t.ticks, n, ret, ev, eps, hyst, loss, t.updates, 0.0])
        if cfg.eval_reset_state:
            t.rows[-1].append(t.evaluate(e, reset_state=True) if due else None)
    return t


def _leaves(v: Any, path: str = "") -> Any:
    if isinstance(v, dict):
        for k in sorted(v, key=str):
            yield from _leaves(v[k], f"{path}/{k}")
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            yield from _leaves(x, f"{path}[{i}]")
    else:
        yield path, v


@pytest.mark.parametrize("case", ["dec-hddrqn_stored", "dec-hddrqn_whole", "dec-hdrqn_reference",
                                  "dec-hddrqn_authors", "cen-ddrqn_stored",
                                  "cen-ddrqn-uncond_whole"])
def test_one_seed_is_the_single_run_of_its_rule(case, tmp_path):
    cfg = cfg_of(case, 3)
    got = batch(tmp_path, case, [3], "b").trainers[0]
    want = single_rounds_run(cfg, tmp_path / "single")
    discrete = (0, 1, 2, 5, 6, 8)    # episode, ticks, episode ticks, epsilon, hysteresis, updates
    assert [[r[i] for i in discrete] for r in got.rows] == \
        [[r[i] for i in discrete] for r in want.rows]
    floats = (3, 4, 7) + ((10,) if cfg.eval_reset_state else ())  # returns, loss, reset eval

    def fl(rows: list) -> np.ndarray:
        return np.array([[np.nan if r[i] is None else r[i] for i in floats] for r in rows])
    np.testing.assert_allclose(fl(got.rows), fl(want.rows), rtol=1e-5, atol=1e-5)
    # the learners' own acting state (``nets/hidden``) is not used by a batch
    a = {k: v for k, v in _leaves(got.learner.state_dict()) if "/nets/hidden" not in k}
    b = {k: v for k, v in _leaves(want.learner.state_dict()) if "/nets/hidden" not in k}
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, torch.Tensor) and x.dtype.is_floating_point:
            torch.testing.assert_close(x, y, rtol=1e-4, atol=1e-5, msg=k)
        elif isinstance(x, torch.Tensor):
            assert torch.equal(x, y), k  # actions, masks, counters, episode bookkeeping
        else:
            assert x == y, k             # RNG states, counters


def test_resume_after_a_kill_between_checkpoints_equals_uninterrupted(tmp_path):
    case, seeds = "dec-hddrqn_stored", [3, 4, 5]
    full = batch(tmp_path, case, seeds, "full")
    part = SeedBatchTrainer([cfg_of(case, s) for s in seeds],
                            [tmp_path / "part" / f"seed_{s}" for s in seeds], progress=False)
    part.train(stop_after=21)                     # checkpoints at 10 and 20
    lost = ckpt.list_checkpoints(tmp_path / "part" / "seed_5")[-1][1]
    assert lost.name.startswith("ep0000020")
    lost.unlink()                                 # as if killed between two runs' saves
    resumed = SeedBatchTrainer.resume([tmp_path / "part" / f"seed_{s}" for s in seeds],
                                      progress=False)
    assert [t.episode for t in resumed.trainers] == [10, 10, 10]
    resumed.train()
    for s in seeds:
        assert rows_of(tmp_path / "part" / f"seed_{s}") == rows_of(tmp_path / "full" / f"seed_{s}")
    assert [fingerprint(t) for t in resumed.trainers] == [fingerprint(t) for t in full.trainers]


def _train_batch_job(cfgs: list[dict], dirs: list[str]) -> None:
    train_batch(cfgs, dirs)


def test_a_batch_killed_with_sigkill_resumes_to_the_uninterrupted_one(tmp_path):
    case, seeds = "dec-hddrqn_stored", [0, 1]
    cfgs = [cfg_of(case, s, episodes=60, checkpoint_every=5).to_dict() for s in seeds]
    full = [str(tmp_path / "full" / f"seed_{s}") for s in seeds]
    train_batch(cfgs, full)
    dirs = [str(tmp_path / "killed" / f"seed_{s}") for s in seeds]
    p = mp.get_context("spawn").Process(target=_train_batch_job, args=(cfgs, dirs))
    p.start()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and p.is_alive():
        if all(len(ckpt.list_checkpoints(Path(d))) >= 2 for d in dirs):
            break
        time.sleep(0.01)
    assert p.is_alive(), "the batch finished before it could be killed"
    os.kill(p.pid, signal.SIGKILL)
    p.join()
    assert p.exitcode == -signal.SIGKILL
    left = [ckpt.list_checkpoints(Path(d))[-1][0] for d in dirs]
    assert max(left) < 60
    summaries = train_batch(cfgs, dirs)            # the same job again: resumes
    assert all(s["resumed_at"] is not None for s in summaries)
    for a, b in zip(full, dirs):
        assert rows_of(Path(a)) == rows_of(Path(b))


def test_collector_workers_give_the_same_runs(tmp_path):
    """Physics Box Pushing 4x4 (Cen-DDRQN): 2 runs over K = 2 worker processes equal K = 1."""
    kw = dict(backend="mujoco", horizon=12, episodes=4, batch_size=4, replay_capacity=500,
              eval_every=2, eval_episodes=1, checkpoint_every=2)
    one = batch(tmp_path, "cen-ddrqn_stored", [0, 1], "k1", **kw)
    two = batch(tmp_path, "cen-ddrqn_stored", [0, 1], "k2", num_envs=2, **kw)
    assert [fingerprint(t) for t in one.trainers] == [fingerprint(t) for t in two.trainers]
    assert all(t.episode == 4 and t.updates > 0 for t in two.trainers)


def test_sweep_launcher_batch_writes_the_usual_run_directories(tmp_path):
    from macmujoco.cli import main

    out = tmp_path / "sweep"
    flags = ["--env", "BoxPushing-v0", "--backend", "abstract", "--grid-size", "4",
             "--algo", "cen-ddrqn", "--episodes", "10", "--set", "horizon=30",
             "--set", "batch_size=8", "--set", "replay_capacity=3000",
             "--set", "mlp_sizes=[16]", "--set", "rnn_hidden=16", "--set", "head_size=16",
             "--set", "eval_every=5", "--set", "checkpoint_every=5"]
    assert main(["sweep", "--launcher", "batch", "--seeds", "0-2", "--seeds-per-process", "2",
                 "--workers", "1", "--quiet", *flags, "--out", str(out)]) == 0
    for s in range(3):
        d = out / f"seed_{s}"
        assert len(rows_of(d)) == 11 and (d / "config.yaml").is_file()
        assert (d / "optimal.json").is_file()
        assert ckpt.list_checkpoints(d)[-1][0] == 10
    assert (out / "curves.png").stat().st_size > 0
    # seed 2 ran in a batch of its own: the same run as in a batch with others
    alone = SeedBatchTrainer([Config.from_yaml(out / "seed_2" / "config.yaml")],
                             [tmp_path / "alone"], progress=False)
    alone.train()
    assert rows_of(tmp_path / "alone") == rows_of(out / "seed_2")
    # again: every run is already done, nothing changes
    before = [rows_of(out / f"seed_{s}") for s in range(3)]
    assert main(["sweep", "--launcher", "batch", "--seeds", "0-2", "--seeds-per-process", "2",
                 "--workers", "1", "--quiet", *flags, "--out", str(out)]) == 0
    assert [rows_of(out / f"seed_{s}") for s in range(3)] == before
    # report reads the batch's runs like any others
    assert main(["report", str(out), "--out", str(tmp_path / "rep"), "--no-absolute",
                 "--reps", "100"]) == 0
    assert (tmp_path / "rep" / "report.json").is_file()


def test_bad_input_is_refused_by_name(tmp_path):
    base = Config(**TINY)
    with pytest.raises(ValueError, match=r"seeds \[4\] appear more than once"):
        check_batch([base.replace(seed=4), base.replace(seed=4)])
    with pytest.raises(ValueError, match="at least one run"):
        check_batch([])
    with pytest.raises(ValueError, match="differ only in their seed; seed 1 differs in \\['lr'\\]"):
        check_batch([base, base.replace(seed=1, lr=0.01)])
    with pytest.raises(ValueError, match="collect_mode='async'"):
        check_batch([base.replace(num_envs=2, collect_mode="async")])
    with pytest.raises(ValueError, match="round_episodes=4"):
        check_batch([base.replace(num_envs=2, round_episodes=4)])
    kw = dict(progress=False, launcher="batch")
    with pytest.raises(ValueError, match="seeds_per_process=0 must be an integer >= 1"):
        sweep(base, [0, 1], tmp_path / "x", seeds_per_process=0, **kw)
    with pytest.raises(ValueError, match="seeds_per_process=3 is more than the 2 seeds"):
        sweep(base, [0, 1], tmp_path / "x", seeds_per_process=3, **kw)
    with pytest.raises(ValueError, match=r"seeds \[0, 0\] must be distinct non-negative"):
        sweep(base, [0, 0], tmp_path / "x", **kw)
    with pytest.raises(ValueError, match=r"seeds \[-1, 2\] must be distinct non-negative"):
        sweep(base, [-1, 2], tmp_path / "x", **kw)
    with pytest.raises(ValueError, match="seeds_per_process is for --launcher batch or ray"):
        sweep(base, [0, 1], tmp_path / "x", seeds_per_process=2, progress=False)


def test_a_batch_too_large_for_the_memory_is_refused(tmp_path, monkeypatch):
    import learners.seed_batch as sb

    monkeypatch.setattr(sb, "available_memory_bytes", lambda: 2 * 2**30)
    cfgs = [Config(**{**TINY, "seed": s, "replay_capacity": 2_000_000}) for s in range(40)]
    with pytest.raises(MemoryError, match=r"S=40 runs needs about .* GiB .* 2\.0 GiB available"):
        SeedBatchTrainer(cfgs, [tmp_path / f"s{s}" for s in range(40)], progress=False)
