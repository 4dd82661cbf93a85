"""load_profile finds models by name, short form and number, and refuses what it cannot read."""

from __future__ import annotations

import copy
import pickle
import re
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import pytest

import rigbridge.firmware_profiles as fp
from rigbridge.firmware_profiles import (
    ProfileError,
    ProfileFormatError,
    UnknownItemError,
    UnknownModelError,
    all_profiles,
    load_profile,
    load_profile_file,
    parse_profile,
    profile_names,
)

MODELS = Path(fp.__file__).parent / "models"


@pytest.mark.parametrize(
    ("query", "name"),
    [
        ("XL430-W250-T", "XL430-W250-T"),
        ("xl430-w250", "XL430-W250-T"),
        ("  XL430_W250 ", "XL430-W250-T"),
        (1060, "XL430-W250-T"),
        ("1060", "XL430-W250-T"),
        ("XM430-W350-T", "XM430-W350"),
        ("xm430-w350-r", "XM430-W350"),
        (1020, "XM430-W350"),
        ("xl330-m288", "XL330-M288-T"),
        (1200, "XL330-M288-T"),
        ("XC330-M288", "XC330-M288-T"),
        (1240, "XC330-M288-T"),
        ("mx-28", "MX-28(2.0)"),
        ("MX-28(2.0)", "MX-28(2.0)"),
        ("mx-28-2.0", "MX-28(2.0)"),
        (30, "MX-28(2.0)"),
        ("ax-12a", "AX-12A"),
        ("AX12A", "AX-12A"),
        (12, "AX-12A"),
        ("xl-320", "XL-320"),
        ("XL320", "XL-320"),
        (350, "XL-320"),
    ],
)
def test_load_by_name_short_form_and_number(query, name):
    assert load_profile(query).name == name


def test_profiles_are_cached():
    assert load_profile("xl430-w250") is load_profile(1060) is load_profile("XL430-W250-T")


def test_names_and_all_profiles_agree():
    names = profile_names()
    assert names == tuple(sorted(names))
    assert names == tuple(p.name for p in all_profiles())
    assert set(names) == {
        "XL430-W250-T", "XM430-W350", "XL330-M288-T", "XC330-M288-T", "MX-28(2.0)", "AX-12A", "XL-320"
    }


@pytest.mark.parametrize("query", ["XL999", "9999", 9999, "", "MX-64"])
def test_unknown_model_lists_the_known_ones(query):
    with pytest.raises(UnknownModelError) as raised:
        load_profile(query)
    assert isinstance(raised.value, LookupError) and isinstance(raised.value, ValueError)
    message = str(raised.value)
    for profile in all_profiles():
        assert f"{profile.name} ({profile.model_number})" in message


def test_load_profile_takes_names_and_numbers_only():
    with pytest.raises(TypeError):
        load_profile(True)
    with pytest.raises(TypeError):
        load_profile(12.0)  # type: ignore[arg-type]


def test_unknown_item_names_the_model_and_near_misses():
    profile = load_profile("XL430-W250-T")
    with pytest.raises(KeyError) as raised:
        profile.item("Goal Current")  # the XL430 has no current sensor
    assert isinstance(raised.value, UnknownItemError)
    assert "XL430-W250-T" in str(raised.value) and "'Goal Current'" in str(raised.value)
    with pytest.raises(UnknownItemError, match="did you mean 'Goal Position'"):
        profile.item("Goal Positon")


def test_profile_lookups():
    p = load_profile("XM430-W350")
    assert p.item("Goal Position").address == 116
    assert p.has("Goal Current") and not load_profile("XL430-W250-T").has("Goal Current")
    assert p.item_at(116) is p.item("Goal Position")
    assert p.item_at(117) is None  # inside Goal Position, not its start
    assert [i.name for i in p.items_in(126, 10)] == ["Present Current", "Present Velocity", "Present Position"]
    assert [i.name for i in p.items_in(118, 1)] == ["Goal Position"]  # an item overlapping the range counts
    assert p.items_in(14, 6) == []  # the gap between Protocol Type and Homing Offset
    assert p.eeprom_end == 64 and p.table_size == 662
    assert load_profile("AX-12A").eeprom_end == 24 and load_profile("AX-12A").table_size == 50
    assert load_profile("XL330-M288-T").table_size == 228


