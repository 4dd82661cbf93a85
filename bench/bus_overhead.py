"""CPU cost of rigbridge's sync write + sync read per cycle, next to raw dynamixel-sdk.

    python bench/bus_overhead.py [--quick] [--seconds S]

Both run the same cycle (Goal Position to every servo, Present Position from every servo)
on a port that answers instantly with recorded replies, so only client CPU is measured (this
thread's CPU time): what rigbridge costs next to the SDK's GroupSyncWrite + GroupSyncRead. Two
peers: the SDK as shipped (the target's peer: what a user of the raw SDK pays), and the same SDK
calls over the bus's packet handler (rigbridge.servo.packet_handler: the SDK's, with a cheaper
CRC and stuffing check), which leaves the bus's own layers as the difference. The
sides take turns run by run; medians, warm-up excluded. The cycle runs in a tight loop here;
bench/command_path.py measures the same calls inside the whole command path. Target (issue 4):
rigbridge adds no more than 25 % to the SDK's own cost.
"""

from __future__ import annotations

from common import Canned, budget, cpu_time, median_times, row, run_alone
from dynamixel_sdk import COMM_SUCCESS, GroupSyncRead, GroupSyncWrite, PacketHandler

from rigbridge.firmware_profiles import load_profile
from rigbridge.servo.dynamixel import DynamixelBus
from rigbridge.servo.packet_handler import packet_handler
from rigbridge.servo.ports import UrlPortHandler
from rigbridge.sim import VirtualBus, VirtualServo, publish

GOAL_POSITION, PRESENT_POSITION = 116, 132
ADDED = 0.25  # target: rigbridge adds at most 25 %


def recorded_replies(count: int) -> tuple[dict[bytes, bytes], str]:
    """Run one cycle on a recording virtual bus; return its request -> reply bytes."""
    virtual = VirtualBus(record=True)
    for i in range(1, count + 1):
        virtual.add(VirtualServo(load_profile("XL430-W250-T"), i, virtual.clock, baud_bps=1_000_000))
    url = publish(virtual)
    port = UrlPortHandler(url)
    port.setBaudRate(1_000_000)
    sdk_cycle(port, count)()
    return {e.request: b"".join(r.data for r in e.replies) for e in virtual.log}, url


def sdk_cycle(port, count: int, packets=None):
    """The cycle through the SDK's group classes; ``packets``: the SDK's own handler by default."""
    packets = PacketHandler(2.0) if packets is None else packets
    write = GroupSyncWrite(port, packets, GOAL_POSITION, 4)
    for i in range(1, count + 1):
        write.addParam(i, list((2048).to_bytes(4, "little")))
    read = GroupSyncRead(port, packets, PRESENT_POSITION, 4)
    for i in range(1, count + 1):
        read.addParam(i)

    def cycle() -> None:
        write.txPacket()
        assert read.txRxPacket() == COMM_SUCCESS
        for i in range(1, count + 1):
            read.getData(i, PRESENT_POSITION, 4)

    return cycle


def rigbridge_cycle(url: str, replies: dict[bytes, bytes], count: int):
    bus = DynamixelBus(url, baud=1_000_000)
    for i in range(1, count + 1):
        bus.ping(i)  # learn the models, as a rig does once when it opens
    bus.port = Canned(replies)  # from here on, the same instant port as the SDK gets
    goals = {i: 2048 for i in range(1, count + 1)}
    ids = list(goals)

    def cycle() -> None:
        bus.sync_write("Goal Position", goals)
        bus.sync_read("Present Position", ids)

    return cycle


def rows(quick: bool = False, *, smoke: bool = False, seconds: float | None = None) -> list[dict]:
    spend = budget(quick, smoke, seconds)
    out = []
    for count in (3, 12):
        replies, url = recorded_replies(count)
        ours, sdk, sdk_ours = median_times([rigbridge_cycle(url, replies, count), sdk_cycle(Canned(replies), count),
                                            sdk_cycle(Canned(replies), count, packet_handler(2.0))],
                                           spend, clock=cpu_time)
        met = ours <= (1 + ADDED) * sdk
        note = "" if met else f"rigbridge adds {(ours - sdk) / sdk:.0%} to the SDK's cycle"
        label = f"ServoBus sync write + sync read, {count} servos"
        out.append(row(label, ours * 1e6, "us", peer="dynamixel-sdk GroupSyncWrite + GroupSyncRead",
                       peer_value=sdk * 1e6, target=f"<= {1 + ADDED:g}x peer", met=met, note=note))
        out.append(row(f"{label}: the bus's own layers", ours * 1e6, "us",
                       peer="the same over rigbridge's packet handler", peer_value=sdk_ours * 1e6,
                       note=f"{(ours - sdk_ours) * 1e6:.1f} us a cycle over the SDK's calls with the same packet "
                            f"handler (the lock, the counters, the plans, the status error bytes)"))
    return out


def main() -> None:
    run_alone(__doc__, rows, seconds=True)


if __name__ == "__main__":
    main()
