"""Arm macro-action controllers for the Fetch: reach, grasp, place, pick-and-place.

* :class:`ReachPose`: damped-least-squares IK to a Cartesian target for the grasp frame
  (position, optional orientation), then a joint trajectory within the
  arm's velocity/acceleration limits; SUCCEEDED when the measured grasp frame is
  within ``pos_tol`` m / ``rot_tol`` rad and the arm has settled; FAILED (with the
  residual error) when the IK cannot reach the target; TIMED_OUT when it does not
  settle within ``settle_time`` s after the trajectory ends.
* :class:`Grasp`: open, swing above the object and descend onto it (one motion), close
  until both finger pads press on the object with at least ``min_force`` N (from
  MuJoCo's contact forces), lift; SUCCEEDED only when the object rose with the gripper
  and sits still in the hand.
* :class:`Place`: carry a held object above a target position and lower it (one
  motion), open, retreat; SUCCEEDED when the object rests (low speed) within ``tol`` m
  of the target.
* :class:`PickPlace`: Grasp then Place in one controller (the Warehouse's Search_Tool);
  :class:`PassToBasket`: the same into a TurtleBot's basket (Pass_to_T).

The grasp is a pure friction grasp: rubber pads (condim 6, friction 1.2) squeezed with
the finger servos' force limit (15 N each); the scene needs elliptic friction cones
(``macmujoco.domains.warehouse.tool_table.add_tool_station`` sets them). No weld, no teleport. All
grasps are top down: the grasp frame's approach axis points down and its finger axis
is horizontal, perpendicular to the object's long axis (its body x axis).

IK runs only when a motion is planned (a few times per macro-action), on the chain's
scratch ``MjData``; following a trajectory costs one spline evaluation and one ``ctrl``
write per control period. Units: metres, radians, seconds, newtons.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from macmujoco.checks import check_positive
from macmujoco.controllers.base import Controller
from macmujoco.sim.fetch import Fetch, top_down_quat
from macmujoco.sim.geometry import vec_norm, wrap_angle
from macmujoco.sim.kinematics import (
    JointTrajectory,
    PathTrajectory,
    as_quat,
    as_vector,
    quat_from_matrix,
    rotation_error,
)
from macmujoco.status import Outcome, Status

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

#: arm joint speed (rad/s) below which the arm counts as settled.
SETTLED_SPEED = 0.05
#: width (m) commanded to open the gripper (pads' inner faces apart): tools are at
#: most 0.026 m wide where they are grasped, so this leaves ~17 mm each side.
OPEN_WIDTH = 0.06
#: rate (m/s) at which the commanded gripper width opens and closes: each finger moves
#: at ~0.15 m/s (the real gripper ~0.1 m/s) and meets the object gently.
CLOSE_SPEED = 0.3
#: spacing (m) of the IK waypoints along a transfer arc.
ARC_STEP = 0.08
#: how far (m) a held object may shift in the grasp frame before it counts as lost.
SLIP_LIMIT = 0.015


def _transit_height(z0: float, z1: float, z_top: float, s: float, ramp: float = 0.3) -> float:
    """Height (m) at path fraction ``s`` of a transfer from ``z0`` to ``z1`` that rises to
    ``z_top`` within the first ``ramp`` of the path and descends in the last ``ramp``
    (smoothstep ramps), so the middle of the swing is at ``z_top``."""

    def smooth(x: float) -> float:
        x = min(max(x, 0.0), 1.0)
        return x * x * (3.0 - 2.0 * x)

    return min(z0 + (z_top - z0) * smooth(s / ramp), z1 + (z_top - z1) * smooth((1.0 - s) / ramp))


def _check_fetch(robot: Any) -> Fetch:
    if not isinstance(robot, Fetch):
        raise ValueError(f"arm controllers need a Fetch handle, got {type(robot).__name__}")
    return robot


def phase_reason(phase: str, out: Outcome) -> str:
    """A sub-motion's reason as its parent reports it: ``"PHASE: reason"``, but a fault
    (``"lost grasp: ..."``, ``"tipped over ..."``) keeps its own reason first."""
    return out.reason if out.fault else f"{phase}: {out.reason}"


class GraspObject:
    """A free object in the simulation: its frame body (``prefix/``), geoms and grasp point.

    Privileged state, kept on purpose: its pose and speed are read from the simulator
    (``data.xpos``/``xmat``/``qvel``). They stand for the Fetch's perception (the head
    camera's object pose estimate while it scans, and the grasp's in-hand tracking by the
    finger encoders and pad contacts), which is not modelled; a camera model would add
    noise and misdetections the arm's 17 mm grasp margin was not designed for.

    ``prefix`` is the object's entity prefix (``"tool0"``); the grasp point is its site
    ``prefix/grasp`` when it has one, else the frame's origin.
    """

    def __init__(self, sim: Simulation, prefix: str) -> None:
        m, idx = sim.model, sim.index
        if not isinstance(prefix, str) or not idx.has("body", f"{prefix}/"):
            objs = sorted({n.split("/")[0] for n in idx.names("body") if "/" in n})
            raise KeyError(f"no object {prefix!r} in the scene; entities: {objs}")
        self.prefix = prefix
        self.body = idx.id("body", f"{prefix}/")
        j = int(m.body_jntadr[self.body])
        if j < 0 or int(m.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_FREE):
            raise ValueError(f"object {prefix!r} has no free joint: it cannot be picked up")
        self.qvel_adr = int(m.jnt_dofadr[j])
        bodies = {self.body}
        for b in range(m.nbody):
            p = b
            while p > 0:
                if p == self.body:
                    bodies.add(b)
                    break
                p = int(m.body_parentid[p])
        self.geoms = np.array([g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in bodies])
        self.mask = np.zeros(m.ngeom, bool)
        self.mask[self.geoms] = True
        #: the geoms that collide (visual-only ones may hang into the support surface)
        self.solid = np.array([g for g in self.geoms.tolist()
                               if m.geom_contype[g] or m.geom_conaffinity[g]], dtype=int)
        self.site = idx.id("site", f"{prefix}/grasp") if idx.has("site", f"{prefix}/grasp") else -1
        self.sim = sim

    def __copy__(self) -> GraspObject:
        return self

    def __deepcopy__(self, memo: dict) -> GraspObject:
        # an immutable view of the world (ids, masks, the simulation): controller
        # snapshots share it instead of copying the simulation
        return self

    def position(self) -> np.ndarray:
        """World position (m) of the object's origin."""
        return self.sim.data.xpos[self.body].copy()

    def grasp_point(self) -> np.ndarray:
        """World position (m) of the grasp point."""
        d = self.sim.data
        return (d.site_xpos[self.site] if self.site >= 0 else d.xpos[self.body]).copy()

    def yaw(self) -> float:
        """Heading (rad) of the object's x axis projected on the floor."""
        mat = self.sim.data.xmat[self.body]
        return math.atan2(mat[3], mat[0])

    def speed(self) -> tuple[float, float]:
        """(linear m/s, angular rad/s) speed of the object."""
        v = self.sim.data.qvel[self.qvel_adr:self.qvel_adr + 6]
        return vec_norm(v[:3]), vec_norm(v[3:])

    def bottom(self) -> float:
        """Lowest z (m) of the object's colliding geoms (their bounding boxes): what
        rests on the support surface (a tilted tool's visual-only parts may dip into it)."""
        m, d = self.sim.model, self.sim.data
        low = math.inf
        for g in (self.solid if self.solid.size else self.geoms).tolist():
            center, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
            mat = d.geom_xmat[g].reshape(3, 3)
            z = d.geom_xpos[g, 2] + mat[2] @ center - np.abs(mat[2]) @ half
            low = min(low, float(z))
        return low


