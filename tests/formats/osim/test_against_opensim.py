"""rigbridge's import of .osim files against OpenSim itself, at random postures.

For each model, 25 random postures (fixed seed): every independent coordinate (neither locked
nor set by a CoordinateCouplerConstraint) gets a uniform random value inside its OpenSim range;
each coupled coordinate gets its constraint's own value (OpenSim's function times the scale
factor), so that OpenSim's state satisfies the constraints exactly; locked coordinates stay at
their defaults. The same coordinate values pose the rigbridge body (through
``OsimImport.coordinates``), and every body's frame from rigbridge must match
``Body.getTransformInGround`` from OpenSim: rotation entries to 1e-9, origins to 1e-6 mm.

tests/formats/osim/test_opensim_poses.py makes the same comparison against poses OpenSim
wrote beforehand (tests/data/osim/opensim_poses.csv), so it runs where OpenSim is not installed.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

opensim = pytest.importorskip(
    "opensim",
    reason="the optional check against OpenSim itself needs its Python bindings: pip install -e '.[opensim]'",
)

from rigbridge.formats.osim import import_osim  # noqa: E402
from tests.conftest import REFERENCE  # noqa: E402

OPENSIM_MODELS = REFERENCE / "opensim"
FIXTURES = Path(__file__).resolve().parents[2] / "data" / "osim"
POSTURES = 25
SEED = 20161
ROTATION_TOLERANCE = 1e-9  # max abs difference of rotation matrix entries
POSITION_TOLERANCE_MM = 1e-6
# OpenSim 4.6 converts a 3.x (Version 30000) file to its 4.x form by writing the joint offsets into
# new PhysicalOffsetFrames rounded to 6 significant digits (a location_in_parent of -0.070712345678
# becomes -0.0707123), while rigbridge reads the numbers as the file writes them; so in the 3.x
# layout the two agree only to about 1e-5 m-equivalent. (The fixtures here use numbers of at most
# 6 digits, so they in fact agree as closely as their 4.x twins.)
ROUNDED_ROTATION_TOLERANCE = 1e-5
ROUNDED_POSITION_TOLERANCE_MM = 1e-2
# Clip ranges that mean "no limit" (OpenSim writes +-99999.9) to half a turn either way, and
# translations to a metre (only a root's are wider: gait2392's pelvis_tx is -5..5 m).
MAX_ROTATION = math.pi
MAX_TRANSLATION_M = 1.0


@dataclass(frozen=True)
class Case:
    id: str
    path: Path
    joints: list[str] | None = None
    root: str = "ground"  # the OpenSim body that is rigbridge's root frame
    rounded: bool = False  # a 3.x file: see ROUNDED_*


CASES = [
    Case("Rajagopal2016", OPENSIM_MODELS / "Rajagopal2016.osim"),
    Case("gait2392", OPENSIM_MODELS / "gait2392_thelen2003muscle.osim"),
    Case("wrist", OPENSIM_MODELS / "wrist.osim"),
    Case("functions_40000", FIXTURES / "functions_40000.osim"),
    Case("functions_30000", FIXTURES / "functions_30000.osim", rounded=True),
    Case("gait2392_knee_30000", FIXTURES / "gait2392_knee_30000.osim", rounded=True),
    Case("gait2392_knee_40000", FIXTURES / "gait2392_knee_40000.osim"),
    Case("Rajagopal2016_knee_r", OPENSIM_MODELS / "Rajagopal2016.osim", ["walker_knee_r", "patellofemoral_r"],
         root="femur_r"),
]


class OpenSimModel:
    """One OpenSim model, initialised once: its coordinates, constraints and body transforms."""

    def __init__(self, path: Path):
        self.model = opensim.Model(str(path))
        self.state = self.model.initSystem()
        self.coordinates = {c.getName(): c for c in self.model.getCoordinateSet()}
        self.couplers = []  # (dependent, independent, function, scale factor), in the model's order
        constraints = self.model.getConstraintSet()
        for i in range(constraints.getSize()):
            coupler = opensim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
            if coupler is None:
                continue
            names = coupler.getIndependentCoordinateNames()
            independent = [names.get(k) for k in range(names.getSize())]
            scale = opensim.PropertyHelper.getValueDouble(coupler.getPropertyByName("scale_factor"))
            self.couplers.append((coupler.getDependentCoordinateName(), independent, coupler.getFunction(), scale))
        self.dependent = {d for d, *_ in self.couplers}
        self.locked = {n for n, c in self.coordinates.items() if c.getLocked(self.state)}
        self.defaults = {n: c.getValue(self.state) for n, c in self.coordinates.items()}

    def joint_of(self, coordinate: str) -> str:
        return self.coordinates[coordinate].getJoint().getName()

    def random_coordinates(self, rng: np.random.Generator) -> dict[str, float]:
        """Every coordinate's value (radians, metres): independent ones random in their (clipped)
        ranges, locked ones at their defaults, coupled ones from their constraints."""
        q = {}
        for name, c in self.coordinates.items():
            if name in self.locked:
                q[name] = self.defaults[name]
            elif name not in self.dependent:
                limit = MAX_TRANSLATION_M if c.getMotionType() == opensim.Coordinate.Translational else MAX_ROTATION
                q[name] = float(rng.uniform(max(c.getRangeMin(), -limit), min(c.getRangeMax(), limit)))
        pending = list(self.couplers)
        while pending:  # a dependent may itself drive another constraint
            ready = [p for p in pending if all(i in q for i in p[1])]
            assert ready, f"constraints that wait on each other: {[p[0] for p in pending]}"
            for dependent, independent, function, scale in ready:
                x = opensim.Vector(len(independent), 0.0)
                for k, name in enumerate(independent):
                    x.set(k, q[name])
                q[dependent] = scale * function.calcValue(x)
                pending.remove((dependent, independent, function, scale))
        return q

    def pose(self, q: dict[str, float]) -> dict[str, np.ndarray]:
        """Every body's transform in ground (4x4, metres), and ground's, at coordinate values q."""
        for name, value in q.items():
            if name not in self.locked:
                self.coordinates[name].setValue(self.state, value, False)
        self.model.realizePosition(self.state)
        for name, value in q.items():  # OpenSim took every value as given (nothing clamped)
            assert self.coordinates[name].getValue(self.state) == value, name
        frames = {"ground": np.eye(4)}
        for body in self.model.getBodySet():
            frames[body.getName()] = _matrix(body.getTransformInGround(self.state))
        return frames


def _matrix(transform) -> np.ndarray:
    m = np.eye(4)
    rotation, origin = transform.R(), transform.p()
    for i in range(3):
        for j in range(3):
            m[i, j] = rotation.get(i, j)
        m[i, 3] = origin.get(i)
    return m


@pytest.fixture(scope="module")
def opensim_model(tmp_path_factory):
    """Load each OpenSim model once for the module, with OpenSim quiet and its log nowhere here."""
    for case in CASES:
        if not case.path.exists():
            pytest.fail(f"model missing: {case.path} (the checkout needs ../shared beside it)")
    here = Path.cwd()
    os.chdir(tmp_path_factory.mktemp("opensim"))  # should OpenSim still write opensim.log
    opensim.Logger.removeFileSink()
    opensim.Logger.setLevelString("error")
    loaded: dict[Path, OpenSimModel] = {}

    def load(path: Path) -> OpenSimModel:
        if path not in loaded:
            loaded[path] = OpenSimModel(path)
        return loaded[path]

    try:
        yield load
    finally:
        os.chdir(here)


def largest_differences(case: Case, osim: OpenSimModel) -> tuple[float, str, float, str]:
    """The largest difference of rotation entries and of origins (mm) over the postures, each with
    the posture and body where it is."""
    imported = import_osim(case.path, case.joints)
    joints = None if case.joints is None else set(case.joints)
    if joints is None:
        bodies = {b.getName() for b in osim.model.getBodySet()}
    else:
        bodies = {case.root} | {osim.model.getJointSet().get(j).getChildFrame().findBaseFrame().getName()
                                for j in joints}
    assert bodies <= set(imported.body_frames), f"bodies with no frame: {sorted(bodies - set(imported.body_frames))}"
    mine = [n for n in osim.coordinates if joints is None or osim.joint_of(n) in joints]
    free = [n for n in mine if n not in osim.locked and n not in osim.dependent]
    for name in free:
        assert name in imported.coordinates, f"independent coordinate {name} has no Dof"
        assert not imported.coordinates[name].driven, f"independent coordinate {name} has a driven Dof"
    for name in osim.dependent & set(mine) & set(imported.coordinates):
        assert imported.coordinates[name].driven, f"{name} is set by a constraint, so its Dof is driven"
    rng = np.random.default_rng(SEED)
    worst = {"rotation": (0.0, ""), "origin": (0.0, "")}
    for k in range(POSTURES):
        q = osim.random_coordinates(rng)
        expected = osim.pose(q)
        to_root = _rigid_inverse(expected[case.root])
        frames = imported.frames_at({name: q[name] for name in free})
        for name in sorted(bodies):
            want = to_root @ expected[name]
            got = frames[name]
            for kind, difference in (("rotation", np.abs(got[:3, :3] - want[:3, :3]).max()),
                                     ("origin", np.abs(got[:3, 3] - 1000.0 * want[:3, 3]).max())):
                if difference > worst[kind][0]:
                    worst[kind] = (float(difference), f"posture {k}, body {name}")
    return *worst["rotation"], *worst["origin"]


def _rigid_inverse(m: np.ndarray) -> np.ndarray:
    inverse = np.eye(4)
    inverse[:3, :3] = m[:3, :3].T
    inverse[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inverse


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_body_frames_match_opensim(case, opensim_model):
    rotation, rotation_at, origin, origin_at = largest_differences(case, opensim_model(case.path))
    rotation_tolerance = ROUNDED_ROTATION_TOLERANCE if case.rounded else ROTATION_TOLERANCE
    position_tolerance = ROUNDED_POSITION_TOLERANCE_MM if case.rounded else POSITION_TOLERANCE_MM
    assert rotation < rotation_tolerance, f"{case.id}: rotation entries differ by {rotation:.3g} ({rotation_at})"
    assert origin < position_tolerance, f"{case.id}: origins differ by {origin:.3g} mm ({origin_at})"
