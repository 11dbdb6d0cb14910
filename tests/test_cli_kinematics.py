"""``armlab fk`` and ``armlab ik`` on the real command line: answers that FK confirms, and every bad number or
option refused with one line on stderr (no traceback, nothing on stdout, non-zero exit)."""

import json

import numpy as np
import pytest

from armlab.cli.main import main
from armlab.kinematics import fk_pox


def _strict_json(text: str):
    def refuse(constant):
        raise AssertionError(f"{constant} in the output")

    return json.loads(text, parse_constant=refuse)


def answer(capsys, *argv):
    """Run ``armlab argv``; it must succeed; returns its JSON document."""
    assert main(list(argv)) == 0
    out, err = capsys.readouterr()
    assert err == ""
    return _strict_json(out)


def refusal(capsys, *argv) -> str:
    """Run ``armlab argv``; it must fail with one line on stderr and nothing on stdout; returns that line."""
    try:
        status = main(list(argv))
    except SystemExit as stop:
        status = stop.code
    out, err = capsys.readouterr()
    assert status not in (0, None)
    assert out == ""
    assert err.startswith("armlab: ") and err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err.strip()


def test_fk_of_home(capsys):
    pose = answer(capsys, "fk", "0", "0", "0", "0", "0")
    assert (pose["x_mm"], pose["y_mm"], pose["z_mm"]) == pytest.approx((0.0, 408.575, 304.57))


@pytest.mark.parametrize("bad", ["inf", "1e400", "nan", "ninety", "-inf", "-1e400"])
@pytest.mark.parametrize("joint", [0, 3])
def test_fk_refuses_an_angle_that_is_not_a_finite_number(capsys, bad, joint):
    angles = ["0"] * 5
    angles[joint] = bad
    line = refusal(capsys, "fk", *angles)
    name = ("WAIST", "SHOULDER", "ELBOW", "WRIST_ANGLE", "WRIST_ROTATE")[joint]
    assert line.startswith(f"armlab: fk: argument {name}: '{bad}' is not")


@pytest.mark.parametrize(("angles", "says"), [
    (["0", "120", "0", "0", "0"], "argument SHOULDER: 120° is outside the shoulder limits, -108° … 113°"),
    (["0", "0", "-109", "0", "0"], "argument ELBOW: -109° is outside the elbow limits, -108° … 93°"),
    (["400", "0", "0", "0", "0"], "argument WAIST: 400° is outside the waist limits, -180° … 180°"),
])
def test_fk_refuses_an_angle_outside_its_joint_limits(capsys, angles, says):
    assert says in refusal(capsys, "fk", *angles)


def test_fk_takes_the_joint_limits_themselves(capsys):
    pose = answer(capsys, "fk", "180", "-108", "93", "123", "-180")
    assert pose["joints_deg"] == [180.0, -108.0, 93.0, 123.0, -180.0]


def test_fk_help_gives_the_argument_order_and_units(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["fk", "--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "WAIST SHOULDER ELBOW WRIST_ANGLE WRIST_ROTATE" in text
    assert "degrees" in text and "mm in the world frame" in text


def test_ik_answers_are_on_the_target(capsys):
    for argv, target in ((("0", "300", "100", "--pitch", "90"), (0.0, 300.0, 100.0)),
                         (("0", "175", "100", "--pitch", "60", "--roll", "30"), (0.0, 175.0, 100.0)),
                         (("300", "325", "10"), (300.0, 325.0, 10.0)),
                         (("-300", "-75", "25", "--yaw", "20"), (-300.0, -75.0, 25.0))):
        document = answer(capsys, "ik", *argv)
        assert document["solutions_deg"]
        for solution in document["solutions_deg"]:
            tip = fk_pox(np.radians(solution))[:3, 3]
            assert np.linalg.norm(tip - target) < 0.01


def test_ik_into_the_base_says_why(capsys):
    """The tester's case: z 30 mm on the waist axis is inside the arm's base."""
    assert "the tip would be inside the arm's base" in refusal(capsys, "ik", "0", "0", "30")
    assert "the tip would be inside the arm's base" in refusal(capsys, "ik", "0", "0", "30", "--pitch", "90")


@pytest.mark.parametrize("argv", [
    ["nan", "200", "30"], ["0", "inf", "30"], ["0", "200", "1e400"], ["0", "1e9", "30"], ["-3000", "0", "0"],
])
def test_ik_refuses_a_position_that_is_not_a_finite_number_in_reach(capsys, argv):
    line = refusal(capsys, "ik", *argv)
    assert line.startswith("armlab: ik: argument ") and ("finite" in line or "within ±2000 mm" in line)


@pytest.mark.parametrize("option", ["--pitch", "--roll", "--yaw"])
@pytest.mark.parametrize("bad", ["nan", "inf", "1e308", "-400"])
def test_ik_refuses_an_angle_that_is_not_finite_or_more_than_a_turn(capsys, option, bad):
    line = refusal(capsys, "ik", "0", "300", "100", option, bad)
    assert line.startswith(f"armlab: ik: argument {option}: ")
    assert "finite" in line or "more than a turn" in line


def test_ik_roll_needs_a_pitch(capsys):
    assert "give --pitch too" in refusal(capsys, "ik", "0", "300", "100", "--roll", "30")


def test_ik_yaw_is_for_the_grasp_helper_only(capsys):
    assert "give the wrist's --roll instead" in refusal(capsys, "ik", "0", "300", "100", "--pitch", "90",
                                                        "--yaw", "30")


def test_ik_out_of_reach_says_why(capsys):
    assert "out of reach" in refusal(capsys, "ik", "0", "700", "50", "--pitch", "90")


def test_ik_help_gives_the_argument_order_and_units(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["ik", "--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "X Y Z" in text and "mm in the world frame" in text
    assert "degrees below horizontal" in text and "only with --pitch" in text


def test_the_command_list_and_help_give_the_order_units_output_and_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    listing = " ".join(capsys.readouterr().out.split())
    assert "for WAIST SHOULDER ELBOW WRIST_ANGLE WRIST_ROTATE in degrees" in listing
    assert "for a tip position X Y Z (mm, world frame)" in listing
    for command, example in (("fk", "armlab fk 0 0 0 0 0"), ("ik", "armlab ik 300 325 10")):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "Prints JSON" in text and example in text
