"""Domain randomisation of a compiled MuJoCo world (the ``randomize=`` env option).

A :class:`Randomization` holds named ranges; :func:`parse_randomization` reads them from
``"default"``, ``"off"``, a string of ``name:LO-HI`` / ``name:VALUE`` items joined by
commas (``"mass:0.8-1.2,friction:0.8-1.2"``; ``"default,mass:0.5-1.5"`` overrides one
range of the default) or a dict of the same names. The names:

``mass`` (factor range)
    one factor per entity (each robot, box, tool: what shares a name prefix ``tb0/``),
    drawn uniformly, scaling the mass and rotational inertia of all its bodies that can
    move (bodies welded to the world, e.g. tables, are left alone).
``friction`` (factor range)
    one factor per entity and one for the world's own geoms (floor, walls, tables),
    scaling the sliding friction of its geoms.
``strength`` (factor range)
    one factor per actuator, scaling its force/torque limits (``actuator_forcerange``:
    the wheel motors' torque, the arm servos' force); actuators without a force limit
    are left nominal.
``pose_noise``, ``yaw_noise`` (m, rad)
    standard deviations of the localisation's noise (:mod:`macmujoco.sim.sensing`).
``range_noise`` (m)
    standard deviation of the rangefinders' noise on a hit.
``box_noise``, ``box_yaw_noise`` (m, rad)
    standard deviations of the box tracker's noise (Box Pushing).
``jitter``, ``yaw_jitter`` (m, rad)
    each mobile robot's start pose is moved by up to +-jitter in x and y and turned by
    up to +-yaw_jitter (uniform) after the env's own reset.

``default``: mass, friction and strength 0.8-1.2 (+-20%), pose_noise 0.005 m, yaw_noise
0.005 rad, range_noise 0.005 m, box_noise 0.005 m, box_yaw_noise 0.005 rad, jitter
0.02 m, yaw_jitter 0.03 rad.

:class:`Randomizer` applies a draw to the model: it keeps the nominal values, restores
them before each draw (so draws never compound) and calls ``mj_setConst``; the draw comes
from a ``numpy`` generator the env seeds from the episode's seed (same seed, same draw,
bit for bit). Off (the default) nothing is touched: the model stays nominal bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from macmujoco.sim.sensing import SensorNoise

if TYPE_CHECKING:
    from macmujoco.sim.simulation import Simulation

#: the factor ranges (low, high), dimensionless
FACTORS = ("mass", "friction", "strength")
#: the scalar ranges: standard deviations and jitter bounds (m or rad, >= 0)
SCALARS = ("pose_noise", "yaw_noise", "range_noise", "box_noise", "box_yaw_noise",
           "jitter", "yaw_jitter")
_OFF = ("off", "none", "false", "")


@dataclass(frozen=True)
class Randomization:
    """Named ranges of a domain randomisation (module docstring); the defaults are
    "no randomisation": factors (1, 1), scalars 0."""

    mass: tuple[float, float] = (1.0, 1.0)
    friction: tuple[float, float] = (1.0, 1.0)
    strength: tuple[float, float] = (1.0, 1.0)
    pose_noise: float = 0.0
    yaw_noise: float = 0.0
    range_noise: float = 0.0
    box_noise: float = 0.0
    box_yaw_noise: float = 0.0
    jitter: float = 0.0
    yaw_jitter: float = 0.0

    @property
    def active(self) -> bool:
        """Whether any range randomises anything."""
        return any(getattr(self, f) != (1.0, 1.0) for f in FACTORS) or \
            any(getattr(self, s) > 0.0 for s in SCALARS)

    def as_dict(self) -> dict[str, Any]:
        """The ranges by name (factor ranges as [low, high] lists)."""
        out: dict[str, Any] = {f: list(getattr(self, f)) for f in FACTORS}
        out.update({s: getattr(self, s) for s in SCALARS})
        return out


DEFAULT = Randomization(mass=(0.8, 1.2), friction=(0.8, 1.2), strength=(0.8, 1.2),
                        pose_noise=0.005, yaw_noise=0.005, range_noise=0.005,
                        box_noise=0.005, box_yaw_noise=0.005, jitter=0.02, yaw_jitter=0.03)
_ALLOWED = "default, off, or NAME:LO-HI / NAME:VALUE items joined by commas, NAME one of " + \
    ", ".join(FACTORS + SCALARS)


def parse_randomization(spec: Any) -> Randomization | None:
    """``randomize=`` as a :class:`Randomization` (None: off); a ValueError naming the
    bad item and what is allowed otherwise. See the module docstring for the forms."""
    if spec is None or spec is False:
        return None
    if isinstance(spec, Randomization):
        return spec if spec.active else None
    if spec is True:
        return DEFAULT
    if isinstance(spec, Mapping):
        items = list(spec.items())
        base = Randomization()
    elif isinstance(spec, str):
        text = spec.strip()
        if text.lower() in _OFF:
            return None
        base = Randomization()
        items = []
        for part in text.split(","):
            part = part.strip()
            if part.lower() == "default":
                base = DEFAULT
                continue
            name, sep, value = part.partition(":")
            if not sep:
                raise ValueError(f"randomize={spec!r}: item {part!r} is not NAME:VALUE; "
                                 f"allowed: {_ALLOWED}")
            items.append((name.strip(), value.strip()))
    else:
        raise ValueError(f"randomize={spec!r} must be a string or a dict; allowed: {_ALLOWED}")
    values: dict[str, Any] = {}
    for name, value in items:
        if name not in FACTORS + SCALARS:
            raise ValueError(f"randomize={spec!r}: unknown range {name!r}; allowed: {_ALLOWED}")
        values[name] = (_factor_range(spec, name, value) if name in FACTORS
                        else _scalar(spec, name, value))
    out = replace(base, **values)
    return out if out.active else None


def _number(spec: Any, name: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"randomize={spec!r}: {name} value {v!r} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"randomize={spec!r}: {name} value {v!r} must be finite")
    return x


def _factor_range(spec: Any, name: str, value: Any) -> tuple[float, float]:
    if isinstance(value, str):
        lo_s, sep, hi_s = value.partition("-")
        parts = [lo_s, hi_s] if sep else [value]
    elif isinstance(value, (list, tuple)):
        parts = list(value)
    else:
        parts = [value]
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2:
        raise ValueError(f"randomize={spec!r}: {name} needs LO-HI factors, got {value!r}")
    lo, hi = (_number(spec, name, p) for p in parts)
    if not 0.0 < lo <= hi:
        raise ValueError(f"randomize={spec!r}: {name} range {lo:g}-{hi:g} must have "
                         "0 < LO <= HI (factors of the nominal value)")
    return lo, hi


def _scalar(spec: Any, name: str, value: Any) -> float:
    x = _number(spec, name, value)
    if x < 0.0:
        raise ValueError(f"randomize={spec!r}: {name}={x:g} must be >= 0 (m or rad)")
    return x


def _entity(name: str) -> str:
    """The entity prefix of a model element's name (``"tb0/wheel"`` -> ``"tb0"``); the
    world's own elements (no prefix) are ``"world"``."""
    head, sep, _ = name.partition("/")
    return head if sep else "world"


