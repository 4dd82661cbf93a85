"""One posture's resolution (``PosturePlan``) as straight-line Python, generated once per body.

Walking the plan's steps (rigbridge.model.plan) one by one cost, per Dof, a generator step, a
tuple unpacked and a loop over its Modifiers. Here the steps are written out once as the source
of a function, in ``Body.resolve``'s dependency order and with its IEEE operations in its
order: a static limit is a constant, a Modifier's bound a call of its scalar curve, a Coupling a
call of its curve, so the results are the batch path's to the last bit (tests/model/test_plan.py).

``run`` is the whole resolution (``by_param``, ``clamp`` and ``every_param`` stay arguments);
the guard's and the rig's questions each get a function that resolves only what they read:
``values`` (the measured posture), ``inside`` (a posture within the limits), ``within`` (the
servos' Dofs of a rounded posture) and ``segment`` (the samples of a straight move).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from rigbridge.generated import compile_function, constant

if TYPE_CHECKING:
    from rigbridge.model.plan import _DofStep

Lists = tuple[list[float], list[float], list[float], list[float], bool]  # values, params, lower, upper, all within
Resolver = Callable[[Sequence[float], Sequence[bool], bool, bool], Lists]
Inside = Callable[[Sequence[float], float], bool]
ValuesOf = Callable[[Sequence[float]], list[float]]
Within = Callable[[Sequence[float]], bool]
Segment = Callable[[Sequence[float], Sequence[float], float], "bool | None"]


def _step_lines(steps: Sequence[_DofStep], param_read: frozenset[int], names: dict[str, object], mode: str,
                needed: frozenset[int] | None = None, checked: frozenset[int] | None = None) -> list[str]:
    """Each Dof resolved in turn into ``lo``, ``hi``, ``v`` and the locals ``v<i>``, ``p<i>``
    that later Dofs read.

    ``mode`` "run": ``Body.resolve`` whole, into lists. "values": its values alone, by value
    and unclamped (a range only where a parameter is read). "inside": by value, unclamped, only
    the parameters read, and a return of False as soon as a Dof lies outside its range widened
    by ``tolerance``. "segment": "inside" at the posture ``s<i> + f * m<i>``, for the
    ``needed`` Dofs only, comparing the ``checked`` ones. "within": the ``needed`` Dofs by
    value, unclamped, and each ``checked`` Dof's number in the posture compared with its range.
    """
    lines: list[str] = []
    pad = "        " if mode == "segment" else "    "
    # What the needed Dofs read: "within" resolves no value that nothing reads.
    read_by = {b.source for step in steps for b in step.bounds} | {step.drive.source for step in steps if step.drive}

    def evaluate(at: Callable[[float], float], x: str, out: str) -> list[str]:
        """``out = at(x)``: the curve's own lines where it writes them (no call), else a call."""
        key = f"c{len(names)}"
        lines = getattr(getattr(at, "__self__", None), "at_source", lambda *_: None)(x, out, names, key)
        if lines is not None:
            return lines
        names[key] = at
        return [f"{out} = {key}({x})"]

    def read(source: int, reads_param: bool) -> str:
        return f"{'p' if reads_param else 'v'}{source}"

    for i, low, high, bounds, drive in steps:
        if needed is not None and i not in needed:
            continue
        out = []
        limited = mode != "values" or i in param_read  # "values" needs a range only for a parameter
        if limited:
            out += [f"lo = {constant(low)}", f"hi = {constant(high)}"]
        for source, reads_param, min_at, max_at in bounds if limited else ():
            x = read(source, reads_param)
            # NaN-propagating, as np.maximum and np.minimum (Python's max() and min() keep or drop
            # a NaN depending on argument order).
            if min_at is not None:
                out += [*evaluate(min_at, x, "b"), "lo = b if b > lo or b != b else lo"]
            if max_at is not None:
                out += [*evaluate(max_at, x, "b"), "hi = b if b < hi or b != b else hi"]
        if mode == "within" and i not in read_by:
            out += [f"if not lo <= requests[{i}] <= hi:", "    return False"]
            lines += [pad + line for line in out]
            continue
        if drive is not None:
            out += evaluate(drive.curve_at, read(drive.source, drive.reads_param), "v")
        elif mode in ("inside", "values", "within"):
            out.append(f"v = float(requests[{i}])")
        elif mode == "segment":  # the sample's value, as ``start + f * (end - start)`` gives it
            out.append(f"v = float(s{i} + f * m{i})")
        else:
            out += [f"if by_param[{i}]:",
                    f"    v = lo + float(requests[{i}]) * (hi - lo) if lo <= hi else NAN",
                    "else:",
                    f"    v = float(requests[{i}])"]
        if mode == "run":
            out += ["if clamp:", "    v = (lo if v < lo else hi if v > hi else v) if lo <= hi else NAN"]
        param = "(v - lo) / (hi - lo) if hi - lo > 0 else 0.0"  # Dof.value_to_param: 0 over an empty or point range
        if i in param_read:
            out.append(f"p{i} = {param}")
        elif mode == "run":
            out.append(f"p{i} = ({param}) if every_param else NAN")
        out.append(f"v{i} = v")
        if mode == "run":
            out += [f"values[{i}] = v", f"params[{i}] = p{i}", f"lower[{i}] = lo", f"upper[{i}] = hi",
                    "if not lo <= v <= hi:", "    within = False"]
        elif mode == "values":
            out.append(f"values[{i}] = v")
        elif mode == "within":
            if i in (checked or ()):  # the posture's own number, for a driven Dof too
                out += [f"if not lo <= requests[{i}] <= hi:", "    return False"]
        elif checked is None or i in checked:
            out += ["if not lo - tolerance <= v <= hi + tolerance:", "    return False"]
        lines += [pad + line for line in out]
    return lines


