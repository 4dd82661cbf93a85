"""DYNAMIXEL Protocol 2.0 packets: CRC, byte stuffing, encoders and a stream decoder.

Pure functions and small classes: no I/O, no threads, no clock. The servo and bus modules
feed the decoder whatever bytes arrive and answer with the encoders.

Written from the ROBOTIS e-Manual, not from any client library (the DYNAMIXEL SDK is the
client this has to satisfy, so it is only used in the tests):

- Protocol 2.0, https://emanual.robotis.com/docs/en/dxl/protocol2/
  - "Instruction Packet": ``FF FF FD 00 | ID | LEN_L LEN_H | INST | params | CRC_L CRC_H``;
    Packet ID 0..252, 254 (0xFE) is the Broadcast ID, 253 (0xFD) and 255 are never IDs;
    ``Length = number of Parameters + 3`` (instruction, parameters and the two CRC bytes),
    little-endian like every multi-byte field; the CRC covers the packet from the header
    (``FF FF FD 00``) to the last parameter.
  - "Status Packet": the same frame with instruction 0x55 and an ERR byte before the
    parameters (ERR counts in Length). ERR bit 7 is the Alert flag, bits 6..0 the error
    number (1 Result Fail ... 7 Access Error; see ``StatusError``).
  - "Packet Process": byte stuffing. The inspection range is the instruction field through
    the last parameter, never the CRC (nor the header, ID or Length); after every
    ``FF FF FD`` found there one ``FD`` is added, Length is updated to include the added
    bytes, and the CRC is computed over the stuffed packet. A receiver searches for the
    header ``FF FF FD`` ignoring ``FF FF FD FD``, checks the CRC over the packet as received
    (stuffing included), and only then removes the stuffing.
  - "Byte to Byte Time": a gap of more than 1.5 ms inside an instruction packet makes the
    servo drop it and wait for the next header (``Decoder.timeout`` is that, for the bus).
  - "Fast Sync Read (0x8A)" and "Fast Bulk Read (0x9A)": the instruction packets are laid
    out as Sync Read / Bulk Read; the answer is ONE status packet with ID 0xFE built by all
    the servos in turn: ``FF FF FD 00 FE LEN 55``, then per servo ``ERR ID data CRC_L CRC_H``
    (the first servo's ERR sits in the usual ERR position). "Fast Sync Read Status Packet
    does not perform Byte Stuffing". The page's examples (IDs 3, 7, 4) fix what each
    servo's CRC covers: everything from the header to the end of that servo's data,
    earlier servos' CRC bytes included, so the last one is the packet's own CRC
    (checked against those examples in tests/sim).
- CRC Calculation, https://emanual.robotis.com/docs/en/dxl/crc/: CRC-16 with polynomial
  x^16 + x^15 + x^2 + 1 (0x8005), initial value 0, no reflection, no final XOR; sent low
  byte first. (``shared/reference/dynamixel/crc_test_vectors_protocol2.csv`` holds the
  page's packets as test vectors.)

Two choices that are the simulator's, not the manual's: the header's reserved byte must be
0x00 (the manual only ever shows 0x00), and a Length above ``MAX_LENGTH`` (1024, default)
is treated as line noise rather than awaited.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from enum import IntEnum

from rigbridge.sim.packets import DecodeFault, Packet, Status, StreamDecoder

__all__ = [
    "ALERT",
    "BROADCAST_ID",
    "HEADER",
    "MAX_ID",
    "MAX_LENGTH",
    "DecodeFault",
    "Decoder",
    "Instruction",
    "Packet",
    "Status",
    "StatusError",
    "crc16",
    "encode_fast_status",
    "encode_instruction",
    "encode_status",
    "fast_status_segments",
    "le",
    "parse_fast_status",
    "stuff",
    "u16",
    "unstuff",
]


class Instruction(IntEnum):
    """Instruction byte values (e-Manual Protocol 2.0, "Instruction")."""

    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    REG_WRITE = 0x04
    ACTION = 0x05
    FACTORY_RESET = 0x06
    REBOOT = 0x08
    CLEAR = 0x10
    CONTROL_TABLE_BACKUP = 0x20
    STATUS = 0x55
    SYNC_READ = 0x82
    SYNC_WRITE = 0x83
    FAST_SYNC_READ = 0x8A
    BULK_READ = 0x92
    BULK_WRITE = 0x93
    FAST_BULK_READ = 0x9A


class StatusError(IntEnum):
    """The error number in bits 6..0 of a status packet's ERR byte (e-Manual, "Error")."""

    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


