"""The servo model: each joint follows its commanded target within its speed and acceleration
limits, and a new command interrupts the move in progress, as a real servo does.

Model (reference/algorithms.md, "Servo motion"): a rate- and acceleration-limited tracker. At every
step the joint accelerates (at most ``a``) toward the speed ``sign(e) * min(v_max, sqrt(2 a |e|))``
that lets it brake to a stop on the target ``e`` away, so a rest-to-rest move takes the trapezoid's
``T = D/V + V/A`` (or ``2 sqrt(D/A)`` for short moves) and an interrupted move carries its velocity
into the next one (momentum can carry it past the old target, never past a joint limit: the end
stops hold it). The thesis's acceleration value (ASC16 units, 1..255; no visible difference above
50, thesis 5.3.1.2.2) scales the ramp: ``a = max_accel_dps2 * min(acc, 50) / 50``.

Integration runs at 1 kHz internally and is reported at ``rate`` Hz.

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
    """
    import numpy as np

    if not 1 <= rate <= INTERNAL_RATE:
        raise ValueError(f"rate must be 1..{INTERNAL_RATE} Hz, got {rate}")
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
    amax = np.array([j.max_accel_dps2 for j in joints], float)
    acc = amax.copy()
    lo = np.array([j.min for j in joints], float)
    hi = np.array([j.max for j in joints], float)
    # per joint: the cue it is heading for (cue, cue t, cue target, final set-point applied)
    goal: dict[int, list] = {}
    report = ServoReport()

    def close_goal(i: int, t: float, reached_now: bool) -> None:
        k, ct, tg, _final = goal.pop(i)
        near = abs(pos[i] - tg) <= REACH_TOL_DEG
        reached = reached_now or near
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
                g = goal.get(i)
                if g is not None and g[0] != sp.cue:
                    close_goal(i, t, False)  # a later cue takes over before it got there
                    g = None
                if g is None and cue is not None and name in cue.targets:
                    goal[i] = [sp.cue, cue.t, cue.targets[name], False]
                if sp.final and i in goal:
                    goal[i][3] = True
                    goal[i][2] = v  # the target as commanded (the controller's rounding)
                target[i] = v
                j = joints[i]
                want = (sp.speed or {}).get(name)
                vmax[i] = min(j.max_speed_dps, want) if want else j.max_speed_dps
                acc[i] = _accel(j, sp.acceleration)
                if (
                    i in goal
                    and goal[i][3]
                    and abs(pos[i] - goal[i][2]) <= ARRIVED_DEG
                    and abs(vel[i]) < 1e-6
                ):
                    close_goal(i, t, True)
            si += 1
        err = target - pos
        # the fastest speed from which the joint can still stop on the target, in discrete time:
        # v dt + v^2 / (2 a) <= |e|
        brake = acc * (-dt + np.sqrt(dt * dt + 2 * np.abs(err) / acc))
        v_des = np.sign(err) * np.minimum(vmax, brake)
        dv = np.clip(v_des - vel, -acc * dt, acc * dt)
        vel = vel + dv
        new = pos + vel * dt
        # arrive exactly instead of overshooting by a fraction of a step
        crossed = np.sign(target - new) != np.sign(err)
        new = np.where(crossed | (np.abs(target - new) < 1e-9), target, new)
        vel = np.where(crossed, 0.0, vel)
        # the servo's end stops: a move carried past a limit by its momentum stops there
        stopped = (new < lo) | (new > hi)
        new = np.clip(new, lo, hi)
        vel = np.where(stopped, 0.0, vel)
        pos = new
        for i in list(goal):
            if goal[i][3] and abs(pos[i] - goal[i][2]) <= ARRIVED_DEG:
                close_goal(i, t + dt, True)
        if step % every == 0:
            out_t.append(t + dt)  # the state after this step
            out_q.append(pos.copy())
            out_v.append(vel.copy())
    for i in list(goal):
        k, ct, tg, _f = goal.pop(i)
        report.reaches.append(CueReach(k, names[i], ct, tg, False, None, abs(pos[i] - tg), end))
    report.reaches.sort(key=lambda r: (r.cue, r.joint))
    return Trajectory(names, np.array(out_t), np.array(out_q), np.array(out_v), rate, report)
