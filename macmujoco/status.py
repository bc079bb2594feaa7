"""Termination status of a macro-action and the outcome a controller reports (shared by
controllers and environments), and the integer codes the environments' ``infos`` carry.

``infos[agent]["mac_status"]`` is a :data:`STATUS_NAMES` index and
``infos[agent]["mac_reason"]`` a :data:`REASON_NAMES` index, so that any tensor library
takes every ``infos`` entry as it is. :func:`describe_status`, :func:`describe_reason`
and :func:`describe` give the names back; the full reason in words is
``env.reason(agent)``. Codes are only ever appended, never renumbered.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum
from typing import Any, NamedTuple


class Status(str, Enum):
    """How a macro-action ended; ``.value`` is its name, :attr:`code` the integer that
    ``infos[agent]["mac_status"]`` carries."""

    IDLE = "idle"  # no macro-action yet (episode start)
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    TIMED_OUT = "timed_out"

    @property
    def done(self) -> bool:
        return self in (Status.SUCCEEDED, Status.FAILED, Status.TIMED_OUT)

    @property
    def code(self) -> int:
        """The integer code of ``infos[agent]["mac_status"]`` (index in STATUS_NAMES)."""
        return STATUS_CODES[self]


#: ``STATUS_NAMES[code]``: the name of status code ``code`` (``Status(name)``)
STATUS_NAMES: tuple[str, ...] = tuple(s.value for s in Status)
#: Status -> its integer code
STATUS_CODES: dict[Status, int] = {s: k for k, s in enumerate(Status)}

#: how the reason of a macro-action that failed because its robot can no longer act
#: begins: the base tipped over, the robot left the arena, the arm lost its grasp of
#: the object it carried (:attr:`Outcome.fault`)
FAULTS = ("tipped over", "left the arena", "lost grasp")
#: how the reason of a macro-action ended by an unstable simulation begins
UNSTABLE = "simulation unstable"

#: ``REASON_NAMES[code]``: the class of reason code ``code``
#: (``infos[agent]["mac_reason"]``). 0-4 follow the status (a FAILED reason of no
#: class below is "failed"); 5-13 are the classes of FAILED reasons.
REASON_NAMES: tuple[str, ...] = (
    "episode start",            # 0  IDLE
    "running",                  # 1  RUNNING
    "succeeded",                # 2  SUCCEEDED
    "timed out",                # 3  TIMED_OUT
    "failed",                   # 4  FAILED, none of the classes below
    "tipped over",              # 5  FAULTS[0]
    "left the arena",           # 6  FAULTS[1]
    "lost grasp",               # 7  FAULTS[2]
    UNSTABLE,                   # 8  the physics diverged
    "blocked",                  # 9  blocked or stalled (a teammate, an obstacle)
    "hit an obstacle",          # 10 a wall, the boundary, a box's side
    "pushed the big box alone",  # 11 Box Pushing
    "target never seen",        # 12 Capture Target
    "handover failed",          # 13 Warehouse: nobody waiting, nothing on the table
)
_BY_STATUS = {Status.IDLE: 0, Status.RUNNING: 1, Status.SUCCEEDED: 2, Status.TIMED_OUT: 3}
#: (code, test on the reason's words) of the FAILED classes, tried in order
_FAILED_CLASSES: tuple[tuple[int, Any], ...] = (
    (5, lambda t: t.startswith(FAULTS[0])),
    (6, lambda t: t.startswith(FAULTS[1])),
    (7, lambda t: t.startswith(FAULTS[2])),
    (8, lambda t: t.startswith(UNSTABLE)),
    (11, lambda t: "big box alone" in t),
    (9, lambda t: t.startswith(("blocked", "stalled")) or "blocked by" in t),
    (10, lambda t: t.startswith("hit ")),
    (12, lambda t: "never seen" in t),
    (13, lambda t: "not waiting" in t or "empty table" in t or "no tool on" in t),
)
_REASON_CACHE: dict[tuple[Status, str], int] = {}
_CACHE_MAX = 4096


def reason_code(status: Status, reason: str) -> int:
    """The :data:`REASON_NAMES` code of a macro-action's ``status`` and ``reason``."""
    key = (status, reason)
    code = _REASON_CACHE.get(key)
    if code is not None:
        return code
    code = _BY_STATUS.get(status)
    if code is None:
        code = next((c for c, test in _FAILED_CLASSES if test(reason)), 4)
    if len(_REASON_CACHE) >= _CACHE_MAX:
        _REASON_CACHE.clear()
    _REASON_CACHE[key] = code
    return code


def _name(names: tuple[str, ...], what: str, code: Any) -> str:
    try:
        k = int(code)
    except (TypeError, ValueError):
        raise ValueError(f"{what} code {code!r} is not an integer") from None
    if not 0 <= k < len(names) or k != code:
        raise ValueError(f"unknown {what} code {code!r}; codes are 0..{len(names) - 1} "
                         f"({', '.join(names)})")
    return names[k]


def describe_status(code: Any) -> str:
    """The name (``"running"``, ``"succeeded"``, ...) of ``infos[agent]["mac_status"]``
    (an int, NumPy or 0-d tensor integer)."""
    return _name(STATUS_NAMES, "status", code)


def describe_reason(code: Any) -> str:
    """The reason class (``"blocked"``, ``"tipped over"``, ...) of
    ``infos[agent]["mac_reason"]``."""
    return _name(REASON_NAMES, "reason", code)


def describe(info: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of one agent's ``infos`` entry with ``mac_status`` and ``mac_reason`` as
    their names (for printing and logs)."""
    out = dict(info)
    if "mac_status" in out:
        out["mac_status"] = describe_status(out["mac_status"])
    if "mac_reason" in out:
        out["mac_reason"] = describe_reason(out["mac_reason"])
    return out


class Outcome(NamedTuple):
    """How a macro-action stands, as its controller reports it (the value of
    ``Controller.update``, ``poll`` and ``interrupt``, and of ``Simulation.run_tick`` per
    controller): the environment reads this, never the controller's internals."""

    status: Status
    #: why, in words (``env.reason(agent)``; its class: ``infos[agent]["mac_reason"]``)
    reason: str
    #: whether it ended in a way the task penalises (Box Pushing: a hit)
    penalty: bool = False

    @property
    def done(self) -> bool:
        return self.status.done

    @property
    def fault(self) -> str | None:
        """The fault (one of :data:`FAULTS`) when it FAILED for one, else None."""
        if self.status is not Status.FAILED:
            return None
        for f in FAULTS:
            if self.reason.startswith(f):
                return f
        return None