def test_baud_codes():
    assert load_profile("XL430-W250-T").baud_code(57600) == 1
    assert load_profile("XL430-W250-T").baud_code(4_500_000) == 7
    assert load_profile("XL-320").baud_code(1_000_000) == 3
    ax = load_profile("AX-12A")
    assert ax.baud_code(1_000_000) == 1 and ax.baud_code(57600) == 34
    assert ax.baud_code(117_647) == 16 and ax.baud_code(500_000) == 3
    assert ax.baud_code(250_000) == 7
    with pytest.raises(ValueError, match="no baud rate 4500000"):
        load_profile("XL330-M288-T").baud_code(4_500_000)
    with pytest.raises(ValueError, match="57600"):
        load_profile("XL-320").baud_code(1234)


def test_modes():
    assert load_profile("XL430-W250-T").operating_modes == {1: "velocity", 3: "position", 4: "extended_position",
                                                            16: "pwm"}
    assert load_profile("XM430-W350").operating_modes[5] == "current_based_position"
    assert load_profile("MX-28(2.0)").modes == ("velocity", "position", "extended_position", "pwm")
    ax = load_profile("AX-12A")
    assert ax.operating_modes == {} and ax.mode_select == "angle_limits"
    assert ax.mode_of({"CW Angle Limit": 0, "CCW Angle Limit": 0}) == "velocity"
    assert ax.mode_of({"CW Angle Limit": 0, "CCW Angle Limit": 1023}) == "position"
    xl320 = load_profile("XL-320")
    assert xl320.mode_select == "Control Mode" and xl320.operating_modes == {1: "velocity", 2: "position"}
    assert xl320.mode_of({"Control Mode": 2}) == "position"
    assert load_profile("XM430-W350").mode_of({"Operating Mode": 0}) == "current"
    with pytest.raises(ValueError, match="Operating Mode 2"):
        load_profile("XM430-W350").mode_of({"Operating Mode": 2})


def test_features():
    ax = load_profile("AX-12A").features
    assert not ax.sync_read and not ax.bulk_read and not ax.fast_sync_read and not ax.indirect and ax.reg_write
    x = load_profile("XL430-W250-T").features
    assert x.sync_read and x.bulk_read and x.fast_sync_read and x.fast_bulk_read and x.clear and x.indirect


def test_facts_a_simulator_needs():
    xl = load_profile("XL430-W250-T")
    assert (xl.protocol, xl.firmware_version, xl.format_version) == (2, 45, "1.0")
    assert xl.position.resolution == 4096 and xl.position.center_tick == 2048
    assert xl.position.ticks_to_deg(3072) == pytest.approx(90.0)
    assert xl.position.deg_to_ticks(-90) == 1024
    physical = xl.physical
    assert (physical.no_load_speed_rpm, physical.stall_torque_nm, physical.nominal_voltage_v) == (57, 1.4, 11.1)
    assert xl.physical.temperature_limit_c == xl.item("Temperature Limit").initial == 72
    assert xl.shutdown_default == 52 and load_profile("XL330-M288-T").shutdown_default == 53
    ax = load_profile("AX-12A")
    assert ax.position.range_deg == 300 and ax.position.max_tick == 1023 and ax.position.center_tick == 512
    assert ax.position.resolution == pytest.approx(1024 * 360 / 300)
    assert ax.protocol == 1 and ax.shutdown_default == 36
    for p in all_profiles():
        assert p.physical.overload_time_s > 0 and p.physical.stall_current_a > 0
        assert p.sources and all(isinstance(s, str) for s in p.sources)
        assert set(p.operating_modes.values()) <= set(fp.MODE_KINDS)


