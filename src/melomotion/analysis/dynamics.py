"""Loudness and key.

=========================  ==================================================================
:func:`amplitude_gradient` thesis eq. 5.12: (note-off velocity - note-on velocity) / length
:func:`estimate_key`       Krumhansl-Schmuckler key finding with the Krumhansl-Kessler profiles
:func:`mean_loudness`      loudness of the sounding notes averaged over time intervals
:func:`texture_loudness`   the same over every non-drum track of a score
=========================  ==================================================================
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from ..music.score import Note

PITCH_NAMES = ("C", "C#", "D", "Eb", "E", "F", "F#", "G", "Ab", "A", "Bb", "B")
# Krumhansl & Kessler (1982) probe-tone profiles, as listed in reference/algorithms.md
KK_MAJOR = (6.35, 2.23, 3.48, 2.33, 4.38, 4.09, 2.52, 5.19, 2.39, 3.66, 2.29, 2.88)
KK_MINOR = (6.33, 2.68, 3.52, 5.38, 2.60, 3.53, 2.54, 4.75, 3.98, 2.69, 3.34, 3.17)


def amplitude_gradient(note: Note) -> float:
    """Rate of change of a note's amplitude over its length (thesis eq. 5.12).

    ``(release_velocity - velocity) / duration_s`` in velocity units per second: positive is a
    crescendo within the note, negative a decrescendo, 0 a steady note (and a note of no length).
    """
    if note.duration_s <= 0:
        return 0.0
    return (note.release_velocity - note.velocity) / note.duration_s


@dataclass(frozen=True, slots=True)
class Key:
    tonic: int  # pitch class 0..11
    mode: str  # "major" | "minor"
    correlation: float

    @property
    def name(self) -> str:
        return f"{PITCH_NAMES[self.tonic]} {self.mode}"


def _pearson(x: Iterable[float], y: Iterable[float]) -> float:
    x, y = list(x), list(y)
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else 0.0


def estimate_key(notes: Iterable[Note]) -> Key | None:
    """Krumhansl-Schmuckler key estimate (Krumhansl 1990, ch. 4).

    Pearson correlation of the duration-weighted pitch-class histogram with the 24 rotations of the
    Krumhansl-Kessler major and minor profiles; the best one is the key. ``None`` without notes.
    """
    hist = [0.0] * 12
    for n in notes:
        hist[n.pitch % 12] += max(n.duration_s, 1e-3)
    if not any(hist):
        return None
    best: Key | None = None
    for mode, profile in (("major", KK_MAJOR), ("minor", KK_MINOR)):
        for tonic in range(12):
            rotated = [profile[(pc - tonic) % 12] for pc in range(12)]
            r = _pearson(hist, rotated)
            if best is None or r > best.correlation:
                best = Key(tonic, mode, r)
    return best


def mean_loudness(notes: Iterable[Note], starts, ends) -> list[float]:
    """Loudness of the sounding notes, averaged over each interval ``[starts[i], ends[i])``.

    A note's sound has the power ``velocity ** 2`` while it sounds (no decay model), the notes
    sounding together add their powers, and the result is the root of the power averaged over
    the interval's time (0 where nothing sounds); an interval of no length gives the loudness at
    its start. A note counts for exactly the time it sounds, so an interval where one note ends and
    the next begins is as loud as either, not as both. Pure Python (a sweep over the note-ons and
    note-offs, then a binary search per interval), so the dance needs no numpy.
    """
    return LoudnessCurve(notes).mean(starts, ends)


class LoudnessCurve:
    """The power of the sounding notes over time, built once (a sweep over note-ons and -offs),
    then averaged over any number of intervals in ``O(log n)`` each (see :func:`mean_loudness`)."""

    def __init__(self, notes: Iterable[Note]):
        changes = []
        for n in notes:
            if n.end_s > n.start_s:
                p = float(n.velocity) ** 2
                changes.append((n.start_s, p))
                changes.append((n.end_s, -p))
        changes.sort(key=lambda c: c[0])
        times: list[float] = []
        level: list[float] = []  # power from times[k] to times[k + 1]
        cur = 0.0
        for t, dp in changes:
            cur += dp
            if times and t == times[-1]:
                level[-1] = max(cur, 0.0)
            else:
                times.append(t)
                level.append(max(cur, 0.0))
        area = [0.0]  # integral of the power up to times[k]
        for k in range(1, len(times)):
            area.append(area[-1] + level[k - 1] * (times[k] - times[k - 1]))
        self.times, self.level, self.area = times, level, area

    def _integral(self, t: float) -> float:
        import bisect

        k = bisect.bisect_right(self.times, t) - 1
        return 0.0 if k < 0 else self.area[k] + self.level[k] * (t - self.times[k])

    def mean(self, starts, ends) -> list[float]:
        import bisect

        s0, e0 = [float(x) for x in starts], [float(x) for x in ends]
        if not self.times:
            return [0.0] * len(s0)
        out = []
        for a, b in zip(s0, e0, strict=True):
            if b > a:
                avg = (self._integral(b) - self._integral(a)) / (b - a)
            else:
                k = bisect.bisect_right(self.times, a) - 1
                avg = self.level[k] if k >= 0 else 0.0
            out.append(math.sqrt(max(avg, 0.0)))
        return out


def texture_loudness(score, starts, ends) -> list[float]:
    """:func:`mean_loudness` of the whole texture: the notes of all non-drum tracks of ``score``."""
    return texture_curve(score).mean(starts, ends)


def texture_curve(score) -> LoudnessCurve:
    """The :class:`LoudnessCurve` of all non-drum tracks of ``score``."""
    return LoudnessCurve(n for tr in score.tracks if not tr.is_drum for n in tr.notes)
