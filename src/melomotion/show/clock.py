"""Clocks for a show. One clock rules: the audio output's when audio plays, else the monotonic one.

Every clock gives show time in seconds (0 = the first sample of the music) and can wait until a
show time. :class:`SimulatedClock` jumps instead of waiting, so tests never sleep.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...

    def sleep_until(self, t: float) -> None: ...

    def reset(self, t: float) -> None:
        """Make the clock read ``t`` now (the runner starts a show at minus its pre-roll)."""


class SimulatedClock:
    """A clock that advances only when asked to wait: dispatches happen exactly on time."""

    def __init__(self, start: float = 0.0):
        self.t = start

    def now(self) -> float:
        return self.t

    def sleep_until(self, t: float) -> None:
        if t > self.t:
            self.t = t

    def advance(self, dt: float) -> None:
        self.t += dt

    def reset(self, t: float) -> None:
        self.t = t


SPIN_S = 0.002  # the last 2 ms of a wait are spent spinning: time.sleep overshoots by ~0.1-1 ms


def wait_until(now, t: float, slice_s: float | None = None) -> None:
    """Sleep until ``now() >= t``, spinning the last ``SPIN_S`` for precision."""
    while True:
        left = t - now()
        if left <= 0:
            return
        if left > SPIN_S:
            time.sleep(left - SPIN_S if slice_s is None else min(left - SPIN_S, slice_s))


class MonotonicClock:
    """``time.perf_counter`` based; show time ``start`` at construction."""

    def __init__(self, start: float = 0.0):
        self._origin = time.perf_counter() - start

    def reset(self, t: float) -> None:
        self._origin = time.perf_counter() - t

    def now(self) -> float:
        return time.perf_counter() - self._origin

    def sleep_until(self, t: float) -> None:
        wait_until(self.now, t)


class AudioClock:
    """Show time from an audio player's position (frames played, corrected to the DAC), between
    audio callbacks interpolated with the monotonic clock; before the audio starts (pre-roll), the
    monotonic clock counting up to 0."""

    def __init__(self, player, start: float = 0.0):
        self.player = player
        self._pre = MonotonicClock(start)

    def reset(self, t: float) -> None:
        self._pre.reset(t)

    def now(self) -> float:
        pos = self.player.position()
        return self._pre.now() if pos is None else pos

    def sleep_until(self, t: float) -> None:
        wait_until(self.now, t, slice_s=0.005)  # short slices: the audio clock moves in blocks
