"""The profile of one servo model: its control-table items and facts, as frozen dataclasses."""

from __future__ import annotations

import difflib
import operator
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType

FORMAT_VERSION = "1.0"
"""The newest profile format this loader reads; files of a newer major version are refused."""

MODE_KINDS = ("current", "velocity", "position", "extended_position", "current_based_position", "pwm")
"""What an operating mode controls; every mode of every model is one of these."""

ENCODINGS = ("unsigned", "twos_complement", "sign_magnitude_bit10")
"""How an item's raw bytes map to a number (see ControlItem.decode)."""

ANGLE_LIMITS = "angle_limits"
"""modes.select for AX-style servos: wheel mode when CW and CCW Angle Limit are both 0."""



class ProfileError(ValueError):
    """A profile file is not a valid profile; the message names the file and the key."""


class ProfileFormatError(ProfileError):
    """A profile file is written in a format version this loader does not read."""


class UnknownModelError(LookupError, ValueError):
    """load_profile was given a name or model number no profile has."""


class UnknownItemError(KeyError):
    """A profile has no control-table item of that name."""

    def __str__(self) -> str:  # KeyError would show the message in quotes
        return str(self.args[0]) if self.args else ""


# ---- the data classes --------------------------------------------------------------------


@dataclass(frozen=True)
class ModeRange:
    """A valid range: fixed bounds and/or bounds taken from another item's present value.

    Where both are given, a value must satisfy both (a fixed raw range and a limit item).
    ``modes`` names the operating-mode kinds the range applies in; () for the default range.
    """

    modes: tuple[str, ...] = ()
    minimum: int | None = None
    maximum: int | None = None
    min_item: str | None = None
    max_item: str | None = None
    min_negated: bool = False


@dataclass(frozen=True)
class ControlItem:
    """One control-table item, as the e-Manual lists it.

    ``minimum``/``maximum`` and any mode range are in decoded units (what ``decode`` returns).
    ``scale`` multiplies a decoded value into ``physical_unit`` (``unit`` is the e-Manual's text).
    """

    name: str
    address: int
    size: int
    access: str
    area: str
    initial: int | None
    minimum: int | None
    maximum: int | None
    min_item: str | None
    max_item: str | None
    min_negated: bool
    unit: str
    scale: float
    signed: bool
    encoding: str
    initial_item: str | None = None
    physical_unit: str = ""
    mode_ranges: tuple[ModeRange, ...] = ()

    @property
    def writable(self) -> bool:
        return self.access == "RW"

    @property
    def eeprom(self) -> bool:
        return self.area == "EEPROM"

    @property
    def end(self) -> int:
        """The first address after this item."""
        return self.address + self.size

    def decode(self, raw: int) -> int:
        """The number a raw little-endian unsigned value stands for.

        ``twos_complement``: the usual signed integer of ``size`` bytes. ``sign_magnitude_bit10``
        (Protocol 1.0 speeds and loads): bits 0-9 are the magnitude, bit 10 set means CW, which is
        negative here (CCW positive, as on the X series); 0 and 1024 both decode to 0.
        """
        raw = operator.index(raw)
        bits = 8 * self.size
        if self.encoding == "sign_magnitude_bit10":
            if not 0 <= raw <= 0x7FF:
                raise ValueError(f"{self.name}: raw value {raw} is outside 0 ~ 2047 (10 bits and a direction bit)")
            magnitude = raw & 0x3FF
            return -magnitude if raw & 0x400 else magnitude
        if not 0 <= raw < 1 << bits:
            raise ValueError(f"{self.name}: raw value {raw} does not fit in {self.size} byte(s)")
        if self.encoding == "twos_complement" and raw >> (bits - 1):
            return raw - (1 << bits)
        return raw

    def encode(self, value: int) -> int:
        """The raw unsigned value to write for a number; the inverse of ``decode``."""
        value = operator.index(value)
        bits = 8 * self.size
        if self.encoding == "sign_magnitude_bit10":
            if not -0x3FF <= value <= 0x3FF:
                raise ValueError(f"{self.name}: {value} is outside -1023 ~ 1023")
            return (-value) | 0x400 if value < 0 else value
        if self.encoding == "twos_complement":
            low, high = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        else:
            low, high = 0, (1 << bits) - 1
        if not low <= value <= high:
            raise ValueError(f"{self.name}: {value} does not fit in {self.size} byte(s) ({low} ~ {high})")
        return value & ((1 << bits) - 1)

    def to_physical(self, raw: int) -> float:
        """A raw value in ``physical_unit``."""
        return self.decode(raw) * self.scale

    def range_for(self, mode: str | None = None) -> ModeRange:
        """The range that applies in an operating-mode kind (the default range if none is special)."""
        if mode is not None:
            for special in self.mode_ranges:
                if mode in special.modes:
                    return special
        return ModeRange((), self.minimum, self.maximum, self.min_item, self.max_item, self.min_negated)

    def bounds(self, values: Mapping[str, int], mode: str | None = None) -> tuple[int | None, int | None]:
        """(low, high) in decoded units, given the present decoded values of the limit items."""
        spec = self.range_for(mode)
        low, high = spec.minimum, spec.maximum
        if spec.min_item is not None:
            bound = -values[spec.min_item] if spec.min_negated else values[spec.min_item]
            low = bound if low is None else max(low, bound)
        if spec.max_item is not None:
            bound = values[spec.max_item]
            high = bound if high is None else min(high, bound)
        return low, high


