"""Reading a profile file: TOML in, a checked Profile out, every problem named with its place."""

from __future__ import annotations

import itertools
import re
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any, NamedTuple

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib

from rigbridge.firmware_profiles.profile import (
    ANGLE_LIMITS,
    ENCODINGS,
    FORMAT_VERSION,
    MODE_KINDS,
    ControlItem,
    Features,
    ModeRange,
    PhysicalFacts,
    PositionFacts,
    Profile,
    ProfileError,
    ProfileFormatError,
)

_FORMAT_MAJOR, _FORMAT_MINOR = (int(part) for part in FORMAT_VERSION.split("."))
_ACCESS = ("R", "RW")
_AREAS = ("EEPROM", "RAM")
_SIZES = (1, 2, 4)

# ---- reading a file ----------------------------------------------------------------------


class _Table:
    """One TOML table being read: typed lookups, then a check that no key was left unread."""

    def __init__(self, data: Any, where: str, lenient: bool) -> None:
        if not isinstance(data, dict):
            raise ProfileError(f"{where}: expected a table")
        self.data, self.where, self.lenient = data, where, lenient
        self.seen: set[str] = set()

    def fail(self, message: str) -> ProfileError:
        return ProfileError(f"{self.where}: {message}")

    def get(self, key: str, kinds: type | tuple[type, ...], default: Any = ..., *, where: str | None = None) -> Any:
        self.seen.add(key)
        if key not in self.data:
            if default is ...:
                raise self.fail(f"missing key {key!r}")
            return default
        value = self.data[key]
        self._check_kind(key, value, kinds)
        return float(value) if kinds is float else value

    def _check_kind(self, key: str, value: Any, kinds: type | tuple[type, ...]) -> None:
        """An int is also a float; true and false are not numbers (though bools are ints)."""
        numbers = (int, float) if kinds is float else kinds
        if isinstance(value, bool) and bool not in (numbers if isinstance(numbers, tuple) else (numbers,)):
            raise self.fail(f"{key!r} should be {_kind_name(kinds)}, not {value!r}")
        if not isinstance(value, numbers):
            raise self.fail(f"{key!r} should be {_kind_name(kinds)}, not {value!r}")

    def table(self, key: str, *, required: bool = True) -> _Table:
        self.seen.add(key)
        if key not in self.data and not required:
            return _Table({}, f"{self.where}.{key}", self.lenient)
        if key not in self.data:
            raise self.fail(f"missing table [{key}]")
        return _Table(self.data[key], f"{self.where} [{key}]", self.lenient)

    def tables(self, key: str) -> list[_Table]:
        self.seen.add(key)
        found = self.data.get(key, [])
        if not isinstance(found, list):
            raise self.fail(f"{key!r} should be an array of tables ([[{key}]])")
        return [_Table(entry, f"{self.where} [[{key}]] #{n}", self.lenient) for n, entry in enumerate(found, 1)]

    def strings(self, key: str, default: Any = ...) -> tuple[str, ...]:
        value = self.get(key, list, default)
        if not all(isinstance(entry, str) and entry for entry in value):
            raise self.fail(f"{key!r} should be a list of non-empty strings")
        return tuple(value)

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.seen)
        if unknown and not self.lenient:
            raise self.fail(f"unknown key(s) {', '.join(map(repr, unknown))}")


def _kind_name(kinds: type | tuple[type, ...]) -> str:
    names = {int: "an integer", float: "a number", str: "a string", bool: "true or false", list: "a list"}
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    return " or ".join(names.get(kind, kind.__name__) for kind in kinds)


def _int_keys(table: _Table) -> dict[int, Any]:
    out = {}
    for key, value in table.data.items():
        table.seen.add(key)
        if not re.fullmatch(r"\d+", key):
            raise table.fail(f"key {key!r} should be a non-negative integer")
        out[int(key)] = value
    return out


def _range_fields(table: _Table) -> dict[str, Any]:
    return {
        "minimum": table.get("minimum", int, None),
        "maximum": table.get("maximum", int, None),
        "min_item": table.get("min_item", str, None),
        "max_item": table.get("max_item", str, None),
        "min_negated": table.get("min_item_negated", bool, False),
    }


