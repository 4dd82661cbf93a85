"""Functions written out as Python source once and run every tick.

The per-tick code (a posture's resolution, the guard's quiet tick, the measured posture) is
written from a body's, a guard's or a rig's own numbers as straight-line source, with every
constant in place and every branch they make impossible left out, and compiled here. The
source is made only from those numbers and from names the caller supplies.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

NAN = math.nan
INF = math.inf


def constant(x: float) -> str:
    """A float as source that reads back as the same float (inf and NaN by name)."""
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INF" if x > 0 else "-INF"
    return repr(float(x))


def compile_function(source: str, name: str, names: dict[str, object], what: str) -> Callable[..., Any]:
    """The function ``name`` defined by ``source``, which reads ``names`` (besides math, NAN and
    INF) as its globals; ``what`` names it in tracebacks."""
    namespace: dict[str, object] = {"math": math, "NAN": NAN, "INF": INF, **names}
    exec(compile(source, f"<rigbridge {what}>", "exec"), namespace)  # source written by rigbridge from numbers
    function = namespace[name]
    if not callable(function):
        raise TypeError(f"{what}: {name} is not a function")
    return function
