"""Where a prepared performance's moves land when it follows a DAW's MIDI clock
(``melomotion listen --follow P.json --midi-in PORT``), against the beats the DAW plays.

A dance of a bundled song (the expressive preset on the AL5A) is followed through the real code
path, in real time: a thread plays the DAW, sending ``start`` and then 24 clocks a beat into an
in-process MIDI port (:class:`melomotion.live.QueuePort`), each clock off its time by a normal
jitter (``--jitter-ms``, 0.5 ms: a USB MIDI interface's); :func:`melomotion.live.follow_clock`
reads it and sends the moves to a real SSC-32 driver whose wire is the SSC-32 emulator. The bytes
the emulator decoded, each taking effect its time on the wire and the robot's latency after it
was written (an SSC-32 group move's speed its distance over its time), go through the servo model
(:func:`melomotion.motion.follow`, as ``tests/test_plan_to_wire.py`` does), and a move's landing is
when its joints arrive on the cue's targets. Its beat is when the DAW plays the cue's time: the
first clock after ``start`` (MIDI 1.0: the sequence starts at the next clock) plus the cue's time
over the DAW's tempo ratio. Reported, at each DAW tempo (``--ratios`` of the song's own): the
moves landed, and their landing error, mean and p95 of its magnitude, its median (negative:
early) and its largest, for the follower as it is and, in the same run, as it was (the baseline,
restated here as :class:`AtClocks`: each cue sent as a clock came, at the first clock within a
clock of its time less a lead at the joints' speed limits, with no speed of its own; the first
clock after ``start`` counted as the first 24th of a beat; given the song's tempo, where
``listen`` assumed 120 bpm).

Then **a long show** (``--long-minutes``, 5): the dance repeated to five minutes, its first
``--long-follow`` (20) s followed with the DAW's tempo ``--wander`` (4 %) slower and faster on
alternate beats, so the follower plans again on every beat or two; as it is (a stretch of
cues at a time, :meth:`melomotion.live.ClockFollower._extend`) and, in the same run, planning
the whole rest each time, as it did before: how many times it planned, how long each took
(the follower waits for it), and where the moves landed.

    python benchmarks/clock_follow.py [--song mozart_k545.mid] [--seconds 8]
        [--ratios 0.5 0.75 1.0 1.1 1.5] [--jitter-ms 0.5] [--long-minutes 5]
        [--long-follow 20] [--wander 0.04] [--check]

``--check`` fails (exit 1) where a p95 is over 5 ms as it is (the 1.5 times row and the
wandering long show do, on purpose: the first beat's moves, and a tempo that changes every
beat, cannot be foreseen).
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import threading
import time


def _performance(song: str, seconds: float):
    """The expressive dance of a bundled song on the AL5A, cut to its first ``seconds``."""
    from importlib import resources

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.performance import Performance
    from melomotion.robots import load_robot

    path = resources.files("melomotion").joinpath("data", "songs", song)
    a = analyze(read_song(str(path)))
    perf = dance(a, load_robot("al5a"), preset="expressive")
    cues = tuple(c for c in perf.cues if c.t <= seconds)
    bpm = perf.source["tempo_map"][0][1]
    return Performance(perf.robot, perf.mode, perf.preset, cues, dict(perf.source)), bpm


class AtClocks:
    """The follower before sub-clock dispatch and the show's plan (the baseline)."""

    def __init__(self, perf, driver, bpm: float):
        self.perf, self.driver, self.bpm = perf, driver, bpm
        self.clocks, self.playing, self.next, self.sent = 0, False, 0, []
        self.pose = dict(perf.robot.home)
        self.period, self.last = 60.0 / bpm / 24, None
        caps = driver.capabilities()
        self.fixed = caps.latency + caps.tx_time(perf.joints)

    def handle(self, msg, now):
        from melomotion.drivers.base import Command

        if msg.type == "start":
            self.clocks, self.playing, self.last = 0, True, None
        elif msg.type == "clock" and self.playing:
            if self.last is not None and 0 < now - self.last < 1.0:
                self.period += 0.2 * (now - self.last - self.period)
            self.last, self.clocks = now, self.clocks + 1
        if not self.playing:
            return
        pos, rate = self.clocks / 24 * 60 / self.bpm, (60 / self.bpm / 24) / self.period
        joint = self.perf.robot.joint
        while self.next < len(self.perf.cues):
            cue = self.perf.cues[self.next]
            travel = max(
                abs(v - self.pose[n]) / joint(n).max_speed_dps for n, v in cue.targets.items()
            )
            if cue.t - (travel + self.fixed) * rate > pos + 60 / self.bpm / 24:
                break
            self.driver.send(Command(now, dict(cue.targets), None, cue.acceleration))
            self.pose.update(cue.targets)
            self.sent.append((now, self.next))
            self.next += 1

    def tick(self, now=None):
        pass

    def wait(self, now, most=0.05):
        return most

    def rewind(self):
        pass  # it encodes as it sends


