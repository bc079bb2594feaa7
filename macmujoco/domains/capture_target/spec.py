"""The Capture Target specification shared by both backends: actions, rewards, sizes,
the observation scale and the greedy move rule of Move_to_Target.

The dynamics that use them are specified in :mod:`macmujoco.domains.capture_target.abstract`
(the reference) and :mod:`macmujoco.domains.capture_target.mujoco_env` (physics).
"""

from __future__ import annotations

MACRO_ACTIONS = ("Move_to_Target", "Stay")
PRIMITIVE_ACTIONS = ("up", "down", "left", "right", "stay")
UP, DOWN, LEFT, RIGHT, STAY = range(5)
DX = (0, 0, -1, 1, 0)
DY = (1, -1, 0, 0, 0)
#: the two sideways slips of each move direction
SIDEWAYS = ((LEFT, RIGHT), (LEFT, RIGHT), (UP, DOWN), (UP, DOWN), (STAY, STAY))
CAPTURE_REWARD = 1.0
UNSEEN = -1.0
MIN_SIZE, MAX_SIZE = 3, 30



def obs_scale(grid_size: int, actions: str) -> float:
    """The divisor of the cell coordinates in an observation (the reference's choice):
    ``N`` for the macro version, ``(N - 1) / 2`` for the primitive version."""
    if actions == "macro":
        return float(grid_size)
    if actions == "primitive":
        return (grid_size - 1) / 2.0
    raise ValueError(f"actions={actions!r} is not allowed; choose one of ['macro', 'primitive']")


def obs_high(actions: str) -> float:
    """Upper bound of the observation space: 1 (macro, ``x / N``) or 2 (primitive,
    ``x / ((N - 1) / 2)``)."""
    return 1.0 if actions == "macro" else 2.0


def greedy_moves(x: int, y: int, gx: int, gy: int, n: int, *, wrap: bool = True
                 ) -> tuple[int, ...]:
    """The reference planner's choices: the directions (in the order UP, DOWN, LEFT,
    RIGHT, STAY) whose candidate cell, one of the four neighbours of (x, y) or (x, y)
    itself, has the smallest straight-line distance to (gx, gy) on the flat grid.

    With ``wrap`` (the paper's torus) a neighbour across a border is the wrapped cell,
    but its distance is still measured on the flat grid, so the wrap-around shortcut is
    taken only when the wrapped cell itself is flat-closer. Without it (the walled
    MuJoCo arena) a neighbour off the grid is never closer than the current cell, so
    it is never chosen. The caller picks one of the returned directions at random.
    """
    best = -1
    out: list[int] = []
    for d in (UP, DOWN, LEFT, RIGHT, STAY):
        cx, cy = x + DX[d], y + DY[d]
        if wrap:
            cx %= n
            cy %= n
        dist = (cx - gx) * (cx - gx) + (cy - gy) * (cy - gy)  # exact for integer cells
        if best < 0 or dist < best:
            best = dist
            out = [d]
        elif dist == best:
            out.append(d)
    return tuple(out)
