"""Rig files: which virtual servos sit on a bus, where their joints stop, what goes wrong.

Format in docs/rig-format.md. A rig file is TOML::

    format_version = "1.0"
    name = "knee"
    [bus]
    baud = 57600
    [[servo]]
    model = "XL430-W250-T"
    id = 1
    position_ticks = 2048
    stops_ticks = [1100, 3100]
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from rigbridge.firmware_profiles import UnknownModelError, load_profile
from rigbridge.sim.bus import Faults, VirtualBus
from rigbridge.sim.clock import SimClock
from rigbridge.sim.servo import Stops, VirtualServo

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover (Python 3.10)
    import tomli as tomllib

FORMAT_MAJOR = 1
BUNDLED = ("knee", "arm")


class RigFileError(ValueError):
    """A rig file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class ServoSpec:
    model: str
    id: int
    baud: int
    label: str = ""
    position_ticks: float | None = None
    stops_ticks: tuple[float, float] | None = None
    external_load: float = 0.0
    faults: dict = field(default_factory=dict)


@dataclass(frozen=True)
class VirtualRig:
    """A rig file's servos, ready to be built into a bus (not ``rigbridge.rig.Rig``, which drives one)."""

    name: str
    servos: tuple[ServoSpec, ...]
    wire_timing: bool = False
    description: str = ""

    def build(self, clock: SimClock | None = None, *, wire_timing: bool | None = None,
              record: bool = False) -> VirtualBus:
        """A new virtual bus with this rig's servos, each as the file describes it."""
        bus = VirtualBus(clock=clock, wire_timing=self.wire_timing if wire_timing is None else wire_timing,
                         record=record)
        for spec in self.servos:
            stops = Stops(*spec.stops_ticks) if spec.stops_ticks else None
            servo = VirtualServo(load_profile(spec.model), spec.id, bus.clock, baud_bps=spec.baud,
                                 position_ticks=spec.position_ticks, stops=stops,
                                 external_load=spec.external_load)
            bus.add(servo)
            for key, value in spec.faults.items():
                setattr(bus.faults[servo], key, bytes.fromhex(value) if key == "noise" else value)
        return bus


def bundled_path(name: str) -> Path:
    return Path(str(resources.files("rigbridge.sim") / "rigs" / f"{name}.toml"))


def load_rig(name_or_path: str | Path) -> VirtualRig:
    """A rig by bundled name (``knee``, ``arm``) or path."""
    path = Path(name_or_path)
    if not path.exists() and str(name_or_path) in BUNDLED:
        path = bundled_path(str(name_or_path))
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise RigFileError(f"{path}: cannot read the rig file: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise RigFileError(f"{path}: not valid TOML: {e}") from None
    return _parse(path, data)


def _parse(path: Path, data: dict) -> VirtualRig:
    def fail(message: str) -> RigFileError:
        return RigFileError(f"{path}: {message}")

    def number(value: object, what: str, *, infinite: bool = False) -> float:
        """A TOML number: finite, or with ``infinite`` also +-inf (a stop on one side only)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value) or \
                (not infinite and math.isinf(value)):
            raise fail(f"{what} must be a {'' if infinite else 'finite '}number, not {value!r}")
        return float(value)

    def whole(value: object, what: str) -> int:
        n = number(value, what)
        if n != int(n):
            raise fail(f"{what} must be a whole number, not {value!r}")
        return int(n)

    version = str(data.get("format_version", ""))
    if not version or not version.split(".")[0].isdigit():
        raise fail('needs format_version = "1.0"')
    if int(version.split(".")[0]) > FORMAT_MAJOR:
        raise fail(f"format_version {version} is newer than this rigbridge reads (1.x)")
    bus = data.get("bus", {})
    default_baud = whole(bus.get("baud", 57600), "[bus] baud")
    servos = []
    seen: set[tuple[int, int]] = set()
    known_faults = {f.name for f in fields(Faults)}
    for index, entry in enumerate(data.get("servo", [])):
        where = f"servo #{index + 1}"
        for key in ("model", "id"):
            if key not in entry:
                raise fail(f"{where} needs a {key}")
        try:
            profile = load_profile(entry["model"])
        except UnknownModelError as e:
            raise fail(f"{where}: {e}") from None
        servo_id = whole(entry["id"], f"{where}: id")
        if not 0 <= servo_id <= 252:
            raise fail(f"{where}: id {servo_id} is outside 0..252")
        if (servo_id, profile.protocol) in seen:
            raise fail(f"{where}: a second servo with id {servo_id}")
        seen.add((servo_id, profile.protocol))
        baud = whole(entry.get("baud", default_baud), f"{where}: baud")
        if baud not in profile.baud_rates.values():
            raise fail(f"{where}: {profile.name} cannot talk at {baud} baud")
        stops = entry.get("stops_ticks")
        if stops is not None:
            if not isinstance(stops, list) or len(stops) != 2:
                raise fail(f"{where}: stops_ticks must be [low, high]")
            stops = [number(tick, f"{where}: stops_ticks", infinite=True) for tick in stops]
            if stops[0] > stops[1]:
                raise fail(f"{where}: stops_ticks must be [low, high]")
        position = entry.get("position_ticks")
        if position is not None:
            position = number(position, f"{where}: position_ticks")
        faults = dict(entry.get("faults", {}))
        unknown = set(faults) - known_faults
        if unknown:
            raise fail(f"{where}: unknown fault {sorted(unknown)[0]!r}; known: {', '.join(sorted(known_faults))}")
        servos.append(ServoSpec(profile.name, servo_id, baud, entry.get("label", ""), position,
                                tuple(stops) if stops else None,
                                number(entry.get("external_load", 0.0), f"{where}: external_load"), faults))
    if not servos:
        raise fail("has no [[servo]]")
    return VirtualRig(data.get("name", path.stem), tuple(servos), bool(bus.get("wire_timing", False)),
                      data.get("description", ""))
