"""The bus contract: the whole ServoBus API, run back to back through every sim transport.

Each test runs three times (in-process, pty, TCP): the bus talks to the virtual servos
through dynamixel-sdk and real bytes, as it talks to hardware, so what passes here has
exercised the code that drives a real rig. Virtual servos run on a ManualClock: motion
happens only when a test advances it.
"""

from __future__ import annotations

import gc
import logging
import threading
import time

import pytest

from rigbridge.errors import BusError, ServoAccessError, ServoRangeError, ServoTimeout
from rigbridge.servo.bus import ServoInfo
from rigbridge.servo.dynamixel import DynamixelBus

from .rigs import BULK_READ, BULK_WRITE, FAST_SYNC_READ, SYNC_READ, instructions, settle, virtual_bus

XL430 = "XL430-W250-T"


# ---- identity ------------------------------------------------------------------------------


def test_ping_names_model_and_firmware_and_a_missing_servo(knee):
    assert knee.ping(1) == ServoInfo(1, 1060, XL430, 45, 2, 57600)
    with pytest.raises(ServoTimeout) as caught:
        knee.ping(9)
    assert str(caught.value) == (f"servo 9 did not answer PING after 3 tries on {knee.spec} at 57600 baud: "
                                 "check its power, cable, ID and baud rate")
    assert (caught.value.servo_id, caught.value.instruction) == (9, "PING")
    assert knee.counters["timeouts"] == 3 and knee.counters["retries"] == 2


def test_scan_finds_each_servo_at_its_baud_rate_with_one_broadcast_ping_each(connect, transport):
    virtual = virtual_bus((XL430, 1), (XL430, 2), ("XM430-W350", 7, 1_000_000), record=True)
    bus = connect(virtual)
    calls = []
    found = bus.scan(bauds=[57600, 1_000_000], progress=lambda done, total: calls.append((done, total)))
    if transport == "tcp":  # a socket carries no baud rate: every servo answers at every rate
        assert [(s.id, s.baud) for s in found] == [(1, 57600), (2, 57600), (7, 57600),
                                                   (1, 1_000_000), (2, 1_000_000), (7, 1_000_000)]
        return
    assert [(s.id, s.model, s.baud) for s in found] == [(1, XL430, 57600), (2, XL430, 57600),
                                                        (7, "XM430-W350", 1_000_000)]
    assert calls == [(1, 2), (2, 2)]
    assert bus.baud == 57600  # back at its own rate
    assert instructions(virtual).count(0x01) == 2  # one broadcast PING per rate, nothing else needed


def test_scan_of_a_few_ids_pings_each_and_reports_progress(connect):
    bus = connect(virtual_bus((XL430, 1), (XL430, 3)))
    calls = []
    found = bus.scan(range(4), progress=lambda done, total: calls.append((done, total)))
    assert [s.id for s in found] == [1, 3]
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


# ---- registers -----------------------------------------------------------------------------


def test_read_and_write_by_name_with_signed_values_of_one_two_and_four_bytes(knee):
    assert knee.read("Model Number", 1) == 1060  # 2 bytes, unsigned
    knee.write("Homing Offset", 1, -1000)  # 4 bytes, two's complement (EEPROM, torque is off)
    assert knee.read("Homing Offset", 1) == -1000
    assert knee.read("Present Position", 1) == 2048 - 1000  # the offset shows in Present Position
    knee.write("Goal PWM", 1, -300)  # 2 bytes, two's complement
    assert knee.read("Goal PWM", 1) == -300
    knee.led(2, True)  # 1 byte
    assert knee.read("LED", 2) == 1
    # 1-byte signed: a tripped Bus Watchdog reads -1 (see the set-up test); here a 4-byte
    # signed value that the servo computes: moving down, Present Velocity is negative.
    knee.torque(2, True)
    knee.write("Goal Position", 2, 1900)
    knee.virtual.clock.advance(0.01)
    assert knee.read("Present Velocity", 2) < 0


