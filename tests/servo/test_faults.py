"""What goes wrong on a real bus, made to go wrong on the virtual one, and what the user sees.

Each fault comes from the sim's injection (``virtual.faults_of(id)``) or its physics (a joint
driven into its stop, a sagging supply); each test pins the exact error type and message.
They run through every transport, like the contract suite.
"""

from __future__ import annotations

import logging
import math

import pytest
import serial

from rigbridge.errors import (
    BusError,
    CorruptReply,
    HardwareError,
    PortError,
    ServoAccessError,
    ServoRangeError,
    ServoTimeout,
)

from .rigs import REBOOT, instructions, settle


def test_dropped_replies_are_retried_and_counted(knee):
    knee.ping(2)
    knee.virtual.faults_of(2).drop_replies = 2
    assert knee.read("Present Position", 2) == 2048
    assert (knee.counters["timeouts"], knee.counters["retries"]) == (2, 2)
    knee.virtual.faults_of(2).drop_replies = 3
    with pytest.raises(ServoTimeout) as caught:
        knee.read("Present Position", 2)
    assert str(caught.value) == (f"servo 2 did not answer READ Present Position after 3 tries on {knee.spec} at "
                                 "57600 baud: check its power, cable, ID and baud rate")
    assert (caught.value.servo_id, caught.value.instruction) == (2, "READ Present Position")


def test_retries_are_configurable(connect):
    from .rigs import knee_rig

    bus = connect(knee_rig(), retries=0)
    bus.ping(1)
    bus.virtual.faults_of(1).drop_replies = 1
    with pytest.raises(ServoTimeout, match=r"^servo 1 did not answer READ LED on .* at 57600 baud: check"):
        bus.read("LED", 1)
    assert bus.counters["retries"] == 0


def test_corrupt_replies_are_retried_then_reported(knee):
    knee.ping(2)
    knee.virtual.faults_of(2).corrupt_replies = 1
    assert knee.read("Present Position", 2) == 2048
    assert knee.counters["corrupt"] == 1
    knee.virtual.faults_of(2).corrupt_replies = 3
    with pytest.raises(CorruptReply) as caught:
        knee.read("Present Position", 2)
    assert str(caught.value) == (f"servo 2 answered READ Present Position with a corrupt packet after 3 tries on "
                                 f"{knee.spec}: check the cable and that no other program drives the bus")
    assert knee.counters["corrupt"] == 4


def test_a_vanished_servo_is_named_in_sync_and_bulk_reads(knee):
    ids = [1, 2, 3]
    knee.scan(ids)
    knee.virtual.faults_of(2).vanished = True
    with pytest.raises(ServoTimeout) as caught:
        knee.sync_read("Present Position", ids)
    assert str(caught.value) == (f"SYNC READ Present Position failed: servo 2 does not answer on {knee.spec} "
                                 "(check its power, cable, ID and baud rate)")
    assert (caught.value.servo_id, caught.value.instruction) == (2, "SYNC READ Present Position")
    assert knee.fast_sync_read is None  # a missing servo says nothing about Fast Sync Read: probe again
    knee.virtual.faults_of(2).vanished = False
    assert knee.sync_read("Present Position", ids) == dict.fromkeys(ids, 2048)
    assert knee.fast_sync_read is True
    knee.virtual.faults_of(3).vanished = True
    with pytest.raises(ServoTimeout, match=r"^FAST SYNC READ Present Position failed: servo 3 does not answer on "):
        knee.sync_read("Present Position", ids)
    with pytest.raises(ServoTimeout, match=r"^BULK READ failed: servo 3 does not answer on ") as caught:
        knee.bulk_read([(1, "Present Position"), (3, "LED")])
    assert caught.value.servo_id == 3
    assert knee.counters["group_read_failures"] == 3


