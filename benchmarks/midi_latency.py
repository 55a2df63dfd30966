"""How long a live MIDI note takes from its note-on to the wire (``melomotion listen --midi-in``),
on every controller, against a note sent as one frame, in the same run.

Issue 20 asks for note-on in to the first byte on the wire within 5 ms (p99). A thread plays the
notes into an in-process MIDI port (:class:`melomotion.live.QueuePort`, which stamps each
message as it goes in) in real time, and :func:`melomotion.live.run_midi` reads them and drives
a real driver whose wire is that controller's emulator (in memory: a write returns when the
bytes are handed over, so the time measured is the software's, not the baud rate's). A note's
latency is from its stamp to the return of its first frame's write, as ``run_midi`` reports it.
On a controller that takes a speed (the SSC-32, the Maestro, the Dynamixel) a note is one
command; on one that takes none (the ASC16, the RCB-1) it is a ramp of frames planned before its
first frame leaves (:func:`melomotion.motion.commanded.move_ramp`), which costs most of the
time. Two baselines, in the same run on the same notes: on those boards, the whole ramp planned
before its first frame leaves, as ``run_midi`` did until December 2026 (now the first frame
leaves first: ``move_ramp``'s ``first_only``); and on every board each note's command sent at
once as one frame, as ``run_midi`` did before ramps (a step the servo ran at its own speed on
the ASC16 and the RCB-1, cut by the gate: what the ramp's planning buys there).

The notes are Bach's chorale BWV 66.6 (music21's corpus), its first ``--notes`` note-ons, played
two ways: ``phrases``, eight notes 70 ms apart and a 300 ms breath (each note's ramp taken over
by the next, as ``tests/test_live.py`` plays them), and ``chords``, at the file's own times at
``--tempo`` times its speed (four voices: several note-ons at once, the first moving the robot
and the others, within the rules' 60 ms, folded into it; a move every beat or so, each ramp run
to its end). Reported per board: the notes that moved the robot, p50 / p99 / largest (ms), and
the frames a note as it is (the baseline's are one).

    python benchmarks/midi_latency.py [--notes 96] [--repeats 2] [--check]

``--repeats``: each board's notes played that many times, the figures over all of them.
``--check`` fails (exit 1) where a p99 as it is is over 5 ms.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

BOARDS = (
    ("al5a", "ssc32"),
    ("al5a", "asc16"),
    ("khr1", "rcb1"),
    ("al5a", "maestro"),
    (
        str(Path(__file__).resolve().parents[1] / "examples" / "robots" / "dxl_arm.yaml"),
        "dynamixel",
    ),
)
BOUND_S = 0.005  # issue 20: note-on to the first byte on the wire, p99


def _notes(count: int):
    """The first ``count`` note-ons of BWV 66.6 with their times (s) in the file."""
    import mido
    from _songs import to_midi

    with tempfile.TemporaryDirectory() as tmp:
        path = to_midi("bach/bwv66.6", Path(tmp))
        out, t = [], 0.0
        for m in mido.MidiFile(str(path)):
            t += m.time
            if m.type == "note_on" and m.velocity > 0:
                out.append((t, m))
    return out[:count]


def _schedule(notes, how: str, tempo: float) -> list[tuple[float, object]]:
    """Each note's send time (s from the first): ``phrases`` or ``chords`` (module docstring)."""
    if how == "phrases":
        out, t = [], 0.0
        for k, (_t, m) in enumerate(notes):
            out.append((t, m))
            t += 0.3 if k % 8 == 7 else 0.07
        return out
    t0 = notes[0][0]
    return [((t - t0) / tempo, m) for t, m in notes]


def _driver(robot, ctrl):
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EMULATORS, EmulatorPort

    drv = get_driver(ctrl)(robot, "/dev/emulated", serial=EmulatorPort(EMULATORS[ctrl](robot)))
    drv.open()
    return drv


