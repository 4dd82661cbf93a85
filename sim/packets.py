"""What both protocols' packet layers share: decoded packets, faults, and a stream decoder.

The wire formats differ (sim/protocol1.py, sim/protocol2.py); what a decoder hands the bus,
and how it is fed, is the same for both.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Packet:
    """An instruction packet, stuffing removed."""

    id: int
    instruction: int
    params: bytes


@dataclass(frozen=True)
class Status:
    """A status packet (instruction 0x55), stuffing removed.

    For a Fast Sync/Bulk Read answer (ID 0xFE, never stuffed) ``error`` is the first
    servo's ERR and ``params`` the rest, per-servo CRCs included: see ``parse_fast_status``.
    """

    id: int
    error: int
    params: bytes


@dataclass(frozen=True)
class DecodeFault:
    """Something that started like a packet but was not one.

    ``kind``:
      - ``"crc"``: a whole packet arrived but its CRC is wrong. The e-Manual's answer is a
        status packet with CRC Error (0x03), for a servo that would otherwise answer.
      - ``"length"``: the Length field is below the minimum (3, or 4 for a status packet)
        or above the decoder's ``max_length``; ``instruction`` is None.
      - ``"truncated"``: the packet never completed: a later complete packet arrived
        inside its span, or ``Decoder.timeout`` was called. A servo ignores it.
    ``id`` and ``instruction`` are the bytes read at those positions (unverified).
    """

    kind: str
    id: int
    instruction: int | None = None


REMEMBERED_CHUNKS = 8  # a rig's cycle has a read request or two that repeat


class StreamDecoder:
    """Feeding and flushing of a decoder that finds packets in a byte stream.

    A protocol's decoder sets ``MIN_LENGTH`` and ``DEFAULT_MAX_LENGTH`` (bounds of its
    Length field) and implements ``_scan(final)``, which consumes ``self._buf``.
    """

    MIN_LENGTH = 1
    DEFAULT_MAX_LENGTH = 1024

    def __init__(self, *, status: bool = False, max_length: int | None = None) -> None:
        max_length = self.DEFAULT_MAX_LENGTH if max_length is None else max_length
        if max_length < self.MIN_LENGTH:
            raise ValueError(f"max_length {max_length} is below a minimal packet")
        self.status = status
        self.max_length = max_length
        self._buf = bytearray()
        # Recent chunks that were exactly whole packets, and what they decoded to, the most recently
        # used last: a rig sends the same read request every cycle, between Sync Writes that differ.
        # (Decoding depends on the bytes alone when nothing was buffered before and nothing is
        # left after, status and max_length being fixed from here on; the packets are frozen, so
        # they are shared.)
        self._whole: dict[bytes, tuple[Packet | Status | DecodeFault, ...]] = {}

    @property
    def pending(self) -> int:
        """Bytes held back: an incomplete packet or the start of a header."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[Packet | Status | DecodeFault]:
        fresh, whole = not self._buf, self._whole
        if fresh and isinstance(data, bytes) and data in whole:  # (a bytearray is not a key)
            out = whole[data] = whole.pop(data)  # now the most recently used
            return list(out)
        self._buf += data
        found = self._scan(final=False)
        if fresh and not self._buf:
            if len(whole) >= REMEMBERED_CHUNKS:
                del whole[next(iter(whole))]  # the least recently used
            whole[bytes(data)] = tuple(found)
        return found

    def timeout(self) -> list[Packet | Status | DecodeFault]:
        """The line went quiet (longer than the 1.5 ms byte-to-byte time): an incomplete
        packet is dropped, anything complete after its header is still returned."""
        out = self._scan(final=True)
        self._buf.clear()
        return out

    def reset(self) -> None:
        """Forget everything buffered."""
        self._buf.clear()

    def _scan(self, *, final: bool) -> list[Packet | Status | DecodeFault]:
        raise NotImplementedError
