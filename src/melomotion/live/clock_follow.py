"""A prepared performance that follows a DAW's tempo and transport (MIDI clock, Song Position).

MIDI beat clock (MIDI 1.0 specification, System Real-Time messages): 24 ``clock`` messages per
quarter note while the sequencer runs; ``start`` plays from the top, ``continue`` from where it
stopped, ``stop`` halts; ``songpos`` (Song Position Pointer) sets the position in sixteenth notes
(6 clocks each). The performance's own beat is ``bpm`` (the tempo it was made at); its time is
``position_in_beats * 60 / bpm``, so a DAW running faster plays it faster. Each cue is sent when
the performance time, run on at the DAW's current rate (measured from the last clocks), reaches
the cue's time minus its servo lead (travel at the speed limit plus the wire's time), so moves
land on their beats at any tempo. ``stop`` holds the pose (a transport stop is not an emergency
stop); a jump of the song position sends nothing for the cues skipped and moves on from there.
"""

from __future__ import annotations

import time
from bisect import bisect_left

CLOCKS_PER_BEAT = 24


class ClockFollower:
    def __init__(self, perf, driver, *, bpm: float, log=None):
        from ..errors import InputError

        if not 10 <= bpm <= 400:
            raise InputError(None, f"the performance's tempo must be 10..400 bpm, got {bpm:g}")
        self.perf = perf
        self.driver = driver
        self.bpm = bpm
        self.log = log
        self.times = [c.t for c in perf.cues]
        self.next = 0  # the next cue to send
        self.clocks = 0  # clocks since the song's start
        self.playing = False
        self.last_clock: float | None = None
        self.period = 60.0 / bpm / CLOCKS_PER_BEAT  # seconds per clock, measured
        self.pose = dict(perf.robot.home)
        self.sent: list[tuple[float, int]] = []  # (perf_counter, cue index)
        caps = driver.capabilities()
        self.fixed = caps.latency + (caps.tx_time(perf.joints) if caps.tx_time else 0.0)

    @property
    def position(self) -> float:
        """Where the song is, in the performance's seconds."""
        return self.clocks / CLOCKS_PER_BEAT * 60.0 / self.bpm

    def rate(self) -> float:
        """Performance seconds per wall second at the DAW's current tempo."""
        return (60.0 / self.bpm / CLOCKS_PER_BEAT) / self.period

    def handle(self, msg, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        kind = msg.type
        if kind == "start":
            self.clocks, self.playing, self.last_clock = 0, True, None
            self.next = 0
            self._say("start")
        elif kind == "continue":
            self.playing, self.last_clock = True, None
            self._say("continue")
        elif kind == "stop":
            self.playing = False
            self._say("stop", message="transport stopped: holding the pose")
        elif kind == "songpos":
            self.clocks = msg.pos * 6
            self.next = bisect_left(self.times, self.position)
            self._say("songpos", position_s=round(self.position, 6))
        elif kind == "clock" and self.playing:
            if self.last_clock is not None:
                dt = now - self.last_clock
                if 0 < dt < 1.0:
                    self.period += 0.2 * (dt - self.period)
            self.last_clock = now
            self.clocks += 1
        if self.playing:
            self._dispatch(now)

    def _dispatch(self, now: float) -> None:
        from ..drivers.base import Command

        pos, rate = self.position, self.rate()
        while self.next < len(self.times):
            cue = self.perf.cues[self.next]
            travel = max(
                (
                    abs(v - self.pose[n]) / self.perf.robot.joint(n).max_speed_dps
                    for n, v in cue.targets.items()
                ),
                default=0.0,
            )
            # the cue's time less its lead, the lead run at the performance's current rate
            if cue.t - (travel + self.fixed) * rate > pos + 1.0 / CLOCKS_PER_BEAT * 60 / self.bpm:
                break
            self.driver.send(Command(now, dict(cue.targets), None, cue.acceleration))
            self.pose.update(cue.targets)
            self.sent.append((now, self.next))
            self._say("command", cue=self.next, position_s=round(pos, 6))
            self.next += 1

    def _say(self, kind: str, **extra) -> None:
        if self.log is not None:
            self.log.write({"kind": kind, **extra})


def follow_clock(port, follower: ClockFollower, *, stop=None) -> None:
    """Feed a MIDI input ``port``'s real-time messages to ``follower`` until ``stop`` is set."""
    from .midi import messages

    for stamp, msg in messages(port, stop):
        follower.handle(msg, stamp)