class ArmController(Controller):
    """Base of the arm controllers: IK planning and trajectory following.

    Parameters: ``robot`` (a :class:`~macmujoco.sim.fetch.Fetch`), ``max_duration`` (s),
    ``speed_scale`` (fraction of the arm's velocity/acceleration limits, 0 < s <= 1).
    """

    def __init__(self, robot: Fetch, *, max_duration: float = 10.0,
                 speed_scale: float = 1.0) -> None:
        super().__init__(_check_fetch(robot), max_duration=max_duration)
        s = check_positive("speed_scale", speed_scale)
        if s > 1.0:
            raise ValueError(f"speed_scale={speed_scale!r} must be in (0, 1]")
        self.speed_scale = s
        self._traj: JointTrajectory | None = None
        self._grip_target: float | None = None  # commanded width the ramp moves to (m)
        self._grip_cmd = 0.0

    # -------------------------------------------------------------- planning
    def plan(self, sim: Simulation, pos: np.ndarray, quat: np.ndarray | None, *,
             q_from: np.ndarray | None = None, pos_tol: float = 0.004,
             rot_tol: float = 0.03, yaw_symmetric: bool = False,
             accept: tuple[float, float] | None = None) -> tuple[np.ndarray | None, str]:
        """IK for the grasp frame at ``pos`` / ``quat``; returns ``(q, "")`` or ``(None,
        reason)``. With ``yaw_symmetric`` the target turned by pi about the approach axis
        is tried too (a parallel gripper is symmetric) and the closer solution is kept.
        ``accept`` (m, rad): a solution that did not converge to ``pos_tol``/``rot_tol``
        is still taken when it is within these errors (at the workspace boundary)."""
        robot: Fetch = self.robot
        chain = robot.chain
        q0 = robot.arm_q() if q_from is None else q_from
        quats = [quat]
        if yaw_symmetric and quat is not None:
            flip = np.empty(4)
            mujoco.mju_mulQuat(flip, quat, np.array([0.0, 1.0, 0.0, 0.0]))  # pi about x
            quats.append(flip)
        best = None
        for qt in quats:
            res = chain.solve(sim.data.qpos, pos, qt, q_init=q0, pos_tol=pos_tol, rot_tol=rot_tol)
            if not res.success:
                from_rest = chain.solve(sim.data.qpos, pos, qt, q_init=chain.rest,
                                        pos_tol=pos_tol, rot_tol=rot_tol)
                if from_rest.success or from_rest.pos_error < res.pos_error:
                    res = from_rest
            cost = float(np.max(np.abs(res.q - q0) / chain.velocity_limits))
            key = (not res.success, cost if res.success else res.pos_error + res.rot_error)
            if best is None or key < best[0]:
                best = (key, res)
        res = best[1]
        ok = res.success or (accept is not None and res.pos_error <= accept[0]
                             and res.rot_error <= accept[1])
        if not ok:
            where = np.array2string(np.asarray(pos), precision=3)
            return None, (f"target {where} is out of reach: the closest IK solution is "
                          f"{res.pos_error:.3f} m / {res.rot_error:.3f} rad away")
        return res.q, ""

    def move_to(self, sim: Simulation, q_goal: np.ndarray, speed_scale: float | None = None,
                q_from: np.ndarray | None = None) -> JointTrajectory:
        """Start a trajectory from the current servo targets (or ``q_from``) to ``q_goal``."""
        robot: Fetch = self.robot
        start = robot.arm_command() if q_from is None else q_from
        self._traj = robot.chain.trajectory(start, q_goal, sim.data.time,
                                            speed_scale=speed_scale or self.speed_scale)
        return self._traj

    def plan_arc(self, sim: Simulation, end_pos: np.ndarray, end_yaw: float, *,
                 lift: float = 0.05, descend: float = 0.0
                 ) -> tuple[PathTrajectory | None, float, str]:
        """Plan a top-down transfer from the current servo targets to ``end_pos`` (m)
        with the grasp frame's heading ending at ``end_yaw`` or ``end_yaw + pi``
        (whichever is closer: the gripper is symmetric).

        The path swings to the point ``descend`` m above ``end_pos`` interpolating
        radius, bearing and height about the shoulder's vertical axis (so it goes
        around the robot, not past its body), rising early to ``lift`` m above the
        higher end and coming down only at the end (:func:`_transit_height`), then goes
        straight down to ``end_pos`` without stopping. IK is solved every few
        centimetres (each waypoint seeded by the previous one) and the joint waypoints
        are followed as one smooth :class:`PathTrajectory`. Returns ``(trajectory, end
        heading, "")`` or ``(None, nan, reason)``.
        """
        robot: Fetch = self.robot
        chain = robot.chain
        q = robot.arm_command()
        p0, _ = chain.forward(sim.data.qpos, q)
        mat0 = chain._scratch.site_xmat[chain.site_id]
        yaw0 = math.atan2(mat0[5], mat0[2])  # heading of the grasp frame's z axis
        dyaw = wrap_angle(end_yaw - yaw0)
        if abs(dyaw) > 0.5 * math.pi:
            dyaw = wrap_angle(dyaw + math.pi)
        end_pos = np.asarray(end_pos, dtype=np.float64)
        above = end_pos + (0.0, 0.0, descend)
        c = robot.shoulder_position()
        r0, r1 = math.hypot(p0[0] - c[0], p0[1] - c[1]), math.hypot(above[0] - c[0], above[1] - c[1])
        a0 = math.atan2(p0[1] - c[1], p0[0] - c[0])
        da = wrap_angle(math.atan2(above[1] - c[1], above[0] - c[0]) - a0)
        z_top = max(p0[2], above[2]) + lift
        arc = abs(da) * max(r0, r1) + abs(r1 - r0) + 2 * z_top - p0[2] - above[2]
        n = int(min(12, max(3, math.ceil(arc / ARC_STEP))))
        points = []
        for k in range(1, n + 1):
            sk = k / n
            r, ang = r0 + (r1 - r0) * sk, a0 + da * sk
            points.append((np.array([c[0] + r * math.cos(ang), c[1] + r * math.sin(ang),
                                     _transit_height(p0[2], above[2], z_top, sk)]),
                           yaw0 + dyaw * sk))
        m = int(math.ceil(descend / 0.03)) if descend > 0 else 0
        for k in range(1, m + 1):
            points.append((above - (0.0, 0.0, descend * k / m), yaw0 + dyaw))
        qs = [q]
        for i, (p, yaw) in enumerate(points):
            tight = i == len(points) - 1 or (m and i >= n - 1)
            res = chain.solve(sim.data.qpos, p, top_down_quat(yaw), q_init=q,
                              pos_tol=0.003 if tight else 0.01, rot_tol=0.03 if tight else 0.1)
            if not res.success:
                where = np.array2string(p, precision=3)
                return None, math.nan, (f"waypoint {where} of the path is out of reach: the "
                                        f"closest IK solution is {res.pos_error:.3f} m / "
                                        f"{res.rot_error:.3f} rad away")
            q = res.q
            qs.append(q)
        self._traj = PathTrajectory(np.array(qs), sim.data.time,
                                    chain.velocity_limits * self.speed_scale,
                                    chain.acceleration_limits * self.speed_scale)
        return self._traj, yaw0 + dyaw, ""

    def gripper_to(self, width: float, *, now: bool = False) -> None:
        """Move the gripper's commanded width (m) to ``width`` at :data:`CLOSE_SPEED`
        (one step per control period in :meth:`follow`), or at once with ``now``."""
        robot: Fetch = self.robot
        c = robot.sim.data.ctrl
        self._grip_cmd = float(c[robot.finger_act[0]] + c[robot.finger_act[1]])
        self._grip_target = float(width)
        if now:
            self._grip_cmd = self._grip_target
            robot.set_gripper(width)

    def follow(self, sim: Simulation) -> None:
        """Command the trajectory's value at the end of the coming control period and
        step the gripper's width ramp."""
        if self._traj is not None:
            q, qd = self._traj.sample(sim.data.time + sim.control_period)
            self.robot.command_arm(q, qd)
        if self._grip_target is not None and self._grip_cmd != self._grip_target:
            step = CLOSE_SPEED * sim.control_period
            d = self._grip_target - self._grip_cmd
            self._grip_cmd = self._grip_target if abs(d) <= step else self._grip_cmd + math.copysign(step, d)
            self.robot.set_gripper(self._grip_cmd)

    def traj_done(self, sim: Simulation) -> bool:
        return self._traj is None or sim.data.time >= self._traj.t1 - 1e-9

    def frame_error(self, pos: np.ndarray, quat: np.ndarray | None) -> tuple[float, float]:
        """(m, rad) between the measured grasp frame and ``pos`` / ``quat``."""
        p, mat = self.robot.grip_pose()
        e_pos = vec_norm(p - pos)
        if quat is None:
            return e_pos, 0.0
        return e_pos, vec_norm(rotation_error(quat, quat_from_matrix(mat)))

    def grasp_offset(self, obj: GraspObject) -> np.ndarray:
        """Position (m) of ``obj``'s origin in the grasp frame now."""
        p, mat = self.robot.grip_pose()
        return mat.T @ (obj.position() - p)

    def slipped(self, obj: GraspObject, offset: np.ndarray) -> float:
        """How far (m) ``obj`` has moved in the grasp frame since it was at ``offset``.

        Pad contacts between box faces flicker from one control period to the next, so
        a held object is tracked by where it sits in the hand rather than by contacts."""
        return vec_norm(self.grasp_offset(obj) - offset)

    def arm_speed(self) -> float:
        return float(np.max(np.abs(self.robot.arm_qd())))


