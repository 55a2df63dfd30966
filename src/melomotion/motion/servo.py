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

By default commands take effect as :func:`melomotion.show.run_show` would send them: ``t - lead``
with the travel part of the lead (the robot file's ``show.lead``), but never before the previous
cue's moment, so a reachable pose lands on its note and an unreachable one turns on it;
``lead="none"`` applies each command at its cue time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..choreography.performance import Performance
from ..robots.dynamics import move_time

ACC_FULL = 50.0  # ASC16 acceleration value at which the ramp is the joint's full max_accel
REACH_TOL_DEG = 0.5  # interrupted this close to its target, a move still counts as reached
ARRIVED_DEG = 1e-3  # arrival time: when the joint is (all but) on its target
INTERNAL_RATE = 1000


def _accel(joint, acc_value: float | None) -> float:
    if acc_value is None:
        return joint.max_accel_dps2
    return joint.max_accel_dps2 * min(max(acc_value, 1.0), ACC_FULL) / ACC_FULL


def command_times(perf: Performance, lead: str = "robot") -> list[float]:
    """When each cue's command takes effect: ``t - travel`` (show lead) or ``t``."""
    mode = perf.robot.show.lead if lead == "robot" else lead
    pos = dict(perf.robot.home)
    out = []
    for cue in perf.cues:
        travel = 0.0
        if mode == "land":
            for name, v in cue.targets.items():
                j = perf.robot.joint(name)
                speed = min(j.max_speed_dps, cue.speed) if cue.speed else j.max_speed_dps
                travel = max(travel, move_time(v - pos[name], speed, _accel(j, cue.acceleration)))
        for name, v in cue.targets.items():
            pos[name] = v
        # never before the previous cue's moment: that pose gets its note, then this one leaves
        prev = perf.cues[len(out) - 1].t if out else -math.inf
        out.append(max(cue.t - travel, prev))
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
    t: object  # numpy array
    q: object  # numpy array
    qd: object  # velocities, deg/s
    rate: float
    report: ServoReport

    def column(self, joint: str):
        return self.q[:, self.joints.index(joint)]


def simulate(
    perf: Performance, *, rate: float = 100.0, lead: str = "robot", tail: float = 1.0
) -> Trajectory:
    """Run the servo model over a performance (see the module docstring)."""
    import numpy as np

    if not 1 <= rate <= INTERNAL_RATE:
        raise ValueError(f"rate must be 1..{INTERNAL_RATE} Hz, got {rate}")
    robot = perf.robot
    names = robot.joint_names
    idx = {n: i for i, n in enumerate(names)}
    joints = robot.joints
    times = command_times(perf, lead)
    start = min([0.0, *times])
    end = max([perf.duration_s, *(c.t for c in perf.cues)]) + tail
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
    # pending reach bookkeeping per joint: (cue index, cue t, target)
    pending: dict[int, tuple[int, float, float]] = {}
    report = ServoReport()
    out_t, out_q, out_v = [], [], []
    order = sorted(range(len(perf.cues)), key=lambda k: times[k])
    ci = 0
    for step in range(n_steps):
        t = start + step * dt
        while ci < len(order) and times[order[ci]] <= t + 1e-12:
            k = order[ci]
            cue = perf.cues[k]
            for name, v in cue.targets.items():
                i = idx[name]
                if i in pending:  # interrupted before it got there
                    pk, pt, ptg = pending.pop(i)
                    near = abs(pos[i] - ptg) <= REACH_TOL_DEG
                    report.reaches.append(
                        CueReach(
                            pk, name, pt, ptg, near, t - pt if near else None, abs(pos[i] - ptg), t
                        )
                    )
                target[i] = v
                j = joints[i]
                vmax[i] = min(j.max_speed_dps, cue.speed) if cue.speed else j.max_speed_dps
                acc[i] = _accel(j, cue.acceleration)
                if abs(pos[i] - v) <= REACH_TOL_DEG and abs(vel[i]) < 1e-6:
                    report.reaches.append(
                        CueReach(k, name, cue.t, v, True, t - cue.t, abs(pos[i] - v), t)
                    )
                else:
                    pending[i] = (k, cue.t, v)
            ci += 1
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
        for i in list(pending):
            if abs(pos[i] - target[i]) <= ARRIVED_DEG:
                pk, pt, ptg = pending.pop(i)
                report.reaches.append(
                    CueReach(pk, names[i], pt, ptg, True, t + dt - pt, abs(pos[i] - ptg), t + dt)
                )
        if step % every == 0:
            out_t.append(t + dt)  # the state after this step
            out_q.append(pos.copy())
            out_v.append(vel.copy())
    for i, (pk, pt, ptg) in pending.items():
        report.reaches.append(CueReach(pk, names[i], pt, ptg, False, None, abs(pos[i] - ptg), end))
    report.reaches.sort(key=lambda r: (r.cue, r.joint))
    return Trajectory(names, np.array(out_t), np.array(out_q), np.array(out_v), rate, report)
