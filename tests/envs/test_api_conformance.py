"""API conformance of every registered environment, backend and action kind.

Parametrised over the domains' descriptors (``macmujoco.domains.DOMAINS``): a domain
joins the suite with its package, each backend as soon as its module exists. Each case
runs with the descriptor's action kinds and small, fast options (``test_options``).
"""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from bitwise import bitwise_equal
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import macmujoco
from macmujoco.domains import DOMAINS
from macmujoco.errors import EpisodeOverError
from macmujoco.registry import ENVS, has_backend
from macmujoco.status import describe_reason, describe_status

#: rollout lengths (ticks) per backend for the property checks
CYCLES = {"abstract": 200, "mujoco": 8}


CASES = [
    pytest.param(env_id, backend, kind, id=f"{env_id}-{backend}-{kind}")
    for env_id, backends in ENVS.items()
    for backend in backends
    if has_backend(env_id, backend)
    for kind in DOMAINS[env_id].action_kinds
]


def _options(env_id: str, backend: str, kind: str) -> dict:
    return {**DOMAINS[env_id].test_options[backend], "actions": kind}


def _make(env_id: str, backend: str, kind: str, **extra):
    return macmujoco.make(env_id, backend=backend, **{**_options(env_id, backend, kind), **extra})


def _random_actions(env, infos, rng: np.random.Generator) -> dict[str, int]:
    out = {}
    for a in env.possible_agents:
        allowed = np.flatnonzero(infos[a]["action_mask"])
        out[a] = int(allowed[rng.integers(len(allowed))])
    return out


def _rollout(env, seed: int, n: int, action_seed: int = 0, perturb_running: bool = False):
    """Record (obs, rewards, terms, truncs, infos, state) of up to ``n`` ticks.

    With ``perturb_running``, agents whose macro-action is running are sent a different
    valid action (which they must ignore)."""
    rng = np.random.default_rng(action_seed)
    alt = np.random.default_rng(action_seed + 1)
    obs, infos = env.reset(seed=seed)
    trace = [(obs, infos, env.state())]
    for _ in range(n):
        acts = _random_actions(env, infos, rng)
        if perturb_running:
            for i, a in enumerate(env.possible_agents):
                if not infos[a]["mac_done"]:
                    acts[a] = int(alt.integers(env.n_actions[i]))
        step = env.step(acts)
        infos = step[4]
        trace.append((*step, env.state()))
        if not env.agents:
            break
    return trace



@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_pettingzoo_parallel_api(env_id, backend, kind):
    env = _make(env_id, backend, kind)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=CYCLES[backend])


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_gymnasium_joint_view_check_env(env_id, backend, kind):
    env = gymnasium.make(f"macmujoco/{env_id}", backend=backend, **_options(env_id, backend, kind))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert set(info["agents"]) == set(env.unwrapped.par.possible_agents)
    obs, rew, term, trunc, info = env.step(env.action_space.sample())
    assert isinstance(rew, float) and isinstance(term, bool) and isinstance(trunc, bool)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(len(obs) + 1, np.int64))
    env.close()


