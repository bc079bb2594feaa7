"""Portable fingerprints of short training runs, per algorithm and domain.

A behaviour-preserving change to the training loop, the learners or the episode loop
must leave a run unchanged for its seed: :func:`run_fingerprint` trains one tiny
configuration (abstract backends, one torch thread) and fingerprints it in two parts.
``tests/data/training_fingerprints.json`` holds the fingerprints of the code they were
recorded on; ``tests/test_training_fingerprints.py`` checks them. After a change that is
*meant* to change training, record them again (and say so in the commit):

    python -m tests.training_fingerprints --write

Why two parts: float sums in another order differ in the last bits, and torch's CPU
kernels (ATen's vector kernels, MKL, oneDNN) choose their code paths per CPU (AVX2,
AVX-512, Intel, AMD), so losses and weights are not bitwise the same on two machines
even with the same torch build. What training *decides* does not depend on rounding as
long as no greedy decision is a near tie:

* ``exact`` (compared for equality): every metrics column but ``loss`` and
  ``wall_time`` (episode, ticks, episode ticks, the training and evaluation returns,
  which are sums of env rewards given the actions, epsilon, hysteresis, updates); a
  hash of every action the learner chose (training and evaluation, in order); the
  replay's contents but the stored recurrent states (observations, actions, rewards,
  terminations, masks, the reward accumulators, the ring); the learner's, the replay's
  and the global RNG states (how many draws were made); the counters, optimiser steps
  and settings;
* ``tolerant`` (compared with the relative tolerance :data:`RTOL`): the loss of every
  metrics row, and per float tensor of the final state (networks, targets, Adam
  moments, the acting recurrent state, the replay's stored recurrent states) its norm
  and :data:`N_PROJ` projections onto fixed random Gaussian directions (seeded by the
  tensor's name). A statistic is within tolerance when ``|got - want| <= RTOL * s``,
  ``s`` the recorded norm of the tensor (for a loss, the recorded loss): a change of
  the tensor by ``delta`` moves each projection by about ``|delta|``, so a relative
  change of the weights of ``RTOL`` or more shows.

Measured (``python -m tests.fingerprint_drift``, each setting in its own process; AMD
EPYC with AVX-512, torch 2.13.0+cpu; every case against the fingerprints recorded with
no setting), under 17 other settings: ``ATEN_CPU_CAPABILITY`` unset / default / avx2 / avx512
crossed with ``MKL_CBWR`` unset / COMPATIBLE / AVX2 / AVX512, ``ONEDNN_MAX_CPU_ISA=AVX2``,
and default + COMPATIBLE + ``ONEDNN_MAX_CPU_ISA=SSE41``:

* the exact part is identical in every case under every setting;
* the largest relative error of a tolerant statistic is 8.2e-7 (1e-7 .. 8e-7 per case
  and setting, largest in the Adam moments and the recurrent states; 0 where a setting
  leaves the code paths as they were); the Q-values of the decisions differ by at most
  6.9e-7 (absolute);
* the smallest greedy Q-gap (best minus second-best allowed Q-value at a greedy
  decision) is 5.1e-5 (box_pushing_dec-hddrqn; 1.2e-4 .. 4.4e-3 in the other cases),
  74x the largest Q-value drift.

The negative controls (on :data:`CONTROL_CASE`, see :data:`CONTROLS`) move the tolerant
statistics by (largest relative error) 3.3 (a: ``weighted_loss``), 0.021 (b: target
synced one update late), 9.3 (c: one trace fewer), 5.2 (d: epsilon one episode late) and
inf (d': epsilon one tick late: two episodes without an update in one run have one in
the other; 4.8 over the rest), and every one changes the exact part too: the actions
and the replay (b), and also the ticks, returns, updates and RNG states (a, c, d, d';
d also the logged epsilon). :data:`RTOL` = 1e-4 lies 120x above the largest drift and
200x below the smallest control effect.

A different torch version may change its kernels by more than rounding; the test skips
under a torch other than the one recorded (``"torch"`` in the data file), the version
the project pins.
"""

from __future__ import annotations

import csv
import hashlib
import random
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

import learners.train as train_mod
from learners.config import Config
from learners.train import METRIC_COLUMNS, Trainer

try:
    from behaviour_hashes import feed
except ModuleNotFoundError:  # run as `python -m tests.training_fingerprints`
    from tests.behaviour_hashes import feed

DATA = Path(__file__).parent / "data" / "training_fingerprints.json"

