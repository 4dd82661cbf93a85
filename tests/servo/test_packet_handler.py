"""rigbridge's Protocol 2.0 packet handler gives dynamixel-sdk's results: CRC, stuffing both
ways (the SDK's quirks included), and the packets a bus sends and accepts."""

from __future__ import annotations

import csv

import dynamixel_sdk as dxl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigbridge.servo.packet_handler import FastProtocol2PacketHandler, packet_handler
from tests.conftest import REFERENCE

SDK = dxl.Protocol2PacketHandler()
OURS = FastProtocol2PacketHandler()

# Bytes rich in the header's FF FF FD, so that stuffing has work to do.
BYTES = st.lists(st.sampled_from([0xFF, 0xFD, 0x00]) | st.integers(0, 255), max_size=40)


def packet(payload: list[int], crc: tuple[int, int]) -> list[int]:
    """FF FF FD 00, an id, a Length that counts instruction .. CRC, then payload and CRC."""
    length = len(payload) + 2
    return [0xFF, 0xFF, 0xFD, 0x00, 0x01, length & 0xFF, length >> 8, *payload, *crc]


@settings(max_examples=500)
@given(BYTES, st.integers(0, 0xFFFF), st.data())
def test_crc_is_the_sdks(data, start, draw):
    size = draw.draw(st.integers(0, len(data)))
    assert OURS.updateCRC(start, data, size) == SDK.updateCRC(start, data, size)


def crc_vectors() -> list[list[str]]:
    """The e-Manual's Protocol 2.0 packets and their CRCs (../shared/reference/dynamixel)."""
    path = REFERENCE / "dynamixel" / "crc_test_vectors_protocol2.csv"
    if not path.exists():
        pytest.fail(f"reference data missing: {path} (the checkout needs ../shared beside it)")
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return list(csv.reader(lines))[1:]  # the column names


@pytest.mark.parametrize("case,covered,crc", crc_vectors())
def test_crc_of_the_emanual_examples(case, covered, crc):
    data = [int(x, 16) for x in covered.split()]
    low, high = (int(x, 16) for x in crc.split()[:2])  # low byte first
    assert OURS.updateCRC(0, data, len(data)) == low | high << 8, case


@settings(max_examples=500)
@given(st.lists(st.sampled_from([0xFF, 0xFD]) | st.integers(0, 255), min_size=1, max_size=30),
       st.tuples(st.integers(0, 255), st.integers(0, 255)))
def test_stuffing_both_ways_is_the_sdks(payload, crc):
    for method in ("addStuffing", "removeStuffing"):
        ours, theirs = packet(payload, crc), packet(payload, crc)
        returned_ours = getattr(OURS, method)(ours)
        returned_theirs = getattr(SDK, method)(theirs)
        assert returned_ours == returned_theirs, method
        assert ours == theirs, method  # what the caller's list holds afterwards (txPacket ignores the return)


@given(BYTES)
def test_sdk_built_packets_are_byte_for_byte_the_same(params):
    """A WRITE built and sent through each handler: the same bytes on the wire."""

    class Port:
        def __init__(self) -> None:
            self.is_using = False
            self.written: list[list[int]] = []

        def clearPort(self) -> None:
            pass

        def writePort(self, data: list[int]) -> int:
            self.written.append(list(data))
            return len(data)

    ours, theirs = Port(), Port()
    data = params or [0]
    sent = OURS.writeTxOnly(ours, 3, 116, len(data), list(data))
    assert sent == SDK.writeTxOnly(theirs, 3, 116, len(data), list(data))
    assert ours.written == theirs.written


def test_protocol_1_keeps_the_sdks_handler():
    assert type(packet_handler(1.0)) is dxl.Protocol1PacketHandler
    assert type(packet_handler(2.0)) is FastProtocol2PacketHandler
