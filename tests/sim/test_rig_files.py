"""Rig files: the bundled rigs, the documented example, and every way a file can be wrong."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rigbridge.sim import ManualClock, RigFileError, load_rig

DOCS = Path(__file__).resolve().parents[2] / "docs" / "rig-format.md"


@pytest.mark.parametrize(("name", "count"), [("knee", 3), ("arm", 6)])
def test_bundled_rigs_build_their_servos(name, count):
    bus = load_rig(name).build(clock=ManualClock())
    assert len(bus.servos) == count
    assert sorted(s.id for s in bus.servos) == list(range(1, count + 1))
    assert all(s.baud_bps == 57600 for s in bus.servos)


def test_the_documented_example_loads_and_means_what_the_page_says(tmp_path):
    example = re.search(r"```toml\n(.+?)```", DOCS.read_text(), re.S).group(1)
    path = tmp_path / "bench_knee.toml"
    path.write_text(example)
    rig = load_rig(path)
    bus = rig.build(clock=ManualClock())
    knee, spare = bus.servo(1), bus.servo(7)
    assert knee.profile.name == "XL430-W250-T" and (knee.stops.low, knee.stops.high) == (1900, 3600)
    assert knee.external_load == 0.05
    assert spare.profile.name == "AX-12A" and spare.baud_bps == 1_000_000
    assert bus.faults_of(7).drop_replies == 3 and bus.faults_of(7).noise == bytes([0x00, 0xFF, 0x13])


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('name = "x"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n', "format_version"),
        ('format_version = "2.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n', "newer"),
        ('format_version = "1.0"\n', "has no [[servo]]"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL999"\nid = 1\n', "servo #1"),
        ('format_version = "1.0"\n[[servo]]\nid = 1\n', "needs a model"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 300\n', "outside 0..252"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n'
         '[[servo]]\nmodel = "XM430-W350"\nid = 1\n', "second servo with id 1"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nbaud = 12345\n', "12345 baud"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nstops_ticks = [3000, 1000]\n',
         "stops_ticks"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n[servo.faults]\nexplode = true\n',
         "unknown fault 'explode'"),
        ("format_version = = 1\n", "not valid TOML"),
        # numbers that are none, or not whole where they must be (before: a traceback)
        ('format_version = "1.0"\n[bus]\nbaud = nan\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n',
         "[bus] baud must be a finite number, not nan"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = "one"\n',
         "servo #1: id must be a finite number, not 'one'"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1.5\n',
         "servo #1: id must be a whole number"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nposition_ticks = nan\n',
         "servo #1: position_ticks must be a finite number, not nan"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nstops_ticks = [0, nan]\n',
         "servo #1: stops_ticks must be a number, not nan"),
        ('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nexternal_load = "heavy"\n',
         "servo #1: external_load must be a finite number, not 'heavy'"),
    ],
)
def test_broken_rig_files_name_the_file_and_the_problem(tmp_path, text, fragment):
    path = tmp_path / "broken.toml"
    path.write_text(text)
    with pytest.raises(RigFileError) as caught:
        load_rig(path)
    assert str(caught.value).startswith(f"{path}:")
    assert fragment in str(caught.value)


def test_a_missing_rig_file_is_a_rig_file_error(tmp_path):
    with pytest.raises(RigFileError, match="cannot read"):
        load_rig(tmp_path / "nowhere.toml")


def test_a_stop_on_one_side_only_is_an_infinite_one(tmp_path):
    path = tmp_path / "one_sided.toml"
    path.write_text('format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\nstops_ticks = [1000, inf]\n')
    assert load_rig(path).servos[0].stops_ticks == (1000.0, float("inf"))
