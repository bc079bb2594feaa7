"""The training loop: schedules, seeds, metrics, checkpoints, exact resume (real learners)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from learners import checkpoint as ckpt
from learners.config import Config
from learners.rollout import derive_seed
from learners.train import METRIC_COLUMNS, Trainer, exploration, schedule
from macmujoco.policies import discounted_return

REPO = Path(__file__).resolve().parents[1]

TINY = Config(env="BoxPushing-v0", backend="abstract", grid_size=4, horizon=30,
              algo="dec-hddrqn", episodes=30, seed=0, batch_size=8, trace_len=4,
              replay_capacity=5000, train_every=5, target_update_every=50,
              eps_decay_episodes=20, mlp_sizes=(16,), rnn_hidden=16, head_size=16,
              eval_every=5, eval_episodes=2, checkpoint_every=10)


def read_rows(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "metrics.csv", newline="") as f:
        return list(csv.DictReader(f))


def without_wall_time(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def learner_tensors(state: dict, prefix: str = "") -> dict:
    """Flatten a learner state_dict into name -> array (or Python value)."""
    out: dict = {}
    for k, v in state.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(learner_tensors(v, name + "."))
        elif isinstance(v, (list, tuple)):
            out.update(learner_tensors(dict(enumerate(v)), name + "."))
        elif isinstance(v, torch.Tensor):
            out[name] = v.detach().cpu().numpy()
        elif isinstance(v, np.ndarray):
            out[name] = v
        else:
            out[name] = v
    return out


def assert_same_state(a: dict, b: dict) -> None:
    ta, tb = learner_tensors(a), learner_tensors(b)
    assert ta.keys() == tb.keys()
    for k in ta:
        if isinstance(ta[k], np.ndarray):
            assert ta[k].dtype == tb[k].dtype and ta[k].shape == tb[k].shape, k
            assert ta[k].tobytes() == tb[k].tobytes(), f"{k} differs"
        else:
            assert type(ta[k]) is type(tb[k]) and ta[k] == tb[k], f"{k} differs"


# ------------------------------------------------------------------ pieces
def test_schedule_is_linear_then_flat():
    assert schedule(1.0, 0.1, 0, 4000) == 1.0
    assert schedule(1.0, 0.1, 2000, 4000) == pytest.approx(0.55)
    assert schedule(1.0, 0.1, 4000, 4000) == pytest.approx(0.1)
    assert schedule(1.0, 0.1, 9000, 4000) == pytest.approx(0.1)
    assert schedule(0.2, 0.4, 1000, 4000) == pytest.approx(0.25)
    assert schedule(0.2, 0.4, 5, 0) == 0.4


def test_exploration_holds_then_decays():
    cfg = TINY.replace(eps_start=1.0, eps_end=0.1, eps_decay_episodes=100,
                       hysteresis_start=0.2, hysteresis_end=0.4, eps_hold_episodes=50)
    assert exploration(cfg, 0) == exploration(cfg, 50) == (1.0, 0.2)
    assert exploration(cfg, 100) == pytest.approx((0.55, 0.3))
    assert exploration(cfg, 150) == pytest.approx((0.1, 0.4))
    assert exploration(cfg.replace(eps_hold_episodes=0), 50) == pytest.approx((0.55, 0.3))
    with pytest.raises(ValueError, match="eps_hold_episodes"):
        TINY.replace(eps_hold_episodes=-1)


def test_derive_seed_is_stable_distinct_and_accepts_seed_zero():
    a = derive_seed(0, 0, 0)
    assert a == derive_seed(0, 0, 0)
    seeds = {derive_seed(s, stream, e) for s in (0, 1) for stream in (0, 1) for e in range(50)}
    assert len(seeds) == 200
    with pytest.raises(ValueError, match="non-negative"):
        derive_seed(-1, 0)


def test_discounted_return_by_hand():
    assert discounted_return([-0.1, -0.1, 10.0], 0.9) == pytest.approx(-0.1 - 0.09 + 8.1)
    assert discounted_return([], 0.9) == 0.0


def test_checkpoint_encoding_round_trips_numpy_exactly(tmp_path):
    obj = {
        "f32": np.linspace(0, 1, 7, dtype=np.float32).reshape(7, 1),
        "u32": np.array([1, 2**32 - 1], np.uint32),
        "bool": np.array([[True, False]]),
        "i8": np.arange(-3, 3, dtype=np.int8),
        "scalar": np.float64(0.1),
        "nested": [(np.int64(5), {"t": torch.arange(3)}), "text", None, 2**100],
        "rng": np.random.default_rng(0).bit_generator.state,
    }
    path = ckpt.atomic_save(obj, tmp_path / "x.pt")
    torch.load(path, weights_only=True)  # loads without allowing any pickled code
    back = ckpt.load(path)
    for k in ("f32", "u32", "bool", "i8"):
        assert back[k].dtype == obj[k].dtype and back[k].shape == obj[k].shape
        assert np.array_equal(back[k], obj[k])
    assert back["scalar"] == obj["scalar"] and back["scalar"].dtype == np.float64
    assert back["nested"][0][0] == 5 and back["nested"][0][0].dtype == np.int64
    assert torch.equal(back["nested"][0][1]["t"], torch.arange(3))
    assert back["nested"][1:] == ["text", None, 2**100]
    assert back["rng"] == obj["rng"]
    assert [p.name for p in tmp_path.iterdir()] == ["x.pt"]  # no temp file left behind


def test_save_checkpoint_keeps_the_newest(tmp_path):
    for e in (10, 20, 30):
        ckpt.save_checkpoint(tmp_path, e, {"episode": e}, keep=2)
    assert [e for e, _ in ckpt.list_checkpoints(tmp_path)] == [20, 30]
    assert ckpt.load(ckpt.latest_checkpoint(tmp_path))["episode"] == 30
    with pytest.raises(FileNotFoundError, match="'.*nothing' does not exist"):
        ckpt.latest_checkpoint(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        ckpt.latest_checkpoint(tmp_path / "empty")


def test_global_rng_state_round_trip(tmp_path):
    import random

    ckpt.atomic_save(ckpt.global_rng_state(), tmp_path / "rng.pt")
    a = (random.random(), np.random.rand(), torch.rand(1).item())
    ckpt.set_global_rng_state(ckpt.load(tmp_path / "rng.pt"))
    assert (random.random(), np.random.rand(), torch.rand(1).item()) == a


# -------------------------------------------------------------- the loop
@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("runs") / "full"
    result = Trainer(TINY, run, progress=False).train()
    return run, result


def test_run_directory_contents(full_run):
    run, result = full_run
    rows = read_rows(run)
    assert list(rows[0]) == list(METRIC_COLUMNS)
    assert [int(r["episode"]) for r in rows] == list(range(1, 31))
    assert result.episodes == 30 and result.ticks == int(rows[-1]["ticks"])
    assert sum(int(r["episode_ticks"]) for r in rows) == result.ticks
    evals = [int(r["episode"]) for r in rows if r["eval_return"]]
    assert evals == [5, 10, 15, 20, 25, 30]
    assert float(rows[0]["epsilon"]) == 1.0 and float(rows[0]["hysteresis"]) == 0.2
    assert float(rows[10]["epsilon"]) == pytest.approx(schedule(1.0, 0.1, 10, 20))
    assert float(rows[25]["epsilon"]) == pytest.approx(0.1)
    assert float(rows[25]["hysteresis"]) == pytest.approx(0.4)
    assert int(rows[-1]["updates"]) == result.updates > 0
    assert any(r["loss"] for r in rows)
    # the resolved config, the checkpoints, TensorBoard events
    assert Config.from_dict(yaml.safe_load((run / "config.yaml").read_text())) == TINY
    assert [e for e, _ in ckpt.list_checkpoints(run)] == [20, 30]
    assert any(p.name.startswith("events.out.tfevents") for p in (run / "tb").iterdir())
    raw = torch.load(ckpt.latest_checkpoint(run), weights_only=True)
    assert raw["counters"]["episode"] == 30 and raw["counters"]["ticks"] == result.ticks
    assert len(raw["metrics"]) == 30


def test_eval_return_matches_an_independent_greedy_rollout(full_run):
    """The logged evaluation equals a greedy rollout written out here: the final
    networks run by hand (each agent's LSTM stepped at its own decisions, argmax over
    its allowed macro-actions), rewards discounted per tick."""
    run, _ = full_run
    from eval.evaluate import load_policy
    from learners.rollout import EVAL_STREAM
    from learners.run_env import make_env

    cfg, learner, _ = load_policy(run)
    env = make_env(cfg)
    nets, agents = learner.nets, env.possible_agents
    vals = []
    for k in range(cfg.eval_episodes):
        obs, infos = env.reset(seed=derive_seed(cfg.seed, EVAL_STREAM, 29, k))
        hidden, total, t, done = [None] * len(agents), 0.0, 0, False
        while not done:
            actions = {}
            for i, a in enumerate(agents):
                if not infos[a]["mac_done"]:
                    actions[a] = int(infos[a]["cur_mac"])
                    continue
                x = torch.zeros(1, 1, 1, nets.in_dim)
                x[..., :len(obs[a])] = torch.tensor(np.asarray(obs[a], np.float32))
                with torch.no_grad():
                    q, hidden[i] = nets(x, hidden[i], agent=i)
                q = q.view(-1)[:env.action_space(a).n].numpy().copy()
                mask = infos[a].get("action_mask")
                if mask is not None:
                    q[np.asarray(mask) == 0] = -np.inf
                actions[a] = int(np.argmax(q))
            obs, rew, terms, truncs, infos = env.step(actions)
            total += cfg.gamma ** t * float(rew[agents[0]])
            t += 1
            done = bool(terms[agents[0]] or truncs[agents[0]])
        vals.append(total)
    assert float(read_rows(run)[-1]["eval_return"]) == pytest.approx(np.mean(vals), abs=1e-9)


def test_evaluation_settings_leave_training_bit_for_bit_unchanged(full_run, tmp_path):
    """Evaluation has its own random stream: other eval_every / eval_episodes give the
    same training episodes, losses and final networks, replay and RNG states."""
    run_a, _ = full_run
    other = TINY.replace(eval_every=3, eval_episodes=1)
    run_b = tmp_path / "other_eval"
    Trainer(other, run_b, progress=False, tensorboard=False).train()
    cols = ("episode", "ticks", "episode_ticks", "train_return", "epsilon", "hysteresis",
            "loss", "updates")
    ra, rb = read_rows(run_a), read_rows(run_b)
    assert [[r[c] for c in cols] for r in ra] == [[r[c] for c in cols] for r in rb]
    assert [r["episode"] for r in rb if r["eval_return"]][:2] == ["3", "6"]
    la = ckpt.load(ckpt.latest_checkpoint(run_a))["learner"]
    lb = ckpt.load(ckpt.latest_checkpoint(run_b))["learner"]
    for state in (la, lb):
        state["nets"].pop("hidden")              # the acting state of the last rollout
    assert_same_state(la, lb)


def test_target_network_syncs_every_target_update_every_ticks(tmp_path):
    """sync_target() runs exactly at the ticks that are multiples of
    target_update_every, and each sync leaves the target equal to the online network."""
    from learners.train import default_learner_factory

    calls: list[int] = []
    holder: dict = {}

    def factory(cfg, env):
        learner = default_learner_factory(cfg, env)
        sync = learner.sync_target

        def counted():
            sync()
            calls.append(holder["trainer"].ticks)
            for k, v in learner.targets.state_dict().items():
                assert torch.equal(v, learner.nets.state_dict()[k])
        learner.sync_target = counted
        return learner

    cfg = TINY.replace(episodes=6, target_update_every=37, checkpoint_every=0)
    trainer = Trainer(cfg, tmp_path / "sync", progress=False, tensorboard=False,
                      learner_factory=factory)
    holder["trainer"] = trainer
    trainer.train()
    assert trainer.ticks >= 74
    assert calls == list(range(37, trainer.ticks + 1, 37))


def test_same_seed_same_run_and_resume_after_stop_is_exact(full_run, tmp_path):
    run_a, _ = full_run
    run_b = tmp_path / "stopped"
    # "killed" after 17 episodes: checkpoint at 10, metrics rows up to 17
    Trainer(TINY, run_b, progress=False).train(stop_after=17)
    assert len(read_rows(run_b)) == 17
    assert [e for e, _ in ckpt.list_checkpoints(run_b)] == [10]
    trainer = Trainer.resume(run_b, progress=False)
    assert trainer.episode == 10 and len(read_rows(run_b)) == 10  # truncated to the checkpoint
    trainer.train()
    assert without_wall_time(read_rows(run_b)) == without_wall_time(read_rows(run_a))
    a = ckpt.load(ckpt.latest_checkpoint(run_a))
    b = ckpt.load(ckpt.latest_checkpoint(run_b))
    assert_same_state(a["learner"], b["learner"])
    assert {k: v for k, v in a["counters"].items() if k != "wall_time"} == \
        {k: v for k, v in b["counters"].items() if k != "wall_time"}


def test_different_seed_differs(full_run, tmp_path):
    run_a, _ = full_run
    run_c = tmp_path / "seed1"
    Trainer(TINY.replace(seed=1, episodes=10), run_c, progress=False).train()
    a, c = read_rows(run_a)[:10], read_rows(run_c)
    assert [r["train_return"] for r in a] != [r["train_return"] for r in c]


def test_fresh_run_refuses_an_existing_run_dir(full_run):
    run, _ = full_run
    with pytest.raises(FileExistsError, match="--resume"):
        Trainer(TINY, run, progress=False)


def test_resume_after_sigkill_matches_uninterrupted(tmp_path):
    """A real process killed with SIGKILL mid-run resumes to the same result."""
    cfg = TINY.replace(algo="cen-ddrqn", episodes=40, batch_size=8, trace_len=8,
                       hysteresis_start=1.0, hysteresis_end=1.0, checkpoint_every=5)
    run_a = tmp_path / "a"
    Trainer(cfg, run_a, progress=False).train()
    run_k = tmp_path / "killed"
    cfg_path = tmp_path / "cfg.yaml"
    cfg.replace(episodes=100000).to_yaml(cfg_path)
    proc = subprocess.Popen(
        [sys.executable, "-m", "macmujoco", "train", "--config", str(cfg_path), "--out",
         str(run_k), "--quiet", "--no-video", "--no-plot"],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    try:
        while not ckpt.list_checkpoints(run_k) and time.time() < deadline:
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.01)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    killed_at = ckpt.list_checkpoints(run_k)[-1][0]
    assert 5 <= killed_at < 40
    trainer = Trainer.resume(run_k, episodes=40, progress=False)
    assert trainer.episode == killed_at
    trainer.train()
    assert without_wall_time(read_rows(run_k)) == without_wall_time(read_rows(run_a))
    assert_same_state(ckpt.load(ckpt.latest_checkpoint(run_a))["learner"],
                      ckpt.load(ckpt.latest_checkpoint(run_k))["learner"])


def test_primitive_algo_trains_on_primitive_actions(tmp_path):
    cfg = TINY.replace(algo="dec-hdrqn", episodes=5, eval_every=5, checkpoint_every=0)
    trainer = Trainer(cfg, tmp_path / "prim", progress=False, tensorboard=False)
    assert trainer.env.action_kind == "primitive" and trainer.env.n_actions == [4, 4]
    trainer.train()
    assert len(read_rows(tmp_path / "prim")) == 5
    assert [e for e, _ in ckpt.list_checkpoints(tmp_path / "prim")] == [5]


@pytest.mark.parametrize("env, grid, algo", [
    ("CaptureTarget-v0", 4, "dec-hddrqn"),
    ("CaptureTarget-v0", 4, "dec-hdrqn"),
    ("CaptureTarget-v0", 4, "cen-ddrqn"),
    ("WarehouseToolDelivery-v0", None, "dec-hddrqn"),
    ("WarehouseToolDelivery-v0", None, "cen-ddrqn-uncond"),
    ("BoxPushing-v0", 6, "cen-ddrqn-uncond"),
])
def test_every_domain_trains(env, grid, algo, tmp_path):
    """A few episodes of every domain and learner: the rows add up, the networks move
    (their Q-values on a fixed replay batch change), and the learner fits a fixed batch
    (its loss falls over a few more updates)."""
    cfg = TINY.replace(env=env, grid_size=grid, algo=algo, horizon=40, episodes=3,
                       eval_every=3, eval_episodes=1, checkpoint_every=0, trace_len=8,
                       batch_size=8, train_every=4, lr=3e-3)
    trainer = Trainer(cfg, tmp_path / "r", progress=False, tensorboard=False)
    learner = trainer.learner
    online = learner.nets if algo.startswith("dec") else learner.net
    initial = {k: v.clone() for k, v in online.state_dict().items()}
    result = trainer.train()
    rows = read_rows(tmp_path / "r")
    assert len(rows) == 3 and rows[-1]["eval_return"] != ""
    assert result.ticks == sum(int(r["episode_ticks"]) for r in rows)
    assert all(1 <= int(r["episode_ticks"]) <= 40 for r in rows)
    assert result.updates > 0 and any(r["loss"] for r in rows)
    b = learner.batch()
    with torch.no_grad():
        q_trained = learner.q_values(b)[0]
        trained = {k: v.clone() for k, v in online.state_dict().items()}
        online.load_state_dict(initial)
        q_initial = learner.q_values(b)[0]
        online.load_state_dict(trained)
    assert (q_trained - q_initial).abs().max() > 1e-3          # Q-values moved
    h, opt = 0.5, learner._optimiser()
    for group in opt.param_groups:                  # fit the fixed batch quickly
        group["lr"] = 1e-2
    first = float(learner.batch_loss(b, h)[0].detach())
    for _ in range(40):
        loss, _ = learner.batch_loss(b, h)
        learner._optimise(loss, opt)
    assert float(learner.batch_loss(b, h)[0].detach()) < 0.8 * first   # the loss falls


def test_domain_without_primitive_actions_names_the_problem(tmp_path):
    cfg = TINY.replace(env="WarehouseToolDelivery-v0", grid_size=None, algo="dec-hdrqn")
    with pytest.raises(ValueError, match="actions"):
        Trainer(cfg, tmp_path / "r", progress=False)


# ------------------------------------------------------------------ init_from
@pytest.mark.parametrize("algo", ["dec-hddrqn", "cen-ddrqn"])
def test_init_from_starts_from_the_source_weights_on_another_backend(tmp_path, algo):
    """Abstract-trained weights continue in physics: the new run's networks start equal
    to the source's newest checkpoint; optimiser, replay and counters start fresh."""
    src_cfg = TINY.replace(algo=algo, episodes=10, checkpoint_every=10)
    Trainer(src_cfg, tmp_path / "src", progress=False, tensorboard=False).train()
    src = ckpt.load(ckpt.latest_checkpoint(tmp_path / "src"))["learner"]
    cfg = src_cfg.replace(backend="mujoco", init_from=str(tmp_path / "src"))
    trainer = Trainer(cfg, tmp_path / "dst", progress=False, tensorboard=False)
    got = trainer.learner.state_dict()
    weights = [k for k in learner_tensors(src["nets"]) if "optimiser" not in k
               and "hidden" not in k]
    assert weights
    a, b = learner_tensors(src["nets"]), learner_tensors(got["nets"])
    for k in weights:
        assert np.array_equal(a[k], b[k]), k
    fresh = Trainer(src_cfg.replace(backend="mujoco"), tmp_path / "fresh", progress=False,
                    tensorboard=False).learner.state_dict()
    assert not all(np.array_equal(a[k], learner_tensors(fresh["nets"])[k]) for k in weights)
    assert got["updates"] == 0 and trainer.episode == 0
    assert int(got["replay"]["length"].sum()) == 0


