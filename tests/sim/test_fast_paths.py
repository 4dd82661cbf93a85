"""The shortcuts that keep a sync cycle cheap give exactly what the plain ways give.

Each shortcut (pair-table CRC, skipping stuffing when there is nothing to stuff, cached status
headers, the Fast Read answer in one pass, cached write layouts, a write of one whole item, the
bus's cached roster of who is on the wire, the decoder's remembered chunks, the in-process
port's one entry per reply) is checked against a plain version of the same rule: written out
here, or the general path with the shortcut turned off.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigbridge.firmware_profiles import load_profile
from rigbridge.sim import ManualClock, VirtualBus, VirtualServo
from rigbridge.sim import protocol2 as p2
from rigbridge.sim.control_table import ControlTable, Fault
from rigbridge.sim.protocol2 import BROADCAST_ID, HEADER, Instruction, crc16, crc16_bytewise, encode_status

H = bytes.fromhex
# Bytes rich in the stuffing pattern's bytes, so FF FF FD (and FF FF FD FD) turn up often.
PATTERNED = st.lists(st.sampled_from([0x00, 0xFD, 0xFF, 0x55, 0x01]), max_size=40).map(bytes)


def plain_status(status_id: int, error: int, params: bytes) -> bytes:
    """A status packet built the long way: stuff, frame, CRC byte by byte."""
    body = p2.stuff(bytes((Instruction.STATUS, error)) + params)
    head = HEADER + bytes((status_id,)) + (len(body) + 2).to_bytes(2, "little") + body
    return head + crc16_bytewise(head).to_bytes(2, "little")


# ---- CRC ---------------------------------------------------------------------------------


@settings(max_examples=300)
@given(st.binary(max_size=300), st.integers(0, 0xFFFF))
def test_pair_table_crc_is_the_bytewise_crc(data, start):
    assert crc16(data, start) == crc16_bytewise(data, start)
    assert crc16(bytearray(data), start) == crc16_bytewise(data, start)


def test_pair_table_crc_on_the_emanual_read_example():
    # e-Manual, Protocol 2.0 "Read" example: read 4 bytes at 132 from ID 1, CRC 1D 15
    packet = H("FF FF FD 00 01 07 00 02 84 00 04 00")
    assert crc16(packet) == crc16_bytewise(packet) == 0x151D


def test_crc_of_nothing_is_the_running_value():
    assert crc16(b"") == 0
    assert crc16(b"", 0x1234) == 0x1234


# ---- the Fast Read answer in one pass ----------------------------------------------------


FAST_ENTRIES = st.lists(st.tuples(st.integers(0, 0xFF), st.integers(0, p2.MAX_ID), PATTERNED), min_size=1, max_size=8)


@settings(max_examples=300)
@given(FAST_ENTRIES)
def test_fast_status_in_one_pass_is_its_segments_joined(entries):
    assert p2.encode_fast_status(entries) == b"".join(p2.fast_status_segments(entries))


@pytest.mark.parametrize("entries", [[], [(0, 253, b"")], [(256, 1, b"")], [(-1, 1, b"")]])
def test_fast_status_in_one_pass_refuses_what_the_segments_refuse(entries):
    with pytest.raises(ValueError) as segments:
        p2.fast_status_segments(entries)
    with pytest.raises(ValueError) as one_pass:
        p2.encode_fast_status(entries)
    assert str(one_pass.value) == str(segments.value)


# ---- stuffing ----------------------------------------------------------------------------


@settings(max_examples=300)
@given(PATTERNED)
def test_stuffing_shortcut_changes_nothing(data):
    stuffed = p2.stuff(data)
    if b"\xff\xff\xfd" not in data:
        assert stuffed == data
    assert p2.unstuff(stuffed) == data


@settings(max_examples=300)
@given(PATTERNED)
def test_unstuff_shortcut_agrees_with_dropping_each_fd_after_ff_ff_fd(data):
    out, i = bytearray(), 0
    while i < len(data):  # the rule, byte by byte
        out.append(data[i])
        i += 1
        if out[-3:] == b"\xff\xff\xfd" and i < len(data) and data[i] == 0xFD:
            i += 1
    assert p2.unstuff(data) == bytes(out)


# ---- status packets ----------------------------------------------------------------------


@settings(max_examples=300)
@given(st.integers(0, 252), st.integers(0, 255), PATTERNED)
def test_cached_status_header_gives_the_long_way_packet(status_id, error, params):
    assert encode_status(status_id, error, params) == plain_status(status_id, error, params)


def test_status_with_data_that_needs_stuffing_is_stuffed():
    packet = encode_status(1, 0, H("FF FF FD 00"))
    assert packet == plain_status(1, 0, H("FF FF FD 00"))
    assert packet[5:7] == (2 + 6 + 1).to_bytes(2, "little")  # 0x55, ERR, 4 data bytes, one FD added


# ---- control table -----------------------------------------------------------------------


@pytest.fixture
def x_table() -> ControlTable:
    return ControlTable(load_profile("XL430-W250-T"))


def test_split_write_decodes_signed_items_as_twos_complement(x_table):
    goal = x_table.item("Goal Position")
    (write,) = x_table.split_write(goal.address, (-5).to_bytes(4, "little", signed=True))
    assert write.value == -5 == goal.decode(int.from_bytes((-5).to_bytes(4, "little", signed=True), "little"))


def test_split_write_layout_faults_are_the_same_every_time(x_table):
    goal = x_table.item("Goal Position")
    for _ in range(2):  # the second answer comes from the cache
        assert x_table.split_write(goal.address + 1, b"\x00\x00\x00\x00") == Fault.DATA_LENGTH
        assert x_table.split_write(goal.address, b"\x00\x00") == Fault.DATA_LENGTH
        assert x_table.split_write(len(x_table.data), b"\x00") == Fault.ACCESS
        assert x_table.split_write(goal.address, b"") == Fault.DATA_LENGTH


def test_a_bad_value_before_a_partial_item_is_a_range_error():
    table = ControlTable(load_profile("AX-12A"))
    speed = table.item("Moving Speed")  # sign-magnitude, bit 10 the direction
    bad_then_partial = (0xFFFF).to_bytes(2, "little") + b"\x00"  # bad value, then half an item
    assert table.split_write(speed.address, bad_then_partial) == Fault.DATA_RANGE
    assert table.split_write(speed.address, (0x400).to_bytes(2, "little") + b"\x00") == Fault.DATA_LENGTH


def test_put_stores_what_decode_reads_back(x_table):
    for name, value in (("Goal Position", -1234), ("Goal Position", 4095), ("Homing Offset", -1044479)):
        x_table.put(name, value)
        item = x_table.item(name)
        raw = int.from_bytes(x_table.data[item.address : item.address + item.size], "little")
        assert x_table.get(name) == item.decode(raw) == value


def test_put_refuses_what_does_not_fit_as_the_item_does(x_table):
    with pytest.raises(ValueError, match="does not fit"):
        x_table.put("Goal Position", 1 << 40)
    with pytest.raises(ValueError, match="does not fit"):
        x_table.put("LED", -1)


def test_put_of_a_sign_magnitude_zero_stores_zero():
    table = ControlTable(load_profile("AX-12A"))
    speed = table.item("Moving Speed")
    table.put(speed, -3)
    assert table.data[speed.address : speed.address + 2] == (0x403).to_bytes(2, "little")
    assert table.get(speed) == -3


# ---- the bus's cached roster -------------------------------------------------------------


def x_bus(count: int) -> tuple[VirtualBus, ManualClock]:
    clock = ManualClock()
    bus = VirtualBus(clock=clock)
    for i in range(1, count + 1):
        bus.add(VirtualServo(load_profile("XL430-W250-T"), i, clock, baud_bps=1_000_000))
    return bus, clock


def sync_read(ids, address: int = 132, length: int = 4) -> bytes:
    params = address.to_bytes(2, "little") + length.to_bytes(2, "little") + bytes(ids)
    return p2.encode_instruction(BROADCAST_ID, Instruction.SYNC_READ, params)


def answered(bus: VirtualBus, request: bytes, baud: int = 1_000_000) -> list[int]:
    return [reply.data[4] for reply in bus.handle(request, baud)]


def test_a_vanished_servo_leaves_the_roster_at_once():
    bus, _ = x_bus(3)
    assert answered(bus, sync_read([1, 2, 3])) == [1, 2, 3]
    bus.faults_of(2).vanished = True
    assert answered(bus, sync_read([1, 2, 3])) == [1, 3]
    bus.faults_of(2).vanished = False
    assert answered(bus, sync_read([1, 2, 3])) == [1, 2, 3]


def test_a_new_id_is_heard_by_the_next_packet():
    bus, _ = x_bus(2)
    assert answered(bus, sync_read([1, 2, 7])) == [1, 2]
    bus.handle(p2.encode_instruction(2, Instruction.WRITE, (7).to_bytes(2, "little") + b"\x07"), 1_000_000)
    assert answered(bus, sync_read([1, 2, 7])) == [1, 7]


def test_a_new_baud_rate_is_heard_by_the_next_packet():
    bus, _ = x_bus(2)
    bus.servo(2).table.put("Baud Rate", load_profile("XL430-W250-T").baud_code(57600))
    assert answered(bus, sync_read([1, 2])) == [1]
    assert answered(bus, sync_read([1, 2]), baud=57600) == [2]


def test_a_roster_is_kept_until_its_own_bus_changes():
    bus, _ = x_bus(2)
    other, _ = x_bus(2)
    kept = other._roster(2, 1_000_000)
    bus.faults_of(1).vanished = True
    bus.servo(2).table.put("ID", 9)
    assert other._roster(2, 1_000_000) is kept  # another bus's servos and faults are not its own
    other.faults_of(2).drop_replies = 1
    assert other._roster(2, 1_000_000) is kept  # a fault that leaves the servo on the wire
    other.faults_of(2).vanished = True
    assert other._roster(2, 1_000_000) is not kept


def test_a_servo_added_later_is_on_the_wire():
    bus, clock = x_bus(1)
    assert answered(bus, sync_read([1, 2])) == [1]
    bus.add(VirtualServo(load_profile("XL430-W250-T"), 2, clock, baud_bps=1_000_000))
    assert answered(bus, sync_read([1, 2])) == [1, 2]


def test_sync_read_answers_are_the_long_way_packets_with_faults_and_stuffing():
    bus, _ = x_bus(3)
    bus.servo(1).table.put("Goal Position", int.from_bytes(H("FF FF FD 00"), "little", signed=True))
    bus.faults_of(2).error_bits = 0x04
    bus.servo(3).table.put("Hardware Error Status", 0x20)  # Overload: the Alert bit
    goal = [bytes(bus.servo(i).table.data[116:120]) for i in (1, 2, 3)]
    assert goal[0] == H("FF FF FD 00")
    replies = bus.handle(sync_read([1, 2, 3], address=116), 1_000_000)
    assert [r.data for r in replies] == [
        plain_status(1, 0x00, goal[0]),
        plain_status(2, 0x04, goal[1]),
        plain_status(3, p2.ALERT, goal[2]),
    ]


def test_a_corrupt_reply_still_comes_from_the_fast_status():
    bus, _ = x_bus(1)
    bus.faults_of(1).corrupt_replies = 1
    (bad,) = bus.handle(sync_read([1]), 1_000_000)
    (good,) = bus.handle(sync_read([1]), 1_000_000)
    assert bad.data[:-1] == good.data[:-1] and bad.data[-1] == good.data[-1] ^ 0xFF


# ---- the in-process port's replies on their way ---------------------------------------------


class _Monotonic:
    """Stands in for the ``time`` module in the in-process transport: a clock the test moves."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def monotonic(self) -> float:
        return self.now_s


