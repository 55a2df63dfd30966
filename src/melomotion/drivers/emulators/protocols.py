"""One emulator per protocol (formats: reference/protocols.md and the driver modules)."""

from __future__ import annotations

import re

from ..asc16 import ASC16, MAX_POSITION, code_channel
from ..dynamixel import ADDR, BROADCAST, HEADER, INST, crc16, packet, unstuff
from ..maestro import MAESTRO, POLOLU_START, crc7
from ..rcb1 import CHANNELS as RCB1_CHANNELS
from ..rcb1 import MAX_POSITION as RCB1_MAX
from ..rcb1 import RCB1, checksum
from ..ssc32 import MAX_CHANNEL as SSC32_MAX_CHANNEL
from ..ssc32 import MAX_T_MS, PW_RANGE
from .base import Emulator


class ASC16Emulator(Emulator):
    controller = "asc16"

    def parse(self) -> bytes:
        buf = self.buffer
        while buf:
            b = buf[0]
            cmd = code_channel(b)
            kind, ch = cmd if cmd else (None, 0)
            if kind in ("move_absolute", "move_relative"):
                if len(buf) < 3:
                    break
                value = (buf[1] << 8) | buf[2]
                if kind == "move_absolute":
                    if value > MAX_POSITION:
                        self.malformed.append(f"move {ch}: position {value} > {MAX_POSITION}")
                    else:
                        self.target(ch, value)
                del buf[:3]
            elif kind == "set_acceleration":
                if len(buf) < 2:
                    break
                if not 1 <= buf[1] <= 255:
                    self.malformed.append(f"acceleration {buf[1]} on channel {ch}")
                self.settings.append(("acceleration", ch, buf[1]))
                del buf[:2]
            elif kind == "wait":
                del buf[:1]
            elif b == ASC16["delay"]:
                if len(buf) < 2:
                    break
                del buf[:2]
            else:
                self.malformed.append(f"unknown ASC16 code {b}")
                del buf[:1]
        return b""


_MOVE = re.compile(r"^((?:#\d+P\d+(?:S\d+)?)+)(?:T(\d+))?$")
_PART = re.compile(r"#(\d+)P(\d+)(?:S(\d+))?")


class SSC32Emulator(Emulator):
    controller = "ssc32"
    version = b"SSC32-V2.50USB\r"

    def parse(self) -> bytes:
        out = b""
        while b"\r" in self.buffer:
            i = self.buffer.index(b"\r")
            line = self.buffer[:i].decode("ascii", "replace").strip()
            del self.buffer[: i + 1]
            if self.garbage:
                out += b"\x07\x00?!"
                continue
            if line == "VER":
                out += self.version
            elif line == "Q":
                out += b"."
            elif line.startswith("STOP"):
                pass
            else:
                m = _MOVE.match(line)
                if not m:
                    self.malformed.append(f"bad SSC-32 line {line!r}")
                    continue
                t = int(m.group(2)) if m.group(2) else None
                if t is not None and t > MAX_T_MS:
                    self.malformed.append(f"T{t} > {MAX_T_MS}")
                for ch, pw, _s in _PART.findall(m.group(1)):
                    ch, pw = int(ch), int(pw)
                    if not 0 <= ch <= SSC32_MAX_CHANNEL or not PW_RANGE[0] <= pw <= PW_RANGE[1]:
                        self.malformed.append(f"#{ch}P{pw} out of range")
                        continue
                    self.target(ch, pw)
                if t is not None:
                    self.settings.append(("time_ms", None, t))
        return out

    @staticmethod
    def move(robot, received, settings, units: dict) -> tuple[dict, dict]:
        """One write's group move, as the robot's joints see it: each joint's target (degrees,
        by its SSC-32 calibration) and, where the move has a time (``T``), its speed (its
        distance over that time, deg/s: the SSC-32 moves every channel to arrive together).
        ``received`` and ``settings`` are what :meth:`parse` decoded from the write; ``units``
        (channel -> pulse width, each joint's home to start) is the pulse each channel was at,
        and is moved on."""
        by_ch = {
            j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers
        }
        group = [v for what, _ch, v in settings if what == "time_ms"]
        targets, speeds = {}, {}
        for ch, u in received:
            j = by_ch[ch]
            cal = j.controllers["ssc32"]
            targets[j.name] = cal.to_degrees(u)
            if group and group[0] > 0:
                du = abs(u - units[ch]) / abs(cal.per_degree)
                speeds[j.name] = max(du / group[0] * 1e3, 1e-6)
            units[ch] = u
        return targets, speeds


