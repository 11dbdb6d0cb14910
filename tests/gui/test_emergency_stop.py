"""The window's e-stop never waits for the bus: it returns while nothing can be sent yet, and the status line
follows the servos' confirmations as the arm's own threads get them (simulated workcell)."""

import threading

from gui_helpers import press, torques, wait_status


def test_estop_returns_without_waiting_for_the_bus_and_the_status_follows(qtbot, window):
    station = window.station
    clock, bus, elbow = station.clock, station.arm.bus, station.workcell.chain.servo(4)
    held, release = threading.Event(), clock.event()

    def hold_the_bus():
        with bus.urgent():
            held.set()
            release.wait(20.0)

    elbow.set_responsive(False)
    clock.thread(hold_the_bus, "bus-holder").start()
    qtbot.waitUntil(held.is_set, timeout=5000)
    press(qtbot, window, "EMERGENCY STOP")
    # Back from the button while another thread holds the bus: nothing has been sent, yet the e-stop is on.
    assert all(torques(station))
    assert window.machine.state == "estop" and station.arm.estopped
    assert "EMERGENCY STOP — torque off confirmed by 0 of 7 servos" in window.status_label.text()

    release.set()
    wait_status(qtbot, window, "torque off confirmed by 6 of 7 servos; retrying servo 4 (elbow)", timeout=10000)
    assert torques(station) == [0, 0, 0, 1, 0, 0, 0]
    elbow.set_responsive(True)
    wait_status(qtbot, window, "torque off confirmed by all 7 servos", timeout=10000)
    assert not any(torques(station))
