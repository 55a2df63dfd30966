"""A prepared performance that follows a DAW's tempo and transport (MIDI clock, Song Position).

MIDI beat clock (MIDI 1.0 specification, System Real-Time messages): 24 ``clock`` messages per
quarter note while the sequencer runs; ``start`` plays from the top, ``continue`` from where it
stopped, ``stop`` halts; ``songpos`` (Song Position Pointer) sets the position in sixteenth notes
(6 clocks each). After ``start`` or ``continue`` the sequence plays "at the time of the next
clock": that clock is the position itself (beat 0 after ``start``), and each clock after it one
more 24th of a beat. Counted from the message instead, every move went a clock early.

**The song's tempo.** The clock counts quarter notes; a performance's cues are in seconds of its
song. A performance keeps its song's tempo map (``source["tempo_map"]``: ``[quarter, bpm]`` pairs,
as the song's MIDI file has them, or a recording's tracked beats), and the DAW's position in quarter
notes is the song's time through that map (:meth:`ClockFollower.seconds`), so a song with tempo
changes, played by a DAW with the same tempo map, is followed through them, and a DAW running faster
plays the performance faster. ``listen --bpm`` instead says the performance's tempo (one tempo); a
performance made before it kept its map, with neither, is followed as made at 120 bpm, and
``listen`` says so. Each frame is sent when the song's time, run on at the DAW's current rate
(measured from the last clocks), reaches its cue's time minus its lead (below), so moves land on
their beats at any tempo. ``stop`` holds the pose (a transport stop is not an emergency stop); a
jump of the song position sends nothing for the cues skipped and moves on from there, stopped
(``stop``, ``songpos``, ``continue``) or playing (a DAW's loop sends ``songpos`` between two
clocks: the next clock is the new position, and the show is planned again from it at once, no
move leaving before the one on its way has landed). Before the
tempo map, a performance made from K. 545 (132 bpm) was followed as made at 120: at the DAW's 132 it
ran 10 % fast.

**Between clocks.** A clock comes every 1/24 of a beat: 20.8 ms at 120 bpm, 41.7 ms at 60. The
position runs on between clocks at the measured rate (:meth:`ClockFollower.position_at`), never
more than one clock past the last (a DAW that stops sending clocks stops the song there), and
:func:`follow_clock` wakes when the next frame is due (:meth:`ClockFollower.wait`), not only when
a message comes. The DAW's rate is measured over the last beat's clocks (``SPEED_CLOCKS``), a
least-squares slope taken where it differs from the plan's rate by more than the clocks' jitter
explains (:func:`measured_rate`): measured from the two ends of a start's first clocks, one
clock 1 ms late sent the first move 4.9 ms early.

**Play's frames.** The frames sent are the ones ``play`` sends (:func:`melomotion.show.plan_show`
on the driver itself: the cue's own speed and acceleration, an SSC-32 group move's time, a ramp of
set-points where the controller takes no speed), each leaving its lead before its note, the lead
(travel, the wire's time, the latency) in wall seconds and the note where the DAW plays it. Where
the DAW's tempo stays ``REPLAN_SHARE`` (3 %) or more from the plan's for a beat, the rest is
planned again at the DAW's tempo between two moves, so moves made for the song's own tempo are
not cut short by a faster DAW; a song position jump plans again from where the robot is, so no
move is sped from a pose it is not at. A ramp's frames never come closer together than planned
(``RAMP_JITTER_S``), the rest between two ramps never under one frame's time.

**A stretch at a time.** The show is planned ``WINDOW_S`` (4 s) of cues at a time, each stretch
taking up where the one before left off (the commanded pose, when the robot is free to move,
when the wire is free: :class:`melomotion.motion.commanded.Resume`) and ending after a cue the
plan will not merge forward (it looks past the end until it knows), so the frames are the ones
the whole plan has. The whole rest planned at once cost 93 ms in the median (137 ms at most)
on a 5-minute show at each re-plan, the frames due meanwhile late by as much; a stretch costs
2.3 ms (3.9 at most). A DAW 4 % slower and faster on alternate beats, planned again on every
beat or two over the show's first 20 s: 60 of 60 moves land, 17.5 / 36.1 ms (the tempo cannot
be foreseen a beat ahead), where planning the whole rest landed 50 of 60, 42.7 / 188.1 ms.

Planning encodes ahead of sending, and an encoder remembers what it encoded (an RCB-1's frame
carries every channel, a Maestro's speed is sent only where it changes), so each frame keeps
the encoder's state after it, and a plan made again, or homing after the follower, starts from
the state of the last frame sent (:meth:`ClockFollower.rewind`). Without that, an RCB-1
following a DAW sent its first frame with the other joints already where the end of the show
puts them: a 60 degree step in one frame.

**Rehearsal.** ``listen --follow P.json --midi-file F`` plays F's clock as a DAW playing it
sends (:func:`daw_clock`: a Standard MIDI File holds no real-time messages, so the clock is made
from its tempo map): F at another tempo, or with the DAW's tempo changes, shows the follow
without a DAW.

Measured (``benchmarks/clock_follow.py``: a dance of K. 545 through the SSC-32 emulator, the
decoded bytes through the servo model, the DAW at 0.5 to 1.5 times the song's 132 bpm with 0.5 ms
of clock jitter, in real time): at 0.5-1.1 times, 21 of 21 moves land, 1.4-2.0 ms mean, p95 under
4.5 ms (1.2-1.8 ms late in the median); at 1.5 times 21 of 21, 28.6 / 98.5 ms (the first beat's
moves, planned for the song's tempo, and moves that cannot fit at the speed limits). Before (cues
sent as a clock came, at the limits' speed with a lead that left out the acceleration, the first
clock counted): 59-104 ms late in the mean, 13 of 21 landed at 1.5 times.
"""

