"""``armlab doctor``'s arm checks against the virtual chain (a pty, so no USB latency timer)."""

from armlab.hardware.doctor import find_u2d2, render, run_arm_checks


def test_virtual_chain_passes_every_check(chain, clock):
    checks = run_arm_checks(chain.port_name, clock)
    assert all(check.status == "ok" for check in checks), render(checks)
    servos = [check for check in checks if check.name.startswith("servo ")]
    assert [check.name for check in servos][:2] == ["servo 1 (waist)", "servo 2 (shoulder)"]
    assert "XM430-W350, firmware 45" in servos[1].detail
    assert "not a USB serial device" in render(checks)


def test_problems_come_with_their_fix(chain, clock):
    chain.servo(4).inject_hardware_error(0x20)
    chain.servo(6).set_responsive(False)
    checks = {check.name: check for check in run_arm_checks(chain.port_name, clock)}
    assert checks["servo 4 (elbow)"].status == "problem" and "overload" in checks["servo 4 (elbow)"].detail
    assert "reboot" in checks["servo 4 (elbow)"].fix
    assert "not answering" in checks["servo 6 (wrist_rotate)"].detail
    assert "daisy-chain cable into servo 6" in checks["servo 6 (wrist_rotate)"].fix
    assert "fix:" in render(list(checks.values()))


def test_missing_port_and_missing_adapter_are_problems(tmp_path):
    [check] = run_arm_checks(str(tmp_path / "ttyDXL"))
    assert check.status == "problem" and "does not exist" in check.detail
    if not find_u2d2():  # no U2D2 on this machine
        [check] = run_arm_checks(None)
        assert check.status == "problem" and "0403:6014" in check.detail and check.fix


def test_a_port_that_does_not_open_is_explained_without_sending_you_back_to_the_doctor(tmp_path):
    not_a_port = tmp_path / "ttyDXL"
    not_a_port.write_text("")
    checks = run_arm_checks(str(not_a_port))
    bus = checks[-1]
    assert bus.name == "servo bus" and bus.status == "problem" and f"cannot open {not_a_port}" in bus.detail
    assert bus.fix and "armlab doctor" not in render(checks)
