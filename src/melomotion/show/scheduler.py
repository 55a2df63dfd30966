"""Planning a show: when each command leaves, so that the pose lands on its note.

Each cue is dispatched at ``t - lead``, ``lead = transmit time + travel time + latency``: the bytes
take ``bytes * 10 / baud`` on the wire (8N1) and the slowest joint of the cue needs
``|target - previous target| / speed`` to get there at the speed the safety gate allows, capped
at the time since the previous cue (a pose that cannot be reached in time turns on its note rather
than cut the previous one short)
(the robot file's ``show: {lead: start}`` drops the travel term: motion starts on the note;
``show: {latency_ms: N}`` adds a controller's processing delay).

The wire carries one command at a time, so a dispatch must wait for the previous one to finish.
Where that cannot be done on time (the commands of a dense passage take longer to send than the
music allows at this baud rate, or a long move must leave before the previous cue's moment), the
**bandwidth check** merges the earlier cue into the later one - its joints' targets join the later
cue's, which wins where both move the same joint - and reports every thinned passage, instead of
falling behind silently. After thinning, every dispatch happens exactly at ``t - lead``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..choreography.performance import Performance
from ..drivers.base import Command, ServoController


@dataclass(frozen=True, slots=True)
class Dispatch:
    cue: int  # index of the (merged) cue in the performance
    t: float  # the cue's time
    send_t: float  # when the bytes leave
    data: bytes
    tx: float  # transmit time
    travel: float
    positions: dict[str, float]  # commanded pose after this dispatch (for homing after an abort)

    @property
    def lead(self) -> float:
        return self.t - self.send_t


@dataclass(frozen=True, slots=True)
class Passage:
    start: float
    end: float
    merged: int
    reason: str  # "bandwidth" | "travel"


@dataclass(slots=True)
class Plan:
    dispatches: list[Dispatch]
    passages: list[Passage] = field(default_factory=list)
    baud: int = 0
    driver: str = ""
    cues_in: int = 0
    encoder: ServoController | None = None  # the driver whose encoder state matches the bytes

    @property
    def preroll(self) -> float:
        """Seconds before the music that the first command must leave (>= 0)."""
        return max(0.0, -min((d.send_t for d in self.dispatches), default=0.0))

    @property
    def bytes(self) -> int:
        return sum(len(d.data) for d in self.dispatches)

    def utilisation(self) -> float:
        """Share of the wire's time the show uses."""
        if not self.dispatches:
            return 0.0
        span = max(self.dispatches[-1].t, 1e-9) + self.preroll
        return sum(d.tx for d in self.dispatches) / span


def _commands(perf: Performance) -> list[Command]:
    out = []
    for c in perf.cues:
        if not c.targets:
            continue
        speed = None if c.speed is None else {j: c.speed for j in c.targets}
        out.append(Command(c.t, dict(c.targets), speed, c.acceleration, c.duration))
    return out


def _encode_all(cmds: list[Command], driver: ServoController, lead_mode: str, latency: float):
    rows = []
    for cmd in cmds:
        before = dict(driver.gate.position)
        data = driver.prepare(cmd)
        after = dict(driver.gate.position)
        travel = 0.0
        if lead_mode == "land":
            for name in cmd.targets:
                if name in after:
                    speed = driver.gate.robot.joint(name).max_speed_dps
                    if cmd.speed and cmd.speed.get(name):
                        speed = min(speed, cmd.speed[name])
                    travel = max(travel, abs(after[name] - before[name]) / speed)
        tx = driver.transmit_time(len(data))
        if rows:  # never leave so early that the previous cue loses its moment
            travel = min(travel, max(cmd.t - rows[-1][0].t, 0.0))
        rows.append((cmd, data, tx, travel, tx + travel + latency, after))
    return rows


def _merge(a: Command, b: Command) -> Command:
    speed = None if a.speed is None and b.speed is None else {**(a.speed or {}), **(b.speed or {})}
    acc = b.acceleration if b.acceleration is not None else a.acceleration
    return Command(b.t, {**a.targets, **b.targets}, speed, acc, b.duration)


def plan_show(
    perf: Performance,
    make_driver: Callable[[], ServoController],
    *,
    final: ServoController | None = None,
    lead_mode: str | None = None,
    latency: float | None = None,
    max_rounds: int = 100,
) -> Plan:
    """Plan ``perf`` for a driver.

    ``make_driver()`` builds a fresh (unopened) driver for each thinning round, so every encoding
    starts from the same state; the final encoding is done by ``final`` (the driver that will play
    the show), whose gate then knows every commanded pose.
    """
    settings = perf.robot.show
    lead_mode = lead_mode or settings.lead
    latency = settings.latency_ms / 1000 if latency is None else latency
    cmds = _commands(perf)
    n_in = len(cmds)
    passages: list[Passage] = []
    for _ in range(max_rounds):
        rows = _encode_all(cmds, make_driver(), lead_mode, latency)
        out: list[Command] = []
        prev = None  # (send time, tx) of the last kept command
        changed = False
        for cmd, _data, tx, _travel, lead, _after in rows:
            s_k = cmd.t - lead
            if prev is not None and s_k < prev[0] + prev[1] - 1e-12:
                a = out.pop()
                wire_only = cmd.t - tx - latency < prev[0] + prev[1]
                reason = "bandwidth" if wire_only else "travel"
                out.append(_merge(a, cmd))
                changed = True
                if passages and passages[-1].reason == reason and a.t - passages[-1].end < 1.0:
                    p = passages[-1]
                    passages[-1] = Passage(p.start, cmd.t, p.merged + 1, reason)
                else:
                    passages.append(Passage(a.t, cmd.t, 1, reason))
                prev = None  # the merged command is re-timed and re-checked next round
                continue
            out.append(cmd)
            prev = (s_k, tx)
        cmds = out
        if not changed:
            break
    final = final or make_driver()
    rows = _encode_all(cmds, final, lead_mode, latency)
    dispatches = []
    wire_free = -float("inf")
    for i, (cmd, data, tx, travel, lead, after) in enumerate(rows):
        send = max(cmd.t - lead, wire_free)  # only if thinning ran out of rounds: late, not lost
        dispatches.append(Dispatch(i, cmd.t, send, data, tx, travel, after))
        wire_free = send + tx
    return Plan(dispatches, passages, final.baud, final.name, n_in, final)
