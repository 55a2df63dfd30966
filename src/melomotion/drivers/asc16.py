"""Medonis Engineering ASC16, the controller the thesis used (thesis 5.4.1, 5.5).

No public manual could be found; the codes are those the thesis author's own public code (2010,
Python 2) sent to a real ASC16 at 9600 baud, 8N1 (reference/protocols.md). Positions are counts
0..4000; the thesis calibrated 1400 counts ~ 60 degrees.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..robots.model import UNIT_RANGES
from .base import Command, ServoController

# Command table (provenance: the thesis author's code; see the module docstring)
ASC16 = {
    "move_absolute": 0,  # [ch, hi, lo], ch = 1..16, position hi*256+lo, 0..4000
    "move_relative": 40,  # [40+ch, hi, lo], signed 16-bit offset (not used)
    "set_acceleration": 80,  # [80+ch, value], 1..255 (the thesis used 1..50)
    "delay": 111,  # [111, n], n * 10 ms (not used: timing is done in software, thesis 5.5)
    "wait": 180,  # [180+ch], wait until the servo reaches its target (not used)
}
MAX_POSITION = int(UNIT_RANGES["asc16"][1])
CHANNELS = range(1, 17)  # the board's 16 servo channels


def code_channel(code: int) -> tuple[str, int] | None:
    """Which command a first byte is and its channel (``("move_absolute", 3)`` for 3), or
    ``None`` for a byte that is no per-channel command (the emulator's decoding)."""
    for name in ("move_absolute", "move_relative", "set_acceleration", "wait"):
        ch = code - ASC16[name]
        if ch in CHANNELS:
            return name, ch
    return None


class ASC16Driver(ServoController):
    name = "asc16"
    controller = "asc16"
    default_baud = 9600
    speed_control = False  # the speed is the servo's own: moves are sent as ramps
    ENCODER_STATE = ("_acc",)
    acceleration_control = True  # set per channel
    description = "Medonis ASC16 (the thesis board): binary move-absolute + set-acceleration"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._acc: dict[int, int] = {}

    def realized_acceleration(self, value: float) -> float:
        return float(int(round(min(max(value, 1), 255))))

    def frame_bytes(self, joints) -> int:
        n = len([j for j in joints if j in self.driven])
        return 5 * n  # move (3) and, where it changes, acceleration (2)

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """The move (3 bytes a joint), and the acceleration's 2 where the channel was told
        another (the encoder's own rule, :meth:`_acceleration_change`)."""
        return sum(
            3
            + 2 * (self._acceleration_change(self.channel(name).channel, acceleration) is not None)
            for name in targets
            if name in self.driven
        )

    def _acceleration_change(self, ch: int, acceleration: float | None) -> int | None:
        """The acceleration (1..255) a command must tell channel ``ch`` before its move, or
        ``None`` where the command names none or the channel has it already. One rule for
        :meth:`encode` and :meth:`expected_frame_bytes`."""
        if acceleration is None:
            return None
        acc = int(round(min(max(acceleration, 1), 255)))
        return None if self._acc.get(ch) == acc else acc

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = bytearray()
        for cmd in commands:
            for name, deg in cmd.targets.items():
                ch = self.channel(name).channel
                acc = self._acceleration_change(ch, cmd.acceleration)
                if acc is not None:
                    out += bytes([ASC16["set_acceleration"] + ch, acc])
                    self._acc[ch] = acc
                pos = int(self.wire_units(name, deg))
                pos = min(max(pos, 0), MAX_POSITION)
                out += bytes([ASC16["move_absolute"] + ch, pos >> 8, pos & 0xFF])
        return bytes(out)
