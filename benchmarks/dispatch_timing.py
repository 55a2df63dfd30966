"""Dispatch timing on the real clock: melomotion's scheduler against the thesis's loop.

The thesis (section 5.5, Fig. 5.28) sent each command as soon as the current time was within one
beat of its time marker (``while marker - now > beat_duration: update now``), so commands left up to
a whole beat early. melomotion dispatches each command at ``t - lead`` with a sleep-then-spin wait.
Both run here over the same 2,000 cues on the same (virtual, ``sim``) controller, one after the
other; the error of a dispatch is when it left minus when it should have left (for the thesis: the
time marker). Reported: p50 / p99 / max of |error|, first on an idle machine, then with every core
busy (one process spinning per core, started before and stopped after the run), and melomotion's
scheduler also without its real-time priority, so the effect of each is seen in the same run.

    python benchmarks/dispatch_timing.py [--cues 2000] [--spacing 0.005] [--check]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time


def pct(values, q):
    v = sorted(abs(x) for x in values)
    return v[min(len(v) - 1, math.ceil(q * len(v)) - 1)]


SPIN = "import time\nend = time.monotonic() + {secs}\nwhile time.monotonic() < end: pass\n"


def _spinners(n: int, secs: float):
    import subprocess

    return [subprocess.Popen([sys.executable, "-c", SPIN.format(secs=secs)]) for _ in range(n)]


def _ours(perf, robot, realtime: bool):
    from melomotion.drivers import get_driver
    from melomotion.show import MonotonicClock, run_show

    log = run_show(
        perf, lambda: get_driver("sim")(robot), clock=MonotonicClock(), realtime=realtime
    )
    return log.errors, log.priority


def _thesis(cues, robot, beat):
    from melomotion.drivers import Command, get_driver

    drv = get_driver("sim")(robot).open()
    out = []
    start = time.time()
    for c in cues:
        now = time.time() - start
        while c.t - now > beat:
            now = time.time() - start
        drv.send(Command(c.t, dict(c.targets)))
        out.append((time.time() - start) - c.t)
    drv.close(home=False)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cues", type=int, default=2000)
    ap.add_argument("--spacing", type=float, default=0.005, help="seconds between cues")
    ap.add_argument(
        "--beat", type=float, default=0.5, help="beat length of the thesis loop (120 bpm)"
    )
    ap.add_argument("--check", action="store_true", help="exit 1 unless p99 < 2 ms, max < 10 ms")
    args = ap.parse_args()

    import os

    from melomotion.choreography import Cue, Performance
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    cues = tuple(
        Cue(0.2 + k * args.spacing, {"base": 0.5 * math.sin(k / 7)}) for k in range(args.cues)
    )
    perf = Performance(robot, "dance", "thesis", cues, {"duration_s": cues[-1].t})
    span = cues[-1].t + 1.0
    rows = []
    for load in (0, os.cpu_count() or 2):
        procs = _spinners(load, 3 * span + 5) if load else []
        try:
            if procs:
                time.sleep(0.5)  # let them take the cores
            ours, prio = _ours(perf, robot, True)
            plain, _ = _ours(perf, robot, False)
            thesis = _thesis(cues, robot, args.beat)
        finally:
            for p in procs:
                p.kill()
                p.wait()
        what = f"{load} spinning processes" if load else "idle"
        rows.append((what, f"melomotion, {prio}", ours))
        rows.append((what, "melomotion, normal priority", plain))
        rows.append((what, f"thesis loop (fire within one beat, {args.beat:g} s)", thesis))

    print(
        f"{args.cues} cues, {args.spacing * 1e3:.0f} ms apart, sim driver, real clock, "
        f"{os.cpu_count()} cores\n"
    )
    print("| machine | scheduler | p50 | p99 | max | mean signed |")
    print("|---|---|---|---|---|---|")
    for what, name, e in rows:
        print(
            f"| {what} | {name} | {pct(e, 0.5) * 1e3:.3f} ms | {pct(e, 0.99) * 1e3:.3f} ms | "
            f"{max(abs(x) for x in e) * 1e3:.3f} ms | {statistics.mean(e) * 1e3:+.1f} ms |"
        )
    missed = [
        (what, name)
        for what, name, e in rows
        if name.startswith("melomotion, realtime")
        and (pct(e, 0.99) >= 0.002 or max(abs(x) for x in e) >= 0.010)
    ]
    if args.check and missed:
        print(f"\nTARGET MISSED (p99 < 2 ms, max < 10 ms): {missed}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
