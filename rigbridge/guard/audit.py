"""What the guard says about what it did: the reasons it names and one intervention."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

# Reasons, as the audit and the summary name them.
LIMIT = "effective limit"
INFEASIBLE = "no feasible range"
VELOCITY = "velocity limit"
ACCELERATION = "acceleration limit"
PATH = "path envelope"
CALIBRATED = "calibrated range"
SERVO_LIMIT = "servo position limit"


@dataclass(frozen=True)
class Intervention:
    """The guard changed what was asked: which Dof, from what to what, and why."""

    t_s: float
    dof: str
    asked: float
    given: float
    reason: str
    why: str | Callable[[], str] = ""  # the detail, or how to write it: most are counted, never read

    @property
    def detail(self) -> str:
        """What exactly held the Dof back, in words ("" where the reason says it all)."""
        return self.why() if callable(self.why) else self.why

    def __str__(self) -> str:
        text = f"t={self.t_s:.3f} s {self.dof}: asked {self.asked:.3f}, gave {self.given:.3f} ({self.reason}"
        return text + (f": {self.detail})" if self.detail else ")")
