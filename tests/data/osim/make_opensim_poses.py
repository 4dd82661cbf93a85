"""Write opensim_poses.csv: OpenSim's own body transforms at random postures of two fixtures.

Run it with a Python that has the OpenSim 4.6 bindings (rigbridge is not needed):

    python tests/data/osim/make_opensim_poses.py

For functions_40000.osim and gait2392_knee_40000.osim, 10 random postures each (fixed seed):
every independent coordinate (neither locked nor set by a CoordinateCouplerConstraint) uniform
in its range (ranges clipped to +-pi rad and +-1 m), each coupled coordinate set to its
constraint's value (OpenSim's function times the scale factor) so that the state satisfies the
constraints exactly, locked ones left at their defaults; then one row per body: the model file,
the posture index, the independent coordinates as ``name=value;...`` (radians, metres), the body
and its transform in ground (R row-major, then p in metres), all numbers as repr() writes them.
tests/formats/osim/test_opensim_poses.py poses rigbridge's imports from these rows, so the
comparison with OpenSim runs where OpenSim is not installed (test_against_opensim.py makes it
live where it is).
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import opensim

HERE = Path(__file__).resolve().parent
OUT = HERE / "opensim_poses.csv"
MODELS = ["functions_40000.osim", "gait2392_knee_40000.osim"]
POSTURES = 10
SEED = 4046
MAX_ROTATION = math.pi  # ranges that mean "no limit" (+-99999.9)
MAX_TRANSLATION_M = 1.0  # translations (only a root's, a pelvis or FreeJoint, are wider)
COLUMNS = ["model", "posture", "coordinates", "body",
           "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22", "px", "py", "pz"]


def couplers(model):
    """(dependent, independent names, function, scale factor) of each CoordinateCouplerConstraint."""
    found = []
    constraints = model.getConstraintSet()
    for i in range(constraints.getSize()):
        coupler = opensim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
        if coupler is None:
            continue
        names = coupler.getIndependentCoordinateNames()
        scale = opensim.PropertyHelper.getValueDouble(coupler.getPropertyByName("scale_factor"))
        found.append((coupler.getDependentCoordinateName(), [names.get(k) for k in range(names.getSize())],
                      coupler.getFunction(), scale))
    return found


def random_coordinates(coordinates, state, constraints, rng):
    """(all coordinate values, the independent ones): radians and metres."""
    dependent = {d for d, *_ in constraints}
    q, independent = {}, {}
    for name, c in coordinates.items():
        if c.getLocked(state):
            q[name] = c.getValue(state)
        elif name not in dependent:
            limit = MAX_TRANSLATION_M if c.getMotionType() == opensim.Coordinate.Translational else MAX_ROTATION
            q[name] = independent[name] = float(rng.uniform(max(c.getRangeMin(), -limit),
                                                            min(c.getRangeMax(), limit)))
    pending = list(constraints)
    while pending:  # a dependent may itself drive another constraint
        ready = [p for p in pending if all(i in q for i in p[1])]
        if not ready:
            raise SystemExit(f"constraints that wait on each other: {[p[0] for p in pending]}")
        for entry in ready:
            dependent_name, names, function, scale = entry
            x = opensim.Vector(len(names), 0.0)
            for k, name in enumerate(names):
                x.set(k, q[name])
            q[dependent_name] = scale * function.calcValue(x)
            pending.remove(entry)
    return q, independent


def rows_of(file_name: str, rng: np.random.Generator):
    model = opensim.Model(str(HERE / file_name))
    state = model.initSystem()
    coordinates = {c.getName(): c for c in model.getCoordinateSet()}
    constraints = couplers(model)
    for k in range(POSTURES):
        q, independent = random_coordinates(coordinates, state, constraints, rng)
        for name, value in q.items():
            if not coordinates[name].getLocked(state):
                coordinates[name].setValue(state, value, False)
        model.realizePosition(state)
        for name, value in q.items():
            assert coordinates[name].getValue(state) == value, f"OpenSim changed {name}"
        text = ";".join(f"{name}={value!r}" for name, value in independent.items())
        for body in model.getBodySet():
            transform = body.getTransformInGround(state)
            rotation, origin = transform.R(), transform.p()
            numbers = [rotation.get(i, j) for i in range(3) for j in range(3)] + [origin.get(i) for i in range(3)]
            yield [file_name, k, text, body.getName(), *(repr(float(v)) for v in numbers)]


def main() -> None:
    opensim.Logger.removeFileSink()  # no opensim.log in the checkout
    opensim.Logger.setLevelString("error")
    rng = np.random.default_rng(SEED)
    rows = []
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as scratch:
        os.chdir(scratch)
        try:
            for file_name in MODELS:
                rows.extend(rows_of(file_name, rng))
        finally:
            os.chdir(here)
    with OUT.open("w", newline="") as f:
        f.write(f"# Generated by OpenSim {opensim.__version__} (its Python bindings) with "
                "tests/data/osim/make_opensim_poses.py; do not edit, run the script again.\n")
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    print(f"wrote {len(rows)} rows to {OUT}")


if __name__ == "__main__":
    main()
