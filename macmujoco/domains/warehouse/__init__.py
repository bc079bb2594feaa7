"""Warehouse Tool Delivery: a Fetch arm finds tools in the tool room and hands them to
two TurtleBots, which bring them to a human working through the steps of a task.

* :mod:`.spec`: actions, the room's layout, durations, rewards, encodings;
* :mod:`.abstract`: the paper's reference dynamics (``backend="abstract"``);
* :mod:`.tool_table`, :mod:`.scene`, :mod:`.human`: the MuJoCo tool table, room and
  scripted human;
* :mod:`.turtlebot_macros`, :mod:`.fetch_macros`, :mod:`.mujoco_env`: the macro-actions
  of the TurtleBots and of the Fetch, and the env;
* :mod:`.policies`: the scripted policy.

``DOMAIN`` is its descriptor (:class:`~macmujoco.envs.spec.DomainSpec`).
"""

from macmujoco.envs.spec import DomainSpec

SPEEDS = (0.6, 0.8)

DOMAIN = DomainSpec(
    env_id="WarehouseToolDelivery-v0",
    backends={
        "mujoco": f"{__name__}.mujoco_env:WarehouseEnv",
        "abstract": f"{__name__}.abstract:AbstractWarehouseEnv",
    },
    policies={"scripted": f"{__name__}.policies:WarehouseScripted"},
    action_kinds=("macro",),
    gammas=(0.95, 0.98, 1.0),
    reference_cases=tuple(("macro", f"v={v:g}", {"turtlebot_speed": v}) for v in SPEEDS),
    speed_cases=(("WarehouseToolDelivery-v0", {}),),
    bench="eval.bench.warehouse_speed:bench",
    presets={"dec-hddrqn": "warehouse_dec", "cen-ddrqn": "warehouse_cen",
             "cen-ddrqn-uncond": "warehouse_cen", "macdec-ddrqn": "warehouse_macdec",
             "parallel-macdec-ddrqn": "warehouse_macdec", "mac-iac": "warehouse_mac_iac",
             "mac-cac": "warehouse_mac_cac", "mac-naive-iacc": "warehouse_mac_naive_iacc",
             "mac-iaicc": "warehouse_mac_iaicc"},
    test_options={"abstract": {"horizon": 60}, "mujoco": {"horizon": 6}},
)

__all__ = ["DOMAIN"]
