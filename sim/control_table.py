"""A servo's control table as bytes, with the e-Manual's rules for reading and writing it.

The table knows items (from the firmware profile) but nothing of motion: it answers "may
these bytes be written here, and if not, which error?" and stores them. The servo decides
what a write means.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from enum import IntEnum
from typing import NamedTuple

from rigbridge.firmware_profiles import ControlItem, ModeRange, Profile
from rigbridge.sim.protocol2 import StatusError


class Fault(IntEnum):
    """Why a request is refused: the status errors of Protocol 2.0 (e-Manual, "Status Packet",
    Error field), plus NONE. The bus maps them to Protocol 1.0's error bits for 1.0 servos."""

    NONE = 0
    RESULT_FAIL = StatusError.RESULT_FAIL.value
    INSTRUCTION = StatusError.INSTRUCTION.value
    CRC = StatusError.CRC.value
    DATA_RANGE = StatusError.DATA_RANGE.value
    DATA_LENGTH = StatusError.DATA_LENGTH.value
    DATA_LIMIT = StatusError.DATA_LIMIT.value
    ACCESS = StatusError.ACCESS.value


# Fault.NONE under a plain module name, for the paths a sync cycle runs per servo: naming an
# IntEnum member is a class attribute lookup that costs about 0.2 us on CPython 3.11.
OK = Fault.NONE


class ItemWrite(NamedTuple):
    """One whole item of a write request: the item and its decoded value (a named tuple:
    one is made per servo per Sync Write)."""

    item: ControlItem
    value: int