ALERT = 0x80
"""ERR bit 7: the device has a hardware problem (see its Hardware Error Status)."""

BROADCAST_ID = 0xFE
MAX_ID = 0xFC
"""Highest ID a device can have (252); 0xFD and 0xFF are never IDs."""

HEADER = b"\xff\xff\xfd\x00"
"""Header 1..3 plus the reserved byte."""

MAX_LENGTH = 1024
"""Default largest Length field the decoder waits for; anything longer is noise."""

_MIN_LENGTH = 3  # instruction + CRC
_PREFIX = 7  # header (4) + ID + Length (2)
_STUFF_PATTERN = b"\xff\xff\xfd"
_STUFFED_PATTERN = b"\xff\xff\xfd\xfd"
_STATUS = 0x55  # Instruction.STATUS as a plain int: naming an IntEnum member costs a slow class lookup


def _make_crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


def _make_pair_table(table: Sequence[int]) -> tuple[int, ...]:
    """The CRC after two bytes ``hi lo`` from 0, at index ``hi << 8 | lo``.

    The register is 16 bits wide, so two bytes push it out entirely: from any running value
    ``crc`` the next two bytes give ``pairs[crc ^ (hi << 8 | lo)]``, half the steps a byte
    table needs."""
    pairs = []
    for hi in range(256):
        after_hi = table[hi]
        shifted, row = (after_hi << 8) & 0xFFFF, after_hi >> 8
        pairs += [shifted ^ table[row ^ lo] for lo in range(256)]
    return tuple(pairs)


_CRC_TABLE = _make_crc_table()
_CRC_PAIRS = _make_pair_table(_CRC_TABLE)
_WORDS = {n: struct.Struct(f">{n}H").unpack_from for n in range(1, 64)}  # big-endian pairs, by count


def crc16_bytewise(data: bytes | bytearray, crc: int = 0) -> int:
    """The e-Manual's byte-at-a-time CRC (the reference ``crc16`` is checked against)."""
    table = _CRC_TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[((crc >> 8) ^ byte) & 0xFF]
    return crc


def crc16(data: bytes | bytearray, crc: int = 0) -> int:
    """CRC-16, polynomial 0x8005, MSB first, no final XOR; ``crc`` continues a running value.

    Two bytes per step (``_CRC_PAIRS``), the pairs unpacked in one call: a status or sync
    packet is checked in a few dozen steps instead of a hundred."""
    n = len(data)
    if n & 1:  # the odd first byte on its own, then whole pairs
        crc = ((crc << 8) & 0xFFFF) ^ _CRC_TABLE[((crc >> 8) ^ data[0]) & 0xFF]
    pairs, count = _CRC_PAIRS, n >> 1
    unpack = _WORDS.get(count) or struct.Struct(f">{count}H").unpack_from
    for word in unpack(data, n & 1):
        crc = pairs[crc ^ word]
    return crc


def u16(b: bytes | bytearray, i: int) -> int:
    """The little-endian 16-bit value at ``b[i]``, ``b[i + 1]``."""
    return b[i] | (b[i + 1] << 8)


def le(value: int, size: int) -> bytes:
    """``value`` as ``size`` little-endian bytes; a negative value is written in two's complement."""
    bits = 8 * size
    if not -(1 << (bits - 1)) <= value < (1 << bits):
        raise ValueError(f"{value} does not fit in {size} byte(s)")
    return (value & ((1 << bits) - 1)).to_bytes(size, "little")


