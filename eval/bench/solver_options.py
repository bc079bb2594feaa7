"""Physics options against speed and the scripted result: ``python -m eval.bench.solver_options``.

Where issue 15's speed goal (twice today's raw physics) could come from, measured rather
than guessed. Per variant of the MuJoCo options (:data:`VARIANTS`: the solver's
tolerance, iteration caps, solver type, the friction cone (the scenes use elliptic
cones with ``impratio`` 10 so that static friction holds), Jacobian layout, and a
larger physics timestep), on ``--env`` (Box Pushing at ``--grid-size``, default 10):

``ticks_per_s``, ``raw_ticks_per_s``, ``ratio_to_raw``
    the env's decision ticks per CPU second under its scripted reference policy and the
    raw physics of the same run replayed open loop
    (:func:`eval.bench.env_speed.measure_env`), best of ``--repeats``;
``us_per_mj_step``
    raw CPU microseconds per ``mj_step`` of that replay;
``speedup``
    ``raw_ticks_per_s`` over the nominal variant's, measured in the same run;
``episodes``, ``same_result``
    the scripted policy's episodes from seeds ``0 .. --seeds - 1`` (``[ticks, return,
    terminated]``) and whether each equals the nominal one (a variant that changes the
    scripted result is not a free speed-up: the domain would have to be re-validated
    at it, issue 15's "clocks validated per scene").

A variant that raises a :class:`~macmujoco.errors.SimulationInstabilityError` is
reported with ``unstable`` and its message. Timestep variants are built with
``allow_unvalidated_timestep=True`` (they are what is being validated).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any

import mujoco

import macmujoco
from eval.bench.env_speed import clocks, measure_env
from eval.bench.report import header, speed_parser, write_json
from macmujoco.errors import SimulationInstabilityError
from macmujoco.policies import make_policy, reference_policy
from macmujoco.policies.episode import run_episode

#: name -> changes: ``mjOption`` fields set on the compiled model, or
#: ``physics_timestep`` (s, a constructor argument)
VARIANTS: dict[str, dict[str, Any]] = {
    "nominal": {},
    "tolerance_1e-6": {"tolerance": 1e-6},
    "tolerance_1e-5": {"tolerance": 1e-5},
    "iterations_20": {"iterations": 20, "ls_iterations": 10},
    "solver_cg": {"solver": mujoco.mjtSolver.mjSOL_CG},
    "solver_pgs": {"solver": mujoco.mjtSolver.mjSOL_PGS},
    "cone_pyramidal": {"cone": mujoco.mjtCone.mjCONE_PYRAMIDAL},
    "impratio_1": {"impratio": 1.0},
    "jacobian_dense": {"jacobian": mujoco.mjtJacobian.mjJAC_DENSE},
    "jacobian_sparse": {"jacobian": mujoco.mjtJacobian.mjJAC_SPARSE},
    "timestep_0.02": {"physics_timestep": 0.02},
}


def make_variant(env_id: str, changes: dict[str, Any], **env_kwargs: Any) -> Any:
    """``env_id`` with ``changes`` applied (see :data:`VARIANTS`)."""
    changes = dict(changes)
    dt = changes.pop("physics_timestep", None)
    if dt is not None:
        env_kwargs.update(physics_timestep=dt, allow_unvalidated_timestep=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        env = macmujoco.make(env_id, **env_kwargs)
    opt = env.sim.model.opt
    for key, value in changes.items():
        if not hasattr(opt, key):
            raise ValueError(f"unknown MuJoCo option {key!r} in a variant")
        setattr(opt, key, value)
    return env


def measure_variant(env_id: str, changes: dict[str, Any], *, ticks: int, repeats: int,
                    seeds: int, **env_kwargs: Any) -> dict[str, Any]:
    """The figures of the module docstring for one variant (no ``speedup``,
    ``same_result``: they need the nominal one)."""
    env = make_variant(env_id, changes, **env_kwargs)
    out: dict[str, Any] = {"changes": {k: (v if isinstance(v, (int, float)) else str(v))
                                       for k, v in changes.items()}, **clocks(env.sim)}
    try:
        policy = reference_policy(env_id)
        speed = measure_env(env, policy, ticks, repeats)
        out.update(ticks_per_s=ticks / speed.cpu, raw_ticks_per_s=ticks / speed.raw,
                   ratio_to_raw=speed.cpu / speed.raw,
                   us_per_mj_step=1e6 * speed.raw / (ticks * speed.mj_steps_per_tick))
        scripted = make_policy(policy, env)
        out["episodes"] = [[r.ticks, round(r.episode_return, 6), r.terminated]
                           for r in (run_episode(env, scripted, s) for s in range(seeds))]
    except SimulationInstabilityError as exc:
        out.update(unstable=True, error=str(exc))
    finally:
        env.close()
    return out


def measure(env_id: str = "BoxPushing-v0", *, grid_size: int = 10, ticks: int = 300,
            repeats: int = 3, seeds: int = 3,
            variants: dict[str, dict[str, Any]] = VARIANTS) -> dict[str, Any]:
    """Every variant of ``variants`` (its first is the reference for ``speedup`` and
    ``same_result``)."""
    kwargs = {"grid_size": grid_size} if env_id == "BoxPushing-v0" else {}
    rows = {name: measure_variant(env_id, ch, ticks=ticks, repeats=repeats, seeds=seeds,
                                  **kwargs) for name, ch in variants.items()}
    ref = rows[next(iter(variants))]
    for row in rows.values():
        if "raw_ticks_per_s" in row and "raw_ticks_per_s" in ref:
            row["speedup"] = row["raw_ticks_per_s"] / ref["raw_ticks_per_s"]
            row["same_result"] = row["episodes"] == ref.get("episodes")
    return {"env": env_id, **kwargs, "ticks": ticks, "repeats": repeats, "seeds": seeds,
            "variants": rows}


def main(argv: list[str] | None = None) -> int:
    p: argparse.ArgumentParser = speed_parser("python -m eval.bench.solver_options", __doc__,
                                              ticks=300)
    p.add_argument("--env", default="BoxPushing-v0",
                   help="a MuJoCo env id (BoxPushing-v0, WarehouseToolDelivery-v0, "
                        "CaptureTarget-v0)")
    p.add_argument("--grid-size", type=int, default=10, help="Box Pushing grid size")
    p.add_argument("--seeds", type=int, default=3, help="scripted episodes per variant")
    p.add_argument("--variants", default=",".join(VARIANTS),
                   help=f"comma-separated, from {list(VARIANTS)} (the first is the reference)")
    args = p.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    bad = [v for v in names if v not in VARIANTS]
    if bad or not names:
        p.error(f"--variants {bad or names!r}: choose from {list(VARIANTS)}")
    for flag in ("ticks", "repeats", "seeds"):
        if getattr(args, flag) < 1:
            p.error(f"--{flag} must be >= 1, got {getattr(args, flag)}")
    try:
        res = measure(args.env, grid_size=args.grid_size, ticks=args.ticks,
                      repeats=args.repeats, seeds=args.seeds,
                      variants={n: VARIANTS[n] for n in names})
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{'variant':<18} {'raw ticks/s':>11} {'speedup':>8} {'us/step':>8}  scripted result")
    for name, row in res["variants"].items():
        if row.get("unstable"):
            print(f"{name:<18} unstable: {row['error'][:80]}")
            continue
        same = "same" if row.get("same_result") else f"changed: {row['episodes']}"
        print(f"{name:<18} {row['raw_ticks_per_s']:>11.1f} {row.get('speedup', 1.0):>8.2f} "
              f"{row['us_per_mj_step']:>8.2f}  {same}")
    write_json(args.json, {**header(), **res})
    return 0


if __name__ == "__main__":
    sys.exit(main())