class ControlTable:
    _IDENTITY = frozenset(("ID", "Baud Rate"))

    def __init__(self, profile: Profile):
        self.profile = profile
        # Called when ID or Baud Rate changes: a bus keeps who is on its wire until then
        # (see VirtualBus._roster).
        self.identity_watchers: list[Callable[[], None]] = []
        self.data = bytearray(profile.table_size)
        self._named = {item.name: item for item in profile.items}
        # name -> decoded value, kept in step with the bytes by put and restore; the servo's hot
        # paths read it directly (read-only), a dict lookup instead of a decode.
        self.decoded: dict[str, int] = {}
        self._ranges: dict[tuple[int, str | None], ModeRange] = {}  # (address, mode) -> the item's range there
        self._layouts: dict[tuple[int, int], tuple[tuple[ControlItem, ...], Fault]] = {}  # see _layout
        # name -> signed, for items whose bytes int.from_bytes / int.to_bytes read and write as
        # decode / encode do; the rest (sign-magnitude) go through the item's own methods.
        self._plain = {item.name: item.encoding == "twos_complement" for item in profile.items
                       if item.encoding in ("unsigned", "twos_complement")}
        self._owner: list[ControlItem | None] = [None] * profile.table_size  # address -> item covering that byte
        for item in profile.items:
            for offset in range(item.size):
                self._owner[item.address + offset] = item
        self.reset(eeprom=True)

    # ---- raw and typed access ------------------------------------------------------------

    def reset(self, eeprom: bool) -> None:
        """Initial values: RAM always, EEPROM too on a factory reset."""
        for item in self.profile.items:
            if eeprom or not item.eeprom:
                self.put(item, item.initial if item.initial is not None else 0)

    def item(self, name: str) -> ControlItem:
        item = self._named.get(name)
        return item if item is not None else self.profile.item(name)  # the profile names the model

    def has(self, name: str) -> bool:
        return name in self._named

    def get(self, name_or_item: str | ControlItem) -> int:
        return self.decoded[name_or_item if isinstance(name_or_item, str) else name_or_item.name]

    def put(self, name_or_item: str | ControlItem, value: int) -> None:
        """Store a value without any check: for the servo's own updates of its state."""
        item = self._named[name_or_item] if isinstance(name_or_item, str) else name_or_item
        value, name = int(value), item.name
        signed = self._plain.get(name)
        try:
            if signed is None:
                raw = item.encode(value).to_bytes(item.size, "little")
            else:
                raw = value.to_bytes(item.size, "little", signed=signed)
        except OverflowError:
            item.encode(value)  # does not fit: raise the item's own ValueError
            raise
        self.data[item.address:item.address + item.size] = raw
        self.decoded[name] = value  # decode(encode(v)) == v for every v that fits
        if name in self._IDENTITY:
            self._identity_changed()

    def restore(self, address: int, data: bytes) -> None:
        """Put raw bytes back (EEPROM across a reboot)."""
        self.data[address:address + len(data)] = data
        self._identity_changed()  # the bytes may hold a new ID or Baud Rate
        end = address + len(data)
        for item in self.profile.items:
            if item.address < end and item.address + item.size > address:
                raw = int.from_bytes(self.data[item.address:item.address + item.size], "little")
                self.decoded[item.name] = item.decode(raw)

    def _identity_changed(self) -> None:
        for watcher in self.identity_watchers:
            watcher()

    def read_bytes(self, address: int, length: int) -> bytes | Fault:
        if length < 0 or address < 0 or address + length > len(self.data):
            return Fault.ACCESS
        return bytes(self.data[address:address + length])

    # ---- checked writes ------------------------------------------------------------------

    def split_write(self, address: int, data: bytes) -> list[ItemWrite] | Fault:
        """The items a write covers, or the fault that refuses it (nothing is stored)."""
        key = (address, len(data))
        layout = self._layouts.get(key)
        if layout is None:
            layout = self._layouts[key] = self._layout(address, len(data))
        items, fault = layout
        writes: list[ItemWrite] = []
        plain = self._plain
        for item in items:  # decoded in address order: a bad value before a bad layout wins
            at = item.address - address
            raw = data[at:at + item.size]
            signed = plain.get(item.name)
            if signed is not None:
                writes.append(ItemWrite(item, int.from_bytes(raw, "little", signed=signed)))
                continue
            try:
                value = item.decode(int.from_bytes(raw, "little"))
            except ValueError:  # e.g. a sign-magnitude speed with bits above the direction bit
                return Fault.DATA_RANGE
            writes.append(ItemWrite(item, value))
        return writes if fault is OK else fault

    def _layout(self, address: int, length: int) -> tuple[tuple[ControlItem, ...], Fault]:
        """The writable items that tile [address, address + length) from its start, and the
        fault met after them (NONE if they cover it all).

        Depends on the addresses only, so split_write keeps it per (address, length)."""
        end = address + length
        if address < 0 or end > len(self.data) or not length:
            return (), Fault.ACCESS if length else Fault.DATA_LENGTH
        items: list[ControlItem] = []
        at = address
        while at < end:
            item = self._owner[at]
            if item is None:
                return tuple(items), Fault.ACCESS  # an address no item lives at
            if item.address != at or item.address + item.size > end:
                return tuple(items), Fault.DATA_LENGTH  # part of an item
            if not item.writable:
                return tuple(items), Fault.ACCESS
            items.append(item)
            at += item.size
        return tuple(items), Fault.NONE

    def range_fault(self, write: ItemWrite, mode: str | None = None) -> Fault:
        """DATA_RANGE outside the item's fixed range, DATA_LIMIT outside a range that another
        item sets (e.g. Goal Position beyond Max Position Limit), in the given operating mode."""
        item, value = write.item, write.value
        key = (item.address, mode)
        spec = self._ranges.get(key)
        if spec is None:
            spec = self._ranges[key] = item.range_for(mode)
        if (spec.minimum is not None and value < spec.minimum) or (spec.maximum is not None and value > spec.maximum):
            return Fault.DATA_RANGE
        limits = self.decoded  # the limit items' values, without a call each (a Sync Write checks every goal)
        if spec.min_item is not None:
            bound = limits[spec.min_item]
            if value < (-bound if spec.min_negated else bound):
                return Fault.DATA_LIMIT
        if spec.max_item is not None and value > limits[spec.max_item]:
            return Fault.DATA_LIMIT
        return OK

    @property
    def values(self) -> Mapping[str, int]:
        """Present decoded values by item name, read when asked."""
        return _Values(self)


class _Values(Mapping[str, int]):
    def __init__(self, table: ControlTable):
        self._table = table

    def __getitem__(self, name: str) -> int:
        return self._table.get(name)

    def __iter__(self) -> Iterator[str]:
        return (item.name for item in self._table.profile.items)

    def __len__(self) -> int:
        return len(self._table.profile.items)
