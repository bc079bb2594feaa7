"""Box Pushing: two TurtleBots push two small boxes, or together the big one, into the
goal row of an ``N x N`` grid.

* :mod:`.spec`: actions, observation classes and encodings, rewards, layouts;
* :mod:`.abstract`: the paper's reference dynamics (``backend="abstract"``);
* :mod:`.scene`, :mod:`.grid`, :mod:`.macros`, :mod:`.mujoco_env`: the MuJoCo scene, its
  grid geometry, the macro-actions (controllers composed for the task) and the env;
* :mod:`.policies`: the scripted optimal policy.

``DOMAIN`` is its descriptor (:class:`~macmujoco.envs.spec.DomainSpec`).
"""

from macmujoco.envs.spec import DomainSpec

SIZES = (4, 6, 8, 10, 12, 14, 20, 30)

DOMAIN = DomainSpec(
    env_id="BoxPushing-v0",
    backends={
        "mujoco": f"{__name__}.mujoco_env:BoxPushingEnv",
        "abstract": f"{__name__}.abstract:AbstractBoxPushingEnv",
    },
    policies={"optimal": f"{__name__}.policies:BoxPushingOptimal"},
    action_kinds=("macro", "primitive"),
    gammas=(0.95, 0.98),
    reference_cases=tuple((k, str(n), {"grid_size": n, "actions": k})
                          for k in ("macro", "primitive") for n in SIZES),
    speed_cases=(
        ("BoxPushing-v0 10x10 macro", {"grid_size": 10, "actions": "macro"}),
        ("BoxPushing-v0 10x10 primitive", {"grid_size": 10, "actions": "primitive"}),
        ("BoxPushing-v0 30x30 macro", {"grid_size": 30, "actions": "macro"}),
    ),
    bench="eval.bench.box_pushing_speed:measure",
    presets={"dec-hddrqn": "boxpushing_dec", "dec-hdrqn": "boxpushing_primitive",
             "cen-ddrqn": "boxpushing_cen", "cen-ddrqn-uncond": "boxpushing_cen",
             "macdec-ddrqn": "boxpushing_macdec",
             "parallel-macdec-ddrqn": "boxpushing_macdec"},
    test_options={"abstract": {"grid_size": 6, "horizon": 40},
                  "mujoco": {"grid_size": 4, "horizon": 6}},
)

__all__ = ["DOMAIN"]
