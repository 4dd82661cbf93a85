"""dynamixel-sdk's Protocol 2.0 packet handler with its per-byte helpers made cheap.

Every packet the SDK sends or receives goes through ``updateCRC``, and every one it sends
through ``addStuffing``. The SDK's CRC takes a Python step a byte, and its stuffing copies a
packet byte by byte even when there is nothing to stuff: 5 to 9 us each for a knee's Sync
Write, on the command path hundreds of times a second. ``FastProtocol2PacketHandler`` keeps
the SDK's packet code and gives these helpers the same results in fewer steps: the CRC two
bytes a step (a table of the CRC of every 16-bit value, built once a process, 26 ms), and no
copy when the packet holds no FF FF FD (then stuffing changes nothing, in the SDK either). A
packet that does need stuffing goes to the SDK's own code, so that the SDK's behaviour, quirks
included (see tests/sim/test_sdk_interop.py), stays what it is.
tests/servo/test_packet_handler.py checks both against the SDK's on random packets.
"""

from __future__ import annotations

from dynamixel_sdk import PacketHandler as sdk_packet_handler
from dynamixel_sdk import Protocol2PacketHandler

# e-Manual, Protocol 2.0, CRC: x^16 + x^15 + x^2 + 1, initial value 0, not reflected, no final XOR.
CRC16_POLYNOMIAL = 0x8005
INSTRUCTION_AT = 7  # FF FF FD 00 ID LEN_L LEN_H, then the instruction


def _crc16_table() -> tuple[int, ...]:
    """The CRC of each byte value, one bit at a time: what updateCRC looks up byte by byte."""
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = (crc << 1) ^ CRC16_POLYNOMIAL if crc & 0x8000 else crc << 1
        table.append(crc & 0xFFFF)
    return tuple(table)


CRC16_TABLE = _crc16_table()
_pair_table: tuple[int, ...] = ()


def _crc16_pair_table() -> tuple[int, ...]:
    """The CRC of each 16-bit value, from CRC16_TABLE: two byte steps from a register x with
    nothing fed in. A CRC is linear, so feeding bytes b0 b1 to a register c is the same as
    this from c ^ (b0 << 8 | b1)."""
    global _pair_table
    if not _pair_table:
        table = CRC16_TABLE
        _pair_table = tuple(((table[x >> 8] & 0xFF) << 8) ^ table[(x & 0xFF) ^ (table[x >> 8] >> 8)]
                            for x in range(1 << 16))
    return _pair_table


def _has_header_in_payload(packet: list[int]) -> bool:
    """Does FF FF FD end anywhere from the instruction to the last parameter (the CRC is not
    stuffed)? The SDK's test, in both directions, for where stuffing has work to do."""
    at, end = INSTRUCTION_AT, INSTRUCTION_AT + (packet[5] | packet[6] << 8) - 2
    while True:
        try:
            at = packet.index(0xFD, at, end)
        except ValueError:
            return False
        if packet[at - 1] == 0xFF and packet[at - 2] == 0xFF:
            return True
        at += 1


class FastProtocol2PacketHandler(Protocol2PacketHandler):
    """The SDK's Protocol 2.0 handler; CRC and stuffing give the SDK's results in fewer steps."""

    def __init__(self) -> None:
        super().__init__()
        self._pairs = _crc16_pair_table()

    def updateCRC(self, crc_accum: int, data_blk_ptr, data_blk_size: int) -> int:
        pairs, n = self._pairs, data_blk_size
        crc = crc_accum & 0xFFFF  # the SDK's masks keep its register to 16 bits
        for high, low in zip(data_blk_ptr[0:n - 1:2], data_blk_ptr[1:n:2]):
            crc = pairs[crc ^ (high << 8 | low)]
        if n & 1:
            crc = ((crc << 8) & 0xFFFF) ^ CRC16_TABLE[(crc >> 8) ^ data_blk_ptr[n - 1]]
        return crc

    def addStuffing(self, packet: list[int]) -> list[int]:
        if _has_header_in_payload(packet):
            return super().addStuffing(packet)
        return packet  # the SDK would copy it unchanged and write the same length back

    def removeStuffing(self, packet: list[int]) -> list[int]:
        # The SDK drops an FD that follows FF FF FD within instruction .. parameters; without
        # one FF FF FD there it only writes the same length back.
        if _has_header_in_payload(packet):
            return super().removeStuffing(packet)
        return packet


def packet_handler(protocol: float):
    """The handler for ``protocol`` by the SDK's own rule (1.0, else 2.0): the SDK's own for 1.0, ours for 2.0."""
    return sdk_packet_handler(protocol) if protocol == 1.0 else FastProtocol2PacketHandler()
