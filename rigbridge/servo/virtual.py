"""A virtual rig as an open bus: its VirtualBus published in-process, a DynamixelBus on it.

What ``sim:`` specs and the pytest plugin's fixtures open. The bus talks to the virtual servos
through the real dynamixel-sdk and real bytes (a ``dxlsim://`` port), ``bus.virtual`` is the
VirtualBus (for tests: its faults and clock), and closing the bus unpublishes it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rigbridge.servo.bus import DEFAULT_BAUD
from rigbridge.servo.dynamixel import DynamixelBus

if TYPE_CHECKING:
    from rigbridge.sim import VirtualBus


def open_virtual(virtual: VirtualBus, *, display: str | None = None, baud: int | None = None,
                 protocol: float = 2.0, timeout_ms: float | None = None, retries: int = 2) -> DynamixelBus:
    """An open bus on ``virtual`` at ``baud`` (default: its first servo's rate); ``display`` is
    how messages name it (default: its ``dxlsim://`` URL)."""
    from rigbridge.sim import publish
    from rigbridge.sim.transports.inprocess import unpublish

    url = publish(virtual)
    try:
        bus = DynamixelBus(url, baud=_rate_of(virtual) if baud is None else baud, protocol=protocol,
                           timeout_ms=timeout_ms, retries=retries, display=display)
    except BaseException:
        unpublish(url)
        raise
    bus.virtual = virtual
    bus.on_close.append(lambda: unpublish(url))  # else every virtual bus would live as long as the process
    return bus


def _rate_of(virtual: VirtualBus) -> int:
    """The rate of the first servo, as a rig's servos all talk at one (a deaf one: the factory's)."""
    rate = virtual.servos[0].baud_bps if virtual.servos else None
    return DEFAULT_BAUD if rate is None else rate