def test_physical_units_on_request(knee):
    assert knee.read("Present Position", 1, physical=True) == pytest.approx(180.0)
    assert knee.read("Present Input Voltage", 1, physical=True) == pytest.approx(11.1)
    knee.write("Goal Position", 1, 270.0, physical=True)
    assert knee.read("Goal Position", 1) == 3072
    assert knee.item("Goal Position", 1).physical_unit == "deg"


def test_refusals_name_the_servo_and_the_error(knee):
    knee.torque(1, True)
    with pytest.raises(ServoAccessError, match=r"^servo 1 refused WRITE Operating Mode: Access Error$"):
        knee.write("Operating Mode", 1, 4)  # EEPROM while torque is on
    with pytest.raises(ServoRangeError, match=r"^servo 1 refused WRITE Goal Position: Data Limit Error$"):
        knee.write("Goal Position", 1, 5000)  # beyond Max Position Limit
    with pytest.raises(ServoRangeError, match=r"^servo 1: Goal Position: 9999999999 does not fit in 4 byte"):
        knee.write("Goal Position", 1, 9_999_999_999)
    with pytest.raises(BusError, match=r"^servo 1: XL430-W250-T has no control-table item 'Goal Positon'; "
                                       r"did you mean 'Goal Position'"):
        knee.read("Goal Positon", 1)


def test_sync_write_then_sync_read(knee):
    ids = [1, 2, 3]
    knee.sync_write("Torque Enable", dict.fromkeys(ids, 1))
    goals = {1: 2600, 2: 2100, 3: 2300}
    knee.sync_write("Goal Position", goals)
    settle(knee)
    knee.virtual.clock.advance(2.0)
    assert knee.sync_read("Present Position", ids) == goals
    assert knee.sync_read("Goal Position", ids, fast=False) == goals
    assert knee.counters["sync_reads"] == 1 and knee.counters["fast_sync_reads"] == 1


def test_empty_and_repeated_groups(knee):
    assert knee.sync_read("Present Position", []) == {} and knee.bulk_read([]) == {}
    knee.sync_write("Goal Position", {})
    knee.bulk_write({})
    assert knee.sync_read("Present Position", [2, 2, 1]) == {2: 2048, 1: 2048}


def test_bulk_read_and_write_across_models(connect):
    virtual = virtual_bus((XL430, 1), ("XM430-W350", 2), ("XL-320", 3), record=True)
    bus = connect(virtual)
    with pytest.raises(BusError, match=r"^Present Position is not at one address on servos \[1, 2, 3\]: use a bulk"):
        bus.sync_read("Present Position", [1, 2, 3])
    bus.bulk_write({(1, "Torque Enable"): 1, (1, "Goal Position"): 2500, (2, "Torque Enable"): 1,
                    (2, "Goal Position"): 1500, (3, "Torque Enable"): 1, (3, "Goal Position"): 700})
    settle(bus)
    virtual.clock.advance(3.0)
    values = bus.bulk_read([(1, "Present Position"), (2, "Present Position"), (3, "Present Position"),
                            (1, "Present Temperature"), (2, "Torque Enable")])
    assert values == {(1, "Present Position"): 2500, (2, "Present Position"): 1500, (3, "Present Position"): 700,
                      (1, "Present Temperature"): 25, (2, "Torque Enable"): 1}
    heard = instructions(virtual)
    # Items of one servo that are not adjacent go in a second round; all reads in one packet.
    assert heard.count(BULK_WRITE) == 2 and heard.count(BULK_READ) == 1
    assert bus.counters["bulk_reads"] == 1 and bus.counters["bulk_writes"] == 2


def test_adjacent_items_of_one_servo_go_in_one_bulk_write_block(connect):
    virtual = virtual_bus((XL430, 1), ("XL-320", 3), record=True)
    bus = connect(virtual)
    bus.bulk_write({(1, "Profile Acceleration"): 20, (1, "Profile Velocity"): 100, (3, "LED"): 1})
    settle(bus)
    assert instructions(virtual).count(BULK_WRITE) == 1
    assert bus.bulk_read([(1, "Profile Velocity"), (1, "Profile Acceleration"), (3, "LED")]) == {
        (1, "Profile Velocity"): 100, (1, "Profile Acceleration"): 20, (3, "LED"): 1}