@dataclass(frozen=True)
class PositionFacts:
    """Where positions are: ticks per revolution, the single-turn tick range and its centre."""

    resolution: float  # ticks per revolution (4096 on X/MX; 1228.8 on AX/XL-320, whose 1024 ticks span 300 deg)
    min_tick: int
    max_tick: int
    deg_per_tick: float
    center_tick: int  # the tick at 0 degrees of the joint
    range_deg: float = 360.0  # degrees that min_tick..max_tick span

    def ticks_to_deg(self, ticks: float) -> float:
        """Degrees from the centre for a position in ticks."""
        return (ticks - self.center_tick) * self.deg_per_tick

    def deg_to_ticks(self, degrees: float) -> int:
        """The nearest tick for degrees from the centre (not clamped)."""
        return self.center_tick + round(degrees / self.deg_per_tick)


@dataclass(frozen=True)
class PhysicalFacts:
    """The motor's figures. Speed, torque and current are at ``nominal_voltage_v``."""

    no_load_speed_rpm: float
    stall_torque_nm: float
    nominal_voltage_v: float
    stall_current_a: float
    recommended_voltage_v: float
    input_voltage_min_v: float
    input_voltage_max_v: float
    gear_ratio: float
    operating_temperature_min_c: float
    operating_temperature_max_c: float
    temperature_limit_c: int  # the Temperature Limit item's initial value
    overload_time_s: float  # how long a stall lasts before an Overload Error (no e-Manual figure)
    weight_g: float
    standby_current_a: float | None = None
    no_load_current_a: float | None = None


@dataclass(frozen=True)
class Features:
    """Which instructions and control-table features the model has."""

    fast_sync_read: bool
    fast_bulk_read: bool
    bulk_read: bool
    sync_read: bool
    clear: bool  # the Clear instruction (multi-turn reset)
    reg_write: bool
    indirect: bool  # Indirect Address / Indirect Data


def _blank_index() -> dict:
    return {}


# Profile's fields that are mappings: read-only views, since profiles are cached and shared.
_MAPPINGS = ("baud_rates", "operating_modes", "hardware_error_bits", "mode_names")


def _plain(value: object) -> object:
    return dict(value) if isinstance(value, MappingProxyType) else value