def test_tables_are_read_only():
    profile = load_profile("XL430-W250-T")
    with pytest.raises(TypeError):
        profile.baud_rates[8] = 1
    with pytest.raises(AttributeError):
        profile.hardware_error_bits.update({"x": 2})
    built = {1: 57600}
    changed = replace(profile, baud_rates=built)
    built[2] = 115200  # the caller's dict is copied: the profile does not change with it
    assert changed.baud_rates == {1: 57600} and isinstance(changed.baud_rates, MappingProxyType)


def test_profiles_copy_and_pickle():
    profile = load_profile("XM430-W350")
    again = pickle.loads(pickle.dumps(profile))
    assert again == profile and again.item("Goal Current") == profile.item("Goal Current")
    assert copy.deepcopy(profile) == profile and hash(again) == hash(profile)


def test_every_bundled_file_loads_from_its_path():
    files = sorted(MODELS.glob("*.toml"))
    assert len(files) == len(all_profiles())
    for path in files:
        assert load_profile_file(path) == load_profile(load_profile_file(path).model_number)


# ---- files the loader refuses ------------------------------------------------------------

XL430 = (MODELS / "xl430-w250-t.toml").read_text(encoding="utf-8")


def edited(old: str, new: str, text: str = XL430) -> str:
    assert old in text
    return text.replace(old, new, 1)


def test_a_newer_major_format_is_refused():
    with pytest.raises(ProfileFormatError, match=r"format 2\.0.*reads format 1\.x"):
        parse_profile(edited('format_version = "1.0"', 'format_version = "2.0"'), "future.toml")


def test_a_newer_minor_format_is_read_and_its_new_keys_ignored():
    text = edited('format_version = "1.0"', 'format_version = "1.7"\nsomething_new = 3')
    assert parse_profile(text).name == "XL430-W250-T"
    with pytest.raises(ProfileError, match="unknown key.*something_new"):
        parse_profile(edited('format_version = "1.0"', 'format_version = "1.0"\nsomething_new = 3'))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('format_version = "1.0"', "format_version = 1.0", "format_version should be a string"),
        ("protocol = 2", "protocol = 3", "protocol should be 1 or 2"),
        ("model_number = 1060", "model_number = 1061", "differs from Model Number"),
        ("address = 116", "address = 114", "overlaps"),
        ('name = "Goal Position"', 'name = "Goal PWM"', "two items are named"),
        ('min_item = "Min Position Limit"', 'min_item = "Min Position Limt"', "not an item"),
        ('access = "RW"', 'access = "W"', "should be R or RW"),
        ("size = 4", "size = 3", "size 3 should be 1, 2 or 4"),
        ("signed = true", 'signed = true\nencoding = "unsigned"', "contradicts"),
        ("temperature_limit_c = 72", "temperature_limit_c = 70", "differs from Temperature Limit"),
        ("shutdown_default = 52", "shutdown_default = 36", "differs from Shutdown"),
        ("shutdown_default = 52", "shutdown_default = 50", "sets bits no error has"),
        ('"Overload Error" = 0x20', '"Overload Error" = 0x30', "one bit"),
        ('16 = "pwm"', '16 = "voltage"', "should be one of"),
        ("fast_sync_read = true", "fast_sync_read = 1", "true or false"),
        ("initial = 1060", "initial = 70000", "does not fit"),
        ('name = "Indirect Data {n}"', 'name = "Indirect Data"', "should contain {n}"),
        ("[features]", "[feature]", "missing table"),
        ("stall_torque_nm = 1.4", 'stall_torque_nm = "1.4"', "should be a number"),
    ],
)
def test_mistakes_are_reported_with_where(old, new, message):
    with pytest.raises(ProfileError, match=re.escape(message)) as raised:
        parse_profile(edited(old, new), "bad.toml")
    assert str(raised.value).startswith("bad.toml")


def test_bad_toml_is_a_profile_error():
    with pytest.raises(ProfileError, match="not valid TOML"):
        parse_profile("name = ", "broken.toml")