REPLIES = st.lists(st.tuples(st.floats(0.0, 2e-3), st.sampled_from([0.0, 2.5e-6, 1e-5, 1.74e-4]),
                             st.binary(min_size=1, max_size=20)), min_size=1, max_size=5)


def _in_time_order(received: bytes, schedule: list[tuple[float, int]]) -> bool:
    """Is ``received`` the start of ``schedule``'s bytes in time order? Bytes due within 1e-12 s
    of each other (two servos talking at once) may come in either order: their times are sums
    of the same terms in another order, a few ulps apart."""
    at = 0
    while at < len(received):
        ties = [schedule[at][1]]
        while at + len(ties) < len(schedule) and schedule[at + len(ties)][0] - schedule[at][0] <= 1e-12:
            ties.append(schedule[at + len(ties)][1])
        got = list(received[at:at + len(ties)])
        if any(got.count(b) > ties.count(b) for b in got):
            return False
        at += len(ties)
    return True


@settings(max_examples=200)
@given(REPLIES, st.lists(st.floats(0.0, 6e-3), min_size=1, max_size=12))
def test_replies_become_readable_byte_by_byte_at_their_own_wire_times(replies, polls):
    """Whatever the replies' starts, byte times and overlaps, each poll of the port gives exactly
    the bytes whose time has passed, earliest first: the rule the port used to keep one entry
    per byte for."""
    import serial

    from rigbridge.sim.transports import inprocess

    clock = _Monotonic()
    url = inprocess.publish(VirtualBus())
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(inprocess, "time", clock)
        port = serial.serial_for_url(url, timeout=0)
        schedule: list[tuple[float, int]] = []  # (time readable, byte), the long way
        for start_s, byte_s, data in replies:
            port._queue(start_s + byte_s, byte_s, data)
            schedule += [(start_s + (k + 1) * byte_s, b) for k, b in enumerate(data)]
        schedule.sort(key=lambda entry: entry[0])
        received = b""
        for poll_s in sorted(polls):
            clock.now_s = poll_s
            received += port.read(1000)
            # Floating-point byte times a few ulps either side of the poll are not the rule's business.
            due = sum(t <= poll_s - 1e-12 for t, _ in schedule)
            maybe = sum(t <= poll_s + 1e-12 for t, _ in schedule)
            assert due <= len(received) <= maybe
            assert _in_time_order(received, schedule)
        clock.now_s = 1.0
        received += port.read(1000)
        assert len(received) == len(schedule) and _in_time_order(received, schedule)
    inprocess.unpublish(url)


