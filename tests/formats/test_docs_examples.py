"""The examples in docs/*.md stay true.

Every ```xml block on a documentation page is a whole body, motion or calibration file: it is
loaded as one, and what the page says about it is checked here. Fragments of files are fenced as ```text. The
error lines the pages quote are reproduced from the mistakes they describe, and the ```python
blocks are run.
"""

from __future__ import annotations

import contextlib
import io
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from rigbridge import data
from rigbridge.errors import FileFormatError, PostureError
from rigbridge.formats import load_body, load_motion, save_body
from rigbridge.formats.calibration_xml import calibration_to_xml, load_calibration, save_calibration
from rigbridge.formats.osim import import_osim
from rigbridge.model import Body, Dof
from rigbridge.motion import Motion, Trajectory
from tests.conftest import REFERENCE

DOCS = Path(__file__).resolve().parents[2] / "docs"
PAGES = sorted(DOCS.glob("*.md"))
SAFE = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False)


@dataclass(frozen=True)
class Block:
    """One fenced block of a page: its language, text and where it starts."""

    page: str
    line: int
    language: str
    text: str

    def __str__(self) -> str:
        return f"{self.page}:{self.line}"

    @property
    def root(self) -> etree._Element:
        return etree.fromstring(self.text.encode(), SAFE)

    @property
    def name(self) -> str | None:
        """What tells the page's examples apart: a body's or motion's name, a calibration's body."""
        return self.root.get("body") if self.root.tag == "calibration" else self.root.get("name")

    @property
    def file_name(self) -> str:
        """The name the pages save an example under: its name attribute plus .xml, or for a
        calibration, the body's name plus .cal.xml."""
        if self.root.tag == "calibration":
            return f"{self.name}.cal.xml"
        return f"{self.name}.xml"


def fenced_blocks(page: Path) -> list[Block]:
    blocks: list[Block] = []
    opened: tuple[int, str] | None = None
    lines: list[str] = []
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), start=1):
        if opened is None:
            if line.startswith("```"):
                opened, lines = (number, line[3:].strip()), []
        elif line.strip() == "```":
            blocks.append(Block(page.name, opened[0], opened[1], "\n".join(lines) + "\n"))
            opened = None
        else:
            lines.append(line)
    assert opened is None, f"{page.name}:{opened[0]}: a fenced block is never closed"
    return blocks


BLOCKS = [b for page in PAGES for b in fenced_blocks(page)]
XML_BLOCKS = [b for b in BLOCKS if b.language == "xml"]
PYTHON_BLOCKS = [b for b in BLOCKS if b.language == "python"]


def xml_block(page: str, root_tag: str, name: str) -> Block:
    found = [b for b in XML_BLOCKS if b.page == page and b.root.tag == root_tag and b.name == name]
    assert len(found) == 1, f"{page} should have one <{root_tag} name={name!r}> example"
    return found[0]


def write_examples(directory: Path) -> None:
    """Save every example under the name the pages give it, side by side (as users would).

    A block that is not well-formed is left out here; its own test reports it.
    """
    for block in XML_BLOCKS:
        try:
            name = block.file_name
        except etree.XMLSyntaxError:
            continue
        (directory / name).write_text(block.text, encoding="utf-8")


def body_of(motion_path: Path, reference: str) -> Body:
    """A motion's body: a file next to it, else a bundled body, as the motion page says."""
    beside = motion_path.parent / reference
    if beside.exists():
        return load_body(beside)
    assert reference in data.BODIES, f"{motion_path.name}: no body {reference!r} beside it or bundled"
    return load_body(data.path(reference))


def body_of_calibration(path: Path, name: str) -> Body:
    """A calibration's body: an example body of that name beside it, else the bundled one."""
    beside = path.parent / f"{name}.xml"
    if beside.exists():
        return load_body(beside)
    assert name in data.BODIES, f"{path.name}: no body {name!r} beside it or bundled"
    return load_body(data.path(name))


