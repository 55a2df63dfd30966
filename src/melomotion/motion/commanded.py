"""The commanded trajectory: what leaves for each joint, and when, computed once per performance.

Every consumer of motion uses the same object: ``simulate`` and ``evaluate`` run the servo model
over it, ``render`` and the studio's preview draw that, and ``play`` encodes exactly these
set-points for the controller. So the figures we publish describe the motion a live show sends.

How a cue becomes set-points (``plan_commands``):

1. **Departure.** Each cue's move leaves ``travel`` before its note (the robot file's
   ``show: {lead: land}``; ``lead: start`` leaves on the note), where ``travel`` is the slowest of
   its joints' rest-to-rest trapezoids at the cue's speed and acceleration within the joint's
   limits (:func:`~melomotion.robots.dynamics.move_time`). It never leaves before the previous
   cue's moment (that pose gets its note) nor before the previous move has landed: **every move
   that is sent is sent to its end, never shortened.** Where the cue's own speed and acceleration
   (its expressive intent) would make the pose late, the move uses the joint's limits instead
   (``CuePlan.escalated``).
2. **Landing.** A move that cannot land on its note lands late, and the plan says by how much
   (:class:`CuePlan`: planned time, departure, landing, lateness). A pose that could not land even
   before the next note is left out: its targets join the next cue's (status ``merged``, a
   :class:`Passage` with reason ``time``), so the robot never twitches toward a pose it cannot
   reach and lateness never grows beyond one cue's interval: the robot stays with the music.
3. **Realisation**, by what the controller can be told (:class:`Capabilities`):

   - a controller with speed commands (SSC-32 group-move time, Maestro speed, Dynamixel profile
     velocity, the ``sim`` driver) gets the target once, at the departure, with the speed (as the
     controller can express it: ``realize_speed``) and, where it takes one, the acceleration;
   - a controller without (the ASC16 as the thesis drove it, the RCB-1 in the mode we drive it)
     gets a **ramp**: a stream of intermediate set-points along the trapezoid, one frame every
     ``frame_period`` (longer when the baud rate needs it: a frame may use at most 80 % of the
     wire's time), ending exactly on the target. The servo never sees a step faster than the
     robot file's speed limit and never loses the rest of a move.

4. **The wire.** Each set-point takes effect ``transmit + latency`` after its bytes leave; where
   the wire is still busy the set-point waits for it (milliseconds), and where cues come faster
   than their commands can be sent (a dense passage at a low baud rate) the earlier cue is merged
   into the later one (its targets join the later cue's) and the passage is reported
   (:class:`Passage`), as the scheduler's bandwidth check always did.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

from ..performance import Cue, Performance
from ..robots.dynamics import ACC_FULL, accel_dps2, move_time

WIRE_SHARE = 0.8  # a ramp's frames may use at most this share of the wire's time
RAMP_PERIOD = 0.02  # the fastest ramp: 50 set-points per second
LOOK_AHEAD = 1.0  # a ramp frame names the profile one period ahead (plus feed-forward)


@dataclass(frozen=True)
class Capabilities:
    """What a controller can be told, and what its wire costs.

    ``speed``: a move's speed can be commanded (else: ramps); ``synchronized``: the joints of one
    command start and finish together (an SSC-32 group move), ``realize_group_time`` its
    rounding. ``acceleration``: the cue's acceleration is sent (else the servo accelerates at
    its own limit). ``tx_time(joints)``: seconds to transmit one frame that moves these joints
    (0: an ideal wire): an upper bound, the wire's budget. ``tx_expected_time(targets,
    acceleration, speeds)``: the seconds a frame setting these targets (degrees, as the
    controller rounds them) most likely takes, by its own encoding (a set-up only where the
    frame tells the controller a setting it was not told last): when its bytes have arrived,
    what a move's timing is reckoned from (default: the bound; at 9600 baud the bound is 4-8
    ms over an AL5A's frame on the SSC-32 and the ASC16, and moves timed by it took effect,
    and landed, that much early). ``realize_speed(joint, dps)``: the
    speed the controller will really run when asked for ``dps`` (unit rounding). ``latency``:
    the controller's processing delay before a move starts.
    """

    name: str = "ideal"
    speed: bool = True
    acceleration: bool = True
    frame_period: float = RAMP_PERIOD
    latency: float = 0.0
    tx_time: Callable[[Sequence[str]], float] | None = None
    tx_expected_time: Callable[..., float] | None = None
    realize_speed: Callable[[str, float], float] | None = None
    realize_acceleration: Callable[[float], float] | None = None
    synchronized: bool = False  # one command's joints start and finish together (group moves)
    realize_position: Callable[[str, float], float] | None = None  # the controller's rounding
    # ... and a ramp frame's, toward the move's target (joint, degrees, target)
    realize_position_toward: Callable[[str, float, float], float] | None = None
    realize_group_time: Callable[[float], float] | None = None

    def position_of(self, joint: str, degrees: float) -> float:
        """The angle the controller really receives for ``degrees`` (its unit rounding)."""
        return self.realize_position(joint, degrees) if self.realize_position else degrees

    def position_toward(self, joint: str, degrees: float, target: float) -> float:
        """The angle the controller really receives for a ramp's frame at ``degrees`` on its way
        to ``target``: its units rounded toward the target (where it rounds at all)."""
        if self.realize_position_toward is not None:
            return self.realize_position_toward(joint, degrees, target)
        return self.position_of(joint, degrees)

    def group_time(self, seconds: float) -> float:
        return self.realize_group_time(seconds) if self.realize_group_time else seconds

    def tx(self, joints: Sequence[str]) -> float:
        return self.tx_time(joints) if self.tx_time is not None else 0.0

    def tx_expected(
        self,
        targets: Mapping[str, float],
        acceleration: float | None = None,
        speeds: Mapping[str, float] | None = None,
    ) -> float:
        """When a frame setting ``targets`` has most likely arrived, after it was sent (s); with
        ``acceleration`` and ``speeds`` (default: the limits), where it tells the controller
        those (an ASC16's acceleration, a Maestro's speeds, a Dynamixel's profile velocities:
        set-ups sent only where a channel was told another, from the controller's state now)."""
        if self.tx_expected_time is not None:
            return self.tx_expected_time(targets, acceleration, speeds)
        return self.tx(list(targets))

    def speed_of(self, joint: str, dps: float) -> float:
        return self.realize_speed(joint, dps) if self.realize_speed is not None else dps

    def acceleration_of(self, value: float | None) -> float | None:
        """The acceleration value the controller really receives (``None`` if it takes none)."""
        if not self.acceleration or value is None:
            return None
        return self.realize_acceleration(value) if self.realize_acceleration else value


IDEAL = Capabilities()


@dataclass(frozen=True, slots=True)
class Resume:
    """Where a plan takes up from a plan before it (a show planned a stretch at a time, as
    ``listen --follow`` does): the commanded ``pose`` (each joint's last target), the moment
    ``free_at`` before which no move may leave (the last pose's note, or its landing where that
    is later), and when the wire is free: ``wire_free`` by the plan's estimate of a frame's
    time (the set-points'), ``sent_free`` by the bytes' own (:func:`melomotion.show.plan_show`'s
    frames). Planned from the cue after that plan's last planned (not merged) cue, the frames
    are the ones the whole plan has there."""

    pose: dict[str, float]
    free_at: float = -math.inf
    wire_free: float = -math.inf
    sent_free: float = -math.inf


@dataclass(frozen=True, slots=True)
class SetPoint:
    """One frame of commands: these joints to these angles (degrees), taking effect at ``t``.

    ``speed`` (deg/s per joint) is set where the controller takes speeds, else ``None`` (the
    servo's own); ``acceleration`` in ASC16 units where the controller takes one. ``cue`` is the
    performance cue it serves; ``final`` marks the frame that carries the cue's own targets.
    ``send_t`` is when its bytes leave (``t - transmit - latency``).
    """

    t: float
    targets: dict[str, float]
    speed: dict[str, float] | None
    acceleration: float | None
    cue: int
    final: bool
    send_t: float
    duration: float | None = None  # a synchronized (group) move's time, where the plan sets one


@dataclass(frozen=True, slots=True)
class CuePlan:
    """What the plan does with one cue: ``t`` planned, ``depart`` when its move leaves, ``land``
    when the commanded trajectory is on its targets, ``lateness`` = ``land - t`` (s; <= 0 on
    time), ``status`` on time | late | merged (``merged_into``: the cue that carried its targets,
    for want of wire time or of time to move)."""

    cue: int
    t: float
    depart: float
    land: float | None
    lateness: float | None
    status: str
    travel: float
    progress: float = 1.0  # share of its way the pose's move makes (0 for a merged one)
    merged_into: int | None = None
    escalated: bool = False  # the cue's own speed/acceleration would have lost the pose

    def to_dict(self) -> dict:
        return {
            "cue": self.cue,
            "t": round(self.t, 6),
            "depart": round(self.depart, 6),
            "land": None if self.land is None else round(self.land, 6),
            "lateness_ms": None if self.lateness is None else round(self.lateness * 1e3, 3),
            "status": self.status,
            "travel_ms": round(self.travel * 1e3, 3),
            "progress": round(self.progress, 4),
            "merged_into": self.merged_into,
            "at_limits": self.escalated,
        }


@dataclass(frozen=True, slots=True)
class Passage:
    """A dense passage thinned by the bandwidth check: ``merged`` cues joined later ones."""

    start: float
    end: float
    merged: int
    reason: str = "bandwidth"


@dataclass(slots=True)
class CommandPlan:
    """The commanded trajectory of one performance on one kind of controller."""

    capabilities: Capabilities
    setpoints: list[SetPoint]
    cues: list[CuePlan]
    passages: list[Passage] = field(default_factory=list)
    end: Resume | None = None  # where a plan of the cues after these takes up (``resume``)

    @property
    def late(self) -> list[CuePlan]:
        return [c for c in self.cues if c.status == "late"]

    @property
    def worst_lateness(self) -> float:
        return max((c.lateness for c in self.cues if c.lateness is not None), default=0.0)

    @property
    def preroll(self) -> float:
        """Seconds before the music that the first bytes must leave (>= 0)."""
        return max(0.0, -min((s.send_t for s in self.setpoints), default=0.0))

    def summary(self) -> dict:
        return {
            "cues": len(self.cues),
            "setpoints": len(self.setpoints),
            "late": len(self.late),
            "merged": sum(1 for c in self.cues if c.status == "merged"),
            "worst_lateness_ms": round(max(self.worst_lateness, 0.0) * 1e3, 3),
        }


@dataclass(slots=True)
class _Move:
    """One joint's trapezoid: from ``x0`` at ``t0`` to ``x1`` at peak speed ``v`` and ``a``."""

    x0: float
    x1: float
    t0: float
    v: float
    a: float
    T: float

    def velocity(self, t: float) -> float:
        """The profile's signed velocity (deg/s) at time ``t``."""
        return math.copysign(self.speed(t), self.x1 - self.x0)

    def speed(self, t: float) -> float:
        """The profile's speed (deg/s, >= 0) at time ``t``."""
        tau = t - self.t0
        if tau <= 0 or tau >= self.T or self.x1 == self.x0:
            return 0.0
        v, a = self.v, self.a
        D = abs(self.x1 - self.x0)
        peak = v if D >= v * v / a else math.sqrt(a * D)
        return min(peak, a * tau, a * (self.T - tau))

    def lead(self, t: float) -> float:
        """Where to command the servo so that it is on the profile at ``t``: the profile's
        position plus its stopping distance ``v^2 / (2 a)`` toward the target, never past it."""
        x = self.at(t)
        d = self.x1 - self.x0
        ahead = x + math.copysign(self.speed(t) ** 2 / (2 * self.a), d)
        return min(ahead, self.x1) if d > 0 else max(ahead, self.x1)

    def at(self, t: float) -> float:
        """The profile's position at time ``t`` (before t0: x0; after t0 + T: x1)."""
        tau = t - self.t0
        d = self.x1 - self.x0
        D = abs(d)
        if tau <= 0 or D == 0:
            return self.x0
        if tau >= self.T:
            return self.x1
        v, a = self.v, self.a
        if D >= v * v / a:  # trapezoid: accelerate, cruise, brake
            ta = v / a
            if tau < ta:
                s = 0.5 * a * tau * tau
            elif tau < self.T - ta:
                s = 0.5 * v * ta + v * (tau - ta)
            else:
                r = self.T - tau
                s = D - 0.5 * a * r * r
        else:  # triangle
            half = self.T / 2
            if tau < half:
                s = 0.5 * a * tau * tau
            else:
                r = self.T - tau
                s = D - 0.5 * a * r * r
        return self.x0 + math.copysign(min(s, D), d)


@dataclass(slots=True)
class _MoveOn:
    """One joint's move to rest on ``x1`` from ``x0`` at ``t0`` where it is already moving at
    ``u0`` (deg/s, signed), at peak speed ``v`` and acceleration ``a``: a move taken over in
    flight (:func:`move_ramp`'s ``velocity``). Pieces of constant acceleration: moving away from
    ``x1``, or too fast to stop on it, it brakes to rest first and comes back; else it goes on
    at up to ``v`` (down to it first, if faster) and brakes onto ``x1``. The same interface as
    :class:`_Move` (``T``, ``at``, ``speed``, ``lead``), which it equals where ``u0`` is 0."""

    x0: float
    x1: float
    t0: float
    u0: float
    v: float
    a: float
    T: float = 0.0
    pieces: tuple = ()  # (start s after t0, position, velocity, acceleration)

    def __post_init__(self):
        a, v = self.a, self.v
        x, u, t = self.x0, self.u0, 0.0
        out = []

        def piece(dt: float, acc: float) -> None:
            nonlocal x, u, t
            if dt > 0:
                out.append((t, x, u, acc))
                x, u, t = x + u * dt + 0.5 * acc * dt * dt, u + acc * dt, t + dt

        d = self.x1 - x
        s = math.copysign(1.0, d) if d else -math.copysign(1.0, u)
        if u * s < 0 or u * u / (2 * a) > abs(d) + 1e-12:  # away, or would overshoot: brake
            piece(abs(u) / a, -math.copysign(a, u))
            u = 0.0
            d = self.x1 - x
            s = math.copysign(1.0, d)
        w, D = max(u * s, 0.0), abs(d)
        if w > v:  # faster than this move runs: down to its speed first
            piece((w - v) / a, -s * a)
            D, w = abs(self.x1 - x), v
        peak = min(v, math.sqrt(a * D + w * w / 2))
        piece((peak - w) / a, s * a)
        cruise = D - (peak * peak - w * w) / (2 * a) - peak * peak / (2 * a)
        if peak > 0:
            piece(max(cruise, 0.0) / peak, 0.0)
            piece(peak / a, -s * a)
        self.pieces, self.T = tuple(out), t

    def velocity(self, t: float) -> float:
        """The profile's signed velocity (deg/s) at time ``t``."""
        tau = t - self.t0
        if not self.pieces or tau >= self.T:
            return 0.0
        if tau <= 0:
            return self.u0
        t1, _x, u, acc = next(p for p in reversed(self.pieces) if p[0] <= tau)
        return u + acc * (tau - t1)

    def speed(self, t: float) -> float:
        return abs(self.velocity(t))

    def at(self, t: float) -> float:
        tau = t - self.t0
        if not self.pieces or tau <= 0:
            return self.x0
        if tau >= self.T:
            return self.x1
        t1, x, u, acc = next(p for p in reversed(self.pieces) if p[0] <= tau)
        r = tau - t1
        return x + u * r + 0.5 * acc * r * r

    def lead(self, t: float) -> float:
        """Where to command the servo so that it is on the profile at ``t``: its position plus
        its stopping distance the way it moves (:meth:`_Move.lead`), never past ``x1`` on the
        way to it (braking away from it, the point where it comes to rest)."""
        u = self.velocity(t)
        ahead = self.at(t) + u * abs(u) / (2 * self.a)
        toward = (self.x1 - self.at(t)) * u > 0
        if toward:
            return min(ahead, self.x1) if u > 0 else max(ahead, self.x1)
        return ahead


class Ramp(list):
    """:func:`move_ramp`'s set-points, and each joint's profile (:attr:`moves`), so that a move
    that takes this one over in flight starts from where it is and how fast it goes
    (:meth:`state`)."""

    def __init__(self, setpoints, moves: dict, end: float, more=None):
        super().__init__(setpoints)
        self.moves, self.end = moves, end
        self._more = more  # the set-points not planned yet (move_ramp's first_only)

    def complete(self) -> Ramp:
        """Plan the set-points after the first, where :func:`move_ramp` planned only it
        (``first_only``); the ramp is then what it would have been planned whole."""
        if self._more is not None:
            self.extend(self._more)
            self._more = None
        return self

    def state(self, t: float) -> tuple[dict[str, float], dict[str, float]]:
        """Each joint's position (degrees) and signed velocity (deg/s) on its profile at ``t``."""
        return (
            {n: m.at(t) for n, m in self.moves.items()},
            {n: m.velocity(t) for n, m in self.moves.items()},
        )


def _thin(perf: Performance, caps: Capabilities) -> tuple[list[tuple[int, Cue]], dict, list]:
    """The bandwidth check: a cue whose frame cannot be sent before the next cue's moment is
    merged into the next one (its targets join it; the later cue wins a shared joint)."""
    cues = [(k, c) for k, c in enumerate(perf.cues) if c.targets]
    if caps.tx_time is None:
        return cues, {}, []
    merged_into: dict[int, int] = {}
    passages: list[Passage] = []
    out: list[tuple[int, Cue]] = []
    for k, c in cues:
        while out:
            pk, pc = out[-1]
            if c.t - pc.t >= caps.tx(list(pc.targets)) + 1e-12:
                break
            out.pop()
            merged_into[pk] = k
            c = _joined(pc, c)
            if passages and passages[-1].reason == "bandwidth" and pc.t - passages[-1].end < 1.0:
                p = passages[-1]
                passages[-1] = Passage(p.start, c.t, p.merged + 1)
            else:
                passages.append(Passage(pc.t, c.t, 1))
        out.append((k, c))
    return out, merged_into, passages


def plan_commands(
    perf: Performance,
    caps: Capabilities = IDEAL,
    *,
    lead: str = "robot",
    latency: float | None = None,
    resume: Resume | None = None,
) -> CommandPlan:
    """The commanded trajectory of ``perf`` on a controller that can do ``caps`` (see the module
    docstring). ``lead``: ``"robot"`` (the robot file's ``show.lead``), ``"land"``, ``"start"``
    or ``"none"`` (both: moves leave on their notes). ``resume``: take up from a plan before
    (:class:`Resume`) instead of from the robot's home pose at rest."""
    robot = perf.robot
    mode = robot.show.lead if lead == "robot" else lead
    if latency is None:
        latency = caps.latency
    cues, merged_into, passages = _thin(perf, caps)
    joints = {j.name: j for j in robot.joints}
    resume = resume or Resume(dict(robot.home))
    pos = {**robot.home, **resume.pose}  # where the commanded trajectory is, per joint
    prev_t = resume.free_at  # the previous pose's moment
    prev_land = resume.free_at  # when the previous move lands
    setpoints: list[SetPoint] = []
    plans: list[CuePlan] = []
    carried: tuple[int, Cue] | None = None  # a pose with no time, joining the next cue
    for i, (k, cue) in enumerate(cues):
        if carried is not None:
            ck, cc = carried
            cue = _joined(cc, cue)
            carried = None
        acc_value = caps.acceleration_of(cue.acceleration)
        speeds, accs, span = _limits(cue, joints, caps, acc_value, pos)
        travel = _travel(cue, pos, speeds, accs)
        earliest = max(prev_t, prev_land)
        depart = max(cue.t - travel if mode == "land" else cue.t, earliest)
        escalated = False
        if depart + travel > cue.t + 1e-9 and mode == "land":
            # the cue's speed and acceleration are its expressive intent; where honouring them
            # would make the pose late, the move uses the robot's own limits instead
            full = caps.acceleration_of(ACC_FULL) if acc_value is not None else None
            fast = _limits(Cue(cue.t, cue.targets), joints, caps, full, pos)
            t_fast = _travel(cue, pos, fast[0], fast[1])
            if t_fast < travel - 1e-9:
                speeds, accs, span, acc_value, escalated = *fast, full, True
                travel = t_fast
                depart = max(cue.t - travel, earliest)
        land = depart + travel
        if i + 1 < len(cues) and land > cues[i + 1][1].t + 1e-9:
            # not even late before the next note: rather than a twitch toward it, this pose is
            # left out and its targets join the next cue's (reported, never silent)
            carried = (k, cue)
            merged_into[k] = cues[i + 1][0]
            if passages and passages[-1].reason == "time" and cue.t - passages[-1].end < 1.0:
                p = passages[-1]
                passages[-1] = Passage(p.start, cues[i + 1][1].t, p.merged + 1, "time")
            else:
                passages.append(Passage(cue.t, cues[i + 1][1].t, 1, "time"))
            continue
        mv = {
            n: _Move(
                pos[n], x1, depart, speeds[n], accs[n], move_time(x1 - pos[n], speeds[n], accs[n])
            )
            for n, x1 in cue.targets.items()
        }
        if caps.speed:
            sp = {n: m.v for n, m in mv.items()}
            setpoints.append(
                SetPoint(depart, dict(cue.targets), sp, acc_value, k, True, depart, span or None)
            )
        else:
            setpoints.extend(_ramp(k, cue, depart, mv, travel, caps, acc_value))
        late = land - cue.t
        status = "late" if late > 1e-6 else "on time"
        plans.append(CuePlan(k, cue.t, depart, land, late, status, travel, 1.0, None, escalated))
        pos.update(cue.targets)
        prev_t, prev_land = cue.t, land
    # chains of merges point at the cue that finally carried the targets
    for k in list(merged_into):
        m = merged_into[k]
        while m in merged_into:
            m = merged_into[m]
        merged_into[k] = m
    for k, into in merged_into.items():
        plans.append(CuePlan(k, perf.cues[k].t, math.nan, None, None, "merged", 0.0, 0.0, into))
    plans.sort(key=lambda p: p.cue)
    if caps.realize_position is not None:
        setpoints = [
            replace(sp, targets={n: caps.position_of(n, v) for n, v in sp.targets.items()})
            for sp in setpoints
        ]
    setpoints = _on_the_wire(setpoints, caps, latency, resume.wire_free)
    wire_free = resume.wire_free
    if setpoints:
        wire_free = setpoints[-1].send_t + caps.tx(list(setpoints[-1].targets))
    end = Resume(pos, max(prev_t, prev_land), wire_free, resume.sent_free)
    return CommandPlan(caps, setpoints, plans, passages, end)


def move_travel(
    robot,
    caps: Capabilities,
    pose: dict[str, float],
    targets: dict[str, float],
    speed: float | None = None,
    acceleration: float | None = None,
) -> float:
    """Seconds from a move's taking effect until the commanded trajectory is on ``targets``,
    from ``pose``, as :func:`plan_commands` times a cue's move on a controller that can do
    ``caps``: the slowest joint's rest-to-rest trapezoid at the speed the controller runs it
    (``speed`` within each joint's limit; on a synchronized controller every joint at the
    slowest one's time, rounded as the controller rounds it) and at ``acceleration`` (an ASC16
    value, or the joint's limit where the controller takes none). A live listener leaves by
    this, so its moves land where the servo model (:func:`melomotion.motion.follow`) says they
    do, acceleration included: by the speed limit alone a 10 degree move of an AL5A's base
    takes 54 ms, by its trapezoid at 1500 deg/s^2, 163 ms."""
    joints = {j.name: j for j in robot.joints}
    pos = {**robot.home, **pose}
    cue = Cue(0.0, dict(targets), acceleration, speed)
    speeds, accs, _span = _limits(cue, joints, caps, caps.acceleration_of(acceleration), pos)
    return _travel(cue, pos, speeds, accs)


def move_ramp(
    robot,
    caps: Capabilities,
    pose: dict[str, float],
    targets: dict[str, float],
    depart: float,
    speeds: dict[str, float] | None = None,
    wire_free: float = -math.inf,
    acceleration: float | None = None,
    velocity: dict[str, float] | None = None,
    first_only: bool = False,
) -> Ramp:
    """One move from ``pose`` to ``targets`` on a controller without speed commands (the ASC16,
    the RCB-1), as :func:`plan_commands` realises a cue's move there: a ramp of set-points
    along each joint's trapezoid, one frame a period, the last exactly on the targets (with
    each set-point's ``send_t``, none leaving before ``wire_free``, each timed by the bytes it
    most likely takes, as ``play``'s scheduler sends a frame by its real bytes: the first
    frame's with the acceleration's set-up where the controller was told another, as an ASC16
    then sends it, 2 bytes a joint). The first takes effect at ``depart``; each joint runs at
    its ``speeds`` entry (deg/s, within its limit; default: the limit) and accelerates at
    ``acceleration`` (an ASC16 value, where the controller takes one, sent with each frame) or
    its limit. A live listener sends its moves so, as ``play`` sends a show's: a single frame
    to the targets would be a step the servo runs at whatever speed it has, not the robot
    file's limit, and its landing would not be the one :func:`move_travel` gives.

    ``velocity``: each joint's signed speed (deg/s) at ``pose`` when the move takes effect,
    where it takes over one in flight (:meth:`Ramp.state` of that move's ramp at ``depart``):
    the joint goes on from it (:class:`_MoveOn`), braking first where it moves away or could
    not stop on its target, instead of starting from rest at the last frame sent (where the
    servos fell behind a line of live notes a little more at each). Returned: a
    :class:`Ramp`, the set-points and the profiles.

    ``first_only``: the ramp holds its first set-point alone until :meth:`Ramp.complete`, so a
    live note's first frame can leave before the rest is planned (on the KHR-1's 20 joints the
    whole ramp, about 27 frames, took 1.2-2 ms of a note-on's 5 ms to the wire); the set-points
    are the same either way."""
    joints = {j.name: j for j in robot.joints}
    pos = {**robot.home, **pose}
    acc_value = caps.acceleration_of(acceleration)
    mv: dict = {}
    for n, x1 in targets.items():
        j = joints[n]
        v = min((speeds or {}).get(n) or j.max_speed_dps, j.max_speed_dps)
        a = accel_dps2(j, acc_value)
        u0 = (velocity or {}).get(n, 0.0)
        if u0:
            mv[n] = _MoveOn(pos[n], x1, depart, u0, v, a)
        else:
            mv[n] = _Move(pos[n], x1, depart, v, a, move_time(x1 - pos[n], v, a))
    travel = max((m.T for m in mv.values()), default=0.0)
    sps = _ramp_points(-1, Cue(depart, dict(targets)), depart, mv, travel, caps, acc_value)
    if caps.realize_position is not None:  # the frames before were rounded by _ramp already
        sps = (
            replace(sp, targets={n: caps.position_of(n, v) for n, v in sp.targets.items()})
            if sp.final
            else sp
            for sp in sps
        )
    # the points come in time order: each is timed on the wire as it is planned
    timed = _wire_times(sps, caps, caps.latency, wire_free, expected=True)
    if first_only:
        return Ramp([next(timed)], mv, depart + travel, more=timed)
    return Ramp(timed, mv, depart + travel)


def _limits(cue: Cue, joints, caps: Capabilities, acc_value, pos) -> tuple[dict, dict, float]:
    """Each joint's peak speed and acceleration for a cue's move, as the controller will run them:
    the cue's speed within the joint's limit (rounded as the controller can express it), and on a
    controller whose moves start and finish together (``synchronized``: SSC-32 group moves) the
    speeds that make every joint take the slowest one's time."""
    speeds, accs = {}, {}
    for name in cue.targets:
        j = joints[name]
        v = min(cue.speed, j.max_speed_dps) if cue.speed else j.max_speed_dps
        speeds[name] = v
        accs[name] = accel_dps2(j, acc_value)
    span = 0.0
    if caps.speed and caps.synchronized:
        span = max((abs(x - pos[n]) / speeds[n] for n, x in cue.targets.items()), default=0.0)
        span = caps.group_time(span)
        if span > 0:
            for n, x in cue.targets.items():
                speeds[n] = max(abs(x - pos[n]) / span, 1e-6)
    elif caps.speed:
        speeds = {n: caps.speed_of(n, v) for n, v in speeds.items()}
    return speeds, accs, span


def _travel(cue: Cue, pos: dict, speeds: dict, accs: dict) -> float:
    """The slowest joint's rest-to-rest move time from ``pos`` to the cue's targets."""
    return max(
        (move_time(v - pos[n], speeds[n], accs[n]) for n, v in cue.targets.items()), default=0.0
    )


def _joined(a: Cue, b: Cue) -> Cue:
    """Cue ``a``'s targets joined into the later cue ``b`` (``b`` wins a shared joint)."""
    return Cue(
        b.t,
        {**a.targets, **b.targets},
        b.acceleration if b.acceleration is not None else a.acceleration,
        b.speed if b.speed is not None else a.speed,
        b.duration,
        b.cause,
    )


def _ramp(k, cue, depart, mv, travel, caps, acc) -> list[SetPoint]:
    """:func:`_ramp_points` as a list."""
    return list(_ramp_points(k, cue, depart, mv, travel, caps, acc))


def _ramp_points(k, cue, depart, mv, travel, caps, acc):
    """Intermediate set-points along each joint's trapezoid, one frame every period, the last
    exactly on the targets.

    A position servo runs toward its set-point only as fast as the distance left lets it stop
    there (the servo model's ``v = sqrt(2 a e)``), so a set-point on the profile itself would be
    trailed by ``v^2 / (2 a)``. Each frame therefore names the profile's position one period
    ahead (it holds for a period) plus that stopping distance (feed-forward): the servo then
    follows the profile itself and lands on its note. The lead is never more than the joint's
    stopping distance at its speed limit, and ends at zero on the target. Where the controller
    rounds positions, a frame's is rounded toward the target (never past it): less than a unit
    more lead, where the nearest unit often named where the joint already was
    (:meth:`melomotion.drivers.base.ServoController.realized_position_toward`).
    """
    moving = [n for n, m in mv.items() if m.T > 0]
    period = max(caps.frame_period, caps.tx(moving or list(mv)) / WIRE_SHARE)
    n = max(1, math.ceil(travel / period - 1e-9))
    for i in range(n):
        t = depart + i * period
        if i == n - 1:
            yield SetPoint(t, dict(cue.targets), None, acc, k, True, t)
            return
        ahead = t + LOOK_AHEAD * period
        tgt = {}
        for name, m in mv.items():
            if m.T > 0 and t < m.t0 + m.T:
                tgt[name] = caps.position_toward(name, m.lead(ahead), cue.targets[name])
        if tgt:
            yield SetPoint(t, tgt, None, acc, k, False, t)


def _on_the_wire(
    setpoints: list[SetPoint],
    caps: Capabilities,
    latency: float,
    wire_free: float = -math.inf,
    expected: bool = False,
) -> list[SetPoint]:
    """Give each set-point its send time; a set-point waits while the wire is still busy (from
    ``wire_free`` on, each frame's bound). It takes effect its transmit time and the latency
    after it leaves: by the bound (``tx``; a show's scheduler then sends each frame by its real
    bytes, :func:`melomotion.show.plan_show`), or, ``expected``, by the bytes it most likely
    takes (:meth:`Capabilities.tx_expected`: a live move's frames, sent at these times; a
    frame's acceleration is asked about only where it differs from the frame before's, as the
    controller is told it once)."""
    ordered = sorted(setpoints, key=lambda s: s.t)
    return list(_wire_times(ordered, caps, latency, wire_free, expected))


def _wire_times(setpoints, caps, latency, wire_free=-math.inf, expected=False):
    """:func:`_on_the_wire` on set-points already in time order, one at a time."""
    told = math.nan  # the acceleration the frame before told (nan: none yet)
    for sp in setpoints:
        tx = caps.tx(list(sp.targets))
        if expected:  # a change of acceleration costs its set-up once, in the first frame
            acc = sp.acceleration if sp.acceleration != told else None
            arrive, told = caps.tx_expected(sp.targets, acc), sp.acceleration
        else:
            arrive = tx
        send = max(sp.t - arrive - latency, wire_free)
        wire_free = send + tx
        yield replace(sp, t=send + arrive + latency, send_t=send)
