"""Capture Target: two TurtleBots catch a randomly moving target on an ``N x N`` grid
whose position they see only through a flickering sensor.

* :mod:`.spec`: actions, rewards, the observation scale, the greedy move rule;
* :mod:`.abstract`: the paper's reference dynamics (``backend="abstract"``);
* :mod:`.scene`, :mod:`.macros`, :mod:`.mujoco_env`: the MuJoCo scene (with the target
  puck), the macro-actions and the env;
* :mod:`.policies`: the scripted optimal policy.

``DOMAIN`` is its descriptor (:class:`~macmujoco.envs.spec.DomainSpec`).
"""

from macmujoco.envs.spec import DomainSpec

SIZES = (4, 10)

DOMAIN = DomainSpec(
    env_id="CaptureTarget-v0",
    backends={
        "mujoco": f"{__name__}.mujoco_env:CaptureTargetEnv",
        "abstract": f"{__name__}.abstract:AbstractCaptureTargetEnv",
    },
    policies={"optimal": f"{__name__}.policies:CaptureTargetOptimal"},
    action_kinds=("macro", "primitive"),
    gammas=(0.95, 0.98),
    stochastic=True,
    reference_cases=tuple((k, str(n), {"grid_size": n, "actions": k})
                          for k in ("macro", "primitive") for n in SIZES),
    speed_cases=(
        ("CaptureTarget-v0 10x10 macro", {"grid_size": 10, "actions": "macro"}),
        ("CaptureTarget-v0 10x10 primitive", {"grid_size": 10, "actions": "primitive"}),
    ),
    bench="eval.bench.capture_target_speed:bench",
    presets={"dec-hddrqn": "capturetarget_dec", "dec-hdrqn": "capturetarget_dec"},
    test_options={"abstract": {"grid_size": 4, "horizon": 40},
                  "mujoco": {"grid_size": 4, "horizon": 6}},
)

__all__ = ["DOMAIN"]
