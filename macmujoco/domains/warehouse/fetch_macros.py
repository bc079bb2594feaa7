"""Fetch macro-action controllers of the Warehouse: Wait_T, Search_Tool, Pass_to_T.

* :class:`Hold`: hold the robot still for a whole number of decision ticks and end
  with a given status (Wait_T: 1 tick, SUCCEEDED; a frozen search or a pass with nothing
  to do: their nominal 6 / 4 ticks, FAILED).
* :class:`SearchTool`: scan the storage spots with the head camera (pan sweep, ``scan``
  s), then :class:`~macmujoco.controllers.arm.PickPlace` the tool from its storage spot
  onto a free waiting spot.
* :class:`PassTool`: :class:`~macmujoco.controllers.arm.Grasp` the waiting tool, then,
  if the TurtleBot is still beside the table, :class:`~macmujoco.controllers.arm.Place`
  it into the TurtleBot's basket; otherwise (or if the basket moves away during the
  carry) the tool is put back on its waiting spot and the pass FAILS.

Durations come from the motions (IK paths at the arm's velocity and acceleration limits
times ``speed_scale``), tuned towards the paper's 6 ticks for a search and 4 for a pass:
with the defaults a search takes 5.2-5.7 s (6 ticks), a pass 3.6-3.8 s to TurtleBot 0
(4 ticks) and 4.1-4.2 s to TurtleBot 1, whose basket is farther from the waiting spots
(5 ticks); ``python -m eval.bench.warehouse_speed`` reports the distributions.
Units: metres, seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from macmujoco.checks import check_positive
from macmujoco.controllers.arm import Grasp, GraspObject, PickPlace, Place, ReachPose, phase_reason
from macmujoco.controllers.base import Controller
from macmujoco.sim.fetch import top_down_quat
from macmujoco.sim.geometry import vec_norm
from macmujoco.status import Status

if TYPE_CHECKING:
    from macmujoco.sim.fetch import Fetch
    from macmujoco.sim.simulation import Simulation

#: how far (m) the basket may move from where the pass aimed before the pass aborts.
BASKET_MOVE_LIMIT = 0.04
#: height (m) of the TurtleBot basket's walls above its floor.
BASKET_WALL = 0.05
#: the head's pan sweep while searching (rad) and its tilt (rad, down).
SCAN_PAN = (0.9, 1.5)
SCAN_TILT = 0.8


class Hold(Controller):
    """Keep a robot still for ``ticks`` decision ticks, then end ``status``/``reason``
    (the Fetch's arm servos keep their targets; a TurtleBot's wheels are braked)."""

    name = "hold"

    def __init__(self, robot: Any, ticks: int, status: Status = Status.SUCCEEDED,
                 reason: str = "waited") -> None:
        if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
            raise ValueError(f"ticks={ticks!r} must be a positive integer")
        if not status.done:
            raise ValueError(f"status={status!r} must be a final status")
        super().__init__(robot, max_duration=ticks + 1.0)
        self.ticks = ticks
        self.end_status, self.end_reason = status, reason

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if sim.data.time - self.start_time >= self.ticks * sim.decision_tick - 1e-6:
            return self.end_status, self.end_reason
        return None

    def _command(self, sim: Simulation) -> None:
        self.robot.stop()


class SearchTool(Controller):
    """Scan for ``obj`` for at least ``scan`` s while the arm moves over the tool
    (``hover`` m above its grasp point, gripper pointing down), then pick it up and
    place it at ``target``. Starting the pick from above the tool keeps its final
    descent short and straight, whatever pose the arm was in before (e.g. over a
    basket after a pass)."""

    name = "search_tool"

    def __init__(self, robot: Fetch, obj: str, target: np.ndarray, *, scan: float = 1.5,
                 hover: float = 0.12, speed_scale: float = 1.0,
                 max_duration: float = 14.0) -> None:
        super().__init__(robot, max_duration=max_duration)
        self.scan = check_positive("scan", scan, unit="s")
        self.hover = check_positive("hover", hover, unit="m")
        self.obj = obj
        self.speed_scale = speed_scale
        self.pick = PickPlace(robot, obj, target, speed_scale=speed_scale,
                              max_duration=max_duration)
        self.phase = "idle"

    def _begin(self, sim: Simulation) -> None:
        self.phase = "scan"
        tool = GraspObject(sim, self.obj)
        above = tool.grasp_point() + (0.0, 0.0, self.hover)
        self.reach = ReachPose(self.robot, above, top_down_quat(tool.yaw()), pos_tol=0.03,
                               rot_tol=0.15, settle_time=0.5, speed_scale=self.speed_scale,
                               max_duration=self.max_duration)
        self.reach.start(sim)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self.phase == "scan":
            self.reach.poll(sim)  # a reach that fails or times out only costs time
            if sim.data.time - self.start_time >= self.scan - 1e-6 and self.reach.done:
                self.phase = "pick"
                self.pick.start(sim)
            else:
                return None
        self.pick.poll(sim)
        if self.pick.done:
            if self.pick.status is Status.SUCCEEDED:
                return Status.SUCCEEDED, f"found {self.obj}: {self.pick.reason}"
            return self.pick.status, self.pick.reason
        return None

    def _command(self, sim: Simulation) -> None:
        if self.phase == "scan":
            s = min(1.0, (sim.data.time - self.start_time) / self.scan)
            a, b = SCAN_PAN
            self.robot.set_head(a + (b - a) * s, SCAN_TILT)
            if not self.reach.done:
                self.reach._command(sim)
        else:
            self.pick._command(sim)


class PassTool(Controller):
    """Grasp ``obj`` and place it into a basket (module docstring).

    ``basket()``: the basket's floor point now (world, m) when the TurtleBot is beside
    the table, else None; ``in_basket()``: whether the tool rests in that basket now
    (the pass SUCCEEDS once it does and the arm has retreated); ``rest_offset``: height (m) of the tool's origin above the
    surface it rests on; ``home``: where the tool goes back to (world, m).
    """

    name = "pass_tool"

    def __init__(self, robot: Fetch, obj: str, basket: Callable[[], Any],
                 in_basket: Callable[[], bool], *, rest_offset: float, home: np.ndarray,
                 speed_scale: float = 1.0, max_duration: float = 14.0) -> None:
        super().__init__(robot, max_duration=max_duration)
        self.obj = obj
        self.basket = basket
        self.in_basket = in_basket
        self.rest_offset = float(rest_offset)
        self.home = np.asarray(home, dtype=np.float64)
        self.speed_scale = speed_scale
        self.grasp = Grasp(robot, obj, approach_height=0.03, lift_height=0.03,
                           speed_scale=speed_scale, max_duration=max_duration)
        self.current: Controller = self.grasp
        self.phase = "idle"
        self._aim = None

    def _begin(self, sim: Simulation) -> None:
        self.phase = "grasp"
        self.current = self.grasp
        self.grasp.start(sim)

    def _place(self, sim: Simulation, target: np.ndarray, approach: float,
               retreat: float = 0.05) -> None:
        self.current = Place(self.robot, self.obj, target, approach_height=approach,
                             retreat=retreat, speed_scale=self.speed_scale,
                             max_duration=self.max_duration)
        self.current.start(sim)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        c = self.current
        if self.phase == "carry" and getattr(c, "phase", "") == "retreat" and self.in_basket():
            # released and resting in the basket: done once the finger tips are above the
            # basket walls (the TurtleBot may then drive off; the arm's servos keep the
            # last target, the next motion starts from there)
            tips = float(self.robot.grip_pose()[0][2]) - self.robot.pad_reach
            if tips >= self._aim[2] + BASKET_WALL + 0.01 or c.traj_done(sim):
                return Status.SUCCEEDED, f"{self.obj} in the basket"
        if self.phase == "carry":
            at = self.basket()
            moved = at is None or vec_norm(np.asarray(at) - self._aim) > BASKET_MOVE_LIMIT
            if moved and getattr(c, "phase", "") == "carry":
                self.phase = "back"
                self._place(sim, self.home, 0.05)
                self._why = "the TurtleBot left the table during the pass: tool put back"
                return None
        c.poll(sim)
        if not c.done:
            return None
        if self.phase == "grasp":
            if c.status is not Status.SUCCEEDED:
                return c.status, phase_reason("grasp", c.outcome)
            at = self.basket()
            if at is None:
                self.phase = "back"
                self._why = "the TurtleBot is no longer beside the table: tool put back"
                self._place(sim, self.home, 0.05)
            else:
                self._aim = np.asarray(at, dtype=np.float64)
                self.phase = "carry"
                self._place(sim, self._aim + (0.0, 0.0, self.rest_offset), 0.06, retreat=0.09)
            return self._check(sim)
        if self.phase == "carry":
            if c.status is Status.SUCCEEDED or self.in_basket():
                return Status.SUCCEEDED, f"{self.obj} in the basket: {c.reason}"
            return c.status, phase_reason("place", c.outcome)
        if c.outcome.fault:
            return Status.FAILED, c.reason
        return Status.FAILED, f"{self._why} ({c.reason})"

    def _command(self, sim: Simulation) -> None:
        self.current._command(sim)


__all__ = ["Hold", "PassTool", "SearchTool"]