class MaestroEmulator(Emulator):
    controller = "maestro"
    _LEN = {
        MAESTRO["set_target"]: 3,
        MAESTRO["set_speed"]: 3,
        MAESTRO["set_acceleration"]: 3,
        MAESTRO["get_position"]: 1,
        MAESTRO["get_moving_state"]: 0,
        MAESTRO["get_errors"]: 0,
        MAESTRO["go_home"]: 0,
    }

    def __init__(self, *args, crc: bool = False, device: int = 12, **kwargs):
        super().__init__(*args, **kwargs)
        self.crc = crc
        self.device = device

    def parse(self) -> bytes:
        out = b""
        buf = self.buffer
        while buf:
            pololu = buf[0] == POLOLU_START
            start = 3 if pololu else 1
            if len(buf) < start:
                break
            cmd = (buf[2] | 0x80) if pololu else buf[0]
            if not cmd & 0x80:
                self.malformed.append(f"data byte 0x{buf[0]:02X} where a command was expected")
                del buf[:1]
                continue
            if cmd == MAESTRO["set_multiple_targets"]:
                if len(buf) < start + 1:
                    break
                n = buf[start]
                need = 2 + 2 * n
            elif cmd in self._LEN:
                need = self._LEN[cmd]
            else:
                self.malformed.append(f"unknown Maestro command 0x{cmd:02X}")
                del buf[:1]
                continue
            total = start + need + (1 if self.crc else 0)
            if len(buf) < total:
                break
            pkt = bytes(buf[:total])
            del buf[:total]
            if self.crc and crc7(pkt[:-1]) != pkt[-1]:
                self.malformed.append(f"CRC-7 mismatch in {pkt.hex(' ')}")
                continue
            if pololu and pkt[1] != self.device:
                continue  # for another device on the line
            data = pkt[start : start + need]
            if any(b & 0x80 for b in data):
                self.malformed.append(f"data byte with bit 7 set in {pkt.hex(' ')}")
                continue
            if cmd in (MAESTRO["set_target"], MAESTRO["set_speed"], MAESTRO["set_acceleration"]):
                ch, value = data[0], data[1] | (data[2] << 7)
                if cmd == MAESTRO["set_target"]:
                    self.target(ch, value / 4)  # quarter-us -> us
                else:
                    self.settings.append(
                        ("speed" if cmd == MAESTRO["set_speed"] else "acceleration", ch, value)
                    )
            elif cmd == MAESTRO["set_multiple_targets"]:
                n, first = data[0], data[1]
                for k in range(n):
                    self.target(first + k, (data[2 + 2 * k] | (data[3 + 2 * k] << 7)) / 4)
            elif cmd == MAESTRO["get_errors"]:
                out += b"\xff\xff" if self.garbage else b"\x00\x00"
            elif cmd == MAESTRO["get_position"]:
                q = int(self.position(data[0]) * 4) if data[0] in self._servo else 0
                out += bytes([q & 0xFF, q >> 8])
            elif cmd == MAESTRO["get_moving_state"]:
                out += b"\x00"
        return out

    @staticmethod
    def move(robot, received, settings, told: dict) -> tuple[dict, dict]:
        """One write's move, as the robot's joints see it: each joint's target (degrees, by its
        Maestro calibration) and the speed its channel runs at (deg/s; a channel keeps the
        speed it was told last, ``told``: channel -> units, moved on here; 0, no limit: left
        out). A set-speed unit is 0.25 us per 10 ms (Pololu, "Maestro Servo Controller User's
        Guide", "Serial Servo Commands")."""
        by_ch = {
            j.controllers["maestro"].channel: j for j in robot.joints if "maestro" in j.controllers
        }
        for what, ch, v in settings:
            if what == "speed":
                told[ch] = v
        targets, speeds = {}, {}
        for ch, us in received:
            j = by_ch[ch]
            cal = j.controllers["maestro"]
            targets[j.name] = cal.to_degrees(us)
            if told.get(ch):
                speeds[j.name] = told[ch] * 25.0 / abs(cal.per_degree)  # us/s over us/degree
        return targets, speeds


class RCB1Emulator(Emulator):
    controller = "rcb1"

    @staticmethod
    def key_of(cal) -> object:
        return (cal.board, cal.channel)

    def parse(self) -> bytes:
        out = b""
        buf = self.buffer
        while buf:
            if buf[0] == RCB1["set_positions"]:
                if len(buf) < 16:
                    break
                frame = bytes(buf[:16])
                del buf[:16]
                if checksum(frame[:15]) != frame[15]:
                    self.malformed.append(f"checksum mismatch in frame {frame.hex(' ')}")
                    continue
                board, spd = frame[1], frame[2]
                if spd > 7 or any(p > RCB1_MAX for p in frame[3:15]):
                    self.malformed.append(f"speed or position out of range in {frame.hex(' ')}")
                    continue
                self.settings.append(("spd", board, spd))
                for ch in range(RCB1_CHANNELS):
                    self.target((board, ch + 1), frame[3 + ch])
                out += b"\x55\x55" if self.garbage else bytes([board, RCB1["ack"]])
            elif buf[0] == RCB1["get_positions"]:
                if len(buf) < 3:
                    break
                req = bytes(buf[:3])
                del buf[:3]
                if checksum(req[:2]) != req[2]:
                    self.malformed.append(f"checksum mismatch in {req.hex(' ')}")
                    continue
                pos = [
                    int(self.position((req[1], ch + 1))) if (req[1], ch + 1) in self._servo else 90
                    for ch in range(12)
                ]
                body = bytes([req[1], *pos])
                out += body + bytes([checksum(body)])
            else:
                self.malformed.append(f"unknown RCB-1 command 0x{buf[0]:02X}")
                del buf[:1]
        return out


