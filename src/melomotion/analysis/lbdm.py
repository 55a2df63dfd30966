"""Local Boundary Detection Model (Cambouropoulos 2001), the full model the thesis simplified.

Reference: E. Cambouropoulos, "The Local Boundary Detection Model (LBDM) and its application in the
study of expressive timing", ICMC 2001; MIDI Toolbox ``boundary.m`` (Eerola & Toiviainen 2004) for
the weights. Formulas as in ``reference/algorithms.md``:

- profiles over the intervals between consecutive notes k, k+1: pitch ``|p[k+1] - p[k]|``,
  inter-onset ``on[k+1] - on[k]``, rest ``max(0, on[k+1] - off[k])`` (seconds);
- degree of change ``r(a, b) = |a - b| / (a + b)`` (0 when both are 0);
- strength ``s[k] = x[k] * (r(x[k-1], x[k]) + r(x[k], x[k+1]))``, each profile normalised by its
  maximum; ``B = 0.25 s_pitch + 0.5 s_ioi + 0.25 s_rest``;
- a boundary after note k where ``B[k]`` is a local maximum at or above ``threshold`` (0.5).

The model wants a monophonic line; :func:`monophonic_line` keeps the highest note of each onset.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..music.score import Note

WEIGHTS = (0.25, 0.50, 0.25)  # pitch, inter-onset interval, rest
THRESHOLD = 0.5


@dataclass(frozen=True, slots=True)
class Phrase:
    first_note: int  # index into the monophonic line
    last_note: int
    start_s: float
    end_s: float
    start_tick: int
    end_tick: int


@dataclass(frozen=True, slots=True)
class LBDM:
    line: tuple[Note, ...]  # the monophonic line analysed
    strengths: tuple[float, ...]  # B[k] for the interval after note k; len(line) - 1 values
    boundaries: tuple[int, ...]  # k such that a new phrase starts at note k + 1
    phrases: tuple[Phrase, ...]


def monophonic_line(notes: Sequence[Note]) -> list[Note]:
    """The skyline of a track: at each onset tick, its highest note."""
    best: dict[int, Note] = {}
    for n in notes:
        cur = best.get(n.start_tick)
        if cur is None or n.pitch > cur.pitch:
            best[n.start_tick] = n
    return [best[t] for t in sorted(best)]


def _change(a: float, b: float) -> float:
    return abs(a - b) / (a + b) if a + b > 0 else 0.0


def _strength(x: Sequence[float]) -> list[float]:
    n = len(x)
    s = []
    for k in range(n):
        left = _change(x[k - 1], x[k]) if k > 0 else 0.0
        right = _change(x[k], x[k + 1]) if k + 1 < n else 0.0
        s.append(x[k] * (left + right))
    peak = max(s, default=0.0)
    return [v / peak for v in s] if peak > 0 else [0.0] * n


def lbdm(notes: Sequence[Note], *, threshold: float = THRESHOLD, weights=WEIGHTS) -> LBDM:
    """Boundary strengths and phrases of a melody line.

    Parameters
    ----------
    notes : sequence of Note
        A track's notes; reduced to its monophonic skyline first.
    threshold : float
        Minimum combined strength of a boundary.

    Examples
    --------
    Four even notes, a long gap, four even notes: one boundary, after the fourth note.
    """
    line = monophonic_line(notes)
    if len(line) < 2:
        phrases = (
            (Phrase(0, 0, line[0].start_s, line[0].end_s, line[0].start_tick, line[0].end_tick),)
            if line
            else ()
        )
        return LBDM(tuple(line), (), (), phrases)
    pitch = [abs(b.pitch - a.pitch) for a, b in zip(line, line[1:], strict=False)]
    ioi = [b.start_s - a.start_s for a, b in zip(line, line[1:], strict=False)]
    rest = [max(0.0, b.start_s - a.end_s) for a, b in zip(line, line[1:], strict=False)]
    sp, si, sr = _strength(pitch), _strength(ioi), _strength(rest)
    wp, wi, wr = weights
    strengths = [wp * a + wi * b + wr * c for a, b, c in zip(sp, si, sr, strict=True)]
    n = len(strengths)
    bounds = []
    for k, v in enumerate(strengths):
        if v < threshold:
            continue
        if (k == 0 or v > strengths[k - 1]) and (k == n - 1 or v >= strengths[k + 1]):
            bounds.append(k)
    phrases: list[Phrase] = []
    first = 0
    for k in [*bounds, len(line) - 1]:
        seg = line[first : k + 1]
        end_tick = max(x.end_tick for x in seg)
        end_s = max(x.end_s for x in seg)
        phrases.append(Phrase(first, k, seg[0].start_s, end_s, seg[0].start_tick, end_tick))
        first = k + 1
    return LBDM(tuple(line), tuple(strengths), tuple(bounds), tuple(phrases))