from __future__ import annotations

import math
import time
from bisect import bisect_left, bisect_right
from collections import deque
from dataclasses import dataclass

CLOCKS_PER_BEAT = 24
SPEED_CLOCKS = 24  # the DAW's tempo: measured over the last beat's clocks (fewer after a start)
RAMP_JITTER_S = 0.001  # a ramp's frame may leave this much sooner after its first than planned
REPLAN_SHARE = 0.03  # the DAW this far from the plan's tempo for a beat: planned again at its
PLAN_AHEAD = 1.0  # s: the plan's time is the song's plus this (a pose before the first cue)
WINDOW_S = 4.0  # song s: the cues planned at a time (ClockFollower._extend)
OVERLAP_S = 1.0  # song s: cues planned past a stretch's end to decide where it ends
REFILL_S = 1.0  # song s: the next stretch is planned this long before the last one's last note
CLOCK_JITTER_S = 0.001  # a clock's arrival is this uncertain: a USB MIDI frame (1 ms)


def measured_rate(clocks, planned: float, jitter: float = CLOCK_JITTER_S) -> float:
    """The DAW's rate (song s per wall s) from its last ``clocks`` (``(arrival, song s)``
    pairs): the least-squares slope of the song's time over the arrivals, where it differs
    from the ``planned`` rate (the plan's: :attr:`ClockFollower.plan_rate`) by more than the
    arrivals' ``jitter`` can explain, and ``planned`` where it does not. A slope over a span
    ``T`` of ``n`` clocks is uncertain by about ``jitter * sqrt(12 / n) / T`` of itself; within
    twice that the rate is ``planned``, past four times it is the slope, and in between it
    moves from one to the other (a firm threshold), so a DAW at another tempo is measured
    within a few clocks and the tempo's noise is not. Why: a move leaves its lead (a few
    hundred ms) ahead of its note at the measured rate, so a rate 2 % off sends it 4 ms early.
    Measured as the two ends' slope, the two clocks after a start, the first 1 ms late (60
    bpm), made the DAW 2.5 % fast and the first move 4.9 ms early; now it is on time, and a
    DAW at 1.5 times the song's 132 bpm is measured 1.33 after two clocks and 1.5 after
    three."""
    n = len(clocks)
    if n < 2:
        return planned
    tm = sum(t for t, _ in clocks) / n
    pm = sum(p for _, p in clocks) / n
    stt = sum((t - tm) ** 2 for t, _ in clocks)
    if stt <= 0:
        return planned
    slope = sum((t - tm) * (p - pm) for t, p in clocks) / stt
    if slope <= 0:
        return planned
    reach = 2 * jitter * slope / math.sqrt(stt)
    off = slope - planned
    taken = min(max(2 * (abs(off) - reach), 0.0), abs(off))  # none, then all from 2 reaches
    return planned + math.copysign(taken, off)


