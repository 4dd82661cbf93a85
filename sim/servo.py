"""One virtual Dynamixel servo: its control table, its motor, and the world around it.

Behaviour follows the ROBOTIS e-Manual (X series pages for Protocol 2.0 models, AX-12A and
XL-320 pages for theirs); the facts used are quoted next to the code that uses them.

Positions are kept in three frames:
- ``theta``: where the horn physically is, in ticks (what mechanical stops and a hand see);
- servo frame: theta as the motor counts it (Drive Mode bit 0 reverses the count, and the
  multi-turn count is reset on reboot, mode change and Clear);
- the control table: servo frame plus Homing Offset(20), as Present/Goal Position show it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from rigbridge.firmware_profiles import ControlItem, Profile
from rigbridge.sim.clock import SimClock
from rigbridge.sim.control_table import OK, ControlTable, Fault, ItemWrite
from rigbridge.sim.motion_profile import Move, ProfileType, plan_time_based, plan_velocity_based

# e-Manual, Drive Mode(10): bit 0 reverse, bit 2 time-based profile.
DRIVE_REVERSE, DRIVE_TIME_BASED = 0x01, 0x04
# Operating Mode(11) names, as the firmware profiles spell them.
POSITION_MODES = ("position", "extended_position", "current_based_position")
# Protocol 2.0 Clear instruction: "clear multi-turn" is option 0x01 followed by "DXL"" (0x44 0x58 0x4C 0x22).
CLEAR_MULTI_TURN = bytes([0x01, 0x44, 0x58, 0x4C, 0x22])
# Thermal model (not in the e-Manual; plausible for a small servo): time constant and the
# temperature rise above ambient at full load.
THERMAL_TAU_S, FULL_LOAD_RISE_C, AMBIENT_C = 300.0, 70.0, 25.0
# Moving Status bit 0 is set when "the positional deviation is smaller than a predefined value";
# the e-Manual gives no number: 2 ticks is the sim's own choice.
IN_POSITION_TICKS = 2
# What a write of an item means beyond storing it (``VirtualServo._effects``), as bit flags.
EEPROM_ITEM, TORQUE_ITEM, MODE_ITEM, GOAL_ITEM, GOAL_POSITION_ITEM, WATCHDOG_ITEM = 1, 2, 4, 8, 16, 32


def _effect_of(item: ControlItem) -> int:
    return ((EEPROM_ITEM if item.eeprom else 0) | (TORQUE_ITEM if item.name == "Torque Enable" else 0)
            | (MODE_ITEM if item.name in ("Operating Mode", "Control Mode") else 0)
            | (GOAL_ITEM if item.name.startswith("Goal") else 0)
            | (GOAL_POSITION_ITEM if item.name == "Goal Position" else 0)
            | (WATCHDOG_ITEM if item.name == "Bus Watchdog" else 0))


# State is brought up to date at most this often on a real clock: well below a tick of motion
# at full speed, and it spares a sync cycle's repeated reads a recomputation each.
MIN_STEP_S = 1e-4
SLOW_STEP_S = 5e-3


@dataclass
class Stops:
    """Mechanical stops of the joint the servo drives, in physical ticks (theta)."""

    low: float = -math.inf
    high: float = math.inf


class VirtualServo:
    """A servo on a virtual bus. The bus hands it decoded requests; tests touch its world."""

    def __init__(self, profile: Profile, servo_id: int, clock: SimClock, *, baud_bps: int | None = None,
                 position_ticks: float | None = None, stops: Stops | None = None,
                 external_load: float = 0.0):
        self.profile = profile
        self.clock = clock
        self.table = ControlTable(profile)
        self.table.put("ID", servo_id)
        if self.table.has("Firmware Version"):
            self.table.put("Firmware Version", profile.firmware_version)
        if baud_bps is not None:
            self.table.put("Baud Rate", profile.baud_code(baud_bps))
        self.resolution = profile.position.resolution
        self.stops = stops or Stops()
        self.external_load = external_load  # fraction of stall torque the joint pushes back with
        self.input_voltage_v = profile.physical.nominal_voltage_v
        self.temperature_c = AMBIENT_C
        self.theta = float(position_ticks if position_ticks is not None else profile.position.center_tick)
        self._turns = 0
        self._velocity = 0.0  # servo frame, ticks/s
        self._move: Move | None = None
        self._hold: float | None = None  # servo-frame position held when no move is planned
        self._stall_since: float | None = None  # when the horn was last driven into a stop
        self._registered: tuple[int, bytes] | None = None
        self._last_heard_s = clock.now_s()
        self._updated_s = clock.now_s()
        self._load = 0.0
        self._push = 0.0  # ticks the motor would go beyond a mechanical stop
        self._dirty = True  # a write since the last update: update even at the same instant
        self._slow_s = clock.now_s()  # when heat, overload and voltage were last stepped
        self._slow_due = True  # step them at the next update whatever the time
        self._mode_now: str | None = None  # cached operating mode, None = recompute
        self._speed_limit_now: float | None = None  # cached, like the mode
        self._homing = self.table.item("Homing Offset") if self.table.has("Homing Offset") else None
        self._hw_item = self.table.item("Hardware Error Status") if self.table.has("Hardware Error Status") else None
        self._velocity_item = next((self.table.item(n) for n in ("Present Velocity", "Present Speed")
                                    if self.table.has(n)), None)
        self._publishers = self._build_publishers()
        self._profile_items = ((self.table.item("Profile Velocity"), self.table.item("Profile Acceleration"))
                               if self.table.has("Profile Velocity") else None)
        self._drive_mode = self.table.item("Drive Mode") if self.table.has("Drive Mode") else None
        self._alarm_bits = 0  # Protocol 1.0 servos have no Hardware Error Status: alarms live here
        self._shut_down = False  # a shutdown error turned torque off; REBOOT clears it
        self._overloaded = False  # a test's overload (Faults.overload_at_s); REBOOT clears it
        self._v = self.table.decoded  # name -> value: the hot paths read it directly
        self._has = frozenset(item.name for item in profile.items)
        self._indirect_starts = frozenset(item.address for item in profile.items
                                          if item.name.startswith("Indirect Data"))
        self._publish_plans: dict[tuple[int, int | None], tuple] = {}  # (address, length) -> publishers
        # item address -> what writing it means (EEPROM_ITEM ...): one lookup per item written
        self._effects = {item.address: _effect_of(item) for item in profile.items}
        # (address, length) of a write that is exactly one writable item stored as a plain integer
        # (Goal Position, Torque Enable, ...) -> (item, signed): split without the general layout.
        self._whole_items = {(item.address, item.size): (item, item.encoding == "twos_complement")
                             for item in profile.items
                             if item.writable and item.encoding in ("unsigned", "twos_complement")
                             and item.address not in self._indirect_starts}
        self._reversed = self._drive_mode_reversed()
        self._rebase_turns()
        self._publish()

    # ---- identity ------------------------------------------------------------------------

    @property
    def id(self) -> int:
        return self._v["ID"]

    @property
    def baud_bps(self) -> int | None:
        """The rate it talks at (None: a Baud Rate value the model does not have: it is deaf)."""
        return self.profile.bps_of(self._v["Baud Rate"])

    def hears(self, baud_bps: int | None) -> bool:
        """Does a client at this rate reach it? UARTs tolerate about 3 % (the e-Manual's
        baud-rate tables list errors up to 2.1 %); None means a line without a rate (TCP)."""
        if baud_bps is None:
            return True
        mine = self.baud_bps
        return mine is not None and abs(mine - baud_bps) <= 0.03 * baud_bps

    @property
    def torque_on(self) -> bool:
        return self._v["Torque Enable"] == 1

    @property
    def hardware_error(self) -> int:
        return self._v[self._hw_item.name] if self._hw_item else self._alarm_bits

    @property
    def status_return_level(self) -> int:
        return self._v["Status Return Level"] if "Status Return Level" in self._has else 2

    @property
    def return_delay_s(self) -> float:
        return self._v["Return Delay Time"] * 2e-6 if "Return Delay Time" in self._has else 0.0

    # ---- what the bus asks ---------------------------------------------------------------

    def heard(self) -> None:
        """A packet for this servo arrived (the Bus Watchdog counts silence from here)."""
        self._watchdog()  # the silence that ends now may already have been too long
        self._last_heard_s = self.clock.now_s()

    def ping(self) -> tuple[int, int]:
        return self.profile.model_number, self.profile.firmware_version

    def read(self, address: int, length: int) -> bytes | Fault:
        self.update()
        indirect = self._indirect_targets(address, length) if address in self._indirect_starts else None
        if indirect is None:
            self._publish(address, length)
            return self.table.read_bytes(address, length)
        out = bytearray()
        for target in indirect:
            self._publish(target, 1)
            byte = self.table.read_bytes(target, 1)
            if isinstance(byte, Fault):
                return byte
            out += byte
        return bytes(out)

    def write(self, address: int, data: bytes) -> Fault:
        """All or nothing: a write with one refused item applies none of them.

        The e-Manual's Error field "indicates the processing result of Instruction Packet"; a
        Data Range Error is "Data to be written in the corresponding Address is outside the
        range of the minimum/maximum value" (Protocol 2.0, "Status Packet"). The page does not
        say "not applied in part" outright; X-series firmware does not execute such an
        instruction, and Protocol 1.0's Range Error is read the same way.
        """
        self.update()
        writes = self._checked_writes(address, data)
        if isinstance(writes, Fault):
            return writes
        for w in writes:
            self._apply(w)
        self._dirty = True
        return OK

    def _checked_writes(self, address: int, data: bytes) -> list[ItemWrite] | Fault:
        """The items a write would store, every one checked, or the first fault (nothing stored)."""
        indirect = self._indirect_targets(address, len(data)) if address in self._indirect_starts else None
        if indirect is not None:
            return self._indirect_writes(indirect, data)
        whole = self._whole_items.get((address, len(data)))
        if whole is not None:  # one item (a goal): what split_write would give, without its loop
            w = ItemWrite(whole[0], int.from_bytes(data, "little", signed=whole[1]))
            fault = self._check(w)
            return [w] if fault is OK else fault
        writes = self.table.split_write(address, data)
        if isinstance(writes, Fault):
            return writes
        for w in writes:
            fault = self._check(w)
            if fault is not OK:
                return fault
        return writes

    def reg_write(self, address: int, data: bytes) -> Fault:
        """Registered only if a WRITE of the same data would be accepted now; ACTION checks again
        (torque or a limit may have changed in between) and applies all or nothing."""
        self.update()
        writes = self._checked_writes(address, data)
        if isinstance(writes, Fault):
            return writes
        self._registered = (address, bytes(data))
        if self.table.has("Registered Instruction"):
            self.table.put("Registered Instruction", 1)
        elif self.table.has("Registered"):
            self.table.put("Registered", 1)
        return Fault.NONE

    def action(self) -> Fault:
        if self._registered is None:
            return Fault.INSTRUCTION  # e-Manual: ACTION without REG_WRITE
        address, data = self._registered
        self._registered = None
        for name in ("Registered Instruction", "Registered"):
            if self.table.has(name):
                self.table.put(name, 0)
        return self.write(address, data)

    def reboot(self) -> None:
        """EEPROM stays as written; RAM returns to its initial values; errors clear."""
        self.update()
        servo_id, eeprom = self.id, bytes(self.table.data[:self.profile.eeprom_end])
        self.table.reset(eeprom=False)
        self.table.restore(0, eeprom)
        self._mode_now, self._speed_limit_now, self._dirty, self._slow_due = None, None, True, True
        self._reversed = self._drive_mode_reversed()
        self.table.put("ID", servo_id)
        self._alarm_bits, self._shut_down, self._overloaded = 0, False, False
        self._move, self._hold, self._registered = None, None, None
        self._velocity, self._stall_since = 0.0, None
        self._rebase_turns()
        self._publish()

    def factory_reset(self, option: int) -> Fault:
        """0xFF resets everything, 0x01 all but ID, 0x02 all but ID and baud (Protocol 2.0)."""
        if option not in (0xFF, 0x01, 0x02):
            return Fault.DATA_RANGE
        servo_id, baud = self.id, self.table.get("Baud Rate")
        self.table.reset(eeprom=True)
        self._mode_now = self._speed_limit_now = None
        self._reversed = self._drive_mode_reversed()
        if option in (0x01, 0x02):
            self.table.put("ID", servo_id)
        if option == 0x02:
            self.table.put("Baud Rate", baud)
        if self.table.has("Firmware Version"):
            self.table.put("Firmware Version", self.profile.firmware_version)
        self.reboot()
        return Fault.NONE

    def clear(self, params: bytes) -> Fault:
        """Clear multi-turn: e-Manual, Protocol 2.0 Clear: "can only be applied when DYNAMIXEL is
        stopped ... if DYNAMIXEL is in motion ... Result Fail (0x01)". "In motion" is what
        Moving(122) reports ("indicates whether the servo is in motion or not"): |Present
        Velocity| above Moving Threshold(24), or a profile in progress."""
        if params != CLEAR_MULTI_TURN:
            return Fault.DATA_RANGE
        self.update()
        if self._in_motion():
            return Fault.RESULT_FAIL
        self._rebase_turns()
        self._publish()
        return Fault.NONE

    # ---- the world, for tests ------------------------------------------------------------

    def move_by_hand(self, theta_ticks: float) -> None:
        """A person turns the joint. Only possible with torque off, as on a real servo."""
        self.update()
        if self.torque_on:
            raise RuntimeError(f"servo {self.id}: torque is on; the joint cannot be moved by hand")
        self.theta = float(theta_ticks)
        self._publish()

    def overload(self) -> None:
        """A load the motor cannot carry (a test's fault): Overload Error at once, with what
        Shutdown says of it, as a stall past the overload time gives; REBOOT clears it."""
        self.update()
        self._overloaded = True
        self._dirty = self._slow_due = True
        self.update()

    def set_input_voltage(self, volts: float) -> None:
        self.update()
        self.input_voltage_v = volts
        self._dirty = self._slow_due = True
        self.update()

    # ---- writes: checks and effects ------------------------------------------------------

    def _check(self, w: ItemWrite) -> Fault:
        item = w.item
        effect = self._effects[item.address]
        if effect & EEPROM_ITEM:
            if self.torque_on and self.profile.protocol == 2:
                return Fault.ACCESS  # e-Manual: EEPROM is locked while Torque Enable is 1
            if "Lock" in self._has and self._v["Lock"]:
                return Fault.ACCESS  # AX-12A Lock(47): EEPROM locked until power is cycled
        if effect & TORQUE_ITEM and w.value and self._shut_down:
            return Fault.ACCESS  # e-Manual, Shutdown: only a REBOOT turns torque on again
        if effect & MODE_ITEM and w.value not in self.profile.operating_modes:
            return Fault.DATA_RANGE  # inside the item's range but not a mode this model has
        if effect & GOAL_ITEM and self._watchdog_tripped():
            return Fault.DATA_RANGE  # e-Manual, Bus Watchdog: Goal items refuse writes until cleared
        return self.table.range_fault(w, self._mode())

    def _apply(self, w: ItemWrite) -> None:
        effect = self._effects[w.item.address]
        was_mode = self._mode() if effect & MODE_ITEM else None
        self.table.put(w.item, w.value)
        if effect & EEPROM_ITEM:
            self._mode_now = self._speed_limit_now = None
            self._reversed = self._drive_mode_reversed()
        if effect & TORQUE_ITEM:
            self._hold = self._servo_position() if w.value else None
            self._move = None
            if w.value and self._mode() == "position":
                self._rebase_turns()
        elif effect & GOAL_POSITION_ITEM and self._mode() in POSITION_MODES:
            self._plan(w.value)
        elif effect & MODE_ITEM and self._mode() != was_mode:
            self._rebase_turns()
        elif effect & WATCHDOG_ITEM:
            self._last_heard_s = self.clock.now_s()

    def _indirect_writes(self, targets: list[int], data: bytes) -> list[ItemWrite] | Fault:
        """Indirect Data n writes the byte at Indirect Address n; runs of them write items.

        e-Manual, Indirect Address: the Indirect Data "inherits features and properties of the
        Data from the specific Address ... Size(Byte length), value range, and Access
        property". Every run is checked before any is stored: one WRITE, one result.
        """
        if any(self._indirect_targets(t, 1) is not None for t in targets):
            return Fault.ACCESS  # an Indirect Address pointing into Indirect Data: no loops
        runs: list[tuple[int, bytearray]] = []
        for target, byte in zip(targets, data):
            if runs and runs[-1][0] + len(runs[-1][1]) == target:
                runs[-1][1].append(byte)
            else:
                runs.append((target, bytearray([byte])))
        writes: list[ItemWrite] = []
        for address, chunk in runs:
            run = self._checked_writes(address, bytes(chunk))
            if isinstance(run, Fault):
                return run
            writes += run
        return writes

    def _indirect_targets(self, address: int, length: int) -> list[int] | None:
        """If [address, address+length) is Indirect Data, the addresses it stands for."""
        first = self.profile.item_at(address)
        if first is None or not first.name.startswith("Indirect Data"):
            return None
        targets = []
        for at in range(address, address + length):
            item = self.profile.item_at(at)
            if item is None or not item.name.startswith("Indirect Data"):
                return None
            number = item.name.split()[-1]
            targets.append(self.table.get(f"Indirect Address {number}"))
        return targets

    # ---- motion --------------------------------------------------------------------------

    def _mode(self) -> str:
        """The operating mode as the profile names it (AX-12A: wheel mode when both angle
        limits are 0). Cached: only EEPROM writes and resets change it."""
        if self._mode_now is None:
            self._mode_now = self.profile.mode_of(self.table.values)
        return self._mode_now

    def _ticks_per_s(self, item_name: str, value: int) -> float:
        """A velocity item's raw value in ticks per second (its scale is in rev/min)."""
        return value * self.table.item(item_name).scale * self.resolution / 60.0

    def _speed_limit(self) -> float:
        """Fastest the motor turns, ticks/s: its no-load speed (and Velocity Limit if any)."""
        if self._speed_limit_now is None:
            self._speed_limit_now = self._compute_speed_limit()
        return self._speed_limit_now

    def _compute_speed_limit(self) -> float:
        limit = self.profile.physical.no_load_speed_rpm * self.resolution / 60.0
        if self.table.has("Velocity Limit") and self.table.get("Velocity Limit") > 0:
            limit = min(limit, self._ticks_per_s("Velocity Limit", self.table.get("Velocity Limit")))
        return limit

    def _plan(self, goal_table: int) -> None:
        now = self.clock.now_s()
        start, goal = self._servo_position(), float(goal_table - self._offset())
        limit = self._speed_limit()
        if self._profile_items is not None:
            velocity_item, acceleration_item = self._profile_items
            pv, pa = self._v[velocity_item.name], self._v[acceleration_item.name]
            time_based = self._v["Drive Mode"] & DRIVE_TIME_BASED
            if time_based and pv:
                self._move = plan_time_based(now, start, goal, pv / 1000.0, pa / 1000.0, limit)
            elif time_based:  # a step: as fast as the motor goes
                self._move = plan_velocity_based(now, start, goal, limit, math.inf, kind=ProfileType.STEP)
            else:
                v = pv * velocity_item.scale * self.resolution / 60.0 if pv else math.inf
                a = pa * acceleration_item.scale * self.resolution / 3600.0 if pa else math.inf
                self._move = plan_velocity_based(now, start, goal, min(v, limit), a,
                                                 # "Profile not used (Step)": the motor still takes time
                                                 kind=ProfileType.STEP if not pv else None)
        else:  # AX-12A, XL-320: Moving Speed, 0 = as fast as the motor goes
            speed = self.table.get("Moving Speed") if self.table.has("Moving Speed") else 0
            v = self._ticks_per_s("Moving Speed", speed) if speed else limit
            self._move = plan_velocity_based(now, start, goal, min(v, limit), math.inf)
        self._hold = None

    def _free_running_speed(self) -> float:
        """Velocity, wheel, PWM and current modes, in ticks/s, never faster than the motor.

        Goal Velocity is a speed; AX/XL-320 wheel-mode Moving Speed (0.1 % of output per
        unit, bit 10 the direction), Goal PWM and Goal Current are shares of full output,
        which an unloaded motor turns into the same share of its no-load speed.
        """
        mode, t = self._mode(), self.table
        if mode == "velocity" and t.has("Goal Velocity"):
            speed = self._ticks_per_s("Goal Velocity", t.get("Goal Velocity"))
        else:
            if mode == "velocity":
                share = t.get("Moving Speed") / 1023 if t.has("Moving Speed") else 0.0
            elif mode == "current":
                share = t.get("Goal Current") / max(t.get("Current Limit"), 1)
            else:
                share = t.get("Goal PWM") / max(t.get("PWM Limit"), 1)
            speed = share * self.profile.physical.no_load_speed_rpm * self.resolution / 60.0
        limit = self._speed_limit()
        return max(-limit, min(limit, speed))

    def _servo_position(self) -> float:
        raw = self.theta if not self._reversed else (self.resolution - 1) - self.theta
        return raw - self._turns * self.resolution

    def _to_theta(self, servo_position: float) -> float:
        raw = servo_position + self._turns * self.resolution
        return raw if not self._reversed else (self.resolution - 1) - raw

    def _drive_mode_reversed(self) -> bool:
        """Drive Mode bit 0, kept in ``_reversed``: only EEPROM writes and resets change it, and a
        cycle asks for it a dozen times."""
        return self._drive_mode is not None and bool(self._v[self._drive_mode.name] & DRIVE_REVERSE)

    def _rebase_turns(self) -> None:
        """Reset the multi-turn count: Present Position back into one turn."""
        raw = self.theta if not self._reversed else (self.resolution - 1) - self.theta
        self._turns = math.floor(raw / self.resolution)
        # A planned move is in the old count; the horn holds where it is instead.
        self._move = None
        self._hold = self._servo_position() if self._v["Torque Enable"] else None

    # ---- time passing --------------------------------------------------------------------

    def update(self) -> None:
        """Bring the servo's state up to the clock's present.

        Position follows the planned move at every call; heat, overload, voltage and the Bus
        Watchdog change slowly and are stepped at most every SLOW_STEP_S.
        """
        now = self.clock.now_s()
        dt = now - self._updated_s
        if dt < MIN_STEP_S and not (dt >= 0 and self._dirty):
            return
        previous, self._updated_s, self._dirty = self._updated_s, now, False
        stalled, velocity = False, 0.0
        torque_on = self._v["Torque Enable"] == 1
        if torque_on and self._move is not None:
            target, velocity = self._move.at(now)
            # A new goal restarts the profile from the horn, at the stop: the motor still pushes.
            stalled = self._drive_to(target) or self._pressing(self._move.goal)
            if stalled and self._stall_since is None:
                self._stall_since = self._reached_stop_at(self._move, previous, now)
        elif torque_on and self._mode() in ("velocity", "pwm", "current") and not self._watchdog_tripped():
            velocity = self._free_running_speed()
            stalled = self._drive_to(self._servo_position() + velocity * dt)
        elif torque_on and self._hold is not None:
            stalled = self._drive_to(self._hold)
        self._velocity = 0.0 if stalled else velocity
        if not stalled:
            self._stall_since = None
        elif self._stall_since is None:
            self._stall_since = now
        self._load = math.copysign(1.0, self._push) if stalled else self.external_load
        slow_dt = now - self._slow_s
        if slow_dt >= SLOW_STEP_S or self._slow_due:
            self._slow_s, self._slow_due = now, False
            self._thermal(slow_dt)
            self._protections(slow_dt, stalled)
            self._watchdog()

    def _reached_stop_at(self, move: Move, start: float, end: float) -> float:
        """When, between two updates, the planned move first pushed past a stop (bisection):
        overload time counts from there, however coarsely time is stepped."""
        def beyond(t: float) -> bool:
            wanted = self._to_theta(move.at(t)[0])
            return wanted < self.stops.low - 0.5 or wanted > self.stops.high + 0.5

        if beyond(start):
            return start
        for _ in range(30):
            middle = (start + end) / 2
            start, end = (start, middle) if beyond(middle) else (middle, end)
        return end

    def _drive_to(self, servo_target: float) -> bool:
        """Move the horn towards a servo-frame target; True if a mechanical stop holds it."""
        wanted = self._to_theta(servo_target)
        held = min(max(wanted, self.stops.low), self.stops.high)
        self._push = wanted - held
        self.theta = held
        return abs(self._push) > 0.5

    def _pressing(self, servo_goal: float) -> bool:
        """Held at a stop with the goal beyond it: the position loop drives into the stop."""
        low, high, theta = self.stops.low, self.stops.high, self.theta
        at_low, at_high = theta <= low + 0.5, theta >= high - 0.5
        if not (at_low or at_high):
            return False  # away from both stops (nearly always): where the goal is does not matter
        wanted = self._to_theta(servo_goal)
        if at_low and wanted < low - 0.5:
            self._push = wanted - low
        elif at_high and wanted > high + 0.5:
            self._push = wanted - high
        else:
            return False
        return True

    def _thermal(self, dt: float) -> None:
        target = AMBIENT_C + FULL_LOAD_RISE_C * self._load**2
        self.temperature_c = target + (self.temperature_c - target) * math.exp(-dt / THERMAL_TAU_S)

    def _protections(self, dt: float, stalled: bool) -> None:
        """Overload, overheating and input voltage, each tripping where Shutdown says so."""
        bits = self.profile.hardware_error_bits
        found = 0
        stalled_for = self.clock.now_s() - self._stall_since if self._stall_since is not None else 0.0
        if self._overloaded or (stalled and stalled_for >= self.profile.physical.overload_time_s):
            found |= bits.get("Overload Error", bits.get("Overload", 0))
        limit = self._v["Temperature Limit"] if "Temperature Limit" in self._has else 1e9
        if self.temperature_c > limit:
            found |= bits.get("Overheating Error", bits.get("Overheating", 0))
        if "Min Voltage Limit" in self._has:
            low, high = self._v["Min Voltage Limit"] / 10, self._v["Max Voltage Limit"] / 10
            if not low <= self.input_voltage_v <= high:
                found |= bits.get("Input Voltage Error", bits.get("Input Voltage", 0))
        if not found:
            return
        shutdown_item = next((n for n in ("Shutdown", "Alarm Shutdown") if self.table.has(n)), None)
        mask = self.table.get(shutdown_item) if shutdown_item else self.profile.shutdown_default
        if self._hw_item:
            self.table.put(self._hw_item, self.table.get(self._hw_item) | found)
        else:
            self._alarm_bits |= found
        if found & mask:
            # e-Manual, Shutdown: Torque Enable is cleared and the output goes to 0; only a
            # REBOOT turns torque on again.
            self.table.put("Torque Enable", 0)
            self._move, self._hold, self._shut_down = None, None, True

    def _watchdog_tripped(self) -> bool:
        return "Bus Watchdog" in self._has and self._v["Bus Watchdog"] < 0

    def _watchdog(self) -> None:
        """e-Manual, Bus Watchdog(98): silence longer than value x 20 ms with torque on stops the
        motor and sets the value to -1."""
        if "Bus Watchdog" not in self._has or self._v["Torque Enable"] != 1:
            return
        period = self._v["Bus Watchdog"]
        deadline = self._last_heard_s + period * 0.020
        if period > 0 and self.clock.now_s() > deadline:
            self.table.put("Bus Watchdog", -1)
            if self._move is not None:  # it stopped where it was when the silence grew too long
                self._drive_to(self._move.at(deadline)[0])
            self._move, self._hold, self._velocity = None, self._servo_position(), 0.0
            self._dirty = True

    def _build_publishers(self) -> list[tuple[ControlItem, Callable[[], int]]]:
        """Each item that shows the servo's state, with how to compute its value now."""
        t = self.table
        candidates: dict[str, Callable[[], int]] = {
            "Present Position": self._present_position,
            "Present Velocity": self._present_velocity_counts,
            "Present Speed": self._present_velocity_counts,
            "Present Load": lambda: round(self._load * 1000),  # 0.1 % of full output
            "Present Temperature": lambda: round(self.temperature_c),
            "Present Input Voltage": lambda: round(self.input_voltage_v * 10),
            "Present Voltage": lambda: round(self.input_voltage_v * 10),
            "Moving": lambda: int(self._in_motion()),
            "Moving Status": self._moving_status,
            "Realtime Tick": lambda: int(self.clock.now_s() * 1000) % 32768,
        }
        if self.profile.physical.stall_current_a:
            candidates["Present Current"] = self._present_current_counts
        return [(t.item(name), compute) for name, compute in candidates.items() if t.has(name)]

    def _publish(self, address: int = 0, length: int | None = None) -> None:
        """Write the state items that [address, address + length) covers (all by default).

        Done when read, not on every update: a sync read of one item costs one item.
        """
        plan = self._publish_plans.get((address, length))
        if plan is None:
            end = len(self.table.data) if length is None else address + length
            plan = self._publish_plans[(address, length)] = tuple(
                (item, compute) for item, compute in self._publishers
                if item.address < end and item.address + item.size > address)
        put = self.table.put
        for item, compute in plan:
            put(item, compute())

    def refresh(self) -> None:
        """Bring the state up to now and show all of it in the table (for tests and tools)."""
        self.update()
        self._publish()

    def _offset(self) -> int:
        return self._v["Homing Offset"] if self._homing else 0

    def _present_position(self) -> int:
        """Continuous across turns (e-Manual, Present Position(132)); the count is reset only
        by REBOOT, Clear, a mode change and torque on in Position mode (``_rebase_turns``)."""
        return round(self._servo_position()) + self._offset()

    def _present_velocity_counts(self) -> int:
        item = self._velocity_item
        assert item is not None  # published only for a model that has the item
        if item.name == "Present Speed" and self._mode() == "velocity":
            # AX/XL-320 wheel mode: Present Speed is a share of output (0.1 % per unit), like Moving Speed
            no_load = self.profile.physical.no_load_speed_rpm * self.resolution / 60.0
            return round(self._velocity / no_load * 1023)
        return round(self._velocity / (item.scale * self.resolution / 60.0))

    def _present_current_counts(self) -> int:
        amps = self._load * self.profile.physical.stall_current_a
        return round(amps * 1000 / max(self.table.item("Present Current").scale, 1e-9))

    def _in_motion(self) -> bool:
        """e-Manual, Moving(122): 1 if |Present Velocity(128)| is greater than Moving
        Threshold(24), and "always ... '1' regardless of Present Velocity(128) while Profile is
        in progress with Goal Position(116) instruction"."""
        return self._profile_ongoing() or abs(self._velocity) > self._moving_threshold()

    def _profile_ongoing(self) -> bool:
        return self._move is not None and self.clock.now_s() < self._move.end_s

    def _moving_threshold(self) -> float:
        if self.table.has("Moving Threshold"):
            return self._ticks_per_s("Moving Threshold", self.table.get("Moving Threshold"))
        return 0.0

    def _moving_status(self) -> int:
        if self._move is None:
            return 0x01 if self.torque_on else 0
        status = self._move.kind << 4
        if self.clock.now_s() < self._move.end_s:
            status |= 0x02
        if abs(self._present_position() - self._offset() - self._move.goal) <= IN_POSITION_TICKS:
            status |= 0x01
        return status

    @property
    def velocity_ticks_per_s(self) -> float:
        return self._velocity

    @property
    def move(self) -> Move | None:
        return self._move

    def profile_type(self) -> ProfileType | None:
        return self._move.kind if self._move else None