#: the relative tolerance of the tolerant part (see the module docstring).
RTOL = 1e-4
#: random projections kept per float tensor (with its norm).
N_PROJ = 3
#: the smallest greedy Q-gap a recorded case may have, relative to the largest |Q| of
#: its greedy decisions (checked when recording: a near tie could flip on another CPU).
MIN_RELATIVE_GAP = 1e-5
#: metrics columns compared with the tolerance; all others but wall_time exactly.
TOLERANT_COLUMNS = ("loss",)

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


# ------------------------------------------------------------------ hashing
def _sha(*parts: Any) -> str:
    h = hashlib.sha256()
    for p in parts:
        feed(h, p)
    return h.hexdigest()[:32]


def _leaves(v: Any, path: str = "") -> list[tuple[str, Any]]:
    """``(path, leaf)`` of a nested state, in a fixed order."""
    if isinstance(v, dict):
        return [x for k in sorted(v, key=str) for x in _leaves(v[k], f"{path}/{k}")]
    if isinstance(v, (list, tuple)):
        return [x for i, e in enumerate(v) for x in _leaves(e, f"{path}[{i}]")]
    return [(path, v)]


def is_tolerant(path: str, leaf: Any) -> bool:
    """A float tensor that networks compute: weights, targets, Adam moments, recurrent
    states (acting, and those the replay stores); not the optimiser's step counts, not
    the replay's env-derived arrays."""
    if not (isinstance(leaf, torch.Tensor) and leaf.is_floating_point()):
        return False
    if path.startswith("/replay/"):
        return path == "/replay/hidden"
    return path.startswith("/nets/") and not path.endswith("/step")


def tensor_summary(path: str, t: torch.Tensor) -> list[float]:
    """[norm, projection_1, ..., projection_N_PROJ]: float64, the directions standard
    Gaussian, seeded by ``path``."""
    v = t.detach().cpu().double().numpy().ravel()
    seed = int.from_bytes(hashlib.sha256(path.encode()).digest()[:8], "little")
    r = np.random.default_rng(seed).standard_normal((N_PROJ, v.size))
    return [_short(float(np.linalg.norm(v)))] + [_short(float(x)) for x in r @ v]


def _short(x: float) -> float:
    """10 significant digits: far finer than any tolerance, and a small JSON file."""
    return float(f"{x:.10g}")


# ------------------------------------------------------------------ running
@dataclass
class Observed:
    """What :func:`run_case` saw besides the run's outputs."""

    actions: list[tuple[int, ...]]
    #: per greedy decision with two or more allowed choices: (best - second best, |best|)
    gaps: list[tuple[float, float]]
    #: the allowed Q-values of every epsilon-greedy choice (for measuring their drift)
    q: list[np.ndarray]


def _observing(learner: Any, seen: Observed) -> Any:
    """Wrap ``learner``'s ``act`` (every chosen joint action, in order) and its
    epsilon-greedy choice (the Q-gap of each greedy decision), on the instance only."""
    act, choose = learner.act, learner._explore_or_greedy
    agents = tuple(learner.spec.agents)

    def observed_act(obs: Any, infos: Any, epsilon: float, *args: Any, **kw: Any) -> Any:
        out = act(obs, infos, epsilon, *args, **kw)
        seen.actions.append(tuple(int(out[a]) for a in agents))
        return out

    def observed_choose(q: torch.Tensor, allowed: np.ndarray, *args: Any, **kw: Any) -> int:
        j = choose(q, allowed, *args, **kw)
        idx = np.flatnonzero(np.asarray(allowed, bool))
        v = q.detach().double().numpy()[idx]
        seen.q.append(v)
        if len(idx) >= 2 and j == int(idx[int(np.argmax(v))]):  # greedy (or a random pick of the best)
            top = np.sort(v)[-2:]
            seen.gaps.append((float(top[1] - top[0]), float(abs(top[1]))))
        return j

    learner.act, learner._explore_or_greedy = observed_act, observed_choose
    return learner