def stuff(body: bytes) -> bytes:
    """Byte-stuff the instruction..parameters part of a packet: ``FF FF FD`` -> ``FF FF FD FD``.

    Only that part is ever stuffed (never header, ID, Length or CRC), and the patterns are
    those of the unstuffed bytes. The caller puts ``len(stuff(body)) + 2`` in Length.
    """
    out = bytearray()
    prev2 = prev1 = -1
    for byte in body:
        out.append(byte)
        if byte == 0xFD and prev1 == 0xFF and prev2 == 0xFF:
            out.append(0xFD)
        prev2, prev1 = prev1, byte
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Undo ``stuff``: drop the ``FD`` that follows each ``FF FF FD`` of the original bytes.

    Lenient: an ``FF FF FD`` not followed by ``FD`` (which ``stuff`` never produces) is kept.
    """
    if _STUFFED_PATTERN not in body:
        return bytes(body)  # nothing is dropped until a first FF FF FD FD
    out = bytearray()
    i, n = 0, len(body)
    while i < n:
        byte = body[i]
        out.append(byte)
        i += 1
        if byte == 0xFD and i < n and body[i] == 0xFD and out[-3:] == _STUFF_PATTERN:
            i += 1
    return bytes(out)


def _header_begun(buf: bytearray) -> int:
    """How many of the last bytes are the start of a header (FF FF FD, FF FF or FF): 3, 2, 1 or 0."""
    if buf.endswith(b"\xff"):
        return 2 if buf.endswith(b"\xff\xff") else 1
    return 3 if buf.endswith(b"\xff\xff\xfd") else 0


def _valid_instruction_id(packet_id: int) -> bool:
    return packet_id <= MAX_ID or packet_id == BROADCAST_ID


def _frame(packet_id: int, body: bytes) -> bytes:
    length = len(body) + 2
    if length > 0xFFFF:
        raise ValueError(f"packet too long: Length {length} > 65535")
    head = b"".join((HEADER, bytes((packet_id, length & 0xFF, length >> 8)), body))
    crc = crc16(head)
    return head + bytes((crc & 0xFF, crc >> 8))


def encode_instruction(id: int, instruction: int, params: bytes = b"") -> bytes:
    """A complete instruction packet: stuffed, Length counting the stuffing, CRC appended."""
    if not _valid_instruction_id(id):
        raise ValueError(f"invalid packet ID {id}: 0..252 or 254 (broadcast)")
    if not 0 <= instruction <= 0xFF:
        raise ValueError(f"invalid instruction {instruction}")
    return _frame(id, stuff(bytes((instruction,)) + bytes(params)))


def encode_status(id: int, error: int, params: bytes = b"") -> bytes:
    """A complete status packet from device ``id`` (0..252): instruction 0x55, ERR, params."""
    if not 0 <= id <= MAX_ID:
        raise ValueError(f"invalid status ID {id}: 0..252 (a Fast Read answer is encode_fast_status)")
    if not 0 <= error <= 0xFF:
        raise ValueError(f"invalid error byte {error}")
    body = bytes((_STATUS, error)) + bytes(params)
    if _STUFF_PATTERN in body or len(body) > 0xFFFD:
        return _frame(id, stuff(body))  # the general way: stuffing, or too long (it raises)
    prefix, crc = _status_prefix(id, len(body) + 2)
    crc = crc16(body, crc)
    return b"".join((prefix, body, bytes((crc & 0xFF, crc >> 8))))


_STATUS_PREFIXES: dict[tuple[int, int], tuple[bytes, int]] = {}


def _status_prefix(status_id: int, length: int) -> tuple[bytes, int]:
    """Header, ID and Length of a status packet, and their CRC: the same for every answer
    of one servo to one read, so a sync read's answers only compute the CRC of their body."""
    key = (status_id, length)
    found = _STATUS_PREFIXES.get(key)
    if found is None:
        if len(_STATUS_PREFIXES) > 4096:
            _STATUS_PREFIXES.clear()
        prefix = HEADER + bytes((status_id, length & 0xFF, length >> 8))
        found = _STATUS_PREFIXES[key] = (prefix, crc16(prefix))
    return found


