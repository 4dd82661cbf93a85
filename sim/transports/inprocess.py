"""In-process transport: a pyserial URL handler, ``dxlsim://NAME``, onto a published bus.

pyserial finds URL handlers by module name (``protocol_<scheme>`` in a package listed in
``serial.protocol_handler_packages``); ``register()`` adds ours. Replies become readable when
their delay has passed, so with wire timing a client sees the bytes arrive as on a cable.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from typing import TYPE_CHECKING
from urllib.parse import urlsplit

import serial

from rigbridge.sim.bus import VirtualBus

if TYPE_CHECKING:
    from _typeshed import ReadableBuffer

SCHEME = "dxlsim"
# Published buses stay reachable until unpublished: `publish(load_rig("knee").build())` must
# work although nothing else holds that bus.
_buses: dict[str, VirtualBus] = {}
_names = itertools.count(1)


def register() -> None:
    """Let ``serial.serial_for_url("dxlsim://...")`` find this handler."""
    package = "rigbridge.sim.urlhandler"
    if package not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(package)


def publish(bus: VirtualBus, name: str | None = None) -> str:
    """Make a bus reachable in this process; returns its URL (``dxlsim://NAME``)."""
    register()
    name = name or f"bus{next(_names)}"
    _buses[name] = bus
    return f"{SCHEME}://{name}"


def unpublish(url: str) -> None:
    """Forget a published bus (ports already open on it keep working)."""
    _buses.pop(url.removeprefix(f"{SCHEME}://"), None)


class Serial(serial.SerialBase):
    """What ``serial.serial_for_url("dxlsim://NAME")`` returns: a port wired to the bus."""

    def open(self) -> None:
        url = self.port
        if url is None:
            raise serial.SerialException("a dxlsim port needs a URL: dxlsim://NAME")
        name = urlsplit(url).netloc or urlsplit(url).path.lstrip("/")
        bus = _buses.get(name)
        if bus is None:
            raise serial.SerialException(f"no virtual bus is published as {url!r}")
        self._bus = bus
        # Replies on their way: (monotonic time their first byte is readable, seconds a byte, bytes),
        # byte k readable k byte-times after the first. One entry a reply, not one a byte: a
        # client polls many times a reply. Entries never overlap in time (see _queue).
        self._pending: list[tuple[float, float, bytes]] = []
        self._buffer = bytearray()
        self._guard = threading.Lock()
        self._line_free_s = 0.0  # monotonic time when the last bytes on the wire are through
        self.is_open = True

    def close(self) -> None:
        self.is_open = False

    def from_url(self, url: str) -> str:
        return url

    def _reconfigure_port(self) -> None:
        pass  # nothing to set on a virtual wire; the baud rate is read at each write

    def _release(self) -> None:
        """Move the bytes whose wire time has passed into the buffer, in the order they arrive."""
        now = time.monotonic()
        pending = self._pending
        while pending:
            first_s, byte_s, data = pending[0]
            if now < first_s:
                return
            due = len(data) if not byte_s else min(len(data), int((now - first_s) / byte_s) + 1)
            self._buffer += data[:due]
            if due < len(data):
                pending[0] = (first_s + due * byte_s, byte_s, data[due:])
                return
            del pending[0]

    def _queue(self, first_s: float, byte_s: float, data: bytes) -> None:
        """Add a reply whose first byte is readable at ``first_s``. Replies that overlap in time
        (a late reply, a fault's delay) are split into single bytes, so that the bytes arrive in
        the order of their own times, as on a line where two talk at once."""
        pending = self._pending
        last_s = pending[-1][0] + (len(pending[-1][2]) - 1) * pending[-1][1] if pending else -math.inf
        if first_s >= last_s:
            pending.append((first_s, byte_s, data))
            return
        singles = [(at + k * step, 0.0, chunk[k:k + 1]) for at, step, chunk in pending for k in range(len(chunk))]
        singles += [(first_s + k * byte_s, 0.0, data[k:k + 1]) for k in range(len(data))]
        singles.sort(key=lambda entry: entry[0])
        pending[:] = singles

    @property
    def in_waiting(self) -> int:
        with self._guard:
            self._release()
            return len(self._buffer)

    def read(self, size: int = 1) -> bytes:
        if not self.is_open:
            raise serial.PortNotOpenError()
        timeout = self.timeout
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            with self._guard:
                self._release()
                if len(self._buffer) >= size or (deadline is not None and time.monotonic() >= deadline):
                    out = bytes(self._buffer[:size])
                    del self._buffer[:size]
                    return out
            time.sleep(0.0002)

    def write(self, data: ReadableBuffer) -> int:
        if not self.is_open:
            raise serial.PortNotOpenError()
        payload, baud_bps = bytes(data), self.baudrate
        byte_s = 10 / baud_bps if self._bus.wire_timing else 0.0
        # These bytes go out once the client's earlier bytes are through (a Sync Write, which
        # nobody answers, still takes its wire time). Replies are waited for by the client.
        sent = max(time.monotonic(), self._line_free_s) + len(payload) * byte_s
        self._line_free_s = sent
        replies = self._bus.handle(payload, baud_bps)
        with self._guard:
            for reply in replies:  # each byte is readable once its own wire time has passed
                self._queue(sent + reply.delay_s + byte_s, byte_s, reply.data)
        return len(payload)

    def reset_input_buffer(self) -> None:
        """Drop what has arrived; bytes still on their way (a late reply) arrive later, as on a cable."""
        with self._guard:
            self._release()
            self._buffer.clear()

    def reset_output_buffer(self) -> None:
        pass

    def flush(self) -> None:
        pass
