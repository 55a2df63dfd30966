"""The ``sim`` driver after a long live drive: its angle now, kept against walking the trace,
and the trace's memory, kept to its last commands against all of them.

The studio's live drive reports the simulated pose (every joint's :meth:`SimDriver.position`)
at each status, while the sliders send up to 50 poses a second. The angle was found by walking
every command of the trace, so a status grew with the session; the driver now keeps the angle
after its last command. And the trace kept every command, about 90 MB an hour; it now keeps the
last ``SimDriver.TRACE_KEEP`` entries, the older folded into each joint's state. This script
drives the AL5A's four joints at 50 poses a second for each ``--minutes`` and, in the same run:
times the pose by the walk (the baseline, ``SimDriver._walk``) and by :meth:`SimDriver.position`
(medians of 20) and checks they agree; and measures with ``tracemalloc`` the memory the driver
holds with every entry kept (the baseline) and as it is, and checks that their poses agree.

    python benchmarks/sim_position.py [--minutes 1 10 60] [--check]

``--check`` fails (exit 1) where the kept pose takes 0.1 ms or more, or the driver holds 32 MB.
"""

from __future__ import annotations

import argparse
import random
import sys
import tracemalloc

from _timing import median_ms


def _driven(robot, minutes: float, keep: int | None = None):
    """A ``sim`` driver after ``minutes`` of four joints at 50 random poses a second (``keep``:
    its trace's ``TRACE_KEEP``) and the MB it holds, by ``tracemalloc``."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.base import Command

    names = [j.name for j in robot.joints]
    rng = random.Random(1)
    tracemalloc.start()
    drv = get_driver("sim")(robot, None)
    if keep is not None:
        drv.TRACE_KEEP = keep
    for k in range(int(minutes * 60 * 50)):
        targets = {n: robot.joint(n).clamp(rng.uniform(-60, 60)) for n in names}
        drv.encode([Command(k / 50, targets)])
    held = tracemalloc.get_traced_memory()[0] / 1e6
    tracemalloc.stop()
    return drv, held


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, nargs="+", default=[1, 10, 60])
    ap.add_argument(
        "--check", action="store_true", help="fail where the kept pose takes 0.1 ms or 32 MB"
    )
    args = ap.parse_args(argv)
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    names = [j.name for j in robot.joints]
    print(
        "| live drive | commands sent | walk (before): median ms | kept (now): median ms | "
        "every entry kept (before): entries, MB | last kept (now): entries, MB |"
    )
    print("|---|---|---|---|---|---|")
    worst = most = 0.0
    for minutes in args.minutes:
        whole, whole_mb = _driven(robot, minutes, keep=10**12)
        drv, mb = _driven(robot, minutes)
        now = int(minutes * 60 * 50) / 50
        walked = [whole._walk(n, now) for n in names]
        if [drv.position(n, now) for n in names] != walked or [
            drv._walk(n, now) for n in names
        ] != walked:
            raise SystemExit(f"sim_position: the poses differ at {minutes:g} min")
        before = median_ms(lambda: [whole._walk(n, now) for n in names], 20)  # noqa: B023
        kept = median_ms(lambda: [drv.position(n, now) for n in names], 20)  # noqa: B023
        worst, most = max(worst, kept), max(most, mb)
        print(
            f"| {minutes:g} min | {int(minutes * 60 * 50):,} | {before:.1f} | {kept:.4f} | "
            f"{len(whole.trace):,}, {whole_mb:.1f} | {len(drv.trace):,}, {mb:.1f} |"
        )
    if args.check and (worst >= 0.1 or most >= 32):
        print(f"missed: the kept pose took {worst:.3f} ms, the driver held {most:.1f} MB")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
