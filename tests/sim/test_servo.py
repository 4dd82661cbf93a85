"""A virtual X-series servo as a client sees it through dynamixel-sdk: its control table rules.

Addresses are the XL430-W250-T's (shared/reference/dynamixel/XL430-W250-T_1060.csv).
"""

from __future__ import annotations

import pytest
from dynamixel_sdk import COMM_RX_TIMEOUT, COMM_SUCCESS

from rigbridge.firmware_profiles import all_profiles
from tests.sim.client import bus_of, connect

ID, DRIVE_MODE, OPERATING_MODE, HOMING_OFFSET, RETURN_DELAY = 7, 10, 11, 20, 9
MAX_POSITION_LIMIT, SHUTDOWN, TORQUE, LED, STATUS_RETURN = 48, 63, 64, 65, 68
REGISTERED, HW_ERROR, BUS_WATCHDOG, GOAL_VELOCITY, GOAL_POSITION = 69, 70, 98, 104, 116
PRESENT_POSITION, MODEL_NUMBER, MODEL_INFORMATION = 132, 0, 2
ERR_RESULT_FAIL, ERR_DATA_RANGE, ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = 1, 4, 5, 6, 7


@pytest.fixture
def xl430():
    client = connect(bus_of(("XL430-W250-T", 1)))
    yield client
    client.close()


@pytest.mark.parametrize("profile", [p for p in all_profiles() if p.protocol == 2], ids=lambda p: p.name)
def test_ping_and_model_number_of_every_protocol2_model(profile):
    client = connect(bus_of((profile.name, 5), baud=profile.baud_rates[1]))
    model, result, error = client.p2.ping(client.port, 5)
    assert (model, result, error) == (profile.model_number, COMM_SUCCESS, 0)
    number, result, _ = client.p2.read2ByteTxRx(client.port, 5, MODEL_NUMBER)
    assert (number, result) == (profile.model_number, COMM_SUCCESS)


def test_reads_and_writes_of_1_2_and_4_byte_items(xl430):
    p, port = xl430.p2, xl430.port
    assert p.write1ByteTxRx(port, 1, LED, 1) == (COMM_SUCCESS, 0)
    assert p.read1ByteTxRx(port, 1, LED) == (1, COMM_SUCCESS, 0)
    assert p.write2ByteTxRx(port, 1, 84, 900) == (COMM_SUCCESS, 0)  # Position P Gain
    assert p.read2ByteTxRx(port, 1, 84) == (900, COMM_SUCCESS, 0)
    assert p.write4ByteTxRx(port, 1, 112, 123) == (COMM_SUCCESS, 0)  # Profile Velocity
    assert p.read4ByteTxRx(port, 1, 112) == (123, COMM_SUCCESS, 0)
    data, result, _ = p.readTxRx(port, 1, 112, 8)  # several items at once
    assert result == COMM_SUCCESS and data[:4] == [123, 0, 0, 0]


def test_signed_values_are_twos_complement_on_the_wire(xl430):
    p, port = xl430.p2, xl430.port
    p.write4ByteTxRx(port, 1, HOMING_OFFSET, (-100) & 0xFFFFFFFF)
    raw, result, _ = p.read4ByteTxRx(port, 1, HOMING_OFFSET)
    assert result == COMM_SUCCESS and raw == 0xFFFFFF9C
    position, _, _ = p.read4ByteTxRx(port, 1, PRESENT_POSITION)
    assert position == 2048 - 100  # Present Position = actual + Homing Offset


def test_eeprom_is_locked_while_torque_is_on(xl430):
    p, port = xl430.p2, xl430.port
    assert p.write1ByteTxRx(port, 1, RETURN_DELAY, 0) == (COMM_SUCCESS, 0)
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    assert p.write1ByteTxRx(port, 1, RETURN_DELAY, 10) == (COMM_SUCCESS, ERR_ACCESS)
    assert p.read1ByteTxRx(port, 1, RETURN_DELAY)[0] == 0  # nothing was stored
    p.write1ByteTxRx(port, 1, TORQUE, 0)
    assert p.write1ByteTxRx(port, 1, RETURN_DELAY, 10) == (COMM_SUCCESS, 0)