@dataclass(frozen=True)
class Profile:
    """One Dynamixel model: its control table and facts, loaded from its TOML file."""

    name: str
    model_number: int
    protocol: int
    firmware_version: int
    format_version: str
    items: tuple[ControlItem, ...]
    baud_rates: Mapping[int, int]
    position: PositionFacts
    physical: PhysicalFacts
    operating_modes: Mapping[int, str]  # mode register value -> kind; {} where no register selects modes
    hardware_error_bits: Mapping[str, int]
    shutdown_default: int
    features: Features
    sources: tuple[str, ...]
    aliases: tuple[str, ...] = ()
    mode_select: str = "Operating Mode"  # the item that selects the mode, or "angle_limits"
    default_mode: str = "position"
    mode_names: Mapping[str, str] = field(default_factory=dict)  # e-Manual mode name -> kind
    baud_divisor: int | None = None  # Protocol 1.0: bps = baud_divisor / (code + 1) for any code
    unsourced: tuple[str, ...] = ()
    _by_name: dict = field(default_factory=_blank_index, init=False, repr=False, compare=False)
    _by_address: dict = field(default_factory=_blank_index, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in _MAPPINGS:  # a copy behind the view: the caller's dict cannot change it either
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))
        object.__setattr__(self, "_by_name", {item.name: item for item in self.items})
        object.__setattr__(self, "_by_address", {item.address: item for item in self.items})

    def __hash__(self) -> int:  # a mappingproxy has no hash; equal profiles share these fields
        return hash((self.name, self.model_number, self.items))

    def __reduce__(self) -> tuple:  # a mappingproxy cannot be pickled: rebuild from plain dicts
        return (Profile, tuple(_plain(getattr(self, f.name)) for f in fields(self) if f.init))

    def __repr__(self) -> str:
        return f"<Profile {self.name} (model {self.model_number}, Protocol {self.protocol}.0, {len(self.items)} items)>"

    def item(self, name: str) -> ControlItem:
        """The item of that name; UnknownItemError (a KeyError) names the model and near misses."""
        try:
            return self._by_name[name]
        except KeyError:
            near = difflib.get_close_matches(name, self._by_name, n=3, cutoff=0.6)
            hint = f"; did you mean {', '.join(repr(n) for n in near)}?" if near else ""
            raise UnknownItemError(f"{self.name} has no control-table item {name!r}{hint}") from None

    def has(self, name: str) -> bool:
        return name in self._by_name

    def item_at(self, address: int) -> ControlItem | None:
        """The item that starts at that address, or None."""
        return self._by_address.get(address)

    def items_in(self, start: int, length: int) -> list[ControlItem]:
        """Every item with at least one byte in start .. start + length - 1, by address."""
        end = start + length
        return [item for item in self.items if item.address < end and item.end > start]

    @property
    def eeprom_end(self) -> int:
        """The first RAM address: every EEPROM item lies below it."""
        return min(item.address for item in self.items if not item.eeprom)

    @property
    def table_size(self) -> int:
        """Bytes needed to hold the whole control table (address 0 to the end of the last item)."""
        return max(item.end for item in self.items)

    @property
    def modes(self) -> tuple[str, ...]:
        """The operating-mode kinds the model has, in MODE_KINDS order."""
        have = set(self.operating_modes.values()) | set(self.mode_names.values())
        return tuple(kind for kind in MODE_KINDS if kind in have)

    def mode_of(self, values: Mapping[str, int]) -> str:
        """The operating-mode kind for the present decoded values of the mode-selecting items."""
        if self.mode_select == ANGLE_LIMITS:
            wheel = values["CW Angle Limit"] == 0 and values["CCW Angle Limit"] == 0
            return "velocity" if wheel else "position"
        code = values[self.mode_select]
        try:
            return self.operating_modes[code]
        except KeyError:
            raise ValueError(f"{self.name}: {self.mode_select} {code} is not a mode it has") from None

    def bps_of(self, code: int) -> int | None:
        """The baud rate a Baud Rate value selects: from the table, else (Protocol 1.0) the
        divisor formula; None for a value the model does not have."""
        if code in self.baud_rates:
            return self.baud_rates[code]
        if self.baud_divisor and 0 <= code <= 254:
            return round(self.baud_divisor / (code + 1))
        return None

    def baud_code(self, bps: int) -> int:
        """The Baud Rate value for a bit rate; ValueError lists the rates there are."""
        for code, rate in self.baud_rates.items():
            if rate == bps:
                return code
        if self.baud_divisor and bps > 0:
            code = round(self.baud_divisor / bps) - 1
            if 0 <= code <= 254 and abs(self.baud_divisor / (code + 1) - bps) <= 0.03 * bps:
                return code
        rates = ", ".join(str(rate) for rate in sorted(self.baud_rates.values()))
        extra = f", or {self.baud_divisor} / (n + 1) within 3 %" if self.baud_divisor else ""
        raise ValueError(f"{self.name} has no baud rate {bps} bps (it has {rates}{extra})")


