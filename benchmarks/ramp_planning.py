"""What planning a live move's ramp costs, against the planning before December 2026.

A live MIDI note on a controller that takes no speed (the ASC16, the RCB-1) leaves as a ramp of
frames (:func:`melomotion.motion.commanded.move_ramp`), planned between the note's arrival and its
first frame's write: a note-on must reach the wire within 5 ms (p99), so the plan's time is most
of that budget. Each frame's position is rounded toward the move's target
(``realized_position_toward``). Until December 2026 every frame worked out the target's own units
again, and every frame was rounded once more after (the frames before the last already are); the
baseline here plans the same moves that way, in the same run: the controller's rounding with its
memo of the target cleared at each frame, and the second rounding of every frame. Both must give
the same frames (checked). Reported per robot: the median ms a move over random moves between
random poses (each joint within its limits), and the ratio.

    python benchmarks/ramp_planning.py [--moves 300] [--repeats 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import statistics
import time

BOARDS = (("khr1", "rcb1"), ("al5a", "asc16"))


def _moves(robot, n: int, seed: int = 1):
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        a = {j.name: rng.uniform(j.min, j.max) for j in robot.joints}
        b = {j.name: rng.uniform(j.min, j.max) for j in robot.joints}
        out.append((a, b))
    return out


def _as_before(drv, caps):
    """``caps`` planning as before: the target's units worked out at every frame."""

    def toward(name, degrees, target):
        drv._toward.clear()
        return drv.realized_position_toward(name, degrees, target)

    return dataclasses.replace(caps, realize_position_toward=toward)


def _plan(robot, caps, moves, before: bool):
    from melomotion.motion.commanded import move_ramp

    out = []
    for a, b in moves:
        ramp = move_ramp(robot, caps, a, b, 0.0, wire_free=0.0)
        if before:  # every frame rounded once more, as the planning did
            ramp = [
                dataclasses.replace(
                    sp, targets={n: caps.position_of(n, v) for n, v in sp.targets.items()}
                )
                for sp in ramp
            ]
        out.append(ramp)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    from melomotion.drivers import get_driver
    from melomotion.robots import load_robot

    print("| robot, board | joints | frames a move (median) | before: ms a move | now | ratio |")
    print("|---|---|---|---|---|---|")
    for name, board in BOARDS:
        robot = load_robot(name)
        drv = get_driver(board)(robot, serial=object())
        caps = drv.capabilities()
        old_caps = _as_before(drv, caps)
        moves = _moves(robot, args.moves)
        new = _plan(robot, caps, moves, before=False)
        old = _plan(robot, old_caps, moves, before=True)
        same = [[(s.t, s.send_t, s.targets) for s in r] for r in new] == [
            [(s.t, s.send_t, s.targets) for s in r] for r in old
        ]
        if not same:
            raise SystemExit(f"ramp_planning: {name} on the {board}: the frames differ")
        t_old, t_new = [], []
        for _ in range(args.repeats):  # interleaved, so a busy moment costs both
            t0 = time.perf_counter()
            _plan(robot, old_caps, moves, before=True)
            t_old.append((time.perf_counter() - t0) / len(moves) * 1e3)
            t0 = time.perf_counter()
            _plan(robot, caps, moves, before=False)
            t_new.append((time.perf_counter() - t0) / len(moves) * 1e3)
        b, n = statistics.median(t_old), statistics.median(t_new)
        frames = statistics.median(len(r) for r in new)
        print(
            f"| {name}, {board} | {len(robot.joints)} | {frames:g} | {b:.2f} | {n:.2f} | "
            f"{n / b:.2f} |"
        )
    print("\nthe frames are the same both ways (checked)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
