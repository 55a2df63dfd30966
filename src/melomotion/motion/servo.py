"""The servo model: each joint follows its commanded target within its speed and acceleration
limits, and a new command interrupts the move in progress, as a real servo does.

Model (reference/algorithms.md, "Servo motion"): a rate- and acceleration-limited tracker. At every
step the joint accelerates (at most ``a``) toward the speed ``sign(e) * min(v_max, sqrt(2 a |e|))``
that lets it brake to a stop on the target ``e`` away, so a rest-to-rest move takes the trapezoid's
``T = D/V + V/A`` (or ``2 sqrt(D/A)`` for short moves) and an interrupted move carries its velocity
into the next one (momentum can carry it past the old target, never past a joint limit: the end
stops hold it). The thesis's acceleration value (ASC16 units, 1..255; no visible difference above
50, thesis 5.3.1.2.2) scales the ramp: ``a = max_accel_dps2 * min(acc, 50) / 50``.

Integration runs at 1 kHz internally, each joint on its own (they do not interact), and is
reported at ``rate`` Hz.

The model follows the **commanded trajectory** (:mod:`.commanded`): the set-points a show really
sends, when they take effect, on the kind of controller given (``caps``; default: one command per
cue with its speed and acceleration, as the ``sim`` driver and the speed-commanded controllers
take them; ramps of set-points for controllers without speed commands). :func:`follow` runs the
same model over any list of set-points, such as the commands decoded from a controller's wire.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..performance import Performance

if TYPE_CHECKING:  # numpy is imported where it is used, so the CLI starts fast
    import numpy as np
from .commanded import IDEAL, Capabilities, CommandPlan, SetPoint, accel_dps2, plan_commands

REACH_TOL_DEG = 0.5  # interrupted this close to its target, a move still counts as reached
ARRIVED_DEG = 1e-3  # arrival time: when the joint is (all but) on its target
INTERNAL_RATE = 1000


_accel = accel_dps2


def command_times(perf: Performance, lead: str = "robot") -> list[float]:
    """When each cue's move departs on the commanded trajectory (the ideal controller); a cue
    merged into a later one by the bandwidth check departs with it."""
    plan = plan_commands(perf, IDEAL, lead=lead)
    by_cue = {c.cue: c for c in plan.cues}
    out = []
    for k, cue in enumerate(perf.cues):
        c = by_cue.get(k)
        if c is not None and c.status == "merged" and c.merged_into is not None:
            c = by_cue.get(c.merged_into)
        out.append(c.depart if c is not None else cue.t)
    return out


@dataclass(slots=True)
class CueReach:
    cue: int
    joint: str
    t: float  # cue time
    target: float
    reached: bool
    arrival: float | None  # arrival time minus cue time (s); None if interrupted first
    error: float  # distance to the target when the next command came (degrees)
    end_t: float | None = None  # when the move ended: arrival, or the next command taking over


@dataclass(slots=True)
class ServoReport:
    reaches: list[CueReach] = field(default_factory=list)

    @property
    def reached_share(self) -> float:
        return sum(r.reached for r in self.reaches) / len(self.reaches) if self.reaches else 1.0

    @property
    def worst_lateness(self) -> float:
        late = [r.arrival for r in self.reaches if r.arrival is not None]
        return max(late, default=0.0)

    def per_cue(self) -> dict[int, bool]:
        out: dict[int, bool] = {}
        for r in self.reaches:
            out[r.cue] = out.get(r.cue, True) and r.reached
        return out


@dataclass(slots=True)
class Trajectory:
    """Joint angles (degrees) at ``rate`` Hz: ``t`` (n_frames,), ``q`` (n_frames, n_joints)."""

    joints: list[str]
    t: np.ndarray  # seconds, (n_frames,)
    q: np.ndarray  # degrees, (n_frames, n_joints)
    qd: np.ndarray  # velocities, deg/s, (n_frames, n_joints)
    rate: float
    report: ServoReport
    plan: CommandPlan | None = None  # the commanded trajectory it follows, when simulated

    def column(self, joint: str):
        return self.q[:, self.joints.index(joint)]


def simulate(
    perf: Performance,
    *,
    rate: float = 100.0,
    lead: str = "robot",
    tail: float = 1.0,
    caps: Capabilities = IDEAL,
    plan: CommandPlan | None = None,
) -> Trajectory:
    """Run the servo model over the performance's commanded trajectory (module docstring)."""
    import numpy as np

    plan = plan or plan_commands(perf, caps, lead=lead)
    traj = follow(perf, plan.setpoints, rate=rate, tail=tail)
    # a pose the plan left out (no wire time, or no time to move) was not performed
    for cp in plan.cues:
        if cp.status != "merged":
            continue
        cue = perf.cues[cp.cue]
        for name, v in cue.targets.items():
            q = float(np.interp(cue.t, traj.t, traj.column(name)))
            traj.report.reaches.append(CueReach(cp.cue, name, cue.t, v, False, None, abs(q - v)))
    traj.report.reaches.sort(key=lambda r: (r.cue, r.joint))
    traj.plan = plan
    return traj


