"""The virtual bus: bytes in, bytes out, for every servo on one wire.

One engine behind every transport (in-process, pty, TCP): a transport hands ``handle`` the
bytes a client wrote and the baud rate it is talking at, and sends back what ``handle``
returns, each reply after its delay. The engine decodes instruction packets (Protocol 2.0
and 1.0 can share a wire), lets each addressed servo answer as the e-Manual says, and
applies the faults a test asked for.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import InitVar, dataclass, field
from typing import NamedTuple

from rigbridge.sim import protocol1 as p1
from rigbridge.sim import protocol2 as p2
from rigbridge.sim.clock import RealClock, SimClock
from rigbridge.sim.control_table import OK, Fault
from rigbridge.sim.servo import VirtualServo

BROADCAST = 0xFE
Ins1, Ins2 = p1.Instruction, p2.Instruction
BITS_PER_BYTE = 10  # 8N1 on the wire
LINE_QUIET_S = 0.0015  # e-Manual, Protocol 2.0: a packet's bytes come at most 1.5 ms apart


@dataclass
class Faults:
    """What a test wants to go wrong for one servo. Counts run down as they are used."""

    drop_replies: int = 0  # the next n replies are never sent
    corrupt_replies: int = 0  # the next n replies have a wrong CRC or checksum
    delay_s: float = 0.0  # every reply arrives this much later (past the client's timeout?)
    vanished: bool = False  # the servo hears nothing and says nothing until it returns
    noise: bytes = b""  # sent on the line before each reply
    error_bits: int = 0  # OR-ed into every status packet's error byte
    # Faults mid-run: seconds on the bus's clock from when they are set; each takes effect at the
    # first packet on or after its time (within a tick of a rig), then reads None again.
    vanish_after_s: float | None = None  # then ``vanished``
    overload_at_s: float | None = None  # then an Overload Error, as a stall past its time gives
    # Called when ``vanished`` changes: a vanishing servo leaves its bus's roster.
    on_vanished: InitVar[Callable[[], None] | None] = None
    # The bus's clock and what to tell it when a fault is scheduled (it then checks the schedule).
    now_s: InitVar[Callable[[], float] | None] = None
    on_scheduled: InitVar[Callable[[Faults], None] | None] = None

    def __post_init__(self, on_vanished: Callable[[], None] | None, now_s: Callable[[], float] | None,
                      on_scheduled: Callable[[Faults], None] | None) -> None:
        self._on_vanished = on_vanished
        self._now_s = now_s or (lambda: 0.0)
        self._on_scheduled = on_scheduled
        self.due_s: dict[str, float] = {}  # scheduled fault -> when it is due, on the bus's clock

    def __setattr__(self, name: str, value: object) -> None:
        super().__setattr__(name, value)
        if name == "vanished":
            told = self.__dict__.get("_on_vanished")  # not there yet while __init__ runs
            if told is not None:
                told()
        elif name in SCHEDULED and "due_s" in self.__dict__:
            if value is None:
                self.due_s.pop(name, None)
            else:
                self.due_s[name] = self._now_s() + float(value)  # type: ignore[arg-type]
                if self._on_scheduled is not None:
                    self._on_scheduled(self)


SCHEDULED = ("vanish_after_s", "overload_at_s")


class Reply(NamedTuple):
    """Bytes for the client, to be sent ``delay_s`` after the request ended (a named tuple:
    one is made per servo per Sync Read)."""

    data: bytes
    delay_s: float


@dataclass
class Exchange:
    """One request and what came back, kept when the bus records."""

    t_s: float
    request: bytes
    packets: list = field(default_factory=list)
    replies: list[Reply] = field(default_factory=list)


# The instruction sets the dispatch tests every packet against, as plain ints: naming an IntEnum
# member is a slow class attribute lookup on CPython 3.11 (about 0.2 us), a rig's cycle names a
# dozen of them, and the sets are fixed.
_PING2, _SYNC_WRITE2 = int(Ins2.PING), int(Ins2.SYNC_WRITE)
_GROUP_READS2 = frozenset(map(int, (Ins2.SYNC_READ, Ins2.FAST_SYNC_READ, Ins2.BULK_READ, Ins2.FAST_BULK_READ)))
_SYNC_READS2 = frozenset(map(int, (Ins2.SYNC_READ, Ins2.FAST_SYNC_READ)))
_FAST_READS2 = frozenset(map(int, (Ins2.FAST_SYNC_READ, Ins2.FAST_BULK_READ)))
_GROUP_WRITES2 = frozenset(map(int, (Ins2.SYNC_WRITE, Ins2.BULK_WRITE)))

_FEATURE_OF: dict[int, str] = {Ins2.SYNC_READ: "sync_read", Ins2.FAST_SYNC_READ: "fast_sync_read",
                               Ins2.BULK_READ: "bulk_read", Ins2.FAST_BULK_READ: "fast_bulk_read"}

# Protocol 1.0 has error bits where 2.0 has error numbers; any other refusal is a Range error.
_ERROR_BIT1 = {Fault.NONE: 0, Fault.INSTRUCTION: int(p1.ErrorBit.INSTRUCTION), Fault.CRC: int(p1.ErrorBit.CHECKSUM)}
_RANGE1, _ANGLE_LIMIT1 = int(p1.ErrorBit.RANGE), int(p1.ErrorBit.ANGLE_LIMIT)


def _supports(servo: VirtualServo, code: int) -> bool:
    return bool(getattr(servo.profile.features, _FEATURE_OF[code]))


def _first_with_id(servos: list[VirtualServo], servo_id: int) -> VirtualServo | None:
    return next((s for s in servos if s.id == servo_id), None)


def _read_answer(result: bytes | Fault) -> tuple[Fault, bytes]:
    """A read's fault and data: a refused read answers with its error and no data (a padded
    answer could overflow Length)."""
    return (result, b"") if isinstance(result, Fault) else (OK, result)


def _writes_goal_position(servo: VirtualServo, code: int, params: bytes) -> bool:
    """Is this a Protocol 1.0 (Reg) Write that starts at Goal Position?"""
    if code not in (Ins1.WRITE, Ins1.REG_WRITE) or not params:
        return False
    item = servo.profile.item_at(params[0])
    return item is not None and item.name == "Goal Position"


class _Roster:
    """The servos on the wire for one protocol at one baud rate, and lookups derived from them.

    The bus keeps it while the same servos are on the bus, no ID or Baud Rate changed in any
    control table and no servo vanished or came back (the bus's version counts these):
    rebuilding it for every packet was a sizeable part of a sync cycle."""

    def __init__(self, on_wire: list[VirtualServo]):
        self.on_wire = on_wire
        self.by_id = {s.id: s for s in on_wire}
        self._readers: dict[int, tuple[list[VirtualServo], dict[int, VirtualServo]]] = {}

    def readers(self, code: int) -> tuple[list[VirtualServo], dict[int, VirtualServo]]:
        """The servos that know a group read instruction, as a list and by ID."""
        found = self._readers.get(code)
        if found is None:
            knowing = [s for s in self.on_wire if _supports(s, code)]
            found = self._readers[code] = (knowing, {s.id: s for s in knowing})
        return found


class VirtualBus:
    def __init__(self, servos: Iterable[VirtualServo] = (), clock: SimClock | None = None, *,
                 wire_timing: bool = False, record: bool = False):
        self.clock = clock or RealClock()
        self.servos: list[VirtualServo] = []
        self.faults: dict[VirtualServo, Faults] = {}
        self.wire_timing = wire_timing
        self.record = record
        self.log: list[Exchange] = []
        self.noise_on_line = b""  # bytes injected once before the next reply, whoever sends it
        self._decoders = {1: p1.Decoder(), 2: p2.Decoder()}
        self._lock = threading.Lock()
        self._last_bytes = 0.0
        # Moves whenever who hears what may have changed: a servo added, an ID or Baud Rate
        # written, a servo vanished or back. Cached rosters are kept with the version they saw.
        self._version = 0
        self._rosters: dict[tuple[int, int | None], tuple[int, _Roster | None]] = {}
        self._scheduled: list[Faults] = []  # faults with something due (checked on each packet)
        for servo in servos:
            self.add(servo)

    def add(self, servo: VirtualServo) -> VirtualServo:
        if servo.clock is not self.clock:
            servo.clock = self.clock
        self.servos.append(servo)
        if servo not in self.faults:
            self.faults[servo] = Faults(on_vanished=self._roster_changed, now_s=self.clock.now_s,
                                        on_scheduled=self._schedule)
            servo.table.identity_watchers.append(self._roster_changed)
        self._roster_changed()
        return servo

    def _roster_changed(self) -> None:
        self._version += 1

    def servo(self, servo_id: int, protocol: int | None = None) -> VirtualServo:
        for s in self.servos:
            if s.id == servo_id and (protocol is None or s.profile.protocol == protocol):
                return s
        raise KeyError(f"no virtual servo with id {servo_id} on this bus")

    @property
    def lock(self) -> threading.Lock:
        """Held while the engine answers a packet: hold it to change a servo between packets
        (a hand moving a joint), so that no answer sees the change half made."""
        return self._lock

    def faults_of(self, servo_id: int) -> Faults:
        return self.faults[self.servo(servo_id)]

    def _schedule(self, faults: Faults) -> None:
        if not any(f is faults for f in self._scheduled):
            self._scheduled.append(faults)

    def _run_schedule(self) -> None:
        """Scheduled faults that are due now take effect."""
        now = self.clock.now_s()
        for servo, faults in self.faults.items():
            if not any(f is faults for f in self._scheduled):
                continue
            for name, due in list(faults.due_s.items()):
                if now < due:
                    continue
                setattr(faults, name, None)
                if name == "vanish_after_s":
                    faults.vanished = True
                else:
                    servo.overload()
        self._scheduled = [f for f in self._scheduled if f.due_s]

    # ---- the engine ----------------------------------------------------------------------

    def handle(self, data: bytes, baud_bps: int | None = None) -> list[Reply]:
        """Everything the servos say in answer to these bytes, in the order they say it."""
        with self._lock:
            now = time.monotonic()
            if now - self._last_bytes > LINE_QUIET_S:
                for decoder in self._decoders.values():
                    decoder.timeout()  # a packet cut short long ago will not be finished
            self._last_bytes = now
            if self._scheduled:
                self._run_schedule()
            exchange = Exchange(self.clock.now_s(), bytes(data)) if self.record else None
            replies: list[Reply] = []
            for protocol, decoder in self._decoders.items():
                roster = self._roster(protocol, baud_bps)
                if roster is None:
                    continue  # nobody on the wire speaks it: no need to decode it
                for packet in decoder.feed(data):
                    if exchange is not None:
                        exchange.packets.append(packet)
                    if roster.on_wire:
                        if protocol == 2:
                            replies += self._dispatch2(packet, roster, baud_bps)
                        else:
                            replies += self._dispatch1(packet, roster, baud_bps)
            if exchange is not None:
                exchange.replies = replies
                self.log.append(exchange)
            return replies

    def _roster(self, protocol: int, baud_bps: int | None) -> _Roster | None:
        """Who hears this protocol at this rate (None: nobody on the bus speaks it)."""
        version = self._version
        cached = self._rosters.get((protocol, baud_bps))
        if cached is not None and cached[0] == version:
            return cached[1]
        speakers = [s for s in self.servos if s.profile.protocol == protocol]
        roster = None
        if speakers:
            roster = _Roster([s for s in speakers if s.hears(baud_bps) and not self.faults[s].vanished])
        if len(self._rosters) > 16:
            self._rosters.clear()  # a client trying many rates: keep only recent ones
        self._rosters[(protocol, baud_bps)] = (version, roster)
        return roster

    def _send(self, servo: VirtualServo, status: bytes, baud_bps: int | None,
              after_s: float = 0.0) -> tuple[list[Reply], float]:
        """The reply a status becomes, after the servo's faults, and when its last byte is out.

        Its delay: Return Delay Time, then the bytes' wire time, if emulated."""
        faults = self.faults[servo]
        if faults.drop_replies:
            faults.drop_replies -= 1
            return [], after_s
        if faults.corrupt_replies:
            faults.corrupt_replies -= 1
            status = status[:-1] + bytes([status[-1] ^ 0xFF])
        data = faults.noise + self.noise_on_line + status if faults.noise or self.noise_on_line else status
        self.noise_on_line = b""
        delay = after_s + faults.delay_s
        if self.wire_timing and baud_bps:
            delay += servo.return_delay_s
            done = delay + len(data) * BITS_PER_BYTE / baud_bps
        else:
            done = delay
        return [Reply(data, delay)], done

    # ---- Protocol 2.0 --------------------------------------------------------------------

    def _error2(self, servo: VirtualServo, fault: Fault = Fault.NONE) -> int:
        error = int(fault) | self.faults[servo].error_bits
        if servo.hardware_error:
            error |= p2.ALERT  # e-Manual: the Alert bit while Hardware Error Status is not 0
        return error

    def _dispatch2(self, packet, roster: _Roster, baud_bps: int | None) -> list[Reply]:
        servos = roster.on_wire
        if isinstance(packet, p2.DecodeFault):
            target = _first_with_id(servos, packet.id)
            if target is None or packet.kind != "crc":
                return []
            target.heard()
            return self._reply2(target, Fault.CRC, b"", baud_bps, always=False)
        pid, code, params = packet.id, packet.instruction, packet.params
        if code == _PING2:
            return self._ping2(pid, servos, baud_bps)
        if code in _GROUP_READS2:
            # A model without the instruction ignores it, as firmware that does not know it would.
            return self._group_read2(code, params, roster.readers(code)[1], baud_bps)
        if code in _GROUP_WRITES2:
            self._group_write2(code, params, roster.by_id)
            return []
        targets = servos if pid == BROADCAST else [s for s in servos if s.id == pid]
        replies: list[Reply] = []
        for servo in targets:
            servo.heard()
            fault, data = self._single2(servo, code, params, pid == BROADCAST)
            if pid != BROADCAST:
                replies += self._reply2(servo, fault, data, baud_bps, always=False, is_read=code == Ins2.READ)
            if code in (Ins2.REBOOT, Ins2.FACTORY_RESET) and fault is Fault.NONE:
                # The status goes out first, then the servo restarts.
                self._after_reply(servo, code, params)
        return replies

    def _single2(self, servo: VirtualServo, code: int, params: bytes, broadcast: bool) -> tuple[Fault, bytes]:
        if code == Ins2.READ:
            if len(params) != 4:
                return Fault.DATA_LENGTH, b""
            return _read_answer(servo.read(p2.u16(params, 0), p2.u16(params, 2)))
        if code in (Ins2.WRITE, Ins2.REG_WRITE):
            if len(params) < 3:
                return Fault.DATA_LENGTH, b""
            write = servo.write if code == Ins2.WRITE else servo.reg_write
            return write(p2.u16(params, 0), params[2:]), b""
        if code == Ins2.ACTION:
            return servo.action(), b""
        if code == Ins2.REBOOT:
            return Fault.NONE, b""
        if code == Ins2.FACTORY_RESET:
            if len(params) != 1:
                return Fault.DATA_LENGTH, b""
            if broadcast and params[0] == 0xFF:
                return Fault.RESULT_FAIL, b""  # e-Manual: 0xFF with broadcast ID is ignored
            return (Fault.NONE if params[0] in (0xFF, 0x01, 0x02) else Fault.DATA_RANGE), b""
        if code == Ins2.CLEAR:
            return (servo.clear(params) if servo.profile.features.clear else Fault.INSTRUCTION), b""
        return Fault.INSTRUCTION, b""

    def _after_reply(self, servo: VirtualServo, code: int, params: bytes) -> None:
        if code == p2.Instruction.REBOOT:
            servo.reboot()
        else:
            servo.factory_reset(params[0])

    def _reply2(self, servo: VirtualServo, fault: Fault, data: bytes, baud_bps: int | None, *,
                always: bool, is_read: bool = False, after_s: float = 0.0) -> list[Reply]:
        level = servo.status_return_level
        if not always and (level == 0 or (level == 1 and not is_read)):
            return []
        status = p2.encode_status(servo.id, self._error2(servo, fault), data)
        return self._send(servo, status, baud_bps, after_s)[0]

    def _ping2(self, pid: int, servos: list[VirtualServo], baud_bps: int | None) -> list[Reply]:
        """Ping is answered whatever the Status Return Level; broadcast replies go in ID order,
        each servo waiting for the ones before it (e-Manual, Protocol 2.0 Ping)."""
        targets = sorted(servos, key=lambda s: s.id) if pid == BROADCAST else [s for s in servos if s.id == pid]
        replies, after = [], 0.0
        for servo in targets:
            servo.heard()
            model, firmware = servo.ping()
            params = bytes([model & 0xFF, model >> 8, firmware])
            status = p2.encode_status(servo.id, self._error2(servo), params)
            sent, after = self._send(servo, status, baud_bps, after)
            replies += sent
        return replies

    def _group_read2(self, code: int, params: bytes, by_id: dict[int, VirtualServo],
                     baud_bps: int | None) -> list[Reply]:
        answers: list[tuple[VirtualServo, Fault, bytes]] = []
        if code in _SYNC_READS2:
            if len(params) < 5:
                return []
            address, length = p2.u16(params, 0), p2.u16(params, 2)
            for servo_id in params[4:]:
                servo = by_id.get(servo_id)
                if servo is not None:  # a missing servo: its slot stays silent
                    servo.heard()
                    answers.append((servo, *_read_answer(servo.read(address, length))))
        else:
            if len(params) % 5:
                return []
            for k in range(0, len(params), 5):
                servo = by_id.get(params[k])
                if servo is not None:
                    servo.heard()
                    answers.append((servo, *_read_answer(servo.read(p2.u16(params, k + 1), p2.u16(params, k + 3)))))
        if code in _FAST_READS2:
            if not answers:
                return []
            entries = [(self._error2(s, f), s.id, d) for s, f, d in answers]
            status = p2.encode_fast_status(entries)
            return self._send(answers[0][0], status, baud_bps)[0]
        replies, after = [], 0.0
        for servo, fault, data in answers:
            if servo.status_return_level == 0:
                continue
            status = p2.encode_status(servo.id, self._error2(servo, fault), data)
            sent, after = self._send(servo, status, baud_bps, after)
            replies += sent
        return replies

    def _group_write2(self, code: int, params: bytes, by_id: dict[int, VirtualServo]) -> None:
        if code == _SYNC_WRITE2:
            if len(params) < 4:
                return
            address, length = p2.u16(params, 0), p2.u16(params, 2)
            step = 1 + length
            chunks = [(params[k], address, params[k + 1:k + step]) for k in range(4, len(params) - step + 1, step)]
        else:
            chunks, k = [], 0
            while k + 5 <= len(params):
                servo_id, address, length = params[k], p2.u16(params, k + 1), p2.u16(params, k + 3)
                chunks.append((servo_id, address, params[k + 5:k + 5 + length]))
                k += 5 + length
        for servo_id, address, data in chunks:
            servo = by_id.get(servo_id)
            if servo is not None:
                servo.heard()
                servo.write(address, data)

    # ---- Protocol 1.0 --------------------------------------------------------------------

    def _error1(self, servo: VirtualServo, fault: Fault = Fault.NONE, goal: bool = False) -> int:
        """The status's error byte; ``goal``: the request wrote Goal Position."""
        if fault is Fault.DATA_LIMIT and goal:
            bits = _ANGLE_LIMIT1  # Goal Position's limits are the angle limits
        else:
            bits = _ERROR_BIT1.get(fault, _RANGE1)
        return bits | servo.hardware_error | self.faults[servo].error_bits

    def _dispatch1(self, packet, roster: _Roster, baud_bps: int | None) -> list[Reply]:
        servos = roster.on_wire
        if isinstance(packet, p1.DecodeFault):
            target = _first_with_id(servos, packet.id)
            if target is None or packet.kind != "checksum":
                return []
            status = p1.encode_status(target.id, self._error1(target, Fault.CRC), b"")
            return self._send(target, status, baud_bps)[0]
        pid, code, params = packet.id, packet.instruction, packet.params
        if code == Ins1.SYNC_WRITE:
            self._sync_write1(params, servos)
            return []
        targets = servos if pid == BROADCAST else [s for s in servos if s.id == pid]
        replies: list[Reply] = []
        for servo in targets:
            servo.heard()
            fault, data = self._single1(servo, code, params)
            if pid != BROADCAST:
                replies += self._reply1(servo, code, params, fault, data, baud_bps)
        if code == Ins1.RESET:
            for servo in targets:  # after their status, as Protocol 2.0 does
                servo.factory_reset(0xFF)
        return replies

    def _single1(self, servo: VirtualServo, code: int, params: bytes) -> tuple[Fault, bytes]:
        if code == Ins1.READ and len(params) == 2:
            return _read_answer(servo.read(params[0], params[1]))
        if code in (Ins1.WRITE, Ins1.REG_WRITE) and len(params) >= 2:
            write = servo.write if code == Ins1.WRITE else servo.reg_write
            return write(params[0], params[1:]), b""
        if code == Ins1.ACTION:
            return servo.action(), b""
        if code in (Ins1.PING, Ins1.RESET):
            return Fault.NONE, b""  # Reset happens once the status is out
        return Fault.INSTRUCTION, b""

    def _reply1(self, servo: VirtualServo, code: int, params: bytes, fault: Fault, data: bytes,
                baud_bps: int | None) -> list[Reply]:
        """Ping is answered whatever the Status Return Level; at 1 only Read is too."""
        level = servo.status_return_level
        if code != Ins1.PING and (level == 0 or (level == 1 and code != Ins1.READ)):
            return []
        goal = fault is Fault.DATA_LIMIT and _writes_goal_position(servo, code, params)
        status = p1.encode_status(servo.id, self._error1(servo, fault, goal), data)
        return self._send(servo, status, baud_bps)[0]

    def _sync_write1(self, params: bytes, servos: list[VirtualServo]) -> None:
        if len(params) < 2:
            return
        address, length = params[0], params[1]
        step = 1 + length
        for k in range(2, len(params) - step + 1, step):
            servo = _first_with_id(servos, params[k])
            if servo is not None:
                servo.write(address, params[k + 1:k + step])

