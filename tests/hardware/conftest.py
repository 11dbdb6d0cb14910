"""Fixtures for the servo bus and RX200 driver tests: the real dynamixel-sdk against the virtual servo chain.

Virtual time runs ``SPEED`` times faster than real time. The pty has no USB latency, so the bus is told a
0.5 ms adapter latency (a U2D2 with the udev rule has 1 ms); reply timeouts are sized from it.
"""

import pytest

from armlab.clock import ScaledClock
from armlab.hardware.arm import RX200
from armlab.hardware.sim.servos import rx200_chain

SPEED = 4.0
LATENCY_MS = 0.5


@pytest.fixture
def clock():
    return ScaledClock(SPEED)


@pytest.fixture
def chain(clock):
    with rx200_chain(clock) as virtual_chain:
        yield virtual_chain


@pytest.fixture
def arm(chain, clock):
    driver = RX200(chain.port_name, clock, latency_ms=LATENCY_MS).start()
    yield driver
    driver.stop()


@pytest.fixture
def wait_for(clock):
    """``wait_for(predicate, timeout)``: poll every 10 ms virtual; the first truthy value, or None at timeout."""

    def poll(predicate, timeout: float, step: float = 0.01):
        deadline = clock.now() + timeout
        while clock.now() < deadline:
            value = predicate()
            if value:
                return value
            clock.sleep(step)
        return None

    return poll