def resolver_source(steps: Sequence[_DofStep], n_dofs: int, param_read: frozenset[int]) -> tuple[str, dict]:
    """The source of ``run(requests, by_param, clamp, every_param)`` and the globals it reads;
    ``run`` gives the four lists and whether every value lies within its range."""
    names: dict[str, object] = {}
    lines = ["def run(requests, by_param, clamp, every_param):",
             f"    values = [NAN] * {n_dofs}", f"    params = [NAN] * {n_dofs}",
             f"    lower = [NAN] * {n_dofs}", f"    upper = [NAN] * {n_dofs}", "    within = True"]
    lines += _step_lines(steps, param_read, names, "run")
    lines.append("    return values, params, lower, upper, within")
    return "\n".join(lines) + "\n", names


def values_source(steps: Sequence[_DofStep], n_dofs: int, param_read: frozenset[int]) -> tuple[str, dict]:
    """The source of ``values(requests)``: ``run``'s values by value, unclamped, and nothing else."""
    names: dict[str, object] = {}
    lines = ["def values(requests):", f"    values = [NAN] * {n_dofs}"]
    lines += _step_lines(steps, param_read, names, "values")
    lines.append("    return values")
    return "\n".join(lines) + "\n", names


def inside_source(steps: Sequence[_DofStep], param_read: frozenset[int]) -> tuple[str, dict]:
    """The source of ``inside(requests, tolerance)``: ``run``'s values and limits by value,
    unclamped, compared Dof by Dof as they are resolved (no lists, the first outside ends it)."""
    names: dict[str, object] = {}
    lines = ["def inside(requests, tolerance):"]
    lines += _step_lines(steps, param_read, names, "inside")
    lines.append("    return True")
    return "\n".join(lines) + "\n", names


def _needed(steps: Sequence[_DofStep], checked: frozenset[int]) -> frozenset[int]:
    """The Dofs resolving the ``checked`` ones reads: they and their sources, all the way up."""
    needed = set(checked)
    for i, _, _, bounds, drive in reversed(steps):  # sources come before what reads them
        if i in needed:
            needed.update(b.source for b in bounds)
            if drive is not None:
                needed.add(drive.source)
    return frozenset(needed)


