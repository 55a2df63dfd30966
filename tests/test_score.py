import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from melomotion.errors import InputError
from melomotion.music.score import (
    RawTrack,
    Score,
    TempoMap,
    build_score,
    melody_choice,
    select_track,
)


def test_tempo_map_piecewise():
    tm = TempoMap(480, [(0, 500_000), (960, 1_000_000), (1920, 250_000)])
    assert tm.tick_to_seconds(0) == 0
    assert tm.tick_to_seconds(480) == pytest.approx(0.5)
    assert tm.tick_to_seconds(960) == pytest.approx(1.0)
    assert tm.tick_to_seconds(1440) == pytest.approx(2.0)
    assert tm.tick_to_seconds(1920) == pytest.approx(3.0)
    assert tm.tick_to_seconds(2400) == pytest.approx(3.25)
    assert tm.bpm_at(1000) == pytest.approx(60)
    assert tm.beat_duration_s(1) == pytest.approx(0.5)
    assert tm.beat_duration_s(2) == pytest.approx(1.0)


def test_tempo_map_defaults_and_duplicates():
    assert TempoMap(96).changes == ((0, 500_000),)
    # same tick twice: the later one wins; a repeated tempo is dropped
    tm = TempoMap(96, [(0, 400_000), (0, 600_000), (96, 600_000)])
    assert tm.changes == ((0, 600_000),)


@pytest.mark.parametrize("bad", [0, -5])
def test_tempo_map_rejects_non_positive_tempo(bad):
    with pytest.raises(InputError, match="tempo must be positive"):
        TempoMap(480, [(0, bad)])


def test_tempo_map_rejects_bad_division():
    with pytest.raises(InputError, match="ticks per beat"):
        TempoMap(0)


@given(
    tpb=st.sampled_from([24, 96, 120, 384, 480, 960, 15360]),
    changes=st.lists(
        st.tuples(st.integers(0, 100_000), st.integers(100_000, 3_000_000)), max_size=8
    ),
    tick=st.integers(0, 200_000),
)
def test_tempo_map_round_trip_and_monotonic(tpb, changes, tick):
    tm = TempoMap(tpb, changes)
    t = tm.tick_to_seconds(tick)
    assert tm.seconds_to_tick(t) == pytest.approx(tick, abs=1e-6)
    assert tm.tick_to_seconds(tick + 1) > t
    # the sum of beat lengths is the time of the beat
    beat = tick // tpb
    assert math.isclose(
        sum(tm.beat_duration_s(b) for b in range(min(beat, 50))),
        tm.tick_to_seconds(min(beat, 50) * tpb),
        rel_tol=1e-9,
        abs_tol=1e-9,
    )


def _score(*tracks):
    raws = [RawTrack(f"t{i}", list(notes), ch, ch == 9, i) for i, (notes, ch) in enumerate(tracks)]
    return build_score(raws, TempoMap(480))


def test_build_score_computes_seconds_and_skips_empty_tracks():
    s = _score(([], 0), ([(960, 480, 60, 90, 64)], 1))
    assert len(s.tracks) == 1 and s.tracks[0].index == 0 and s.tracks[0].source_index == 1
    n = s.tracks[0].notes[0]
    assert (n.start_s, n.duration_s, n.end_s) == (1.0, 0.5, 1.5)
    assert s.duration_s == 1.5


def test_with_tempo_keeps_ticks_changes_seconds():
    s = _score(([(960, 480, 60, 90, 64)], 0))
    s2 = s.with_tempo(60)
    n = s2.tracks[0].notes[0]
    assert (
        n.start_tick == 960
        and n.start_s == pytest.approx(2.0)
        and n.duration_s == pytest.approx(1.0)
    )
    assert s2.tempo_overridden == 60 and s.tracks[0].notes[0].start_s == 1.0  # original untouched


def test_select_track_rules():
    low = ([(i * 480, 400, 40 + i % 3, 80, 64) for i in range(20)], 1)
    high = ([(i * 480, 400, 72 + i % 5, 80, 64) for i in range(16)], 0)
    ornament = ([(0, 100, 100, 80, 64)], 2)
    drums = ([(i * 240, 100, 90, 100, 64) for i in range(50)], 9)
    s = _score(low, high, ornament, drums)
    assert select_track(s).name == "t1"  # highest median pitch among the busy tracks
    assert select_track(s, 3).is_drum  # an explicit choice is honoured
    only = _score(low, drums)
    assert select_track(only).name == "t0"  # the single non-drum track, never the drums
    # a song of drums only dances to its busiest drum track, and says so
    fewer = ([(i * 480, 100, 38, 100, 64) for i in range(10)], 9)
    kit = _score(fewer, drums)
    assert select_track(kit).name == "t1"
    assert "only drum tracks" in melody_choice(kit)[1]
    assert "highest median pitch" in melody_choice(s)[1]
    with pytest.raises(InputError, match=r"track 7 does not exist; tracks with notes are 0\.\.3"):
        select_track(s, 7)
    with pytest.raises(InputError, match="no notes"):
        select_track(Score((), TempoMap(480), 480))