class ReachPose(ArmController):
    """Move the grasp frame to ``position`` (world, m) and optionally ``quat`` (w, x, y, z).

    Tolerances ``pos_tol`` (m) and ``rot_tol`` (rad) apply to the measured pose;
    ``settle_time`` (s) is how long after the trajectory ends the arm may take to get
    there before TIMED_OUT.
    """

    name = "reach_pose"
    summary = "move the Fetch's grasp frame to a position, optionally pointing down at a yaw"
    goal_help = ("X,Y,Z[,YAW_DEG]: grasp-frame position (m); with a yaw (degrees), "
                 "pointing straight down")

    def __init__(self, robot: Fetch, position: Sequence[float], quat: Sequence[float] | None = None,
                 *, pos_tol: float = 0.01, rot_tol: float = 0.05, settle_time: float = 1.0,
                 max_duration: float = 10.0, speed_scale: float = 1.0) -> None:
        super().__init__(robot, max_duration=max_duration, speed_scale=speed_scale)
        self.target_pos = as_vector(position, 3, "position")
        self.target_quat = None if quat is None else as_quat(quat, "quat")
        self.pos_tol = check_positive("pos_tol", pos_tol, unit="m")
        self.rot_tol = check_positive("rot_tol", rot_tol, unit="rad")
        self.settle_time = check_positive("settle_time", settle_time, unit="s")
        self._fail = ""

    def _begin(self, sim: Simulation) -> None:
        q, self._fail = self.plan(sim, self.target_pos, self.target_quat,
                                  pos_tol=0.4 * self.pos_tol, rot_tol=0.4 * self.rot_tol,
                                  accept=(0.8 * self.pos_tol, 0.8 * self.rot_tol))
        self._traj = None
        if q is not None:
            self.move_to(sim, q)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self._fail:
            return Status.FAILED, self._fail
        if not self.traj_done(sim):
            return None
        e_pos, e_rot = self.frame_error(self.target_pos, self.target_quat)
        if e_pos <= self.pos_tol and e_rot <= self.rot_tol and self.arm_speed() < SETTLED_SPEED:
            return Status.SUCCEEDED, f"reached the target within {e_pos:.4f} m / {e_rot:.4f} rad"
        if sim.data.time >= self._traj.t1 + self.settle_time:
            return Status.TIMED_OUT, (f"did not settle within {self.settle_time:g} s after the "
                                      f"trajectory: error {e_pos:.4f} m / {e_rot:.4f} rad")
        return None

    def _command(self, sim: Simulation) -> None:
        self.follow(sim)

    @classmethod
    def from_goal(cls, robot: Fetch, goal: Sequence[float] | None, **options: Any) -> ReachPose:
        if goal is None:
            p, _ = robot.grip_pose()
            goal = (p[0], p[1], p[2] + 0.1)
        goal = list(goal)
        if len(goal) not in (3, 4):
            raise ValueError(f"goal={goal!r} must be x y z or x y z yaw_deg")
        quat = top_down_quat(math.radians(float(goal[3]))) if len(goal) == 4 else None
        return cls(robot, goal[:3], quat, **options)