# ---- Fast Sync Read ------------------------------------------------------------------------


def test_fast_sync_read_is_probed_once_and_then_used(knee):
    ids = [1, 2, 3]
    for _ in range(3):
        assert knee.sync_read("Present Position", ids) == dict.fromkeys(ids, 2048)
    assert knee.fast_sync_read is True
    assert knee.counters["fast_sync_read_probes"] == 1 and knee.counters["fast_sync_reads"] == 3
    heard = instructions(knee.virtual)
    assert heard.count(FAST_SYNC_READ) == 3 and SYNC_READ not in heard


def test_no_fast_sync_read_where_a_profile_lacks_it(connect):
    virtual = virtual_bus((XL430, 1), ("MX-28(2.0)", 2), record=True)
    bus = connect(virtual)
    assert bus.sync_read("Present Position", [1, 2]) == {1: 2048, 2: 2048}
    assert FAST_SYNC_READ not in instructions(virtual) and bus.fast_sync_read is None
    assert bus.counters["sync_reads"] == 1 and bus.counters["fast_sync_read_probes"] == 0
    with pytest.raises(BusError, match=r"^FAST SYNC READ Present Position: servo 2 \(MX-28\(2.0\)\) has no Fast"):
        bus.sync_read("Present Position", [1, 2], fast=True)


def test_a_failed_fast_sync_read_probe_falls_back_for_good(knee):
    knee.scan(range(1, 4))  # the bus knows its servos: no ping will take the fault meant for the probe
    knee.virtual.faults_of(1).drop_replies = 1  # the one Fast Sync Read answer is lost, as if unsupported
    assert knee.sync_read("Present Position", [1, 2, 3]) == dict.fromkeys([1, 2, 3], 2048)
    assert knee.fast_sync_read is False
    assert knee.counters["fast_sync_read_fallbacks"] == 1 and knee.counters["sync_reads"] == 1
    assert (knee.counters["timeouts"], knee.counters["retries"]) == (1, 0)  # a probe is one try
    knee.sync_read("Present Position", [1, 2, 3])
    heard = instructions(knee.virtual)
    assert heard.count(FAST_SYNC_READ) == 1 and heard.count(SYNC_READ) == 2


# ---- set-up helpers ------------------------------------------------------------------------


def test_eeprom_setting_turns_torque_off_and_back_on_and_says_so(knee, caplog):
    knee.torque(1, True)
    with caplog.at_level(logging.WARNING, logger="rigbridge.servo"):
        notes = knee.set_operating_mode(1, "extended_position")
    note = "servo 1: torque turned off to write Operating Mode (EEPROM), then back on"
    assert notes == [note]
    assert [r.getMessage() for r in caplog.records] == [note]
    assert knee.read("Operating Mode", 1) == 4 and knee.read("Torque Enable", 1) == 1
    assert knee.set_operating_mode(1, "Extended Position Control Mode") == []  # unchanged: not written
    assert knee.set_operating_mode(2, "Position Control Mode") == []  # torque off, already so
    with pytest.raises(BusError, match=r"^servo 1 \(XL430-W250-T\) has no 'current' mode; it has 'velocity', "
                                       r"'position', 'extended_position', 'pwm'$"):
        knee.set_operating_mode(1, "current")


def test_return_delay_drive_mode_profile_and_limits(knee):
    assert knee.set_return_delay(2, 0) == []
    assert knee.read("Return Delay Time", 2) == 0
    with pytest.raises(ServoRangeError, match=r"^servo 2: Return Delay Time 600 us is outside 0 ~ 508 us \(not sent"):
        knee.set_return_delay(2, 600)
    knee.set_drive_mode(2, time_based=True, reverse=False)
    assert knee.read("Drive Mode", 2) == 4
    assert knee.set_position_limits(2, 1900, 2200) == []
    assert (knee.read("Min Position Limit", 2), knee.read("Max Position Limit", 2)) == (1900, 2200)
    knee.torque(2, True)
    knee.set_profile(2, velocity=1000, acceleration=250)  # time-based: the move takes 1 s
    knee.write("Goal Position", 2, 2148)
    knee.virtual.clock.advance(0.5)
    assert 2060 < knee.read("Present Position", 2) < 2140
    knee.virtual.clock.advance(0.6)
    assert knee.read("Present Position", 2) == 2148
    with pytest.raises(ServoRangeError, match=r"^servo 2 refused WRITE Goal Position: Data Limit Error$"):
        knee.write("Goal Position", 2, 2500)


