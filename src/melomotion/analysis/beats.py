"""The beat grid: the thesis's beat-indexed S1 list (thesis 5.3.1.1, Fig. 5.8-5.10).

A beat is ``ticks_per_beat`` ticks long; a note belongs to the beat in which it starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..music.score import Note, TempoMap


@dataclass(frozen=True, slots=True)
class Beat:
    """One beat of the grid: where it starts and the notes that start in it (in time order)."""

    index: int
    tick: int
    t: float
    notes: tuple[Note, ...]


def beat_grid(notes: Sequence[Note], tempo_map: TempoMap) -> tuple[Beat, ...]:
    """Group notes by the beat they start in (the thesis's S1).

    Parameters
    ----------
    notes : sequence of Note
        The melody track's notes, in any order.
    tempo_map : TempoMap
        Gives ``ticks_per_beat`` and the beat start times.

    Returns
    -------
    tuple of Beat
        Every beat from 0 up to the one holding the end of the last note, empty beats included.

    Examples
    --------
    A note at tick 1532 with 384 ticks per beat lies in beat 3 (ticks 1152..1535).
    """
    tpb = tempo_map.ticks_per_beat
    if not notes:
        return ()
    end = max(n.start_tick + max(n.duration_ticks, 1) for n in notes)
    n_beats = (end + tpb - 1) // tpb
    buckets: list[list[Note]] = [[] for _ in range(n_beats)]
    for n in notes:
        buckets[n.start_tick // tpb].append(n)
    t2s = tempo_map.tick_to_seconds
    return tuple(
        Beat(
            i,
            i * tpb,
            t2s(i * tpb),
            tuple(sorted(b, key=lambda n: (n.start_tick, -n.velocity, -n.pitch))),
        )
        for i, b in enumerate(buckets)
    )


def sounding_beats(notes: Sequence[Note], n_beats: int, ticks_per_beat: int) -> list[bool]:
    """For each beat, whether any note starts or sounds in it (a beat with neither is a rest)."""
    covered = [False] * n_beats
    for n in notes:
        first = n.start_tick // ticks_per_beat
        last = (n.start_tick + max(n.duration_ticks, 1) - 1) // ticks_per_beat
        for b in range(first, min(last, n_beats - 1) + 1):
            covered[b] = True
    return covered