# ---- a write of one whole item -------------------------------------------------------------

MODELS = ("XL430-W250-T", "XM430-W350", "XC330-M288-T", "XL330-M288-T", "MX-28(2.0)", "AX-12A", "XL-320")


@st.composite
def one_item_writes(draw):
    """A model and writes to it: mostly one whole item with random bytes (some out of range),
    some at random addresses and lengths, each after a random pause."""
    profile = load_profile(draw(st.sampled_from(MODELS)))
    items = [item for item in profile.items if item.writable]
    signed = [item for item in items if item.signed] or items  # where the two's complement matters
    writes = []
    for _ in range(draw(st.integers(1, 10))):
        if draw(st.integers(0, 4)):
            item = draw(st.sampled_from(signed) | st.sampled_from(items))
            address, length = item.address, item.size
        else:
            address, length = draw(st.integers(0, profile.table_size)), draw(st.integers(1, 4))
        if draw(st.booleans()):  # a number near the items' ranges, negative ones too
            value = draw(st.integers(-300, 300) | st.integers(-3000, 5000)) & ((1 << 8 * length) - 1)
            data = value.to_bytes(length, "little")
        else:
            data = draw(st.binary(min_size=length, max_size=length))
        writes.append((draw(st.floats(0.0, 0.05)), address, data))
    return profile, draw(st.booleans()), writes


