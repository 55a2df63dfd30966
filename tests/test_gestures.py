"""The gesture grammar (P S+ R), the built-in libraries, the collision test, scenario files."""

import pytest
import yaml

from melomotion.gestures import (
    GestureError,
    collisions,
    expand,
    invert,
    load_library,
    load_scenario,
    scenario_from_dict,
)
from melomotion.gestures.model import gesture_from_dict
from melomotion.robots import builtin_robots, load_robot

KHR1 = load_robot("khr1")
AL5A = load_robot("al5a")


def test_grammar_builds_p_s_r():
    g = gesture_from_dict(
        "wave",
        {
            "category": "iconic",
            "preparation": {"r_shoulder_pitch": 90},
            "strokes": [{"r_elbow": 40}, {"r_elbow": 0}],
            "recovery": "home",
        },
        KHR1,
    )
    assert [s.phase for s in g.strokes] == ["preparation", "stroke", "stroke", "recovery"]
    assert g.strokes[-1].pose == {"r_shoulder_pitch": 0.0, "r_elbow": 0.0}
    assert g.poses(KHR1.home)[1] == {"r_shoulder_pitch": 90.0, "r_elbow": 40.0}


def test_deictic_may_be_p_hold_r_or_p_r():
    g = gesture_from_dict(
        "p",
        {
            "category": "deictic",
            "preparation": {"head_pan": 30},
            "strokes": [{"hold": 0.5}],
            "recovery": "home",
        },
        KHR1,
    )
    assert [s.is_hold for s in g.strokes] == [False, True, False]
    pr = gesture_from_dict(
        "p",
        {
            "category": "deictic",
            "preparation": {"head_pan": 30},
            "strokes": [{"hold": 0}],
            "recovery": "home",
        },
        KHR1,
    )
    assert len(pr.strokes) == 2  # eq. 5.6: S(0) is no stroke
    pr2 = gesture_from_dict(
        "p", {"category": "deictic", "preparation": {"head_pan": 30}, "recovery": "home"}, KHR1
    )
    assert len(pr2.strokes) == 2


@pytest.mark.parametrize(
    "raw, message",
    [
        (
            {
                "category": "iconic",
                "preparation": {"wing": 3},
                "strokes": [{"head_pan": 1}],
                "recovery": "home",
            },
            "gesture 'g' preparation: unknown joint 'wing'",
        ),
        (
            {
                "category": "iconic",
                "preparation": {"head_pan": 30},
                "strokes": [{"head_pan": 99}],
                "recovery": "home",
            },
            "gesture 'g' stroke 0: head_pan 99 degrees is outside its limits -80..80",
        ),
        (
            {"category": "iconic", "strokes": [{"head_pan": 1}], "recovery": "home"},
            "gesture 'g': missing preparation phase",
        ),
        (
            {"category": "iconic", "preparation": {"head_pan": 30}, "strokes": [{"head_pan": 1}]},
            "gesture 'g': missing recovery phase",
        ),
        (
            {
                "category": "iconic",
                "preparation": {"head_pan": 30},
                "strokes": [],
                "recovery": "home",
            },
            "missing stroke phase",
        ),
        (
            {
                "category": "iconic",
                "preparation": {"head_pan": 30},
                "strokes": [{"head_pan": 1}],
                "recovery": {"head_pan": 10},
            },
            "must return to home",
        ),
        (
            {
                "category": "iconic",
                "preparation": "home",
                "strokes": [{"head_pan": 1}],
                "recovery": "home",
            },
            "must move away from home",
        ),
        (
            {
                "category": "beat",
                "preparation": {"head_pan": 30},
                "strokes": [{"hold": 1}],
                "recovery": "home",
            },
            r"stroke 0: a hold stroke S\(t\) belongs to a deictic gesture",
        ),
        (
            {
                "category": "dance",
                "preparation": {"head_pan": 30},
                "strokes": [{"head_pan": 1}],
                "recovery": "home",
            },
            "category must be one of iconic, deictic, beat",
        ),
    ],
)
def test_grammar_errors_name_gesture_and_stroke(raw, message):
    with pytest.raises(GestureError, match=message):
        gesture_from_dict("g", raw, KHR1)


