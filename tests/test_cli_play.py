import json
import os

from conftest import mido_file

from melomotion.drivers.emulators import EMULATORS, PtyLink
from melomotion.robots import load_robot


def _short_perf(cli, tmp_path):
    song = tmp_path / "short.mid"
    mido_file([[(i * 480, 200, 60 + 3 * i, 100, 64) for i in range(4)]], ticks_per_beat=480).save(
        song
    )
    perf = tmp_path / "p.json"
    code, _, err = cli("dance", song, "--robot", "al5a", "-o", perf)
    assert code == 0, err
    return song, perf


def test_drivers_lists_every_driver(cli):
    code, out, _ = cli("drivers")
    assert code == 0
    for name in ("sim", "asc16", "ssc32", "maestro", "rcb1", "dynamixel"):
        assert name in out


def test_play_dry_run_and_sim(cli, tmp_path):
    song, perf = _short_perf(cli, tmp_path)
    code, out, err = cli("play", perf, "--driver", "asc16", "--dry-run")
    # the ASC16 takes no speeds: its moves are ramps of set-points, many more commands than cues
    assert code == 0 and "(4 cues)" in err and "9600 baud" in err
    n_commands = int(err.split("plan: ")[1].split(" commands")[0])
    assert n_commands > 4
    assert "cues: 4 on time, 0 late" in err
    # the per-cue plan: planned time, departure, landing, lateness, status, one row per cue
    assert "Per-cue plan" in out and out.count("on time") == 4
    code, out, _ = cli("play", perf, "--driver", "asc16", "--dry-run", "--json")
    doc = json.loads(out)
    assert doc["commands"] == n_commands and len(doc["cues"]) == 4
    for c in doc["cues"]:
        assert c["status"] == "on time" and c["land"] <= c["t"] + 1e-6 and c["depart"] < c["land"]
    assert doc["summary"]["late"] == 0 and doc["summary"]["merged"] == 0
    code, _, err = cli("play", perf, "--driver", "sim", "--no-audio")
    assert code == 0, err
    assert "done: 4 commands" in err and "p99" in err and "0 cues landed late" in err
    # the sim driver shows the show as it plays: time and pose
    assert "base" in err and "command 4/4" in err
    code, _, err = cli("play", perf, "--driver", "sim", "--sink", "fake")  # the song, synthesised
    assert code == 0, err
    assert "audio:" in err and "done: 4 commands" in err


def test_play_on_an_emulated_ssc32(cli, tmp_path):
    _, perf = _short_perf(cli, tmp_path)
    emu = EMULATORS["ssc32"](load_robot("al5a"))
    with PtyLink(emu) as link:
        code, _, err = cli(
            "play", perf, "--driver", "ssc32", "--port", link.port, "--baud", "115200", "--no-audio"
        )
        link.wait_idle()
    assert code == 0, err
    assert emu.malformed == [] and len(emu.received) >= 4 * 4


def test_play_faults_are_one_line_and_non_zero(cli, tmp_path):
    _, perf = _short_perf(cli, tmp_path)
    code, _, err = cli(
        "play", perf, "--driver", "ssc32", "--port", str(tmp_path / "no-such-tty"), "--no-audio"
    )
    assert code == 2 and "no such serial device" in err and "Traceback" not in err
    # the port is checked before the song is rendered to audio: no "audio:" line, at once
    code, _, err = cli("play", perf, "--driver", "ssc32", "--port", str(tmp_path / "x"))
    assert code == 2 and "audio:" not in err and "no such serial device" in err
    code, _, err = cli("play", perf, "--driver", "ssc32")
    assert code == 2 and "needs --port" in err and "audio:" not in err
    (tmp_path / "plain").write_text("not a device")
    code, _, err = cli("play", perf, "--driver", "ssc32", "--port", tmp_path / "plain")
    assert code == 2 and "not a serial device" in err
    code, _, err = cli("play", perf, "--driver", "ssc32", "--port", "spy://loop://?file=/tmp/x")
    assert code == 2 and "is a URL" in err
    code, _, err = cli("play", perf, "--driver", "warp")
    assert code == 2 and "unknown driver 'warp'" in err
    code, _, err = cli("play", perf, "--driver", "rcb1", "--dry-run")
    assert code == 2 and "has no rcb1 calibration" in err
    # --audio given a folder or a pipe: said so (it was "audio file not found"), and the
    # pipe is never opened (a read would wait for a writer)
    pipe = tmp_path / "live.wav"
    os.mkfifo(pipe)
    for audio, said in (
        (tmp_path, "is a directory, expected an audio or song file"),
        (pipe, "is not a regular file, expected an audio or song file"),
        (tmp_path / "none.wav", "audio file not found"),
    ):
        code, _, err = cli("play", perf, "--driver", "sim", "--audio", audio)
        assert code == 2 and said in err and err.count("\n") == 1, err
    d = json.loads(perf.read_text())
    d["source"]["path"] = None
    perf.write_text(json.dumps(d))
    code, _, err = cli("play", perf, "--driver", "sim")
    assert code == 2 and "--no-audio" in err
