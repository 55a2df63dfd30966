"""Real music nobody here wrote: music21 corpus pieces (chorales, piano, opera, folk), converted to
MIDI by music21, danced on every built-in robot."""

import math

import pytest
from conftest import CORPUS_PIECES

from melomotion.analysis import analyze
from melomotion.choreography import dance, load_performance
from melomotion.music import read_song
from melomotion.robots import builtin_robots, load_robot


def test_at_least_twenty_pieces():
    assert len(CORPUS_PIECES) >= 20


@pytest.mark.parametrize("piece", CORPUS_PIECES)
def test_corpus_piece_gives_valid_performances(piece, corpus_midi, tmp_path):
    score = read_song(corpus_midi[piece])
    a = analyze(score)
    assert not a.track.is_drum and a.events
    onsets = {n.start_tick // score.ticks_per_beat for n in a.track.notes}
    for name in builtin_robots():
        bot = load_robot(name)
        perf = dance(a, bot)
        assert len(perf.cues) == len(onsets)
        assert all(b.t >= a.t for a, b in zip(perf.cues, perf.cues[1:], strict=False))
        for cue in perf.cues:
            for j, v in cue.targets.items():
                joint = bot.joint(j)
                assert joint.min <= v <= joint.max and math.isfinite(v)
        path = perf.save(tmp_path / f"{name}.json")
        assert load_performance(path).cues == perf.cues
    # the markers are the melody's onsets in seconds, not something invented
    note_starts = {n.start_s for n in a.track.notes}
    assert all(t in note_starts for t in a.markers)
