"""Melodic Surfaces and Rests (thesis 5.3.1.2.3, Fig. 5.13-5.15): the thesis's simplified
segmentation, in which a rest ends a surface.

A *rest* is a beat in which no note starts and none sounds. Consecutive rest beats form one
:class:`Rest`; consecutive other beats form one :class:`Surface`. A surface records (as Fig. 5.15):

- ``start_tick``: the start of its first beat; ``end_tick``: the last note-off in it;
  ``length_ticks = end_tick - start_tick``;
- one contour point per beat with onsets: ``amplitude`` the pitch of the loudest note (ties:
  earliest, then highest), ``time`` the beat's earliest onset, ``energy`` the mean of the squared
  note-on velocities of the beat's notes;
- ``notes`` grouped by beat.

A rest records start, end (the start of the next surface), its length in beats, and its energy: the
last contour energy of the surface before it (0 at the start), which is what Fig. 5.15 shows
(its text
says "note-off velocity", its data does not).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..music.score import Note, TempoMap
from .beats import Beat, sounding_beats


@dataclass(frozen=True, slots=True)
class ContourPoint:
    beat: int
    tick: int
    t: float
    amplitude: int  # MIDI pitch of the loudest note of the beat
    energy: float  # mean squared note-on velocity of the beat's notes


@dataclass(frozen=True, slots=True)
class Surface:
    start_tick: int
    end_tick: int
    start_s: float
    end_s: float
    first_beat: int
    n_beats: int
    contour: tuple[ContourPoint, ...]
    notes: tuple[tuple[Note, ...], ...]  # grouped by beat, beats with onsets only

    @property
    def length_ticks(self) -> int:
        return self.end_tick - self.start_tick

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass(frozen=True, slots=True)
class Rest:
    start_tick: int
    end_tick: int
    start_s: float
    end_s: float
    first_beat: int
    n_beats: int
    energy: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


def _loudest(notes: Sequence[Note]) -> Note:
    return min(notes, key=lambda n: (-n.velocity, n.start_tick, -n.pitch))


def segment_rests(beats: Sequence[Beat], tempo_map: TempoMap) -> tuple[Surface | Rest, ...]:
    """Split the beat grid into surfaces and rests, in order of occurrence."""
    if not beats:
        return ()
    tpb = tempo_map.ticks_per_beat
    all_notes = [n for b in beats for n in b.notes]
    covered = sounding_beats(all_notes, len(beats), tpb)
    t2s = tempo_map.tick_to_seconds
    out: list[Surface | Rest] = []
    i = 0
    last_energy = 0.0
    while i < len(beats):
        j = i
        while j < len(beats) and covered[j] == covered[i]:
            j += 1
        start_tick = beats[i].tick
        if covered[i]:
            group = [b for b in beats[i:j] if b.notes]
            contour = []
            for b in group:
                loud = _loudest(b.notes)
                first = min(n.start_tick for n in b.notes)
                energy = sum(n.velocity**2 for n in b.notes) / len(b.notes)
                contour.append(ContourPoint(b.index, first, t2s(first), loud.pitch, energy))
            end_tick = max(n.end_tick for b in group for n in b.notes)
            out.append(
                Surface(
                    start_tick,
                    end_tick,
                    t2s(start_tick),
                    t2s(end_tick),
                    i,
                    j - i,
                    tuple(contour),
                    tuple(b.notes for b in group),
                )
            )
            last_energy = contour[-1].energy
        else:
            end_tick = j * tpb
            out.append(
                Rest(start_tick, end_tick, t2s(start_tick), t2s(end_tick), i, j - i, last_energy)
            )
        i = j
    return tuple(out)