def _read_item(table: _Table, name: str, address: int, initial: int | None) -> ControlItem:
    size = table.get("size", int)
    access = table.get("access", str)
    area = table.get("area", str)
    signed = table.get("signed", bool, None)
    encoding = table.get("encoding", str, None)
    if encoding is None:
        encoding = "twos_complement" if signed else "unsigned"
    if encoding not in ENCODINGS:
        raise table.fail(f"encoding {encoding!r} should be one of {', '.join(ENCODINGS)}")
    if signed is not None and signed != (encoding != "unsigned"):
        raise table.fail(f"signed = {str(signed).lower()} contradicts encoding {encoding!r}")
    if size not in _SIZES:
        raise table.fail(f"size {size} should be 1, 2 or 4")
    if access not in _ACCESS or area not in _AREAS:
        raise table.fail(f"access {access!r} / area {area!r} should be R or RW / EEPROM or RAM")
    if encoding == "sign_magnitude_bit10" and size != 2:
        raise table.fail("sign_magnitude_bit10 needs a 2-byte item")
    modes = []
    for special in table.tables("mode_ranges"):
        kinds = special.get("modes", list)
        if not kinds or any(kind not in MODE_KINDS for kind in kinds):
            raise special.fail(f"modes {kinds!r} should name kinds from {', '.join(MODE_KINDS)}")
        modes.append(ModeRange(modes=tuple(kinds), **_range_fields(special)))
        special.finish()
    item = ControlItem(
        name=name,
        address=address,
        size=size,
        access=access,
        area=area,
        initial=initial,
        **_range_fields(table),
        unit=table.get("unit", str, ""),
        scale=table.get("scale", float, 1.0),
        signed=encoding != "unsigned",
        encoding=encoding,
        initial_item=table.get("initial_item", str, None),
        physical_unit=table.get("physical_unit", str, ""),
        mode_ranges=tuple(modes),
    )
    for value in (item.initial, item.minimum, item.maximum, *(m.minimum for m in modes), *(m.maximum for m in modes)):
        if value is not None:
            try:
                item.encode(value)
            except ValueError as error:
                raise table.fail(str(error)) from None
    return item


def _read_items(top: _Table) -> list[ControlItem]:
    items = []
    for entry in top.tables("items"):
        name = entry.get("name", str)
        entry.where += f" ({name})"
        items.append(_read_item(entry, name, entry.get("address", int), entry.get("initial", int, None)))
        entry.finish()
    for block in top.tables("blocks"):
        pattern = block.get("name", str)
        if "{n}" not in pattern:
            raise block.fail(f"block name {pattern!r} should contain {{n}}, the item's number")
        block.where += f" ({pattern})"
        first, count = block.get("first", int, 1), block.get("count", int)
        address, size = block.get("address", int), block.get("size", int)
        stride = block.get("stride", int, size)
        initial, step = block.get("initial", int, None), block.get("initial_step", int, 0)
        if count < 1 or stride < size:
            raise block.fail("count should be at least 1 and stride at least size")
        for i in range(count):
            value = None if initial is None else initial + i * step
            items.append(_read_item(block, pattern.replace("{n}", str(first + i)), address + i * stride, value))
        block.finish()
    return items


def _check_items(items: list[ControlItem], where: str) -> tuple[ControlItem, ...]:
    items = sorted(items, key=lambda item: item.address)
    names: set[str] = set()
    for before, after in itertools.pairwise(items):
        if after.address < before.end:
            raise ProfileError(f"{where}: {after.name!r} at {after.address} overlaps {before.name!r} "
                               f"({before.address} ~ {before.end - 1})")
    for item in items:
        if item.name in names:
            raise ProfileError(f"{where}: two items are named {item.name!r}")
        names.add(item.name)
    for item in items:
        refs = [item.initial_item, item.min_item, item.max_item]
        refs += [ref for special in item.mode_ranges for ref in (special.min_item, special.max_item)]
        for ref in refs:
            if ref is not None and ref not in names:
                raise ProfileError(f"{where}: {item.name!r} refers to {ref!r}, which is not an item")
    ram = [item.address for item in items if not item.eeprom]
    eeprom = [item.end for item in items if item.eeprom]
    if not ram:
        raise ProfileError(f"{where}: no RAM items")
    if eeprom and max(eeprom) > min(ram):
        raise ProfileError(f"{where}: EEPROM items should all lie below the first RAM item")
    return tuple(items)


def _mode_kind(table: _Table, value: Any) -> str:
    if value not in MODE_KINDS:
        raise table.fail(f"mode {value!r} should be one of {', '.join(MODE_KINDS)}")
    return value