class DynamixelEmulator(Emulator):
    controller = "dynamixel"
    model_number = 1020  # XM430-W350

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.registers: dict[int, dict[int, int]] = {}
        self.ids = set(k for k in self._servo)

    def status(self, dxl_id: int, params: bytes = b"", error: int = 0) -> bytes:
        if self.garbage:
            return b"\xde\xad\xbe\xef\x00\x01\x02"
        return packet(dxl_id, INST["status"], bytes([error]) + params)

    def parse(self) -> bytes:
        out = b""
        buf = self.buffer
        while True:
            i = buf.find(HEADER)
            if i < 0:
                if len(buf) > 3:
                    self.malformed.append(f"{len(buf) - 3} bytes without a header")
                    del buf[:-3]
                break
            if i > 0:
                self.malformed.append(f"{i} stray bytes before a header")
                del buf[:i]
            if len(buf) < 7:
                break
            length = buf[5] | (buf[6] << 8)
            if len(buf) < 7 + length:
                break
            pkt = bytes(buf[: 7 + length])
            del buf[: 7 + length]
            crc = crc16(pkt[:-2])
            if pkt[-2:] != bytes([crc & 0xFF, crc >> 8]):
                self.malformed.append(f"CRC-16 mismatch in {pkt.hex(' ')}")
                continue
            dxl_id, body = pkt[4], unstuff(pkt[7:-2])
            inst, params = body[0], body[1:]
            if inst == INST["ping"]:
                if dxl_id in self.ids or not self.ids:
                    out += self.status(dxl_id, self.model_number.to_bytes(2, "little") + b"\x2d")
            elif inst == INST["write"]:
                addr = params[0] | (params[1] << 8)
                self._store(dxl_id, addr, params[2:])
                if dxl_id != BROADCAST:
                    out += self.status(dxl_id)
            elif inst == INST["sync_write"]:
                addr = params[0] | (params[1] << 8)
                size = params[2] | (params[3] << 8)
                data = params[4:]
                if size == 0 or len(data) % (size + 1):
                    self.malformed.append(
                        f"sync write of {len(data)} bytes is not N x (1 + {size})"
                    )
                    continue
                for k in range(0, len(data), size + 1):
                    self._store(data[k], addr, data[k + 1 : k + 1 + size])
            else:
                self.malformed.append(f"unsupported instruction 0x{inst:02X}")
        return out

    @staticmethod
    def move(robot, received, settings, told: dict) -> tuple[dict, dict]:
        """One write's move, as the robot's joints see it: each joint's goal (degrees, by its
        Dynamixel calibration) and the profile velocity its servo runs at (deg/s; a servo keeps
        the velocity it was told last, ``told``: ID -> units, moved on here; 0, no limit: left
        out). A velocity unit is 0.229 rpm (ROBOTIS e-Manual, X series control table, Profile
        Velocity, address 112)."""
        from ..dynamixel import ADDR, VELOCITY_UNIT_RPM

        by_id = {
            j.controllers["dynamixel"].channel: j
            for j in robot.joints
            if "dynamixel" in j.controllers
        }
        for what, dxl_id, v in settings:
            if what == f"register {ADDR['profile_velocity'][0]}":
                told[dxl_id] = v
        targets, speeds = {}, {}
        for dxl_id, value in received:
            j = by_id[dxl_id]
            targets[j.name] = j.controllers["dynamixel"].to_degrees(value)
            if told.get(dxl_id):
                speeds[j.name] = told[dxl_id] * VELOCITY_UNIT_RPM * 6  # rpm -> deg/s
        return targets, speeds

    def _store(self, dxl_id: int, addr: int, data: bytes) -> None:
        value = int.from_bytes(data, "little")
        self.registers.setdefault(dxl_id, {})[addr] = value
        if addr == ADDR["goal_position"][0]:
            if value > 4095:
                self.malformed.append(f"goal position {value} > 4095 for ID {dxl_id}")
                return
            self.target(dxl_id, value)
        else:
            self.settings.append((f"register {addr}", dxl_id, value))
