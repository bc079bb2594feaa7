"""The Warehouse human: a kinematic worker that takes tools from TurtleBot baskets.

Progress (as :mod:`macmujoco.domains.warehouse.abstract`): 4 steps of 18 ticks; step ``k + 1``
needs tool ``k`` (order 0, 1, 2). Each tick the time in the step grows by one; the human
advances once the step's 18 ticks are up and the tool for the next step has been
received (``received > step``); at most one tool ahead (tool ``k`` is only taken while
on step ``k``).

Every control period the hand's planned point moves at most ``HAND_SPEED`` m/s
(``DESCEND_SPEED`` for the last centimetres) towards the phase's goal; the phases follow
the planned point. How the hand follows it (:data:`~macmujoco.domains.warehouse.scene.
HUMAN_HANDS`, the scene's ``human_hand``):

* ``"mocap"`` (default): the hand is a mocap body set to the planned point once per
  control period (a jump of up to 12 cm, which whips a welded tool round);
* ``"servo"``: the hand is a body on three slide joints whose velocity servos are
  commanded the velocity that brings it to the planned point by the period's end, so it
  (and a tool welded to it) moves smoothly; the planned point is acceleration-limited
  (``HAND_ACCEL``), a tool is carried at :data:`CARRY_HEIGHT` to above its bench slot
  and lowered there (phase ``lower``) until it touches the bench, then let go.

Taking a tool:

1. ``reach``: a TurtleBot stands (speed < 0.05 m/s) in its workshop slot with the needed
   tool resting in its basket: the hand moves above the tool's grasp point;
2. ``descend``: it lowers until its sphere *touches* the tool (a MuJoCo contact between
   the hand geom and a tool geom; the hand's contacts are inactive, ``margin == gap``,
   so they exert no force); then the weld ``grip_<tool>`` (hand -> tool) is switched on
   with the tool's current pose relative to the hand: a contact-gated weld, the tool is
   never teleported, the solver pulls it along. This is the moment the tool counts as
   **received** (+100);
3. ``lift``, ``carry``: lift the tool to :data:`CARRY_HEIGHT`, move above the bench slot
   of that tool (mocap: straight down to 6 cm above the bench on the way); servo only:
   ``lower`` at ``DESCEND_SPEED`` until the tool touches the bench top (or the hand is
   6 cm above it);
4. release: the weld is switched off once the tool is slow (it rests, or drops the last
   centimetre, on the bench); the hand returns to rest (phase ``return``).

If the TurtleBot drives off before the touch, the hand gives up and returns; from the
touch until the tool is lifted out of the basket the TurtleBot stands still (its
RouteDrive holds while :meth:`Human.lifting_from` is true), as the welded tool would
otherwise be dragged through the basket walls (a physics blow-up).
Units: metres, seconds, ticks.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from macmujoco.domains.warehouse.scene import (
    BENCH,
    BENCH_SLOTS,
    HAND_REST,
    HUMAN_XY,
    SHOULDER,
    TOOL_PREFIXES,
)
from macmujoco.sim.geometry import vec_norm
from macmujoco.sim.robots import in_subtree

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

HUMAN_STEPS = 4
HUMAN_STEP_TICKS = 18
N_TOOLS = 3
#: hand speeds (m/s): free motion and the final approach to a tool.
HAND_SPEED = 1.2
DESCEND_SPEED = 0.25
#: the hand's largest acceleration (m/s^2; the speed limit is reached within one control
#: period, and it slows down in time to stop at its goal), and the distance (m) from
#: the goal at which the planned point is there. 12 keeps the scripted episodes' reward
#: ticks as they were with the former mocap hand.
HAND_ACCEL = 12.0
ARRIVED = 1e-3
#: height (m) above a tool's grasp point from which the hand descends.
HOVER = 0.08
#: height (m) of the hand while it carries a tool to the bench (0.15 m above its top).
CARRY_HEIGHT = BENCH[4] + 0.15


class Human:
    """The human's progress and hand (see the module docstring).

    ``sim``: the warehouse Simulation; ``offers(k)`` (set by the env): a callable
    returning ``(turtlebot index, tool k's body position)`` when a TurtleBot stands in
    its workshop slot with tool ``k`` in its basket, else None.
    """

    def __init__(self, sim: Simulation) -> None:
        m, idx = sim.model, sim.index
        self.sim = sim
        hand = idx.id("body", "human_hand")
        self._hand_body = hand
        self._hand_mocap = int(m.body_mocapid[hand])
        #: the servo hand (else mocap): its slide joints' qpos address and its servos
        self.servo = self._hand_mocap < 0
        if self.servo:
            self._hand_qpos = int(m.jnt_qposadr[idx.id("joint", "human_hand_x")])
            self._hand_act = [idx.id("actuator", f"human_hand_v{a}") for a in "xyz"]
        self._hand_origin = np.array(m.body_pos[hand], dtype=np.float64)
        self._fore_mocap = int(m.body_mocapid[idx.id("body", "human_forearm")])
        self._hand_geom = idx.id("geom", "human_hand")
        self._bench_geom = idx.id("geom", "bench/top")
        self._tool_body = [idx.id("body", f"{p}/") for p in TOOL_PREFIXES]
        #: the welded bodies: each tool's own body inside its attachment frame
        self._grip_body = [idx.id("body", f"{p}/tool") for p in TOOL_PREFIXES]
        self._tool_geoms = []
        for b in self._tool_body:
            self._tool_geoms.append(frozenset(
                g for g in range(m.ngeom) if in_subtree(m, int(m.geom_bodyid[g]), b)))
        self._weld = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"grip_{p}")
                      for p in TOOL_PREFIXES]
        hx, hy = HUMAN_XY
        self.rest = np.array([hx + HAND_REST[0], hy + HAND_REST[1], HAND_REST[2]])
        self.shoulder = np.array([hx + SHOULDER[0], hy + SHOULDER[1], SHOULDER[2]])
        self.offers = lambda k: None
        self.reset()

    def reset(self) -> None:
        """Step 0, nothing received, hand at rest (call after ``sim.reset``)."""
        self.step = 0
        self.time = 0
        self.received = 0
        self.phase = "idle"
        self.tool = -1
        self.from_turtlebot = -1
        self.events: list[tuple[int, int]] = []  # (tool, turtlebot) received this tick
        #: the planned point of the hand (m): moved by the phases (the mocap hand's pose
        #: itself), and its velocity (m/s; servo hand)
        d = self.sim.data
        self._plan = self.rest.copy()
        self._plan_v = np.zeros(3)
        if self.servo:
            d.ctrl[self._hand_act] = 0.0
        else:
            d.mocap_pos[self._hand_mocap] = self.rest
        for w in self._weld:
            d.eq_active[w] = 0
        #: the hand position (bytes) the forearm was last pointed at (None: place it)
        self._forearm_for: bytes | None = None
        self._place_forearm()

    # --------------------------------------------------------------- per tick
    def lifting_from(self, i: int) -> bool:
        """Whether the hand, holding a tool it has just taken from TurtleBot ``i``'s
        basket, is still lifting it out (``lift`` phase): that robot must not drive off."""
        return self.phase == "lift" and self.from_turtlebot == i

    def tick(self) -> bool:
        """End of a decision tick: the clock and the step rule; True once all tools
        have been received (the task is solved)."""
        self.time += 1
        while (self.time >= HUMAN_STEP_TICKS and self.received > self.step
               and self.step < HUMAN_STEPS - 1):
            self.step += 1
            self.time = 0
        return self.received >= N_TOOLS

    @property
    def wants(self) -> int:
        """The tool the human takes next (-1 when it takes none now): tool k on step k."""
        if self.received == self.step and self.received < N_TOOLS:
            return self.received
        return -1

    def progress(self) -> tuple[int, float]:
        """(steps done, fraction of the current step's 18 ticks elapsed) for the
        progress bar."""
        return self.step, min(1.0, self.time / HUMAN_STEP_TICKS)

    # ------------------------------------------------------ per control period
    def control(self, sim: Simulation) -> None:
        """One control period of the hand (a Simulation control hook)."""
        d = sim.data
        pos = self._plan if self.servo else d.mocap_pos[self._hand_mocap]
        self._phase_step(sim, d, pos)
        if self.servo:  # the velocity that brings the hand to the plan by the period's end
            d.ctrl[self._hand_act] = (pos - self.hand_position()) / sim.control_period
        self._place_forearm()

    def hand_position(self) -> np.ndarray:
        """Where the hand is (m, world frame): the mocap pose, or the servo hand's rest
        point plus its slide joints."""
        if not self.servo:
            return self.sim.data.mocap_pos[self._hand_mocap].copy()
        q = self._hand_qpos
        return self._hand_origin + self.sim.data.qpos[q:q + 3]

    def _phase_step(self, sim: Simulation, d: mujoco.MjData, pos: np.ndarray) -> None:
        """Advance the phase and move the planned point ``pos`` (in place)."""
        if self.phase == "idle":
            k = self.wants
            offer = self.offers(k) if k >= 0 else None
            if offer is None:
                return  # the hand rests where it is
            self.phase, self.tool, self.from_turtlebot = "reach", k, offer[0]
        if self.phase in ("reach", "descend"):
            offer = self.offers(self.tool)
            if offer is None:  # the TurtleBot left (or the tool moved): give up
                self.phase, self.tool, self.from_turtlebot = "return", -1, -1
            else:
                grasp = np.asarray(offer[1], dtype=np.float64)
                if self.phase == "reach":
                    above = grasp + (0.0, 0.0, HOVER)
                    if self._move(pos, above, HAND_SPEED, sim.control_period):
                        self.phase = "descend"
                else:
                    if self._touching(d, self.tool):
                        self._grip(d, self.tool)
                        self.received += 1
                        self.events.append((self.tool, self.from_turtlebot))
                        self.phase = "lift"
                    else:
                        self._move(pos, grasp, DESCEND_SPEED, sim.control_period)
        elif self.phase == "lift":
            up = np.array([pos[0], pos[1], CARRY_HEIGHT])
            if self._move(pos, up, HAND_SPEED, sim.control_period):
                self.phase = "carry"
        elif self.phase == "carry" and not self.servo:
            bx, by = BENCH_SLOTS[self.tool]
            there = self._move(pos, np.array([bx, by, BENCH[4] + 0.06]), HAND_SPEED,
                               sim.control_period)
            if there:
                self._let_go_when_slow(d)
        elif self.phase == "carry":
            bx, by = BENCH_SLOTS[self.tool]
            if self._move(pos, np.array([bx, by, CARRY_HEIGHT]), HAND_SPEED,
                          sim.control_period):
                self.phase = "lower"
        elif self.phase == "lower":
            bx, by = BENCH_SLOTS[self.tool]
            down = self._move(pos, np.array([bx, by, BENCH[4] + 0.06]), DESCEND_SPEED,
                              sim.control_period)
            # let go as soon as the tool rests on the bench (not pressed into it by the weld)
            if down or self._touching(d, self.tool, self._bench_geom):
                self._let_go_when_slow(d)
        elif self.phase == "return":
            if self._move(pos, self.rest, HAND_SPEED, sim.control_period):
                self.phase = "idle"

    def _let_go_when_slow(self, d: mujoco.MjData) -> None:
        """Switch the weld off once the held tool is slow (< 5 cm/s) and send the hand home:
        the weld is a stiff spring, so the tool is let catch up before it is let go."""
        if vec_norm(d.cvel[self._grip_body[self.tool]][3:]) < 0.05:
            d.eq_active[self._weld[self.tool]] = 0
            self.phase, self.tool, self.from_turtlebot = "return", -1, -1

    def _move(self, pos: np.ndarray, goal: np.ndarray, speed: float, dt: float) -> bool:
        """Move the planned point ``pos`` (in place) towards ``goal`` for ``dt`` s: at most
        ``speed`` m/s, its velocity changed by at most ``HAND_ACCEL * dt`` per period and
        slowed so that it can stop at the goal; True when there (at rest). The mocap
        hand moves at the constant ``speed`` (no acceleration limit)."""
        delta = goal - pos
        dist = vec_norm(delta)
        if not self.servo:
            step = speed * dt
            if dist <= step:
                pos[:] = goal
                return True
            pos += delta * (step / dist)
            return False
        v = self._plan_v
        if dist <= ARRIVED and vec_norm(v) <= HAND_ACCEL * dt:
            pos[:] = goal
            v[:] = 0.0
            return True
        # the speed from which steps of HAND_ACCEL * dt less per period stop within dist
        step = HAND_ACCEL * dt
        stoppable = step * (math.sqrt(2.0 * dist / (step * dt) + 0.25) - 0.5)
        want = delta * (min(speed, stoppable, dist / dt) / dist)
        dv = want - v
        n = vec_norm(dv)
        if n > HAND_ACCEL * dt:
            dv *= HAND_ACCEL * dt / n
        v += dv
        pos += v * dt
        return False

    def _touching(self, d: mujoco.MjData, k: int, geom: int | None = None) -> bool:
        """Whether tool ``k`` is in contact with ``geom`` (default: the hand's sphere)."""
        n = d.ncon
        if not n:
            return False
        hand, tool = self._hand_geom if geom is None else geom, self._tool_geoms[k]
        for a, b in d.contact.geom[:n].tolist():
            if (a == hand and b in tool) or (b == hand and a in tool):
                return True
        return False

    def _grip(self, d: mujoco.MjData, k: int) -> None:
        """Weld tool ``k`` to the hand at their current relative pose."""
        m = self.sim.model
        w = self._weld[k]
        tb = self._grip_body[k]
        if self.servo:
            hpos, hquat = self.hand_position(), d.xquat[self._hand_body]
        else:  # the mocap pose is what the next step uses; the tool's from the last step
            hpos, hquat = d.mocap_pos[self._hand_mocap], d.mocap_quat[self._hand_mocap]
        rel_pos = np.empty(3)
        rel_quat = np.empty(4)
        neg = np.empty(4)
        mujoco.mju_negQuat(neg, hquat)
        mujoco.mju_rotVecQuat(rel_pos, d.xpos[tb] - hpos, neg)
        mujoco.mju_mulQuat(rel_quat, neg, d.xquat[tb])
        m.eq_data[w, 0:3] = 0.0
        m.eq_data[w, 3:6] = rel_pos
        m.eq_data[w, 6:10] = rel_quat
        m.eq_data[w, 10] = 1.0
        d.eq_active[w] = 1

    def _place_forearm(self) -> None:
        """Point the forearm capsule from the shoulder to the hand (visual only). Its
        pose is a function of the hand position alone, so while the hand rests it is
        left as it is (every saved state has it pointing at that state's hand)."""
        d = self.sim.data
        hand = self.hand_position()
        key = hand.tobytes()
        if key == self._forearm_for:
            return
        self._forearm_for = key
        v = hand - self.shoulder
        length = vec_norm(v)
        # the capsule spans z in [-0.5, 0] of its body: turn the body's z axis from the
        # hand towards the shoulder and put its origin 0.5 m from the hand
        z = -v / max(length, 1e-9)
        quat = np.empty(4)
        mujoco.mju_quatZ2Vec(quat, z)
        d.mocap_pos[self._fore_mocap] = hand + 0.5 * z
        d.mocap_quat[self._fore_mocap] = quat


__all__ = ["HUMAN_STEPS", "HUMAN_STEP_TICKS", "N_TOOLS", "Human"]
