import json

import pytest
import yaml

from melomotion.errors import RobotError
from melomotion.robots import builtin_robots, load_robot


def test_builtin_robots_load_and_match_the_thesis():
    assert builtin_robots() == ["al5a", "khr1"]
    al5a = load_robot("al5a")
    assert al5a.joint_names == ["base", "shoulder", "elbow", "head"]
    assert {j.name: j.directions for j in al5a.joints} == {
        "base": "both",
        "shoulder": "negative",
        "elbow": "negative",
        "head": "both",
    }  # Table 5.3
    assert [j.controllers["asc16"].channel for j in al5a.joints] == [1, 2, 3, 4]  # Table 5.7
    # home counts and the thesis clamp 1000..2660 counts
    for j in al5a.joints:
        assert j.home == 0
        assert al5a.to_units("asc16", j.name, j.min) == pytest.approx(1000)
        assert al5a.to_units("asc16", j.name, j.max) == pytest.approx(2660)
    assert al5a.to_units("asc16", "base", 0) == 1636 and al5a.to_units("asc16", "elbow", 0) == 2560
    khr1 = load_robot("khr1")
    assert len(khr1.joints) == 20
    asc = {j.controllers["asc16"].channel: j.name for j in khr1.joints if "asc16" in j.controllers}
    assert asc == {
        1: "head_tilt",
        2: "head_pan",
        3: "l_shoulder_pitch",
        4: "l_shoulder_roll",
        5: "l_elbow_roll",
        6: "l_elbow",
        7: "r_shoulder_pitch",
        8: "r_shoulder_roll",
        9: "r_elbow_roll",
        10: "r_elbow",
    }  # Table 5.6
    assert {j.controllers["rcb1"].board for j in khr1.joints if j.group.endswith("leg")} == {1}
    assert not any(j.dance for j in khr1.joints if j.group.endswith("leg"))


def _robot_yaml(tmp_path, joints, name="mybot"):
    p = tmp_path / "bot.yaml"
    # through JSON first: shared dicts would otherwise become YAML aliases, which are refused
    p.write_text(yaml.safe_dump(json.loads(json.dumps({"name": name, "joints": joints}))))
    return p


GOOD = {
    "name": "pan",
    "min": -45,
    "max": 45,
    "max_speed_dps": 100,
    "max_accel_dps2": 500,
    "controllers": {"ssc32": {"channel": 0, "units": "us", "zero": 1500, "per_degree": "2000/180"}},
}


def test_user_robot_file(tmp_path):
    bot = load_robot(
        _robot_yaml(
            tmp_path,
            [
                GOOD,
                {
                    **GOOD,
                    "name": "tilt",
                    "min": "1000 ssc32",
                    "controllers": {"ssc32": {**GOOD["controllers"]["ssc32"], "channel": 1}},
                },
            ],
        )
    )
    assert bot.joint("tilt").min == pytest.approx(-45)
    assert bot.to_units("ssc32", "pan", 45) == pytest.approx(2000)


@pytest.mark.parametrize(
    "joints, message",
    [
        ([{**GOOD, "min": 10, "max": 5}], "joint pan: min .* must be below max"),
        ([{**GOOD, "home": 90}], "home 90 is outside its limits"),
        ([GOOD, GOOD], "joint name 'pan' is used twice"),
        ([GOOD, {**GOOD, "name": "tilt"}], "share ssc32 channel 0"),
        ([{**GOOD, "directions": "sideways"}], "joint pan directions"),
        ([{**GOOD, "max_speed_dps": -1}], "joint pan max_speed_dps"),
        ([{**GOOD, "min": -120}], "outside what it can express"),
        ([{**GOOD, "colour": "red"}], "colour"),
        ([], "joints"),
    ],
)
def test_invalid_robot_files(tmp_path, joints, message):
    with pytest.raises(RobotError, match=message) as exc:
        load_robot(_robot_yaml(tmp_path, joints))
    assert "bot.yaml" in str(exc.value) and "\n" not in str(exc.value)


def test_yaml_syntax_error_and_unknown_robot(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: x\njoints: [\n  {name: a\n")
    with pytest.raises(RobotError, match=r"broken.yaml: YAML error at line \d"):
        load_robot(p)
    with pytest.raises(RobotError, match="unknown robot 'r2d2'; built-in robots: al5a, khr1"):
        load_robot("r2d2")
    with pytest.raises(RobotError, match="robot file not found"):
        load_robot(tmp_path / "none.yaml")
