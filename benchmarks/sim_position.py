"""The ``sim`` driver's angle now, after a long live drive: kept against walking the trace.

The studio's live drive reports the simulated pose (every joint's :meth:`SimDriver.position`)
at each status, while the sliders send up to 50 poses a second. The angle was found by walking
every command of the trace, so a status grew with the session. The driver now keeps the angle
after its last command. This script drives the AL5A's four joints at 50 poses a second for
each ``--minutes`` and times, in the same run, the pose by the walk (the baseline,
``SimDriver._walk``) and by :meth:`SimDriver.position`: medians of 20, and checks they agree.

    python benchmarks/sim_position.py [--minutes 1 10 60] [--check]

``--check`` fails (exit 1) where the kept pose takes 0.1 ms or more.
"""

from __future__ import annotations

import argparse
import random
import sys

from _timing import median_ms


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, nargs="+", default=[1, 10, 60])
    ap.add_argument("--check", action="store_true", help="fail where the kept pose takes 0.1 ms")
    args = ap.parse_args(argv)
    from melomotion.drivers import get_driver
    from melomotion.drivers.base import Command
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    names = [j.name for j in robot.joints]
    print(
        "| live drive | commands in the trace | walk (before): median ms | kept (now): median ms |"
    )
    print("|---|---|---|---|")
    worst = 0.0
    for minutes in args.minutes:
        drv = get_driver("sim")(robot, None)
        rng = random.Random(1)
        poses = int(minutes * 60 * 50)
        for k in range(poses):
            targets = {n: robot.joint(n).clamp(rng.uniform(-60, 60)) for n in names}
            drv.encode([Command(k / 50, targets)])
        now = poses / 50
        walked = [drv._walk(n, now) for n in names]
        if [drv.position(n, now) for n in names] != walked:
            raise SystemExit(f"sim_position: the poses differ at {minutes:g} min")
        before = median_ms(lambda: [drv._walk(n, now) for n in names], 20)  # noqa: B023
        kept = median_ms(lambda: [drv.position(n, now) for n in names], 20)  # noqa: B023
        worst = max(worst, kept)
        print(f"| {minutes:g} min | {len(drv.trace):,} | {before:.1f} | {kept:.4f} |")
    if args.check and worst >= 0.1:
        print(f"missed: the kept pose took {worst:.3f} ms (target under 0.1 ms)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
