"""Loudness and key.

=========================  ==================================================================
:func:`amplitude_gradient` thesis eq. 5.12: (note-off velocity - note-on velocity) / length
:func:`estimate_key`       Krumhansl-Schmuckler key finding with the Krumhansl-Kessler profiles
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
