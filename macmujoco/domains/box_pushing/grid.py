"""Cell geometry shared by the grid domains' MuJoCo scenes (metres <-> cells, headings).

An ``N x N`` grid of square cells of side ``cell`` metres covers the arena interior
``[0, N cell] x [0, N cell]``: x to the east, y to the north, cell ``(ix, iy)`` (integers,
the abstract backend's coordinates) centred at ``((ix + 0.5) cell, (iy + 0.5) cell)``.

Headings are indexed as in the abstract backends: 0 north, 1 east, 2 south, 3 west;
the matching yaw (rad, counter-clockwise from east) is ``pi/2 - heading pi/2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

NORTH, EAST, SOUTH, WEST = range(4)
#: cell offsets (dx, dy) of one step in each heading
STEP = ((0, 1), (1, 0), (0, -1), (-1, 0))
HALF_PI = 0.5 * math.pi
_YAWS = (HALF_PI, 0.0, -HALF_PI, math.pi)


def yaw_of_heading(h: int) -> float:
    """Yaw (rad) of heading index ``h`` (0 north, 1 east, 2 south, 3 west)."""
    return _YAWS[h]


def heading_of_yaw(yaw: float) -> int:
    """The heading index (0 N, 1 E, 2 S, 3 W) nearest to ``yaw`` (rad)."""
    return int(round((HALF_PI - yaw) / HALF_PI)) % 4


@dataclass(frozen=True)
class Grid:
    """``n x n`` cells of side ``cell`` metres (see the module docstring)."""

    n: int
    cell: float

    @property
    def size(self) -> float:
        """Side of the arena interior (m)."""
        return self.n * self.cell

    def centre(self, ix: float, iy: float) -> tuple[float, float]:
        """Centre (m) of cell ``(ix, iy)``; fractional cells are allowed (``1.5`` is the
        edge between cells 1 and 2, used for the big box spanning two cells)."""
        c = self.cell
        return (ix + 0.5) * c, (iy + 0.5) * c

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The cell (ix, iy) containing the point (x, y) m, clamped to the grid."""
        c, top = self.cell, self.n - 1
        ix = min(max(int(math.floor(x / c)), 0), top)
        iy = min(max(int(math.floor(y / c)), 0), top)
        return ix, iy

    def inside(self, ix: int, iy: int) -> bool:
        """Whether cell (ix, iy) is on the grid."""
        return 0 <= ix < self.n and 0 <= iy < self.n

    @property
    def goal_y(self) -> float:
        """Southern edge (m) of the goal area, the top row of cells."""
        return (self.n - 1) * self.cell
