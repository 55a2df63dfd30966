"""Planning a show: the commanded trajectory, encoded for one controller, with send times.

The set-points come from :func:`melomotion.motion.plan_commands` - the same commanded trajectory
that ``simulate``, ``evaluate`` and ``render`` show - on the driver's own capabilities (speed
commands or ramps, its wire's cost). Each set-point's bytes leave ``transmit + latency`` before
the moment it must take effect, where the transmit time is ``bytes * 10 / baud`` (8N1). Each
cue's move departs ``travel`` before its note (``show: {lead: land}``; ``lead: start`` leaves on
the note), so the pose lands on it; a move that cannot is reported late or cut per cue
(:class:`~melomotion.motion.commanded.CuePlan`), never silently shortened.

The wire carries one frame at a time. Where cues come faster than their frames can be sent (a
dense passage at a low baud rate), the **bandwidth check** merges the earlier cue into the later
one - its joints' targets join the later cue's, which wins where both move the same joint - and
reports every thinned passage, instead of falling behind silently.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

from ..drivers.base import Command, ServoController
from ..motion.commanded import CommandPlan, CuePlan, Passage, Resume, plan_commands
from ..performance import Performance


@dataclass(frozen=True, slots=True)
class Dispatch:
    cue: int  # index of the performance cue this frame serves
    t: float  # when the frame takes effect (the cue's departure, or a ramp step)
    send_t: float  # when the bytes leave
    data: bytes
    tx: float  # transmit time
    travel: float  # the cue's move time
    positions: dict[str, float]  # commanded pose after this dispatch (for homing after an abort)
    final: bool = True  # carries the cue's own targets (a ramp's last frame, or the only one)
    cue_t: float = 0.0  # the cue's note

    @property
    def lead(self) -> float:
        return self.cue_t - self.send_t


@dataclass(slots=True)
class Plan:
    dispatches: list[Dispatch]
    passages: list[Passage] = field(default_factory=list)
    baud: int = 0
    driver: str = ""
    cues_in: int = 0
    encoder: ServoController | None = None  # the driver whose encoder state matches the bytes
    commands: CommandPlan | None = None  # the commanded trajectory the bytes encode
    end: Resume | None = None  # where a plan of the cues after these takes up (``resume``)

    @property
    def preroll(self) -> float:
        """Seconds before the music that the first command must leave (>= 0)."""
        return max(0.0, -min((d.send_t for d in self.dispatches), default=0.0))

    @property
    def bytes(self) -> int:
        return sum(len(d.data) for d in self.dispatches)

    @property
    def cue_plans(self) -> list[CuePlan]:
        return self.commands.cues if self.commands is not None else []

    def utilisation(self) -> float:
        """Share of the wire's time the show uses."""
        if not self.dispatches:
            return 0.0
        span = max(self.dispatches[-1].t, 1e-9) + self.preroll
        return sum(d.tx for d in self.dispatches) / span


def plan_show(
    perf: Performance,
    make_driver: Callable[[], ServoController],
    *,
    final: ServoController | None = None,
    lead_mode: str | None = None,
    latency: float | None = None,
    resume: Resume | None = None,
    states: list | None = None,
) -> Plan:
    """Plan ``perf`` for a driver: its commanded trajectory, encoded by ``final`` (the driver
    that will play the show, built with ``make_driver()`` when not given), whose gate then knows
    every commanded pose. ``resume``: take up from a plan before (``plan_commands``'); the gate
    must then be the one that encoded that plan, so each frame is checked as the whole plan's
    would be. ``states``: where given, each frame's encoder state after it
    (:meth:`~melomotion.drivers.base.ServoController.encoder_state`) is appended to it, so a
    show planned ahead of what it sent can take its encoder back to the last frame sent."""
    final = final or make_driver()
    caps = final.capabilities()
    if latency is not None:
        caps = replace(caps, latency=latency)
    cplan = plan_commands(perf, caps, lead=lead_mode or "robot", latency=latency, resume=resume)
    travel = {c.cue: c.travel for c in cplan.cues}
    dispatches = []
    wire_free = resume.sent_free if resume is not None else -float("inf")
    for sp in cplan.setpoints:
        data = final.prepare(
            Command(sp.t, dict(sp.targets), sp.speed, sp.acceleration, sp.duration)
        )
        if not data:
            continue
        tx = final.transmit_time(len(data))
        # the frame takes effect at its moment: it leaves its real transmit time (the plan's
        # estimate is an upper bound) and the latency before, never before the wire is free
        send = max(sp.t - tx - caps.latency, wire_free)
        dispatches.append(
            Dispatch(
                sp.cue,
                sp.t,
                send,
                data,
                tx,
                travel.get(sp.cue, 0.0),
                dict(final.gate.position),
                sp.final,
                perf.cues[sp.cue].t,
            )
        )
        wire_free = send + tx
        if states is not None:
            states.append(final.encoder_state())
    n_in = sum(1 for c in perf.cues if c.targets)
    end = replace(cplan.end, sent_free=wire_free) if cplan.end is not None else None
    return Plan(dispatches, cplan.passages, final.baud, final.name, n_in, final, cplan, end)