def fast_status_segments(entries: Sequence[tuple[int, int, bytes]]) -> list[bytes]:
    """The Fast Sync/Bulk Read answer, cut where each servo takes over the line.

    ``entries`` are ``(error, id, data)`` in the order of the instruction's ID list. The
    first segment carries the header (ID 0xFE, Length for the whole packet, 0x55); each
    segment ends with the CRC of the packet so far, from the header on, so the last one
    is the packet's CRC. Nothing is stuffed. ``b"".join`` of the segments is the packet.
    """
    if not entries:
        raise ValueError("a Fast Read answer needs at least one servo")
    blocks = []
    for error, servo_id, data in entries:
        if not 0 <= servo_id <= MAX_ID:
            raise ValueError(f"invalid servo ID {servo_id}")
        if not 0 <= error <= 0xFF:
            raise ValueError(f"invalid error byte {error}")
        blocks.append(bytes((error, servo_id)) + bytes(data))
    length = 1 + sum(len(block) + 2 for block in blocks)  # 0x55, then ERR ID data CRC each
    if length > 0xFFFF:
        raise ValueError(f"packet too long: Length {length} > 65535")
    head = HEADER + bytes((BROADCAST_ID,)) + le(length, 2) + bytes((Instruction.STATUS,))
    crc = crc16(head)
    segments = []
    for block in blocks:
        crc = crc16(block, crc)
        tail = le(crc, 2)
        segments.append(head + block + tail)
        crc = crc16(tail, crc)  # the next servo's CRC runs on over this one's
        head = b""
    return segments


def encode_fast_status(entries: Sequence[tuple[int, int, bytes]]) -> bytes:
    """The single status packet (ID 0xFE) that answers Fast Sync Read / Fast Bulk Read:
    ``b"".join(fast_status_segments(entries))``, built in one pass (a rig asks for it every
    cycle). Each CRC runs on over the last: its two bytes go into the pair table at once."""
    if not entries:
        raise ValueError("a Fast Read answer needs at least one servo")
    blocks, length = [], 1  # 0x55, then ERR ID data CRC each
    for error, servo_id, data in entries:
        if not 0 <= servo_id <= MAX_ID:
            raise ValueError(f"invalid servo ID {servo_id}")
        if not 0 <= error <= 0xFF:
            raise ValueError(f"invalid error byte {error}")
        block = bytes((error, servo_id)) + data
        blocks.append(block)
        length += len(block) + 2
    if length > 0xFFFF:
        raise ValueError(f"packet too long: Length {length} > 65535")
    head = HEADER + bytes((BROADCAST_ID, length & 0xFF, length >> 8, _STATUS))
    crc, pairs, out = crc16(head), _CRC_PAIRS, [head]
    for block in blocks:
        crc = crc16(block, crc)
        low, high = crc & 0xFF, crc >> 8
        out += (block, bytes((low, high)))
        crc = pairs[crc ^ (low << 8 | high)]  # the CRC's own two bytes, low first on the wire
    return b"".join(out)


def parse_fast_status(status: Status, lengths: Sequence[int]) -> list[tuple[int, int, bytes]]:
    """Split a decoded Fast Read answer into ``(error, id, data)``, checking every per-servo CRC.

    ``lengths`` are the data lengths asked of each servo, in order (the answer does not
    carry them). The last CRC is the packet's own, already checked by the decoder. Raises
    ValueError if the sizes disagree or a CRC is wrong.
    """
    if status.id != BROADCAST_ID:
        raise ValueError(f"a Fast Read answer has ID 0xFE, not {status.id:#04x}")
    if not lengths:
        raise ValueError("no lengths given")
    body = bytes((Instruction.STATUS, status.error)) + status.params
    packet = HEADER + bytes((BROADCAST_ID,)) + le(len(body) + 2, 2) + body  # minus its CRC
    entries = []
    pos = _PREFIX + 1  # the first servo's ERR
    for i, n in enumerate(lengths):
        end = pos + 2 + n
        last = i == len(lengths) - 1
        if end + (0 if last else 2) > len(packet):
            raise ValueError("the answer is shorter than the lengths asked for")
        error, servo_id = packet[pos], packet[pos + 1]
        if not last and crc16(packet[:end]) != u16(packet, end):
            raise ValueError(f"the CRC after servo {servo_id}'s data does not match")
        entries.append((error, servo_id, bytes(packet[pos + 2 : end])))
        pos = end + 2
    if pos - 2 != len(packet):
        raise ValueError("the answer is longer than the lengths asked for")
    return entries