# ---- one reader per table ----------------------------------------------------------------


def _read_format_version(data: dict, where: str) -> tuple[str, int]:
    """The file's format version and its minor number; a major version this loader does not
    read is refused (ProfileFormatError), before anything else is looked at."""
    version = data.get("format_version")
    match = re.fullmatch(r"(\d+)\.(\d+)", version) if isinstance(version, str) else None
    if match is None:
        raise ProfileError(f"{where}: format_version should be a string like \"{FORMAT_VERSION}\", not {version!r}")
    if int(match[1]) != _FORMAT_MAJOR:
        raise ProfileFormatError(
            f"{where}: written in profile format {version}; this loader reads format {_FORMAT_MAJOR}.x "
            f"(up to {FORMAT_VERSION}). Update rigbridge to read it."
        )
    return match[0], int(match[2])


def _read_baud_rates(table: _Table) -> dict[int, int]:
    rates = _int_keys(table)
    if not rates or not all(isinstance(bps, int) and not isinstance(bps, bool) and bps > 0 for bps in rates.values()):
        raise table.fail("should map Baud Rate values to bps (positive integers)")
    return rates


def _read_position(table: _Table) -> PositionFacts:
    resolution = table.get("resolution", float)
    position = PositionFacts(
        resolution=int(resolution) if resolution.is_integer() else resolution,
        min_tick=table.get("min_tick", int),
        max_tick=table.get("max_tick", int),
        deg_per_tick=table.get("deg_per_tick", float),
        center_tick=table.get("center_tick", int),
        range_deg=table.get("range_deg", float, 360.0),
    )
    if not position.min_tick <= position.center_tick <= position.max_tick:
        raise table.fail("center_tick should lie between min_tick and max_tick")
    table.finish()
    return position


def _read_physical(table: _Table, by_name: dict[str, ControlItem]) -> PhysicalFacts:
    physical = PhysicalFacts(
        no_load_speed_rpm=table.get("no_load_speed_rpm", float),
        stall_torque_nm=table.get("stall_torque_nm", float),
        nominal_voltage_v=table.get("nominal_voltage_v", float),
        stall_current_a=table.get("stall_current_a", float),
        recommended_voltage_v=table.get("recommended_voltage_v", float),
        input_voltage_min_v=table.get("input_voltage_min_v", float),
        input_voltage_max_v=table.get("input_voltage_max_v", float),
        gear_ratio=table.get("gear_ratio", float),
        operating_temperature_min_c=table.get("operating_temperature_min_c", float),
        operating_temperature_max_c=table.get("operating_temperature_max_c", float),
        temperature_limit_c=table.get("temperature_limit_c", int),
        overload_time_s=table.get("overload_time_s", float),
        weight_g=table.get("weight_g", float),
        standby_current_a=table.get("standby_current_a", float, None),
        no_load_current_a=table.get("no_load_current_a", float, None),
    )
    limit = by_name.get("Temperature Limit")
    if limit is not None and limit.initial != physical.temperature_limit_c:
        raise table.fail(f"temperature_limit_c {physical.temperature_limit_c} differs from Temperature Limit's "
                         f"initial value {limit.initial}")
    table.finish()
    return physical


class _Modes(NamedTuple):
    """What [modes] says: the item that selects the mode, its values' kinds, the e-Manual's
    names of the modes and the default kind."""

    select: str
    codes: dict[int, str]
    names: dict[str, str]
    default: str


def _read_mode_codes(table: _Table) -> dict[int, str]:
    """[modes.codes]: the select item's value -> kind."""
    return {code: _mode_kind(table, kind) for code, kind in _int_keys(table).items()}


def _read_mode_names(table: _Table) -> dict[str, str]:
    """[modes.names]: the e-Manual's name of a mode -> kind."""
    names = {}
    for name, kind in table.data.items():
        table.seen.add(name)
        names[name] = _mode_kind(table, kind)
    return names


def _read_modes(table: _Table, by_name: dict[str, ControlItem]) -> _Modes:
    select = table.get("select", str)
    codes = _read_mode_codes(table.table("codes", required=False))
    names = _read_mode_names(table.table("names", required=False))
    if select == ANGLE_LIMITS:
        if codes or not {"CW Angle Limit", "CCW Angle Limit"} <= set(by_name):
            raise table.fail("select = \"angle_limits\" needs CW/CCW Angle Limit items and no [modes.codes]")
    elif select not in by_name or not codes:
        raise table.fail(f"select {select!r} should be an item name (with [modes.codes]) or \"angle_limits\"")
    default = _mode_kind(table, table.get("default", str))
    available = set(codes.values()) | set(names.values())
    if select == ANGLE_LIMITS:
        available |= {"position", "velocity"}
    if default not in available:
        raise table.fail(f"default mode {default!r} is not one of the model's modes")
    table.finish()
    return _Modes(select, codes, names, default)


