"""What the robots sense, as modelled systems: localisation, rangefinders, box tracking.

The controllers never read another body's simulator state for their decisions except
where a docstring says so and why. What they read instead:

* **Localisation** (:meth:`RobotHandle.localise <macmujoco.sim.robots.RobotHandle.localise>`):
  a modelled external localisation system (think of a motion-capture / overhead
  tracking system, or AMCL on a known map) that reports the robot's planar pose
  (x m, y m, yaw rad) every control period. Its truth is the robot's free-joint pose; it
  adds zero-mean Gaussian noise of :attr:`SensorNoise.pose_xy` m and
  :attr:`SensorNoise.pose_yaw` rad (0 by default: a perfect system).
* **Rangefinders** (``TurtleBot.ranges`` / ``front_range``): the MuJoCo rangefinder
  sensors of the robot model, plus :attr:`SensorNoise.range` m of noise on a hit.
* **Attitude** (:meth:`RobotHandle.fault`): the tilt of the base, as an IMU's gravity
  direction reports it (from the free joint's orientation; no noise: the 30 degree
  threshold is far above any IMU error).
* **Box tracker** (Box Pushing, :class:`~macmujoco.domains.box_pushing.scene.BoxPushingWorld`):
  a camera-free tracker of the tagged boxes (e.g. UWB or fiducial tags seen by the
  arena's tracking system, the one that localises the robots) reporting each box's
  planar pose and speed, with :attr:`SensorNoise.box_xy` m / :attr:`SensorNoise.box_yaw`
  rad of noise and a range limit (:data:`BOX_TRACKER_RANGE`) from the observing robot.

Noise is a deterministic function of the episode's noise seed, the control period
(from the simulated time) and the channel (which robot / box and which quantity), so
every read within one control period returns the same value, equal seeds give bitwise
equal readings, and a restored simulation state reads the same noise again. With all
standard deviations 0 (the default) nothing is drawn and readings are the truth, bit for bit.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

import numpy as np

#: the box tracker sees a box whose centre is within this distance (m) of the robot.
BOX_TRACKER_RANGE = 12.0


class SensorNoise:
    """Standard deviations (m, rad) of the modelled sensors' noise and its seed.

    ``pose_xy``/``pose_yaw``: localisation; ``range``: rangefinder hits; ``box_xy``/
    ``box_yaw``: the box tracker. All default to 0 (exact readings)."""

    __slots__ = ("seed", "pose_xy", "pose_yaw", "range", "box_xy", "box_yaw", "active",
                 "_cache")

    def __init__(self, seed: int = 0, *, pose_xy: float = 0.0, pose_yaw: float = 0.0,
                 range: float = 0.0, box_xy: float = 0.0, box_yaw: float = 0.0) -> None:  # noqa: A002
        self.seed = int(seed)
        self.pose_xy, self.pose_yaw = float(pose_xy), float(pose_yaw)
        self.range = float(range)
        self.box_xy, self.box_yaw = float(box_xy), float(box_yaw)
        #: whether any standard deviation is non-zero (else nothing is ever drawn)
        self.active = any(v > 0.0 for v in (self.pose_xy, self.pose_yaw, self.range,
                                             self.box_xy, self.box_yaw))
        self._cache: dict[str, tuple[int, np.ndarray]] = {}

    def normal(self, sim: Any, channel: str, n: int) -> np.ndarray:
        """``n`` standard normal draws for ``channel`` in the current control period of
        ``sim`` (a :class:`~macmujoco.sim.simulation.Simulation`; the same array for
        every call within the period)."""
        step = round(float(sim.data.time) / sim.control_period)
        hit = self._cache.get(channel)
        if hit is not None and hit[0] == step:
            return hit[1]
        key = (self.seed, step, zlib.crc32(channel.encode()))
        z = np.random.default_rng(key).standard_normal(n)
        self._cache[channel] = (step, z)
        return z

    def pose(self, sim: Any, channel: str, x: float, y: float, yaw: float,
             sd_xy: float, sd_yaw: float) -> tuple[float, float, float]:
        """(x, y, yaw) with this period's noise of ``sd_xy`` m / ``sd_yaw`` rad added."""
        if sd_xy <= 0.0 and sd_yaw <= 0.0:
            return x, y, yaw
        z = self.normal(sim, channel, 3)
        yaw = yaw + sd_yaw * float(z[2])
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        return x + sd_xy * float(z[0]), y + sd_xy * float(z[1]), yaw

    def as_dict(self) -> dict[str, float]:
        """The standard deviations (m, rad) by name."""
        return {"pose_xy": self.pose_xy, "pose_yaw": self.pose_yaw, "range": self.range,
                "box_xy": self.box_xy, "box_yaw": self.box_yaw}


#: the noise-free sensors every simulation starts with
NO_NOISE = SensorNoise()

__all__ = ["BOX_TRACKER_RANGE", "NO_NOISE", "SensorNoise"]
