"""Robot handles: typed access to one robot's state, sensors and actuators in a Simulation.

A handle caches the addresses of its robot's free joint, actuators and sensors once, so
reading a pose or writing wheel commands on the control hot path is a few float
operations (no name lookups, no NumPy temporaries).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from macmujoco.sim.geometry import quat_from_yaw, tilt_from_quat, wrap_angle, yaw_from_quat

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

#: a base tilted further than this (rad) from upright has tipped over (:meth:`RobotHandle.fault`)
TIP_ANGLE = math.radians(30.0)


class RobotHandle:
    """Base class of robot entities: a robot owns its MJCF (:attr:`asset`, attached by
    :meth:`WorldBuilder.add_robot <macmujoco.sim.compose.WorldBuilder.add_robot>`) and,
    once the world is compiled, its handles into the model: pose of the free joint,
    contact queries, and in subclasses its sensors and actuators.

    ``prefix`` is the robot's name prefix without the slash (``"tb0"``). A robot attached
    without a free joint (``WorldBuilder.add_robot(..., free=False)``) has a fixed base
    (:attr:`fixed`): its pose is that of the attachment frame, its velocity zero, and
    :meth:`set_pose` raises a ValueError.
    """

    #: the robot's name in scenes and messages
    kind = "robot"
    #: its MJCF asset (a path under ``assets/``)
    asset = ""
    #: the robot's bumper sphere (body name, radius m, height m of its centre above the
    #: robot's origin), or None: ``WorldBuilder`` adds it as geom ``bumper`` in no
    #: collision but explicit pairs, pairs the bumpers of every two such robots, and
    #: excludes every other contact between their bodies
    bumper: tuple[str, float, float] | None = None

    def __init__(self, sim: Simulation, prefix: str) -> None:
        self.sim = sim
        self.prefix = prefix
        m, idx = sim.model, sim.index
        frame = idx.id("body", f"{prefix}/")
        jnt = int(m.body_jntadr[frame])
        #: whether the base is bolted to the world (no free joint, see the class doc)
        self.fixed = jnt < 0 and int(m.body_weldid[frame]) == 0
        if self.fixed:
            self.qpos_adr = self.qvel_adr = -1
            self._fixed_qpos = np.concatenate([m.body_pos[frame], m.body_quat[frame]])
        elif jnt < 0 or m.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"robot {prefix!r} has neither a free joint on its attachment "
                             "frame nor a base fixed to the world")
        else:
            self.qpos_adr = int(m.jnt_qposadr[jnt])
            self.qvel_adr = int(m.jnt_dofadr[jnt])
        self.body_ids = [b for b in range(m.nbody) if in_subtree(m, b, frame)]
        self.geom_ids = frozenset(g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in self.body_ids)
        self._bind()

    def _bind(self) -> None:
        if self.fixed:
            self._qpos = self._fixed_qpos
            self._qvel = np.zeros(6)
            return
        d = self.sim.data
        a = self.qpos_adr
        self._qpos = d.qpos[a:a + 7]
        v = self.qvel_adr
        self._qvel = d.qvel[v:v + 6]

    # ------------------------------------------------------------------ pose
    def pose(self) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of the robot's origin in the world."""
        x, y, _, w, qx, qy, qz = self._qpos.tolist()
        return x, y, yaw_from_quat(w, qx, qy, qz)

    @property
    def height(self) -> float:
        """z of the robot's origin (m); 0 when its wheels rest on the floor."""
        return float(self._qpos[2])

    def tilt(self) -> float:
        """Angle between the robot's up axis and world up (rad)."""
        _, _, _, w, qx, qy, qz = self._qpos.tolist()
        return tilt_from_quat(w, qx, qy, qz)

    def velocity(self) -> tuple[float, float]:
        """(forward speed m/s, yaw rate rad/s) from the free joint's velocity."""
        vx, vy, _, _, _, wz = self._qvel.tolist()
        _, _, yaw = self.pose()
        # free-joint linear velocity is in the world frame, angular in the body frame
        return vx * math.cos(yaw) + vy * math.sin(yaw), wz

    def speed(self) -> float:
        """Planar speed (m/s) in any direction."""
        vx, vy = self._qvel[0], self._qvel[1]
        return math.hypot(float(vx), float(vy))

    def set_pose(self, x: float, y: float, yaw: float) -> None:
        """Place the robot on the floor at (x, y) facing ``yaw`` at rest.

        Call ``sim.forward()`` afterwards (``Simulation.set_robot_pose`` does both).
        Raises a ValueError for a robot with a fixed base.
        """
        if self.fixed:
            raise ValueError(f"robot {self.prefix!r} has a fixed base: it cannot be moved")
        w, qx, qy, qz = quat_from_yaw(float(yaw))
        self._qpos[:] = (float(x), float(y), 0.0, w, qx, qy, qz)
        self._qvel[:] = 0.0

    def localise(self) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) as the modelled localisation system reports it (see
        :mod:`macmujoco.sim.sensing`): the true :meth:`pose` plus the simulation's
        localisation noise (none by default: then exactly :meth:`pose`). What the
        controllers steer by; :meth:`pose` is the simulator's truth (rewards, state)."""
        x, y, yaw = self.pose()
        n = self.sim.noise
        if not n.active:
            return x, y, yaw
        return n.pose(self.sim, f"{self.prefix}/pose", x, y, yaw, n.pose_xy, n.pose_yaw)

    def fault(self) -> str | None:
        """Why this robot cannot carry out any macro-action now, or None: ``"tipped
        over (...)"`` when its base is tilted more than :data:`TIP_ANGLE` from upright
        (an IMU's attitude), ``"left the arena (...)"`` when its centre is outside the
        arena (``sim.bounds``: beyond the walls' inner faces). Every controller checks
        it each control period before its own termination checks
        (:meth:`Controller.update <macmujoco.controllers.base.Controller.update>`); a
        fixed base never faults. Units: degrees and metres in the message."""
        if self.fixed:
            return None
        x, y, _, w, qx, qy, qz = self._qpos.tolist()
        c = 1.0 - 2.0 * (qx * qx + qy * qy)  # cos(tilt), as tilt_from_quat
        if c < _COS_TIP:
            return (f"tipped over (tilt {math.degrees(tilt_from_quat(w, qx, qy, qz)):.0f} deg "
                    f"> {math.degrees(TIP_ANGLE):.0f} deg)")
        b = self.sim.bounds
        if b is not None and not (b[0] <= x <= b[2] and b[1] <= y <= b[3]):
            return (f"left the arena (centre at x={x:.2f}, y={y:.2f} m, outside "
                    f"[{b[0]:g}, {b[2]:g}] x [{b[1]:g}, {b[3]:g}] m)")
        return None

    def pose_error(self, goal: tuple[float, float, float | None]) -> tuple[float, float]:
        """(distance m, |heading error| rad; 0 when the goal has no heading) to ``goal``,
        from the localised pose (:meth:`localise`)."""
        x, y, yaw = self.localise()
        gx, gy, gyaw = goal
        dist = math.hypot(gx - x, gy - y)
        return dist, (0.0 if gyaw is None else abs(wrap_angle(gyaw - yaw)))

    # -------------------------------------------------------------- contacts
    def contact_geoms(self) -> set[int]:
        """Ids of the geoms (of anything else) this robot touches now."""
        d = self.sim.data
        n = d.ncon
        out: set[int] = set()
        if n:
            mine = self.geom_ids
            for a, b in d.contact.geom[:n].tolist():
                if a in mine:
                    if b not in mine:
                        out.add(b)
                elif b in mine:
                    out.add(a)
        return out

    def touching(self, geom_ids: frozenset[int] | set[int]) -> int | None:
        """The id of a geom in ``geom_ids`` the robot touches now (lowest id), or None."""
        d = self.sim.data
        n = d.ncon
        if not n or not geom_ids:
            return None
        mine = self.geom_ids
        hit = None
        for a, b in d.contact.geom[:n].tolist():
            if a in mine and b in geom_ids:
                other = b
            elif b in mine and a in geom_ids:
                other = a
            else:
                continue
            if hit is None or other < hit:
                hit = other
        return hit