def test_read_only_range_limit_and_length_errors(xl430):
    p, port = xl430.p2, xl430.port
    assert p.write4ByteTxRx(port, 1, PRESENT_POSITION, 5)[1] == ERR_ACCESS
    assert p.write2ByteTxRx(port, 1, MODEL_NUMBER, 5)[1] == ERR_ACCESS
    assert p.write1ByteTxRx(port, 1, RETURN_DELAY, 255)[1] == ERR_DATA_RANGE  # 0 ~ 254
    assert p.write2ByteTxRx(port, 1, GOAL_POSITION, 100)[1] == ERR_DATA_LENGTH  # half an item
    p.write4ByteTxRx(port, 1, MAX_POSITION_LIMIT, 3000)
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    assert p.write4ByteTxRx(port, 1, GOAL_POSITION, 3500)[1] == ERR_DATA_LIMIT
    assert p.write4ByteTxRx(port, 1, GOAL_POSITION, 2900)[1] == 0


def test_a_missing_id_times_out(xl430):
    _, result, _ = xl430.p2.read4ByteTxRx(xl430.port, 9, PRESENT_POSITION)
    assert result == COMM_RX_TIMEOUT


def test_status_return_level_silences_writes_then_reads(xl430):
    p, port = xl430.p2, xl430.port
    p.write1ByteTxRx(port, 1, STATUS_RETURN, 1)
    assert p.write1ByteTxRx(port, 1, LED, 1)[0] == COMM_RX_TIMEOUT  # no status for a write
    assert p.read1ByteTxRx(port, 1, LED) == (1, COMM_SUCCESS, 0)  # the write happened
    p.write1ByteTxOnly(port, 1, STATUS_RETURN, 0)
    assert p.read1ByteTxRx(port, 1, LED)[1] == COMM_RX_TIMEOUT
    assert p.ping(port, 1)[1] == COMM_SUCCESS  # ping always answers


def test_reboot_keeps_eeprom_and_resets_ram(xl430):
    p, port = xl430.p2, xl430.port
    p.write1ByteTxRx(port, 1, RETURN_DELAY, 3)
    p.write1ByteTxRx(port, 1, LED, 1)
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    assert p.reboot(port, 1) == (COMM_SUCCESS, 0)
    assert p.read1ByteTxRx(port, 1, RETURN_DELAY)[0] == 3
    assert p.read1ByteTxRx(port, 1, LED)[0] == 0
    assert p.read1ByteTxRx(port, 1, TORQUE)[0] == 0


@pytest.mark.parametrize(("option", "id_after", "baud_code_after"), [(0xFF, 1, 1), (0x01, 7, 1), (0x02, 7, 3)])
def test_factory_reset_options(option, id_after, baud_code_after):
    client = connect(bus_of(("XM430-W350", 1)))
    p, port = client.p2, client.port
    p.write1ByteTxRx(port, 1, RETURN_DELAY, 0)
    p.write1ByteTxRx(port, 1, ID, 7)
    p.write1ByteTxRx(port, 7, 8, 3)  # Baud Rate 1 Mbps: the servo now talks at 1000000
    client.port.setBaudRate(1_000_000)
    assert p.factoryReset(port, 7, option) == (COMM_SUCCESS, 0)
    client.port.setBaudRate(client.servo(id_after).baud_bps)
    assert client.servo(id_after).table.get("Baud Rate") == baud_code_after
    assert p.read1ByteTxRx(port, id_after, RETURN_DELAY)[0] == 250  # back to its initial value


def test_clear_multi_turn_only_when_stopped():
    client = connect(bus_of(("XL430-W250-T", 1)))
    p, port, clock = client.p2, client.port, client.clock
    p.write1ByteTxRx(port, 1, OPERATING_MODE, 4)  # extended position
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    p.write4ByteTxRx(port, 1, GOAL_POSITION, 2048 + 3 * 4096)
    clock.advance(0.1)
    assert p.clearMultiTurn(port, 1) == (COMM_SUCCESS, ERR_RESULT_FAIL)  # still moving
    clock.advance(10)
    position = p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0]
    assert position == 2048 + 3 * 4096
    assert p.clearMultiTurn(port, 1) == (COMM_SUCCESS, 0)
    assert p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0] == 2048


def test_reg_write_waits_for_action(xl430):
    p, port = xl430.p2, xl430.port
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    assert p.regWriteTxRx(port, 1, LED, 1, [1]) == (COMM_SUCCESS, 0)
    assert p.read1ByteTxRx(port, 1, REGISTERED)[0] == 1
    assert p.read1ByteTxRx(port, 1, LED)[0] == 0
    p.action(port, 1)
    assert p.read1ByteTxRx(port, 1, LED)[0] == 1
    assert p.read1ByteTxRx(port, 1, REGISTERED)[0] == 0