class Grasp(ArmController):
    """Pick up object ``obj`` (entity prefix, e.g. ``"tool0"``) from above.

    Phases: open and swing to ``approach_height`` m above the grasp point, then straight
    down (one motion) until the pad tips are ``clearance`` m above the object's lowest
    point; close (the commanded width ramps down at :data:`CLOSE_SPEED`) until both pads
    press with ``min_force`` N, then squeeze with the full finger force; lift by
    ``lift_height`` m. SUCCEEDED when the object has risen by at least half the lift
    height without shifting more than :data:`SLIP_LIMIT` in the hand. FAILED (with the
    reason) when the grasp pose is out of reach, the hand is blocked on the way down
    (not there ``settle_time`` s after the motion), the fingers close on nothing, the pads
    cannot get a grip within ``close_time`` s, or the object does not rise.
    """

    name = "grasp"
    summary = "pick the scene's tool up from above and lift it"
    goal_help = "(none): grasps the scene's tool"

    def __init__(self, robot: Fetch, obj: str, *, approach_height: float = 0.05,
                 lift_height: float = 0.04, clearance: float = 0.006, min_force: float = 5.0,
                 close_time: float = 1.0, settle_time: float = 0.5, max_duration: float = 8.0,
                 speed_scale: float = 1.0) -> None:
        super().__init__(robot, max_duration=max_duration, speed_scale=speed_scale)
        if not isinstance(obj, str) or not obj:
            raise ValueError(f"obj={obj!r} must be an object's entity prefix such as 'tool0'")
        self.obj_name = obj
        self.approach_height = check_positive("approach_height", approach_height, unit="m")
        self.lift_height = check_positive("lift_height", lift_height, unit="m")
        self.clearance = check_positive("clearance", clearance, unit="m")
        self.min_force = check_positive("min_force", min_force, unit="N")
        self.close_time = check_positive("close_time", close_time, unit="s")
        self.settle_time = check_positive("settle_time", settle_time, unit="s")
        self.phase = "idle"
        self._fail = ""

    def _begin(self, sim: Simulation) -> None:
        robot: Fetch = self.robot
        self.obj = GraspObject(sim, self.obj_name)
        self._fail = ""
        self.z0 = float(self.obj.position()[2])
        g = self.obj.grasp_point()
        grip_z = max(g[2], self.obj.bottom() + robot.pad_reach + self.clearance)
        self.grasp_pos = np.array([g[0], g[1], grip_z])
        self.quat = top_down_quat(self.obj.yaw())
        traj, yaw, why = self.plan_arc(sim, self.grasp_pos, self.obj.yaw(),
                                       descend=self.approach_height)
        if traj is None:
            self._fail = f"approach: {why}"
            return
        self.quat = top_down_quat(yaw)
        self.gripper_to(OPEN_WIDTH)
        self.phase = "approach"

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self._fail:
            return Status.FAILED, self._fail
        robot: Fetch = self.robot
        t = sim.data.time
        if self.phase == "approach":
            if self.traj_done(sim):
                err = self.frame_error(self.grasp_pos, None)[0]
                if err < 0.006 and self.arm_speed() < 0.15:
                    self.gripper_to(0.0)
                    self.phase, self._t_close = "close", t
                elif t > self._traj.t1 + self.settle_time:
                    return Status.FAILED, (f"blocked on the way down: the grasp frame stopped "
                                           f"{err:.3f} m from the grasp pose (a finger on the "
                                           f"object or the table?)")
        elif self.phase == "close":
            fl, fr = robot.pad_contacts(self.obj.mask)
            if fl >= self.min_force and fr >= self.min_force:
                # both pads touch: squeeze with the full finger force from now on
                self.gripper_to(0.0, now=True)
                self._offset = self.grasp_offset(self.obj)
                p, _ = robot.grip_pose()
                q_lift, why = self.plan(sim, p + (0.0, 0.0, self.lift_height), self.quat)
                if q_lift is None:
                    return Status.FAILED, f"lift pose: {why}"
                self.move_to(sim, q_lift)
                self.phase = "lift"
            elif robot.gripper_width() < 0.004:
                return Status.FAILED, "the fingers closed without touching the object"
            elif t - self._t_close > self.close_time:
                return Status.FAILED, (f"no grip within {self.close_time:g} s: pad forces "
                                       f"{fl:.1f} N / {fr:.1f} N, need {self.min_force:g} N each")
        elif self.phase == "lift":
            slip = self.slipped(self.obj, self._offset)
            if slip > SLIP_LIMIT:
                return Status.FAILED, (f"lost grasp: {self.obj_name} slipped {slip:.3f} m in "
                                       "the gripper while lifting")
            if self.traj_done(sim) and (self.arm_speed() < 0.3
                                        or t > self._traj.t1 + self.settle_time):
                rise = float(self.obj.position()[2]) - self.z0
                if rise >= 0.5 * self.lift_height:  # (and it did not slip: checked above)
                    return Status.SUCCEEDED, f"holding {self.obj_name}, lifted {rise:.3f} m"
                return Status.FAILED, f"{self.obj_name} rose only {rise:.3f} m with the gripper"
        return None

    def _command(self, sim: Simulation) -> None:
        self.follow(sim)

    @classmethod
    def from_goal(cls, robot: Fetch, goal: Sequence[float] | None, **options: Any) -> Grasp:
        if goal:
            raise ValueError(f"goal={list(goal)!r}: grasp takes no goal numbers (obj= names the object)")
        return cls(robot, options.pop("obj", "tool0"), **options)