def test_init_from_bad_sources_name_the_field(tmp_path):
    Trainer(TINY.replace(episodes=10), tmp_path / "src", progress=False,
            tensorboard=False).train()
    with pytest.raises(ValueError, match="init_from=.*does not exist"):
        Trainer(TINY.replace(init_from=str(tmp_path / "nope")), tmp_path / "a",
                progress=False, tensorboard=False)
    with pytest.raises(ValueError, match="init_from=.*algo='dec-hddrqn'"):
        Trainer(TINY.replace(algo="cen-ddrqn", init_from=str(tmp_path / "src")),
                tmp_path / "b", progress=False, tensorboard=False)
    with pytest.raises(ValueError, match="init_from=.*do not fit"):
        Trainer(TINY.replace(rnn_hidden=8, init_from=str(tmp_path / "src")), tmp_path / "c",
                progress=False, tensorboard=False)
    with pytest.raises(ValueError, match="init_from=''"):
        TINY.replace(init_from=" ")


def test_eval_on_the_abstract_backend_drops_the_physics_clocks():
    from eval.evaluate import eval_config

    run = Config(backend="mujoco", grid_size=6, env_options={"decision_tick": 2.0})
    ab = eval_config(run, "abstract")
    assert (ab.backend, ab.env_options) == ("abstract", {})            # the abstract grid has no clock
    assert eval_config(run, "mujoco") == run                            # same backend: kept
    mj = eval_config(run.replace(backend="abstract", env_options={}), "mujoco",
                     {"decision_tick": 1.0})
    assert mj.env_options == {"decision_tick": 1.0}
    # options other than the clocks are never dropped (the env then names a bad one)
    wh = Config(env="WarehouseToolDelivery-v0", backend="mujoco", grid_size=None,
                env_options={"turtlebot_speed": 0.8, "decision_tick": 1.0})
    assert eval_config(wh, "abstract").env_options == {"turtlebot_speed": 0.8}
    # the env factory (final videos on another backend) follows the same rule
    from learners.run_env import make_env
    from macmujoco.registry import portable_options

    assert make_env(run, backend="abstract").backend == "abstract"
    assert portable_options("BoxPushing-v0", "mujoco", {"decision_tick": 2.0}) == {"decision_tick": 2.0}
