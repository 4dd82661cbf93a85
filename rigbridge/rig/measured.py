"""The measured posture of one tick, written out once per rig as straight-line Python.

Each servo's ticks go back through its calibration (``ServoMap.scalar``, a linear map's
numbers written in), an independent Dof a servo measures replaces what was sent, the driven
Dofs follow from that through the body's Couplings (``PosturePlan.values``), a servo on a
driven Dof keeps its own reading, and a passive Dof is unknown (NaN). tests/rig/test_measured.py
holds it to the same steps done one by one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from rigbridge.calibration import Calibration
from rigbridge.generated import compile_function
from rigbridge.model import Body

# (ticks by servo id, the sent values as a list, which it fills) -> every Dof as measured
Measure = Callable[[Mapping[int, int], list[float]], list[float]]


def measure_source(servos: Sequence[tuple[int, int, str]], independent: Sequence[bool], passive: Sequence[int]) -> str:
    """``servos``: per servo, (its Dof's index, its id, its map's to-value expression of ``{x}``)."""
    lines = ["def measure(ticks, requests):"]
    for k, (i, sid, to_value) in enumerate(servos):
        lines.append(f"    m{k} = {to_value.format(x=f'ticks[{sid}]')}")
        if independent[i]:
            lines.append(f"    requests[{i}] = m{k}")
    lines.append("    measured = values(requests)")
    lines += [f"    measured[{i}] = m{k}" for k, (i, _, _) in enumerate(servos)]
    lines += [f"    measured[{i}] = NAN" for i in passive]
    lines.append("    return measured")
    return "\n".join(lines) + "\n"


def compile_measure(body: Body, calibration: Calibration) -> Measure:
    names: dict[str, object] = {"values": body.plan.values}
    servos = [(body.dof_index(s.dof), s.servo_id, s.scalar_source(names, str(k))[1])
              for k, s in enumerate(calibration.servos)]
    independent = [not body.is_driven(n) for n in body.dof_names]
    passive = [i for i, n in enumerate(body.dof_names) if n in calibration.passive]
    measure: Measure = compile_function(measure_source(servos, independent, passive), "measure", names,
                                        "rig: measured posture")
    return measure