class Place(ArmController):
    """Put the held object ``obj`` down so that its origin rests at ``target`` (world, m).

    Carries it to ``approach_height`` m above the spot and lowers it (one motion) until
    its origin is ``drop_height`` m above where it will rest, opens, retreats up by
    ``retreat`` m.
    ``yaw`` (rad) sets the object's final heading (default: keep the current one). If
    the hand stops short of the release pose (the object rests on something), it opens
    anyway ``settle_time`` s after the motion.
    SUCCEEDED when the object rests (speed below 0.02 m/s and 0.2 rad/s) within ``tol``
    m of ``target`` (horizontal distance) after release; FAILED when it is not held at
    the start, is dropped on the way, rests elsewhere, or the spot is out of reach.
    """

    name = "place"
    summary = "carry the held tool to a spot and set it down there"
    goal_help = "X,Y,Z: where the object's origin should rest (m)"

    def __init__(self, robot: Fetch, obj: str, target: Sequence[float], *,
                 yaw: float | None = None, tol: float = 0.03, approach_height: float = 0.05,
                 drop_height: float = 0.01, retreat: float = 0.05, settle_time: float = 0.3,
                 max_duration: float = 8.0, speed_scale: float = 1.0) -> None:
        super().__init__(robot, max_duration=max_duration, speed_scale=speed_scale)
        if not isinstance(obj, str) or not obj:
            raise ValueError(f"obj={obj!r} must be an object's entity prefix such as 'tool0'")
        self.obj_name = obj
        self.target = as_vector(target, 3, "target")
        if yaw is not None and (isinstance(yaw, bool) or not isinstance(yaw, (int, float))
                                or not math.isfinite(yaw)):
            raise ValueError(f"yaw={yaw!r} must be a finite angle (rad) or None")
        self.target_yaw = None if yaw is None else float(yaw)
        self.tol = check_positive("tol", tol, unit="m")
        self.approach_height = check_positive("approach_height", approach_height, unit="m")
        self.drop_height = check_positive("drop_height", drop_height, unit="m")
        self.retreat = check_positive("retreat", retreat, unit="m")
        self.settle_time = check_positive("settle_time", settle_time, unit="s")
        self.phase = "idle"
        self._fail = ""

    def _holding(self) -> bool:
        """The object sits between the closed fingers: the grasp point is within 4 cm of
        the grasp frame and the fingers are closed on something (neither open nor
        shut). Geometry rather than contacts: pad contacts on flat faces can flicker."""
        p, _ = self.robot.grip_pose()
        near = vec_norm(self.obj.grasp_point() - p) < 0.04
        return near and 0.004 < self.robot.gripper_width() < OPEN_WIDTH - 0.01

    def _begin(self, sim: Simulation) -> None:
        robot: Fetch = self.robot
        self.obj = GraspObject(sim, self.obj_name)
        self._fail = ""
        if not self._holding():
            self._fail = f"not holding {self.obj_name}: it must sit between the closed fingers"
            return
        p_grip, r_grip = robot.grip_pose()
        p_obj = self.obj.position()
        # the object's origin in the grasp frame (kept while carried)
        offset = r_grip.T @ (p_obj - p_grip)
        self._offset = offset
        grip_yaw = math.atan2(r_grip[1, 2], r_grip[0, 2])  # heading of the grasp frame's z
        if self.target_yaw is not None:
            grip_yaw += self.target_yaw - self.obj.yaw()
        # the release pose for a heading: the object's origin drop_height above the target
        mat = np.empty(9)

        def release_for(yaw: float) -> np.ndarray:
            mujoco.mju_quat2Mat(mat, top_down_quat(yaw))
            return self.target - mat.reshape(3, 3) @ offset + (0.0, 0.0, self.drop_height)

        guess = release_for(grip_yaw)
        traj, yaw, why = self.plan_arc(sim, guess, grip_yaw, descend=self.approach_height)
        if traj is None:
            self._fail = f"carry: {why}"
            return
        self.release_pos = release_for(yaw)
        if vec_norm(self.release_pos - guess) > 1e-6:  # heading flipped by pi
            traj, yaw, why = self.plan_arc(sim, self.release_pos, yaw, descend=self.approach_height)
            if traj is None:
                self._fail = f"carry: {why}"
                return
        self.quat = top_down_quat(yaw)
        self.retreat_pos = self.release_pos + (0.0, 0.0, self.retreat)
        q_retreat, why = self.plan(sim, self.retreat_pos, self.quat, q_from=traj.q1)
        if q_retreat is None:
            self._fail = f"retreat pose: {why}"
            return
        self.q_retreat = q_retreat
        self.phase = "carry"

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        if self._fail:
            return Status.FAILED, self._fail
        robot: Fetch = self.robot
        t = sim.data.time
        if self.phase == "carry":
            slip = self.slipped(self.obj, self._offset)
            if slip > SLIP_LIMIT:
                return Status.FAILED, (f"lost grasp: dropped {self.obj_name} while carrying "
                                       f"it (it moved {slip:.3f} m in the gripper)")
            # release at the pose, or where the object came to a stop just short of it
            # (e.g. on a basket wall): the resting check below decides the outcome
            if self.traj_done(sim) and (self.frame_error(self.release_pos, None)[0] < 0.01
                                        or t > self._traj.t1 + self.settle_time):
                self.gripper_to(OPEN_WIDTH)
                self.phase, self._t_release = "release", t
        elif self.phase == "release":
            fl, fr = robot.pad_contacts(self.obj.mask)
            opened = fl <= 0.0 and fr <= 0.0 and robot.gripper_width() > 0.035
            if opened or t > self._t_release + 0.5:
                self.move_to(sim, self.q_retreat)
                self.phase = "retreat"
        elif self.phase == "retreat":
            if self.traj_done(sim):
                v, w = self.obj.speed()
                p = self.obj.position()
                err = float(math.hypot(p[0] - self.target[0], p[1] - self.target[1]))
                if v < 0.02 and w < 0.2:
                    if err <= self.tol:
                        return Status.SUCCEEDED, f"{self.obj_name} rests {err:.3f} m from the target"
                    return Status.FAILED, (f"{self.obj_name} came to rest {err:.3f} m from the "
                                           f"target (tolerance {self.tol:g} m)")
                if t > self._traj.t1 + 1.0:
                    return Status.FAILED, (f"{self.obj_name} is still moving ({v:.2f} m/s) 1 s "
                                           f"after the release, {err:.3f} m from the target")
        return None

    def _command(self, sim: Simulation) -> None:
        self.follow(sim)

    @classmethod
    def from_goal(cls, robot: Fetch, goal: Sequence[float] | None, **options: Any) -> Place:
        if goal is None or len(list(goal)) != 3:
            raise ValueError(f"goal={goal!r}: place needs x y z (m) of the resting position")
        return cls(robot, options.pop("obj", "tool0"), list(goal), **options)


