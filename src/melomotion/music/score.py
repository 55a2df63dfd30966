"""The Score model: notes in ticks and seconds, the tempo map, tracks.

This is the only module that converts ticks to seconds (:class:`TempoMap`). Readers build a
:class:`Score` with :func:`build_score`, which computes every note's ``start_s`` and ``duration_s``
once.

=====================  ==========================================================
:class:`Note`          one note: ticks, pitch, velocities, and its times in seconds
:class:`TempoMap`      ticks <-> seconds for any number of tempo changes
:class:`Track`         the notes of one part (one file track and channel)
:class:`Score`         tracks + tempo map + time signatures + where it came from
:func:`build_score`    assemble a Score from raw notes, computing their seconds
:func:`select_track`   the melody track: ``--track N`` or the automatic rule
=====================  ==========================================================
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace

from ..errors import InputError

DEFAULT_TEMPO_US = 500_000  # 120 bpm, the MIDI default when a file sets no tempo
DRUM_CHANNEL = 9  # MIDI channel 10, counted from 0


@dataclass(frozen=True, slots=True)
class Note:
    """One note. Times in ticks (exact) and seconds (through the tempo map)."""

    start_tick: int
    duration_ticks: int
    pitch: int
    velocity: int
    release_velocity: int = 64
    track: int = 0
    channel: int = 0
    start_s: float = 0.0
    duration_s: float = 0.0

    @property
    def end_tick(self) -> int:
        return self.start_tick + self.duration_ticks

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s


@dataclass(frozen=True, slots=True)
class TimeSignature:
    tick: int
    numerator: int
    denominator: int


class TempoMap:
    """Convert ticks to seconds and back, for any number of tempo changes.

    Parameters
    ----------
    ticks_per_beat : int
        Ticks in one quarter-note beat (the file's division; MusE uses 384).
    changes : sequence of (tick, microseconds_per_beat)
        Tempo changes, in any order. A change at tick 0 is added (120 bpm) when missing. Two
        changes at the same tick: the last one wins, as in playback.

    Raises
    ------
    InputError
        If ``ticks_per_beat`` is not positive or a tempo is not positive.

    Examples
    --------
    >>> tm = TempoMap(480, [(0, 500_000), (960, 1_000_000)])
    >>> tm.tick_to_seconds(960), tm.tick_to_seconds(1440)
    (1.0, 2.0)
    """

    __slots__ = ("ticks_per_beat", "changes", "_ticks", "_secs", "_spt")

    def __init__(self, ticks_per_beat: int, changes: Iterable[tuple[int, float]] = ()):
        if not isinstance(ticks_per_beat, int) or ticks_per_beat <= 0:
            raise InputError(
                None, f"ticks per beat must be a positive integer, got {ticks_per_beat!r}"
            )
        merged: dict[int, float] = {}
        for tick, tempo in sorted(changes, key=lambda c: c[0]):
            if tempo <= 0 or not math.isfinite(tempo):
                raise InputError(
                    None, f"tempo must be positive, got {tempo} us per beat at tick {tick}"
                )
            if tick < 0:
                raise InputError(None, f"tempo change at negative tick {tick}")
            merged[int(tick)] = tempo
        if 0 not in merged:
            merged[0] = DEFAULT_TEMPO_US
        items = sorted(merged.items())
        # drop changes that do not change anything
        kept = [items[0]]
        for tick, tempo in items[1:]:
            if tempo != kept[-1][1]:
                kept.append((tick, tempo))
        self.ticks_per_beat = ticks_per_beat
        self.changes: tuple[tuple[int, float], ...] = tuple(kept)
        self._ticks = [t for t, _ in kept]
        self._spt = [tempo / 1e6 / ticks_per_beat for _, tempo in kept]  # seconds per tick
        secs = [0.0]
        for i in range(1, len(kept)):
            secs.append(secs[-1] + (self._ticks[i] - self._ticks[i - 1]) * self._spt[i - 1])
        self._secs = secs

    @classmethod
    def constant(cls, ticks_per_beat: int, bpm: float) -> TempoMap:
        """A tempo map with one tempo, given in beats per minute."""
        if not (isinstance(bpm, int | float) and math.isfinite(bpm) and bpm > 0):
            raise InputError(None, f"tempo must be a positive number of bpm, got {bpm!r}")
        return cls(ticks_per_beat, [(0, 60e6 / bpm)])

    def tick_to_seconds(self, tick: float) -> float:
        i = bisect_right(self._ticks, tick) - 1
        if i < 0:
            i = 0
        return self._secs[i] + (tick - self._ticks[i]) * self._spt[i]

    def ticks_to_seconds(self, ticks: Sequence[float]) -> list[float]:
        return [self.tick_to_seconds(t) for t in ticks]

    def seconds_to_tick(self, t: float) -> float:
        i = bisect_right(self._secs, t) - 1
        if i < 0:
            i = 0
        return self._ticks[i] + (t - self._secs[i]) / self._spt[i]

    def tempo_at(self, tick: float) -> float:
        """Microseconds per beat in force at ``tick``."""
        i = max(bisect_right(self._ticks, tick) - 1, 0)
        return self.changes[i][1]

    def bpm_at(self, tick: float) -> float:
        return 60e6 / self.tempo_at(tick)

    def beat_duration_s(self, beat: int) -> float:
        """Length in seconds of beat ``beat`` (0-based), across tempo changes inside it."""
        tpb = self.ticks_per_beat
        return self.tick_to_seconds((beat + 1) * tpb) - self.tick_to_seconds(beat * tpb)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, TempoMap)
            and self.ticks_per_beat == other.ticks_per_beat
            and self.changes == other.changes
        )

    def __repr__(self) -> str:
        return f"TempoMap(ticks_per_beat={self.ticks_per_beat}, changes={list(self.changes)!r})"


@dataclass(frozen=True, slots=True)
class Track:
    """The notes of one part.

    ``index`` counts only tracks that contain notes (what ``--track N`` refers to);
    ``source_index`` is the track's position in the file. A file track that uses several MIDI
    channels becomes one Track per channel, so a type 0 file still has its parts apart.
    """

    index: int
    name: str
    notes: tuple[Note, ...]
    channel: int | None = None
    is_drum: bool = False
    source_index: int = 0
    program: int | None = None

    @property
    def pitch_range(self) -> tuple[int, int]:
        ps = [n.pitch for n in self.notes]
        return (min(ps), max(ps)) if ps else (0, 0)


@dataclass(frozen=True, slots=True)
class Score:
    """A song read from a file: its tracks of notes and its timing."""

    tracks: tuple[Track, ...]
    tempo_map: TempoMap
    ticks_per_beat: int
    time_signatures: tuple[TimeSignature, ...] = ()
    source: str | None = None
    tempo_overridden: float | None = field(default=None)
    audio: dict | None = None  # for a recording: onsets, beats, tempo found in it (music.audio)

    @property
    def notes(self) -> list[Note]:
        """All notes of all tracks, in time order."""
        return sorted(
            (n for tr in self.tracks for n in tr.notes), key=lambda n: (n.start_tick, n.pitch)
        )

    @property
    def end_tick(self) -> int:
        return max((n.end_tick for tr in self.tracks for n in tr.notes), default=0)

    @property
    def duration_s(self) -> float:
        return self.tempo_map.tick_to_seconds(self.end_tick)

    def with_tempo(self, bpm: float) -> Score:
        """The same score played at one constant tempo (``--tempo``); notes keep their ticks."""
        tm = TempoMap.constant(self.ticks_per_beat, bpm)
        tracks = tuple(replace(tr, notes=_timed(tr.notes, tm)) for tr in self.tracks)
        return replace(self, tracks=tracks, tempo_map=tm, tempo_overridden=float(bpm))


def _timed(notes: Iterable[Note], tm: TempoMap) -> tuple[Note, ...]:
    out = []
    t2s = tm.tick_to_seconds
    for n in notes:
        s = t2s(n.start_tick)
        out.append(replace(n, start_s=s, duration_s=t2s(n.start_tick + n.duration_ticks) - s))
    return tuple(out)


@dataclass(slots=True)
class RawTrack:
    """What a reader collects for one part before timing: notes as tuples."""

    name: str
    notes: list[tuple[int, int, int, int, int]]  # start, duration, pitch, velocity, release
    channel: int | None
    is_drum: bool
    source_index: int
    program: int | None = None


def build_score(
    raw_tracks: Sequence[RawTrack],
    tempo_map: TempoMap,
    *,
    time_signatures: Sequence[TimeSignature] = (),
    source: str | None = None,
) -> Score:
    """Assemble a :class:`Score`: keep tracks with notes, sort notes, compute their seconds.

    Raises
    ------
    InputError
        If the song is longer than :data:`melomotion.limits.MAX_SONG_S` or its beat grid has
        more than :data:`melomotion.limits.MAX_BEATS` beats (checked before any note is timed).
    """
    from ..limits import MAX_BEATS, MAX_SONG_S

    t2s = tempo_map.tick_to_seconds
    end = max((s + max(d, 1) for raw in raw_tracks for s, d, *_ in raw.notes), default=0)
    if end // tempo_map.ticks_per_beat > MAX_BEATS:
        raise InputError(
            source,
            f"{end // tempo_map.ticks_per_beat:,} beats; more than {MAX_BEATS:,} is not a song "
            "melomotion can perform",
        )
    if t2s(end) > MAX_SONG_S:
        raise InputError(
            source, f"lasts {t2s(end) / 3600:.1f} hours; longer than {MAX_SONG_S // 3600} hours"
        )
    tracks: list[Track] = []
    for raw in raw_tracks:
        if not raw.notes:
            continue
        idx = len(tracks)
        ch = raw.channel if raw.channel is not None else 0
        notes = []
        for start, dur, pitch, vel, rel in sorted(raw.notes, key=lambda x: (x[0], x[2])):
            s = t2s(start)
            notes.append(Note(start, dur, pitch, vel, rel, idx, ch, s, t2s(start + dur) - s))
        tracks.append(
            Track(
                idx, raw.name, tuple(notes), raw.channel, raw.is_drum, raw.source_index, raw.program
            )
        )
    return Score(tuple(tracks), tempo_map, tempo_map.ticks_per_beat, tuple(time_signatures), source)


def select_track(score: Score, track: int | None = None) -> Track:
    """Choose the track whose notes become the melody.

    With ``track`` given, that track (0-based over the tracks that contain notes). Otherwise the
    automatic rule (:func:`melody_choice` says which track it picks and why):

    1. drum tracks (MIDI channel 10, or a MusE drum track) are not chosen while another track
       has notes; a song of drum tracks only dances to its busiest one;
    2. with one remaining track, that track;
    3. otherwise, among the tracks with at least a quarter as many notes as the busiest one
       (so a few high ornaments do not win), the one with the highest median pitch - the
       soprano of a chorale, the right hand of a piano piece; ties go to the earlier track.

    Raises
    ------
    InputError
        If the score has no notes or ``track`` is out of range.
    """
    if not score.tracks:
        raise InputError(score.source, "contains no notes")
    if track is not None:
        if not 0 <= track < len(score.tracks):
            raise InputError(
                score.source,
                f"track {track} does not exist; tracks with notes are 0..{len(score.tracks) - 1}",
            )
        return score.tracks[track]
    return melody_choice(score)[0]


def median_pitch(track: Track) -> float:
    """The median MIDI pitch of a track's notes (0 for a track without notes)."""
    ps = sorted(n.pitch for n in track.notes)
    if not ps:
        return 0.0
    m = len(ps) // 2
    return float(ps[m]) if len(ps) % 2 else (ps[m - 1] + ps[m]) / 2


def melody_choice(score: Score) -> tuple[Track, str]:
    """The track the automatic melody rule picks, and why (one sentence)."""
    if not score.tracks:
        raise InputError(score.source, "contains no notes")
    melodic = [tr for tr in score.tracks if not tr.is_drum]
    if not melodic:
        best = max(score.tracks, key=lambda tr: (len(tr.notes), -tr.index))
        return best, "only drum tracks: the busiest one"
    if len(melodic) == 1:
        why = "the only track with notes" if len(score.tracks) == 1 else "the only non-drum track"
        return melodic[0], why
    busiest = max(len(tr.notes) for tr in melodic)
    candidates = [tr for tr in melodic if 4 * len(tr.notes) >= busiest]
    best = max(candidates, key=lambda tr: (median_pitch(tr), -tr.index))
    return best, (
        f"highest median pitch ({median_pitch(best):g}) among the {len(candidates)} non-drum "
        f"tracks with at least a quarter of the busiest one's {busiest} notes"
    )
