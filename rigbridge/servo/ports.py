"""A dynamixel-sdk PortHandler for URL transports (``socket://``, ``dxlsim://``, ...).

The SDK opens ports with ``serial.Serial(port)``, which takes device paths only; URL
transports need ``serial.serial_for_url``. And where the SDK closes and reopens the port on
every ``setBaudRate``, this one sets the rate on the open port: a ``socket://`` port would
otherwise drop its connection and sleep 0.3 s (pyserial's close) each time. A ``socket://``
port sends each packet at once (TCP_NODELAY), and a device path is opened exclusively.
Everything else is the SDK's own PortHandler.
"""

from __future__ import annotations

import socket

import serial
from dynamixel_sdk import PortHandler


class UrlPortHandler(PortHandler):
    """PortHandler whose port name may be any pyserial URL (device paths still work, opened
    exclusively so that a second program gets a clear "busy" instead of garbled packets)."""

    # Set by the SDK's PortHandler, declared here for the type checker (the SDK has no types).
    port_name: str
    baudrate: int
    is_open: bool
    ser: serial.Serial | None
    tx_time_per_byte: float

    def setupPort(self, cflag_baud: int) -> bool:
        if self.is_open and self.ser is not None and self.ser.is_open and self.ser.port == self.port_name:
            self.ser.baudrate = self.baudrate  # a new rate on the open port, not a new port
        else:
            # exclusive: a device path is locked (flock), so a second program gets "busy"
            self.ser = serial.serial_for_url(self.port_name, baudrate=self.baudrate,
                                             bytesize=serial.EIGHTBITS, timeout=0,
                                             exclusive="://" not in self.port_name or None)
            sock = getattr(self.ser, "_socket", None)  # socket://: pyserial leaves Nagle on, and a
            if sock is not None:  # request after an unanswered write would wait ~40 ms for an ACK
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True
