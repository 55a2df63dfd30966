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

    python benchmarks/clock_follow.py [--song mozart_k545.mid] [--seconds 8]
        [--ratios 0.5 0.75 1.0 1.1 1.5] [--jitter-ms 0.5] [--check]

``--check`` fails (exit 1) where a tempo's p95 is over 5 ms as it is.
"""

from __future__ import annotations

import argparse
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


def _run(perf, bpm: float, ratio: float, baseline: bool, jitter_s: float, seed: int):
    """Follow the DAW at ``ratio`` times the song's tempo; each move's landing error (s)."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EmulatorPort
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.live import ClockFollower, QueuePort, follow_clock

    robot = perf.robot
    writes: list[tuple[float, bytes, list, list]] = []

    class Wire(EmulatorPort):
        def written(self, data, received, settings):
            writes.append((time.perf_counter(), data, list(received), list(settings)))

    drv = get_driver("ssc32")(robot, "/dev/emulated", serial=Wire(SSC32Emulator(robot)))
    drv.open()
    follower = AtClocks(perf, drv, bpm) if baseline else ClockFollower(perf, drv)
    port, stop = QueuePort(), threading.Event()
    reader = threading.Thread(target=follow_clock, args=(port, follower), kwargs={"stop": stop})
    reader.start()
    period = 60.0 / (bpm * ratio) / 24
    clocks = int((perf.cues[-1].t / ratio + 1.0) / period) + 1
    rng = random.Random(seed)
    first = time.perf_counter() + 0.05
    _sleep_until(first - 0.01)
    port.send(_msg("start"))
    for k in range(clocks):
        _sleep_until(first + k * period + rng.gauss(0.0, jitter_s))
        port.send(_msg("clock"))
    stop.set()
    reader.join()
    return _landings(perf, drv, writes, first, ratio)


def _landings(perf, drv, writes, first: float, ratio: float) -> list[float]:
    """Each cue's landing error: the wire's decoded moves through the servo model, against the
    DAW's notes, on the clock of the first clock after ``start``; a cue never reached is left
    out (counted as not landed)."""
    from melomotion.motion import follow
    from melomotion.motion.commanded import SetPoint
    from melomotion.performance import Cue, Performance

    robot = perf.robot
    by_ch = {j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers}
    lat = robot.show.latency_ms / 1000
    units = {ch: j.controllers["ssc32"].to_units(j.home) for ch, j in by_ch.items()}
    end = perf.cues[-1].t / ratio + 1.0
    cues = tuple(Cue(c.t / ratio, dict(c.targets)) for c in perf.cues)
    wall = Performance(robot, perf.mode, perf.preset, cues, {"duration_s": end})
    sps, k = [], 0
    for stamp, data, received, settings in writes:
        if not received:
            continue
        t = stamp - first + drv.transmit_time(len(data)) + lat
        group = [v for what, _ch, v in settings if what == "time_ms"]
        targets, speeds = {}, {}
        for ch, u in received:
            j = by_ch[ch]
            cal = j.controllers["ssc32"]
            targets[j.name] = cal.to_degrees(u)
            if group:  # a group move: its distance over its time
                speeds[j.name] = max(
                    abs(u - units[ch]) / abs(cal.per_degree) / group[0] * 1e3, 1e-6
                )
            units[ch] = u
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--song", default="mozart_k545.mid", help="a bundled song")
    ap.add_argument("--seconds", type=float, default=8.0, help="of the performance followed")
    ap.add_argument("--ratios", type=float, nargs="+", default=[0.5, 0.75, 1.0, 1.1, 1.5])
    ap.add_argument("--jitter-ms", type=float, default=0.5, help="SD of each clock's jitter")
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
    for seed, ratio in enumerate(args.ratios):
        now = _run(perf, bpm, ratio, False, args.jitter_ms / 1e3, seed)
        before = _run(perf, bpm, ratio, True, args.jitter_ms / 1e3, seed)
        mags = sorted(abs(e) for e in now) or [float("inf")]
        worst = max(worst, mags[min(len(mags) - 1, int(0.95 * len(mags)))])
        print(
            f"| {bpm * ratio:.1f} bpm (x{ratio:g}) | {_figures(now, n)} | {_figures(before, n)} |"
        )
    if args.check and worst > 0.005:
        print(f"clock_follow: a p95 of {worst * 1e3:.1f} ms, over 5 ms", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
