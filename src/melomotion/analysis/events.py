"""Time Markers and Timed Events (thesis 5.3.1.2.1-5.3.1.2.2, eq. 5.10-5.14).

One timed event per beat that has notes. The note that speaks for the beat is the one with the
earliest start; among notes starting together the highest note-on velocity, then the highest pitch.
Its time is the beat's time marker; from it come

- displacement ``Pos = |pitch - basenote| / (|max pitch in the beat - basenote| + 1) * maxrange``
  (eq. 5.14; basenote 60, maxrange 1400 ASC16 counts = 60 degrees), and
- acceleration ``Acc = duration_ticks / ticks_per_beat * max_acc`` (eq. 5.13, max_acc 30).

Fig. 5.12's code adds 1 to Acc; Table 5.2, which the tests reproduce, does not, so neither do we.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..music.score import Note
from .beats import Beat
from .dynamics import amplitude_gradient

BASENOTE = 60
MAXRANGE = 1400.0
MAX_ACC = 30.0


@dataclass(frozen=True, slots=True)
class TimedEvent:
    """The event of one beat: its time marker, chosen note, displacement and acceleration."""

    beat: int
    t: float  # the time marker, seconds
    tick: int
    note: Note
    max_pitch: int
    pos: float  # displacement, in units of maxrange (ASC16 counts for the thesis)
    acc: float  # acceleration, ASC16 units
    gradient: float  # amplitude gradient of the chosen note, velocity per second (eq. 5.12)
    n_notes: int

    @property
    def pitch(self) -> int:
        return self.note.pitch

    @property
    def velocity(self) -> int:
        return self.note.velocity


def select_note(notes: Sequence[Note]) -> Note:
    """The note that speaks for a beat: earliest start, then loudest, then highest."""
    return min(notes, key=lambda n: (n.start_tick, -n.velocity, -n.pitch))


def timed_events(
    beats: Sequence[Beat],
    ticks_per_beat: int,
    *,
    basenote: int = BASENOTE,
    maxrange: float = MAXRANGE,
    max_acc: float = MAX_ACC,
) -> tuple[TimedEvent, ...]:
    """Compute the Timed Events of every beat that has notes (thesis Fig. 5.12, Table 5.2)."""
    out = []
    for beat in beats:
        if not beat.notes:
            continue
        note = select_note(beat.notes)
        max_pitch = max(n.pitch for n in beat.notes)
        pos = abs(note.pitch - basenote) / (abs(max_pitch - basenote) + 1) * maxrange
        acc = note.duration_ticks / ticks_per_beat * max_acc
        out.append(
            TimedEvent(
                beat.index,
                note.start_s,
                note.start_tick,
                note,
                max_pitch,
                pos,
                acc,
                amplitude_gradient(note),
                len(beat.notes),
            )
        )
    return tuple(out)


def time_markers(events: Sequence[TimedEvent]) -> list[float]:
    """The Time Markers list (seconds), one per timed event (thesis Fig. 5.11)."""
    return [e.t for e in events]