class PickPlace(ArmController):
    """:class:`Grasp` object ``obj`` then :class:`Place` it at ``target`` (world, m).

    Ends with the status and reason of the failing phase, or SUCCEEDED when the place
    succeeds. ``approach_height`` (m): how far above the target the object is lowered
    from; ``grasp_options`` / ``place_options`` go to the two phases.
    """

    name = "pick_place"
    summary = "grasp the scene's tool, then place it at a spot"
    goal_help = "X,Y,Z: where the tool's origin should rest (m)"

    #: default height (m) above the target from which the object is lowered.
    place_approach = 0.05

    def __init__(self, robot: Fetch, obj: str, target: Sequence[float], *,
                 yaw: float | None = None, tol: float = 0.03, approach_height: float | None = None,
                 max_duration: float = 12.0, speed_scale: float = 1.0,
                 grasp_options: dict | None = None, place_options: dict | None = None) -> None:
        super().__init__(robot, max_duration=max_duration, speed_scale=speed_scale)
        self.grasp = Grasp(robot, obj, speed_scale=speed_scale, max_duration=max_duration,
                           **(grasp_options or {}))
        place_kw = {"approach_height": approach_height or self.place_approach,
                    **(place_options or {})}
        self.place = Place(robot, obj, target, yaw=yaw, tol=tol, speed_scale=speed_scale,
                           max_duration=max_duration, **place_kw)
        self.current: ArmController = self.grasp
        #: simulated time (s) the grasp took (nan until it succeeded).
        self.grasp_duration = math.nan

    def _begin(self, sim: Simulation) -> None:
        self.current = self.grasp
        self.grasp.start(sim)

    def _check(self, sim: Simulation) -> tuple[Status, str] | None:
        c = self.current
        c.poll(sim)
        if not c.done:
            return None
        if c is self.grasp:
            if c.status is not Status.SUCCEEDED:
                return c.status, phase_reason("grasp", c.outcome)
            self.grasp_duration = c.elapsed
            self.current = self.place
            self.place.start(sim)
            return self._check(sim)
        return c.status, phase_reason("place", c.outcome) if c.status is not Status.SUCCEEDED \
            else c.reason

    def _command(self, sim: Simulation) -> None:
        self.current._command(sim)

    def get_state(self) -> dict[str, Any]:
        own = {k: v for k, v in self.__dict__.items()
               if k not in ("robot", "sim", "predicate", "grasp", "place", "current")}
        state = copy.deepcopy(own)
        state["grasp"] = self.grasp.get_state()
        state["place"] = self.place.get_state()
        state["current"] = "grasp" if self.current is self.grasp else "place"
        return state

    def set_state(self, state: dict[str, Any]) -> None:
        state = dict(state)
        self.grasp.set_state(state.pop("grasp"))
        self.place.set_state(state.pop("place"))
        self.current = self.grasp if state.pop("current") == "grasp" else self.place
        super().set_state(state)

    @classmethod
    def from_goal(cls, robot: Fetch, goal: Sequence[float] | None, **options: Any) -> PickPlace:
        if goal is None or len(list(goal)) != 3:
            raise ValueError(f"goal={goal!r}: pick_place needs x y z (m) of the resting position")
        return cls(robot, options.pop("obj", "tool0"), list(goal), **options)


class PassToBasket(PickPlace):
    """:class:`PickPlace` into a TurtleBot's basket: ``target`` is where the object's origin
    should rest (the basket's floor centre plus the object's half height, m). The object
    is lowered from 0.06 m above the target, clearing the 0.05 m basket walls."""

    name = "pass_to_basket"
    summary = "grasp the scene's tool and place it in a TurtleBot's basket"
    goal_help = "X,Y,Z: where the tool's origin should rest in the basket (m)"
    place_approach = 0.06
