"""How loud a song sounds, from its notes: a perceptual model of the synthesised audio.

The choreography dances to this loudness. It models what the show's synthesiser (FluidSynth with
a General MIDI SoundFont, :mod:`melomotion.music.synth`) makes of the notes, and was checked
against that audio (``tests/test_loudness.py``: the model's 1 s levels against the RMS level of
FluidSynth renders of corpus pieces), not against the choreography's own measure:

- **velocity to level**: ``40 log10(velocity / 127)`` dB, the SoundFont 2.01 default modulator
  (note-on velocity to initial attenuation, negative concave, 960 cB) as FluidSynth applies it:
  measured on FluidR3 for piano, strings, violin, flute and choir, velocity 96 is -4.9 dB, 64 is
  -11.9 dB, 32 is -24.0 dB, 16 is -36 dB against 127 (the old model, power in proportion to
  velocity squared, gave half that contrast);
- **instrument**: struck and plucked instruments (General MIDI pianos, chromatic percussion,
  guitars, basses, harp, timpani, pizzicato, plucked ethnic instruments, and the drums) decay
  while held, ``DECAY_C4_DB_S`` (11 dB/s, measured on FluidR3's piano at middle C) doubling every
  two octaves up and halving every two octaves down (drums: ``DRUM_DECAY_DB_S``); bowed, blown
  and sung ones hold their level;
- **release**: after the note-off the sound fades at ``RELEASE_DB_S``;
- **voices**: the powers of the sounding notes add;
- **channels**: a note-off ends every note of its pitch sounding on its MIDI channel, as in the
  synthesiser: two parts written on one channel (as music21 writes a string quartet's violins)
  cut each other's unisons short.

For a recording (a Score read from audio, whose ``audio`` holds the K-weighted power of the
sound, :func:`melomotion.music.level.k_weighted_power`) the measured power is used instead of
the model.

The result is a power envelope on a ``FRAME_S`` grid; :meth:`PerceivedLoudness.db_between` is
the level (dB re velocity 127 of one voice) of the power averaged over an interval, and
:meth:`PerceivedLoudness.level_between` places it in the piece's own range (its 5th to 95th
percentile of 1 s levels over the music, at least ``MIN_RANGE_DB``), 0..1, so a soft passage
stays soft and a steady piece steady.

Not modelled: channel volume and expression controllers (CC 7, CC 11), the sustain pedal, the
level differences between instruments (within 5 dB on FluidR3), and the ear's frequency
weighting.
"""

from __future__ import annotations

import math
from bisect import bisect_right

FRAME_S = 0.01
DECAY_C4_DB_S = 11.0
DRUM_DECAY_DB_S = 30.0
RELEASE_DB_S = 60.0
FLOOR_DB = -90.0
PERCENTILES = (5, 95)
MIN_RANGE_DB = 3.0  # under this, a piece is steady: its level stays near the middle


def velocity_db(velocity: int) -> float:
    """The level (dB) of a note of ``velocity`` against one of velocity 127."""
    return 40 * math.log10(max(velocity, 1) / 127)


def decays(program: int | None, is_drum: bool) -> bool:
    """Whether a General MIDI instrument's sound decays while the key is held."""
    if is_drum:
        return True
    p = 0 if program is None else program
    return p <= 15 or 24 <= p <= 39 or p in (45, 46, 47) or 104 <= p <= 119


def decay_db_s(pitch: int, is_drum: bool) -> float:
    """How fast a struck or plucked note fades while held (dB per second)."""
    if is_drum:
        return DRUM_DECAY_DB_S
    return DECAY_C4_DB_S * 2 ** ((pitch - 60) / 24)


def _sounding_ends(channels) -> list[float]:
    """When each note stops sounding: its own note-off, or an earlier note-off of the same pitch
    on the same channel (``channels``: (channel, notes) per track, in track order)."""
    import bisect

    offs: dict[tuple[int, int], list[float]] = {}
    for ch, notes in channels:
        for n in notes:
            offs.setdefault((ch, n.pitch), []).append(n.end_s)
    for v in offs.values():
        v.sort()
    out = []
    for ch, notes in channels:
        for n in notes:
            v = offs[(ch, n.pitch)]
            k = bisect.bisect_right(v, n.start_s)
            out.append(min(n.end_s, v[k]) if k < len(v) else n.end_s)
    return out


