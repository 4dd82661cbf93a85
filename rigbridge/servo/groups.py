"""Group transfers of the Dynamixel backend: sync, fast sync and bulk reads and writes.

Group reads send the SDK's own request packets and collect the status packets with the SDK's
``readRx``/``fastSyncReadRx`` here rather than in the SDK's group classes, which drop every
status error byte: that is how an Alert bit in a sync read is seen. This is the per-cycle path
of a rig (a Sync Write of Goal Position, a Sync Read of Present Position): kept lean, with
plans worked out once per (item, ids).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from dynamixel_sdk import (
    BROADCAST_ID,
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    GroupBulkRead,
    GroupBulkWrite,
    GroupSyncRead,
)

from rigbridge.errors import BusError, ServoTimeout
from rigbridge.firmware_profiles import ControlItem
from rigbridge.servo.registers import Registers, raw_value
from rigbridge.servo.transactor import Transactor

LOG = logging.getLogger("rigbridge.servo")

Unpack = Callable[[list[int]], int]  # status bytes -> decoded value
Pack = Callable[[int], list[int] | None]  # decoded value -> bytes to send (None: does not fit)
Blocks = dict[int, list[int]]  # servo id -> the data bytes of its status packet


@dataclass(frozen=True)
class _SyncReadPlan:
    """A sync read worked out once: the item, the SDK group that sends it, what may be used."""

    item: ControlItem
    ids: tuple[int, ...]
    group: GroupSyncRead
    expect: list[tuple[int, int]]  # (id, length) of each status packet
    sync: bool  # Sync Read exists (else: one read per servo)
    lacks_fast: int | None  # the first servo whose profile has no Fast Sync Read
    what: str
    fast_what: str
    unpack: Unpack
    signed: bool | None  # a plain integer item: whether it is signed (None: decode with ``unpack``)
    id_list: list[int]  # the ids, as a Fast Sync Read's status packet lists them
    fast_length: int  # the data length of that packet
    fast_offsets: tuple[int, ...]  # where each servo's data starts in it


@dataclass(frozen=True)
class _SyncWritePlan:
    """A sync write worked out once: where the item is on every servo, and its encoding."""

    item: ControlItem
    address: int
    size: int
    what: str
    pack: Pack
    plain: tuple[int, int, int, int]  # a plain integer's (lowest, highest, mask, size); lowest > highest: none


class GroupTransfers:
    """Sync and bulk reads and writes through ``link``; items are found by ``registers``, which
    also reads and writes one by one where a group instruction does not exist."""

    def __init__(self, link: Transactor, registers: Registers):
        self.link = link
        self.registers = registers
        self.fast_sync_read: bool | None = None  # None until probed; then whether it works here
        self._read_plans: dict[tuple[str, tuple[int, ...]], _SyncReadPlan] = {}
        self._write_plans: dict[tuple[str, tuple[int, ...]], _SyncWritePlan] = {}
        registers.on_new_profiles.append(self._forget_plans)

    def _forget_plans(self) -> None:
        self._read_plans.clear()
        self._write_plans.clear()

    # ---- group reads -----------------------------------------------------------------------

    def sync_read(self, name: str, ids: Iterable[int], *, fast: bool | None = None,
                  while_waiting: Callable[[], None] | None = None) -> dict[int, int]:
        """One register of many servos in one transaction (Protocol 2.0).

        ``fast``: None uses Fast Sync Read (one status packet for all) when every servo's
        profile has it and it worked the first time it was tried on this bus (the probe; a
        failed probe falls back to Sync Read for good); True insists, False never. Protocol 1.0
        servos have no sync read: they are read one by one. When a servo does not answer, each
        servo is pinged to name the missing one. ``while_waiting`` runs once, right after the
        first request went out (see ServoBus.sync_read).
        """
        # A rig asks for the same tuple of ids every cycle: it is the plan's key as it stands.
        plan = self._read_plans.get((name, ids)) if type(ids) is tuple else None
        if plan is None or plan.group.port is not self.link.port:
            unique = tuple(dict.fromkeys(ids))
            if not unique:
                if while_waiting is not None:
                    while_waiting()
                return {}
            plan = self._read_plans.get((name, unique))
            if plan is None or plan.group.port is not self.link.port:
                plan = self._read_plan(name, unique)
        ids = plan.ids
        waiting = _Once(while_waiting) if while_waiting is not None else None
        if not plan.sync:
            self.link.counters["sync_read_fallbacks"] += 1
            values = {i: int(self.registers.read(name, i)) for i in ids}
            if waiting is not None:
                waiting()
            return values
        if fast and plan.lacks_fast is not None:
            model = self.link.models[plan.lacks_fast].name
            raise BusError(f"{plan.fast_what}: servo {plan.lacks_fast} ({model}) has no Fast Sync Read",
                           plan.lacks_fast, plan.fast_what)
        if fast or (fast is None and plan.lacks_fast is None and self.fast_sync_read is not False):
            probing = fast is None and self.fast_sync_read is None
            try:
                values = self._fast_read(plan, probe=probing, while_waiting=waiting)
            except BusError:
                if not probing:
                    raise
                # Unsupported, or a servo is missing? Only a Sync Read that works says which.
                blocks = self._group_read(plan.what, plan.group.txPacket, plan.expect, waiting)
                self.link.counters["sync_reads"] += 1
                self._fast_verdict(False, plan.what)
                return _decoded(plan, blocks)
            if probing:
                self._fast_verdict(True, plan.what)
            self.link.counters["fast_sync_reads"] += 1
            return values
        blocks = self._group_read(plan.what, plan.group.txPacket, plan.expect, waiting)
        self.link.counters["sync_reads"] += 1
        return _decoded(plan, blocks)

    def _read_plan(self, name: str, ids: tuple[int, ...]) -> _SyncReadPlan:
        """What a sync read of this item from these servos needs (made again for a new port)."""
        link = self.link
        item = self._common_item(name, ids)
        profiles = [link.models[i] for i in ids]
        group = GroupSyncRead(link.port, link.packets, item.address, item.size)
        for i in ids:
            group.addParam(i)
        plan = _SyncReadPlan(item, ids, group, [(i, item.size) for i in ids],
                             link.protocol == 2 and all(p.features.sync_read for p in profiles),
                             next((i for i, p in zip(ids, profiles) if not p.features.fast_sync_read), None),
                             f"SYNC READ {name}", f"FAST SYNC READ {name}", _codec(item)[0], _signed(item), list(ids),
                             (item.size + 4) * len(ids), tuple(k * (item.size + 4) + 2 for k in range(len(ids))))
        self._read_plans[name, ids] = plan
        return plan

    def _fast_verdict(self, works: bool, what: str) -> None:
        self.fast_sync_read = works
        self.link.counters["fast_sync_read_probes"] += 1
        if not works:
            self.link.counters["fast_sync_read_fallbacks"] += 1
            LOG.info("%s: Fast Sync Read got no valid answer on %s; using Sync Read on this bus", what, self.link.spec)

    def bulk_read(self, requests: Sequence[tuple[int, str]]) -> dict[tuple[int, str], int]:
        """Items of several servos, of any models, in one transaction (Protocol 2.0 Bulk Read).

        ``requests`` are (id, item name) pairs; several items of one servo are read as one
        span. Where there is no Bulk Read (Protocol 1.0, a profile without it) they are read
        one by one. A missing servo is named as in ``sync_read``.
        """
        link, registers = self.link, self.registers
        requests = list(dict.fromkeys(requests))
        if not requests:
            return {}
        items = {(i, name): registers.item(name, i) for i, name in requests}
        spans: dict[int, list[int]] = {}  # id -> [start, end)
        for (i, _), item in items.items():
            span = spans.setdefault(i, [item.address, item.end])
            span[0], span[1] = min(span[0], item.address), max(span[1], item.end)
        if link.protocol != 2 or not all(link.models[i].features.bulk_read for i in spans):
            link.counters["bulk_read_fallbacks"] += 1
            return {(i, name): int(registers.read(name, i)) for i, name in requests}
        group = GroupBulkRead(link.port, link.packets)
        for i, (start, end) in spans.items():
            group.addParam(i, start, end - start)
        blocks = self._group_read("BULK READ", group.txPacket, [(i, end - start) for i, (start, end) in spans.items()])
        link.counters["bulk_reads"] += 1
        out = {}
        for (i, name), item in items.items():
            at = item.address - spans[i][0]
            out[i, name] = item.decode(int.from_bytes(bytes(blocks[i][at:at + item.size]), "little"))
        return out

    def _group_read(self, what: str, send: Callable[[], int], expect: list[tuple[int, int]],
                    while_waiting: Callable[[], None] | None = None) -> Blocks:
        """Send a group read (the SDK's packet), then collect each servo's status packet with
        the SDK's ``readRx``, keeping the error bytes the SDK's group classes drop;
        ``while_waiting`` runs between the two (the replies wait in the port's buffer)."""
        if self.registers.return_levels:
            for i, _ in expect:
                self.registers.check_answers(i, what)
        link = self.link
        with link.lock:
            link.check_open()
            read_rx, port, counters, alerts = link.packets.readRx, link.port, link.counters, link.alerts
            for attempt in range(link.retries + 1):
                counters["sent"] += 1
                blocks: Blocks = {}
                troubled: list[tuple[int, int]] = []
                failed: int | None = None
                try:  # the happy path without a context manager: it runs every cycle
                    result = send()
                    if result == COMM_SUCCESS:
                        if while_waiting is not None:
                            while_waiting()
                        for i, length in expect:
                            data, result, error = read_rx(port, i, length)
                            if result != COMM_SUCCESS:
                                failed = i
                                break
                            blocks[i] = data
                            if error or alerts:
                                troubled.append((i, error))
                except BaseException:
                    with link.sdk(what):  # resets is_using; a failing port becomes a PortError
                        raise
                port.is_using = False
                if result == COMM_SUCCESS:
                    for i, error in troubled:
                        link.check_status(what, i, error)
                    return blocks
                link.count_failure(result, attempt < link.retries)
            raise self._group_failure(what, [i for i, _ in expect], failed, result)

    def _fast_read(self, plan: _SyncReadPlan, probe: bool = False,
                   while_waiting: Callable[[], None] | None = None) -> dict[int, int]:
        """Fast Sync Read: one status packet, ID 0xFE, holding [error, id, data, crc] per servo;
        the values, decoded. A probe is one try; ``while_waiting`` runs between request and reply."""
        ids, size, what = plan.ids, plan.item.size, plan.fast_what
        if self.registers.return_levels:
            for i in ids:
                self.registers.check_answers(i, what)
        link = self.link
        segment, retries = size + 4, 0 if probe else link.retries
        with link.lock:
            link.check_open()
            alerts = link.alerts
            for attempt in range(retries + 1):
                link.counters["sent"] += 1
                try:  # the happy path without a context manager: it runs every cycle
                    # The SDK's Fast Sync Read request (GroupSyncRead.fastSyncReadTxPacket without its checks)
                    result = link.packets.syncReadTx(link.port, plan.item.address, size, plan.id_list, len(ids), True)
                    if result == COMM_SUCCESS:
                        if while_waiting is not None:
                            while_waiting()
                        raw, result, _ = link.packets.fastSyncReadRx(link.port, BROADCAST_ID, segment * len(ids))
                except BaseException:
                    with link.sdk(what):  # resets is_using; a failing port becomes a PortError
                        raise
                link.port.is_using = False
                if result == COMM_SUCCESS:
                    if raw[1::segment] == plan.id_list and len(raw) == plan.fast_length:
                        # Every servo answered, in the request's order: the status packet as the e-Manual lays it out.
                        if alerts or any(raw[0::segment]):
                            for i, error in zip(ids, raw[0::segment]):
                                link.check_status(what, i, error)
                        if plan.signed is None:
                            unpack = plan.unpack
                            return {i: unpack(raw[k:k + size]) for i, k in zip(ids, plan.fast_offsets)}
                        signed, from_bytes = plan.signed, int.from_bytes  # inline: no call per servo
                        return {i: from_bytes(raw[k:k + size], "little", signed=signed)
                                for i, k in zip(ids, plan.fast_offsets)}
                    entries = {raw[k + 1]: (raw[k], raw[k + 2:k + 2 + size]) for k in range(0, len(raw), segment)
                               if len(raw) >= k + segment}
                    if set(entries) == set(ids):
                        for i in ids:
                            error = entries[i][0]
                            if error or alerts:  # else there is nothing to check: skipped, every cycle
                                link.check_status(what, i, error)
                        return _decoded(plan, {i: entries[i][1] for i in ids})
                    result = COMM_RX_TIMEOUT if len(entries) < len(ids) else COMM_RX_CORRUPT
                link.count_failure(result, attempt < retries)
            if probe:
                raise link.comm_error(what, None, result, 0)  # no pings: the Sync Read that follows tells
            raise self._group_failure(what, list(ids), None, result)

    def _group_failure(self, what: str, ids: list[int], failed: int | None, result: int) -> BusError:
        """Name the servo a group read lost: the first that does not answer a ping."""
        link = self.link
        link.counters["group_read_failures"] += 1
        for i in ids:
            try:
                link.ping(i)
            except ServoTimeout:
                return ServoTimeout(f"{what} failed: servo {i} does not answer on {link.spec} "
                                    "(check its power, cable, ID and baud rate)", i, what)
        return link.comm_error(what, failed, result)

    # ---- group writes ----------------------------------------------------------------------

    def sync_write(self, name: str, values: Mapping[int, int]) -> None:
        """One register of many servos in one packet; no servo answers a sync write."""
        if not values:
            return
        ids = tuple(values)
        plan = self._write_plans.get((name, ids)) or self._write_plan(name, ids)
        param: list[int] = []  # [id, data...] per servo: the SDK's Sync Write parameters
        low, high, mask, size = plan.plain
        for i, value in values.items():
            if type(value) is not int:  # a goal is an int; anything else is checked, not cut
                value = raw_value(plan.item, value, i)
            if low <= value <= high:  # a plain integer that fits: its bytes, inline
                param.append(i)
                param += (value & mask).to_bytes(size, "little")
                continue
            data = plan.pack(value)
            if data is None:
                data = self.registers.encode(plan.item, value, i)  # raises the error that names the servo
            param.append(i)
            param += data
        link = self.link
        with link.lock:
            if link.closed:
                link.check_open()
            link.counters["sent"] += 1
            port = link.port
            try:
                result = link.packets.syncWriteTxOnly(port, plan.address, plan.size, param, len(param))
            except BaseException:
                with link.sdk(plan.what):  # turns a failing port into a PortError
                    raise
            port.is_using = False
        if result != COMM_SUCCESS:
            raise link.comm_error(plan.what, None, result)

    def _write_plan(self, name: str, ids: tuple[int, ...]) -> _SyncWritePlan:
        item = self._common_item(name, ids)
        plan = _SyncWritePlan(item, item.address, item.size, f"SYNC WRITE {name}", _codec(item)[1], _plain(item))
        self._write_plans[name, ids] = plan
        return plan

    def bulk_write(self, values: Mapping[tuple[int, str], int]) -> None:
        """Items of several servos, of any models, in one packet per round (Bulk Write).

        Adjacent items of one servo go out as one block; a servo with items apart gets one
        block per round, each round one packet. Protocol 1.0 has no Bulk Write: each item is
        written on its own (and answered).
        """
        link, registers = self.link, self.registers
        if link.protocol != 2:
            link.counters["bulk_write_fallbacks"] += 1
            for (i, name), value in values.items():
                registers.write(name, i, value)
            return
        items = {key: registers.item(key[1], key[0]) for key in values}
        blocks: dict[int, list[tuple[int, list[int]]]] = {}  # id -> [(address, bytes)], by address
        for (i, name), item in sorted(items.items(), key=lambda kv: (kv[0][0], kv[1].address)):
            data = registers.encode(item, raw_value(item, values[i, name], i), i)
            runs = blocks.setdefault(i, [])
            if runs and runs[-1][0] + len(runs[-1][1]) == item.address:
                runs[-1][1].extend(data)
            else:
                runs.append((item.address, data))
        with link.lock:
            link.check_open()
            while blocks:
                group = GroupBulkWrite(link.port, link.packets)
                for i in list(blocks):
                    address, data = blocks[i].pop(0)
                    group.addParam(i, address, len(data), data)
                    if not blocks[i]:
                        del blocks[i]
                link.counters["sent"] += 1
                with link.sdk("BULK WRITE"):
                    result = group.txPacket()
                if result != COMM_SUCCESS:
                    raise link.comm_error("BULK WRITE", None, result)
                link.counters["bulk_writes"] += 1

    def _common_item(self, name: str, ids: Iterable[int]) -> ControlItem:
        items = {i: self.registers.item(name, i) for i in ids}
        places = {(it.address, it.size) for it in items.values()}
        if len(places) != 1:
            raise BusError(f"{name} is not at one address on servos {list(items)}: use a bulk read or write")
        return next(iter(items.values()))


def _decoded(plan: _SyncReadPlan, blocks: Blocks) -> dict[int, int]:
    """Each servo's value from the data bytes of its status packet."""
    if plan.signed is not None:  # a plain integer: int.from_bytes inline, no call per servo
        signed, from_bytes = plan.signed, int.from_bytes
        return {i: from_bytes(blocks[i], "little", signed=signed) for i in plan.ids}
    unpack = plan.unpack
    return {i: unpack(blocks[i]) for i in plan.ids}


def _plain(item: ControlItem) -> tuple[int, int, int, int]:
    """(lowest, highest, mask, size) of a plain integer item; an empty range for any other."""
    signed = _signed(item)
    bits = 8 * item.size
    if signed is None:
        return 1, 0, 0, item.size
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    return low, high, (1 << bits) - 1, item.size


def _signed(item: ControlItem) -> bool | None:
    """Whether a plain integer item is signed; None for any other encoding."""
    return {"unsigned": False, "twos_complement": True}.get(item.encoding)


def _codec(item: ControlItem) -> tuple[Unpack, Pack]:
    """Quick equivalents of ``item.decode``/``item.encode`` on bytes, for the per-cycle path."""
    size, signed = item.size, item.encoding == "twos_complement"
    if item.encoding not in ("unsigned", "twos_complement"):
        def decode(data: list[int]) -> int:
            return item.decode(int.from_bytes(bytes(data), "little"))

        def encode(value: int) -> list[int] | None:
            try:
                return list(item.encode(value).to_bytes(size, "little"))
            except ValueError:
                return None

        return decode, encode
    bits = 8 * size
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    mask = (1 << bits) - 1

    def unpack(data: list[int]) -> int:
        return int.from_bytes(data, "little", signed=signed)  # from any iterable of byte values

    def pack(value: int) -> list[int] | None:
        return list((value & mask).to_bytes(size, "little")) if low <= value <= high else None

    return unpack, pack


class _Once:
    """Calls ``work`` the first time it is called, then never again: a retried read does not
    repeat the work done while the first request was on the wire."""

    __slots__ = ("work",)

    def __init__(self, work: Callable[[], None] | None):
        self.work = work

    def __call__(self) -> None:
        work, self.work = self.work, None
        if work is not None:
            work()
