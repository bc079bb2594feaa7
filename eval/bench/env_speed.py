"""Tick rate of a MuJoCo environment against raw ``mujoco.mj_step``, for every domain.

:func:`measure_env` runs a policy for ``ticks`` decision ticks through the env API
(episode after episode, seeds 0, 1, ...; the policy's own time is not counted), then
runs the same ticks again untimed while a control hook records what the physics used in
every control period (the ``inputs``: actuator commands, and for the Warehouse also
mocap poses, weld switches and weld poses), and replays those records from the same
start states with the physics of one control period per record,
:meth:`Simulation.advance <macmujoco.sim.Simulation.advance>` (``mj_step2``,
``mj_step(model, data, nstep=k - 1)``, ``mj_step1``: ``k`` physics steps, sensors
computed in the last call only, as the env does): the same simulated time without
controllers, env or checks. The
split matters for inputs that enter the position stage: the env writes them after the
``mj_step1`` that ends a control period, so they take effect from the period's second
physics step (its first finishes with the contacts and constraints of the poses
before); one plain ``mj_step(nstep=k)`` would apply mocap poses and weld switches one
physics step early and end in a different state. Actuator commands act in
``mj_step2`` either way. Times are CPU seconds of this process
(``time.process_time``: per core, robust to other load on a shared machine) with the
wall time alongside, each the best of ``repeats`` runs (env and replay interleaved).
The domain modules (``box_pushing_speed``, ``capture_target_speed``,
``warehouse_speed``) choose the policies and options and add their own figures.

Figures (:meth:`EnvSpeed.figures`):

``ticks_per_s``
    decision ticks per CPU second spent in ``env.step`` (the policy is not timed);
``ticks_per_s_with_resets``
    the same including the ``env.reset`` calls between episodes;
``raw_ticks_per_s``, ``mj_steps_per_s``
    the replay's rate, in decision ticks and in physics steps per CPU second;
``mj_step_ratio``
    CPU time in ``env.step`` divided by the replay's CPU time for the same simulated
    time (goal: <= 1.2, issue 15);
``replay_identical``
    whether the replay ended bitwise in the state of the env run (it must: same physics).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from eval.bench.report import header
from macmujoco.policies import make_policy

#: what the physics of most envs uses in a control period: the actuator commands
CTRL = ("ctrl",)
#: ... and of envs that also move mocap bodies and switch welds (the Warehouse's human)
CTRL_MOCAP_WELDS = ("ctrl", "mocap_pos", "mocap_quat", "eq_active", "eq_data")
#: inputs that live in ``mjModel`` (the others are ``mjData`` fields)
_MODEL_FIELDS = frozenset({"eq_data"})

#: callback after every tick of the first timed run: ``(env, rewards, infos, over)``
TickObserver = Callable[[Any, dict, dict, bool], None]


def _arrays(sim: Any, inputs: Sequence[str]) -> list[np.ndarray]:
    """The arrays named by ``inputs`` (mjData fields, or mjModel for ``eq_data``)."""
    out = []
    for f in inputs:
        owner = sim.model if f in _MODEL_FIELDS else sim.data
        value = getattr(owner, f, None)
        if not isinstance(value, np.ndarray):
            raise ValueError(f"unknown physics input {f!r}: not an array field of "
                             f"{type(owner).__name__} (e.g. {CTRL_MOCAP_WELDS})")
        out.append(value)
    return out


class Recorder:
    """Control hook appending a copy of the ``inputs`` arrays to ``rows`` after every
    control period (one array per row for a single input, else a tuple); installed first
    in line (:func:`run_ticks` does) it sees the inputs of the period just simulated,
    before other hooks change them for the next one."""

    def __init__(self, sim: Any, inputs: Sequence[str] = CTRL) -> None:
        self.arrays = _arrays(sim, inputs)
        self.rows: list = []

    def __call__(self, _sim: Any) -> None:
        if len(self.arrays) == 1:
            self.rows.append(self.arrays[0].copy())
        else:
            self.rows.append(tuple(a.copy() for a in self.arrays))


def replay(sim: Any, episodes: Sequence[tuple[Any, Sequence]],
           inputs: Sequence[str] = CTRL) -> tuple[float, np.ndarray]:
    """Raw physics of recorded ``(start state, rows)`` episodes (rows as a
    :class:`Recorder` writes them): per row the inputs are set and ``sim.advance()``
    runs one control period of physics (``mj_step2``, ``mj_step(nstep=substeps - 1)``,
    ``mj_step1``; see the module docstring). Returns the CPU seconds of the stepping
    (not of the ``set_state`` calls) and the final ``qpos``."""
    d, advance = sim.data, sim.advance
    total = 0.0
    for start, rows in episodes:
        sim.set_state(start)
        targets = _arrays(sim, inputs)
        if len(targets) == 1:
            (target,) = targets
            t0 = time.process_time()
            for row in rows:
                target[:] = row
                advance()
        else:
            t0 = time.process_time()
            for row in rows:
                for target, value in zip(targets, row):
                    target[:] = value
                advance()
        total += time.process_time() - t0
    return total, d.qpos.copy()


@dataclass
class RunTimes:
    """Seconds spent in ``env.step`` / ``env.reset`` (CPU and wall) and episodes begun."""

    cpu_step: float = 0.0
    cpu_reset: float = 0.0
    wall_step: float = 0.0
    wall_reset: float = 0.0
    episodes: int = 0


def run_ticks(env: Any, policy: Any, ticks: int, *, observe: TickObserver | None = None,
              record: list | None = None, inputs: Sequence[str] = CTRL) -> RunTimes:
    """Run ``ticks`` ticks over successive episodes (seeds 0, 1, ...), timing
    ``env.reset`` and ``env.step`` apart (CPU and wall). With ``record``, append per
    episode ``(start state, rows)`` of a :class:`Recorder`."""
    sim = env.sim
    run = RunTimes()
    done = 0
    cpu, wall = time.process_time, time.perf_counter
    while done < ticks:
        c0, w0 = cpu(), wall()
        obs, infos = env.reset(seed=run.episodes)
        run.cpu_reset += cpu() - c0
        run.wall_reset += wall() - w0
        policy.reset(seed=run.episodes)
        run.episodes += 1
        rec = None
        if record is not None:
            rec = Recorder(sim, inputs)
            record.append((sim.get_state(), rec.rows))
            sim.control_hooks.insert(0, rec)
        try:
            while done < ticks:
                actions = policy.act(obs, infos)
                c0, w0 = cpu(), wall()
                obs, rew, _, _, infos = env.step(actions)
                run.cpu_step += cpu() - c0
                run.wall_step += wall() - w0
                done += 1
                over = env.episode_over
                if observe is not None:
                    observe(env, rew, infos, over)
                if over:
                    break
        finally:
            if rec is not None:
                sim.control_hooks.remove(rec)
    return run


@dataclass(frozen=True)
class EnvSpeed:
    """Best-of-``repeats`` CPU/wall seconds of ``ticks`` env ticks and of their replay."""

    ticks: int
    #: CPU s in ``env.step`` / in ``env.reset`` (each the best of the repeats)
    cpu_step: float
    cpu_reset: float
    #: CPU / wall s in ``env.step`` and ``env.reset`` together (best of the repeats)
    cpu: float
    wall: float
    #: CPU s of the raw ``mj_step`` replay of the same simulated time
    raw: float
    #: whether the replay ended in exactly (bitwise) the state of the env run
    replay_identical: bool
    #: episodes (resets) per run
    episodes: int
    #: ``mj_step`` physics steps per decision tick
    mj_steps_per_tick: int

    def figures(self) -> dict[str, Any]:
        """``ticks_per_s`` (CPU, ``env.step`` only), ``ticks_per_s_with_resets``,
        ``raw_ticks_per_s``, ``mj_steps_per_s`` (of the replay), ``mj_step_ratio`` (env
        step CPU time over the replay's) and ``replay_identical``."""
        return {
            "ticks_per_s": self.ticks / self.cpu_step,
            "ticks_per_s_with_resets": self.ticks / (self.cpu_step + self.cpu_reset),
            "raw_ticks_per_s": self.ticks / self.raw,
            "mj_steps_per_s": self.ticks * self.mj_steps_per_tick / self.raw,
            "mj_step_ratio": self.cpu_step / self.raw,
            "replay_identical": self.replay_identical,
        }


def clocks(sim: Any) -> dict[str, float]:
    """The simulation's ``physics_timestep``, ``control_period`` and ``decision_tick`` (s)."""
    return {"physics_timestep": sim.physics_timestep, "control_period": sim.control_period,
            "decision_tick": sim.decision_tick}


def measure_env(env: Any, policy: str | Any, ticks: int, repeats: int, *,
                inputs: Sequence[str] = CTRL, observe: TickObserver | None = None) -> EnvSpeed:
    """Measure ``env`` (a MuJoCo env with ``env.sim``) under ``policy`` (a name for
    :func:`~macmujoco.policies.make_policy`, or a policy): ``repeats`` x (timed run of
    ``ticks`` ticks, recorded untimed run, raw replay); ``observe`` sees every tick of
    the first timed run."""
    if ticks < 1 or repeats < 1:
        raise ValueError(f"ticks={ticks!r} and repeats={repeats!r} must be >= 1")
    sim = env.sim
    _arrays(sim, inputs)  # bad names fail before any run
    if isinstance(policy, str):
        policy = make_policy(policy, env)
    runs, raws, identical = [], [], True
    for r in range(repeats):
        runs.append(run_ticks(env, policy, ticks, observe=observe if r == 0 else None))
        episodes: list = []
        run_ticks(env, policy, ticks, record=episodes, inputs=inputs)  # same seeds, untimed
        final = sim.data.qpos.copy()
        raw, qpos = replay(sim, episodes, inputs)
        raws.append(raw)
        identical &= bool(np.array_equal(qpos, final))
    return EnvSpeed(
        ticks=ticks, cpu_step=min(r.cpu_step for r in runs),
        cpu_reset=min(r.cpu_reset for r in runs),
        cpu=min(r.cpu_step + r.cpu_reset for r in runs),
        wall=min(r.wall_step + r.wall_reset for r in runs), raw=min(raws),
        replay_identical=identical, episodes=runs[-1].episodes,
        mj_steps_per_tick=sim.controls_per_tick * sim.substeps)


@dataclass(frozen=True)
class Goals:
    """A domain's speed goals: decision ticks per CPU second in ``env.step`` (at least)
    and env-step to raw-replay CPU time ratio (at most)."""

    ticks_per_s: float
    mj_step_ratio: float = 1.2

    def as_dict(self) -> dict[str, float]:
        return {"ticks_per_s": self.ticks_per_s, "mj_step_ratio": self.mj_step_ratio}

    def results(self) -> dict[str, Any]:
        """The JSON skeleton of a domain's speed CLI: platform, goals, empty ``runs``."""
        return {**header(), "goals": self.as_dict(), "runs": []}

    def summary(self, r: dict[str, Any], details: str) -> str:
        """One line on run figures ``r`` (of :meth:`EnvSpeed.figures`): the rates, the
        ratio, the replay check, ``details`` and whether the goals are met."""
        ok = r["ticks_per_s"] >= self.ticks_per_s and r["mj_step_ratio"] <= self.mj_step_ratio
        return (f"{r['ticks_per_s']:7.1f} ticks/s ({r['ticks_per_s_with_resets']:.1f} with "
                f"resets), raw physics {r['raw_ticks_per_s']:.1f} ticks/s = "
                f"{r['mj_steps_per_s']:.0f} mj_steps/s, ratio {r['mj_step_ratio']:.3f}, "
                f"replay identical: {r['replay_identical']}, {details} "
                f"[{'meets' if ok else 'misses'} the goals]")
