"""`melomotion tracks` and track roles: any melody/beat pair of tracks gives a valid performance."""

from __future__ import annotations

import json
from itertools import permutations

import pytest
from conftest import mido_file

from melomotion.analysis import analyze
from melomotion.choreography import dance
from melomotion.choreography.expressive import _line
from melomotion.music import read_song
from melomotion.robots import load_robot

PAIR_PIECES = [
    "joplin/maple_leaf_rag",
    "bach/bwv66.6",
    "schubert/Lindenbaum",
    "haydn/opus1no1/movement3",
]


@pytest.mark.parametrize("robot", ["al5a", "khr1"])
@pytest.mark.parametrize("piece", PAIR_PIECES)
def test_every_track_pair_dances(corpus_midi, piece, robot):
    score = read_song(corpus_midi[piece])
    bot = load_robot(robot)
    n = len(score.tracks)
    assert n >= 2
    beat_groups = {j.name for j in bot.dance_joints if j.group in ("head", "base")}
    for melody, beat in permutations(range(n), 2):
        perf = dance(analyze(score, track=melody), bot, preset="expressive", beat_track=beat)
        times = [c.t for c in perf.cues]
        # in time order and one pose per instant
        assert all(b > a for a, b in zip(times, times[1:], strict=False)), (melody, beat)
        # every onset of the beat track's line moves the head/base joints at its time
        beat_line = _line(score.tracks[beat].notes, 0.2)
        at = {round(c.t, 9): c for c in perf.cues}
        for note in beat_line:
            c = at.get(round(note.start_s, 9))
            assert c is not None and beat_groups & set(c.targets), (melody, beat, note.start_s)
        assert perf.parameters["beat_track"] == beat


def test_tracks_lists_every_track_with_the_melody_choice(cli, tmp_path):
    soprano = [(i * 480, 480, 72 + i % 5, 80, 64) for i in range(16)]
    bass = [(i * 480, 480, 40 + i % 3, 70, 64) for i in range(20)]
    drums = [(i * 240, 60, 38, 100, 64) for i in range(40)]
    mid = mido_file([bass, soprano, drums], channels=[1, 0, 9])
    mid.tracks[2].insert(0, __import__("mido").Message("program_change", channel=0, program=73))
    path = tmp_path / "three.mid"
    mid.save(path)
    code, out, err = cli("tracks", path, "--json")
    assert code == 0, err
    info = json.loads(out)
    rows = info["tracks"]
    assert [r["notes"] for r in rows] == [20, 16, 40]
    assert [r["drum"] for r in rows] == [False, False, True]
    assert rows[1]["instrument"] == "Flute" and rows[1]["channel"] == 1
    assert rows[2]["channel"] == 10 and rows[2]["instrument"] == "drums"
    assert (rows[0]["lowest"], rows[0]["highest"]) == (40, 42)
    assert info["melody"]["track"] == 1 and "highest median pitch" in info["melody"]["reason"]
    assert [r["melody"] for r in rows] == [False, True, False]
    code, out, _ = cli("tracks", path)
    assert code == 0
    assert "<- melody" in out and "melody: track 1" in out and "Flute" in out


def test_tracks_on_a_corpus_piece_and_a_bad_file(cli, corpus_midi, tmp_path):
    code, out, _ = cli("tracks", corpus_midi["bach/bwv66.6"], "--json")
    info = json.loads(out)
    assert code == 0 and len(info["tracks"]) == 4
    assert info["tracks"][info["melody"]["track"]]["median_pitch"] == max(
        r["median_pitch"] for r in info["tracks"]
    )
    bad = tmp_path / "bad.med"
    bad.write_text("<muse><song>")
    code, out, err = cli("tracks", bad)
    assert code == 2 and str(bad) in err and "broken MusE XML" in err and not out
    assert len(err.strip().splitlines()) == 1
