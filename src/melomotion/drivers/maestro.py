"""Pololu Maestro, compact and Pololu protocols, optional CRC-7 (reference/protocols.md; Pololu
Maestro Servo Controller User's Guide, "Serial Servo Commands").

Targets are quarter-microseconds sent as two 7-bit bytes. On open the driver sets each channel's
speed (units of 0.25 us per 10 ms) and acceleration (0.25 us per 10 ms per 80 ms) from the joint's
limits, and asks for errors (``0xA1``) to check a Maestro answers.
"""

from __future__ import annotations

from collections.abc import Sequence

from .base import Command, DriverError, ServoController

MAESTRO = {
    "set_target": 0x84,  # ch, lo, hi (quarter-us)
    "set_speed": 0x87,  # ch, lo, hi (0.25 us / 10 ms; 0 = unlimited)
    "set_acceleration": 0x89,  # ch, lo, hi (0..255)
    "set_multiple_targets": 0x9F,  # n, first ch, lo, hi, ... (Mini Maestro 12/18/24)
    "get_position": 0x90,
    "get_moving_state": 0x93,
    "get_errors": 0xA1,
    "go_home": 0xA2,
}
POLOLU_START = 0xAA
DEFAULT_DEVICE = 12
CRC7_POLY = 0x91


def crc7(data: bytes) -> int:
    """Pololu CRC-7 (polynomial 0x91, LSB first) over a whole packet."""
    crc = 0
    for b in data:
        crc ^= b
        for _ in range(8):
            if crc & 1:
                crc ^= CRC7_POLY
            crc >>= 1
    return crc


def seven_bit(value: int) -> bytes:
    value = int(value)
    if not 0 <= value < 1 << 14:
        raise ValueError(f"Maestro value {value} does not fit 14 bits")
    return bytes([value & 0x7F, (value >> 7) & 0x7F])


class MaestroDriver(ServoController):
    name = "maestro"
    controller = "maestro"
    default_baud = 115200
    speed_control = True
    ENCODER_STATE = ("_speed",)
    position_step = 0.25  # quarter-microseconds
    description = "Pololu Maestro: compact or Pololu protocol, optional CRC-7, speed + acceleration"

    def __init__(
        self,
        *args,
        protocol: str = "compact",
        device: int = DEFAULT_DEVICE,
        crc: bool = False,
        probe: bool = True,
        **kwargs,
    ):
        super().__init__(*args, **kwargs)
        if protocol not in ("compact", "pololu"):
            raise DriverError(f"Maestro protocol must be compact or pololu, got {protocol!r}")
        self.protocol = protocol
        self.device = device
        self.crc = crc
        self.probe = probe
        self._speed: dict[int, int] = {}

    def packet(self, cmd: int, data: bytes = b"") -> bytes:
        if self.protocol == "pololu":
            pkt = bytes([POLOLU_START, self.device, cmd & 0x7F]) + data
        else:
            pkt = bytes([cmd]) + data
        return pkt + bytes([crc7(pkt)]) if self.crc else pkt

    def frame_bytes(self, joints) -> int:
        n = len([j for j in joints if j in self.driven])
        pkt = (6 if self.protocol == "pololu" else 4) + (1 if self.crc else 0)
        return 2 * pkt * n  # set target and, where it changes, set speed

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """Set target, and set speed only where the channel was told another speed (the
        encoder's own rule, :meth:`_speed_change`): a listener's moves on the beat, at the
        limits, are half the bound. (Counted, not encoded: a live ramp asks once a frame, and
        :meth:`encoded_frame_bytes` takes three times as long.)"""
        pkt = (6 if self.protocol == "pololu" else 4) + (1 if self.crc else 0)
        return sum(
            pkt * (2 if self._speed_change(name, speeds) is not None else 1)
            for name in targets
            if name in self.driven
        )

    def _speed_change(self, name: str, speeds) -> int | None:
        """The speed (Maestro units) a command must tell joint ``name``'s channel before its
        target, or ``None`` where the channel runs that speed already; ``speeds`` maps joints
        to deg/s (default: the joint's limit). One rule for :meth:`encode` and
        :meth:`expected_frame_bytes`."""
        sp = self.speed_units(
            name, (speeds or {}).get(name) or self.robot.joint(name).max_speed_dps
        )
        return None if self._speed.get(self.channel(name).channel) == sp else sp

    def realized_speed(self, name: str, dps: float) -> float:
        return self.speed_units(name, dps) * 100 / 4 / abs(self.channel(name).per_degree)

    def speed_units(self, name: str, dps: float) -> int:
        us_per_s = dps * abs(self.channel(name).per_degree)
        return max(1, min(16383, int(us_per_s * 4 / 100)))  # round down: never faster

    def accel_units(self, name: str, dps2: float) -> int:
        us_per_s2 = dps2 * abs(self.channel(name).per_degree)
        return max(1, min(255, int(us_per_s2 * 4 * 0.01 * 0.08)))

    def on_open(self) -> None:
        setup = bytearray()
        for j in self.joints:
            ch = self.channel(j.name).channel
            setup += self.packet(
                MAESTRO["set_speed"],
                bytes([ch]) + seven_bit(self.speed_units(j.name, j.max_speed_dps)),
            )
            setup += self.packet(
                MAESTRO["set_acceleration"],
                bytes([ch]) + seven_bit(self.accel_units(j.name, j.max_accel_dps2)),
            )
            self._speed[ch] = self.speed_units(j.name, j.max_speed_dps)
        self.write(bytes(setup))
        if self.probe:
            self.write(self.packet(MAESTRO["get_errors"]))
            reply = self.read_exact(2, "get errors (0xA1)")
            errors = reply[0] | (reply[1] << 8)
            if errors & 0xFE00:  # bits 9+ are not Maestro error bits: not a Maestro
                raise DriverError(
                    f"{self.port_name or 'the controller'} answered garbage to "
                    f"get errors: {reply.hex(' ')}"
                )
            if errors:
                self.log.append(f"Maestro reported errors 0x{errors:04X} (cleared by reading)")

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = bytearray()
        for cmd in commands:
            for name, deg in cmd.targets.items():
                cal = self.channel(name)
                sp = self._speed_change(name, cmd.speed)
                if sp is not None:
                    out += self.packet(MAESTRO["set_speed"], bytes([cal.channel]) + seven_bit(sp))
                    self._speed[cal.channel] = sp
                q = int(round(self.wire_units(name, deg) * 4))
                out += self.packet(MAESTRO["set_target"], bytes([cal.channel]) + seven_bit(q))
        return bytes(out)
