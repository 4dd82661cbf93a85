"""The command path, CPU time per cycle: the whole bridge next to raw dynamixel-sdk.

    python bench/command_path.py [--quick] [--seconds S]

For the bundled knee (3 servos, knee_flexion_cycle) and arm (6 servos, wrist_circumduction,
which runs into the Figure 8 Modifier), each with its bundled calibration, at 200 Hz:
- the bridge's cycle: the trajectory sampled at the tick's time, then ``rig.tick``: the guard
  (Couplings, Modifiers, pacing, path, ticks), ServoBus Sync Write of Goal Position, ServoBus
  (Fast) Sync Read of Present Position and the inverse calibration of what came back;
- the raw SDK's cycle: GroupSyncWrite (changeParam per servo, txPacket) of the very goals the
  bridge sent, then GroupSyncRead (the same Fast or plain Sync Read the rig sends) and getData
  per servo, of the same ids and addresses, with the SDK's own packet handler (the bridge's
  does the CRC and the stuffing check in fewer steps: rigbridge.servo.packet_handler).
Both run on a port that answers at once with replies recorded from the virtual rig (bench/common.py
Canned): no sim and no wire in the measurement, only the client's CPU (this thread's CPU time).
The rig is opened on the virtual rig as a user opens it (checks, set-up, Fast Sync Read probe);
the port is swapped afterwards. Medians of interleaved runs, warm-up excluded.

Target (issue 14): the bridge's cycle within 2.0x the raw SDK's (stretch 1.5x). Below the two,
where the bridge's cycle goes: each stage timed on its own in the same cycle.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
from common import Budget, Canned, budget, cpu_time, median_times, row, run_alone
from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler

from rigbridge import data, load_body, load_motion
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.motion import Trajectory
from rigbridge.rig import Rig
from rigbridge.servo.bus import open_bus

CASES = (("knee", "knee_flexion_cycle"), ("arm", "wrist_circumduction"))
RATE_HZ = 200.0
TARGET = 2.0
STAGES = ("trajectory sample", "guard.step", "sync write", "sync read", "inverse calibration")


class Case:
    """A bundled body opened as a rig on its virtual rig, then moved onto a canned port."""

    def __init__(self, name: str, motion_name: str):
        self.name = name
        body = load_body(data.path(name))
        calibration = load_calibration(data.path(f"{name}_calibration"), body)
        self.trajectory = Trajectory(load_motion(data.path(motion_name), body), body)
        self.bus = open_bus(f"sim:{name}")
        self.rig = Rig.open(body, calibration, self.bus, rate_hz=RATE_HZ)
        self.ids = self.rig.ids
        self.fast = bool(self.bus.fast_sync_read)
        self.goal, self.present = (self.bus.item(n, self.ids[0]) for n in ("Goal Position", "Present Position"))
        # One tick on the virtual rig, recorded: the replies the canned port gives from now on.
        virtual = self.bus.virtual
        virtual.record, virtual.log[:] = True, []
        self.tick(*self.sample(self.trajectory.start_s))
        self.replies = {e.request: b"".join(r.data for r in e.replies) for e in virtual.log}
        virtual.record = False
        self.sim_port, self.bus.port = self.bus.port, Canned(self.replies)
        period = 1.0 / RATE_HZ
        self.steps = round((self.trajectory.end_s - self.trajectory.start_s) / period)  # one pass
        self.times = itertools.cycle(self.trajectory.start_s + np.arange(self.steps) * period)
        self.spent: dict[str, list[float]] = {stage: [] for stage in STAGES}  # seconds, per staged cycle

    def sample(self, t_s: float):
        requests, by_param = self.trajectory.request_at(t_s)  # as the play loop samples it
        return requests, by_param, t_s

    def tick(self, requests, by_param, t_s):
        return self.rig.tick(requests, by_param, t_s)

    def bridge(self) -> None:
        """One cycle of the bridge, as the play loop runs it."""
        self.tick(*self.sample(next(self.times)))

    def staged(self) -> dict[int, int]:
        """One cycle as rig.tick runs it, each stage timed on its own into ``self.spent``;
        returns the goals sent (what the SDK side sends)."""
        rig, clock = self.rig, time.perf_counter
        t0 = clock()
        requests, by_param, t_s = self.sample(next(self.times))
        t1 = clock()
        command = rig.guard.step(requests, by_param, t_s)
        t2 = clock()
        self.bus.sync_write("Goal Position", command.goals)
        t3 = clock()
        ticks = rig._read_ticks()
        t4 = clock()
        rig._measure(ticks, command.values)
        t5 = clock()
        for into, took in zip(self.spent.values(), (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
            into.append(took)
        return command.goals

    def close(self) -> None:
        self.bus.port = self.sim_port
        self.rig.close()
        self.bus.close()


class RawSdk:
    """The same packets built and parsed by dynamixel-sdk alone, as shipped (its own packet
    handler, not the bus's: rigbridge.servo.packet_handler), on the same canned replies."""

    def __init__(self, case: Case, goals: list[dict[int, int]]):
        port = Canned(case.replies)
        self.ids, self.address, self.size = case.ids, case.present.address, case.present.size
        packets = PacketHandler(2.0)
        self.write = GroupSyncWrite(port, packets, case.goal.address, case.goal.size)
        self.read = GroupSyncRead(port, packets, self.address, self.size)
        for i in self.ids:
            self.write.addParam(i, [0] * case.goal.size)
            self.read.addParam(i)
        self.transfer = self.read.fastSyncRead if case.fast else self.read.txRxPacket
        self.goals = itertools.cycle([[g[i] for i in self.ids] for g in goals])

    def send(self) -> None:
        for i, goal in zip(self.ids, next(self.goals)):
            self.write.changeParam(i, list(goal.to_bytes(4, "little")))
        self.write.txPacket()

    def receive(self) -> None:
        if self.transfer() != COMM_SUCCESS:
            raise RuntimeError("the SDK's read of the canned replies failed")
        for i in self.ids:
            self.read.getData(i, self.address, self.size)

    def cycle(self) -> None:
        self.send()
        self.receive()


def measure(name: str, motion_name: str, spend: Budget) -> list[dict]:
    case = Case(name, motion_name)
    try:
        # A first pass over the motion warms up and gives the goals the SDK side sends.
        goals = [case.staged() for _ in range(1 if spend.smoke else case.steps)]
        sdk = RawSdk(case, goals)
        for values in case.spent.values():
            values.clear()
        # Whole cycles, and the same cycles stage by stage, side by side in one interleaved run.
        ours, theirs, _, sdk_send, sdk_receive = median_times(
            [case.bridge, sdk.cycle, case.staged, sdk.send, sdk.receive], spend, clock=cpu_time)
        stages = {stage: float(np.mean(values)) for stage, values in case.spent.items()}
    finally:
        case.close()
    us = 1e6
    read = "Fast Sync Read" if case.fast else "Sync Read"
    met = ours <= TARGET * theirs
    note = ""
    if not met:
        parts = ", ".join(f"{k} {v * us:.0f}" for k, v in stages.items())
        bus = (stages["sync write"] + stages["sync read"]) * us
        note = (f"the bus alone is {bus:.0f} us against the SDK's {theirs * us:.0f}; on top of it the guard "
                f"({stages['guard.step'] * us:.0f} us: generated straight-line code for resolving, pacing, the "
                f"path and the ticks, the general stages where it intervenes) and the inverse calibration "
                f"({stages['inverse calibration'] * us:.0f} us: the measured posture, generated per rig) leave "
                f"the SDK's cycle behind; stages in us: {parts} (docs/benchmarks.md: the floor)")
    label = f"command path, {name} ({len(case.ids)} servos)"
    rows = [row(f"{label}: bridge cycle", ours * us, "us", peer=f"dynamixel-sdk sync write + {read}",
                peer_value=theirs * us, target=f"<= {TARGET:g}x peer", met=met, note=note)]
    peers = {"sync write": ("SDK GroupSyncWrite", sdk_send), "sync read": (f"SDK {read} + getData", sdk_receive)}
    for stage, took in stages.items():
        peer, peer_value = peers.get(stage, (None, None))
        rows.append(row(f"{label}: {stage}", took * us, "us", peer=peer,
                        peer_value=None if peer_value is None else peer_value * us))
    return rows


def rows(quick: bool = False, *, smoke: bool = False, seconds: float | None = None) -> list[dict]:
    spend = budget(quick, smoke, seconds)
    return [r for name, motion in CASES for r in measure(name, motion, spend)]


def main() -> None:
    run_alone(__doc__, rows, seconds=True)


if __name__ == "__main__":
    main()
