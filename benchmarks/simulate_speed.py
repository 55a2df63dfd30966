"""Speed of the servo model, measured side by side with a baseline in the same run.

``melomotion.motion.follow`` integrates each joint on its own and skips the spans a joint rests on
its target. The baseline, :func:`reference_follow` below, is the model as first written: every
joint stepped together at 1 kHz with numpy for the whole song. Both run on the same commanded
set-points of the bundled K. 545 repeated to 10 minutes (the editor's long song), danced by both
robots with both presets; their trajectories and reports must be identical to the bit, and the
time of each is reported with the ratio. Target: ``follow`` at most 0.05 of the song's length
(30 s of a 10-minute song; the studio's Generate waits for it) and at most 0.25 of the baseline.

Runs are interleaved (A, B, A, B, ...) so drift affects both sides alike; medians are reported.

    python benchmarks/simulate_speed.py [--repeat 3] [--check]

``--check`` exits 1 if a target is missed or the two differ.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def reference_follow(perf, setpoints, *, rate: float = 100.0, tail: float = 1.0):
    """The servo model stepping every joint at once for the whole song (the baseline; the
    module docstring of :mod:`melomotion.motion.servo` states the model)."""
    import numpy as np

    from melomotion.motion.servo import (
        ARRIVED_DEG,
        INTERNAL_RATE,
        REACH_TOL_DEG,
        CueReach,
        ServoReport,
        Trajectory,
        accel_dps2,
    )

    robot = perf.robot
    names = robot.joint_names
    idx = {n: i for i, n in enumerate(names)}
    joints = robot.joints
    sps = sorted(setpoints, key=lambda s: s.t)
    start = min([0.0, *(s.t for s in sps)])
    end = max([perf.duration_s, *(c.t for c in perf.cues), *(s.t for s in sps)]) + tail
    dt = 1.0 / INTERNAL_RATE
    n_steps = int(math.ceil((end - start) / dt)) + 1
    every = max(1, int(round(INTERNAL_RATE / rate)))
    pos = np.array([j.home for j in joints], float)
    vel = np.zeros(len(joints))
    target = pos.copy()
    vmax = np.array([j.max_speed_dps for j in joints], float)
    acc = np.array([j.max_accel_dps2 for j in joints], float)
    lo = np.array([j.min for j in joints], float)
    hi = np.array([j.max for j in joints], float)
    goal: dict[int, list] = {}
    report = ServoReport()

    def close(i: int, t: float, now: bool) -> None:
        k, ct, tg, _final = goal.pop(i)
        reached = now or abs(pos[i] - tg) <= REACH_TOL_DEG
        report.reaches.append(
            CueReach(k, names[i], ct, tg, reached, t - ct if reached else None, abs(pos[i] - tg), t)
        )

    out_t, out_q, out_v = [], [], []
    si = 0
    for step in range(n_steps):
        t = start + step * dt
        while si < len(sps) and sps[si].t <= t + 1e-12:
            sp = sps[si]
            cue = perf.cues[sp.cue] if 0 <= sp.cue < len(perf.cues) else None
            for name, v in sp.targets.items():
                i = idx[name]
                if i in goal and goal[i][0] != sp.cue:
                    close(i, t, False)
                if i not in goal and cue is not None and name in cue.targets:
                    goal[i] = [sp.cue, cue.t, cue.targets[name], False]
                if sp.final and i in goal:
                    goal[i][3] = True
                    goal[i][2] = v
                target[i] = v
                want = (sp.speed or {}).get(name)
                vmax[i] = min(joints[i].max_speed_dps, want) if want else joints[i].max_speed_dps
                acc[i] = accel_dps2(joints[i], sp.acceleration)
                if i in goal and goal[i][3] and abs(pos[i] - goal[i][2]) <= ARRIVED_DEG:
                    if abs(vel[i]) < 1e-6:
                        close(i, t, True)
            si += 1
        err = target - pos
        brake = acc * (-dt + np.sqrt(dt * dt + 2 * np.abs(err) / acc))
        v_des = np.sign(err) * np.minimum(vmax, brake)
        vel = vel + np.clip(v_des - vel, -acc * dt, acc * dt)
        new = pos + vel * dt
        crossed = np.sign(target - new) != np.sign(err)
        new = np.where(crossed | (np.abs(target - new) < 1e-9), target, new)
        vel = np.where(crossed, 0.0, vel)
        stopped = (new < lo) | (new > hi)
        new = np.clip(new, lo, hi)
        vel = np.where(stopped, 0.0, vel)
        pos = new
        for i in list(goal):
            if goal[i][3] and abs(pos[i] - goal[i][2]) <= ARRIVED_DEG:
                close(i, t + dt, True)
        if step % every == 0:
            out_t.append(t + dt)
            out_q.append(pos.copy())
            out_v.append(vel.copy())
    for i in list(goal):
        k, ct, tg, _f = goal.pop(i)
        report.reaches.append(CueReach(k, names[i], ct, tg, False, None, abs(pos[i] - tg), end))
    report.reaches.sort(key=lambda r: (r.cue, r.joint))
    return Trajectory(names, np.array(out_t), np.array(out_q), np.array(out_v), rate, report)


def same(a, b) -> bool:
    """Two trajectories identical to the bit, reports included."""
    import numpy as np

    def rows(tr):
        return [
            (r.cue, r.joint, r.t, r.target, r.reached, r.arrival, r.error, r.end_t)
            for r in tr.report.reaches
        ]

    return (
        a.q.shape == b.q.shape
        and np.array_equal(a.t, b.t)
        and np.array_equal(a.q, b.q)
        and np.array_equal(a.qd, b.qd)
        and rows(a) == rows(b)
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    args = ap.parse_args()

    from _browser import ten_minute_song

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.motion import follow
    from melomotion.motion.commanded import IDEAL, plan_commands
    from melomotion.music import read_song
    from melomotion.robots import load_robot

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ten_minutes.mid"
        length = ten_minute_song(path)
        analysis = analyze(read_song(path))
    ok = True
    print(f"song: K. 545 repeated, {length:.0f} s; median of {args.repeat} interleaved runs")
    print(
        f"{'robot':6} {'preset':11} {'cues':>5} {'follow s':>9} {'baseline s':>11} "
        f"{'ratio':>6} {'x song':>7} identical"
    )
    for robot_name in ("al5a", "khr1"):
        robot = load_robot(robot_name)
        for preset in ("thesis", "expressive"):
            perf = dance(analysis, robot, preset=preset)
            sps = plan_commands(perf, IDEAL).setpoints
            fast, base = [], []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                a = follow(perf, sps)
                fast.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                b = reference_follow(perf, sps)
                base.append(time.perf_counter() - t0)
            f, g = statistics.median(fast), statistics.median(base)
            equal = same(a, b)
            ok &= equal and f <= 0.05 * length and f <= 0.25 * g
            print(
                f"{robot_name:6} {preset:11} {len(perf.cues):5d} {f:9.2f} {g:11.2f} "
                f"{f / g:6.3f} {f / length:7.4f} {'yes' if equal else 'NO'}"
            )
    print(
        "targets: follow <= 0.05 x song and <= 0.25 x baseline, identical:",
        "met" if ok else "MISSED",
    )
    return 1 if args.check and not ok else 0


if __name__ == "__main__":
    raise SystemExit(main())
