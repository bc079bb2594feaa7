"""Ticks per second through TorchRL against the bare env, in one run: the bare
``MacroEnv.step``, TorchRL's generic ``PettingZooWrapper`` and
:func:`macmujoco.integrations.make_torchrl_env` (1 world and ``--num-envs`` worlds).

    python -m eval.bench.torchrl_speed --env BoxPushing-v0 --grid-size 6 --ticks 3000

Every path takes uniformly random allowed actions (drawn the same cheap way) and resets ended episodes (TorchRL:
``rollout(..., break_when_any_done=False)``). ``overhead_us`` is the time per world-tick
above the bare env's (microseconds); best of ``--repeats``.
"""

from __future__ import annotations

import sys
import time
import warnings
from typing import Any

import numpy as np

import macmujoco
from eval.bench.report import check_counts, header, print_table, speed_parser, write_json


def bare_rate(env_id: str, backend: str, options: dict[str, Any], ticks: int) -> float:
    """Ticks/s of ``MacroEnv.step`` with random allowed actions."""
    env = macmujoco.make(env_id, backend=backend, **options)
    rng = np.random.default_rng(0)
    _, infos = env.reset(seed=0)
    t0 = time.perf_counter()
    for n in range(ticks):
        acts = {a: int(rng.choice(np.flatnonzero(i["action_mask"]))) for a, i in infos.items()}
        *_, infos = env.step(acts)
        if not env.agents:
            _, infos = env.reset(seed=n)
    return ticks / (time.perf_counter() - t0)


def random_policy(env: Any) -> Any:
    """A policy for a TorchRL env: per group, a uniformly random allowed action (the
    largest of uniform scores over the ``action_mask``)."""
    import torch

    groups = [key[0] for key in env.action_keys]

    def act(td: Any) -> Any:
        for g in groups:
            mask = td.get((g, "action_mask"))
            td.set((g, "action"), (torch.rand(mask.shape) * mask).argmax(-1))
        return td

    return act


def torchrl_rate(env: Any, ticks: int, worlds: int = 1) -> float:
    """World-ticks/s of a TorchRL env's random rollout of ``ticks`` steps."""
    env.set_seed(0)
    policy = random_policy(env)
    env.rollout(5, policy, break_when_any_done=False)  # warm-up
    t0 = time.perf_counter()
    env.rollout(ticks, policy, break_when_any_done=False)
    return ticks * worlds / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = speed_parser("python -m eval.bench.torchrl_speed", __doc__, 3000)
    p.add_argument("--env", default="BoxPushing-v0")
    p.add_argument("--backend", default="abstract")
    p.add_argument("--grid-size", type=int, default=6)
    p.add_argument("--num-envs", type=int, default=16, help="worlds of the batched run")
    args = p.parse_args(argv)
    check_counts(args)
    import torch
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    from macmujoco.integrations import make_torchrl_env

    torch.set_num_threads(1)
    opts = {} if args.env == "WarehouseToolDelivery-v0" else {"grid_size": args.grid_size}

    def best(fn: Any) -> float:
        return max(fn() for _ in range(args.repeats))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        generic = PettingZooWrapper(env=macmujoco.make(args.env, backend=args.backend, **opts),
                                    use_mask=True, categorical_actions=True, return_state=True)
        ours1 = make_torchrl_env(args.env, args.backend, **opts)
        oursn = make_torchrl_env(args.env, args.backend, num_envs=args.num_envs, **opts)
        rates = {
            "bare": best(lambda: bare_rate(args.env, args.backend, opts, args.ticks)),
            "pettingzoo_wrapper": best(lambda: torchrl_rate(generic, args.ticks)),
            "make_torchrl_env[1]": best(lambda: torchrl_rate(ours1, args.ticks)),
            f"make_torchrl_env[{args.num_envs}]": best(
                lambda: torchrl_rate(oursn, max(1, args.ticks // args.num_envs),
                                     args.num_envs)),
        }
    bare = rates["bare"]
    out: dict[str, Any] = {**header(), "torch": torch.__version__, "env": args.env,
                           "backend": args.backend, **opts, "ticks": args.ticks}
    for name, r in rates.items():
        out[f"{name} ticks/s"] = round(r, 1)
        if name != "bare":
            out[f"{name} overhead_us"] = round(1e6 * (1 / r - 1 / bare), 1)
    out["generic/ours[1] overhead ratio"] = round(
        out["pettingzoo_wrapper overhead_us"] / out["make_torchrl_env[1] overhead_us"], 2)
    print_table(out)
    write_json(args.json, out)
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
