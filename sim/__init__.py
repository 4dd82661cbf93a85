"""rigbridge.sim: virtual Dynamixel servos and their bus, at the byte level.

Written from the ROBOTIS e-Manual, never from the bridge's own code (see ARCHITECTURE.md):
it imports nothing from rigbridge but the firmware-profile loader. One engine
(``VirtualBus``) behind three transports: in-process (``dxlsim://`` pyserial URLs), pty and
TCP. Quick start::

    from rigbridge.sim import load_rig, publish
    bus = load_rig("knee").build()
    url = publish(bus)          # open it with serial.serial_for_url(url)
"""

from rigbridge.sim.bus import Faults, Reply, VirtualBus
from rigbridge.sim.clock import ManualClock, RealClock, SimClock
from rigbridge.sim.control_table import Fault
from rigbridge.sim.rig import RigFileError, ServoSpec, VirtualRig, load_rig
from rigbridge.sim.servo import Stops, VirtualServo
from rigbridge.sim.transports.inprocess import publish
from rigbridge.sim.transports.pty import PtyServer
from rigbridge.sim.transports.tcp import TcpServer

__all__ = [
    "Fault", "Faults", "ManualClock", "PtyServer", "RealClock", "Reply", "RigFileError", "ServoSpec", "SimClock",
    "Stops", "TcpServer", "VirtualBus", "VirtualRig", "VirtualServo", "load_rig", "publish",
]