def test_status_return_level(knee):
    knee.set_status_return_level(3, 1)  # answers reads only: writes are not waited for
    knee.led(3, True)
    assert knee.read("LED", 3) == 1
    assert knee.counters["timeouts"] == 0
    knee.set_status_return_level(3, 0)
    with pytest.raises(BusError, match=r"^servo 3 has Status Return Level 0: it answers PING only, so it cannot "
                                       r"READ LED; set_status_return_level\(3, 1\) lets it answer reads$"):
        knee.read("LED", 3)
    knee.set_status_return_level(3, 1)
    knee.reboot(3)  # no status expected; Status Return Level is RAM: back to 2 after it
    assert knee.return_levels == {} and knee.read("Status Return Level", 3) == 2
    knee.set_status_return_level(3, 0)
    knee.set_status_return_level(3, 2)
    assert knee.read("Status Return Level", 3) == 2
    assert knee.counters["timeouts"] == 0


def test_bus_watchdog_stops_a_silent_bus_and_is_cleared(knee):
    assert knee.set_watchdog(1, 100) == []
    assert knee.read("Bus Watchdog", 1) == 5  # 20 ms steps
    knee.torque(1, True)
    knee.virtual.clock.advance(0.2)  # no packet for longer than 100 ms
    assert knee.read("Bus Watchdog", 1) == -1  # 1 byte, signed
    with pytest.raises(ServoRangeError, match="Data Range Error"):
        knee.write("Goal Position", 1, 2100)  # Goal items are refused until it is cleared
    assert knee.set_watchdog(1, 0) == ["servo 1: the Bus Watchdog had stopped the motor (-1); cleared"]
    knee.write("Goal Position", 1, 2100)


def test_set_up_helpers_use_each_models_own_items(connect):
    bus = connect(virtual_bus(("XL-320", 3), (XL430, 1)))
    assert bus.set_position_limits(3, 100, 900) == []
    assert (bus.read("CW Angle Limit", 3), bus.read("CCW Angle Limit", 3)) == (100, 900)
    bus.torque(3, True)
    assert bus.set_operating_mode(3, "Wheel Mode") == [
        "servo 3: torque turned off to write Control Mode (EEPROM), then back on"]
    assert bus.read("Control Mode", 3) == 1
    with pytest.raises(BusError, match=r"^servo 3 \(XL-320\) has no Bus Watchdog$"):
        bus.set_watchdog(3, 100)
    with pytest.raises(BusError, match=r"^servo 1: position limits 3000 > 1000: give \(low, high\)$"):
        bus.set_position_limits(1, 3000, 1000)


# ---- actions -------------------------------------------------------------------------------


def test_torque_and_led(knee):
    knee.torque(3, True)
    knee.led(3, True)
    assert (knee.read("Torque Enable", 3), knee.read("LED", 3)) == (1, 1)
    knee.torque(3, False)
    knee.led(3, False)
    assert (knee.read("Torque Enable", 3), knee.read("LED", 3)) == (0, 0)


def test_reboot_is_rate_limited_and_leaves_torque_off(knee):
    knee.torque(1, True)
    knee.reboot(1)
    assert knee.read("Torque Enable", 1) == 0
    with pytest.raises(BusError, match=r"^servo 1 was rebooted \d\.\d\d s ago: rigbridge reboots a servo at most "
                                       r"once every 1 s; find out why it stopped \(bus.hardware_error\(1\)\) "
                                       r"before rebooting it again$"):
        knee.reboot(1)
    knee.reboot(2)  # the limit is per servo
    knee.reboot_interval_s = 0.05
    time.sleep(0.06)
    knee.reboot(1)
    assert knee.counters["reboots"] == 3
    assert knee.read("Torque Enable", 1) == 0