def test_bus_watchdog_stops_a_servo_whose_controller_went_quiet(xl430):
    p, port, clock = xl430.p2, xl430.port, xl430.clock
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    p.write1ByteTxRx(port, 1, BUS_WATCHDOG, 5)  # 5 x 20 ms
    p.write4ByteTxRx(port, 1, 112, 50)  # slow Profile Velocity
    p.write4ByteTxRx(port, 1, GOAL_POSITION, 3500)
    clock.advance(0.15)  # silence longer than 100 ms
    assert p.read1ByteTxRx(port, 1, BUS_WATCHDOG)[0] == 0xFF  # -1
    stopped_at = p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0]
    assert 2048 < stopped_at < 3500
    assert p.write4ByteTxRx(port, 1, GOAL_POSITION, 3000)[1] == ERR_DATA_RANGE
    clock.advance(1.0)
    assert p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0] == stopped_at
    assert p.write1ByteTxRx(port, 1, BUS_WATCHDOG, 0) == (COMM_SUCCESS, 0)
    assert p.write4ByteTxRx(port, 1, GOAL_POSITION, 3000) == (COMM_SUCCESS, 0)


def test_torque_off_lets_a_hand_move_the_joint(xl430):
    p, port = xl430.p2, xl430.port
    xl430.servo(1).move_by_hand(1000)
    assert p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0] == 1000
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    with pytest.raises(RuntimeError, match="torque is on"):
        xl430.servo(1).move_by_hand(1500)


def test_reverse_drive_mode_counts_the_other_way(xl430):
    p, port = xl430.p2, xl430.port
    p.write1ByteTxRx(port, 1, DRIVE_MODE, 1)
    xl430.servo(1).move_by_hand(1000)
    reversed_reading = p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0]
    xl430.servo(1).move_by_hand(1100)
    assert p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0] == reversed_reading - 100


def test_the_count_follows_each_drive_mode_write_and_a_factory_reset(xl430):
    """The servo keeps its direction between writes (a cycle asks for it a dozen times): each
    change of Drive Mode bit 0, and a factory reset to forward, turns the count at once."""
    p, port, servo = xl430.p2, xl430.port, xl430.servo(1)

    def counts_up() -> bool:
        servo.move_by_hand(1000)
        before = p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0]
        servo.move_by_hand(1100)
        return p.read4ByteTxRx(port, 1, PRESENT_POSITION)[0] - before == 100

    assert counts_up()
    for drive_mode, up in ((1, False), (0, True), (1, False)):
        assert p.write1ByteTxRx(port, 1, DRIVE_MODE, drive_mode)[1] == 0
        assert counts_up() is up
    p.factoryReset(port, 1, 0x02)  # Drive Mode back to 0, ID and baud kept
    assert counts_up()
    # REG_WRITE then ACTION changes it too (Indirect Data cannot: an Indirect Address is 64 or more,
    # past the EEPROM; e-Manual, XL430 Indirect Address)
    assert p.regWriteTxRx(port, 1, DRIVE_MODE, 1, [1]) == (0, 0)
    assert counts_up()  # registered, not yet applied
    assert p.action(port, 1) == 0  # COMM_SUCCESS
    assert not counts_up()
    assert p.write2ByteTxRx(port, 1, 168, DRIVE_MODE)[1] == ERR_DATA_RANGE  # Indirect Address 1 -> 10


def test_velocity_mode_turns_at_goal_velocity(xl430):
    p, port, clock = xl430.p2, xl430.port, xl430.clock
    p.write1ByteTxRx(port, 1, OPERATING_MODE, 1)
    p.write1ByteTxRx(port, 1, TORQUE, 1)
    p.write4ByteTxRx(port, 1, GOAL_VELOCITY, 100)
    clock.advance(0.2)
    p.read4ByteTxRx(port, 1, PRESENT_POSITION)
    clock.advance(0.2)
    velocity = p.read4ByteTxRx(port, 1, 128)[0]  # Present Velocity, 0.229 rev/min
    assert velocity == pytest.approx(100, abs=1)
    assert p.write4ByteTxRx(port, 1, GOAL_VELOCITY, 300)[1] == ERR_DATA_LIMIT  # beyond Velocity Limit 265


def test_model_information_is_read_only_and_model_number_survives_everything(xl430):
    p, port = xl430.p2, xl430.port
    assert p.write4ByteTxRx(port, 1, MODEL_INFORMATION, 1)[1] == ERR_ACCESS
    p.factoryReset(port, 1, 0xFF)
    assert p.read2ByteTxRx(port, 1, MODEL_NUMBER)[0] == 1060
