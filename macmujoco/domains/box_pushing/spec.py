"""The Box Pushing specification shared by both backends: agents' actions, observation
classes and encodings, rewards, sizes, horizons and the DOMAINS.md layouts.

The dynamics that use them are specified in :mod:`macmujoco.domains.box_pushing.abstract`
(the reference) and :mod:`macmujoco.domains.box_pushing.mujoco_env` (physics).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from macmujoco.checks import check_int_range

MACRO_ACTIONS = (
    "Move_to_small_box(0)", "Move_to_small_box(1)", "Move_to_big_box(0)",
    "Move_to_big_box(1)", "Push", "Turn_left", "Turn_right", "Stay",
)
PRIMITIVE_ACTIONS = ("Move_forward", "Turn_left", "Turn_right", "Stay")
#: indices of the macro-observation's five binary values (the reference's order)
SMALL, BIG, EMPTY, BOUNDARY, TEAMMATE = range(5)
WALL = BOUNDARY
OBS_NAMES = ("small box", "big box", "empty", "wall", "teammate")
#: headings: 0 north, 1 east, 2 south, 3 west
NORTH, EAST, SOUTH, WEST = range(4)
#: turning cost of the greedy Move_to planner, ``TURN_COST[heading][direction]``
TURN_COST = tuple(tuple((0.0, 0.1, 0.2, 0.1)[(d - h) % 4] for d in range(4))
                  for h in range(4))
# internal operation codes: 0-3 Move_to waypoint k, 4 forward, 5 left, 6 right, 7 stay
_PUSH, _LEFT, _RIGHT, _STAY = 4, 5, 6, 7
#: macro-action index of the two big-box spots' Move_to (their last-reached waypoints)
BIG_SPOTS = (2, 3)
HIT_PENALTY = -5.0
TICK_REWARD = -0.1
SMALL_BOX_REWARD = 10.0
BIG_BOX_REWARD = 100.0
MIN_SIZE, MAX_SIZE = 4, 30
#: default horizons of the reference code
MACRO_HORIZON, PRIMITIVE_HORIZON = 100, 50



def _readonly(v: np.ndarray) -> np.ndarray:
    v.flags.writeable = False
    return v


#: ``FRONT_ONEHOT[c]``: the read-only observation with only value ``c`` set (SMALL ...
#: TEAMMATE), shared by both backends
FRONT_ONEHOT = tuple(_readonly(np.eye(5, dtype=np.float32)[c].copy()) for c in range(5))
#: ``FRONT_BITS[m]``: the read-only observation whose value c is bit c of ``m``
FRONT_BITS = tuple(_readonly(np.array([(m >> c) & 1 for c in range(5)], np.float32))
                   for m in range(32))
_B_SMALL, _B_BIG, _B_EMPTY, _B_WALL, _B_MATE = (1 << c for c in range(5))


def observation_of(classes: tuple[int, ...] | list[int]) -> np.ndarray:
    """The (read-only) macro-observation with exactly the values ``classes`` set
    (``EMPTY`` alone when ``classes`` is empty)."""
    m = 0
    for c in classes:
        m |= 1 << int(c)
    return FRONT_BITS[m or _B_EMPTY]


@dataclass(frozen=True)
class Layout:
    """Start layout in integer cell coordinates (cell ``(x, y)`` centred at +0.5)."""

    grid_size: int
    robots: tuple[tuple[int, int, int], ...]  # (x, y, heading)
    small_boxes: tuple[tuple[int, int], ...]
    big_box: tuple[int, int]  # left cell (x, y); it also covers (x + 1, y)

    def waypoints(self) -> tuple[tuple[int, int], ...]:
        """Cells of the four waypoints, in macro-action order 0-3 (fixed cells)."""
        (s0x, s0y), (s1x, s1y) = self.small_boxes
        bx, by = self.big_box
        return ((s0x, s0y - 1), (s1x, s1y - 1), (bx, by - 1), (bx + 1, by - 1))


def layout(grid_size: int) -> Layout:
    """The start layout of DOMAINS.md for an ``N x N`` grid, N in 4..30 (odd sizes: the
    extension of the module docstring)."""
    n = check_int_range("grid_size", grid_size, MIN_SIZE, MAX_SIZE)
    row = n // 2
    if n >= 8:
        robot_row, left, right = 1, 1, n - 2
    elif n >= 6:
        robot_row, left, right = 1, 0, n - 1
    else:
        robot_row, left, right = 0, 0, n - 1
    return Layout(
        grid_size=n,
        robots=((left, robot_row, EAST), (right, robot_row, WEST)),
        small_boxes=((left, row), (right, row)),
        big_box=(row - 1, row),
    )