def _group_rate(pitch: int, program: int | None, is_drum: bool) -> tuple[int, float]:
    """The decay group of a note and its rate in nepers per second: struck and plucked notes by
    octave (each octave's rate that of its middle), drums, and sustained notes (rate 0)."""
    if not decays(program, is_drum):
        return 0, 0.0
    if is_drum:
        return 1, DRUM_DECAY_DB_S * _NEPER
    octave = (pitch - 60) // 12
    return 2 + octave + 6, decay_db_s(60 + 12 * octave + 6, False) * _NEPER


_NEPER = math.log(10) / 10  # dB of power to nepers
_RELEASE = -1  # the group of released notes
_TINY = 1e-12


class _Envelope:
    """A sum of exponentially decaying powers, integrated exactly between events: notes start
    (their group gains ``p0``) and end (their remaining power moves to the release group). Each
    group decays at its own rate; between events every active group's integral is closed-form.
    Pure Python, ``O(events x active groups)``, so the dance needs no numpy."""

    def __init__(self, items):
        # items: (start, end, p0, group, rate)
        events = []
        for k, (t0, t1, _p0, _g, _rate) in enumerate(items):
            events.append((t0, 1, k))
            events.append((max(t1, t0), 0, k))
        events.sort()
        rates: dict[int, float] = {_RELEASE: RELEASE_DB_S * _NEPER}
        for _t0, _t1, _p0, g, rate in items:
            rates[g] = rate
        self.rates = rates
        level: dict[int, float] = {}
        now, area = 0.0, 0.0
        times, areas, states = [0.0], [0.0], [()]
        exp = math.exp
        get = level.get
        for t, kind, k in events:
            if t > now:  # every active group decays from now to t (inlined: the hot loop)
                dt = t - now
                for g2, v in tuple(level.items()):
                    r = rates[g2]
                    if r == 0.0:
                        area += v * dt
                        continue
                    f = exp(-r * dt)
                    area += v * (1.0 - f) / r
                    v *= f
                    if v > _TINY:
                        level[g2] = v
                    else:
                        del level[g2]
                now = t
                times.append(now)
                areas.append(area)
                states.append(())  # filled in once the events at this instant are in
            t0, t1, p0, g, rate = items[k]
            if kind:
                level[g] = get(g, 0.0) + p0
            else:
                left = p0 * exp(-rate * (t1 - t0)) if t1 > t0 else p0
                v = get(g, 0.0) - left
                level[g] = v if v > 0.0 else 0.0
                level[_RELEASE] = get(_RELEASE, 0.0) + left
            states[-1] = tuple(level.items())
        self.times, self.areas, self.states = times, areas, states

    def integral(self, t: float) -> float:
        i = bisect_right(self.times, t) - 1
        if i < 0:
            return 0.0
        dt = t - self.times[i]
        total = self.areas[i]
        if dt > 0:
            rates, exp = self.rates, math.exp
            for g, v in self.states[i]:
                r = rates[g]
                total += v * dt if r == 0.0 else v * (1.0 - exp(-r * dt)) / r
        return total


class _Frames:
    """A measured power (a recording's K-weighted frames) as a prefix sum over its frames."""

    def __init__(self, power, rate: float):
        from itertools import accumulate

        top = max(max(power, default=0.0), 1e-20)
        self.rate = rate
        self.csum = [0.0, *accumulate(float(v) / top for v in power)]

    def integral(self, t: float) -> float:
        x = min(max(t * self.rate, 0.0), len(self.csum) - 1)
        i = int(x)
        frac = x - i
        nxt = self.csum[min(i + 1, len(self.csum) - 1)]
        return (self.csum[i] + frac * (nxt - self.csum[i])) / self.rate


