"""rigbridge: drive servo rigs from the anatomy-based joint model of Maciel, Nedel & Freitas.

Public API::

    from rigbridge import data, load_body, load_motion, Trajectory
    knee = load_body(data.path("knee"))
    posture = knee.posture().set_value("femur_tibia.flexion", 30)
    posture.limits("femur_tibia.flexion"), posture.gims()["femur_tibia"]

    from rigbridge import Rig, load_calibration, open_bus
    with open_bus("sim:knee") as bus, Rig.open(knee, load_calibration(data.path("knee_calibration"), knee),
                                               bus, torque=True) as rig:
        rig.command({"femur_tibia.flexion": 45})

The rig and the servo layer (``Rig``, ``Guard``, ``open_bus``, ``ServoBus``, ``load_calibration``)
are imported on first use, so that ``import rigbridge`` stays quick for the model alone.
"""

from __future__ import annotations

__version__ = "0.1.0"

import importlib
from typing import TYPE_CHECKING, Any

from rigbridge import data
from rigbridge.errors import (
    BusError,
    CalibrationError,
    DependencyCycleError,
    FileFormatError,
    GuardError,
    HardwareError,
    InfeasiblePostureError,
    LimitError,
    ModelError,
    PortError,
    PostureError,
    RigbridgeError,
    RigFault,
    ServoTimeout,
)
from rigbridge.formats import load_body, load_motion, save_body, save_motion
from rigbridge.model import (
    Body,
    Constant,
    Coupling,
    Curve,
    Curve3,
    CurveInput,
    Dof,
    DofKind,
    GraphicObject,
    Joint,
    JointType,
    Linear,
    Modifier,
    PiecewiseLinear,
    Polynomial,
    Posture,
    SimmSpline,
    SlidingCurve,
)
from rigbridge.motion import Keyframe, Motion, Trajectory

if TYPE_CHECKING:
    from rigbridge.calibration import Calibration
    from rigbridge.formats.calibration_xml import load_calibration
    from rigbridge.guard import Guard
    from rigbridge.rig import Rig, RunStats
    from rigbridge.servo.bus import ServoBus, open_bus

_ON_FIRST_USE = {
    "Calibration": "rigbridge.calibration",
    "load_calibration": "rigbridge.formats.calibration_xml",
    "Guard": "rigbridge.guard",
    "Rig": "rigbridge.rig",
    "RunStats": "rigbridge.rig",
    "ServoBus": "rigbridge.servo.bus",
    "open_bus": "rigbridge.servo.bus",
}


def __getattr__(name: str) -> Any:
    module = _ON_FIRST_USE.get(name)
    if module is None:
        raise AttributeError(f"module 'rigbridge' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once is enough
    return value


__all__ = [
    "Body",
    "BusError",
    "Calibration",
    "CalibrationError",
    "Constant",
    "Coupling",
    "Curve",
    "Curve3",
    "CurveInput",
    "DependencyCycleError",
    "Dof",
    "DofKind",
    "FileFormatError",
    "GraphicObject",
    "Guard",
    "GuardError",
    "HardwareError",
    "InfeasiblePostureError",
    "Joint",
    "JointType",
    "Keyframe",
    "LimitError",
    "Linear",
    "ModelError",
    "Modifier",
    "Motion",
    "PiecewiseLinear",
    "Polynomial",
    "PortError",
    "Posture",
    "PostureError",
    "Rig",
    "RigFault",
    "RigbridgeError",
    "RunStats",
    "ServoBus",
    "ServoTimeout",
    "SimmSpline",
    "SlidingCurve",
    "Trajectory",
    "__version__",
    "data",
    "load_body",
    "load_calibration",
    "load_motion",
    "open_bus",
    "save_body",
    "save_motion",
]
