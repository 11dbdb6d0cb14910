"""The U2D2 udev rule gives the port to the user at the computer and the dialout group, never to every user; the
doctor warns about installed rules that do."""

import re

from armlab.hardware.doctor import UDEV_RULE, udev_rule_check

OLD_RULE = ('SUBSYSTEM=="tty", KERNEL=="ttyUSB*", ATTRS{idVendor}=="0403", ATTRS{idProduct}=="6014", '
            'ATTR{device/latency_timer}="1", MODE:="0666", ENV{ID_MM_DEVICE_IGNORE}="1", SYMLINK+="ttyDXL"\n')


def rule_lines():
    return [line for line in UDEV_RULE.read_text().splitlines() if line.strip() and not line.startswith("#")]


def test_the_shipped_rule_grants_the_port_to_the_seat_user_and_dialout_only():
    [rule] = rule_lines()
    assert not re.search(r"0?666", rule)
    assert 'TAG+="uaccess"' in rule and 'GROUP="dialout"' in rule and 'MODE="0660"' in rule
    assert 'ATTRS{idVendor}=="0403"' in rule and 'ATTRS{idProduct}=="6014"' in rule and 'SYMLINK+="ttyDXL"' in rule
    assert UDEV_RULE.name < "73-seat-late.rules"  # uaccess is applied there, to devices tagged before it
    assert f"sudo cp resources/{UDEV_RULE.name} /etc/udev/rules.d/" in UDEV_RULE.read_text()


def test_the_doctor_warns_about_an_installed_rule_open_to_every_user(tmp_path):
    (tmp_path / "99-armlab-u2d2.rules").write_text("# the station's first rule\n" + OLD_RULE)
    check = udev_rule_check(tmp_path)
    assert check.status == "warning" and f"{tmp_path / '99-armlab-u2d2.rules'}:2" in check.detail
    assert "every user" in check.detail and "sudo rm" in check.fix and UDEV_RULE.name in check.fix


def test_the_doctor_accepts_the_current_rule_and_notices_an_edited_one(tmp_path):
    assert udev_rule_check(tmp_path) is None
    (tmp_path / "50-other.rules").write_text("# " + OLD_RULE)  # commented out: harmless
    installed = tmp_path / UDEV_RULE.name
    installed.write_text(UDEV_RULE.read_text())
    assert udev_rule_check(tmp_path).status == "ok"
    installed.write_text(UDEV_RULE.read_text().replace('MODE="0660"', 'MODE="0664"'))
    check = udev_rule_check(tmp_path)
    assert check.status == "warning" and "differs" in check.detail