def run_case(name: str, **changes: Any) -> tuple[list[dict[str, str]], dict, Any, Observed]:
    """Train case ``name`` (with config ``changes``) in a temporary directory: its
    metrics rows (strings, as in ``metrics.csv``), the learner's final ``state_dict()``,
    the global RNG states and what :class:`Observed` saw."""
    torch.set_num_threads(1)
    cfg = Config(**{**TINY, **CASES[name], **changes})
    seen = Observed([], [], [])

    def factory(cfg: Config, env: Any) -> Any:
        # looked up at call time, so that a test's monkeypatch of it composes
        return _observing(train_mod.default_learner_factory(cfg, env), seen)

    with tempfile.TemporaryDirectory() as d:
        trainer = Trainer(cfg, Path(d) / "run", progress=False, tensorboard=False,
                          learner_factory=factory)
        trainer.train()
        with open(Path(d) / "run" / "metrics.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    rng = (torch.get_rng_state(), np.random.get_state(), random.getstate())
    return rows, trainer.learner.state_dict(), rng, seen


def run_fingerprint(name: str, **changes: Any) -> dict[str, Any]:
    """The fingerprint of case ``name`` (see the module docstring)."""
    return fingerprint(*run_case(name, **changes))


def fingerprint(rows: list[dict[str, str]], state: dict, global_rng: Any,
                seen: Observed) -> dict[str, Any]:
    """The fingerprint of what :func:`run_case` returned."""
    exact_cols = [c for c in METRIC_COLUMNS if c not in TOLERANT_COLUMNS and c != "wall_time"]
    leaves = _leaves(state)
    other = [(p, v) for p, v in leaves if not is_tolerant(p, v)]
    gaps = np.array(seen.gaps or [(np.inf, 0.0)])
    k = int(np.argmin(gaps[:, 0]))
    return {
        "exact": {
            "episodes": len(rows),
            "last_eval": next((r["eval_return"] for r in reversed(rows) if r["eval_return"]),
                              None),
            "metrics": {c: _sha([r[c] for r in rows]) for c in exact_cols},
            "actions": {"count": len(seen.actions), "sha": _sha(seen.actions)},
            "replay": _sha([(p, v) for p, v in other if p.startswith("/replay/")]),
            "rng": _sha(state["rng"], global_rng),
            "state": _sha([(p, v) for p, v in other
                           if not p.startswith(("/replay/", "/rng/"))]),
            "updates": int(state["updates"]),
        },
        "tolerant": {
            "loss": [_short(float(r["loss"])) if r["loss"] else None for r in rows],
            "tensors": {p: tensor_summary(p, v) for p, v in leaves if is_tolerant(p, v)},
        },
        # not compared: how close the nearest greedy decision came to a tie
        "greedy_gap": {"min": _short(gaps[k, 0]), "q_at_min": _short(gaps[k, 1]),
                       "max_abs_q": _short(float(gaps[:, 1].max()))},
    }


# ---------------------------------------------------------------- comparing
@dataclass
class Mismatch:
    part: str      # "exact" or "tolerant"
    key: str
    detail: str
    err: float     # tolerant: the relative error; exact: inf

    def __str__(self) -> str:
        return f"{self.part} {self.key}: {self.detail}"


def relative_errors(got: dict, want: dict) -> dict[str, float]:
    """Every tolerant statistic's relative error ``|got - want| / s`` (see the module
    docstring); inf where the structure differs (a tensor missing, a loss appearing)."""
    g, w = got["tolerant"], want["tolerant"]
    out: dict[str, float] = {}
    if len(g["loss"]) != len(w["loss"]):
        out["loss"] = np.inf
    else:
        for i, (a, b) in enumerate(zip(g["loss"], w["loss"])):
            if (a is None) != (b is None):
                out[f"loss[{i}]"] = np.inf
            elif a is not None:
                out[f"loss[{i}]"] = _rel(a - b, abs(b))
    for p in sorted(set(g["tensors"]) | set(w["tensors"])):
        if p not in g["tensors"] or p not in w["tensors"]:
            out[p] = np.inf
            continue
        a, b = np.array(g["tensors"][p]), np.array(w["tensors"][p])
        out[p] = _rel(float(np.abs(a - b).max()), b[0])
    return out


def _rel(diff: float, scale: float) -> float:
    if diff == 0:
        return 0.0
    return abs(diff) / scale if scale > 0 else np.inf


def compare(got: dict, want: dict, rtol: float = RTOL) -> list[Mismatch]:
    """What differs between fingerprints ``got`` and ``want``: the exact part entry by
    entry, the tolerant statistics beyond ``rtol``."""
    out = []
    ge, we = got["exact"], want["exact"]
    for k in sorted(set(ge) | set(we)):
        a, b = ge.get(k), we.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += [Mismatch("exact", f"{k}.{c}", f"{a.get(c)!r} != recorded {b.get(c)!r}",
                             np.inf)
                    for c in sorted(set(a) | set(b)) if a.get(c) != b.get(c)]
        elif a != b:
            out.append(Mismatch("exact", k, f"{a!r} != recorded {b!r}", np.inf))
    for k, e in relative_errors(got, want).items():
        if e > rtol:
            out.append(Mismatch("tolerant", k, f"relative error {e:.3g} > {rtol:g}", e))
    return out


def max_relative_error(got: dict, want: dict) -> float:
    errs = relative_errors(got, want)
    return max(errs.values()) if errs else 0.0


# --------------------------------------------------------- negative controls
#: the case the negative controls run on (it has hysteresis < 1, stored-state traces).
CONTROL_CASE = "box_pushing_dec-hddrqn"


def _weighted_loss(mp: Any) -> dict[str, Any]:
    """(a) the hysteresis form ``weighted_loss`` instead of ``scaled_td``."""
    return {"hysteresis_form": "weighted_loss"}


def _late_target_sync(mp: Any) -> dict[str, Any]:
    """(b) every target sync one update late: a sync due at a tick happens right after
    the next update instead."""
    tick = Trainer._tick

    def late_tick(self: Trainer, hyst: float, losses: list[float]) -> None:
        learner, updates = self.learner, self.updates
        due: list[bool] = []
        learner.sync_target = lambda: due.append(True)   # intercepted on the instance
        try:
            tick(self, hyst, losses)
        finally:
            del learner.sync_target
        if getattr(self, "_late_sync", False) and self.updates > updates:
            learner.sync_target()
            self._late_sync = False
        if due:
            self._late_sync = True

    mp.setattr(Trainer, "_tick", late_tick)
    return {}


def _one_trace_fewer(mp: Any) -> dict[str, Any]:
    """(c) the replay sampling one trace fewer than ``batch_size`` per update."""
    from learners.base import Learner

    batch = Learner.batch

    def short_batch(self: Any) -> Any:
        self.batch_size -= 1
        try:
            return batch(self)
        finally:
            self.batch_size += 1

    mp.setattr(Learner, "batch", short_batch)
    return {}


def _epsilon_one_episode_late(mp: Any) -> dict[str, Any]:
    """(d) the epsilon schedule one episode late (episode e explores, and logs, with the
    epsilon of episode e - 1; the hysteresis as before)."""
    exploration = train_mod.exploration
    mp.setattr(train_mod, "exploration",
               lambda cfg, e: (exploration(cfg, max(0, e - 1))[0], exploration(cfg, e)[1]))
    return {}


def _epsilon_one_tick_late(mp: Any) -> dict[str, Any]:
    """(d') the epsilon schedule one tick late: the first decision of each training
    episode still takes the previous episode's epsilon (nothing logged changes)."""
    import learners.rollout as rollout

    base, last = rollout.ExploringPolicy, {"eps": None}

    class Lagging(base):  # type: ignore[misc, valid-type]
        def reset(self, seed: int | None = None) -> None:
            super().reset(seed)
            self.first, self.prev, last["eps"] = True, last["eps"], self.epsilon

        def act(self, obs: Any, infos: Any) -> Any:
            eps = self.prev if self.first and self.prev is not None else self.epsilon
            self.first = False
            return self.learner.act(obs, infos, eps)

    mp.setattr(rollout, "ExploringPolicy", Lagging)
    return {}


#: name -> (patch(monkeypatch) -> config changes, the parts that catch it, each alone:
#: as measured on CONTROL_CASE, see the module docstring).
CONTROLS: dict[str, tuple[Any, tuple[str, ...]]] = {
    "a_weighted_loss": (_weighted_loss, ("exact", "tolerant")),
    "b_target_synced_one_update_late": (_late_target_sync, ("exact", "tolerant")),
    "c_one_trace_fewer": (_one_trace_fewer, ("exact", "tolerant")),
    "d_epsilon_one_episode_late": (_epsilon_one_episode_late, ("exact", "tolerant")),
    "d_epsilon_one_tick_late": (_epsilon_one_tick_late, ("exact", "tolerant")),
}


def control_fingerprint(control: str, mp: Any) -> dict[str, Any]:
    """The fingerprint of :data:`CONTROL_CASE` with ``control`` applied through ``mp``
    (a ``pytest.MonkeyPatch``)."""
    return run_fingerprint(CONTROL_CASE, **CONTROLS[control][0](mp))


# ---------------------------------------------------------------- recording
def check_gaps(name: str, fp: dict) -> None:
    """Refuse to record a case whose nearest greedy decision is a near tie (relative to
    the Q-values' size): on another CPU it could flip, and the exact part with it."""
    g = fp["greedy_gap"]
    if g["min"] <= MIN_RELATIVE_GAP * max(g["max_abs_q"], 1.0):
        raise SystemExit(f"{name}: a greedy decision is a near tie ({g}); choose another "
                         "seed for this case")


def all_fingerprints() -> dict[str, Any]:
    runs = {name: run_fingerprint(name) for name in CASES}
    for name, fp in runs.items():
        check_gaps(name, fp)
    return {"torch": torch.__version__, "rtol": RTOL, "runs": runs}


def main() -> None:
    # run as `python -m tests.<module>` from the repository root
    from tests.fingerprint_cli import record_cli

    record_cli(__doc__, DATA, all_fingerprints)


if __name__ == "__main__":
    main()
