"""The Fetch-class mobile manipulator's robot handle (``assets/robots/fetch.xml``).

Like every robot entity it owns its MJCF (:attr:`Fetch.asset`) and its handles:
``builder.add_robot("fetch", pose, kind=Fetch)`` (or ``kind="fetch"``, the composer's
name for it) attaches one, and ``sim.robot("fetch")`` is its handle.

The handle caches addresses once (arm joints, fingers, actuators, finger-pad geoms) so
commands and state reads on the control hot path are a few array operations. Arm
commands go to position servos with a velocity feed-forward: ``ctrl = q_ref +
(kv / kp) * qd_ref`` turns each servo ``kp (ctrl - q) - kv qd`` into the tracking law
``kp (q_ref - q) + kv (qd_ref - qd)``, so a moving reference is followed without the
lag a pure position servo would have.

The servos have a 0.05 s command filter (``data.act``), whose lag the feed-forward
also covers.

Reset: :meth:`Simulation.reset` restores the state and then zeroes ``data.ctrl``. The
handle makes that safe: the arm and torso servos are re-biased (``biasprm[0] = kp *
home``) so that their ``ctrl`` is an offset from the home pose (:data:`ARM_HOME`,
:data:`TORSO_HOME`), and a zero command holds the home pose the Simulation starts in
(wheels stop, head straight, gripper closed). After restoring any other pose call
:meth:`Fetch.hold` (:func:`reset_with_fetch` does both). Use the handle's methods to
command the Fetch; they convert to and from these offsets.

Units: metres, radians, seconds, newtons.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from macmujoco.sim.geometry import wrap_angle
from macmujoco.sim.kinematics import ArmChain, as_vector
from macmujoco.sim.robots import RobotHandle

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "upperarm_roll", "elbow_flex",
              "forearm_roll", "wrist_flex", "wrist_roll")
#: joint speed limits of the Fetch arm (rad/s, URDF values), base to wrist.
ARM_VELOCITY_LIMITS = (1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268)
#: acceleration limits used for trajectories (rad/s^2): brisk but within the effort
#: limits for the arm's inertia.
ARM_ACCELERATION_LIMITS = (6.0, 6.0, 8.0, 8.0, 10.0, 10.0, 12.0)
#: posture the IK's redundancy is pulled towards (rad): elbow up, wrist bent down.
ARM_REST = (0.0, -0.9, 0.0, 1.4, 0.0, 1.1, 0.0)
#: the start pose (rad): with the torso at TORSO_HOME the gripper points straight down
#: 0.6 m in front of the base centre at 0.75 m height, clear of a 0.55 m table.
ARM_HOME = (0.0, -1.109, 0.0, 1.53, 0.0, 1.15, 0.0)
#: torso lift used for table work (m): the table and a TurtleBot basket beside the
#: base are both inside the top-down reach at this height.
TORSO_HOME = 0.1
#: full opening per finger (m); the pads' inner faces are ``2 * q`` apart.
FINGER_MAX = 0.05


class Fetch(RobotHandle):
    """A Fetch: differential base (parked), torso lift, 7-DoF arm, gripper, pan-tilt head.

    State: :meth:`arm_q`, :meth:`arm_qd`, :meth:`grip_pose`, :meth:`finger_q`,
    :meth:`gripper_width`, :meth:`pad_contacts`. Commands: :meth:`command_arm`,
    :meth:`set_gripper`, :meth:`set_torso`, :meth:`set_head`, :meth:`set_wheel_speeds`,
    :meth:`stop` (wheels only: the arm keeps holding its last target), :meth:`hold`.
    Base: parked by default (a weld "parking brake" holds it; :meth:`park`,
    :meth:`unpark`, :attr:`parked`); :meth:`set_pose` moves it and the brake's anchor.
    A Fetch attached with ``free=False`` (:attr:`fixed`, e.g. the Warehouse's) has its
    base bolted to the world instead and no brake: always parked, never driving.
    IK and trajectories: :attr:`chain` (an :class:`ArmChain` on a scratch ``MjData``).
    """

    kind = "fetch"
    asset = "robots/fetch.xml"
    wheel_radius = 0.0613
    wheel_separation = 0.37476
    body_radius = 0.28

    def __init__(self, sim: Simulation, prefix: str) -> None:
        super().__init__(sim, prefix)
        m, idx = sim.model, sim.index
        p = prefix
        joints = [f"{p}/{j}_joint" for j in ARM_JOINTS]
        self.chain = ArmChain(m, joints, f"{p}/grip", velocity_limits=ARM_VELOCITY_LIMITS,
                              acceleration_limits=ARM_ACCELERATION_LIMITS, rest=ARM_REST)
        self.arm_qpos_adr = self.chain.qpos_adr
        self.arm_dof_adr = self.chain.dof_adr
        self.arm_act = np.array([idx.id("actuator", f"{p}/{j}") for j in ARM_JOINTS])
        kp = m.actuator_gainprm[self.arm_act, 0]
        kv = -m.actuator_biasprm[self.arm_act, 2]
        # servos with a command filter (dyntype filterexact, time constant dynprm[0])
        # keep their filtered target in data.act
        filt = m.actuator_dyntype[self.arm_act] != int(mujoco.mjtDyn.mjDYN_NONE)
        tau = np.where(filt, m.actuator_dynprm[self.arm_act, 0], 0.0)
        #: velocity feed-forward gain per arm servo (s): kv / kp plus the filter's lag.
        self.arm_ff = kv / kp + tau
        self.arm_act_adr = np.where(filt, m.actuator_actadr[self.arm_act], -1)
        #: the arm servos' command is an offset (rad) from this pose (see the module doc).
        self.arm_home = np.array(ARM_HOME, dtype=np.float64)
        _offset_servos(m, self.arm_act, self.arm_home)
        self.arm_ctrl_lo = m.actuator_ctrlrange[self.arm_act, 0].copy()
        self.arm_ctrl_hi = m.actuator_ctrlrange[self.arm_act, 1].copy()
        self.finger_act = (idx.id("actuator", f"{p}/l_gripper_finger"),
                           idx.id("actuator", f"{p}/r_gripper_finger"))
        self.finger_qpos_adr = tuple(
            int(m.jnt_qposadr[idx.id("joint", f"{p}/{s}_gripper_finger_joint")]) for s in "lr")
        self.finger_dof_adr = tuple(
            int(m.jnt_dofadr[idx.id("joint", f"{p}/{s}_gripper_finger_joint")]) for s in "lr")
        #: the finger pad geoms of the left and the right finger.
        self.pad_geoms = tuple(
            tuple(idx.id("geom", n) for n in idx.names("geom", f"{p}/{s}_finger_pad"))
            for s in "lr")
        self._pad_mask = [np.zeros(m.ngeom, bool), np.zeros(m.ngeom, bool)]
        for side in (0, 1):
            self._pad_mask[side][list(self.pad_geoms[side])] = True
        site = idx.id("site", f"{p}/grip")
        g = self.pad_geoms[0][0]
        #: how far the pad tips reach beyond the grasp frame along the approach axis (m).
        self.pad_reach = float(m.geom_pos[g, 0] + m.geom_size[g, 1] + m.geom_size[g, 0]
                               - m.site_pos[site, 0])
        self.torso_act = idx.id("actuator", f"{p}/torso_lift")
        _offset_servos(m, np.array([self.torso_act]), np.array([TORSO_HOME]))
        self.torso_qpos_adr = int(m.jnt_qposadr[idx.id("joint", f"{p}/torso_lift_joint")])
        self.head_act = (idx.id("actuator", f"{p}/head_pan"), idx.id("actuator", f"{p}/head_tilt"))
        self.head_qpos_adr = tuple(
            int(m.jnt_qposadr[idx.id("joint", f"{p}/head_{s}_joint")]) for s in ("pan", "tilt"))
        self.wheel_act = (idx.id("actuator", f"{p}/l_wheel"), idx.id("actuator", f"{p}/r_wheel"))
        self.max_wheel_speed = float(m.actuator_ctrlrange[self.wheel_act[0], 1])
        self.grip_site = self.chain.site_id
        self.brake = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"{p}/parking_brake")
        if self.brake < 0 and not self.fixed:
            raise KeyError(f"the Fetch {p!r} has no parking_brake weld (assets/robots/fetch.xml)")
        self._base_body = idx.id("body", f"{p}/base_link")
        self.camera = idx.id("camera", f"{p}/head_camera")
        self._force6 = np.zeros(6)
        # start in the home pose, holding it (the Simulation snapshots its initial state
        # after building the handles, so this becomes the reset pose)
        d = sim.data
        d.qpos[self.arm_qpos_adr] = ARM_HOME
        d.qpos[self.torso_qpos_adr] = TORSO_HOME
        self.hold()
        mujoco.mj_forward(m, d)

    def _bind(self) -> None:
        super()._bind()
        d = self.sim.data
        self._ctrl = d.ctrl
        self._qpos_all = d.qpos
        self._qvel_all = d.qvel
        if getattr(self, "brake", -1) >= 0:  # after a state restore (not during __init__)
            self._follow_restored_pose()

    def _follow_restored_pose(self) -> None:
        # The brake's anchor is model data, not state: when a restored state puts the
        # base elsewhere (e.g. reset after set_pose), move the anchor there. The weld's
        # own compliance (micrometres) never triggers this, so restores stay bitwise.
        x, y, yaw = self.pose()
        m = self.sim.model
        pos = m.eq_data[self.brake, 3:6]
        qw, qz = m.eq_data[self.brake, 6], m.eq_data[self.brake, 9]
        c, s = math.cos(yaw), math.sin(yaw)
        want = (-(c * x + s * y), -(-s * x + c * y))
        if (math.hypot(pos[0] - want[0], pos[1] - want[1]) > 0.01
                or abs(wrap_angle(2.0 * math.atan2(-qz, qw) - yaw)) > 0.01):
            self._anchor_brake(x, y, yaw)
            # the restore's forward pass used the old anchor: redo it, so the next
            # mj_step2 continues from accelerations consistent with this model
            mujoco.mj_forward(m, self.sim.data)

    # ------------------------------------------------------------------ state
    def arm_q(self) -> np.ndarray:
        """The 7 arm joint angles (rad), base to wrist (a copy)."""
        return self._qpos_all[self.arm_qpos_adr]

    def arm_qd(self) -> np.ndarray:
        """The 7 arm joint velocities (rad/s) (a copy)."""
        return self._qvel_all[self.arm_dof_adr]

    def arm_command(self) -> np.ndarray:
        """The arm servos' current position commands (rad, absolute joint angles)."""
        return self._ctrl[self.arm_act] + self.arm_home

    def grip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position (m) and 3x3 rotation of the grasp frame (centre between the
        pads; +x approach direction, +y finger-opening axis)."""
        d = self.sim.data
        return d.site_xpos[self.grip_site].copy(), d.site_xmat[self.grip_site].reshape(3, 3).copy()

    def finger_q(self) -> tuple[float, float]:
        """Opening of each finger (m, 0 closed .. 0.05)."""
        q = self._qpos_all
        return float(q[self.finger_qpos_adr[0]]), float(q[self.finger_qpos_adr[1]])

    def gripper_width(self) -> float:
        """Distance between the pads' inner faces (m)."""
        a, b = self.finger_q()
        return a + b

    def torso_height(self) -> float:
        """Torso lift (m, 0 .. 0.386)."""
        return float(self._qpos_all[self.torso_qpos_adr])

    def pad_contacts(self, geom_mask: np.ndarray) -> tuple[float, float]:
        """Total normal force (N) of the left and right pads on the geoms where
        ``geom_mask`` (bool, ``model.ngeom``) is True; 0 where a pad does not touch."""
        d = self.sim.data
        n = d.ncon
        if n == 0:
            return 0.0, 0.0
        pairs = d.contact.geom[:n]
        # the few contacts that touch the geoms at all, then per pad in contact order
        hits = np.flatnonzero(geom_mask[pairs[:, 0]] | geom_mask[pairs[:, 1]])
        if not hits.size:
            return 0.0, 0.0
        out = [0.0, 0.0]
        left, right = self._pad_mask
        for i, (a, b) in zip(hits.tolist(), pairs[hits].tolist()):
            on_a, on_b = geom_mask[a], geom_mask[b]
            for side, pad in ((0, left), (1, right)):
                if (pad[a] and on_b) or (pad[b] and on_a):
                    mujoco.mj_contactForce(self.sim.model, d, i, self._force6)
                    out[side] += abs(float(self._force6[0]))
        return out[0], out[1]

    # --------------------------------------------------------------- commands
    def command_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Send arm position targets ``q`` (rad) with velocity feed-forward ``qd`` (rad/s)."""
        c = (q if qd is None else q + self.arm_ff * qd) - self.arm_home
        # np.clip's values without its wrapper (c is a fresh array)
        self._ctrl[self.arm_act] = np.minimum(np.maximum(c, self.arm_ctrl_lo, out=c),
                                              self.arm_ctrl_hi, out=c)

    def set_gripper(self, width: float) -> None:
        """Command the pads' inner faces to ``width`` m apart (0 closes fully, which
        squeezes a held object with the fingers' force limit)."""
        w = min(max(float(width), 0.0), 2 * FINGER_MAX)
        c = self._ctrl
        c[self.finger_act[0]] = 0.5 * w
        c[self.finger_act[1]] = 0.5 * w

    def set_torso(self, height: float) -> None:
        """Command the torso lift (m, clipped to 0 .. 0.386)."""
        self._ctrl[self.torso_act] = min(max(float(height), 0.0), 0.386) - TORSO_HOME

    def set_head(self, pan: float, tilt: float) -> None:
        """Command the head pan and tilt (rad, clipped to their ranges)."""
        m = self.sim.model
        for act, v in zip(self.head_act, (pan, tilt)):
            lo, hi = m.actuator_ctrlrange[act]
            self._ctrl[act] = min(max(float(v), lo), hi)

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Command wheel angular velocities (rad/s), scaled down together to the limit."""
        lim = self.max_wheel_speed
        big = max(abs(left), abs(right))
        if big > lim:
            left, right = left * lim / big, right * lim / big
        self._ctrl[self.wheel_act[0]] = left
        self._ctrl[self.wheel_act[1]] = right

    def stop(self) -> None:
        """Brake the wheels; the arm, torso, head and gripper keep their last targets."""
        self._ctrl[self.wheel_act[0]] = 0.0
        self._ctrl[self.wheel_act[1]] = 0.0

    def hold(self) -> None:
        """Make every servo hold the current pose (after a reset or a state change)."""
        q = self._qpos_all
        self.command_arm(q[self.arm_qpos_adr])
        filt = self.arm_act_adr >= 0
        self.sim.data.act[self.arm_act_adr[filt]] = (q[self.arm_qpos_adr] - self.arm_home)[filt]
        self.stop()
        self.set_torso(q[self.torso_qpos_adr])
        self.set_head(q[self.head_qpos_adr[0]], q[self.head_qpos_adr[1]])
        fl, fr = self.finger_q()
        self._ctrl[self.finger_act[0]] = fl
        self._ctrl[self.finger_act[1]] = fr

    # ------------------------------------------------------------------ base
    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Place the robot on the floor at (x m, y m) facing ``yaw`` rad at rest; the
        parking brake then holds it there. Call ``sim.forward()`` afterwards. Raises a
        ValueError for a fixed base."""
        super().set_pose(x, y, yaw)
        self._anchor_brake(float(x), float(y), float(yaw))

    def _anchor_brake(self, x: float, y: float, yaw: float) -> None:
        # weld data: anchor (3), pose of body2 (the world) in body1 (the base): pos (3),
        # quat (4), torque scale. The base link sits at the root frame's origin.
        # (+ 0.0 turns a -0.0 into 0.0: the same numbers as the compiler's, bit for bit)
        c, s = math.cos(yaw), math.sin(yaw)
        pos = (0.0 - (c * x + s * y), 0.0 - (-s * x + c * y), 0.0)
        qw, qz = math.cos(0.5 * yaw), 0.0 - math.sin(0.5 * yaw)
        self.sim.model.eq_data[self.brake, 3:10] = (*pos, qw, 0.0, 0.0, qz)

    @property
    def parked(self) -> bool:
        """Whether the parking brake holds the base (always, for a fixed base)."""
        return self.fixed or bool(self.sim.data.eq_active[self.brake])

    def park(self) -> None:
        """Engage the parking brake where the base stands now (and brake the wheels)."""
        if not self.fixed:
            x, y, yaw = self.pose()
            self._anchor_brake(x, y, yaw)
            self.sim.data.eq_active[self.brake] = 1
        self.stop()

    def unpark(self) -> None:
        """Release the parking brake so that the wheels can drive the base (a
        ValueError for a fixed base)."""
        if self.fixed:
            raise ValueError(f"the Fetch {self.prefix!r} has a fixed base: it cannot drive")
        self.sim.data.eq_active[self.brake] = 0

    def set_arm_pose(self, q: np.ndarray) -> None:
        """Put the arm at ``q`` (rad) at rest, holding it; call ``sim.forward()`` after."""
        q = as_vector(q, 7, "q")
        self._qpos_all[self.arm_qpos_adr] = q
        self._qvel_all[self.arm_dof_adr] = 0.0
        self.command_arm(q)
        filt = self.arm_act_adr >= 0
        self.sim.data.act[self.arm_act_adr[filt]] = (q - self.arm_home)[filt]

    # ----------------------------------------------------------- workspace
    def shoulder_position(self) -> np.ndarray:
        """World position (m) of the shoulder lift axis."""
        b = self.sim.index.id("body", f"{self.prefix}/shoulder_lift_link")
        return self.sim.data.xpos[b].copy()


def _offset_servos(m: mujoco.MjModel, acts: np.ndarray, home: np.ndarray) -> None:
    """Make position servos ``acts`` take their command as an offset from ``home``:
    force = kp (ctrl + home - q) - kv qd, with the control range shifted alike. Done once
    per compiled model (a second handle on the same model finds it done)."""
    for a, h in zip(acts.tolist(), home.tolist()):
        kp = float(m.actuator_gainprm[a, 0])
        if m.actuator_biasprm[a, 0] == 0.0:
            m.actuator_biasprm[a, 0] = kp * h
            m.actuator_ctrlrange[a] -= h
        elif not math.isclose(float(m.actuator_biasprm[a, 0]), kp * h):
            raise ValueError(f"actuator {a} already has a bias offset for another home pose")


def reset_with_fetch(sim: Simulation, seed: int | None = None) -> np.random.Generator:
    """``sim.reset(seed)`` followed by :meth:`Fetch.hold` for every Fetch; returns the rng."""
    rng = sim.reset(seed)
    for robot in sim.robots.values():
        if isinstance(robot, Fetch):
            robot.hold()
    return rng


def top_down_quat(yaw: float) -> np.ndarray:
    """Orientation (w, x, y, z) of the grasp frame pointing straight down, with the
    finger axis horizontal and perpendicular to a tool lying along heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    mat = np.array([[0.0, -s, c], [0.0, c, s], [-1.0, 0.0, 0.0]])
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, mat.reshape(9))
    return q