class PerceivedLoudness:
    """The modelled (or, for a recording, measured) power of a
    :class:`~melomotion.music.score.Score`'s sound over time (module docstring)."""

    def __init__(self, score, *, drums: bool = True):
        tracks = [tr for tr in score.tracks if drums or not tr.is_drum]
        ends = _sounding_ends(
            [(tr.channel if tr.channel is not None else -1 - tr.index, tr.notes) for tr in tracks]
        )
        notes = [(n, tr) for tr in tracks for n in tr.notes]
        self.span = (
            min((n.start_s for n, _tr in notes), default=0.0),
            max((n.end_s for n, _tr in notes), default=0.0),
        )
        audio = getattr(score, "audio", None) or {}
        if audio.get("power") is not None and len(audio["power"]):
            self._env: _Envelope | _Frames = _Frames(audio["power"], float(audio["power_rate"]))
            self.span = (0.0, len(audio["power"]) / float(audio["power_rate"]))
        else:
            items = []
            groups: dict[tuple, tuple[int, float]] = {}  # (pitch, program, drum) -> group, rate
            powers: dict[int, float] = {}  # velocity -> power
            for (n, tr), end in zip(notes, ends, strict=True):
                key = (n.pitch, tr.program, tr.is_drum)
                gr = groups.get(key)
                if gr is None:
                    gr = groups[key] = _group_rate(n.pitch, tr.program, tr.is_drum)
                p0 = powers.get(n.velocity)
                if p0 is None:
                    p0 = powers[n.velocity] = 10 ** (velocity_db(n.velocity) / 10)
                items.append((n.start_s, end, p0, gr[0], gr[1]))
            self._env = _Envelope(items)
        lo, hi = self.span
        # the piece's range: its 1 s levels, every half second (each grid point integrated once)
        grid = [self._env.integral(lo + 0.5 * k) for k in range(int((hi - lo) / 0.5) + 1)]
        floor = 10 ** (FLOOR_DB / 10)
        levels = sorted(
            10 * math.log10(p) if p > floor else FLOOR_DB
            for p in (max(b - a, 0.0) for a, b in zip(grid, grid[2:], strict=False))
        ) or [FLOOR_DB]
        self.low, self.high = (_percentile(levels, q) for q in PERCENTILES)

    def power_between(self, a: float, b: float) -> float:
        """The mean power from ``a`` to ``b`` seconds (over one frame at ``a`` when ``b <= a``)."""
        if b <= a:
            b = a + FRAME_S
        return max(self._env.integral(b) - self._env.integral(a), 0.0) / (b - a)

    def db_between(self, a: float, b: float) -> float:
        p = self.power_between(a, b)
        return 10 * math.log10(p) if p > 10 ** (FLOOR_DB / 10) else FLOOR_DB

    def level_between(self, a: float, b: float, min_range_db: float = MIN_RANGE_DB) -> float:
        """The loudness from ``a`` to ``b`` within the piece's own range, 0 (its quiet end) to 1
        (its loud end). A piece whose range is under ``min_range_db`` is spread over that much
        around its middle, so a steady piece stays near 0.5 instead of swinging from still to
        wild on a decibel or two."""
        return self.levels_between([(a, b)], min_range_db)[0]

    def levels_between(
        self, windows: list[tuple[float, float]], min_range_db: float = MIN_RANGE_DB
    ) -> list[float]:
        """:meth:`level_between` of each ``(a, b)`` window, the same numbers in one call (the
        expressive planner asks for one per note)."""
        span = max(self.high - self.low, min_range_db, 1e-6)
        mid = (self.high + self.low) / 2
        floor = 10 ** (FLOOR_DB / 10)
        integral, log10 = self._env.integral, math.log10
        out = []
        for a, b in windows:
            if b <= a:
                b = a + FRAME_S
            p = max(integral(b) - integral(a), 0.0) / (b - a)
            db = 10 * log10(p) if p > floor else FLOOR_DB
            out.append(min(max(0.5 + (db - mid) / span, 0.0), 1.0))
        return out


def _percentile(sorted_values: list[float], q: float) -> float:
    """The ``q``-th percentile of sorted values, linearly interpolated (numpy's default)."""
    x = (len(sorted_values) - 1) * q / 100
    i = int(x)
    j = min(i + 1, len(sorted_values) - 1)
    return sorted_values[i] + (x - i) * (sorted_values[j] - sorted_values[i])
