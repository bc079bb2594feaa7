"""Parallel collection (``num_envs`` K > 1), wall-time checkpoints, resume without a
checkpoint and the learner device: reproducible, bitwise resumable, failures reported."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import torch
from test_train_loop import TINY, assert_same_state, read_rows, without_wall_time

from learners import checkpoint as ckpt
from learners.base import EnvSpec, resolve_device
from learners.collector import CollectedEpisode, CollectorError, Job, actor_config, run_jobs
from learners.config import Config
from learners.registry import make_learner
from learners.rollout import COLLECT_STREAM, TRAIN_STREAM, derive_seed, greedy_episode
from learners.run_env import make_env
from learners.train import Trainer, default_learner_factory, exploration
from macmujoco.envs.vector import SequentialVectorEnv

#: the collector runs: 10 episodes, rounds of 2 (stored recurrent states travel back).
PAR = TINY.replace(episodes=10, num_envs=2, checkpoint_every=4, eval_every=3)
FAIL_EPISODE = 3


class FailingEnv:
    """A real env whose episode FAIL_EPISODE (by its seed) raises on its first step."""

    def __init__(self, cfg: Config) -> None:
        self._env = make_env(cfg)
        self._bad = derive_seed(cfg.seed, TRAIN_STREAM, FAIL_EPISODE)
        self._seed: int | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)

    def reset(self, seed: int | None = None, options: dict | None = None) -> Any:
        self._seed = seed
        return self._env.reset(seed=seed, options=options)

    def step(self, actions: dict) -> Any:
        if self._seed == self._bad:
            raise RuntimeError("injected failure")
        return self._env.step(actions)


def failing_env(cfg: Config) -> FailingEnv:
    return FailingEnv(cfg)


def train(cfg: Config, run: Path, **kw: Any) -> Trainer:
    trainer = Trainer(cfg, run, progress=False, tensorboard=False, **kw)
    trainer.train()
    return trainer


def final_state(run: Path) -> dict:
    return ckpt.load(ckpt.latest_checkpoint(run))


@pytest.fixture(scope="module")
def par_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("par") / "a"
    train(PAR, run)
    return run


def test_parallel_run_learns_from_every_tick(par_run):
    rows = read_rows(par_run)
    assert [int(r["episode"]) for r in rows] == list(range(1, 11))
    ticks = int(rows[-1]["ticks"])
    assert sum(int(r["episode_ticks"]) for r in rows) == ticks
    # one update per train_every ticks once the replay holds a batch
    assert 0 < int(rows[-1]["updates"]) <= ticks // PAR.train_every
    assert [e for e, _ in ckpt.list_checkpoints(par_run)] == [8, 10]
    assert sum(bool(r["eval_return"]) for r in rows) == 3


def test_rounds_larger_than_the_workers_are_reproducible_and_another_run(par_run, tmp_path):
    """round_episodes 4 with 2 workers: jobs go to whichever worker is free, yet the same
    config gives the same run twice; the rounds act with other weights than rounds of 2
    (checkpoints at round ends: 8, then the end), so it is another run."""
    cfg = PAR.replace(round_episodes=4)
    a, b = train(cfg, tmp_path / "a"), train(cfg, tmp_path / "b")
    rows_a, rows_b = read_rows(a.run_dir), read_rows(b.run_dir)
    assert [int(r["episode"]) for r in rows_a] == list(range(1, 11))
    assert without_wall_time(rows_a) == without_wall_time(rows_b)
    assert_same_state(final_state(a.run_dir)["learner"], final_state(b.run_dir)["learner"])
    assert [e for e, _ in ckpt.list_checkpoints(a.run_dir)] == [8, 10]
    assert without_wall_time(rows_a) != without_wall_time(read_rows(par_run))


def _ticks(ep: CollectedEpisode) -> list:
    """A collected episode as comparable bytes (arrays by value)."""
    out = []
    for obs, ran, r, nxt, term, trunc, infos, hidden in ep.ticks:
        out.append((sorted(ran.items()), r, term, trunc,
                    [o.tobytes() for o in (*obs.values(), *nxt.values())],
                    None if hidden is None else hidden.tobytes(),
                    [(a, i["cur_mac"], i["mac_done"], i["action_mask"].tobytes())
                     for a, i in sorted(infos.items())]))
    return out


def test_an_episode_depends_on_its_index_not_on_its_worker_or_world():
    """The worker loop (in-process): the same jobs in another order over two worlds give
    the same episodes; greedy (epsilon 0), an episode is the learner's greedy episode
    on the env seed derive_seed(seed, TRAIN_STREAM, e)."""
    env = make_env(PAR)
    learner = default_learner_factory(PAR, env)
    weights = learner.acting_weights()

    def collect(worlds: int, order: list[int], eps: float) -> dict[int, CollectedEpisode]:
        vec = SequentialVectorEnv(lambda: make_env(PAR), worlds)
        spec = EnvSpec.from_env(vec)
        actors = [make_learner(actor_config(PAR, spec.horizon), spec) for _ in range(worlds)]
        for a in actors:
            a.load_acting_weights(weights)
        jobs = [Job(e, derive_seed(PAR.seed, TRAIN_STREAM, e),
                    derive_seed(PAR.seed, COLLECT_STREAM, e), eps) for e in order]
        got: dict[int, CollectedEpisode] = {}
        run_jobs(vec, actors, jobs, lambda ep: got.__setitem__(ep.episode, ep))
        return got

    a, b = collect(1, [0, 1, 2, 3], 0.5), collect(2, [3, 1, 0, 2], 0.5)
    assert sorted(a) == sorted(b) == [0, 1, 2, 3]
    for e in a:
        assert a[e].ticks[0][6] is not None and a[e].ticks[0][7] is not None  # stored state
        assert _ticks(a[e]) == _ticks(b[e]), f"episode {e} depends on where it ran"
    assert _ticks(a[0]) != _ticks(a[1])
    greedy = collect(1, [2], 0.0)[2]
    want = greedy_episode(learner, env, derive_seed(PAR.seed, TRAIN_STREAM, 2)).rewards
    assert [t[2] for t in greedy.ticks] == want


def test_async_collection_trains_every_episode_once(tmp_path):
    """collect_mode async (not reproducible): every episode index runs once, with its
    own epsilon; every collected tick counts towards the updates."""
    cfg = PAR.replace(episodes=6, collect_mode="async", checkpoint_every=0)
    trainer = train(cfg, tmp_path / "async")
    rows = read_rows(tmp_path / "async")
    assert [int(r["episode"]) for r in rows] == list(range(1, 7))
    assert sum(int(r["episode_ticks"]) for r in rows) == trainer.ticks
    assert 0 < trainer.updates <= trainer.ticks // cfg.train_every
    assert sorted(float(r["epsilon"]) for r in rows) == \
        sorted(exploration(cfg, e)[0] for e in range(6))
    assert [e for e, _ in ckpt.list_checkpoints(tmp_path / "async")] == [6]


class FakeClock:
    """20 s of wall time per finished training episode."""

    def __init__(self) -> None:
        self.trainer: Trainer | None = None

    def __call__(self) -> float:
        return 0.0 if self.trainer is None else 20.0 * self.trainer.episode


@pytest.mark.parametrize("num_envs, stop, saved", [(1, 7, [3, 6]), (2, 7, [4])])
def test_same_run_again_and_wall_time_checkpoint_resume_are_bitwise(num_envs, stop, saved,
                                                                     par_run, tmp_path):
    """The same config again gives the same run (its first ``stop`` episodes). With
    checkpoint_every off and checkpoint_minutes 1 on a clock of 20 s per episode, the
    checkpoints come by wall time (K=1: episodes 3 and 6; K=2: at round ends, 4 — the
    next is due at 8); stopped at 7 and resumed, the run equals the uninterrupted one."""
    cfg = PAR.replace(num_envs=num_envs, checkpoint_every=0, checkpoint_minutes=1.0)
    full = par_run if num_envs == 2 else tmp_path / "full"
    if num_envs == 1:
        train(cfg, full)
    clock = FakeClock()
    run = tmp_path / "stopped"
    trainer = Trainer(cfg, run, progress=False, tensorboard=False, clock=clock)
    clock.trainer = trainer
    trainer.train(stop_after=stop)
    assert without_wall_time(read_rows(run)) == without_wall_time(read_rows(full))[:stop]
    assert [e for e, _ in ckpt.list_checkpoints(run)] == saved
    clock = FakeClock()
    resumed = Trainer.resume(run, progress=False, tensorboard=False, clock=clock)
    clock.trainer = resumed
    assert resumed.episode == saved[-1]
    resumed.train()
    assert without_wall_time(read_rows(run)) == without_wall_time(read_rows(full))
    assert_same_state(final_state(full)["learner"], final_state(run)["learner"])


def test_worker_failure_names_worker_and_episode_and_keeps_the_checkpoint(tmp_path):
    cfg = PAR.replace(checkpoint_every=0, checkpoint_minutes=0.0)
    run = tmp_path / "crash"
    trainer = Trainer(cfg, run, progress=False, tensorboard=False, env_factory=failing_env)
    with pytest.raises(CollectorError) as info:
        trainer.train()
    msg = str(info.value)
    assert f"collector worker {FAIL_EPISODE % 2} failed in training episode {FAIL_EPISODE}" in msg
    assert "Traceback" in msg and "RuntimeError: injected failure" in msg
    # the last completed round (episodes 0-1) is checkpointed when the next one fails
    assert [e for e, _ in ckpt.list_checkpoints(run)] == [2]
    assert len(read_rows(run)) == 2
    assert ckpt.load(ckpt.latest_checkpoint(run))["counters"]["episode"] == 2


def test_resume_without_a_checkpoint_starts_again(tmp_path, capsys):
    cfg = TINY.replace(episodes=8, checkpoint_every=0, checkpoint_minutes=0.0)
    full = tmp_path / "full"
    train(cfg, full)
    run = tmp_path / "early"
    Trainer(cfg, run, progress=False, tensorboard=False).train(stop_after=3)
    assert not ckpt.list_checkpoints(run) and len(read_rows(run)) == 3
    trainer = Trainer.resume(run, progress=False, tensorboard=False)
    assert "no checkpoint yet" in capsys.readouterr().err
    assert trainer.episode == 0 and len(read_rows(run)) == 0
    trainer.train()
    assert without_wall_time(read_rows(run)) == without_wall_time(read_rows(full))


def test_first_wall_time_checkpoint_comes_within_a_minute(tmp_path):
    now = [0.0]
    cfg = TINY.replace(episodes=3, checkpoint_every=0, checkpoint_minutes=30.0)
    trainer = Trainer(cfg, tmp_path / "r", progress=False, tensorboard=False,
                      clock=lambda: now[0])
    assert not trainer._time_checkpoint_due()
    now[0] = 59.0
    assert not trainer._time_checkpoint_due()
    now[0] = 60.0
    assert trainer._time_checkpoint_due()
    trainer.save_checkpoint()
    now[0] = 60.0 + 29 * 60.0
    assert not trainer._time_checkpoint_due()
    now[0] = 60.0 + 30 * 60.0
    assert trainer._time_checkpoint_due()


@pytest.mark.parametrize("field, value, match", [
    ("num_envs", 0, "num_envs=0 must be >= 1"),
    ("num_envs", -1, "num_envs=-1 must be >= 1"),
    ("device", "tpu", "device='tpu' is not allowed; choose one of \\['cpu', 'cuda', 'auto'\\]"),
    ("checkpoint_minutes", -1.0, "checkpoint_minutes=-1.0 must be >= 0"),
    ("collect_mode", "fast", "collect_mode='fast' is not allowed; choose one of"),
    ("round_episodes", -1, "round_episodes=-1 must be >= 0"),
    ("round_episodes", 4, "round_episodes=4 is for synchronous collection with num_envs > 1"),
])
def test_bad_values_name_the_field(field, value, match):
    with pytest.raises(ValueError, match=match):
        TINY.replace(**{field: value})


def test_a_round_smaller_than_the_workers_and_async_rounds_are_refused():
    with pytest.raises(ValueError, match="round_episodes=2 must be 0 or >= num_envs=3"):
        TINY.replace(num_envs=3, round_episodes=2)
    with pytest.raises(ValueError, match="collect_mode='async'"):
        TINY.replace(num_envs=2, collect_mode="async", round_episodes=4)


def test_device_cpu_auto_and_a_missing_gpu(tmp_path, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu")
    with pytest.raises(ValueError, match="device='cuda' was asked but "
                                         "torch.cuda.is_available\\(\\) is False"):
        Trainer(TINY.replace(device="cuda"), tmp_path / "gpu", progress=False)
    trainer = train(TINY.replace(device="auto", episodes=2), tmp_path / "auto")
    assert all(p.device.type == "cpu" for p in trainer.learner.nets.parameters())
