"""Simulated time: it moves only while every participant waits, one participant runs at a time, and the same
program gives the same sequence of events however busy the machine is."""

import os
import pty
import subprocess
import sys
import threading
import time
import tty

import pytest

from armlab.sim_clock import SimClock


def _run_scenario() -> list[tuple]:
    """Three participants that sleep, notify, lock and talk over a pty; the events they record, in order."""
    clock = SimClock()
    log = []
    condition = clock.condition()
    lock = clock.lock()
    master, slave = pty.openpty()
    tty.setraw(slave)
    clock.link_pty(master, slave)
    reader = os.open(os.ttyname(slave), os.O_RDWR | os.O_NOCTTY)
    box = []

    def producer():
        for i in range(5):
            clock.sleep(0.3)
            with condition:
                box.append(i)
                condition.notify()
            log.append(("put", i, round(clock.now(), 6)))

    def consumer():
        for _ in range(5):
            with condition:
                while not box:
                    condition.wait()
                item = box.pop(0)
            with lock:
                log.append(("got", item, round(clock.now(), 6)))
                clock.sleep(0.05)

    def echo():
        while True:
            ready = clock.wait_readable([master], timeout=2.0)
            if not ready:
                log.append(("echo idle", round(clock.now(), 6)))
                return
            data = os.read(master, 64)
            clock.received(master, len(data))
            clock.sleep(0.001)
            os.write(master, data.upper())
            clock.sent(master, len(data))

    threads = [clock.thread(f, f.__name__).start() for f in (producer, consumer, echo)]
    for word in (b"ping", b"pong"):
        clock.sleep(0.2)
        os.write(reader, word)
        clock.sent(reader, len(word))
        while not clock.wait_readable([reader], timeout=1.0):
            pass
        data = os.read(reader, 64)
        clock.received(reader, len(data))
        log.append(("reply", data, round(clock.now(), 6)))
    for thread in threads:
        assert thread.join(timeout=10.0)
    clock.close()
    for fd in (reader, master, slave):
        os.close(fd)
    return log


def test_time_moves_only_when_everyone_waits_and_events_come_in_order():
    log = _run_scenario()
    assert log[:4] == [("reply", b"PING", 0.201), ("put", 0, 0.3), ("got", 0, 0.3), ("reply", b"PONG", 0.402)]
    assert ("got", 4, 1.5) in log and log[-1] == ("echo idle", 2.402)


def test_the_same_program_gives_the_same_events_on_a_busy_machine():
    quiet = _run_scenario()
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(3)]
    try:
        busy = _run_scenario()
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert busy == quiet


def test_unpaced_time_runs_ahead_of_the_wall_and_paced_time_keeps_to_it():
    clock = SimClock()
    began = time.monotonic()
    clock.sleep(3600.0)
    assert clock.now() == 3600.0 and time.monotonic() - began < 5.0
    clock.close()
    paced = SimClock(pace=20.0)
    began = time.monotonic()
    paced.sleep(2.0)
    assert time.monotonic() - began >= 0.09
    paced.close()


def test_timeouts_are_simulated_time():
    clock = SimClock()
    event = clock.event()
    began = clock.now()
    assert not event.wait(timeout=5.0)
    assert clock.now() - began == pytest.approx(5.0)
    condition = clock.condition()
    with condition:
        assert not condition.wait(timeout=0.5)
    read_end, write_end = os.pipe()
    assert clock.wait_readable([read_end], timeout=0.25) == []
    assert clock.now() - began == pytest.approx(5.75)
    os.close(read_end)
    os.close(write_end)
    clock.close()


def test_a_thread_outside_the_simulation_can_wake_and_wait_for_participants():
    """The GUI's thread is no participant: it sets an event a participant waits for, and waits for a job."""
    clock = SimClock()
    started = clock.event()
    executor = clock.executor(1, "job")
    seen = []

    def outsider():
        clock.sleep(0.0)
        started.set()
        seen.append(executor.submit(lambda: clock.now() >= 0.0).result(timeout=10.0))

    thread = threading.Thread(target=outsider)
    thread.start()
    assert started.wait(timeout=1e6)
    while thread.is_alive():  # a participant waits through the clock, never on a plain join
        clock.sleep(0.01)
    assert seen == [True]
    executor.shutdown()
    clock.close()


def test_a_lock_held_across_a_sleep_does_not_stall_the_others():
    clock = SimClock()
    lock = clock.lock()
    order = []

    def holder():
        with lock:
            clock.sleep(1.0)
            order.append(("holder done", clock.now()))

    def waiter():
        clock.sleep(0.1)
        with lock:
            order.append(("waiter in", clock.now()))

    threads = [clock.thread(holder, "holder").start(), clock.thread(waiter, "waiter").start()]
    for thread in threads:
        assert thread.join(timeout=5.0)
    assert order == [("holder done", 1.0), ("waiter in", 1.0)]
    clock.close()
