"""The motion profiles an X-series servo generates towards a Goal Position.

e-Manual, X series, "Profile Velocity(112)" and "What is the Profile": with the
velocity-based profile, Profile Velocity is the top speed and Profile Acceleration the
acceleration (0 = infinite: a rectangular profile; Profile Velocity 0: a step); with the
time-based profile (Drive Mode bit 2), Profile Velocity is the whole move time t3 in ms and
Profile Acceleration the acceleration time t1 in ms, at most half of t3. A trapezoid too short
to reach its top speed becomes a triangle. Here every profile starts at rest.

Units inside: ticks and seconds.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple


class ProfileType(IntEnum):
    """Moving Status(123) bits 4-5."""

    STEP = 0
    RECTANGULAR = 1
    TRIANGULAR = 2
    TRAPEZOIDAL = 3


class Move(NamedTuple):
    """A move from ``start`` to ``goal`` ticks beginning at ``t0_s``: accelerate for
    ``t_accel_s`` up to ``v_peak`` ticks/s, cruise, decelerate for ``t_accel_s``.

    A named tuple rather than a frozen dataclass: a rig plans one per servo per cycle, and a
    tuple is built several times faster."""

    t0_s: float
    start: float
    goal: float
    v_peak: float  # ticks/s, > 0 (infinite for a step)
    t_accel_s: float
    t_total_s: float
    kind: ProfileType

    @property
    def end_s(self) -> float:
        return self.t0_s + self.t_total_s

    def at(self, t_s: float) -> tuple[float, float]:
        """Position (ticks) and velocity (ticks/s, signed) at time t."""
        direction = 1.0 if self.goal >= self.start else -1.0
        t = t_s - self.t0_s
        if t <= 0:
            return self.start, 0.0
        if t >= self.t_total_s:
            return self.goal, 0.0
        v, ta, total = self.v_peak, self.t_accel_s, self.t_total_s
        a = v / ta if ta > 0 else math.inf
        if t < ta:
            distance, speed = 0.5 * a * t * t, a * t
        elif t <= total - ta:
            distance, speed = 0.5 * v * ta + v * (t - ta), v
        else:
            remaining = total - t
            distance, speed = abs(self.goal - self.start) - 0.5 * a * remaining**2, a * remaining
        return self.start + direction * distance, direction * speed


def plan_velocity_based(t0_s: float, start: float, goal: float, v_max: float, accel: float,
                        kind: ProfileType | None = None) -> Move:
    """Velocity-based profile: top speed v_max (ticks/s; inf = step), acceleration accel
    (ticks/s^2; inf = rectangular). ``kind`` overrides the type reported in Moving Status."""
    # ``kind`` may be ProfileType.STEP, which is 0: test it against None, not for truth.
    distance = abs(goal - start)
    if distance == 0 or math.isinf(v_max):
        return Move(t0_s, start, goal, math.inf, 0.0, 0.0, ProfileType.STEP if kind is None else kind)
    if math.isinf(accel):
        return Move(t0_s, start, goal, v_max, 0.0, distance / v_max,
                    ProfileType.RECTANGULAR if kind is None else kind)
    t_accel = v_max / accel
    if accel * t_accel * t_accel >= distance:  # never reaches v_max
        t_accel = math.sqrt(distance / accel)
        return Move(t0_s, start, goal, accel * t_accel, t_accel, 2 * t_accel,
                    ProfileType.TRIANGULAR if kind is None else kind)
    cruise = (distance - accel * t_accel * t_accel) / v_max
    return Move(t0_s, start, goal, v_max, t_accel, 2 * t_accel + cruise,
                ProfileType.TRAPEZOIDAL if kind is None else kind)


def plan_time_based(t0_s: float, start: float, goal: float, t_total_s: float, t_accel_s: float,
                    v_limit: float) -> Move:
    """Time-based profile: arrive after t_total_s (0 = step), accelerating for t_accel_s
    (capped at half the total). If the servo cannot go that fast (v_limit, ticks/s), the move
    takes longer with the same shape, as a real motor saturates."""
    distance = abs(goal - start)
    if distance == 0 or t_total_s <= 0:
        return Move(t0_s, start, goal, math.inf, 0.0, 0.0, ProfileType.STEP)
    t_accel_s = min(t_accel_s, t_total_s / 2)
    v_peak = distance / (t_total_s - t_accel_s)
    if v_peak > v_limit:
        scale = v_peak / v_limit
        t_total_s, t_accel_s, v_peak = t_total_s * scale, t_accel_s * scale, v_limit
    if t_accel_s == 0:
        kind = ProfileType.RECTANGULAR
    elif math.isclose(t_accel_s * 2, t_total_s):
        kind = ProfileType.TRIANGULAR
    else:
        kind = ProfileType.TRAPEZOIDAL
    return Move(t0_s, start, goal, v_peak, t_accel_s, t_total_s, kind)