@pytest.mark.parametrize("robot", builtin_robots())
def test_builtin_libraries_inside_limits_and_collision_free(robot):
    bot = load_robot(robot)
    lib = load_library(None, bot)
    cats = {c: [g.name for g in lib.by_category(c)] for c in ("iconic", "deictic", "beat")}
    assert len(cats["deictic"]) >= 6 and len(cats["beat"]) >= 3 and len(cats["iconic"]) >= 2
    for direction in ("up", "down", "left", "right", "forward", "back"):
        assert f"point_{direction}" in cats["deictic"]
    for name in ("beat_updown", "beat_leftright", "beat_forwardback"):
        assert name in cats["beat"]
    for g in lib.gestures.values():
        poses = g.poses(bot.home)
        assert poses[-1] == {j: bot.home[j] for j in g.joints}  # ends at home
        for pose in poses:
            for j, v in pose.items():
                assert bot.joint(j).contains(v), (g.name, j, v)
            assert collisions(bot, pose) == [], (g.name, pose)
    if robot == "khr1":
        for name in ("box", "point_up_right", "starburst", "head_updown", "head_leftright"):
            assert name in lib.gestures


def test_collision_test_catches_an_arm_in_the_body():
    assert collisions(KHR1, {}) == []
    # forearm folded across the chest at waist height: through the torso
    assert collisions(KHR1, {"l_elbow_roll": 80, "l_elbow": 90}) == [
        "left forearm enters the torso"
    ]
    # the same fold turned outward is clear
    assert collisions(KHR1, {"l_elbow_roll": -80, "l_elbow": 90}) == []
    # a straight arm rolled inward brushes the torso and hips
    assert "right forearm enters the hips" in collisions(KHR1, {"r_shoulder_roll": -5})
    assert collisions(AL5A, {"shoulder": -60}) == []  # no arm model: not checked


def test_library_file_errors_have_file_and_line(tmp_path):
    p = tmp_path / "lib.yaml"
    p.write_text(
        "robot: khr1\ngestures:\n  ok:\n    category: beat\n    preparation: {head_pan: 10}\n"
        "    strokes:\n      - {head_pan: 20}\n      - {head_tilt: 500}\n    recovery: home\n"
    )
    with pytest.raises(GestureError) as exc:
        load_library(p, KHR1)
    assert str(exc.value) == (
        f"{p}:8: gesture 'ok' stroke 1: head_tilt 500 degrees is outside its limits -30..30"
    )
    p.write_text("robot: khr1\ngestures:\n  bad: [\n")
    with pytest.raises(GestureError, match=r"lib.yaml: YAML error at line \d"):
        load_library(p, KHR1)
    p.write_text("robot: al5a\ngestures: {}\n")
    with pytest.raises(GestureError, match="library is for robot 'al5a', not 'khr1'"):
        load_library(p, KHR1)


def test_scenario_expansion_repeat_and_invert():
    lib = load_library(None, KHR1)
    sc = scenario_from_dict(
        {
            "robot": "khr1",
            "sequence": [
                "home",
                {"gesture": "box", "repeat": 2},
                {"gesture": "box", "invert": True},
                {"gesture": "point_up_right", "invert": True},
            ],
        }
    )
    uses = expand(sc, lib, KHR1)
    assert [u.gesture.name for u in uses] == ["home", "box", "box", "box", "point_up_right"]
    box, inv = uses[1].gesture, uses[3].gesture
    assert inv.n_strokes == box.n_strokes
    home = KHR1.home
    fwd, rev = box.poses(home), inv.poses(home)
    # inverted: the visited poses in reverse order, still from and back to home
    assert rev[:-1] == list(reversed(fwd[:-1]))
    assert rev[-1] == fwd[-1] == {j: 0.0 for j in box.joints}
    assert invert(inv, home).poses(home) == fwd
    # an inverted deictic keeps its hold
    assert [s.is_hold for s in uses[4].gesture.strokes] == [False, True, False]


def test_thesis_scenario_file():
    sc = load_scenario("examples/scenarios/khr1_thesis.yaml")
    uses = expand(sc, load_library(None, KHR1), KHR1)
    assert [u.gesture.name for u in uses] == [
        "home",
        "box",
        "point_up_right",
        "home",
        "starburst",
        "box",
        "box",
        "point_up_right",
        "home",
        "head_updown",
        "head_updown",
        "head_leftright",
        "point_up_right",
        "head_leftright",
        "head_leftright",
        "starburst",
        "box",
        "home",
    ]  # thesis section 6.1, 18 gestures


@pytest.mark.parametrize(
    "body, message",
    [
        ({"robot": "khr1", "sequence": ["box", "moonwalk"]}, ":4: unknown gesture 'moonwalk'"),
        (
            {"robot": "khr1", "sequence": [{"gesture": "box", "repeat": 0}]},
            "repeat must be a whole number",
        ),
        ({"robot": "khr1", "sequence": [{"gesture": "box", "flip": True}]}, "unknown options"),
        ({"robot": "khr1", "sequence": []}, "sequence is empty"),
    ],
)
def test_bad_scenarios(tmp_path, body, message):
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump(body, sort_keys=False, default_flow_style=False))
    with pytest.raises(GestureError, match=message):
        sc = load_scenario(p)
        expand(sc, load_library(None, KHR1), KHR1)
