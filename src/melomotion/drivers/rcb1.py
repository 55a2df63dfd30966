"""Kondo RCB-1, the KHR-1's own board (thesis 5.4.2, Fig. 5.26; reference/protocols.md).

One frame sets all twelve channels of one board: ``FD ID SPD CH1..CH12 SUM`` (16 bytes), checksum =
sum of the preceding bytes & 0x7F, positions 0..180 degrees; the board answers ``ID 06``. One speed
(``SPD`` 0 fastest .. 7 slowest) holds for the whole frame; what a SPD step means is not confirmed,
so the driver sends SPD 0 and moves arrive as ramps of frames within the joints' speed limits
(:mod:`melomotion.motion.commanded`). The KHR-1 has two boards (ID 0 upper
body, ID 1 legs); a cue sends a frame to each board whose joints it moves, with the other channels
at their last positions.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..robots.model import UNIT_RANGES
from .base import Command, DriverError, ServoController

RCB1 = {"set_positions": 0xFD, "get_positions": 0xFC, "ack": 0x06}
CHANNELS = 12
MAX_POSITION = int(UNIT_RANGES["rcb1_deg"][1])


def checksum(data: bytes) -> int:
    return sum(data) & 0x7F


class RCB1Driver(ServoController):
    name = "rcb1"
    controller = "rcb1"
    default_baud = 115200
    speed_control = False  # SPD's meaning is unconfirmed: moves are ramps of frames at SPD 0
    ENCODER_STATE = ("_frame",)
    description = "Kondo RCB-1: 12-channel frames FD ID SPD CH1..12 SUM, reply ID 06"

    def __init__(self, *args, ack: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        self.ack = ack
        self._frame: dict[int, list[int]] = {}
        for j in self.joints:
            cal = self.channel(j.name)
            if not 1 <= cal.channel <= CHANNELS:
                raise DriverError(f"joint {j.name}: RCB-1 channel {cal.channel} is not 1..12")
            frame = self._frame.setdefault(cal.board, [90] * CHANNELS)
            frame[cal.channel - 1] = int(round(cal.to_units(j.home)))
        self._pending_acks = 0

    def frame_bytes(self, joints) -> int:
        boards = {self.channel(j).board for j in joints if j in self.driven}
        return 18 * len(boards)  # a 16-byte frame per board and its 2-byte acknowledgement

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        # the frames take effect once their 16 bytes are in: the acknowledgement comes after
        return 16 * len({self.channel(j).board for j in targets if j in self.driven})

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = bytearray()
        for cmd in commands:
            boards: dict[int, float] = {}
            for name, deg in cmd.targets.items():
                cal = self.channel(name)
                pos = min(max(int(self.wire_units(name, deg)), 0), MAX_POSITION)
                self._frame[cal.board][cal.channel - 1] = pos
                boards[cal.board] = 0  # SPD 0: the servo's own speed; the ramp paces the move
            for board, spd in sorted(boards.items()):
                frame = bytes([RCB1["set_positions"], board, spd, *self._frame[board]])
                out += frame + bytes([checksum(frame)])
        return bytes(out)

    def write(self, data: bytes, at: float | None = None) -> float:
        self._pending_acks = len(data) // 16 if self.ack else 0
        return super().write(data, at)

    def check_reply(self) -> None:
        for _ in range(self._pending_acks):
            reply = self.read_exact(2, "a position frame")
            if reply[1] != RCB1["ack"]:
                raise DriverError(
                    f"{self.port_name or 'the RCB-1'} answered garbage to a position "
                    f"frame: {reply.hex(' ')} (expected 'ID 06')"
                )
        self._pending_acks = 0