def _clocks(bpm: float, tempo_of_beat, seconds: float) -> list[float]:
    """Each clock's time after the first (s), for ``seconds`` of the song at ``bpm``: beat ``b``
    played at ``bpm * tempo_of_beat(b)``."""
    out, t = [], 0.0
    for k in range(int(seconds * bpm / 60 * 24) + 25):
        out.append(t)
        t += 60.0 / (bpm * tempo_of_beat(k // 24)) / 24
    return out


def _run(perf, bpm: float, offsets: list[float], follower_of, jitter_s: float, seed: int):
    """Follow a DAW whose clocks come at ``offsets`` after the first (a song at ``bpm``, one
    tempo) with the follower ``follower_of(perf, driver)`` builds: each move's landing error (s)
    and the follower."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EmulatorPort
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.live import QueuePort, follow_clock

    robot = perf.robot
    writes: list[tuple[float, bytes, list, list]] = []

    class Wire(EmulatorPort):
        def written(self, data, received, settings):
            writes.append((time.perf_counter(), data, list(received), list(settings)))

    drv = get_driver("ssc32")(robot, "/dev/emulated", serial=Wire(SSC32Emulator(robot)))
    drv.open()
    follower = follower_of(perf, drv)
    port, stop = QueuePort(), threading.Event()
    reader = threading.Thread(target=follow_clock, args=(port, follower), kwargs={"stop": stop})
    reader.start()
    rng = random.Random(seed)
    first = time.perf_counter() + 0.05
    _sleep_until(first - 0.01)
    port.send(_msg("start"))
    for off in offsets:
        _sleep_until(first + off + rng.gauss(0.0, jitter_s))
        port.send(_msg("clock"))
    stop.set()
    reader.join()
    clocks = list(range(len(offsets)))

    def note(t: float) -> float:  # when the DAW plays the song's time t, after the first clock
        import numpy as np

        return float(np.interp(t * bpm / 60 * 24, clocks, offsets))

    until = (len(offsets) - 1) / 24 * 60 / bpm  # the song's time the clocks reach
    return _landings(perf, drv, writes, first, note, until), follower


def _landings(perf, drv, writes, first: float, note, until: float) -> list[float]:
    """Each cue's landing error: the wire's decoded moves through the servo model, against the
    DAW's notes (``note(t)``: when the DAW plays the song's time t, on the clock of the first
    clock after ``start``), for the cues before ``until``; a cue never reached is left out
    (counted as not landed)."""
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.motion import follow
    from melomotion.motion.commanded import SetPoint
    from melomotion.performance import Cue, Performance

    robot = perf.robot
    by_ch = {j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers}
    lat = robot.show.latency_ms / 1000
    units = {ch: j.controllers["ssc32"].to_units(j.home) for ch, j in by_ch.items()}
    cues = tuple(Cue(note(c.t), dict(c.targets)) for c in perf.cues if c.t <= until)
    end = cues[-1].t + 1.0
    wall = Performance(robot, perf.mode, perf.preset, cues, {"duration_s": end})
    sps, k = [], 0
    for stamp, data, received, settings in writes:
        if not received:
            continue
        t = stamp - first + drv.transmit_time(len(data)) + lat
        targets, speeds = SSC32Emulator.move(robot, received, settings, units)
        # the frames serve the cues in order: a frame is the next cue whose joints it moves
        while k < len(cues) - 1 and not set(cues[k].targets) <= set(targets):
            k += 1
        sps.append(SetPoint(t, targets, speeds or None, None, k, True, t))
        k += 1
    arrivals: dict[int, list] = {}
    for r in follow(wall, sps, rate=1000.0).report.reaches:
        arrivals.setdefault(r.cue, []).append(r.arrival)
    return [
        max(a)
        for c, a in sorted(arrivals.items())
        if None not in a and perf.cues[c].t > 0.5  # a cue at the very start leaves with the song
    ]


def _msg(kind: str):
    import mido

    return mido.Message(kind)


def _sleep_until(t: float) -> None:
    while True:
        left = t - time.perf_counter()
        if left <= 0:
            return
        if left > 0.002:
            time.sleep(left - 0.0015)


def _figures(errors, cues: int) -> str:
    if not errors:
        return f"0 of {cues} | - | - | -"
    mags = sorted(abs(e) for e in errors)
    p95 = mags[min(len(mags) - 1, int(0.95 * len(mags)))]
    return (
        f"{len(errors)} of {cues} | {statistics.mean(mags) * 1e3:.1f} / {p95 * 1e3:.1f} | "
        f"{statistics.median(errors) * 1e3:+.1f} | {max(mags) * 1e3:.1f}"
    )


def _following(window_s: float | None = None):
    """A :class:`melomotion.live.ClockFollower` that plans ``window_s`` song s of cues at a time
    (its own where ``None``; ``inf``: the whole rest, as it did before), timing each time it
    plans (``costs``, s)."""
    from melomotion.live import ClockFollower

    class Timed(ClockFollower):
        def __init__(self, perf, driver):
            self.costs, self.inside = [], False
            if window_s is not None:
                self.window_s = window_s
            super().__init__(perf, driver)

        def _plan(self, *a, **k):
            t0, self.inside = time.perf_counter(), True
            try:
                super()._plan(*a, **k)
            finally:
                self.inside = False
                if self.playing:  # the plan before the start costs the show nothing
                    self.costs.append(("plan", time.perf_counter() - t0))

        def _extend(self):
            if self.inside:
                return super()._extend()
            t0 = time.perf_counter()
            super()._extend()
            self.costs.append(("stretch", time.perf_counter() - t0))

    return lambda perf, driver: Timed(perf, driver)


def _long(args, bpm: float, jitter: float) -> float:
    """The long show: the song's dance repeated to ``--long-minutes``, its first
    ``--long-follow`` s followed with the DAW's tempo ``--wander`` faster and slower on
    alternate beats, so it is planned again on every beat; as it is (a stretch at a time)
    and planning the whole rest each time (as before). Returns the p95 as it is."""
    from dataclasses import replace

    from melomotion.performance import Performance

    one, _ = _performance(args.song, 1e9)
    beats = math.ceil((one.cues[-1].t + 0.25) * bpm / 60)
    span = beats * 60 / bpm
    copies = max(1, round(args.long_minutes * 60 / span))
    cues = tuple(replace(c, t=c.t + k * span) for k in range(copies) for c in one.cues)
    perf = Performance(one.robot, one.mode, one.preset, cues, dict(one.source))
    w = args.wander
    offsets = _clocks(bpm, lambda b: 1 + (w if b % 2 else -w), args.long_follow)
    until = (len(offsets) - 1) / 24 * 60 / bpm  # as _run counts them
    followed = sum(1 for c in cues if 0.5 < c.t <= until)
    print(
        f"\nA long show: the dance repeated {copies} times ({cues[-1].t / 60:.1f} min, "
        f"{len(cues)} cues), its first {args.long_follow:g} s followed ({followed} cues after "
        f"0.5 s), the DAW {w * 100:g} % slower and faster on alternate beats: planned again "
        "on each beat (from the start on, each time it plans: the follower waits for it).\n"
    )
    print(
        "| planned | again + stretches | each time: median / max (ms) | moves landed "
        "| mean / p95 (ms) "
        "| median | largest |"
    )
    print("|---|---|---|---|---|---|---|")
    p95 = math.inf
    for label, window in (("a stretch at a time", None), ("the whole rest (before)", math.inf)):
        errors, f = _run(perf, bpm, offsets, _following(window), jitter, 99)
        costs = sorted(dt for _kind, dt in f.costs)
        plans = sum(1 for kind, _dt in f.costs if kind == "plan") - 1  # less the start's
        print(
            f"| {label} | {plans} + {len(costs) - plans - 1} | "
            f"{statistics.median(costs) * 1e3:.1f} / {costs[-1] * 1e3:.1f} | "
            f"{_figures(errors, followed)} |"
        )
        if window is None:
            mags = sorted(abs(e) for e in errors) or [math.inf]
            p95 = mags[min(len(mags) - 1, int(0.95 * len(mags)))]
    return p95


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--song", default="mozart_k545.mid", help="a bundled song")
    ap.add_argument("--seconds", type=float, default=8.0, help="of the performance followed")
    ap.add_argument("--ratios", type=float, nargs="+", default=[0.5, 0.75, 1.0, 1.1, 1.5])
    ap.add_argument("--jitter-ms", type=float, default=0.5, help="SD of each clock's jitter")
    ap.add_argument("--long-minutes", type=float, default=5.0, help="the long show (0: none)")
    ap.add_argument("--long-follow", type=float, default=20.0, help="s of it followed")
    ap.add_argument("--wander", type=float, default=0.04, help="the DAW's tempo, each beat")
    ap.add_argument("--check", action="store_true", help="fail where a p95 is over 5 ms")
    args = ap.parse_args(argv)
    perf, bpm = _performance(args.song, args.seconds)
    n = sum(1 for c in perf.cues if c.t > 0.5)
    print(
        f"{args.song}: {n} cues after 0.5 s in its first {args.seconds:g} s, made at "
        f"{bpm:.1f} bpm; clock jitter {args.jitter_ms:g} ms (SD)\n"
    )
    print(
        "| DAW tempo | as it is: moves landed | mean / p95 (ms) | median | largest "
        "| before: moves landed | mean / p95 (ms) | median | largest |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    jitter = args.jitter_ms / 1e3
    for seed, ratio in enumerate(args.ratios):
        offsets = _clocks(bpm, lambda _b, r=ratio: r, perf.cues[-1].t + 1.0)
        now, _ = _run(perf, bpm, offsets, _following(), jitter, seed)
        before, _ = _run(perf, bpm, offsets, lambda p, d: AtClocks(p, d, bpm), jitter, seed)
        mags = sorted(abs(e) for e in now) or [float("inf")]
        worst = max(worst, mags[min(len(mags) - 1, int(0.95 * len(mags)))])
        print(
            f"| {bpm * ratio:.1f} bpm (x{ratio:g}) | {_figures(now, n)} | {_figures(before, n)} |"
        )
    if args.long_minutes > 0:
        worst = max(worst, _long(args, bpm, jitter))
    if args.check and worst > 0.005:
        print(f"clock_follow: a p95 of {worst * 1e3:.1f} ms, over 5 ms", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
