"""Dispatch timing on the real clock: melomotion's scheduler against the thesis's loop.

The thesis (section 5.5, Fig. 5.28) sent each command as soon as the current time was within one
beat of its time marker (``while marker - now > beat_duration: update now``), so commands left up to
a whole beat early. melomotion dispatches each command at ``t - lead`` with a sleep-then-spin wait.
Both run here over the same 2,000 cues on the same (virtual, ``sim``) controller, one after the
other; the error of a dispatch is when it left minus when it should have left (for the thesis: the
time marker). Reported: p50 / p99 / max of |error|.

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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cues", type=int, default=2000)
    ap.add_argument("--spacing", type=float, default=0.005, help="seconds between cues")
    ap.add_argument(
        "--beat", type=float, default=0.5, help="beat length of the thesis loop (120 bpm)"
    )
    ap.add_argument("--check", action="store_true", help="exit 1 unless our p99 < 2 ms")
    args = ap.parse_args()

    from melomotion.choreography import Cue, Performance
    from melomotion.drivers import get_driver
    from melomotion.robots import load_robot
    from melomotion.show import MonotonicClock, run_show

    robot = load_robot("al5a")
    cues = tuple(
        Cue(0.2 + k * args.spacing, {"base": 10.0 * math.sin(k / 7)}) for k in range(args.cues)
    )
    perf = Performance(robot, "dance", "thesis", cues, {"duration_s": cues[-1].t})

    log = run_show(perf, lambda: get_driver("sim")(robot), clock=MonotonicClock())
    ours = log.errors

    # the thesis loop, on the same driver and cues
    drv = get_driver("sim")(robot).open()
    from melomotion.drivers import Command

    thesis = []
    start = time.time()
    for c in cues:
        now = time.time() - start
        while c.t - now > args.beat:
            now = time.time() - start
        drv.send(Command(c.t, dict(c.targets)))
        thesis.append((time.time() - start) - c.t)
    drv.close(home=False)

    print(f"{args.cues} cues, {args.spacing * 1e3:.0f} ms apart, sim driver, real clock\n")
    print("| scheduler | p50 | p99 | max | mean signed |")
    print("|---|---|---|---|---|")
    for name, e in (
        ("melomotion (t - lead, sleep + spin)", ours),
        (f"thesis loop (fire within one beat, {args.beat:g} s)", thesis),
    ):
        print(
            f"| {name} | {pct(e, 0.5) * 1e3:.3f} ms | {pct(e, 0.99) * 1e3:.3f} ms | "
            f"{max(abs(x) for x in e) * 1e3:.3f} ms | {statistics.mean(e) * 1e3:+.1f} ms |"
        )
    if args.check and pct(ours, 0.99) >= 0.002:
        print("\nTARGET MISSED: p99 >= 2 ms")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