def test_many_threads_share_one_bus(knee):
    errors = []

    def work(servo_id: int) -> None:
        try:
            for _ in range(40):
                assert knee.read("Present Position", servo_id) == 2048
                assert knee.sync_read("Present Position", [1, 2, 3]) == dict.fromkeys([1, 2, 3], 2048)
        except Exception as e:  # collected for the main thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in (1, 2, 3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # Interleaved packets would show as wrong values, errors or corrupt replies. A timeout alone
    # is the machine's scheduling: a client thread spins in the SDK's receive loop holding the
    # GIL while the in-process sim waits for it (1 in ~100 runs on a loaded 2-core machine);
    # the retry answers it. A few in the 240 transactions are allowed, not more.
    assert errors == [] and knee.counters["corrupt"] == 0 and knee.counters["timeouts"] <= 3


# ---- Protocol 1.0 --------------------------------------------------------------------------


def test_protocol_1_servos_on_their_own_bus(connect):
    virtual = virtual_bus(("AX-12A", 1, 1_000_000), ("AX-12A", 2, 1_000_000))
    bus = connect(virtual, baud=1_000_000, protocol=1.0)
    assert [s.id for s in bus.scan(range(4))] == [1, 2]
    assert bus.ping(2) == ServoInfo(2, 12, "AX-12A", bus.models[2].firmware_version, 1, 1_000_000)
    # Wheel mode (both angle limits 0), then a speed with the sign in bit 10.
    assert bus.set_operating_mode(1, "velocity") == []
    bus.torque(1, True)
    bus.write("Moving Speed", 1, -100)
    assert bus.read("Moving Speed", 1) == -100
    virtual.clock.advance(0.1)
    assert bus.read("Present Speed", 1) == -100
    bus.set_operating_mode(1, "Joint Mode")
    assert (bus.read("CW Angle Limit", 1), bus.read("CCW Angle Limit", 1)) == (0, 1023)
    with pytest.raises(BusError, match=r"^servo 1 \(AX-12A\) has no Drive Mode$"):
        bus.set_drive_mode(1, time_based=True, reverse=False)
    # No Sync Read, Bulk Read or Bulk Write on an AX-12A: the bus reads and writes one by one.
    bus.sync_write("Goal Position", {1: 600, 2: 400})  # Sync Write exists in Protocol 1.0
    settle(bus)
    assert bus.sync_read("Goal Position", [1, 2]) == {1: 600, 2: 400}
    bus.bulk_write({(1, "LED"): 1, (2, "Goal Position"): 450})
    assert bus.bulk_read([(1, "LED"), (2, "Goal Position")]) == {(1, "LED"): 1, (2, "Goal Position"): 450}
    assert bus.counters["sync_read_fallbacks"] == bus.counters["bulk_read_fallbacks"] == 1
    with pytest.raises(BusError, match="^Protocol 1.0 has no REBOOT instruction: power-cycle the servo$"):
        bus.reboot(1)


# ---- opening and closing -------------------------------------------------------------------


def test_close_is_idempotent_and_the_port_opens_again(serve):
    where = serve(virtual_bus((XL430, 1)))
    bus = DynamixelBus(where)
    assert bus.ping(1).model == XL430
    bus.close()
    bus.close()
    with pytest.raises(BusError, match=r"^the bus .* is closed$"):
        bus.read("LED", 1)
    with DynamixelBus(where) as again:
        assert again.ping(1).model == XL430
    assert again.closed


def test_a_bus_never_closed_warns(serve):
    where = serve(virtual_bus((XL430, 1)))
    bus = DynamixelBus(where)
    bus.ping(1)
    with pytest.warns(ResourceWarning, match=r"was never closed"):
        del bus
        gc.collect()
    with DynamixelBus(where) as again:  # and its port was released
        again.ping(1)
