"""Fixtures for the servo bus and RX200 driver tests: the real dynamixel-sdk against the virtual servo chain.

Virtual time runs ``SPEED`` times faster than real time. Reply timeouts are sized for the SDK's default 16 ms
adapter latency (about 35 ms): the virtual chain answers in well under a millisecond, but on a busy shared
machine its thread can be kept waiting for tens of milliseconds.
"""

import pytest

from armlab.clock import ScaledClock
from armlab.hardware.arm import RX200
from armlab.hardware.sim.servos import rx200_chain

SPEED = 4.0
LATENCY_MS = 16.0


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
