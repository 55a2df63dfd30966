"""Gesture mode: the robot chooses gestures from the melody."""

import pytest
from conftest import CORPUS_PIECES

from melomotion.analysis import analyze
from melomotion.choreography import improvise, load_performance
from melomotion.choreography.gesture_mode import classify
from melomotion.gestures import load_library
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import load_robot

KHR1 = load_robot("khr1")
LIB = load_library(None, KHR1)


def _analysis(pitches, dur=240, step=480):
    notes = [(i * step, dur, p, 90, 64) for i, p in enumerate(pitches)]
    return analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))


@pytest.mark.parametrize(
    "pitches, dur, rule, category",
    [
        ([60, 62, 64, 65], 240, "rising", "deictic_up"),
        ([72, 71, 69, 67], 240, "falling", "deictic_down"),
        ([67, 67, 67, 67], 240, "repeated", "beat"),
        ([60, 62, 60, 62], 240, "repeated", "beat"),  # back and forth by one interval
        ([60, 62, 64, 66], 240, "rising", "deictic_up"),  # a scale rises
        ([60, 72, 61, 62], 240, "leap", "deictic_side"),
        ([60, 61, 60, 62], 240, "steady", "beat"),
        ([60, 64, 62, 65], 900, "sustained", "iconic"),
    ],
)
def test_rules_on_constructed_melodies(pitches, dur, rule, category):
    a = _analysis(pitches, dur=dur, step=960 if dur > 480 else 480)
    assert classify(a.events[:4], a.ticks_per_beat) == (rule, category)


def test_a_rising_phrase_points_up_and_a_rest_goes_home():
    notes = [(i * 480, 240, 60 + 2 * i, 90, 64) for i in range(4)]
    notes += [(4800 + i * 480, 240, 72 - 2 * i, 90, 64) for i in range(4)]  # after a 6-beat rest
    a = analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))
    perf = improvise(a, KHR1, LIB, seed=0)
    by_rule = {}
    for c in perf.cues:
        if c.cause["kind"] == "gesture":
            by_rule.setdefault(c.cause["rule"], set()).add(c.cause["gesture"])
    assert {"rising", "falling"} <= set(by_rule)
    assert all("up" in g for g in by_rule["rising"]) and all(
        "down" in g for g in by_rule["falling"]
    )
    assert perf.cues[0].cause["rule"] == "rising"  # the first phrase starts with an upward point
    rests = [c for c in perf.cues if c.cause["kind"] == "rest"]
    assert [c.cause["rule"] for c in rests] == ["rest -> home"]
    assert all(v == KHR1.joint(j).home for j, v in rests[0].targets.items())


def test_same_seed_same_result_other_seed_other_choices(corpus_midi):
    a = analyze(read_song(corpus_midi["bach/bwv66.6"]))
    one, two = improvise(a, KHR1, LIB, seed=4), improvise(a, KHR1, LIB, seed=4)
    assert one.to_dict() == two.to_dict()
    seqs = {tuple(improvise(a, KHR1, LIB, seed=s).parameters["gestures"]) for s in range(5)}
    assert len(seqs) > 1


PIECES = CORPUS_PIECES[:6] + CORPUS_PIECES[8:12] + CORPUS_PIECES[-2:]


def test_gesture_mode_on_corpus_pieces(corpus_midi, tmp_path):
    assert len(PIECES) >= 10
    sequences = {}
    for piece in PIECES:
        a = analyze(read_song(corpus_midi[piece]))
        perf = improvise(a, KHR1, LIB, seed=1)
        assert load_performance(perf.save(tmp_path / "p.json")).cues == perf.cues
        gest = [c for c in perf.cues if c.cause["kind"] == "gesture"]
        assert gest and all(
            c.cause["rule"] in {"sustained", "repeated", "rising", "falling", "leap", "steady"}
            for c in gest
        )
        names = perf.parameters["gestures"]
        # never a fourth time in a row unless the music repeats
        runs = 1
        for i in range(1, len(names)):
            runs = runs + 1 if names[i] == names[i - 1] else 1
            if runs > 3:
                uses = [c for c in gest if c.cause["use"] in (i - 1, i)]
                w = {c.cause["use"]: c.cause["window_pitches"] for c in uses}
                assert w[i] == w[i - 1], (piece, i, names[i])
        sequences[piece] = tuple(names)
    assert len(set(sequences.values())) == len(sequences)  # different pieces, different gestures
