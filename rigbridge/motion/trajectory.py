"""Trajectory: a Motion played on a Body, by linear interpolation between keyframes.

Each Dof interpolates between the keyframes that name it and holds its first and last
keyframe's value outside them; Dofs the motion never names stay at rest. Interpolation runs
in the space the script uses (value or parameter), as the paper's player does.
"""

from __future__ import annotations

import bisect

import numpy as np

from rigbridge.errors import PostureError
from rigbridge.model import Body, Posture, Resolved
from rigbridge.motion.script import Motion


class Trajectory:
    def __init__(self, motion: Motion, body: Body):
        self.motion = motion
        self.body = body
        self._by_param = np.zeros(len(body.dof_names), dtype=bool)
        self._tracks: list[tuple[int, np.ndarray, np.ndarray]] = []
        for name in motion.dof_names:
            index = body.dof_index(name)
            if body.is_driven(name):
                raise PostureError(f"motion {motion.name!r} sets {name!r}, which a Coupling drives")
            is_param = motion.by_param(name)
            source = [(k.time_s, (k.params if is_param else k.values)[name])
                      for k in motion.keyframes if name in (k.params if is_param else k.values)]
            times, targets = (np.array(c) for c in zip(*source))
            self._by_param[index] = is_param
            self._tracks.append((index, times, targets))
        # The same, as plain floats, for one instant at a time (``request_at``, every tick).
        self._rest = body.rest_values.tolist()
        self._flags: list[bool] = self._by_param.tolist()
        # Tracks keyed at the same times (a script's keyframes set every Dof) share one search.
        groups: dict[tuple[float, ...], list[tuple[int, list[float]]]] = {}
        for index, times, targets in self._tracks:
            groups.setdefault(tuple(times.tolist()), []).append((index, targets.tolist()))
        self._track_groups = [(list(times), tracks) for times, tracks in groups.items()]

    @property
    def start_s(self) -> float:
        return self.motion.keyframes[0].time_s

    @property
    def end_s(self) -> float:
        return self.motion.keyframes[-1].time_s

    def requests(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-Dof requests (n, n_dofs) at these times, and which columns are parameters."""
        times_s = np.atleast_1d(np.asarray(times_s, dtype=float))
        out = np.broadcast_to(self.body.rest_values, (len(times_s), len(self.body.dof_names))).copy()
        for index, times, targets in self._tracks:
            out[:, index] = np.interp(times_s, times, targets)
        return out, self._by_param

    def request_at(self, time_s: float) -> tuple[list[float], list[bool]]:
        """``requests`` at one instant, as plain floats (one row, np.interp's arithmetic), and
        the flags of which are parameters (one list, the same every call: do not change it)."""
        out = list(self._rest)
        for times, tracks in self._track_groups:
            _interp_held_into(out, time_s, times, tracks)
        return out, self._flags

    def resolve(self, times_s: np.ndarray) -> Resolved:
        """Everything posture-dependent at many instants, in one vectorized pass."""
        return self.body.resolve(*self.requests(times_s))

    def posture(self, time_s: float) -> Posture:
        requests, by_param = self.requests(np.array([time_s]))
        posture = self.body.posture()
        for index, name in enumerate(self.body.dof_names):
            if self.body.is_driven(name):
                continue
            if by_param[index]:
                posture.set_param(name, float(requests[0, index]))
            else:
                posture.set_value(name, float(requests[0, index]))
        return posture


def _interp_held_into(out: list[float], x: float, xs: list[float], tracks: list[tuple[int, list[float]]]) -> None:
    """``np.interp`` of one number (xs rising) for each track ``(index, ys)`` into ``out[index]``:
    held at the end values outside xs; an exact keyframe time gives its value; between, numpy's
    slope formula, in its order. The position in xs is found once for all the tracks."""
    if x != x:
        for index, _ in tracks:
            out[index] = x
        return
    if x < xs[0] or x > xs[-1]:
        end = 0 if x < xs[0] else -1
        for index, ys in tracks:
            out[index] = ys[end]
        return
    j = bisect.bisect_right(xs, x) - 1
    if j == len(xs) - 1 or xs[j] == x:
        for index, ys in tracks:
            out[index] = ys[j]
        return
    x0, x1 = xs[j], xs[j + 1]
    for index, ys in tracks:
        slope = (ys[j + 1] - ys[j]) / (x1 - x0)
        value = slope * (x - x0) + ys[j]
        if value != value:  # numpy's second try, from the right end of the segment
            value = slope * (x - x1) + ys[j + 1]
            if value != value and ys[j] == ys[j + 1]:
                value = ys[j]
        out[index] = value

