"""Fixtures for the servo bus and RX200 driver tests: the real dynamixel-sdk against the virtual servo chain,
in simulated time (the test's thread takes part in it), so no outcome depends on how busy the machine is.

Reply timeouts are sized for the SDK's default 16 ms adapter latency (about 35 ms of simulated time); the virtual
chain answers once request and reply have crossed the line (well under a millisecond).
"""

import pytest

from armlab.hardware.arm import RX200Driver
from armlab.hardware.sim.servos import rx200_chain
from armlab.sim_clock import SimClock

LATENCY_MS = 16.0


@pytest.fixture
def clock():
    clock = SimClock()
    yield clock
    clock.close()


@pytest.fixture
def chain(clock):
    with rx200_chain(clock) as virtual_chain:
        yield virtual_chain


@pytest.fixture
def arm(chain, clock):
    driver = RX200Driver(chain.port_name, clock, latency_ms=LATENCY_MS).start()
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
