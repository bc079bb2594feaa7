"""Stable-Baselines3 PPO on the flattened Gymnasium joint view: a smoke benchmark.

``python -m eval.bench.sb3_smoke [--env BoxPushing-v0] [--backend abstract] [--grid-size 4]
[--steps 5000] [--episodes 20] [--seed 0] [--json PATH]``

Shows that a single-agent library trains on ``gymnasium.make("macmujoco/<EnvId>",
flatten=True)`` (one ``Box`` observation, ``MultiDiscrete`` joint action) unchanged. It
trains SB3's ``PPO("MlpPolicy")`` with its default hyperparameters except
``n_steps=256`` and ``batch_size=64`` (so that a few thousand steps give several
updates) for ``--steps`` environment steps (decision ticks; PPO rounds up to a multiple of
``n_steps``), one torch thread, and
reports the policy's mean return over ``--episodes`` deterministic (argmax) episodes
before and after training: the undiscounted episode return and the discounted return
for gamma 0.95 (the sum over ticks t of 0.95^t r_t, the figure the scripted optimum is
given in: 85.37 on the 4x4 reference grid). Evaluation episode k uses seed
``seed + 1000 + k``, so it never shares a seed with training. It is a smoke test of the
interface, not a learning result: the macro-action learners are ``macmujoco train``'s.
Needs the optional extra ``sb3`` (``pip install -e .[sb3]``).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import gymnasium
import numpy as np

from eval.bench.report import header, print_table, write_json
from macmujoco.checks import int_at_least

GAMMA = 0.95
#: offset of the evaluation seeds from the training seed
EVAL_SEED_OFFSET = 1000


def evaluate(model: Any, env: gymnasium.Env, episodes: int, seed: int) -> dict[str, float]:
    """Mean (and standard deviation) over ``episodes`` deterministic episodes of the
    episode return, the discounted return (gamma :data:`GAMMA`) and the ticks; episode
    k is reset with seed ``seed + k``."""
    rets, discs, ticks = [], [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        ret = disc = 0.0
        t = 0
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, term, trunc, _ = env.step(action)
            ret += reward
            disc += GAMMA ** t * reward
            t += 1
            done = term or trunc
        rets.append(ret)
        discs.append(disc)
        ticks.append(t)
    return {"return": float(np.mean(rets)), "return_std": float(np.std(rets)),
            f"discounted_{GAMMA}": float(np.mean(discs)), "ticks": float(np.mean(ticks))}


def run(env_id: str, backend: str, grid_size: int | None, steps: int, episodes: int,
        seed: int) -> dict[str, Any]:
    """Train PPO for ``steps`` ticks; the figures before and after (see module docstring)."""
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    opts: dict[str, Any] = {"backend": backend, "flatten": True}
    if grid_size is not None:
        opts["grid_size"] = grid_size
    env = gymnasium.make(f"macmujoco/{env_id}", **opts)
    eval_env = gymnasium.make(f"macmujoco/{env_id}", **opts)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, seed=seed, device="cpu",
                verbose=0)
    eval_seed = seed + EVAL_SEED_OFFSET
    before = evaluate(model, eval_env, episodes, eval_seed)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    train_s = time.perf_counter() - start
    after = evaluate(model, eval_env, episodes, eval_seed)
    env.close()
    eval_env.close()
    return {
        **header(mujoco=backend == "mujoco"),
        "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
        "env": env_id, "env_options": dict(opts),
        "observation_space": str(env.observation_space), "action_space": str(env.action_space),
        "algo": "PPO(MlpPolicy, n_steps=256, batch_size=64, otherwise SB3 defaults)",
        "steps_requested": steps, "steps": int(model.num_timesteps), "seed": seed, "eval_episodes": episodes,
        "eval_seeds": f"{eval_seed}..{eval_seed + episodes - 1}",
        "train_seconds": round(train_s, 2), "before": before, "after": after,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.bench.sb3_smoke",
                                description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--env", default="BoxPushing-v0", help="environment id (default BoxPushing-v0)")
    p.add_argument("--backend", default="abstract", choices=("abstract", "mujoco"),
                   help="env backend (default abstract)")
    p.add_argument("--grid-size", type=int_at_least(1), default=4, help="grid cells per side (default 4)")
    p.add_argument("--steps", type=int_at_least(1), default=5000,
                   help="PPO training steps, decision ticks (default 5000)")
    p.add_argument("--episodes", type=int_at_least(1), default=20,
                   help="evaluation episodes before and after (default 20)")
    p.add_argument("--seed", type=int_at_least(0), default=0, help="training seed (default 0)")
    p.add_argument("--json", help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("eval.bench.sb3_smoke: needs stable-baselines3: pip install -e .[sb3]",
              file=sys.stderr)
        return 2
    results = run(args.env, args.backend, args.grid_size, args.steps, args.episodes, args.seed)
    print_table({k: v for k, v in results.items() if k not in ("observation_space",)})
    write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
