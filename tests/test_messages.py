"""Messages a newcomer meets in the first hour: each says what is wrong and what to do."""

from __future__ import annotations


def test_a_song_where_a_performance_is_expected(cli, thesis_mid, tmp_path):
    code, _, err = cli("plot", thesis_mid, "-o", tmp_path / "p.png")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "is a MIDI file, not a performance" in err and "melomotion dance" in err
    med = tmp_path / "s.med"
    med.write_text('<?xml version="1.0"?><muse version="2.0"><song/></muse>')
    code, _, err = cli("export", med)
    assert code == 2 and "is a MusE project, not a performance" in err


def test_export_units_name_the_joints_without_them_and_the_units_that_cover_all(
    cli, tmp_path, thesis_mid
):
    perf = tmp_path / "k.json"
    assert cli("dance", thesis_mid, "--robot", "khr1", "-o", perf)[0] == 0
    code, _, err = cli("export", perf, "--format", "csv", "--units", "asc16")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "no asc16 calibration for 10 of its 20 joints" in err and "l_hip_roll" in err
    covering = err.split("units that cover every joint: ")[1]
    assert "rcb1" in covering and "asc16" not in covering and "degrees" in covering
    code, out, _ = cli("export", perf, "--format", "csv", "--units", "rcb1")
    assert code == 0 and out.startswith("t,")


def test_tempo_zero_says_the_range(cli, thesis_mid, tmp_path):
    code, _, err = cli("dance", thesis_mid, "-r", "al5a", "--tempo", "0", "-o", tmp_path / "p.json")
    assert code == 2 and "greater than 0 and at most 2000" in err


def test_a_scene_longer_than_its_song_is_said_and_fit_ends_it_with_the_song(cli, tmp_path):
    """The thesis's 18-gesture scene on the 16 s K. 545 opening runs past the song: the command
    says how far, and ``--fit`` leaves out the gestures that would start after it (each gesture
    kept whole, so the robot still ends at home)."""
    import json
    from importlib import resources

    song = resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")
    scene = "examples/scenarios/khr1_thesis.yaml"
    code, _, err = cli("scenario", scene, song, "-o", tmp_path / "s.json")
    assert code == 0 and "come after the song ends" in err and "--fit" in err
    code, _, err = cli("scenario", scene, song, "--fit", "-o", tmp_path / "f.json")
    assert code == 0 and "after the song ends" not in err
    full = json.loads((tmp_path / "s.json").read_text())
    fit = json.loads((tmp_path / "f.json").read_text())
    assert len(fit["cues"]) < len(full["cues"])
    assert all(c["t"] <= full["source"]["duration_s"] + 1e-6 for c in fit["cues"])
    last = {}
    for c in fit["cues"]:
        last.update(c["targets"])
    from melomotion.robots import load_robot

    home = load_robot(fit["robot"]).home
    assert all(abs(v - home[k]) < 1e-6 for k, v in last.items())


def test_compare_says_when_the_robots_differ(cli, tmp_path, thesis_mid):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli("dance", thesis_mid, "-r", "al5a", "-o", a)[0] == 0
    assert cli("dance", thesis_mid, "-r", "khr1", "-o", b)[0] == 0
    code, _, err = cli("compare", a, b, thesis_mid, "--no-audio")
    assert code == 0 and "different robots" in err and "al5a" in err and "khr1" in err
    code, _, err = cli("compare", a, a, thesis_mid, "--no-audio")
    assert code == 0 and "different robots" not in err


def test_simulate_report_shows_the_worst_moves_and_explains_arrival(cli, tmp_path, thesis_mid):
    perf = tmp_path / "p.json"
    assert cli("dance", thesis_mid, "-r", "khr1", "--preset", "thesis", "-o", perf)[0] == 0
    code, out, _ = cli("simulate", perf, "--report")
    assert code == 0 and "worst of" in out and "+ late, - early" in out and "--all" in out
    short = [ln for ln in out.splitlines() if ln.strip().startswith("│")]
    code, out_all, _ = cli("simulate", perf, "--report", "--all")
    every = [ln for ln in out_all.splitlines() if ln.strip().startswith("│")]
    assert code == 0 and len(short) <= 10 < len(every)


def test_no_sound_card_names_the_ways_to_play_without_one(monkeypatch):
    import numpy as np
    import pytest
    import sounddevice as sd

    from melomotion.show.audio import AudioError, Player, SoundDeviceSink

    def no_device(*a, **k):
        raise sd.PortAudioError("Error querying device -1")

    monkeypatch.setattr(sd, "query_devices", no_device)
    with pytest.raises(AudioError) as exc:
        Player(np.zeros((100, 1), np.float32), 8000, SoundDeviceSink()).start()
    msg = str(exc.value)
    assert "no audio output device" in msg and "--no-audio" in msg and "--sink fake" in msg


def test_an_unpaced_sink_is_detected():
    """A sink that takes samples as fast as they come (a null ALSA device) runs the song at many
    times real time; the player's pace says so (the show summary then reports that instead of
    an alarming dispatch error). A paced sink reads about 1."""
    import threading
    import time

    import numpy as np

    from melomotion.show.audio import FakeSink, Player

    class Unpaced:
        def start(self, callback, sample_rate, channels):
            def run():
                while callback(1024, 0.0):
                    time.sleep(0.0005)

            self.t = threading.Thread(target=run, daemon=True)
            self.t.start()

        def stop(self):
            pass

    fast = Player(np.zeros((8000 * 60, 1), np.float32), 8000, Unpaced())
    fast.start()
    time.sleep(0.8)
    assert fast.pace() > 5
    fast.stop()
    paced = Player(np.zeros((8000 * 60, 1), np.float32), 8000, FakeSink())
    paced.start()
    time.sleep(0.8)
    assert 0.7 < paced.pace() < 1.3
    paced.stop()