@pytest.fixture(scope="session")
def opensim_examples(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """What docs/importing-opensim.md starts from and makes: Rajagopal2016.osim and the body
    `rigbridge import-osim` writes from it (its motion and Python block use them)."""
    folder = tmp_path_factory.mktemp("opensim_examples")
    shutil.copy(REFERENCE / "opensim" / "Rajagopal2016.osim", folder)
    knee = import_osim(folder / "Rajagopal2016.osim", ["walker_knee_r", "patellofemoral_r"], "rajagopal_knee")
    save_body(knee.body, folder / "rajagopal_knee.xml")
    return folder


@pytest.fixture
def examples(tmp_path: Path, opensim_examples: Path) -> Path:
    for made in opensim_examples.iterdir():
        shutil.copy(made, tmp_path)
    write_examples(tmp_path)
    return tmp_path


@pytest.fixture
def elbow_wrist(examples: Path) -> Body:
    return load_body(examples / xml_block("body-format.md", "body", "elbow_wrist").file_name)


def test_the_pages_exist_and_carry_their_examples():
    names = {p.name for p in PAGES}
    assert {"index.md", "body-format.md", "motion-format.md"} <= names
    assert any(b.page == "body-format.md" and b.root.tag == "body" for b in XML_BLOCKS)
    assert any(b.page == "motion-format.md" and b.root.tag == "motion" for b in XML_BLOCKS)
    assert any(b.page == "calibration-format.md" and b.root.tag == "calibration" for b in XML_BLOCKS)
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    assert "(body-format.md)" in index and "(motion-format.md)" in index and "(calibration-format.md)" in index


def test_every_example_has_a_file_name_of_its_own():
    names = [b.file_name for b in XML_BLOCKS]
    assert len(names) == len(set(names)), "two examples would be saved under one name"


@pytest.mark.parametrize("block", XML_BLOCKS, ids=str)
def test_xml_block_is_a_whole_file_that_loads(block: Block, examples: Path):
    assert block.root.tag in ("body", "motion", "calibration"), (
        f"{block}: an ```xml block must be a whole body, motion or calibration file; fence fragments as ```text"
    )
    path = examples / block.file_name
    if block.root.tag == "body":
        body = load_body(path)
        assert body.name == block.root.get("name")
        return
    if block.root.tag == "calibration":
        loose = load_calibration(path)
        calibration = load_calibration(path, body_of_calibration(path, loose.body_name))  # every check
        assert calibration == loose
        saved = examples / "saved" / block.file_name
        saved.parent.mkdir(exist_ok=True)
        save_calibration(calibration, saved)
        assert load_calibration(saved) == calibration
        return
    loose = load_motion(path)
    body = body_of(path, loose.body)
    motion = load_motion(path, body)
    assert motion == loose
    # It plays, and every posture it passes through is possible and inside the limits.
    times = np.linspace(motion.keyframes[0].time_s - 1.0, motion.keyframes[-1].time_s + 1.0, 201)
    resolved = Trajectory(motion, body).resolve(times)
    assert resolved.feasible.all()
    assert resolved.within_limits.all()


# ---- what body-format.md says about its example -----------------------------------------------


def test_body_example_dofs_and_parameters(elbow_wrist: Body):
    assert [j.name for j in elbow_wrist.joints] == ["world_humerus", "elbow", "wrist"]
    assert elbow_wrist.dof_names == ("elbow.flexion", "elbow.carrying", "wrist.flexion", "wrist.deviation")
    assert elbow_wrist.joint("world_humerus").dofs == ()
    pose = elbow_wrist.posture()
    assert pose.set_param("elbow.flexion", 0.5).value("elbow.flexion") == pytest.approx(75.0)
    assert pose.set_param("elbow.flexion", 0.2).value("elbow.flexion") == pytest.approx(30.0)
    assert pose.set_value("elbow.flexion", 120).in_comfort("elbow.flexion")
    assert not pose.set_value("elbow.flexion", 140).in_comfort("elbow.flexion")


def test_body_example_coupling(elbow_wrist: Body):
    pose = elbow_wrist.posture()
    assert elbow_wrist.is_driven("elbow.carrying")
    assert pose.value("elbow.carrying") == pytest.approx(9.0)  # at rest, elbow straight
    for flexion, carrying in ((75, 4.5), (150, 0.0)):
        assert pose.set_value("elbow.flexion", flexion).value("elbow.carrying") == pytest.approx(carrying)
    with pytest.raises(PostureError, match="driven"):
        pose.set_value("elbow.carrying", 3)


def test_body_example_modifier(elbow_wrist: Body):
    pose = elbow_wrist.posture()
    for flexion, lowest in ((0, -30.0), (40, -22.5), (80, -15.0), (-70, -15.0)):
        pose.set_value("wrist.flexion", flexion)
        assert pose.limits("wrist.deviation") == pytest.approx((lowest, 20.0))
    pose.set_value("wrist.flexion", 40).set_param("wrist.deviation", 0.0)
    assert pose.value("wrist.deviation") == pytest.approx(-22.5)


def test_body_example_sliding_axis_in_model_units(elbow_wrist: Body):
    path = elbow_wrist.dof("elbow.flexion").sliding.path
    assert path.x.x == pytest.approx((0, 60, 120, 150), abs=1e-3)  # written in radians
    assert path.x.y == pytest.approx((0, 1, 1.8, 2))  # written in metres
    for flexion, forward_mm in ((60, 1.0), (120, 1.8), (150, 2.0)):
        lim = elbow_wrist.posture().set_value("elbow.flexion", flexion).lims()["elbow"]
        assert lim[:3, 3] == pytest.approx((forward_mm, -300.0, 0.0), abs=1e-3)


def test_body_page_general_claims():
    assert Dof.param_to_value(0.5, -85.0, 0.0) == pytest.approx(-42.5)  # the paper's Figure 2
    assert Dof("d", "rotation", (0, 0, 2), 10, 40).rest == 10  # default rest: 0 moved into range
    assert Dof("d", "rotation", (0, 0, 2), 10, 40).axis == (0.0, 0.0, 1.0)  # normalized


def test_body_example_round_trip(elbow_wrist: Body, tmp_path: Path):
    saved = tmp_path / "saved" / "elbow_wrist.xml"
    saved.parent.mkdir()
    save_body(elbow_wrist, saved)
    again = load_body(saved)
    assert again == elbow_wrist
    # Saving writes degrees and millimetres, and no unit attributes.
    text = saved.read_text(encoding="utf-8")
    assert "x_unit" not in text and "y_unit" not in text


# ---- what motion-format.md says about its examples ---------------------------------------------


def played(examples: Path, name: str) -> tuple[Motion, Trajectory]:
    path = examples / xml_block("motion-format.md", "motion", name).file_name
    motion = load_motion(path)
    body = body_of(path, motion.body)
    return motion, Trajectory(load_motion(path, body), body)


def test_knee_motion_example(examples: Path):
    motion, trajectory = played(examples, "knee_bend")
    assert motion.body == "knee"
    assert [k.time_s for k in motion.keyframes] == [0, 2, 4]
    assert motion.dof_names == ("femur_tibia.flexion",)
    for t in (1.0, 3.0):
        pose = trajectory.posture(t)
        assert pose.value("femur_tibia.flexion") == pytest.approx(45.0)
        assert pose.value("femur_menisci.translation") == pytest.approx(3.3)
        assert pose.value("femur_tibia.rotation") == pytest.approx(0.0)
    assert trajectory.posture(2.0).value("femur_tibia.flexion") == pytest.approx(90.0)
    for t in (-1.0, 0.0, 4.0, 5.0):
        pose = trajectory.posture(t)
        assert pose.value("femur_tibia.flexion") == pytest.approx(0.0)
        assert pose.value("femur_tibia.rotation") == pytest.approx(8.0)


def test_sparse_parameter_motion_example(examples: Path):
    motion, trajectory = played(examples, "wrist_sweep")
    assert motion.body == xml_block("body-format.md", "body", "elbow_wrist").file_name
    assert motion.by_param("wrist.deviation") and not motion.by_param("wrist.flexion")
    expected = {0.0: (0.0, -30.0), 1.0: (80.0, 2.5), 2.0: (80.0, 20.0), 3.0: (80.0, 20.0)}
    for t, (flexion, deviation) in expected.items():
        pose = trajectory.posture(t)
        assert pose.value("wrist.flexion") == pytest.approx(flexion)
        assert pose.value("wrist.deviation") == pytest.approx(deviation)
        assert pose.value("elbow.flexion") == pytest.approx(0.0)
        assert pose.value("elbow.carrying") == pytest.approx(9.0)
    assert trajectory.posture(1.0).param("wrist.deviation") == pytest.approx(0.5)
    assert trajectory.posture(1.0).limits("wrist.deviation") == pytest.approx((-15.0, 20.0))


# ---- what calibration-format.md says about its examples -----------------------------------------


def calibration_example(examples: Path, body: str):
    path = examples / xml_block("calibration-format.md", "calibration", body).file_name
    return load_calibration(path, body_of_calibration(path, body))


def test_linear_calibration_example(examples: Path, knee: Body):
    calibration = calibration_example(examples, "knee")
    assert calibration.dofs == ("femur_tibia.flexion", "femur_tibia.rotation")
    assert calibration.passive == ()
    assert calibration.bus == "/dev/ttyUSB0" and calibration.created.startswith("2025-03-14")
    flexion = calibration.servo_of("femur_tibia.flexion")
    assert flexion.deg_per_tick == 0.087890625
    assert float(flexion.to_ticks(0)) == 3500
    assert float(flexion.to_ticks(90)) == pytest.approx(1452)  # half a turn from the reference
    assert flexion.to_ticks([0, 120]) == pytest.approx([3500, 769.33], abs=0.01)
    assert float(flexion.to_value(2048)) == pytest.approx(63.81, abs=0.005)
    rotation = calibration.servo_of("femur_tibia.rotation")
    straight = knee.posture().set_value("femur_tibia.flexion", 0).value("femur_tibia.rotation")
    assert straight == pytest.approx(8.0)  # the Coupling's value, sent to servo 2
    assert round(float(rotation.to_ticks(straight))) == 2139
    assert rotation.to_ticks([-10, 10]) == pytest.approx([1934.2, 2161.8], abs=0.05)
    # Only flexion is independent; the driven Dofs need no servo.
    assert [n for n in knee.dof_names if not knee.is_driven(n)] == ["femur_tibia.flexion"]


def test_curve_calibration_example(examples: Path, arm: Body):
    calibration = calibration_example(examples, "arm")
    elbow = calibration.servo_of("elbow.flexion")
    assert elbow.is_curve and elbow.direction == 1
    assert float(elbow.to_ticks(45)) == pytest.approx(1825)
    for value, ticks in elbow.points:
        assert float(elbow.to_ticks(value)) == ticks and float(elbow.to_value(ticks)) == value
    slopes = np.diff([t for _, t in elbow.points]) / np.diff([v for v, _ in elbow.points])
    assert slopes[0] == pytest.approx(10) and 5 < slopes[-1] < 6  # 10 ticks a degree, then little more than 5
    assert set(calibration.passive) == set(arm.dof_names) - {"elbow.flexion"}


def test_calibration_example_round_trip_writes_the_same_file(examples: Path):
    for body in ("knee", "arm"):
        calibration = calibration_example(examples, body)
        assert load_calibration(examples / f"{body}.cal.xml") == calibration
        saved = examples / f"saved_{body}.cal.xml"
        save_calibration(calibration, saved)
        assert calibration_to_xml(load_calibration(saved)) == saved.read_bytes()


# ---- the error lines the pages quote ------------------------------------------------------------

# (page, example's root tag and name, text replaced, replacement): the mistake behind each quote.
BODY = ("body", "elbow_wrist")
MISTAKES = [
    ("body-format.md", BODY, 'driver="elbow.flexion"', 'driver="elbow.flexon"'),
    ("body-format.md", BODY, 'axis="-1 0 0" min="-5"', 'axis="0 0 0" min="-5"'),
    ("body-format.md", BODY, '<joint name="wrist" type="biaxial">', '<joint name="wrist" type="uniaxial">'),
    ("body-format.md", BODY, 'x_unit="rad" y_unit="m"', 'x_unit="param" y_unit="m"'),
    ("body-format.md", BODY, '<body name="elbow_wrist" version="1.0">', '<body name="elbow_wrist" version="2.0">'),
    (
        "body-format.md",
        BODY,
        "  <coupling",
        '  <modifier influenced="wrist.flexion" influencer="wrist.deviation">\n'
        '    <max><constant value="60"/></max>\n  </modifier>\n  <coupling',
    ),
    (
        "motion-format.md",
        ("motion", "knee_bend"),
        '<set dof="femur_tibia.flexion" value="0"/>',
        '<set dof="femur_tibia.rotation" value="0"/>',
    ),
    ("calibration-format.md", ("calibration", "knee"), '<calibration version="1.0"', '<calibration version="2.0"'),
    ("calibration-format.md", ("calibration", "knee"), 'range_ticks="769 3500"', 'range_ticks="900 3500"'),
    ("calibration-format.md", ("calibration", "arm"), '<point value="60" ticks="1950"/>',
     '<point value="60" ticks="1650"/>'),
    ("calibration-format.md", ("calibration", "arm"), '  <passive dof="shoulder.rotation"/>\n', ''),
]


@pytest.mark.parametrize(("page", "example", "old", "new"), MISTAKES)
def test_quoted_error_lines_are_what_rigbridge_prints(page, example, old, new, tmp_path):
    block = xml_block(page, *example)
    assert old in block.text
    path = tmp_path / block.file_name
    path.write_text(block.text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(FileFormatError) as caught:
        if example[0] == "body":
            load_body(path)
        elif example[0] == "calibration":
            load_calibration(path, body_of_calibration(path, example[1]))
        else:
            load_motion(path, body_of(path, load_motion(path).body))
    e = caught.value
    quoted = f"{block.file_name}:{e.line}:{e.column}: {e.message}"
    assert quoted in (DOCS / page).read_text(encoding="utf-8")


# ---- the python blocks --------------------------------------------------------------------------


@pytest.mark.parametrize("block", PYTHON_BLOCKS, ids=str)
def test_python_block_runs(block: Block, examples: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(examples)
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(block.text, str(block), "exec"), {"__name__": "__docs__"})
