"""Lynxmotion SSC-32 / SSC-32U (ASCII protocol, reference/protocols.md).

A cue becomes one *group move*: ``#<ch>P<pw>`` for every joint, then one ``T<ms>`` so that all
start and finish together, ``\\r``. ``T`` is the time the slowest joint needs at its speed limit (or
the cue's duration when longer), so no joint exceeds its limit. On open the driver asks ``VER``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..robots.model import UNIT_RANGES
from .base import Command, DriverError, ServoController

PW_RANGE = tuple(int(v) for v in UNIT_RANGES["us"])
MAX_CHANNEL = 31  # channels 0..31
MAX_T_MS = 65535


def group_ms(seconds: float) -> int:
    """A group move's ``T``: whole milliseconds, rounded up (never faster), 1..65535."""
    return min(MAX_T_MS, max(1, math.ceil(round(seconds * 1000, 3))))


class SSC32Driver(ServoController):
    name = "ssc32"
    controller = "ssc32"
    default_baud = 9600
    speed_control = True  # through the group move time T
    ENCODER_STATE = ("_prev",)
    description = "Lynxmotion SSC-32/32U: ASCII group moves #chPpw...T<ms>"

    def __init__(self, *args, probe: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        self.probe = probe
        self.version = None
        self._prev: dict[str, float] = {}

    def on_open(self) -> None:
        if not self.probe:
            return
        self.write(b"VER\r")
        data = b""
        for _ in range(64):
            ch = self._serial.read(1)
            if not ch or ch == b"\r":
                break
            data += ch
        text = data.decode("ascii", "replace")
        if not text.startswith("SSC32"):
            raise DriverError(
                f"{self.port_name or 'the controller'} did not answer VER like an "
                f"SSC-32 (got {data[:20]!r})"
            )
        self.version = text
        self.log.append(f"controller {text}")

    def capabilities(self):
        from dataclasses import replace

        return replace(
            super().capabilities(),
            synchronized=True,
            realize_group_time=lambda s: group_ms(s) / 1000,
        )

    def frame_bytes(self, joints) -> int:
        n = len([j for j in joints if j in self.driven])
        return 8 * n + 7  # "#31P2500" per joint, "T65535\r"

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """``#<channel>P<pulse width>`` per joint, as :meth:`encode` writes it, and a group time
        of three digits (``T100`` to ``T999``: most moves) and the carriage return."""
        n = 0
        for name, deg in targets.items():
            if name in self.driven:
                n += len(f"#{self.channel(name).channel}P{self._pulse_width(name, deg)}")
        return n + 5 if n else 0

    def _pulse_width(self, name: str, deg: float) -> int:
        """The pulse width (us) a frame names for joint ``name`` at ``deg``."""
        return min(max(int(self.wire_units(name, deg)), PW_RANGE[0]), PW_RANGE[1])

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = []
        for cmd in commands:
            parts = []
            t_needed = 0.0
            for name, deg in cmd.targets.items():
                cal = self.channel(name)
                parts.append(f"#{cal.channel}P{self._pulse_width(name, deg)}")
                prev = self._prev.get(name, self.robot.joint(name).home)
                limit = self.robot.joint(name).max_speed_dps
                # a planned group time (the command's duration) holds, never faster than a limit
                speed = limit if cmd.duration else (cmd.speed or {}).get(name) or limit
                t_needed = max(t_needed, abs(deg - prev) / speed)
                self._prev[name] = deg
            if cmd.duration:
                t_needed = max(t_needed, cmd.duration)
            ms = group_ms(t_needed)
            out.append("".join(parts) + f"T{ms}\r")
        return "".join(out).encode("ascii")
