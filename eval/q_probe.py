"""What a trained policy's Q-values say at its decisions: ``python -m eval.q_probe RUN``.

Replays one episode (seed ``--seed``) of a run's saved policy greedily and prints, for
every decision of every ready agent, its macro-observation, the macro-action taken and
the Q-value of each macro-action (Dec: the agent's own network; Cen: the joint
network's values are not per agent, so Cen runs are refused). ``--script`` replays
instead a fixed per-agent plan (``--script 2,4;3,4``: agent 0 runs macro-actions 2 then
4, agent 1 runs 3 then 4, then each repeats its last one), still reading the network's
Q-values at each decision: it shows how the network values a plan it does not choose
(for Box Pushing, both robots to the big box and Push together). Writes ``--json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from eval.evaluate import load_policy
from learners.run_env import make_env


@contextlib.contextmanager
def recording_q(learner: Any) -> Iterator[list[list[float]]]:
    """Record the Q-vectors the learner's epsilon-greedy choice sees (in call order)."""
    seen: list[list[float]] = []
    choose = learner._explore_or_greedy

    def spy(q: Any, allowed: np.ndarray, epsilon: float, rng: Any = None) -> int:
        seen.append([float(v) for v in q])
        return choose(q, allowed, epsilon, rng)

    learner._explore_or_greedy = spy
    try:
        yield seen
    finally:
        learner._explore_or_greedy = choose


def parse_script(text: str, n_agents: int) -> list[list[int]]:
    """``"2,4;3,4"`` -> [[2, 4], [3, 4]] (one plan per agent, ``;``-separated)."""
    plans = [[int(a) for a in part.split(",") if a.strip()] for part in text.split(";")]
    if len(plans) != n_agents or not all(plans):
        raise ValueError(f"--script {text!r} must give one non-empty comma-separated plan "
                         f"per agent ({n_agents} plans separated by ';')")
    return plans


def probe(run_dir: str | Path, *, seed: int = 0, script: list[list[int]] | None = None,
          checkpoint: str | Path | None = None, max_ticks: int = 200) -> dict[str, Any]:
    """One greedy (or scripted) episode with the Q-values at each decision."""
    cfg, learner, counters = load_policy(run_dir, checkpoint=checkpoint)
    if not cfg.algo.startswith("dec"):
        raise ValueError(f"q_probe reads per-agent Q-values; {cfg.algo!r} is centralised "
                         "(use a dec-hddrqn or dec-hdrqn run)")
    env = make_env(cfg)
    agents = list(env.possible_agents)
    obs, infos = env.reset(seed=seed)
    learner.reset_episode()
    step = [0] * len(agents)
    decisions, ret, t = [], 0.0, 0
    while t < max_ticks:
        ready = [a for a in agents if infos[a]["mac_done"]]
        with recording_q(learner) as seen:
            acts = learner.act(obs, infos, 0.0)
        for k, a in enumerate(ready):
            i = agents.index(a)
            if script is not None:
                plan = script[i]
                acts[a] = plan[min(step[i], len(plan) - 1)]
                step[i] += 1
            decisions.append({"tick": t, "agent": a,
                              "obs": np.asarray(obs[a]).ravel().tolist(),
                              "action": int(acts[a]), "q": seen[k]})
        obs, r, term, trunc, infos = env.step(acts)
        ret += cfg.gamma ** t * float(next(iter(r.values())))
        t += 1
        if any(term.values()) or any(trunc.values()):
            break
    env.close()
    return {"run": str(run_dir), "checkpoint": counters["checkpoint"],
            "trained_episodes": int(counters["episode"]), "seed": seed,
            "script": script, "ticks": t, "discounted_return": ret, "decisions": decisions}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="run directory")
    p.add_argument("--checkpoint", default=None, help="checkpoint file (default: latest)")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    p.add_argument("--script", default=None,
                   help="per-agent macro-action plans, e.g. '2,4;3,4' (default: greedy)")
    p.add_argument("--json", type=Path, default=None, help="write the probe here")
    args = p.parse_args(argv)
    cfg, _, _ = load_policy(args.run, checkpoint=args.checkpoint)
    try:
        script = None if args.script is None else parse_script(
            args.script, len(make_env(cfg).possible_agents))
        out = probe(args.run, seed=args.seed, script=script, checkpoint=args.checkpoint)
    except ValueError as exc:
        p.error(str(exc))
    for d in out["decisions"]:
        q = " ".join(f"{v:6.2f}" for v in d["q"])
        print(f"tick {d['tick']:3d} {d['agent']}: obs {d['obs']} -> {d['action']}   Q [{q}]")
    print(f"{out['ticks']} ticks, discounted return {out['discounted_return']:.2f}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