def follow(
    perf: Performance,
    setpoints: Sequence[SetPoint],
    *,
    rate: float = 100.0,
    tail: float = 1.0,
) -> Trajectory:
    """The servo model over a list of set-points (the plan's, or ones decoded from a wire).

    A set-point's ``speed`` (deg/s per joint) caps the joint's speed where given, else the joint's
    limit; its ``acceleration`` (ASC16 units) scales the ramp where given. A cue is reached on a
    joint when the joint arrives on the cue's target after its ``final`` set-point, before a later
    cue's set-point for that joint takes over (within 0.5 degrees then counts too).

    The joints do not interact, so each is integrated on its own, step by step while it moves;
    a joint at rest on its target stays there until its next set-point, and that span is filled
    in without stepping (a dance's joints are still about three quarters of the time, which is
    what makes a 10-minute song simulate in seconds rather than a minute).
    """
    import numpy as np

    if not 1 <= rate <= INTERNAL_RATE:
        raise ValueError(f"rate must be 1..{INTERNAL_RATE} Hz, got {rate}")
    robot = perf.robot
    names = robot.joint_names
    idx = {n: i for i, n in enumerate(names)}
    sps = sorted(setpoints, key=lambda s: s.t)
    start = min([0.0, *(s.t for s in sps)])
    end = max([perf.duration_s, *(c.t for c in perf.cues), *(s.t for s in sps)]) + tail
    dt = 1.0 / INTERNAL_RATE
    n_steps = int(math.ceil((end - start) / dt)) + 1
    every = max(1, int(round(INTERNAL_RATE / rate)))
    n_frames = (n_steps + every - 1) // every
    out_t = start + np.arange(n_frames) * every * dt + dt  # the state after each reported step
    out_q = np.empty((n_frames, len(names)))
    out_v = np.empty((n_frames, len(names)))
    # each joint's set-points, with the step at which each takes effect (sorted: stable by time)
    events: list[list[tuple[int, SetPoint]]] = [[] for _ in names]
    step = 0
    for sp in sps:
        while not sp.t <= start + step * dt + 1e-12:  # the first step with t + 1e-12 >= sp.t
            step += 1
        for name in sp.targets:
            events[idx[name]].append((step, sp))
    report = ServoReport()
    for i, joint in enumerate(robot.joints):
        _follow_joint(
            perf, joint, events[i], report, out_q[:, i], out_v[:, i], start, n_steps, every, end
        )
    report.reaches.sort(key=lambda r: (r.cue, r.joint))
    return Trajectory(names, out_t, out_q, out_v, rate, report)


