"""Arm kinematics: damped-least-squares inverse kinematics and joint trajectories.

:class:`ArmChain` describes a serial arm inside a compiled ``mujoco.MjModel`` (its joints
and an end-effector site) and solves inverse kinematics on a *scratch* ``MjData`` of its
own, so the simulation's state is never touched: the scratch copy takes the current
``qpos`` (base pose, torso height, ...), then only the chain's joints are iterated.
Each iteration is ``mj_kinematics`` + ``mj_comPos`` + ``mj_jacSite`` (no collision
detection, no dynamics), so one solve costs about a millisecond.

:class:`JointTrajectory` (straight joint-space motion) and :class:`PathTrajectory`
(a smooth path through IK waypoints) share :class:`TimeScaling`: a velocity trapezoid
with raised-cosine ramps, the shortest that keeps every joint within its velocity and
acceleration limits.

Units: metres, radians, seconds.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from macmujoco.sim.geometry import vec_norm


def as_vector(value: object, n: int, name: str) -> np.ndarray:
    """``value`` as a finite float64 vector of length ``n``, else a ValueError naming it."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,) \
            and math.isfinite(value.dot(value)):
        return value  # the IK loop's usual case: a finite float64 vector already
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be {n} finite numbers") from None
    if arr.shape != (n,):
        raise ValueError(f"{name}={value!r} must have shape ({n},), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}={value!r} must be finite (no NaN or inf)")
    return arr


def as_quat(value: object, name: str = "quat") -> np.ndarray:
    """A unit quaternion (w, x, y, z) from ``value`` (normalised); ValueError if invalid."""
    q = as_vector(value, 4, name)
    norm = vec_norm(q)
    if norm < 1e-9:
        raise ValueError(f"{name}={value!r} is not a rotation (zero norm)")
    return q / norm