def test_a_lost_reboot_status_is_reported_not_retried(knee):
    knee.ping(1)
    knee.virtual.faults_of(1).drop_replies = 1
    with pytest.raises(ServoTimeout) as caught:
        knee.reboot(1)  # a retry could restart it twice
    assert str(caught.value) == (f"servo 1 did not answer REBOOT on {knee.spec} at 57600 baud: check its power, "
                                 "cable, ID and baud rate")
    settle(knee)
    assert instructions(knee.virtual).count(REBOOT) == 1 and knee.counters["retries"] == 0


def test_overload_shutdown_and_recovery(knee, caplog):
    """The knee's flexion servo driven into its stop at 3600 ticks: after overload_time_s (5 s)
    of stall the servo shuts down; the bus says why, torque off still works, nothing turns
    torque back on, and a REBOOT clears it."""
    clock = knee.virtual.clock
    knee.torque(1, True)
    knee.write("Goal Position", 1, 3900)  # past the stop
    with caplog.at_level(logging.WARNING, logger="rigbridge.servo"):
        for _ in range(13):
            clock.advance(0.5)
            knee.read("Present Position", 1)
    assert knee.alerts == {1: ["Overload Error"]}
    assert f"servo 1 on {knee.spec} reports Overload Error" in caplog.messages
    assert knee.read("Present Position", 1) == 3600
    assert knee.read("Torque Enable", 1) == 0  # the servo's shutdown, not the bus
    assert knee.hardware_error(1) == ["Overload Error"]
    with pytest.raises(HardwareError) as caught:
        knee.raise_for_hardware(1)
    assert str(caught.value) == "servo 1 reports Overload Error; torque is off until a REBOOT"
    assert (caught.value.servo_id, caught.value.status, caught.value.names) == (1, 0x20, ["Overload Error"])
    knee.torque(1, False)  # works while in alert
    with pytest.raises(ServoAccessError, match=r"^servo 1 refused WRITE Torque Enable: Access Error$"):
        knee.torque(1, True)  # only a REBOOT lets torque on again
    knee.alerts.clear()
    knee.sync_read("Present Position", [1, 2, 3])  # a group read sees the Alert bit too
    assert knee.alerts == {1: ["Overload Error"]}
    knee.reboot(1)
    assert knee.alerts == {} and knee.hardware_error(1) == []
    assert knee.read("Torque Enable", 1) == 0  # and stays off until asked for
    knee.torque(1, True)
    assert knee.read("Torque Enable", 1) == 1


def test_brown_out_is_reported_and_does_not_shut_down(knee):
    knee.torque(1, True)
    knee.virtual.servo(1).set_input_voltage(5.0)  # below Min Voltage Limit (6.0 V)
    assert knee.read("Present Input Voltage", 1, physical=True) == pytest.approx(5.0)
    assert knee.alerts == {1: ["Input Voltage Error"]}
    assert knee.hardware_error(1) == ["Input Voltage Error"]
    # Input Voltage Error is not in Shutdown's factory bits (0x34): the servo holds on.
    assert knee.read("Torque Enable", 1) == 1


def know_the_servos(bus) -> None:
    """Identify servos 1-3 before the port is broken. With ping's retries, not a scan's single
    ping: a scan that missed one reply under load made a later write ping first (and fail there)."""
    for servo_id in range(1, 4):
        bus.ping(servo_id)


def test_a_port_failure_is_a_port_error_and_the_port_is_not_left_busy(knee, monkeypatch):
    know_the_servos(knee)
    real_write = knee.port.writePort
    failures = [serial.SerialException("write failed: [Errno 5] Input/output error"), RuntimeError("a bug")]

    def flaky(packet):
        if failures:
            raise failures.pop(0)
        return real_write(packet)

    monkeypatch.setattr(knee.port, "writePort", flaky)
    with pytest.raises(PortError) as caught:
        knee.read("Present Position", 1)
    assert str(caught.value) == (f"{knee.spec}: the port failed during READ Present Position to servo 1: write "
                                 "failed: [Errno 5] Input/output error: is the adapter still plugged in?")
    assert knee.port.is_using is False  # the SDK left it set; the next call would get "port busy"
    with pytest.raises(RuntimeError, match="a bug"):
        knee.sync_read("Present Position", [1, 2, 3])
    assert knee.port.is_using is False
    assert knee.read("Present Position", 1) == 2048
    knee.sync_write("LED", {1: 1, 2: 1})
    settle(knee)
    assert knee.sync_read("LED", [1, 2]) == {1: 1, 2: 1}