def _follow_joint(perf, joint, events, report, q_col, v_col, start, n_steps, every, end) -> None:
    """One joint of :func:`follow`: its positions and velocities into ``q_col`` / ``v_col`` (one
    entry every ``every`` steps), its cue reaches into ``report``."""
    name = joint.name
    dt = 1.0 / INTERNAL_RATE
    pos = float(joint.home)
    vel = 0.0
    target = pos
    vmax = float(joint.max_speed_dps)
    acc = float(joint.max_accel_dps2)
    adt = acc * dt  # the most the speed changes in a step
    lo, hi = float(joint.min), float(joint.max)
    sqrt, dt2 = math.sqrt, dt * dt
    goal: list | None = None  # the cue it is heading for: [cue, cue t, cue target, final applied]

    def close(g: list, t: float, reached_now: bool) -> None:
        k, ct, tg, _final = g
        reached = reached_now or abs(pos - tg) <= REACH_TOL_DEG
        report.reaches.append(
            CueReach(k, name, ct, tg, reached, t - ct if reached else None, abs(pos - tg), t)
        )

    ei, n_ev = 0, len(events)
    step = 0
    while step < n_steps:
        t = start + step * dt
        while ei < n_ev and events[ei][0] == step:
            sp = events[ei][1]
            ei += 1
            v = float(sp.targets[name])  # numpy's bools do not subtract (the signs below)
            cue = perf.cues[sp.cue] if 0 <= sp.cue < len(perf.cues) else None
            if goal is not None and goal[0] != sp.cue:
                close(goal, t, False)  # a later cue takes over before it got there
                goal = None
            if goal is None and cue is not None and name in cue.targets:
                goal = [sp.cue, cue.t, cue.targets[name], False]
            if sp.final and goal is not None:
                goal[3] = True
                goal[2] = v  # the target as commanded (the controller's rounding)
            target = v
            want = (sp.speed or {}).get(name)
            vmax = float(min(joint.max_speed_dps, want) if want else joint.max_speed_dps)
            acc = float(_accel(joint, sp.acceleration))
            adt = acc * dt
            if (
                goal is not None
                and goal[3]
                and abs(pos - goal[2]) <= ARRIVED_DEG
                and abs(vel) < 1e-6
            ):
                close(goal, t, True)
                goal = None
        if vel == 0.0 and pos == target and (goal is None or not goal[3]):
            # at rest on its target: nothing changes until its next set-point
            nxt = events[ei][0] if ei < n_ev else n_steps
            f0, f1 = -(-step // every), -(-nxt // every)
            q_col[f0:f1] = pos
            v_col[f0:f1] = 0.0
            step = nxt
            continue
        err = target - pos
        # the fastest speed from which the joint can still stop on the target, in discrete time:
        # v dt + v^2 / (2 a) <= |e|
        brake = acc * (-dt + sqrt(dt2 + 2 * abs(err) / acc))
        sgn = (err > 0) - (err < 0)
        v_des = sgn * min(vmax, brake)
        dv = v_des - vel
        vel = vel + (adt if dv > adt else -adt if dv < -adt else dv)
        new = pos + vel * dt
        rest = target - new
        crossed = ((rest > 0) - (rest < 0)) != sgn
        if crossed or abs(rest) < 1e-9:
            new = target  # arrive exactly instead of overshooting by a fraction of a step
        if crossed:
            vel = 0.0
        # the servo's end stops: a move carried past a limit by its momentum stops there
        if new < lo or new > hi:
            new = min(max(new, lo), hi)
            vel = 0.0
        pos = new
        if goal is not None and goal[3] and abs(pos - goal[2]) <= ARRIVED_DEG:
            close(goal, t + dt, True)
            goal = None
        if step % every == 0:
            q_col[step // every] = pos
            v_col[step // every] = vel
        step += 1
    if goal is not None:
        k, ct, tg, _f = goal
        report.reaches.append(CueReach(k, name, ct, tg, False, None, abs(pos - tg), end))