@dataclass(frozen=True, slots=True)
class Frame:
    """One frame of the plan: its cue (the performance's index), the cue's note (song s), how
    long before the note it leaves (wall s, at the tempo planned for), its planned send time,
    its bytes and the commanded pose once it is sent."""

    cue: int
    cue_t: float
    lead: float
    send_t: float
    data: bytes
    positions: dict
    final: bool = True  # the frame that carries the cue's own targets (a ramp's last)
    state: dict | None = None  # the driver's encoder state once it is encoded


ASSUMED_BPM = 120.0  # a performance that says nothing of its tempo is followed as made at this


def song_tempo(perf, bpm: float | None = None) -> tuple[list[tuple[float, float]], bool]:
    """The tempo a performance's song was at, as ``(quarter note, bpm)`` pairs from quarter 0,
    and whether it was assumed: ``bpm`` where given, else its ``source["tempo_map"]``, else its
    ``source["tempo_bpm"]``, else ``ASSUMED_BPM`` (``True``). Raises :class:`InputError` on a
    tempo out of range or a map that is not one."""
    from ..errors import InputError

    if bpm is not None:
        if not (isinstance(bpm, int | float) and math.isfinite(bpm) and 10 <= bpm <= 400):
            raise InputError(None, f"the performance's tempo must be 10..400 bpm, got {bpm!r}")
        return [(0.0, float(bpm))], False
    source = perf.source or {}
    raw = source.get("tempo_map")
    if raw is None:
        given = source.get("tempo_bpm")
        if given is None:
            return [(0.0, ASSUMED_BPM)], True
        return song_tempo(perf, given)
    if not isinstance(raw, list) or not raw:
        raise InputError(None, "source.tempo_map must be a list of [quarter note, bpm] pairs")
    out: list[tuple[float, float]] = []
    for k, pair in enumerate(raw):
        ok = isinstance(pair, list | tuple) and len(pair) == 2
        ok = ok and all(isinstance(v, int | float) and math.isfinite(v) for v in pair)
        if not ok or not 1 <= pair[1] <= 1000:
            raise InputError(
                None, f"source.tempo_map[{k}] must be [quarter note, bpm 1..1000], got {pair!r}"
            )
        if (k == 0 and pair[0] != 0) or (k and pair[0] <= out[-1][0]):
            raise InputError(
                None,
                f"source.tempo_map[{k}]: quarter notes start at 0 and rise, got {pair[0]!r}",
            )
        out.append((float(pair[0]), float(pair[1])))
    return out, False