def _read_error_bits(table: _Table) -> dict[str, int]:
    """[hardware_errors.bits]: each error's name -> its bit in Hardware Error Status."""
    bits = {}
    for name, mask in table.data.items():
        table.seen.add(name)
        if not isinstance(mask, int) or isinstance(mask, bool) or mask <= 0 or mask > 0x80 or mask & (mask - 1):
            raise table.fail(f"{name!r} should be one bit of a byte (0x01 ~ 0x80), not {mask!r}")
        bits[name] = mask
    return bits


def _read_hardware_errors(table: _Table, by_name: dict[str, ControlItem]) -> tuple[int, dict[str, int]]:
    """The Shutdown bits set at the factory, and each hardware error's bit."""
    shutdown_default = table.get("shutdown_default", int)
    bits = _read_error_bits(table.table("bits"))
    if shutdown_default & ~sum(bits.values()):
        raise table.fail(f"shutdown_default {shutdown_default:#04x} sets bits no error has")
    shutdown = by_name.get("Shutdown")
    if shutdown is not None and shutdown.initial is not None and shutdown.initial != shutdown_default:
        raise table.fail(
            f"shutdown_default {shutdown_default} differs from Shutdown's initial value {shutdown.initial}"
        )
    table.finish()
    return shutdown_default, bits


def _read_features(table: _Table) -> Features:
    features = Features(**{f.name: table.get(f.name, bool) for f in fields(Features)})
    table.finish()
    return features


def _read_profile(top: _Table, version: str) -> Profile:
    """The top-level table, reading each of the tables in it."""
    name = top.get("name", str)
    model_number = top.get("model_number", int)
    protocol = top.get("protocol", int)
    if protocol not in (1, 2):
        raise top.fail(f"protocol should be 1 or 2, not {protocol}")
    items = _check_items(_read_items(top), top.where)
    by_name = {item.name: item for item in items}
    baud_rates = _read_baud_rates(top.table("baud_rates"))
    position = _read_position(top.table("position"))
    physical = _read_physical(top.table("physical"), by_name)
    modes = _read_modes(top.table("modes"), by_name)
    shutdown_default, error_bits = _read_hardware_errors(top.table("hardware_errors"), by_name)
    features = _read_features(top.table("features"))
    model_item = by_name.get("Model Number")
    if model_item is not None and model_item.initial != model_number:
        raise top.fail(f"model_number {model_number} differs from Model Number's initial value {model_item.initial}")
    profile = Profile(
        name=name,
        model_number=model_number,
        protocol=protocol,
        firmware_version=top.get("firmware_version", int),
        format_version=version,
        items=items,
        baud_rates=baud_rates,
        position=position,
        physical=physical,
        operating_modes=modes.codes,
        hardware_error_bits=error_bits,
        shutdown_default=shutdown_default,
        features=features,
        sources=top.strings("sources"),
        aliases=top.strings("aliases", ()),
        mode_select=modes.select,
        default_mode=modes.default,
        mode_names=modes.names,
        baud_divisor=top.get("baud_divisor", int, None),
        unsourced=top.strings("unsourced", ()),
    )
    if not profile.sources:
        raise top.fail("sources should name at least one source")
    top.finish()
    return profile


def _build(data: dict, where: str) -> Profile:
    version, minor = _read_format_version(data, where)
    top = _Table(data, where, lenient=minor > _FORMAT_MINOR)  # a newer minor version may add keys
    top.seen.add("format_version")
    return _read_profile(top, version)


def parse_profile(text: str, source: str = "<string>") -> Profile:
    """A profile from the text of a TOML file; ProfileError says what is wrong and where."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ProfileError(f"{source}: not valid TOML: {error}") from None
    return _build(data, source)


def load_profile_file(path: str | Path) -> Profile:
    """A profile from a TOML file anywhere (the bundled ones are read with load_profile)."""
    path = Path(path)
    return parse_profile(path.read_text(encoding="utf-8"), str(path))