def test_a_port_failure_in_a_sync_write_names_the_write(knee, monkeypatch):
    know_the_servos(knee)

    def broken(packet):
        raise serial.SerialException("write failed: [Errno 5] Input/output error")

    monkeypatch.setattr(knee.port, "writePort", broken)
    with pytest.raises(PortError, match=r": the port failed during SYNC WRITE Goal Position: write failed"):
        knee.sync_write("Goal Position", {1: 2048, 2: 2048})
    assert knee.port.is_using is False


@pytest.mark.parametrize("servo_id, says", [
    (254, "servo id 254 is the broadcast id: every servo on the bus would act on it; name one servo"),
    (253, "servo id 253 is not one a servo can have: Protocol 2.0 ids are 0 to 252"),
    (300, "servo id 300 is not one a servo can have: Protocol 2.0 ids are 0 to 252"),
    (-1, "servo id -1 is not one a servo can have: Protocol 2.0 ids are 0 to 252"),
])
def test_an_id_no_one_servo_has_is_refused_before_anything_is_sent(knee, servo_id, says):
    """A REBOOT to 254 would restart every servo on the bus (torque off on all of them): the
    bus refuses the id itself, for every call that addresses one servo."""
    for servo in knee.virtual.servos:
        servo.table.put("Torque Enable", 1)
    heard, sent = len(knee.virtual.log), knee.counters["sent"]
    calls = (lambda: knee.reboot(servo_id), lambda: knee.torque(servo_id, False), lambda: knee.ping(servo_id),
             lambda: knee.read("Present Position", servo_id), lambda: knee.write("LED", servo_id, 1))
    for call in calls:
        with pytest.raises(BusError) as caught:
            call()
        assert str(caught.value) == says and caught.value.servo_id == servo_id
    assert (len(knee.virtual.log), knee.counters["sent"]) == (heard, sent)
    assert all(servo.torque_on for servo in knee.virtual.servos)


@pytest.mark.parametrize("value, physical, says", [
    (1.5, False, "servo 1: LED = 1.5 is not a whole number of its raw unit (not sent)"),
    (math.nan, False, "servo 1: LED = nan is not a whole number of its raw unit (not sent)"),
    (math.inf, True, "servo 1: LED = inf is not a finite number (not sent)"),
])
def test_a_raw_value_with_a_fraction_or_none_at_all_is_refused_not_truncated(knee, value, physical, says):
    knee.ping(1)  # learn the profile first: what follows must send nothing
    heard = len(knee.virtual.log)
    with pytest.raises(ServoRangeError) as caught:
        knee.write("LED", 1, value, physical=physical)
    assert str(caught.value) == says
    assert len(knee.virtual.log) == heard
    knee.write("LED", 1, 1.0)  # a whole number given as a float is one
    assert knee.read("LED", 1) == 1


def test_group_writes_refuse_a_raw_value_with_a_fraction_as_a_single_write_does(knee):
    """Before: a sync or bulk write cut 1.5 to 1 (and Protocol 1.0's bulk fallback refused it)."""
    knee.scan([1, 2])
    heard = len(knee.virtual.log)
    with pytest.raises(ServoRangeError, match=r"^servo 2: LED = 1.5 is not a whole number of its raw unit"):
        knee.sync_write("LED", {1: 1, 2: 1.5})
    with pytest.raises(ServoRangeError, match=r"^servo 1: LED = nan is not a whole number of its raw unit"):
        knee.bulk_write({(1, "LED"): math.nan})
    assert len(knee.virtual.log) == heard  # nothing sent
    knee.sync_write("LED", {1: 1, 2: 1.0})
    settle(knee)
    assert (knee.read("LED", 1), knee.read("LED", 2)) == (1, 1)
