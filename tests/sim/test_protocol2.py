"""Protocol 2.0 packet layer of the virtual bus, against the e-Manual's own packets."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigbridge.sim import protocol2 as p2
from rigbridge.sim.protocol2 import (
    BROADCAST_ID,
    HEADER,
    DecodeFault,
    Decoder,
    Instruction,
    Packet,
    Status,
    crc16,
    encode_fast_status,
    encode_instruction,
    encode_status,
    le,
    parse_fast_status,
    stuff,
    u16,
    unstuff,
)
from tests.sim.wire import chunked

REFERENCE = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "dynamixel"
H = bytes.fromhex


def reference_rows(name: str) -> list[list[str]]:
    path = REFERENCE / name
    if not path.exists():
        pytest.fail(f"reference data missing: {path} (the checkout needs ../shared beside it)")
    with path.open(newline="") as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    return rows[1:]  # the column names


def packets(items):
    return [x for x in items if not isinstance(x, DecodeFault)]


def faults(items):
    return [x for x in items if isinstance(x, DecodeFault)]


# --- CRC ------------------------------------------------------------------------------------

CRC_VECTORS = reference_rows("crc_test_vectors_protocol2.csv")


def test_there_are_18_crc_vectors():
    assert len(CRC_VECTORS) == 18


@pytest.mark.parametrize("case,covered,crc", CRC_VECTORS, ids=[row[0] for row in CRC_VECTORS])
def test_crc_vector(case, covered, crc):
    low, high = (int(x, 16) for x in crc.split()[:2])  # "E8 FE (=0xFEE8)": low byte first
    assert crc16(H(covered)) == low | (high << 8)


def test_crc_continues_a_running_value():
    data = H("FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00")
    for cut in range(len(data) + 1):
        assert crc16(data[cut:], crc16(data[:cut])) == crc16(data)


# --- the e-Manual's packets ----------------------------------------------------------------

INS = Instruction
EMANUAL_PACKETS = {  # CRC-vector case -> what the packet means (e-Manual Protocol 2.0 examples)
    "ping id1": Packet(1, INS.PING, b""),
    "ping broadcast": Packet(BROADCAST_ID, INS.PING, b""),
    "read id1 addr132 len4": Packet(1, INS.READ, le(132, 2) + le(4, 2)),
    "write id1 goal 512": Packet(1, INS.WRITE, le(116, 2) + le(512, 4)),
    "reg write id1 goal vel 200": Packet(1, INS.REG_WRITE, le(104, 2) + le(200, 4)),
    "action id1": Packet(1, INS.ACTION, b""),
    "factory reset id1 opt 1": Packet(1, INS.FACTORY_RESET, b"\x01"),
    "reboot id1": Packet(1, INS.REBOOT, b""),
    "clear multi-turn id1": Packet(1, INS.CLEAR, H("01 44 58 4C 22")),
    "sync read 132/4 ids 1,2": Packet(BROADCAST_ID, INS.SYNC_READ, le(132, 2) + le(4, 2) + bytes([1, 2])),
    "sync write 116/4 id1=150 id2=170": Packet(
        BROADCAST_ID, INS.SYNC_WRITE, le(116, 2) + le(4, 2) + b"\x01" + le(150, 4) + b"\x02" + le(170, 4)
    ),
    "bulk read id1 144/2 id2 146/1": Packet(
        BROADCAST_ID, INS.BULK_READ, b"\x01" + le(144, 2) + le(2, 2) + b"\x02" + le(146, 2) + le(1, 2)
    ),
    "bulk write id1 32/2=160 id2 31/1=80": Packet(
        BROADCAST_ID,
        INS.BULK_WRITE,
        b"\x01" + le(32, 2) + le(2, 2) + le(160, 2) + b"\x02" + le(31, 2) + le(1, 2) + le(80, 1),
    ),
}
EMANUAL_STATUSES = {
    "status ping id1 (model 1030 fw 38)": Status(1, 0, le(1030, 2) + bytes([38])),
    "status read 166": Status(1, 0, le(166, 4)),
    "status ok id1": Status(1, 0, b""),
    "status id2 pos 2079": Status(2, 0, le(2079, 4)),
}
VECTOR_PACKETS = {row[0]: H(row[1]) + H(" ".join(row[2].split()[:2])) for row in CRC_VECTORS}


def test_every_packet_vector_has_a_meaning():
    assert set(EMANUAL_PACKETS) | set(EMANUAL_STATUSES) | {'CRC-16/BUYPASS check string "123456789"'} == set(
        VECTOR_PACKETS
    )


@pytest.mark.parametrize("case", sorted(EMANUAL_PACKETS))
def test_emanual_instruction_packet_decodes(case):
    assert Decoder().feed(VECTOR_PACKETS[case]) == [EMANUAL_PACKETS[case]]


@pytest.mark.parametrize("case", sorted(EMANUAL_PACKETS))
def test_encoder_writes_the_emanual_instruction_packet(case):
    packet = EMANUAL_PACKETS[case]
    assert encode_instruction(packet.id, packet.instruction, packet.params) == VECTOR_PACKETS[case]


@pytest.mark.parametrize("case", sorted(EMANUAL_STATUSES))
def test_emanual_status_packet_decodes_and_encodes(case):
    status = EMANUAL_STATUSES[case]
    assert Decoder(status=True).feed(VECTOR_PACKETS[case]) == [status]
    assert encode_status(status.id, status.error, status.params) == VECTOR_PACKETS[case]


@pytest.mark.parametrize(
    "raw,status",
    [  # more status packets from the e-Manual page (Ping example 2, Bulk Read example)
        ("FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D", Status(2, 0, le(1030, 2) + bytes([38]))),
        ("FF FF FD 00 01 06 00 55 00 77 00 C3 69", Status(1, 0, le(119, 2))),
        ("FF FF FD 00 02 05 00 55 00 24 8B A9", Status(2, 0, bytes([36]))),
    ],
)
def test_more_emanual_status_packets(raw, status):
    assert Decoder(status=True).feed(H(raw)) == [status]
    assert encode_status(status.id, status.error, status.params) == H(raw)


# --- Fast Sync Read / Fast Bulk Read (e-Manual examples: IDs 3, 7, 4 on XC330-T288) ---------

FAST_SYNC_REQUEST = H("FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2")
FAST_SYNC_ANSWER = [  # "ID 3 Status Packet", "ID 7 ...", "ID 4 ...": one packet, three parts
    H("FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08"),
    H("00 07 1F 08 00 00 16 CA"),
    H("00 04 FF 03 00 00 D1 9E"),
]
FAST_BULK_ANSWER = [
    H("FF FF FD 00 FE 14 00 55 00 03 A6 00 00 00 67 A4"),
    H("00 07 A5 01 24 74"),
    H("00 04 1F D9 C1"),
]


def test_fast_sync_read_request_decodes():
    assert Decoder().feed(FAST_SYNC_REQUEST) == [
        Packet(BROADCAST_ID, INS.FAST_SYNC_READ, le(132, 2) + le(4, 2) + bytes([3, 7, 4]))
    ]


def test_fast_sync_read_answer_is_the_emanual_packet():
    entries = [(0, 3, le(166, 4)), (0, 7, le(2079, 4)), (0, 4, le(1023, 4))]
    assert p2.fast_status_segments(entries) == FAST_SYNC_ANSWER
    assert encode_fast_status(entries) == b"".join(FAST_SYNC_ANSWER)


def test_fast_bulk_read_answer_is_the_emanual_packet():
    entries = [(0, 3, le(166, 4)), (0, 7, le(421, 2)), (0, 4, le(31, 1))]
    assert encode_fast_status(entries) == b"".join(FAST_BULK_ANSWER)


def test_each_fast_crc_covers_the_packet_from_the_header():
    whole = b"".join(FAST_SYNC_ANSWER)
    end = 0
    for part in FAST_SYNC_ANSWER:
        end += len(part)
        assert u16(whole, end - 2) == crc16(whole[: end - 2])


def test_the_emanual_fast_bulk_read_request_has_a_copied_crc():
    """The page's Fast Bulk Read instruction ends in 20 F2, the Fast Sync Read example's CRC;
    the CRC of its bytes is 0x2DDA. With that CRC it decodes; as printed it is a CRC error."""
    covered = H("FF FF FD 00 FE 12 00 9A 03 84 00 04 00 07 7C 00 02 00 04 92 00 01 00")
    as_printed = covered + H("20 F2")
    assert Decoder().feed(as_printed) == [DecodeFault("crc", BROADCAST_ID, INS.FAST_BULK_READ)]
    expected = Packet(BROADCAST_ID, INS.FAST_BULK_READ, covered[8:])
    assert Decoder().feed(covered + le(crc16(covered), 2)) == [expected]
    assert encode_instruction(expected.id, expected.instruction, expected.params)[-2:] == H("DA 2D")


def test_fast_answer_decodes_and_splits():
    (status,) = Decoder(status=True).feed(b"".join(FAST_BULK_ANSWER))
    assert status.id == BROADCAST_ID and status.error == 0
    assert parse_fast_status(status, [4, 2, 1]) == [(0, 3, le(166, 4)), (0, 7, le(421, 2)), (0, 4, le(31, 1))]


def test_fast_answer_is_not_stuffed():
    entries = [(0x80, 1, H("FF FF FD 00")), (0, 2, H("FF FF FD FD"))]
    raw = encode_fast_status(entries)
    assert raw.count(H("FF FF FD")) == 3  # header + two in the data, none stuffed
    assert u16(raw, 5) == 1 + (2 + 4 + 2) * 2
    (status,) = Decoder(status=True).feed(raw)
    assert parse_fast_status(status, [4, 4]) == entries


def test_fast_answer_with_a_bad_inner_crc_is_refused_by_the_splitter():
    raw = bytearray(encode_fast_status([(0, 1, b"\x01\x02"), (0, 2, b"\x03\x04")]))
    raw[12] ^= 0x01  # servo 1's CRC; the packet's own CRC (at the end) no longer matches either
    raw[-2:] = le(crc16(bytes(raw[:-2])), 2)  # so fix up the last one only
    (status,) = Decoder(status=True).feed(bytes(raw))
    with pytest.raises(ValueError, match="CRC"):
        parse_fast_status(status, [2, 2])
    with pytest.raises(ValueError):
        parse_fast_status(status, [2, 3])


def test_the_instruction_decoder_skips_status_packets_and_vice_versa():
    request = encode_instruction(1, INS.READ, le(132, 2) + le(4, 2))
    answer = encode_status(1, 0, le(166, 4))
    fast = encode_fast_status([(0, 1, b"\xff\xff\xfd\x00")])
    assert Decoder().feed(request + answer + fast + request) == [Packet(1, INS.READ, le(132, 2) + le(4, 2))] * 2
    assert Decoder(status=True).feed(request + answer + request) == [Status(1, 0, le(166, 4))]


# --- byte stuffing ----------------------------------------------------------------------------

STUFFY = st.lists(
    st.sampled_from([b"\xff\xff\xfd", b"\xff\xff\xfd\xfd", b"\xff", b"\xfd", b"\x00", b"\xff\xff"])
    | st.binary(max_size=3),
    max_size=12,
).map(b"".join)


def test_stuffing_inserts_fd_after_each_ff_ff_fd():
    assert stuff(H("FF FF FD")) == H("FF FF FD FD")
    assert stuff(H("FF FF FD FD")) == H("FF FF FD FD FD")
    assert stuff(H("FF FF FF FD 00")) == H("FF FF FF FD FD 00")
    assert stuff(H("FF FF FD FF FF FD")) == H("FF FF FD FD FF FF FD FD")
    assert stuff(H("FF FD FF FD")) == H("FF FD FF FD")
    assert unstuff(H("FF FF FD 00")) == H("FF FF FD 00")  # lenient: leave what stuff never makes


@given(STUFFY)
def test_unstuff_undoes_stuff(data):
    stuffed = stuff(data)
    assert unstuff(stuffed) == data
    assert len(stuffed) == len(data) + data.count(b"\xff\xff\xfd")
    assert HEADER not in stuffed
    for i in range(len(stuffed) - 2):  # every FF FF FD on the wire is followed by the stuffed FD
        if stuffed[i : i + 3] == b"\xff\xff\xfd":
            assert stuffed[i + 3 : i + 4] == b"\xfd"


def test_length_counts_the_stuffed_bytes_and_the_crc_covers_them():
    raw = encode_instruction(1, INS.WRITE, le(116, 2) + H("FF FF FD 00"))
    assert raw == HEADER + H("01 0A 00 03 74 00 FF FF FD FD 00") + le(crc16(raw[:-2]), 2)
    assert u16(raw, 5) == len(raw) - 7
    raw = encode_status(1, 0, H("FF FF FD"))
    assert raw[7:-2] == H("55 00 FF FF FD FD")
    assert u16(raw, 5) == 8


def test_stuffing_covers_the_instruction_byte_too():
    # the inspection range starts at the instruction field, so FF FF FD across it is stuffed
    raw = encode_instruction(1, 0xFF, H("FF FD"))
    assert raw[7:-2] == H("FF FF FD FD")
    assert Decoder().feed(raw) == [Packet(1, 0xFF, H("FF FD"))]


# --- the decoder: streams, noise, faults -------------------------------------------------------

IDS = st.sampled_from([0, 1, 2, 17, 100, 252, BROADCAST_ID])
INSTRUCTIONS = st.integers(0, 255).filter(lambda x: x != INS.STATUS)
PACKETS = st.builds(Packet, IDS, INSTRUCTIONS, STUFFY)
NOISE = st.lists(
    st.sampled_from([HEADER, b"\xff", b"\xff\xff", b"\xff\xff\xfd", b"\xfd", HEADER + b"\x01", HEADER + b"\x01\x03"])
    | st.binary(max_size=6),
    max_size=4,
).map(b"".join)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(NOISE, PACKETS), min_size=1, max_size=5), st.lists(st.integers(0, 10_000), max_size=8))
def test_encoded_packets_come_back_through_noise_and_chunking(stream, cuts):
    wire = b"".join(noise + encode_instruction(p.id, p.instruction, p.params) for noise, p in stream)
    decoder = Decoder()
    out = []
    for chunk in chunked(wire, cuts):
        out += decoder.feed(chunk)
    assert packets(out) == [p for _, p in stream]


@settings(deadline=None)
@given(st.lists(st.tuples(IDS.filter(lambda i: i != BROADCAST_ID), st.integers(0, 255), STUFFY), max_size=4))
def test_encoded_statuses_come_back_byte_by_byte(statuses):
    wire = b"".join(encode_status(*s) for s in statuses)
    decoder = Decoder(status=True)
    out = [item for byte in wire for item in decoder.feed(bytes([byte]))]
    assert out == [Status(*s) for s in statuses]


def test_a_packet_split_anywhere_comes_out_once_at_its_last_byte():
    raw = encode_instruction(7, INS.WRITE, le(116, 2) + H("FF FF FD 00"))
    for cut in range(1, len(raw)):
        decoder = Decoder()
        assert decoder.feed(raw[:cut]) == []
        assert decoder.pending == cut
        assert decoder.feed(raw[cut:]) == [Packet(7, INS.WRITE, le(116, 2) + H("FF FF FD 00"))]
        assert decoder.pending == 0


def test_noise_is_dropped_but_a_possible_header_start_is_kept():
    decoder = Decoder()
    assert decoder.feed(H("00 12 FD FD 00 FF")) == []
    assert decoder.pending == 1
    assert decoder.feed(H("FF")) == [] and decoder.pending == 2
    assert decoder.feed(H("FD")) == [] and decoder.pending == 3
    assert decoder.feed(H("FD")) == [] and decoder.pending == 0  # FF FF FD FD is stuffing, not a header


def test_bad_crc_is_a_fault_with_id_and_instruction_and_the_stream_goes_on():
    good = encode_instruction(3, INS.READ, le(132, 2) + le(4, 2))
    bad = bytearray(good)
    bad[-1] ^= 0x40
    out = Decoder().feed(bytes(bad) + good)
    assert out == [DecodeFault("crc", 3, INS.READ), Packet(3, INS.READ, le(132, 2) + le(4, 2))]


def test_lengths_too_short_or_too_long_are_faults():
    ping = encode_instruction(1, INS.PING)
    too_short = HEADER + H("01 02 00 01 00")
    assert Decoder().feed(too_short + ping) == [DecodeFault("length", 1), Packet(1, INS.PING, b"")]
    decoder = Decoder(max_length=10)
    long_write = encode_instruction(2, INS.WRITE, bytes(8))  # Length 11
    assert decoder.feed(long_write + ping) == [DecodeFault("length", 2), Packet(1, INS.PING, b"")]
    assert Decoder().feed(HEADER + H("01 FF FF") + ping) == [DecodeFault("length", 1), Packet(1, INS.PING, b"")]


def test_status_packet_without_its_error_byte_is_a_length_fault():
    raw = HEADER + H("01 03 00 55")
    raw += le(crc16(raw), 2)
    assert Decoder(status=True).feed(raw) == [DecodeFault("length", 1, INS.STATUS)]


def test_ids_that_are_never_ids_are_noise():
    for bad_id in (0xFD, 0xFF):
        raw = HEADER + bytes([bad_id]) + H("03 00 01")
        raw += le(crc16(raw), 2)
        assert Decoder().feed(raw) == []
    with pytest.raises(ValueError):
        encode_instruction(0xFD, INS.PING)
    with pytest.raises(ValueError):
        encode_status(BROADCAST_ID, 0)


def test_a_header_inside_garbage_does_not_swallow_the_packet_after_it():
    read = encode_instruction(1, INS.READ, le(132, 2) + le(4, 2))
    garbage = H("00 12") + HEADER + H("05 40 00 02")  # a "packet" of Length 64 that never ends
    decoder = Decoder()
    assert decoder.feed(garbage + read) == [DecodeFault("truncated", 5, 2), Packet(1, INS.READ, le(132, 2) + le(4, 2))]
    assert decoder.pending == 0
    # a false header whose span ends inside the real packet: CRC error, then the real packet
    garbage = HEADER + H("05 05 00")
    assert packets(Decoder().feed(garbage + read)) == [Packet(1, INS.READ, le(132, 2) + le(4, 2))]


def test_an_incomplete_packet_is_not_abandoned_for_less_than_a_complete_one():
    read = encode_instruction(1, INS.READ, le(132, 2) + le(4, 2))
    decoder = Decoder()
    assert decoder.feed(HEADER + H("05 40 00") + read[:-1]) == []  # the real one is not complete yet
    assert decoder.feed(read[-1:]) == [DecodeFault("truncated", 5, 0xFF), Packet(1, INS.READ, read[8:-2])]


def test_timeout_drops_the_incomplete_packet():
    decoder = Decoder()
    write = encode_instruction(1, INS.WRITE, le(116, 2) + le(512, 4))
    assert decoder.feed(write[:9]) == []
    assert decoder.timeout() == [DecodeFault("truncated", 1, INS.WRITE)]
    assert decoder.pending == 0
    assert decoder.feed(write[9:] + write) == [Packet(1, INS.WRITE, write[8:-2])]
    decoder.feed(H("FF FF"))
    assert decoder.timeout() == [] and decoder.pending == 0


def test_reset_forgets_everything():
    decoder = Decoder()
    decoder.feed(encode_instruction(1, INS.PING)[:5])
    decoder.reset()
    assert decoder.pending == 0


# --- helpers ------------------------------------------------------------------------------------


def test_le_and_u16():
    assert le(0x1234, 2) == H("34 12")
    assert le(-1, 4) == H("FF FF FF FF")
    assert le(-2_147_483_648, 4) == H("00 00 00 80")
    assert le(255, 1) == H("FF")
    assert u16(H("00 34 12"), 1) == 0x1234
    for value, size in ((256, 1), (-129, 1), (1 << 32, 4)):
        with pytest.raises(ValueError):
            le(value, size)


# --- the numbers, against the reference tables -------------------------------------------------


def norm(name: str) -> str:
    return name.upper().replace(" ", "_")


def test_instruction_codes_match_the_reference_table():
    rows = reference_rows("instructions.csv")
    assert len(rows) == 15
    for row in rows:
        assert Instruction(int(row[0], 16)).name == norm(row[1]), row
    assert {m.value for m in Instruction} == {int(row[0], 16) for row in rows} | {INS.CONTROL_TABLE_BACKUP}


def test_status_error_numbers_match_the_reference_table():
    rows = reference_rows("status_error_protocol2.csv")
    for value, name, _ in rows[:-1]:
        assert p2.StatusError(int(value, 16)).name == norm(name.removesuffix(" Error")), name
    assert rows[-1][1] == "Alert" and p2.ALERT == 0x80
    assert len(p2.StatusError) == 7


def test_the_sims_faults_are_the_status_errors_and_none():
    from rigbridge.sim.control_table import Fault

    assert [(f.name, f.value) for f in Fault] == [("NONE", 0), *((e.name, e.value) for e in p2.StatusError)]