def quat_from_matrix(mat: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a 3x3 rotation matrix."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(mat, dtype=np.float64).reshape(9))
    return q


def rotation_error(target_quat: np.ndarray, current_quat: np.ndarray) -> np.ndarray:
    """World-frame rotation vector (axis * angle, rad) taking ``current`` to ``target``."""
    err = np.empty(3)
    _rotation_error(err, target_quat, current_quat, np.empty(4), np.empty(4))
    return err


def _rotation_error(out: np.ndarray, target_quat: np.ndarray, current_quat: np.ndarray,
                    neg: np.ndarray, dq: np.ndarray) -> None:
    """:func:`rotation_error` into ``out`` (3,) with the work quaternions ``neg`` and
    ``dq`` (4,), allocating nothing (the IK loop's hot path)."""
    mujoco.mju_negQuat(neg, current_quat)
    mujoco.mju_mulQuat(dq, target_quat, neg)
    if dq[0] < 0.0:  # shortest way round
        np.negative(dq, out=dq)
    mujoco.mju_quat2Vel(out, dq, 1.0)


try:  # numpy's own gufunc behind np.linalg.solve (the same LAPACK gesv, so the same
    # numbers) without the wrapper's argument checks (half its ~6 us a call)
    from numpy.linalg import _umath_linalg as _linalg_gufuncs

    _SOLVE1 = _linalg_gufuncs.solve1
except (ImportError, AttributeError):  # pragma: no cover - a numpy without it
    _SOLVE1 = None


def _solve_linear(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for a float64 square ``a`` and vector ``b``: the same
    result bit for bit, through the gufunc directly when it is there; a singular ``a``
    (a non-finite result) goes through ``np.linalg.solve`` so that it raises as there."""
    if _SOLVE1 is not None:
        with np.errstate(all="ignore"):  # a singular a: NaNs here, the error below
            x = _SOLVE1(a, b, signature="dd->d")
        if math.isfinite(x.dot(x)):
            return x
    return np.linalg.solve(a, b)


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` (ascending ints) as the equivalent slice when they are consecutive."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


@dataclass(frozen=True)
class IKResult:
    """Outcome of :meth:`ArmChain.solve`.

    ``q``: joint values of the chain (rad / m); ``pos_error`` (m) and ``rot_error``
    (rad, 0 when no orientation was asked) of the site at ``q``; ``success``: both
    within tolerance; ``iterations`` used.
    """

    q: np.ndarray
    pos_error: float
    rot_error: float
    success: bool
    iterations: int


class ArmChain:
    """A serial chain of hinge/slide joints ending in a site, inside ``model``.

    Parameters: ``model``; ``joints``: joint names, base to tip; ``site``: the
    end-effector site name; ``velocity_limits`` (rad/s or m/s, one per joint) and
    ``acceleration_limits`` (rad/s^2 or m/s^2) used by :meth:`trajectory`; ``rest``:
    a preferred posture that the redundant degrees of freedom are pulled towards.
    """

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str], site: str, *,
                 velocity_limits: Sequence[float], acceleration_limits: Sequence[float],
                 rest: Sequence[float] | None = None) -> None:
        self.model = model
        self.joint_names = list(joints)
        n = len(self.joint_names)
        ids = []
        for name in self.joint_names:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise KeyError(f"no joint named {name!r} in the model")
            if int(model.jnt_type[j]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                              int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f"joint {name!r} is not a hinge or slide joint")
            ids.append(j)
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise KeyError(f"no site named {site!r} in the model")
        self.joint_ids = np.array(ids)
        self.qpos_adr = model.jnt_qposadr[self.joint_ids].copy()
        self.dof_adr = model.jnt_dofadr[self.joint_ids].copy()
        rng = model.jnt_range[self.joint_ids].copy()
        limited = model.jnt_limited[self.joint_ids].astype(bool)
        self.lower = np.where(limited, rng[:, 0], -np.inf)
        self.upper = np.where(limited, rng[:, 1], np.inf)
        self.velocity_limits = as_vector(velocity_limits, n, "velocity_limits")
        self.acceleration_limits = as_vector(acceleration_limits, n, "acceleration_limits")
        if np.any(self.velocity_limits <= 0) or np.any(self.acceleration_limits <= 0):
            raise ValueError("velocity and acceleration limits must be positive")
        self.rest = (as_vector(rest, n, "rest") if rest is not None
                     else np.clip(np.zeros(n), self.lower, self.upper))
        self.n = n
        self._scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        # solve()'s work arrays: the stacked Jacobian and error (position rows, then the
        # weighted rotation rows), the site's quaternion and the quaternion algebra. The
        # Jacobian is column-major like the ``jacp[:, dof]`` / ``np.vstack`` it replaces:
        # the same memory layout takes the same BLAS path, so the same rounding.
        self._jac = {3: np.zeros((3, n), order="F"), 6: np.zeros((6, n), order="F")}
        self._err = {3: np.zeros(3), 6: np.zeros(6)}
        self._quat = np.zeros((4, 4))
        self._rot_err = np.zeros(3)
        self._damping_eye: dict[tuple[int, float], np.ndarray] = {}
        # the chain's joints as slices where their addresses are consecutive (views
        # instead of fancy-index copies: the same numbers, less overhead)
        self._qpos_index = _as_slice(self.qpos_adr)
        self._dof_index = _as_slice(self.dof_adr)

    # ------------------------------------------------------------ kinematics
    def _set(self, qpos_full: np.ndarray, q: np.ndarray) -> mujoco.MjData:
        d = self._scratch
        d.qpos[:] = qpos_full
        d.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, d)
        return d

    def forward(self, qpos_full: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site position (m) and orientation quaternion with the chain at ``q`` and the
        rest of the robot/world at ``qpos_full``."""
        d = self._set(qpos_full, q)
        return d.site_xpos[self.site_id].copy(), quat_from_matrix(d.site_xmat[self.site_id])

    def solve(self, qpos_full: np.ndarray, target_pos: np.ndarray,
              target_quat: np.ndarray | None = None, *, q_init: np.ndarray | None = None,
              pos_tol: float = 0.005, rot_tol: float = 0.05, max_iters: int = 200,
              damping: float = 0.02, rot_weight: float = 0.3, max_step: float = 0.25,
              posture_gain: float = 0.05) -> IKResult:
        """Damped-least-squares IK of the site to ``target_pos`` (world, m) and, if given,
        ``target_quat`` (w, x, y, z).

        Starts from ``q_init`` (default: the chain's values in ``qpos_full``). Each step
        solves ``dq = J^T (J J^T + damping^2 I)^-1 e`` on the stacked position and
        weighted rotation error (1 rad counts as ``rot_weight`` m), projects a pull towards
        :attr:`rest` into the null space, limits the step to ``max_step`` rad and clips to
        the joint limits. Stops when both errors are below tolerance or after
        ``max_iters`` iterations (then ``success`` is False and ``q`` is the closest
        configuration found).
        """
        m = self.model
        qpos_full = np.asarray(qpos_full, dtype=np.float64)
        target_pos = as_vector(target_pos, 3, "target_pos")
        use_rot = target_quat is not None
        if use_rot:
            target_quat = as_quat(target_quat, "target_quat")
        q = (np.array(qpos_full[self.qpos_adr], dtype=np.float64) if q_init is None
             else as_vector(q_init, self.n, "q_init").copy())
        lower, upper = self.lower, self.upper
        q = np.minimum(np.maximum(q, lower), upper)  # np.clip's values, without its wrapper
        jacp, jacr, dof, site = self._jacp, self._jacr, self._dof_index, self.site_id
        rows = 6 if use_rot else 3
        eye_rows = self._damping_eye.get((rows, damping))
        if eye_rows is None:
            eye_rows = self._damping_eye[rows, damping] = np.eye(rows) * damping * damping
        jac, err = self._jac[rows], self._err[rows]
        cur, neg, dquat = self._quat[0], self._quat[1], self._quat[2]
        e_rot = self._rot_err
        best = (math.inf, q.copy(), math.inf, math.inf)
        pos_err = rot_err = math.inf
        it = 0
        # the rest of the world stays at qpos_full: only the chain's joints change below
        d = self._scratch
        d.qpos[:] = qpos_full
        qpos, adr = d.qpos, self._qpos_index
        site_xpos, site_xmat = d.site_xpos[site], d.site_xmat[site]
        for it in range(1, max_iters + 1):  # noqa: B007 (the count is reported)
            qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            e_pos = target_pos - site_xpos
            pos_err = vec_norm(e_pos)
            if use_rot:
                mujoco.mju_mat2Quat(cur, site_xmat)  # quat_from_matrix
                _rotation_error(e_rot, target_quat, cur, neg, dquat)
                rot_err = vec_norm(e_rot)
            else:
                rot_err = 0.0
            score = pos_err + rot_weight * rot_err
            if score < best[0]:
                best = (score, q.copy(), pos_err, rot_err)
            if pos_err <= pos_tol and rot_err <= rot_tol:
                return IKResult(q.copy(), pos_err, rot_err, True, it)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
            jac[:3] = jacp[:, dof]
            err[:3] = e_pos
            if use_rot:
                np.multiply(jacr[:, dof], rot_weight, out=jac[3:])
                np.multiply(e_rot, rot_weight, out=err[3:])
            # dq = J^T (J J^T + l^2 I)^-1 e  plus the null-space projection of a pull v
            # towards the rest posture (keeps the elbow sensible); both in one solve:
            # J+ e + (I - J+ J) v = v + J^T (J J^T + l^2 I)^-1 (e - J v)
            v = posture_gain * (self.rest - q)
            dq = v + jac.T @ _solve_linear(jac @ jac.T + eye_rows, err - jac @ v)
            step = float(np.abs(dq).max())
            if step > max_step:
                dq *= max_step / step
            q = np.minimum(np.maximum(q + dq, lower), upper)
        _, q_best, pos_err, rot_err = best
        return IKResult(q_best, pos_err, rot_err, pos_err <= pos_tol and rot_err <= rot_tol, it)

    # ----------------------------------------------------------- trajectories
    def trajectory(self, q_start: np.ndarray, q_goal: np.ndarray, t_start: float, *,
                   speed_scale: float = 1.0, min_duration: float = 0.1) -> JointTrajectory:
        """A straight joint-space trajectory from ``q_start`` to ``q_goal`` beginning at
        ``t_start`` (s) within the chain's velocity/acceleration limits times
        ``speed_scale`` (0 < scale <= 1)."""
        if not (0.0 < speed_scale <= 1.0):
            raise ValueError(f"speed_scale={speed_scale!r} must be in (0, 1]")
        return JointTrajectory(q_start, q_goal, t_start, self.velocity_limits * speed_scale,
                               self.acceleration_limits * speed_scale, min_duration)


class TimeScaling:
    """Path parameter ``s(t)`` from 0 to 1: a velocity trapezoid with raised-cosine
    ramps (continuous acceleration), the fastest such profile whose joints stay within
    their limits.

    ``qs_max`` is, per joint, the largest ``|dq/ds|`` along the path. The cruise rate
    ``V = 1 / (T - tau)`` is capped by ``vmax / qs_max``; the ramp time ``tau`` by the
    peak acceleration ``qs_max * V * pi / (2 tau) <= amax``. Short motions have no cruise
    (``T = 2 tau``). The peak joint speed is then ``qs_max * V`` (about 1.1-1.3 times the
    average, against 1.875 for a minimum-jerk profile).
    """

    __slots__ = ("t0", "duration", "t1", "tau", "rate")

    def __init__(self, qs_max: np.ndarray, t0: float, vmax: np.ndarray, amax: np.ndarray,
                 min_duration: float = 0.1) -> None:
        qs_max = np.abs(np.asarray(qs_max, dtype=np.float64))
        v_cap = float(np.min(vmax / np.maximum(qs_max, 1e-12)))  # 1/s
        # ramp time at the capped rate, from the acceleration limit
        k_acc = float(np.max(0.5 * math.pi * qs_max / amax))  # tau * V / ... (s^2 * 1/s)
        tau = max(k_acc * v_cap, 1e-3)
        if 1.0 / v_cap + tau < 2.0 * tau:  # the ramps would overlap: no cruise
            tau = max(math.sqrt(k_acc), 1.0 / v_cap, 1e-3)
            duration = 2.0 * tau
        else:
            duration = 1.0 / v_cap + tau
        if duration < min_duration:
            tau *= min_duration / duration
            duration = float(min_duration)
        self.t0 = float(t0)
        self.duration = float(duration)
        self.t1 = self.t0 + self.duration
        self.tau = float(min(tau, 0.5 * duration))
        self.rate = 1.0 / (self.duration - self.tau)  # cruise ds/dt (1/s)

    def __call__(self, t: float) -> tuple[float, float]:
        """``(s, ds/dt)`` at time ``t`` (s); 0 before the start, 1 after the end."""
        x = t - self.t0
        if x <= 0.0:
            return 0.0, 0.0
        T, tau, V = self.duration, self.tau, self.rate
        if x >= T:
            return 1.0, 0.0
        if x < tau:  # ramp up: v = V (1 - cos(pi x / tau)) / 2
            w = math.pi / tau
            return 0.5 * V * (x - math.sin(w * x) / w), 0.5 * V * (1.0 - math.cos(w * x))
        if x <= T - tau:  # cruise
            return V * (x - 0.5 * tau), V
        y = T - x  # ramp down, mirrored
        w = math.pi / tau
        return 1.0 - 0.5 * V * (y - math.sin(w * y) / w), 0.5 * V * (1.0 - math.cos(w * y))


class JointTrajectory:
    """Synchronised straight-line joint motion ``q(t) = q0 + (q1 - q0) s(t)`` with the
    :class:`TimeScaling` ``s(t)`` that keeps every joint within ``vmax`` and ``amax``
    (duration at least ``min_duration`` s)."""

    def __init__(self, q0: np.ndarray, q1: np.ndarray, t0: float, vmax: np.ndarray,
                 amax: np.ndarray, min_duration: float = 0.1) -> None:
        self.q0 = np.asarray(q0, dtype=np.float64).copy()
        self.q1 = np.asarray(q1, dtype=np.float64).copy()
        self.delta = self.q1 - self.q0
        self.timing = TimeScaling(self.delta, t0, vmax, amax, min_duration)
        self.t0, self.duration, self.t1 = self.timing.t0, self.timing.duration, self.timing.t1

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Joint values and velocities at time ``t`` (s); held at the ends."""
        sv, ds = self.timing(t)
        return self.q0 + self.delta * sv, self.delta * ds


class PathTrajectory:
    """A smooth joint path through waypoints ``qs`` (shape (N+1, n)), timed by a
    :class:`TimeScaling` path parameter ``s(t)`` from 0 to 1.

    Waypoint k sits at path length ``L_k``, the sum over the segments before it of
    ``max_j |dq_j| / vmax_j`` (the time the slowest joint needs at full speed), so a
    segment where one joint moves a lot gets proportionally more time and the others
    are not slowed down. Between waypoints the path is a Catmull-Rom spline in ``L``
    (continuous velocity), so a dense list of IK solutions along a Cartesian curve is
    followed closely. The time scaling uses each joint's largest ``|dq/ds|`` on a dense
    sample of the path (the path-curvature part of the acceleration is not bounded;
    it is small for the gently curved transfer paths this is used for).
    """

    def __init__(self, qs: np.ndarray, t0: float, vmax: np.ndarray, amax: np.ndarray,
                 min_duration: float = 0.1) -> None:
        qs = np.asarray(qs, dtype=np.float64)
        if qs.ndim != 2 or len(qs) < 2:
            raise ValueError("a path needs at least two waypoints of shape (n,)")
        self.qs = qs.copy()
        self.segments = len(qs) - 1
        seg = np.max(np.abs(np.diff(qs, axis=0)) / vmax, axis=1)
        seg = np.maximum(seg, 1e-6 + 1e-3 * float(seg.max()))
        self._knots = np.concatenate(([0.0], np.cumsum(seg)))
        self._length = float(self._knots[-1])
        self._seg = seg
        # tangents dq/dL at the waypoints (one-sided at the ends)
        tan = np.empty_like(qs)
        tan[1:-1] = (qs[2:] - qs[:-2]) / (self._knots[2:] - self._knots[:-2])[:, None]
        tan[0] = (qs[1] - qs[0]) / seg[0]
        tan[-1] = (qs[-1] - qs[-2]) / seg[-1]
        self._tan = tan
        # per segment k: the Hermite end tangents m0 = tan[k] * h, m1 = tan[k+1] * h and
        # the knots as Python floats, computed once for _eval (same numbers)
        self._m0 = tan[:-1] * seg[:, None]
        self._m1 = tan[1:] * seg[:, None]
        self._knot_list = self._knots.tolist()
        self._seg_list = seg.tolist()
        qs_max = self._max_rate(8)
        self.timing = TimeScaling(qs_max, t0, vmax, amax, min_duration)
        self.t0, self.duration, self.t1 = self.timing.t0, self.timing.duration, self.timing.t1
        self.q0, self.q1 = self.qs[0], self.qs[-1]

    def _max_rate(self, per_segment: int) -> np.ndarray:
        """Largest ``|dq/ds|`` per joint over ``per_segment`` samples of every segment."""
        x = np.linspace(0.0, 1.0, per_segment + 1)[:, None, None]  # (S, 1, 1)
        p0, p1 = self.qs[:-1][None], self.qs[1:][None]  # (1, K, n)
        h = self._seg[None, :, None]
        m0, m1 = self._tan[:-1][None] * h, self._tan[1:][None] * h
        x2 = x * x
        dq_dx = ((6 * x2 - 6 * x) * p0 + (3 * x2 - 4 * x + 1) * m0
                 + (-6 * x2 + 6 * x) * p1 + (3 * x2 - 2 * x) * m1)
        return np.max(np.abs(dq_dx * (self._length / h)), axis=(0, 1))

    def _eval(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """``q`` and ``dq/ds`` at path fraction ``s`` in [0, 1]."""
        length = s * self._length
        k = bisect.bisect_right(self._knot_list, length) - 1  # np.searchsorted(side="right")
        k = min(max(k, 0), self.segments - 1)
        h = self._seg_list[k]
        x = (length - self._knot_list[k]) / h
        p0, p1 = self.qs[k], self.qs[k + 1]
        m0, m1 = self._m0[k], self._m1[k]
        # the Hermite basis in Python floats (the same IEEE doubles as numpy scalars)
        x2, x3 = x * x, x * x * x
        q = ((2 * x3 - 3 * x2 + 1) * p0 + (x3 - 2 * x2 + x) * m0
             + (-2 * x3 + 3 * x2) * p1 + (x3 - x2) * m1)
        dq_dx = ((6 * x2 - 6 * x) * p0 + (3 * x2 - 4 * x + 1) * m0
                 + (-6 * x2 + 6 * x) * p1 + (3 * x2 - 2 * x) * m1)
        return q, dq_dx * (self._length / h)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Joint values and velocities at time ``t`` (s); held at the ends."""
        sv, ds = self.timing(t)
        if sv <= 0.0:
            return self.q0, np.zeros_like(self.q0)
        if sv >= 1.0:
            return self.q1, np.zeros_like(self.q1)
        q, dq = self._eval(sv)
        return q, dq * ds
