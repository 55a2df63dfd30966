import json
from importlib import resources
from pathlib import Path

import pytest

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
THESIS = "examples/scenarios/khr1_thesis.yaml"


def test_gestures_lists_category_and_strokes(cli):
    code, out, err = cli("gestures", "--robot", "khr1")
    assert code == 0, err
    for word in ("point_up_right", "deictic", "starburst", "iconic", "beat_forwardback"):
        assert word in out
    assert any(
        line.split("│")[1].strip() == "box" and line.split("│")[3].strip() == "6"
        for line in out.splitlines()
        if "│" in line
    )
    code, out, _ = cli("gestures", "--robot", "al5a")
    assert code == 0 and "hline" in out


def test_scenario_and_baseline_and_improvise(cli, tmp_path):
    song = SONGS / "beethoven_5.mid"
    p = tmp_path / "s.json"
    code, _, err = cli("scenario", THESIS, song, "--robot", "khr1", "--factor", "0.2", "-o", p)
    assert code == 0, err and "18 gestures" in err
    d = json.loads(p.read_text())
    assert d["mode"] == "scenario" and d["parameters"]["factor"] == 0.2
    code, _, err = cli("scenario", THESIS, "--spacing", "0.25", "-o", tmp_path / "b.json")
    assert code == 0, err
    b = json.loads((tmp_path / "b.json").read_text())
    assert b["preset"] == "baseline" and b["cues"][1]["t"] == 0.25
    code, _, err = cli(
        "scenario",
        THESIS,
        song,
        "--blend",
        "sigmoid",
        "--overlap",
        "0.3",
        "-o",
        tmp_path / "bl.json",
    )
    assert code == 0, err
    assert any(
        c["cause"]["kind"] == "blend"
        for c in json.loads((tmp_path / "bl.json").read_text())["cues"]
    )
    code, _, err = cli(
        "improvise",
        SONGS / "mozart_k545.mid",
        "--robot",
        "khr1",
        "--seed",
        "2",
        "-o",
        tmp_path / "i.json",
    )
    assert code == 0, err
    i = json.loads((tmp_path / "i.json").read_text())
    assert i["mode"] == "improvise" and i["parameters"]["seed"] == 2


@pytest.mark.parametrize(
    "content, message",
    [
        (
            "robot: khr1\nsequence:\n  - box\n  - moonwalk\n",
            "sc.yaml:4: unknown gesture 'moonwalk'",
        ),
        ("robot: khr1\nsequence: [box\n", "sc.yaml: YAML error at line"),
        (
            "robot: khr1\nsequence:\n  - {gesture: box, repeat: -1}\n",
            "repeat must be a whole number",
        ),
    ],
)
def test_bad_scenario_files(cli, tmp_path, content, message):
    sc = tmp_path / "sc.yaml"
    sc.write_text(content)
    out = tmp_path / "o.json"
    code, _, err = cli("scenario", sc, "-o", out)
    assert code == 2 and message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "gesture, message",
    [
        (
            "  bad:\n    category: beat\n    preparation: {wing: 10}\n    strokes: [{head_pan: 1}]\n    recovery: home\n",
            "lib.yaml:5: gesture 'bad' preparation: unknown joint 'wing'",
        ),
        (
            "  bad:\n    category: beat\n    preparation: {head_pan: 10}\n    strokes: [{head_pan: 200}]\n    recovery: home\n",
            "gesture 'bad' stroke 0: head_pan 200 degrees is outside its limits",
        ),
    ],
)
def test_bad_library_files(cli, tmp_path, gesture, message):
    lib = tmp_path / "lib.yaml"
    lib.write_text("robot: khr1\ngestures:\n" + gesture)
    code, _, err = cli("gestures", "--robot", "khr1", "--library", lib)
    assert code == 2 and message in err and err.count("\n") == 1
    out = tmp_path / "o.json"
    code, _, err = cli("improvise", SONGS / "mozart_k545.mid", "--library", lib, "-o", out)
    assert code == 2 and message in err and not out.exists()
