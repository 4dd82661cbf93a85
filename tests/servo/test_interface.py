"""ServoBus as the interface: what it declares, and the capabilities a backend reports."""

from __future__ import annotations

import pytest

from rigbridge.errors import PortError
from rigbridge.servo.bus import ServoBus, open_bus
from rigbridge.servo.dynamixel import DynamixelBus
from rigbridge.servo.virtual import open_virtual
from rigbridge.sim import TcpServer, VirtualBus, load_rig
from rigbridge.sim.transports import inprocess

from .rigs import knee_rig

# Everything the rig, the calibration, the CLI and the pytest plugin call on a bus.
OPERATIONS = {
    "ping", "profile", "scan", "set_baud", "item", "read", "write", "sync_read", "sync_write", "bulk_read",
    "bulk_write", "torque", "led", "reboot", "hardware_error", "raise_for_hardware", "set_return_delay",
    "set_status_return_level", "set_operating_mode", "set_drive_mode", "set_profile", "set_position_limits",
    "set_watchdog", "close",
}
CAPABILITIES = {"closed", "counters", "virtual", "baud", "decodes_alerts", "alerts"}  # is_virtual, wire_timing: derived


def test_servo_bus_declares_every_operation_and_capability_abstractly():
    assert ServoBus.__abstractmethods__ == OPERATIONS | CAPABILITIES
    with pytest.raises(TypeError, match="abstract"):
        ServoBus()
    assert issubclass(DynamixelBus, ServoBus) and not DynamixelBus.__abstractmethods__


def test_a_virtual_bus_says_so_and_follows_its_wire_timing():
    with open_bus("sim:knee") as bus:
        assert isinstance(bus.virtual, VirtualBus) and bus.is_virtual
        assert (bus.baud, bus.wire_timing, bus.decodes_alerts, dict(bus.alerts)) == (57600, False, True, {})
    with open_virtual(load_rig("knee").build(wire_timing=True), display="timed knee") as bus:
        assert bus.spec == "timed knee" and bus.wire_timing is True


def test_a_port_is_no_virtual_bus_and_takes_the_wires_time():
    server = TcpServer(knee_rig())  # the virtual knee, but behind a port as real servos are
    try:
        with DynamixelBus(server.url, baud=1_000_000) as bus:
            assert (bus.virtual, bus.is_virtual, bus.wire_timing, bus.baud) == (None, False, True, 1_000_000)
            bus.set_baud(57600)
            assert bus.baud == 57600
    finally:
        server.close()


def test_open_virtual_unpublishes_on_close_and_when_it_cannot_open():
    before = set(inprocess._buses)
    bus = open_virtual(knee_rig())
    assert bus.baud == 57600 and len(inprocess._buses) == len(before) + 1  # its servos' rate
    bus.close()
    assert set(inprocess._buses) == before
    with pytest.raises(PortError, match="the SDK cannot set 1234 baud"):
        open_virtual(knee_rig(), baud=1234)
    assert set(inprocess._buses) == before