def _joint_rollout(env, seed: int, n: int) -> list:
    """(obs, reward, term, trunc, info) of up to ``n`` ticks of a Gymnasium joint view,
    random allowed actions (from the action masks, seeded)."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    for _ in range(n):
        masks = [info["agents"][a]["action_mask"] for a in env.unwrapped.par.possible_agents]
        action = np.array([rng.choice(np.flatnonzero(m)) for m in masks], np.int64)
        step = env.step(action)
        info = step[4]
        trace.append(step)
        if step[2] or step[3]:
            break
    return trace


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_gymnasium_joint_view_flatten(env_id, backend, kind):
    """``flatten=True``: one float32 Box (the agents' observations concatenated), the
    Gymnasium checker passes, and a rollout is bitwise the unflattened one."""
    opts = _options(env_id, backend, kind)
    flat = gymnasium.make(f"macmujoco/{env_id}", backend=backend, flatten=True, **opts)
    tup = gymnasium.make(f"macmujoco/{env_id}", backend=backend, **opts)
    boxes = tup.observation_space.spaces
    space = flat.observation_space
    assert isinstance(space, gymnasium.spaces.Box) and space.dtype == np.float32
    assert space.shape == (sum(b.shape[0] for b in boxes),)
    assert np.array_equal(space.low, np.concatenate([b.low for b in boxes]))
    assert np.array_equal(space.high, np.concatenate([b.high for b in boxes]))
    assert flat.action_space == tup.action_space
    assert isinstance(flat.action_space, gymnasium.spaces.MultiDiscrete)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(flat.unwrapped, skip_render_check=True)
    n = CYCLES[backend] // 4
    a, b = _joint_rollout(flat, 5, n), _joint_rollout(tup, 5, n)
    assert len(a) == len(b) > 1
    for fs, ts in zip(a, b):
        assert space.contains(fs[0])
        assert bitwise_equal(fs[0], np.concatenate(ts[0]))
        assert bitwise_equal(fs[1:], ts[1:])
    with pytest.raises(ValueError, match="flatten"):
        macmujoco.registry.make_joint(env_id, backend=backend, flatten="yes", **opts)
    flat.close()
    tup.close()


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_identity_and_spaces(env_id, backend, kind):
    env = _make(env_id, backend, kind, render_mode="rgb_array")
    assert env.env_id == env_id and env.backend == backend
    assert env.action_kind == kind
    assert isinstance(env.metadata["name"], str) and env.metadata["name"]
    obs, infos = env.reset(seed=1)
    for i, a in enumerate(env.possible_agents):
        assert env.observation_space(a).contains(obs[a])
        assert env.action_space(a).n == env.n_actions[i] == len(env.action_names[i])
        info = infos[a]
        assert info["mac_done"] is True and info["cur_mac"] == -1
        assert describe_status(info["mac_status"]) == "idle" and info["mac_ticks"] == 0
        assert info["action_mask"].dtype == np.int8
        assert info["action_mask"].shape == (env.n_actions[i],)
    state = env.state()
    assert state.dtype == np.float32 and state.shape == env.state_space.shape
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] >= 64 and frame.shape[1] >= 64
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 3  # something is drawn
    with pytest.raises(KeyError, match="unknown agent"):
        env.observation_space("nobody")
    with pytest.raises(KeyError, match="unknown agent"):
        env.action_space("nobody")


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_step_semantics_over_a_rollout(env_id, backend, kind):
    env = _make(env_id, backend, kind)
    trace = _rollout(env, seed=5, n=CYCLES[backend])
    prev_obs = trace[0][0]
    prev_done = {a: True for a in env.possible_agents}
    ticks = {a: 0 for a in env.possible_agents}
    for t, (obs, rew, term, trunc, infos, state) in enumerate(trace[1:], start=1):
        agents = env.possible_agents
        assert state.dtype == np.float32 and state.shape == env.state_space.shape
        assert np.all(np.isfinite(state))
        assert len({rew[a] for a in agents}) == 1, "the reward is shared"
        assert len({term[a] for a in agents}) == 1 and len({trunc[a] for a in agents}) == 1
        assert not (term[agents[0]] and trunc[agents[0]])
        if trunc[agents[0]]:
            assert t == env.horizon
        assert t <= env.horizon
        for i, a in enumerate(agents):
            info = infos[a]
            assert env.observation_space(a).contains(obs[a])
            assert describe_status(info["mac_status"]) in ("running", "succeeded", "failed", "timed_out")
            assert type(info["mac_status"]) is int and type(info["mac_reason"]) is int
            assert describe_reason(info["mac_reason"]) and env.reason(a)
            assert info["ready"] is info["mac_done"]
            assert 0 <= info["cur_mac"] < env.n_actions[i]
            assert (describe_status(info["mac_status"]) == "running") == (not info["mac_done"])
            ticks[a] = 1 if prev_done[a] else ticks[a] + 1
            assert info["mac_ticks"] == ticks[a]
            if not info["mac_done"]:  # frozen macro-observation
                assert np.array_equal(obs[a], prev_obs[a])
            prev_done[a] = info["mac_done"]
        prev_obs = obs
    assert trace[-1][2][env.possible_agents[0]] or trace[-1][3][env.possible_agents[0]] \
        or len(trace) == CYCLES[backend] + 1


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_determinism_and_running_agents_ignore_actions(env_id, backend, kind):
    a = _rollout(_make(env_id, backend, kind), seed=11, n=CYCLES[backend])
    b = _rollout(_make(env_id, backend, kind), seed=11, n=CYCLES[backend])
    assert bitwise_equal(a, b)
    c = _rollout(_make(env_id, backend, kind), seed=11, n=CYCLES[backend], perturb_running=True)
    assert bitwise_equal(a, c), "an agent whose macro-action runs must ignore the action it is sent"
    env = _make(env_id, backend, kind)
    first = _rollout(env, seed=11, n=CYCLES[backend])
    again = _rollout(env, seed=11, n=CYCLES[backend])  # re-seeding the same instance
    assert bitwise_equal(first, again) and bitwise_equal(first, a)


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_bad_actions(env_id, backend, kind):
    env = _make(env_id, backend, kind)
    with pytest.raises(EpisodeOverError, match="reset"):
        env.step(dict.fromkeys(env.possible_agents, 0))
    obs, infos = env.reset(seed=0)
    agents = env.possible_agents
    good = {a: int(np.flatnonzero(infos[a]["action_mask"])[0]) for a in agents}
    a0, n0 = agents[0], env.n_actions[0]
    for bad in (n0, -1, 10**9):
        with pytest.raises(ValueError, match=rf"(?s)action {bad}\b.*'{a0}'.*\[0, {n0 - 1}\]"):
            env.step({**good, a0: bad})
    for bad in (1.0, "0", True, None, np.float32(0), [0]):
        with pytest.raises(ValueError, match=a0):
            env.step({**good, a0: bad})
    with pytest.raises(KeyError, match=rf"(?s)missing \['{a0}'\]"):
        env.step({a: v for a, v in good.items() if a != a0})
    with pytest.raises(KeyError, match="unknown \\['intruder'\\]"):
        env.step({**good, "intruder": 0})
    swapped = {a: v for a, v in good.items() if a != a0}
    swapped["intruder"] = 0
    with pytest.raises(KeyError, match="intruder"):
        env.step(swapped)
    with pytest.raises(ValueError, match="dict"):
        env.step([0] * len(agents))
    # failed validation changed nothing: the episode goes on from its start
    assert env.tick == 0 and env.agents == agents
    assert np.int64(good[a0]) == good[a0]
    env.step({**good, a0: np.int64(good[a0])})  # NumPy integers are accepted
    assert env.tick == 1


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_masked_action_is_refused(env_id, backend, kind):
    env = _make(env_id, backend, kind)
    n0 = env.n_actions[0]
    mask = np.ones(n0, np.int8)
    mask[n0 - 1] = 0
    full = env._mask
    env._mask = lambda i: mask if i == 0 else full(i)  # the hook every env may override
    obs, infos = env.reset(seed=0)
    assert infos[env.possible_agents[0]]["action_mask"].tolist() == mask.tolist()
    acts = dict.fromkeys(env.possible_agents, 0)
    with pytest.raises(ValueError, match=rf"(?s){env.possible_agents[0]}.*masked.*allowed now"):
        env.step({**acts, env.possible_agents[0]: n0 - 1})


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_episode_end_and_step_after_end(env_id, backend, kind):
    env = _make(env_id, backend, kind, horizon=3)
    obs, infos = env.reset(seed=2)
    rng = np.random.default_rng(0)
    for t in range(1, 4):
        assert env.agents == env.possible_agents
        obs, rew, term, trunc, infos = env.step(_random_actions(env, infos, rng))
        a = env.possible_agents[0]
        if term[a]:
            break
        assert trunc[a] == (t == 3)
    assert env.agents == [] and env.episode_over
    with pytest.raises(EpisodeOverError, match="reset"):
        env.step(dict.fromkeys(env.possible_agents, 0))
    env.reset(seed=2)
    assert env.agents == env.possible_agents and env.tick == 0


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_bad_options(env_id, backend, kind):
    with pytest.raises(TypeError, match="no_such_option"):
        _make(env_id, backend, kind, no_such_option=1)
    with pytest.raises(ValueError, match="horizon"):
        _make(env_id, backend, kind, horizon=0)
    with pytest.raises(ValueError, match="render_mode"):
        _make(env_id, backend, kind, render_mode="human")
    with pytest.raises(ValueError, match=r"actions='telepathy'.*macro"):
        _make(env_id, backend, kind, actions="telepathy")
    env = _make(env_id, backend, kind)
    for bad in (-1, 1.5, "0", True):
        with pytest.raises(ValueError, match="seed"):
            env.reset(seed=bad)


@pytest.mark.parametrize("env_id,backend,kind", CASES)
def test_returned_arrays_cannot_corrupt_the_env(env_id, backend, kind):
    """Scribbling on returned observations and masks changes nothing inside the env."""
    env, ref = _make(env_id, backend, kind), _make(env_id, backend, kind)
    rng = np.random.default_rng(0)
    obs, infos = env.reset(seed=4)
    ref_obs, ref_infos = ref.reset(seed=4)
    for _ in range(CYCLES[backend] // 4):
        for a in env.possible_agents:
            for arr in (obs[a], infos[a]["action_mask"]):
                if arr.flags.writeable:
                    arr[...] = 0
        acts = _random_actions(ref, ref_infos, rng)
        obs, _, _, _, infos = env.step(acts)
        ref_obs, _, _, _, ref_infos = ref.step(acts)
        assert bitwise_equal((obs, infos), (ref_obs, ref_infos))
        if not env.agents:
            break