class Randomizer:
    """Applies draws of ``ranges`` to ``sim``'s model (module docstring)."""

    def __init__(self, sim: Simulation, ranges: Randomization) -> None:
        self.sim, self.ranges = sim, ranges
        m = sim.model
        self._nominal = {"body_mass": m.body_mass.copy(), "body_inertia": m.body_inertia.copy(),
                         "geom_friction": m.geom_friction.copy(),
                         "actuator_forcerange": m.actuator_forcerange.copy()}
        bodies: dict[str, list[int]] = {}
        for b in range(1, m.nbody):
            e = _entity(m.body(b).name)
            if e != "world" and m.body_mass[b] > 0.0 and m.body_weldid[b] != 0:
                bodies.setdefault(e, []).append(b)
        self._bodies = dict(sorted(bodies.items()))
        geoms: dict[str, list[int]] = {}
        for g in range(m.ngeom):
            geoms.setdefault(_entity(m.geom(g).name), []).append(g)
        self._geoms = dict(sorted(geoms.items()))
        self._actuators = [(m.actuator(a).name, a) for a in range(m.nu)
                           if m.actuator_forcelimited[a]]

    def restore(self) -> None:
        """Put the nominal values back."""
        m = self.sim.model
        for k, v in self._nominal.items():
            getattr(m, k)[:] = v
        mujoco.mj_setConst(m, self.sim.data)

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """Draw every range (in a fixed order) and apply the physical ones to the model
        (nominal restored first) and the noise to the simulation's sensors; returns the
        draw (what :meth:`jitter` and the env's ``infos`` report)."""
        r, m = self.ranges, self.sim.model
        nom = self._nominal
        m.body_mass[:] = nom["body_mass"]
        m.body_inertia[:] = nom["body_inertia"]
        m.geom_friction[:] = nom["geom_friction"]
        m.actuator_forcerange[:] = nom["actuator_forcerange"]
        out: dict[str, Any] = {"ranges": r.as_dict()}
        mass = {}
        for e, ids in self._bodies.items():
            f = float(rng.uniform(*r.mass))
            mass[e] = f
            m.body_mass[ids] *= f
            m.body_inertia[ids] *= f
        out["mass"] = mass
        fric = {}
        for e, ids in self._geoms.items():
            f = float(rng.uniform(*r.friction))
            fric[e] = f
            m.geom_friction[ids, 0] *= f
        out["friction"] = fric
        strength = {}
        for name, a in self._actuators:
            f = float(rng.uniform(*r.strength))
            strength[name] = f
            m.actuator_forcerange[a] *= f
        out["strength"] = strength
        mujoco.mj_setConst(m, self.sim.data)
        noise_seed = int(rng.integers(2**31))
        out["noise"] = {"seed": noise_seed, "pose_xy": r.pose_noise, "pose_yaw": r.yaw_noise,
                        "range": r.range_noise, "box_xy": r.box_noise, "box_yaw": r.box_yaw_noise}
        self.noise = SensorNoise(noise_seed, pose_xy=r.pose_noise, pose_yaw=r.yaw_noise,
                                 range=r.range_noise, box_xy=r.box_noise, box_yaw=r.box_yaw_noise)
        jit = {}
        for prefix, robot in sorted(self.sim.robots.items()):
            if robot.fixed or not hasattr(robot, "set_twist"):
                continue  # only mobile bases start jittered
            dx, dy = (float(v) for v in rng.uniform(-r.jitter, r.jitter, 2))
            dyaw = float(rng.uniform(-r.yaw_jitter, r.yaw_jitter))
            jit[prefix] = [dx, dy, dyaw]
        out["jitter"] = jit
        self.last = out
        return out

    def apply_after_reset(self) -> None:
        """After the env's own reset: set the sensors' noise and jitter the robots' start
        poses by the last draw (then recompute derived state)."""
        sim = self.sim
        sim.noise = self.noise
        moved = False
        for prefix, (dx, dy, dyaw) in self.last["jitter"].items():
            if dx or dy or dyaw:
                x, y, yaw = sim.robot(prefix).pose()
                sim.robot(prefix).set_pose(x + dx, y + dy, yaw + dyaw)
                moved = True
        if moved:
            sim.forward()


__all__ = ["DEFAULT", "FACTORS", "SCALARS", "Randomization", "Randomizer",
           "parse_randomization"]
