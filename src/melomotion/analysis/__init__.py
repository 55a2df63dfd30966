"""Musical analysis of a song's melody track: the thesis's information extraction and more.

=====================  ==========================================================
:func:`analyze`        Score -> :class:`Analysis` (everything below, for one track)
:func:`beat_grid`      the beat-indexed S1 list (thesis 5.3.1.1)
:func:`timed_events`   Time Markers and Timed Events (thesis 5.3.1.2.1-2)
:func:`segment_rests`  Melodic Surfaces and Rests (thesis 5.3.1.2.3)
:func:`lbdm`           LBDM boundary strengths and phrases (Cambouropoulos 2001)
:func:`estimate_key`   Krumhansl-Schmuckler key
=====================  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass

from ..music.score import Score, Track, select_track
from .beats import Beat, beat_grid
from .dynamics import Key, amplitude_gradient, estimate_key
from .events import BASENOTE, MAX_ACC, MAXRANGE, TimedEvent, time_markers, timed_events
from .lbdm import LBDM, lbdm
from .surfaces import Rest, Surface, segment_rests


@dataclass(frozen=True, slots=True)
class Analysis:
    """What the choreography stage needs to know about a song. Built by :func:`analyze`."""

    source: str | None
    track: Track
    score: Score
    beats: tuple[Beat, ...]
    events: tuple[TimedEvent, ...]
    segments: tuple[Surface | Rest, ...]
    boundaries: LBDM
    key: Key | None
    basenote: int
    maxrange: float
    max_acc: float

    @property
    def ticks_per_beat(self) -> int:
        return self.score.ticks_per_beat

    @property
    def tempo_map(self):
        return self.score.tempo_map

    @property
    def markers(self) -> list[float]:
        return time_markers(self.events)

    @property
    def surfaces(self) -> list[Surface]:
        return [s for s in self.segments if isinstance(s, Surface)]

    @property
    def rests(self) -> list[Rest]:
        return [s for s in self.segments if isinstance(s, Rest)]

    @property
    def duration_s(self) -> float:
        return self.score.duration_s

    def to_dict(self) -> dict:
        """A JSON-ready summary (what ``melomotion analyze --json`` prints)."""
        tm = self.tempo_map
        return {
            "source": self.source,
            "track": {
                "index": self.track.index,
                "name": self.track.name,
                "channel": self.track.channel,
                "notes": len(self.track.notes),
            },
            "ticks_per_beat": self.ticks_per_beat,
            "duration_s": self.duration_s,
            "tempo": {
                "bpm": tm.bpm_at(0),
                "overridden": self.score.tempo_overridden is not None,
                "changes": [
                    {"tick": t, "bpm": 60e6 / us, "us_per_beat": us} for t, us in tm.changes
                ],
            },
            "key": None if self.key is None else {"name": self.key.name, "r": self.key.correlation},
            "onsets": (
                list(self.score.audio["onsets"])
                if self.score.audio
                else sorted({n.start_s for n in self.track.notes})
            ),
            "beats": [
                {"index": b.index, "tick": b.tick, "t": b.t, "notes": len(b.notes)}
                for b in self.beats
            ],
            "recording": _recording(self.score.audio),
            "markers": self.markers,
            "events": [
                {
                    "beat": e.beat,
                    "t": e.t,
                    "tick": e.tick,
                    "pitch": e.pitch,
                    "velocity": e.velocity,
                    "duration_ticks": e.note.duration_ticks,
                    "max_pitch": e.max_pitch,
                    "pos": e.pos,
                    "acc": e.acc,
                    "gradient": e.gradient,
                    "notes": e.n_notes,
                }
                for e in self.events
            ],
            "surfaces": [
                {
                    "start_tick": s.start_tick,
                    "end_tick": s.end_tick,
                    "start_s": s.start_s,
                    "end_s": s.end_s,
                    "length_ticks": s.length_ticks,
                    "beats": s.n_beats,
                    "contour_amplitudes": [c.amplitude for c in s.contour],
                    "contour_ticks": [c.tick for c in s.contour],
                    "contour_times": [c.t for c in s.contour],
                    "contour_energy": [c.energy for c in s.contour],
                    "notes": sum(len(g) for g in s.notes),
                }
                for s in self.surfaces
            ],
            "rests": [
                {
                    "start_tick": r.start_tick,
                    "end_tick": r.end_tick,
                    "start_s": r.start_s,
                    "end_s": r.end_s,
                    "beats": r.n_beats,
                    "energy": r.energy,
                }
                for r in self.rests
            ],
            "phrases": [
                {
                    "start_s": p.start_s,
                    "end_s": p.end_s,
                    "start_tick": p.start_tick,
                    "end_tick": p.end_tick,
                    "notes": p.last_note - p.first_note + 1,
                }
                for p in self.boundaries.phrases
            ],
            "lbdm": {
                "strengths": list(self.boundaries.strengths),
                "boundaries": list(self.boundaries.boundaries),
            },
        }


def analyze(
    score: Score,
    *,
    track: int | None = None,
    basenote: int = BASENOTE,
    maxrange: float = MAXRANGE,
    max_acc: float = MAX_ACC,
) -> Analysis:
    """Analyse the melody track of ``score``.

    Parameters
    ----------
    score : Score
    track : int, optional
        Index of the melody track (0-based over tracks with notes); default: the automatic rule of
        :func:`~melomotion.music.score.select_track`.
    basenote, maxrange, max_acc
        The thesis constants of eq. 5.13-5.14 (60, 1400 counts, 30).

    Returns
    -------
    Analysis
    """
    tr = select_track(score, track)
    beats = beat_grid(tr.notes, score.tempo_map)
    events = timed_events(
        beats, score.ticks_per_beat, basenote=basenote, maxrange=maxrange, max_acc=max_acc
    )
    segments = segment_rests(beats, score.tempo_map)
    key = estimate_key(n for t in score.tracks if not t.is_drum for n in t.notes)
    return Analysis(
        score.source,
        tr,
        score,
        beats,
        events,
        segments,
        lbdm(tr.notes),
        key,
        basenote,
        maxrange,
        max_acc,
    )


__all__ = [
    "LBDM",
    "Analysis",
    "Beat",
    "Key",
    "Rest",
    "Surface",
    "TimedEvent",
    "amplitude_gradient",
    "analyze",
    "beat_grid",
    "estimate_key",
    "lbdm",
    "segment_rests",
    "time_markers",
    "timed_events",
]


def _recording(audio: dict | None) -> dict | None:
    """What the analyzer found in a recording: the tracked beats themselves (not the beat grid
    of the tempo map), downbeats, the meter, and the tempo with its octave's confidence."""
    if not audio:
        return None
    return {
        "analyzer": audio.get("analyzer"),
        "beats": [float(t) for t in audio.get("beats", [])],
        "downbeats": [float(t) for t in audio.get("downbeats", [])],
        "meter": audio.get("meter"),
        "tempo": {
            "bpm": audio.get("tempo_bpm"),
            "octave_confidence": audio.get("tempo_confidence"),
            "alternatives_bpm": audio.get("tempo_alternatives"),
        },
        "seconds": audio.get("seconds"),
    }
