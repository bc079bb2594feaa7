"""Planar pose helpers in pure Python floats and small vector helpers (used on the
control hot path)."""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """Wrap an angle (rad) to [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


def yaw_from_quat(w: float, x: float, y: float, z: float) -> float:
    """Heading (rad, about world z) of a unit quaternion (w, x, y, z)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` rad about world z."""
    h = 0.5 * yaw
    return (math.cos(h), 0.0, 0.0, math.sin(h))


def tilt_from_quat(w: float, x: float, y: float, z: float) -> float:
    """Angle (rad) between the body z axis and world z (0 = upright)."""
    # z-component of the rotated z axis: 1 - 2(x^2 + y^2)
    c = 1.0 - 2.0 * (x * x + y * y)
    return math.acos(max(-1.0, min(1.0, c)))


def vec_norm(v: np.ndarray) -> float:
    """Euclidean length of a 1-D float64 array: ``np.linalg.norm``'s value bit for bit
    (it computes ``sqrt(v . v)`` too), without its dispatch overhead."""
    return math.sqrt(v.dot(v))