@settings(max_examples=150, deadline=None)
@given(one_item_writes())
def test_a_write_of_one_whole_item_does_what_the_general_write_does(case):
    profile, torque_on, writes = case
    clock = ManualClock()
    lane, general = (VirtualServo(profile, 1, clock) for _ in range(2))
    general._whole_items = {}  # every write through split_write and _checked_writes
    for servo in (lane, general):
        if torque_on:
            servo.write(servo.table.item("Torque Enable").address, b"\x01")
    for pause_s, address, data in writes:
        clock.advance(pause_s)
        assert lane.write(address, data) == general.write(address, data)
        assert lane.table.data == general.table.data
        assert (lane.move, lane.theta, lane._hold) == (general.move, general.theta, general._hold)


# ---- a chunk decoded before, decoded again ----------------------------------------------------


def _sample_packets() -> list[bytes]:
    sync_write = p2.encode_instruction(BROADCAST_ID, Instruction.SYNC_WRITE, H("74 00 04 00 01 00 08 00 00"))
    fast_read = p2.encode_instruction(BROADCAST_ID, Instruction.FAST_SYNC_READ, H("84 00 04 00 01 02 03"))
    bad_crc = fast_read[:-1] + bytes([fast_read[-1] ^ 0xFF])
    return [sync_write, fast_read, bad_crc, encode_status(1, 0, H("00 08")), H("FF FF FD"), H("00 11"), b""]


@settings(max_examples=300)
@given(st.sampled_from(["p1", "p2"]),
       st.lists(st.lists(st.sampled_from(range(7)), min_size=1, max_size=3), min_size=1, max_size=12),
       st.booleans())
def test_a_chunk_decoded_before_decodes_as_the_long_way(protocol, chunks, status):
    """The decoder answers a repeated whole chunk (a rig's read request) from what it decoded
    last time: the same packets, faults and leftovers as decoding it again, whatever came before."""
    from rigbridge.sim import protocol1 as p1

    samples = _sample_packets() if protocol == "p2" else [
        p1.encode_instruction(1, p1.Instruction.READ, H("24 02")), p1.encode_instruction(0xFE, p1.Instruction.PING),
        H("FF FF 01 04 02 24 02 D3"), p1.encode_status(1, 0, H("00 02")), H("FF FF"), H("01"), b""]
    decoder_type = p2.Decoder if protocol == "p2" else p1.Decoder
    remembering, long_way = decoder_type(status=status), decoder_type(status=status)
    for number, parts in enumerate(chunks):
        chunk = b"".join(samples[k] for k in parts)
        if number % 3 == 2:
            chunk = bytearray(chunk)  # what a transport may hand over too
        long_way._whole.clear()  # decodes every chunk from its bytes
        assert remembering.feed(chunk) == long_way.feed(chunk)
        assert remembering.pending == long_way.pending
    assert remembering.timeout() == long_way.timeout()