class ClockFollower:
    """Send a prepared performance to ``driver`` as a DAW's MIDI clock, start, stop, continue and
    song position say (module docstring): :meth:`handle` each message, and :meth:`tick` between
    them (:func:`follow_clock` does both). ``bpm``: the performance's tempo, where its own tempo
    map (:func:`song_tempo`) should not be used."""

    window_s = WINDOW_S  # song s of cues planned at a time (inf: the whole rest at once)

    def __init__(self, perf, driver, *, bpm: float | None = None, log=None):
        self.tempo, self.assumed = song_tempo(perf, bpm)
        self._quarters = [q for q, _ in self.tempo]
        self._starts = [0.0]  # the song's seconds at each tempo's first quarter
        for (q0, b0), (q1, _b1) in zip(self.tempo, self.tempo[1:], strict=False):
            self._starts.append(self._starts[-1] + (q1 - q0) * 60.0 / b0)
        self.perf = perf
        self.driver = driver
        self.log = log
        self.times = [c.t for c in perf.cues]
        self.clocks = 0  # clocks since the song's start
        self.playing = False
        self.last_clock: float | None = None
        self.armed = False  # start / continue came: the next clock is the position itself
        self.speed = 1.0  # the song's seconds per wall second at the DAW's tempo, measured ...
        self.recent: deque[tuple[float, float]] = deque(maxlen=SPEED_CLOCKS + 1)  # ... over these
        self.pose = dict(perf.robot.home)  # the commanded pose: the last frame's
        self.sent: list[tuple[float, int]] = []  # (perf_counter, cue index) of each frame
        self.ramps = not driver.speed_control  # frames never closer than planned (docstring)
        self.wire_free = -math.inf  # when the last frame's bytes are out
        # the last frame sent: (wall time, planned send time, cue, the move's last frame?)
        self.last_sent: tuple[float, float, int, bool] | None = None
        self.frame_gap = math.inf
        self.ramp_first = (0.0, 0.0)  # (wall, planned send) of the last move's first frame
        self.plan_rate = 1.0  # the DAW's rate the plan was made at
        self.moved = False  # the song position jumped: plan again from there at continue
        self.told = driver.encoder_state()  # the encoder as of the last frame sent (rewind)
        self.lands = -math.inf  # when the last move sent is on its targets (wall)
        self._plan(0.0)

    def _plan(
        self, at: float, rate: float = 1.0, first: int | None = None, free_in: float | None = None
    ) -> None:
        """Plan the cues from the song's time ``at`` on (from cue ``first``, where given), from
        the commanded pose, with the song's time run at ``rate`` (the DAW's): the frames ``play``
        would send (:func:`melomotion.show.plan_show`), encoded by the driver itself, a stretch
        at a time (:meth:`_extend`). Where the robot is not home, or a move is on its way, the
        plan takes up from the commanded pose, and no move leaves before the move on its way
        has landed (at its cue's time, or ``free_in`` wall s from now after a jump), so each
        move is timed and sped from where the robot will be."""
        from ..drivers.base import SafetyGate
        from ..motion.commanded import Resume

        first = bisect_left(self.times, at) if first is None else first
        robot = self.perf.robot
        after = at  # the song's time from which the robot is free to move
        if self.last_sent is not None:
            after = max(at, self.times[self.last_sent[2]])
        free_at = -math.inf
        away = any(abs(v - robot.home[n]) > 1e-9 for n, v in self.pose.items())
        if free_in is not None:  # a jump: the song's times before and after it are not one line
            if free_in > 0 or away:
                free_at = PLAN_AHEAD + free_in - 0.001
        elif after > at or away:
            free_at = self._plan_time(after, at, rate) - 0.001
            if first < len(self.times):
                free_at = min(free_at, self._plan_time(self.times[first], at, rate))
        self.dispatches, self.k, self.plan_rate, self.plan_at = [], 0, rate, at
        self.frame_gap = math.inf
        if self.last_sent is not None:  # the next ramp a frame's time after the last frame
            self.last_sent = (self.last_sent[0], -math.inf, *self.last_sent[2:])
        drv = self.driver
        drv.restore_encoder(self.told)  # encoded ahead: from what the controller was told
        self.plan_gate = SafetyGate(robot, speed_control=drv.speed_control)
        self.plan_gate.position.update(self.pose)
        self.next_cue = first
        self.resume = Resume(dict(self.pose), free_at)
        self._extend()

    @staticmethod
    def _plan_time(t: float, at: float, rate: float) -> float:
        """A song time's moment in a plan made from the song's ``at`` at ``rate``: the plan runs
        ``PLAN_AHEAD`` s ahead (its times are >= 0)."""
        return max(PLAN_AHEAD + (t - at) / rate, 0.0)

    def _extend(self) -> None:
        """Plan the next stretch of the show: the cues from ``next_cue`` on within ``window_s``
        (song s) of it, taking up from where the stretch before left off
        (:class:`melomotion.motion.commanded.Resume`), so the frames are those the plan of the
        whole rest would have, at the cost of a few cues (module docstring). The stretch ends
        after a cue the plan does not merge into the next: the cues within ``OVERLAP_S`` after
        it (more, while a chain of merges runs on) are planned to decide it and left for the
        next stretch. No move leaves before the note before it, so the next stretch's frames
        cannot be due before this one's last note, and it is planned ``REFILL_S`` before that
        (:meth:`_dispatch`). Each frame keeps the driver's encoder state after it
        (:meth:`rewind`)."""
        from dataclasses import replace

        from ..motion.commanded import plan_commands
        from ..performance import Performance
        from ..show.scheduler import plan_show

        first, n = self.next_cue, len(self.times)
        if first >= n:
            return
        at, rate = self.plan_at, self.plan_rate
        stop = bisect_right(self.times, self.times[first] + self.window_s, lo=first + 1)
        more = bisect_right(self.times, self.times[stop - 1] + OVERLAP_S, lo=stop)
        more = min(max(more, stop + 2), n)
        robot, cues = self.perf.robot, self.perf.cues
        drv = self.driver
        caps = drv.capabilities()

        def timed(upto: int) -> tuple:
            return tuple(replace(c, t=self._plan_time(c.t, at, rate)) for c in cues[first:upto])

        while stop < n:  # where to end: after a cue planned as itself, not merged forward
            seen = plan_commands(
                Performance(robot, self.perf.mode, self.perf.preset, timed(more), {}),
                caps,
                resume=self.resume,
            )
            merged = {first + c.cue for c in seen.cues if c.status == "merged"}
            moving = [j for j in range(first, more) if cues[j].targets]
            decided = False  # the stretch's last moving cue planned as itself, a cue after it
            while stop <= more:
                i = bisect_left(moving, stop) - 1  # the last moving cue before ``stop``
                if i < 0 or (moving[i] not in merged and i + 1 < len(moving)):
                    decided = True
                    break
                stop += 1
            if decided or more == n:
                stop = min(stop, more)
                break
            more = min(n, more + max(more - first, 2))  # a chain of merges past the overlap
        window = timed(stop)
        sub = Performance(robot, self.perf.mode, self.perf.preset, window, dict(self.perf.source))
        live_gate, drv.gate, states = drv.gate, self.plan_gate, []
        try:
            plan = plan_show(sub, lambda: drv, final=drv, resume=self.resume, states=states)
        finally:
            drv.gate = live_gate
        frames = [
            Frame(
                first + d.cue,
                self.times[first + d.cue],
                d.lead,
                d.send_t,
                d.data,
                dict(d.positions),
                d.final,
                state,
            )
            for d, state in zip(plan.dispatches, states, strict=True)
        ]
        self.dispatches.extend(frames)
        same = zip(frames, frames[1:], strict=False)
        gaps = [b.send_t - a.send_t for a, b in same if a.cue == b.cue]
        self.frame_gap = min([self.frame_gap, *gaps])  # a ramp's frames apart, as planned
        self.resume = plan.end
        self.next_cue = stop

    def seconds(self, quarters: float) -> float:
        """The song's time (s) at ``quarters`` quarter notes from its start."""
        i = max(bisect_right(self._quarters, quarters) - 1, 0)
        return self._starts[i] + (quarters - self._quarters[i]) * 60.0 / self.tempo[i][1]

    @property
    def position(self) -> float:
        """Where the song is at the last clock, in the performance's seconds."""
        return self.seconds(self.clocks / CLOCKS_PER_BEAT)

    def position_at(self, now: float) -> float:
        """Where the song is at ``now``: the last clock's position run on at the DAW's rate, at
        most one clock past it (a DAW that stops sending clocks stops the song there)."""
        pos = self.position
        if not self.playing or self.last_clock is None:
            return pos
        most = self.seconds((self.clocks + 1) / CLOCKS_PER_BEAT)
        return min(pos + max(now - self.last_clock, 0.0) * self.speed, most)

    def rate(self) -> float:
        """The song's seconds per wall second at the DAW's current tempo: 1 where the DAW plays
        the song's own tempo (its tempo map's, through its changes), 1.1 where 10 % faster. It
        is measured from the clocks, so a DAW with the song's tempo map changes it at none."""
        return self.speed

    def tick(self, now: float | None = None) -> None:
        """Send the frames due by ``now`` between clocks (:func:`follow_clock` calls it)."""
        if self.playing:
            self._dispatch(time.perf_counter() if now is None else now)

    def wait(self, now: float, most: float = 0.05) -> float:
        """Seconds from ``now`` until the next frame is due, at most ``most`` (0 if it is)."""
        if not self.playing or self.last_clock is None or self.k >= len(self.dispatches):
            return most
        d = self.dispatches[self.k]
        left = (self._due(d) - self.position_at(now)) / self.speed
        left = max(left, self._not_before(d) - now)
        return min(max(left, 0.0), most)

    def _due(self, d) -> float:
        """The song's time at which frame ``d`` leaves: its cue's note less the frame's lead
        (its move's travel, the wire's time and the latency: wall seconds), the lead run at the
        DAW's rate, so the move lands on the note at any tempo."""
        return d.cue_t - d.lead * self.speed

    def _not_before(self, d) -> float:
        """The wall time before which frame ``d`` must not leave: the wire free, and a ramp's
        frames never closer together than planned, so each step stays within the speed limit:
        each frame of a move's ramp no sooner after the ramp's first frame than planned (to
        ``RAMP_JITTER_S``), and between two moves' ramps the rest may shrink (a faster DAW) to
        one frame's time, a ramp's first step being one frame's from rest."""
        t = self.wire_free
        if self.ramps and self.last_sent is not None:
            at, planned, cue, _final = self.last_sent
            if cue == d.cue:
                at, planned = self.ramp_first
                t = max(t, at + d.send_t - planned - RAMP_JITTER_S)
            else:
                t = max(t, at + min(d.send_t - planned, self.frame_gap))
        return t

    def handle(self, msg, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        kind = msg.type
        if kind == "start":
            self.clocks, self.playing, self.last_clock, self.armed = 0, True, None, True
            self.moved, self.last_sent = False, None
            self._plan(0.0, free_in=max(self.lands - now, 0.0))
            self._say("start")
        elif kind == "continue":
            self.playing, self.last_clock, self.armed = True, None, True
            if self.moved:
                self.moved, self.last_sent = False, None
                self._plan(self.position, free_in=max(self.lands - now, 0.0))
            self._say("continue")
        elif kind == "stop":
            self.playing = False
            self._say("stop", message="transport stopped: holding the pose")
        elif kind == "songpos":
            self.clocks = msg.pos * 6
            self.moved = not self.playing
            if self.playing:  # a jump while playing (a DAW's loop): from the next clock on
                self.last_clock, self.armed = None, True
                self.recent.clear()
                self._plan(self.position, self.speed, free_in=max(self.lands - now, 0.0))
            self._say("songpos", position_s=round(self.position, 6))
        elif kind == "clock" and self.playing:
            if self.armed:  # the clock the sequence starts at: the position itself
                self.armed = False
                self.recent.clear()
            else:
                if self.last_clock is not None and now - self.last_clock > 1.0:
                    self.recent.clear()  # a pause in the clocks: measure the tempo afresh
                self.clocks += 1
            self.last_clock = now
            self.recent.append((now, self.position))
            self.speed = measured_rate(self.recent, self.plan_rate)
        if self.playing:
            self._dispatch(now)

    def _dispatch(self, now: float) -> None:
        pos = self.position_at(now)
        self._replan(now, pos)
        while self.next_cue < len(self.times) and (
            self.k >= len(self.dispatches) or pos >= self.times[self.next_cue - 1] - REFILL_S
        ):
            self._extend()
        while self.k < len(self.dispatches):
            d = self.dispatches[self.k]
            if self._due(d) > pos or now < self._not_before(d):
                break
            tx = self.driver.write(d.data, now)
            if self.last_sent is None or self.last_sent[2] != d.cue:
                self.ramp_first = (now, d.send_t)  # a move's first frame
            self.wire_free, self.last_sent = now + tx, (now, d.send_t, d.cue, d.final)
            self.pose, self.told = dict(d.positions), d.state
            self.lands = now + d.lead  # when this frame's move is on its targets
            self.driver.gate.position.update(d.positions)  # homing starts from here
            self.sent.append((now, d.cue))
            self._say("command", cue=d.cue, position_s=round(pos, 6))
            self.k += 1

    def rewind(self) -> None:
        """Take the driver's encoder back to the last frame sent (planning encodes ahead of
        sending), so a command after the follower's (homing) is encoded against what the
        controller was really told: an RCB-1's frame carries every channel, a Maestro's speed
        is sent only where it changes."""
        self.driver.restore_encoder(self.told)

    def _replan(self, now: float, pos: float) -> None:
        """Plan again at the DAW's tempo where it has stayed ``REPLAN_SHARE`` or more from the
        plan's for a beat of clocks, between two moves (module docstring)."""
        left = self.k < len(self.dispatches)
        if len(self.recent) <= SPEED_CLOCKS or not (left or self.next_cue < len(self.times)):
            return
        if abs(self.speed / self.plan_rate - 1.0) < REPLAN_SHARE:
            return
        if self.last_sent is not None and not self.last_sent[3]:
            return  # a ramp on its way: not in the middle of a move
        self._plan(pos, self.speed, self.dispatches[self.k].cue if left else self.next_cue)
        self._say("replan", rate=round(self.speed, 4), position_s=round(pos, 6))

    def _say(self, kind: str, **extra) -> None:
        if self.log is not None:
            self.log.write({"kind": kind, **extra})


def daw_clock(score, *, after_beats: float = 1.0):
    """What a DAW playing ``score`` from the top sends (``listen --follow P.json --midi-file
    F``, a rehearsal without one): ``start``, a ``clock`` each 24th of a quarter note at the
    score's own tempo map from its first tick (the first clock is the position itself) to
    ``after_beats`` past its end, then ``stop``; as ``(seconds after the start, message)``.
    A Standard MIDI File holds no real-time messages, so the clock is made from its tempo."""
    import mido

    tm = score.tempo_map
    tpb = tm.ticks_per_beat
    last = (score.end_tick / tpb + after_beats) * CLOCKS_PER_BEAT
    yield 0.0, mido.Message("start")
    k = 0
    while k <= last:
        yield tm.tick_to_seconds(k * tpb / CLOCKS_PER_BEAT), mido.Message("clock")
        k += 1
    yield tm.tick_to_seconds(k * tpb / CLOCKS_PER_BEAT), mido.Message("stop")


def follow_clock(port, follower: ClockFollower, *, stop=None) -> None:
    """Feed a MIDI input ``port``'s real-time messages to ``follower`` until ``stop`` is set or
    the port closes, and wake between them when a cue is due (module docstring), as a show
    dispatches (:class:`melomotion.show.runner.Realtime`)."""
    from ..show.runner import Realtime
    from .midi import _receive

    try:
        with Realtime():  # as a show dispatches (its docstring)
            while stop is None or not stop.is_set():
                got = _receive(port, follower.wait(time.perf_counter()))
                if got is not None:
                    follower.handle(got[1], got[0])
                elif getattr(port, "closed", False):
                    return
                else:
                    follower.tick()
    finally:
        follower.rewind()