_COS_TIP = math.cos(TIP_ANGLE)


def in_subtree(m: mujoco.MjModel, body: int, root: int) -> bool:
    """Whether body id ``body`` is ``root`` or one of its descendants in ``m``."""
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return False


class TurtleBot(RobotHandle):
    """A TurtleBot2-class differential-drive base (``assets/robots/turtlebot.xml``).

    Commands: :meth:`set_wheel_speeds` (rad/s) or :meth:`set_twist` (m/s, rad/s);
    both are clipped to the wheel speed limit :attr:`max_wheel_speed`, and the
    actuators themselves clamp the motor torque. Sensors: :meth:`ranges` (forward
    rangefinder fan), :meth:`wheel_angles` / :meth:`wheel_speeds` (odometry),
    :meth:`gyro_z`.
    """

    kind = "turtlebot"
    asset = "robots/turtlebot.xml"
    #: a sphere of the shell's radius at the shell's mid-height, in no collision but the
    #: explicit robot-robot pair: sphere-sphere contacts have the normal along the line
    #: of centres (horizontal for two upright robots), where the two shell cylinders'
    #: convex-collider contact could come out vertical with a depth of the whole shell
    #: height and launch a robot (random Box Pushing episodes, ~1 in 100)
    bumper = ("base", 0.176, 0.06)
    #: wheel radius (m) and separation (m): must match the MJCF.
    wheel_radius = 0.035
    wheel_separation = 0.23
    #: outer radius of the body (m), for clearance checks.
    body_radius = 0.178
    #: directions of the rangefinder rays relative to the heading (rad): left, centre, right.
    range_angles = (0.4363, 0.0, -0.4363)
    #: distance from the robot origin to the rangefinder sites (m, along x).
    range_offset = 0.179

    def __init__(self, sim: Simulation, prefix: str) -> None:
        super().__init__(sim, prefix)
        m, idx = sim.model, sim.index
        self.act_left = idx.id("actuator", f"{prefix}/wheel_left")
        self.act_right = idx.id("actuator", f"{prefix}/wheel_right")
        lo, hi = m.actuator_ctrlrange[self.act_left]
        self.max_wheel_speed = float(min(-lo, hi))  # rad/s
        self.max_speed = self.max_wheel_speed * self.wheel_radius  # m/s
        self.max_torque = float(m.actuator_forcerange[self.act_left][1])  # N m
        sens = {n: int(m.sensor_adr[idx.id("sensor", f"{prefix}/{n}")])
                for n in ("wheel_left_pos", "wheel_right_pos", "wheel_left_vel",
                          "wheel_right_vel", "range_left", "range_center", "range_right",
                          "gyro")}
        self._s_wheel_pos = (sens["wheel_left_pos"], sens["wheel_right_pos"])
        self._s_wheel_vel = (sens["wheel_left_vel"], sens["wheel_right_vel"])
        self._s_range = (sens["range_left"], sens["range_center"], sens["range_right"])
        self._s_gyro = sens["gyro"] + 2
        self.wheel_geoms = frozenset(idx.id("geom", f"{prefix}/wheel_{s}") for s in ("left", "right"))
        self._ctrl = sim.data.ctrl
        self._sensordata = sim.data.sensordata

    def _bind(self) -> None:
        super()._bind()
        self._ctrl = self.sim.data.ctrl
        self._sensordata = self.sim.data.sensordata

    # -------------------------------------------------------------- commands
    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Command wheel angular velocities (rad/s), scaled down together to the limit."""
        lim = self.max_wheel_speed
        big = max(abs(left), abs(right))
        if big > lim:
            s = lim / big
            left *= s
            right *= s
        c = self._ctrl
        c[self.act_left] = left
        c[self.act_right] = right

    def set_twist(self, v: float, omega: float) -> None:
        """Command forward speed ``v`` (m/s) and yaw rate ``omega`` (rad/s).

        When a wheel would exceed its limit both are scaled so the path curvature is kept.
        """
        half = 0.5 * self.wheel_separation * omega
        r = self.wheel_radius
        self.set_wheel_speeds((v - half) / r, (v + half) / r)

    def stop(self) -> None:
        """Command zero wheel speed (the velocity servos brake the wheels)."""
        c = self._ctrl
        c[self.act_left] = 0.0
        c[self.act_right] = 0.0

    def command(self) -> tuple[float, float]:
        """The current wheel speed commands (rad/s): (left, right)."""
        return float(self._ctrl[self.act_left]), float(self._ctrl[self.act_right])

    # --------------------------------------------------------------- sensors
    def ranges(self) -> tuple[float, float, float]:
        """Rangefinder distances (m) from the front of the body: (left, centre, right)
        rays at +25, 0, -25 degrees; ``inf`` when a ray hits nothing."""
        s = self._sensordata
        out = []
        for a in self._s_range:
            r = float(s[a])
            out.append(r if r >= 0.0 else math.inf)
        if self.sim.noise.range > 0.0:
            out = self._noisy(out)
        return out[0], out[1], out[2]

    def _noisy(self, ranges: list[float]) -> list[float]:
        """Rangefinder hits plus this control period's range noise (never below 0)."""
        n = self.sim.noise
        z = n.normal(self.sim, f"{self.prefix}/range", 3)
        return [r if r == math.inf else max(0.0, r + n.range * float(e))
                for r, e in zip(ranges, z.tolist())]

    def front_range(self) -> float:
        """Smallest of the three rangefinder distances (m; ``inf`` when none hits)."""
        if self.sim.noise.range > 0.0:
            return min(self.ranges())
        s = self._sensordata
        a, b, c = self._s_range
        best = math.inf
        for r in (float(s[a]), float(s[b]), float(s[c])):
            if 0.0 <= r < best:
                best = r
        return best

    def wheel_angles(self) -> tuple[float, float]:
        """Wheel encoder angles (rad): (left, right)."""
        s = self._sensordata
        return float(s[self._s_wheel_pos[0]]), float(s[self._s_wheel_pos[1]])

    def wheel_speeds(self) -> tuple[float, float]:
        """Measured wheel angular velocities (rad/s): (left, right)."""
        s = self._sensordata
        return float(s[self._s_wheel_vel[0]]), float(s[self._s_wheel_vel[1]])

    # ---------------------------------------------------------------- basket
    #: inner half-width of the basket (m), floor top and rim height above the floor (m).
    basket_half_width = 0.092
    basket_floor_z = 0.223
    basket_rim_z = 0.273

    def in_basket(self, point: tuple[float, float, float]) -> bool:
        """Whether a world point (e.g. a tool's centre of mass, m) lies inside the basket:
        within its walls and between its floor and 5 cm above its rim."""
        x, y, yaw = self.pose()
        dx, dy = point[0] - x, point[1] - y
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        h = self.basket_half_width
        z = point[2] - self.height
        return abs(lx) <= h and abs(ly) <= h and self.basket_floor_z <= z <= self.basket_rim_z + 0.05

    def gyro_z(self) -> float:
        """Yaw rate from the gyro (rad/s)."""
        return float(self._sensordata[self._s_gyro])
