"""A virtual controller: no port, servos simulated with their speed limits, every command logged.

Units are degrees. Use it to rehearse a show (``melomotion play perf.json --driver sim``) and in
tests; ``trace`` holds ``(t, joint, target, speed, acceleration)`` for every command and
:meth:`position` the simulated servo angle at any time (rate-limited by ``max_speed_dps``).

The angle now, after the last command, is kept as the commands are encoded, so that
:meth:`position` at the present costs the same after an hour of live drive as after a second
(the studio asks it for every joint at each status); an earlier time, or commands that came
out of time order, are walked through the trace.

The trace keeps the last ``TRACE_KEEP`` commands' entries (100,000; a live drive's sliders
send 200 a second on four joints, so about eight minutes of it, and any show's plan): once it
holds twice that, its oldest half is folded into each joint's state after them, from which a
walk starts. An hour's live drive held 720,000 entries, about 90 MB, before December 2026
(``benchmarks/sim_position.py``). A time before the kept entries is answered with the angle
they start from.
"""

from __future__ import annotations

from collections.abc import Sequence

from .base import Command, ServoController


class _NullPort:
    def write(self, data: bytes) -> int:
        return len(data)

    def read(self, n: int) -> bytes:
        return b""

    def close(self) -> None:
        pass


class SimDriver(ServoController):
    name = "sim"
    controller = "sim"
    default_baud = 1_000_000
    speed_control = True
    acceleration_control = True
    description = "virtual controller: simulates the servos with their speed limits, logs commands"
    TRACE_KEEP = 100_000  # the trace's entries kept at least (module docstring)

    def __init__(self, robot, port=None, **kwargs):
        kwargs.setdefault("serial", _NullPort())
        super().__init__(robot, port, **kwargs)
        self.trace: list[tuple[float, str, float, float, float | None]] = []
        self._now: dict[str, tuple[float, float, float, float]] = {}  # (pos, target, speed, at)
        self._last_t = float("-inf")  # the latest command's time
        self._ordered = True  # every command so far came in time order
        self._base: dict[str, tuple[float, float, float, float]] = {}  # after the folded entries
        self.folded = 0  # the trace's entries folded into _base

    def encoder_state(self) -> dict:
        """Where the simulation is (its trace's length and each joint's state after it): what it
        simulates are the commands encoded, so commands encoded ahead of sending them are
        taken back out by :meth:`restore_encoder`."""
        return {
            "entries": len(self.trace) + self.folded,
            "now": dict(self._now),
            "last_t": self._last_t,
            "ordered": self._ordered,
        }

    def restore_encoder(self, state: dict) -> None:
        """The simulation back as :meth:`encoder_state` found it: the trace's later entries
        dropped (entries folded since stay folded: they are older than the kept ones)."""
        del self.trace[max(state["entries"] - self.folded, 0) :]
        self._now, self._last_t = dict(state["now"]), state["last_t"]
        self._ordered = state["ordered"]

    def capabilities(self):
        """The ideal controller: speed and acceleration, no wire cost; ``simulate``'s default."""
        from ..motion.commanded import IDEAL

        return IDEAL

    def driven_joints(self):
        return list(self.robot.joints)  # every joint is simulated

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = []
        for cmd in commands:
            for name, deg in cmd.targets.items():
                sp = (cmd.speed or {}).get(name) or self.robot.joint(name).max_speed_dps
                self.trace.append((cmd.t, name, deg, sp, cmd.acceleration))
                self._follow(cmd.t, name, deg, sp)
                out.append(f"{name}={deg:.3f}@{sp:.0f}")
        if len(self.trace) >= 2 * self.TRACE_KEEP:
            self._fold(len(self.trace) - self.TRACE_KEEP)
        return (" ".join(out) + "\n").encode() if out else b""

    def _start(self, name: str) -> tuple[float, float, float, float]:
        """A joint's (angle, target, speed, time) before the trace's kept entries."""
        j = self.robot.joint(name)
        return self._base.get(name, (j.home, j.home, j.max_speed_dps, 0.0))

    def _fold(self, n: int) -> None:
        """The trace's oldest ``n`` entries folded into each joint's state after them."""
        for tc, name, tg, sp, _acc in self.trace[:n]:
            pos, target, speed, last = self._start(name)
            self._base[name] = (_toward(pos, target, speed, tc - last), tg, sp, tc)
        del self.trace[:n]
        self.folded += n

    def _follow(self, tc: float, name: str, deg: float, sp: float) -> None:
        """The joint's state after the trace's newest entry, as :meth:`_walk` would find it."""
        if tc < self._last_t:
            self._ordered = False  # out of order: position walks the trace from now on
        self._last_t = max(self._last_t, tc)
        if not self._ordered:
            return
        pos, target, speed, last = self._now.get(name) or self._start(name)
        self._now[name] = (_toward(pos, target, speed, tc - last), deg, sp, tc)

    def position(self, name: str, t: float) -> float:
        """The simulated angle of ``name`` at ``t``: each move runs at its commanded speed."""
        if self._ordered and t >= self._last_t:
            pos, target, speed, last = self._now.get(name) or self._start(name)
            return _toward(pos, target, speed, t - last)
        return self._walk(name, t)

    def _walk(self, name: str, t: float) -> float:
        """:meth:`position` from the trace kept (and the state its entries start from)."""
        pos, target, speed, last = self._start(name)
        for tc, n, tg, sp, _acc in self.trace:
            if n != name:
                continue
            if tc > t:
                break
            pos = _toward(pos, target, speed, tc - last)
            target, speed, last = tg, sp, tc
        return _toward(pos, target, speed, t - last)


def _toward(pos: float, target: float, speed: float, dt: float) -> float:
    step = speed * max(dt, 0.0)
    return target if abs(target - pos) <= step else pos + step * (1 if target > pos else -1)
