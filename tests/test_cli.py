import json
import os
import struct
import subprocess
import sys

import pytest
from conftest import THESIS_MED

SONG = THESIS_MED


def test_dance_export_plot_chain(cli, tmp_path):
    perf = tmp_path / "p.json"
    code, out, err = cli(
        "dance", SONG, "--robot", "al5a", "--preset", "thesis", "--tempo", "120", "-o", perf
    )
    assert code == 0, err
    assert "7 cues" in err
    d = json.loads(perf.read_text())
    assert d["format"] == "melomotion-performance" and d["source"]["tempo_bpm"] == 120
    assert d["source"]["sha256"] and d["source"]["track"] == 0

    code, out, err = cli("export", perf, "--format", "csv", "--units", "asc16")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "t,base,shoulder,elbow,head"
    assert lines[1] == "1.994792,2660,1202.424242,1202.424242,2660"
    code, out, err = cli("export", perf, "--format", "json", "-o", tmp_path / "e.json")
    assert code == 0 and json.loads((tmp_path / "e.json").read_text())["columns"][0] == "t"

    code, out, err = cli("plot", perf, "-o", tmp_path / "p.png")
    assert code == 0, err
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_analyze_tables_and_json(cli):
    code, out, err = cli("analyze", SONG)
    assert code == 0, err
    for word in (
        "tempo",
        "120.00 bpm",
        "Time markers and timed events",
        "1357.58",
        "44.375",
        "Melodic surfaces and rests",
        "Phrases",
    ):
        assert word in out
    code, out, err = cli("analyze", SONG, "--json")
    d = json.loads(out)
    assert [round(m, 4) for m in d["markers"][:3]] == [1.9948, 2.0052, 2.8594]
    assert {"beats", "events", "surfaces", "rests", "phrases", "tempo"} <= set(d)


def test_robots_lists_joints_and_limits(cli):
    code, out, err = cli("robots")
    assert code == 0
    for word in ("al5a", "khr1", "shoulder", "negative", "r_shoulder_pitch", "asc16:7"):
        assert word in out
    code, out, _ = cli("robots", "al5a", "--json")
    assert json.loads(out)[0]["joints"][0]["name"] == "base"


def _truncated(tmp_path):
    p = tmp_path / "trunc.mid"
    p.write_bytes(
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, 96) + b"MTrk" + struct.pack(">I", 50) + b"\x00\x90"
    )
    return p


def _tempo0(tmp_path):
    body = bytes(
        [0x00, 0xFF, 0x51, 0x03, 0, 0, 0, 0x00, 0x90, 60, 100, 0x60, 0x80, 60, 0, 0, 0xFF, 0x2F, 0]
    )
    p = tmp_path / "tempo0.mid"
    p.write_bytes(
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, 96) + b"MTrk" + struct.pack(">I", len(body)) + body
    )
    return p


def _nonotes(tmp_path):
    body = bytes([0x00, 0xC0, 5, 0x00, 0xFF, 0x2F, 0x00])
    p = tmp_path / "nonotes.mid"
    p.write_bytes(
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, 96) + b"MTrk" + struct.pack(">I", len(body)) + body
    )
    return p


def _write(tmp_path, name, content):
    p = tmp_path / name
    p.write_text(content) if isinstance(content, str) else p.write_bytes(content)
    return p


BAD_SONGS = {
    "empty file": (lambda d: _write(d, "empty.mid", b""), "file is empty"),
    "not a MIDI": (lambda d: _write(d, "text.mid", "this is not midi"), "not a MIDI file"),
    "truncated MIDI": (_truncated, "truncated"),
    "MIDI with no notes": (_nonotes, "contains no notes"),
    "tempo 0": (_tempo0, "tempo 0"),
    "broken .med XML": (
        lambda d: _write(d, "broken.med", "<muse><song><miditrack>"),
        "broken MusE XML",
    ),
    "missing file": (lambda d: d / "nope.mid", "file not found"),
}


@pytest.mark.parametrize("case", sorted(BAD_SONGS))
def test_bad_song_is_one_line_exit_2_no_output(cli, tmp_path, case):
    make, message = BAD_SONGS[case]
    song = make(tmp_path)
    out_file = tmp_path / "out.json"
    code, out, err = cli("dance", song, "--robot", "al5a", "-o", out_file)
    assert code == 2
    assert err.count("\n") == 1 and message in err and str(song) in err
    assert "Traceback" not in err
    assert not out_file.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [song.name] if song.exists() else []
    )  # no temporary file left either


def test_bad_robot_unwritable_output_and_usage(cli, tmp_path):
    out_file = tmp_path / "out.json"
    code, _, err = cli("dance", SONG, "--robot", "r2d2", "-o", out_file)
    assert code == 2 and "unknown robot 'r2d2'" in err and err.count("\n") == 1
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: bad\njoints:\n  - {name: a, min: 5, max: 1, max_speed_dps: 1, max_accel_dps2: 1}\n"
    )
    code, _, err = cli("dance", SONG, "--robot", bad, "-o", out_file)
    assert (
        code == 2 and "bad.yaml: invalid robot file: joint a: min (5) must be below max (1)" in err
    )
    assert not out_file.exists()
    code, _, err = cli(
        "dance", SONG, "--robot", "al5a", "-o", tmp_path / "no" / "such" / "dir.json"
    )
    assert code == 2 and "does not exist" in err
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):  # root can write anywhere: use a path under a file instead
            target = tmp_path / "afile"
            target.write_text("x")
            code, _, err = cli("dance", SONG, "--robot", "al5a", "-o", target / "p.json")
        else:
            code, _, err = cli("dance", SONG, "--robot", "al5a", "-o", ro / "p.json")
        assert code == 2 and err.count("\n") == 1
    finally:
        ro.chmod(0o700)
    code, _, err = cli("dance", SONG, "--robot", "al5a", "-o", out_file, "--tempo", "0")
    assert code == 2 and "tempo must be greater than 0 and at most 2000, got 0" in err
    code, _, err = cli("dance", SONG, "-o", out_file)
    assert code == 2 and "Missing option '--robot'" in err and err.count("\n") == 1
    code, _, err = cli("dance", SONG, "--robot", "al5a", "--track", "5", "-o", out_file)
    assert code == 2 and "track 5 does not exist" in err
    code, _, err = cli("dance", SONG, "--robot", "al5a", "--preset", "wild", "-o", out_file)
    assert code == 2 and "preset must be one of expressive, thesis, got 'wild'" in err
    code, _, err = cli("export", tmp_path / "missing.json")
    assert code == 2 and "missing.json: file not found" in err
    code, _, err = cli("export", SONG)
    assert code == 2 and "not a performance" in err  # a song given where a performance goes
    assert not out_file.exists()


def test_subprocess_error_has_no_traceback(tmp_path):
    """The installed entry point, as a user runs it."""
    empty = tmp_path / "empty.mid"
    empty.write_bytes(b"")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "melomotion",
            "dance",
            str(empty),
            "--robot",
            "al5a",
            "-o",
            str(tmp_path / "p.json"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr == f"melomotion: error: {empty}: file is empty\n"
    assert r.stdout == "" and not (tmp_path / "p.json").exists()


def test_heavy_modules_are_not_imported_by_dance(tmp_path):
    code = (
        "import sys; from melomotion.cli import main; "
        f"main(['dance', {str(SONG)!r}, '--robot', 'al5a', '-o', {str(tmp_path / 'p.json')!r}]); "
        "heavy = [m for m in ('matplotlib', 'librosa', 'mujoco', 'fastapi', 'sounddevice', 'scipy', 'numpy')"
        " if m in sys.modules]; print(heavy)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
