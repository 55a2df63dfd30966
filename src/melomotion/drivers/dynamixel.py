"""ROBOTIS Dynamixel Protocol 2.0, X series (reference/protocols.md; ROBOTIS e-Manual,
"Protocol 2.0").

Packets ``FF FF FD 00 ID LEN_L LEN_H INST PARAMS CRC_L CRC_H``: LEN = parameters + 3, CRC-16
(polynomial 0x8005, MSB first, init 0) over everything before it, byte stuffing (``FF FF FD`` in
the body gets an extra ``FD``) applied before LEN and CRC. On open: ping each servo, torque on,
profile velocity and acceleration from the joint limits. A cue is one *sync write* of goal positions
(address 116, 4 bytes) to every servo it moves.
"""

from __future__ import annotations

from collections.abc import Sequence

from .base import Command, DriverError, ServoController

INST = {
    "ping": 0x01,
    "read": 0x02,
    "write": 0x03,
    "status": 0x55,
    "sync_read": 0x82,
    "sync_write": 0x83,
}
ADDR = {
    "torque_enable": (64, 1),
    "profile_acceleration": (108, 4),
    "profile_velocity": (112, 4),
    "goal_position": (116, 4),
    "moving": (122, 1),
    "present_position": (132, 4),
}
BROADCAST = 0xFE
HEADER = bytes([0xFF, 0xFF, 0xFD, 0x00])
VELOCITY_UNIT_RPM = 0.229
ACCEL_UNIT_RPM2 = 214.577


def crc16(data: bytes) -> int:
    """CRC-16/BUYPASS as Dynamixel uses it: polynomial 0x8005, MSB first, initial value 0."""
    crc = 0
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert 0xFD after every FF FF FD in the instruction and parameters."""
    out = bytearray()
    for b in body:
        out.append(b)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if (
            len(out) >= 3
            and out[-3:] == b"\xff\xff\xfd"
            and i + 1 < len(body)
            and body[i + 1] == 0xFD
        ):
            i += 1  # drop the stuffed byte
        i += 1
    return bytes(out)


def packet(dxl_id: int, inst: int, params: bytes = b"") -> bytes:
    body = stuff(bytes([inst]) + params)
    length = len(body) + 2  # + CRC
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def le(value: int, size: int) -> bytes:
    return int(value).to_bytes(size, "little", signed=value < 0)


def sync_write(address: int, size: int, values: dict[int, int]) -> bytes:
    params = le(address, 2) + le(size, 2)
    for dxl_id, v in values.items():
        params += bytes([dxl_id]) + le(v, size)
    return packet(BROADCAST, INST["sync_write"], params)


class DynamixelDriver(ServoController):
    name = "dynamixel"
    controller = "dynamixel"
    default_baud = 57600
    speed_control = True
    ENCODER_STATE = ("_velocity",)
    description = "ROBOTIS Dynamixel Protocol 2.0 (X series): sync write, CRC-16, byte stuffing"

    def __init__(self, *args, probe: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        self.probe = probe
        self._velocity: dict[int, int] = {}

    def ids(self) -> dict[str, int]:
        return {j.name: self.channel(j.name).channel for j in self.joints}

    def frame_bytes(self, joints) -> int:
        n = len([j for j in joints if j in self.driven])
        return 2 * (14 + 5 * n) + 4  # goal and velocity sync writes, room for byte stuffing

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """The sync write of goal positions, and of profile velocities only where a servo was
        told another (:meth:`encoded_frame_bytes`, byte stuffing included): a listener's moves
        at the limits are the goals alone, under half the bound (4 servos: 34 bytes, budgeted
        72; 5.9 ms of 12.5 at the default 57600 baud)."""
        return self.encoded_frame_bytes(targets, acceleration, speeds)

    def realized_speed(self, name: str, dps: float) -> float:
        return self.velocity_units(dps) * VELOCITY_UNIT_RPM * 6

    def velocity_units(self, dps: float) -> int:
        return max(1, int(dps / 6 / VELOCITY_UNIT_RPM))  # round down: never faster

    def accel_units(self, dps2: float) -> int:
        return max(1, int(dps2 * 10 / ACCEL_UNIT_RPM2))

    def on_open(self) -> None:
        ids = self.ids()
        if self.probe:
            for name, dxl_id in ids.items():
                self.write(packet(dxl_id, INST["ping"]))
                self.read_status(dxl_id, f"ping of {name} (ID {dxl_id})")
        vel = {i: self.velocity_units(self.robot.joint(n).max_speed_dps) for n, i in ids.items()}
        acc = {i: self.accel_units(self.robot.joint(n).max_accel_dps2) for n, i in ids.items()}
        self.write(sync_write(*ADDR["profile_acceleration"], acc))
        self.write(sync_write(*ADDR["profile_velocity"], vel))
        self.write(sync_write(*ADDR["torque_enable"], {i: 1 for i in ids.values()}))
        self._velocity = vel

    def read_status(self, dxl_id: int, what: str) -> bytes:
        head = self.read_exact(7, what)
        if head[:4] != HEADER or head[4] != dxl_id:
            raise DriverError(
                f"{self.port_name or 'the bus'} answered garbage to {what}: {head.hex(' ')}"
            )
        length = head[5] | (head[6] << 8)
        rest = self.read_exact(length, what)
        crc = crc16(head + rest[:-2])
        if rest[-2:] != bytes([crc & 0xFF, crc >> 8]) or rest[0] != INST["status"]:
            raise DriverError(f"{self.port_name or 'the bus'} answered garbage to {what} (bad CRC)")
        if rest[1] & 0x7F:
            raise DriverError(f"servo ID {dxl_id} reports error 0x{rest[1]:02X} to {what}")
        return unstuff(rest[:-2])

    def encode(self, commands: Sequence[Command]) -> bytes:
        out = bytearray()
        for cmd in commands:
            vel = {}
            goals = {}
            for name, deg in cmd.targets.items():
                cal = self.channel(name)
                sp = (cmd.speed or {}).get(name) or self.robot.joint(name).max_speed_dps
                v = self.velocity_units(sp)
                if self._velocity.get(cal.channel) != v:
                    vel[cal.channel] = v
                goals[cal.channel] = min(max(int(self.wire_units(name, deg)), 0), 4095)
            if vel:
                out += sync_write(*ADDR["profile_velocity"], vel)
                self._velocity.update(vel)
            out += sync_write(*ADDR["goal_position"], goals)
        return bytes(out)