def within_source(steps: Sequence[_DofStep], param_read: frozenset[int], checked: frozenset[int]) -> tuple[str, dict]:
    """The source of ``within(posture)``: whether each ``checked`` Dof's number in ``posture``
    lies within the effective limits ``limits(posture)`` gives it (True or False, no lists)."""
    names: dict[str, object] = {}
    lines = ["def within(requests):"]
    lines += _step_lines(steps, param_read, names, "within", _needed(steps, checked), checked)
    lines.append("    return True")
    return "\n".join(lines) + "\n", names


def segment_source(steps: Sequence[_DofStep], param_read: frozenset[int], checked: frozenset[int], *,
                   sample_step: float, most_samples: int, at_once: int, box_span: float,
                   box_tolerance: float) -> tuple[str, dict]:
    """The source of ``segment(start, end, tolerance)``: whether every sample of the straight
    move ``start -> end`` is ``inside``, with the guard's samples (``Guard._samples``: one
    every ``sample_step`` of the largest move, 2 to ``most_samples``, np.linspace's fractions
    and arithmetic), comparing only the ``checked`` Dofs and resolving only what they read.

    None where that shortcut does not hold: more than ``at_once`` samples, a move that is not
    finite, a ``tolerance`` below
    ``box_tolerance``, or a Dof in a box (a static range, no Coupling) with an end outside its
    range or beyond +-``box_span`` (inside it, such a Dof stays inside along the move to within
    rounding, far below the tolerance).
    """
    names: dict[str, object] = {}
    lines = ["def segment(start, end, tolerance):", f"    if tolerance < {constant(box_tolerance)}:",
             "        return None", "    span = 0.0"]
    for i, *_ in steps:
        lines += [f"    s{i} = start[{i}]", f"    m{i} = end[{i}] - s{i}", f"    a = abs(m{i})",
                  "    if a > span or a != a:", "        span = a"]  # np.max of the moves, NaN kept
    lines += ["    if not span < INF:", "        return None",  # an infinite or NaN move: numpy's ceil, not math's
              f"    count = int(min({most_samples}, max(2, math.ceil(span / {constant(sample_step)}) + 1)))",
              f"    if count > {at_once}:", "        return None"]
    for i, low, high, bounds, drive in steps:
        if not bounds and drive is None:
            lo, hi = constant(max(low, -box_span)), constant(min(high, box_span))
            lines += [f"    e = s{i} + m{i}", f"    if not ({lo} <= s{i} <= {hi} and {lo} <= e <= {hi}):",
                      "        return None"]
    lines += ["    final = count - 1", "    step = 1.0 / final", "    for k in range(count):",
              "        f = k * step if k < final else 1.0"]  # np.linspace: k * step, the last exactly 1
    lines += _step_lines(steps, param_read, names, "segment", _needed(steps, checked), checked)
    lines.append("    return True")
    return "\n".join(lines) + "\n", names


def _compiled(source: str, names: dict[str, object], name: str) -> Callable[..., Any]:
    return compile_function(source, name, names, f"posture plan: {name}")


def compile_resolver(steps: Sequence[_DofStep], n_dofs: int, param_read: frozenset[int]) -> Resolver:
    run: Resolver = _compiled(*resolver_source(steps, n_dofs, param_read), "run")
    return run


def compile_values(steps: Sequence[_DofStep], n_dofs: int, param_read: frozenset[int]) -> ValuesOf:
    values: ValuesOf = _compiled(*values_source(steps, n_dofs, param_read), "values")
    return values


def compile_inside(steps: Sequence[_DofStep], param_read: frozenset[int]) -> Inside:
    inside: Inside = _compiled(*inside_source(steps, param_read), "inside")
    return inside


def compile_within(steps: Sequence[_DofStep], param_read: frozenset[int], checked: frozenset[int]) -> Within:
    within: Within = _compiled(*within_source(steps, param_read, checked), "within")
    return within


def compile_segment(steps: Sequence[_DofStep], param_read: frozenset[int], checked: frozenset[int],
                    **sampling: Any) -> Segment:
    segment: Segment = _compiled(*segment_source(steps, param_read, checked, **sampling), "segment")
    return segment
