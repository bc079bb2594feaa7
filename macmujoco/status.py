"""Termination status of a macro-action and the outcome a controller reports (shared by
controllers and environments)."""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple


class Status(str, Enum):
    """How a macro-action ended; ``.value`` is the string reported in ``infos``."""

    IDLE = "idle"  # no macro-action yet (episode start)
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    TIMED_OUT = "timed_out"

    @property
    def done(self) -> bool:
        return self in (Status.SUCCEEDED, Status.FAILED, Status.TIMED_OUT)


#: how the reason of a macro-action that failed because its robot can no longer act
#: begins: the base tipped over, the robot left the arena, the arm lost its grasp of
#: the object it carried (:attr:`Outcome.fault`)
FAULTS = ("tipped over", "left the arena", "lost grasp")


class Outcome(NamedTuple):
    """How a macro-action stands, as its controller reports it (the value of
    ``Controller.update``, ``poll`` and ``interrupt``, and of ``Simulation.run_tick`` per
    controller): the environment reads this, never the controller's internals."""

    status: Status
    #: why, in words (``infos[agent]["mac_reason"]``)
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