def _before(port, driver, rules, ready, ramp: bool) -> list[float]:
    """A baseline (module docstring), the latencies as :func:`run_midi` measures them: each
    note's command sent at once as one frame, or (``ramp``, on a controller that takes no
    speed) ``run_midi`` as it was before ``first_only`` (December 2026), each note's whole ramp
    planned before its first frame leaves, the rest sent at their times and taken over by the
    next note as now."""
    from melomotion.drivers.base import Command
    from melomotion.live.midi import _receive
    from melomotion.motion.commanded import move_ramp

    caps = driver.capabilities()
    t0, out, pending, flight = time.perf_counter(), [], [], None
    ready.set()
    while True:
        wait = 0.05 if not pending else max(0.0, min(0.05, pending[0][0] - time.perf_counter()))
        got = _receive(port, wait)
        while pending and pending[0][0] <= time.perf_counter() + 0.0005:
            driver.send(pending.pop(0)[1])
        if got is None:
            if port.closed:
                return out
            continue
        stamp, msg = got
        if msg.type != "note_on" or msg.velocity == 0:
            continue
        cmd = rules.note_on(stamp - t0, msg.note, msg.velocity)
        if cmd is None:
            continue
        if not ramp:
            driver.send(cmd)
            out.append(time.perf_counter() - stamp)
            continue
        pending.clear()
        now = time.perf_counter() - t0
        targets = {k: v for k, v in cmd.targets.items() if k in driver.driven}
        depart = now + caps.tx_expected(targets, cmd.acceleration) + caps.latency
        pose, velocity = dict(driver.gate.position), None
        if flight is not None and depart < flight.end:
            on, velocity = flight.state(depart)
            pose.update(on)
        flight = move_ramp(
            driver.robot, caps, pose, targets, depart, wire_free=now,
            acceleration=cmd.acceleration, velocity=velocity,
        )  # fmt: skip
        first, *rest = [Command(sp.send_t, sp.targets, None, sp.acceleration) for sp in flight]
        driver.send(first)
        pending.extend((t0 + c.t, c) for c in rest)
        out.append(time.perf_counter() - stamp)


def _play(robot, ctrl, schedule, baseline: str | None) -> tuple[list[float], float]:
    """Play ``schedule`` into a port read by ``run_midi`` (or a ``baseline``: ``one frame``,
    ``whole ramp``) on a fresh driver: the latencies (s) and the frames a note."""
    from melomotion.live import LiveNotes, QueuePort, run_midi

    drv = _driver(robot, ctrl)
    port, ready, out = QueuePort(), threading.Event(), {}
    rules = LiveNotes(robot)
    sent_before = drv.bytes_sent
    writes = [0]
    write = drv.write

    def counted(data, at=None):
        writes[0] += 1
        return write(data, at)

    drv.write = counted
    if baseline is None:
        run = lambda: out.setdefault("lat", run_midi(port, drv, rules=rules, ready=ready))  # noqa: E731
    else:
        ramp = baseline == "whole ramp"
        run = lambda: out.setdefault("lat", _before(port, drv, rules, ready, ramp))  # noqa: E731
    th = threading.Thread(target=run)
    th.start()
    ready.wait(5)
    start = time.perf_counter() + 0.05
    for t, m in schedule:
        while time.perf_counter() < start + t - 0.002:
            time.sleep(0.001)
        while time.perf_counter() < start + t:
            pass
        port.send(m)
    port.close()
    th.join(30)
    drv.write = write
    drv.close(home=False)
    lat = out.get("lat", [])
    assert drv.bytes_sent > sent_before
    return lat, writes[0] / max(len(lat), 1)


def _p99(lat: list[float]) -> float:
    s = sorted(lat)
    return s[int(0.99 * (len(s) - 1))]


def _figures(lat: list[float]) -> str:
    s = sorted(lat)
    return f"{statistics.median(s) * 1e3:.2f} / {_p99(s) * 1e3:.2f} / {s[-1] * 1e3:.2f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--notes", type=int, default=96)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--tempo", type=float, default=1.0, help="the chords' speed over the file's")
    ap.add_argument("--ways", nargs="+", default=["phrases", "chords"])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    from melomotion.drivers import get_driver
    from melomotion.robots import load_robot

    notes = _notes(args.notes)
    failed = []
    print(
        f"BWV 66.6's first {len(notes)} note-ons, {args.repeats} times each way; "
        "note-on to the first frame's write returning, p50 / p99 / largest (ms)\n"
    )
    print(
        "| robot, board | notes | as it is | frames a note | whole ramp planned first (before) "
        "| one frame a note (before) |"
    )
    print("|---|---|---|---|---|---|")
    for name, ctrl in BOARDS:
        robot = load_robot(name)
        ramps = not get_driver(ctrl).speed_control
        for how in args.ways:
            schedule = _schedule(notes, how, args.tempo)
            now, whole, one, frames = [], [], [], []
            for _ in range(args.repeats):  # interleaved: the machine's load falls on each
                lat, per = _play(robot, ctrl, schedule, None)
                now += lat
                frames.append(per)
                if ramps:
                    whole += _play(robot, ctrl, schedule, "whole ramp")[0]
                one += _play(robot, ctrl, schedule, "one frame")[0]
            if _p99(now) > BOUND_S:
                failed.append(f"{robot.name}, {ctrl}, {how}")
            print(
                f"| {robot.name}, {ctrl} ({how}) | {len(now)} | {_figures(now)} | "
                f"{statistics.median(frames):.1f} | {_figures(whole) if whole else 'the same'} "
                f"| {_figures(one)} |"
            )
    if failed:
        print(f"\np99 over {BOUND_S * 1e3:.0f} ms: {'; '.join(failed)}")
    return 1 if args.check and failed else 0


if __name__ == "__main__":
    sys.exit(main())