class Decoder(StreamDecoder):
    """Finds Protocol 2.0 packets in a byte stream fed in arbitrary chunks.

    ``feed`` returns, in stream order, the packets completed by the new bytes and the
    ``DecodeFault`` s met on the way. Bytes that cannot start a packet are skipped; after a
    fault the search resumes one byte past the bad header, so a real packet hidden inside
    a false one is still found. While a packet is incomplete, a later packet that is
    already complete and correct inside its span ends the wait ("truncated"): a stuffed
    packet cannot contain ``FF FF FD 00``, so only noise is given up that way. (The one
    unstuffed packet, the Fast Read answer, could in principle carry a whole packet in its
    data while it is still arriving; a servo never needs to read that answer.)

    ``status=False`` (a servo's view) yields instruction packets as ``Packet`` and skips
    status packets (instruction 0x55, other servos' answers). ``status=True`` (a client's
    view, for tests) yields ``Status`` and skips instruction packets (the request's echo).
    """

    MIN_LENGTH = _MIN_LENGTH + 1
    DEFAULT_MAX_LENGTH = MAX_LENGTH

    # -- internals -------------------------------------------------------------------

    def _candidate(self, buf: bytearray, h: int) -> tuple[str, int, int]:
        """Classify the header at ``h``: ("skip"|"short"|"length"|"wait"|"ready", id, total)."""
        if len(buf) - h < _PREFIX:
            return "short", -1, 0
        packet_id = buf[h + 4]
        if not _valid_instruction_id(packet_id):
            return "skip", packet_id, 0
        length = u16(buf, h + 5)
        if not _MIN_LENGTH <= length <= self.max_length:
            return "length", packet_id, 0
        total = _PREFIX + length
        return ("ready" if len(buf) - h >= total else "wait"), packet_id, total

    def _complete_after(self, buf: bytearray, start: int) -> bool:
        """Is there a complete packet with a good CRC starting after ``start``?"""
        q = buf.find(HEADER, start + 1)
        while q >= 0:
            state, _, total = self._candidate(buf, q)
            if state == "ready" and crc16(buf[q : q + total - 2]) == u16(buf, q + total - 2):
                return True
            q = buf.find(HEADER, q + 1)
        return False

    def _scan(self, *, final: bool) -> list[Packet | Status | DecodeFault]:
        buf = self._buf
        out: list[Packet | Status | DecodeFault] = []
        pos = 0
        while True:
            h = buf.find(HEADER, pos)
            if h < 0:
                del buf[:len(buf) - _header_begun(buf)]  # keep what may be a header arriving
                return out
            state, packet_id, total = self._candidate(buf, h)
            if state == "short" and not final:
                del buf[:h]
                return out
            if state in ("skip", "short"):
                pos = h + 1
                continue
            if state == "length":
                out.append(DecodeFault("length", packet_id))
                pos = h + 1
                continue
            if state == "wait":
                if final or self._complete_after(buf, h):
                    instruction = buf[h + _PREFIX] if len(buf) > h + _PREFIX else None
                    out.append(DecodeFault("truncated", packet_id, instruction))
                    pos = h + 1
                    continue
                del buf[:h]
                return out
            frame = bytes(buf[h : h + total])
            instruction = frame[_PREFIX]
            if crc16(frame[:-2]) != u16(frame, total - 2):
                out.append(DecodeFault("crc", packet_id, instruction))
                pos = h + 1
                continue
            pos = h + total
            item = self._interpret(frame)
            if item is not None:
                out.append(item)

    def _interpret(self, frame: bytes) -> Packet | Status | DecodeFault | None:
        packet_id = frame[4]
        raw = frame[_PREFIX:-2]
        is_status = raw[0] == _STATUS
        if is_status != self.status:
            return None
        # Fast Sync/Bulk Read answers (ID 0xFE) are sent without stuffing.
        body = raw if (is_status and packet_id == BROADCAST_ID) else unstuff(raw)
        if not is_status:
            return Packet(packet_id, body[0], body[1:])
        if len(body) < 2:
            return DecodeFault("length", packet_id, body[0])
        return Status(packet_id, body[1], body[2:])
