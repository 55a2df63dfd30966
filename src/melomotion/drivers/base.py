"""The servo-controller base class: what every driver shares.

A driver turns *commands* (joint targets in degrees, with the speed and acceleration to reach them)
into bytes for one controller protocol, through four steps that are the same everywhere:

1. the **safety gate** (:class:`SafetyGate`): every target is clamped to its joint's limits, every
   commanded speed to its joint's ``max_speed_dps``; on a protocol that cannot command a speed, the
   step itself is cut to what the speed limit allows in the time since the joint's previous
   command (the log says so). Nothing reaches a robot outside its limits;
2. :meth:`ServoController.encode`, pure: commands -> bytes, one protocol table per driver;
3. the write, with transmit-time bookkeeping from the baud rate (``bytes * 10 / baud``: 8N1);
4. on close, the robot goes home slowly (where the port still works) and the port closes.

Drivers implement ``encode`` (and, where the protocol can, ``probe`` and ``check_reply``); the base
owns everything else, as mido's port base class does. The serial port is opened lazily with pyserial
or injected (tests pass a port object).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..errors import MelomotionError
from ..robots import Robot


class DriverError(MelomotionError):
    """A fault talking to a controller: the port vanished, a write timed out, a garbage reply."""


@dataclass(frozen=True, slots=True)
class Command:
    """Move these joints (degrees) at time ``t`` (seconds of the show).

    ``speed`` maps joints to deg/s (``None``: the joint's speed limit); ``acceleration`` is in the
    thesis's ASC16 units (1..255) or ``None``; ``duration`` is how long the move should take
    (SSC-32 ``T``), if the cue says.
    """

    t: float
    targets: dict[str, float]
    speed: dict[str, float] | None = None
    acceleration: float | None = None
    duration: float | None = None


@dataclass(slots=True)
class GateReport:
    clamped: int = 0  # targets moved inside a joint's limits
    speed_capped: int = 0  # commanded speeds lowered to the limit
    step_limited: int = 0  # steps cut on protocols that cannot command a speed
    notes: list[str] = field(default_factory=list)


class SafetyGate:
    """Joint limits and speed limits in front of every command (see the module docstring)."""

    def __init__(self, robot: Robot, *, speed_control: bool):
        self.robot = robot
        self.speed_control = speed_control
        self.position = dict(robot.home)  # last commanded target per joint
        self.last_t: dict[str, float] = {}
        self.report = GateReport()

    def admit(self, cmd: Command) -> Command:
        targets: dict[str, float] = {}
        speeds: dict[str, float] = {}
        if not isinstance(cmd.t, int | float) or not math.isfinite(cmd.t):
            raise DriverError(f"refused a command with time {cmd.t!r}")
        for name, value in cmd.targets.items():
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise DriverError(f"refused a non-finite target {name}={value!r}")
            j = self.robot.joint(name)
            v = j.clamp(value)
            if v != value:
                self.report.clamped += 1
            want = (cmd.speed or {}).get(name, j.max_speed_dps)
            if want is not None and not math.isfinite(want):
                raise DriverError(f"refused a non-finite speed for {name}: {want!r}")
            sp = min(want, j.max_speed_dps) if want and want > 0 else j.max_speed_dps
            if sp < want:
                self.report.speed_capped += 1
            if not self.speed_control:
                prev_t = self.last_t.get(name)
                if prev_t is not None:
                    room = j.max_speed_dps * max(cmd.t - prev_t, 0.0)
                    step = v - self.position[name]
                    if abs(step) > room + 1e-9:
                        v = self.position[name] + math.copysign(room, step)
                        self.report.step_limited += 1
                        if len(self.report.notes) < 20:
                            self.report.notes.append(
                                f"{cmd.t:.3f} s: {name} step cut to {room:.1f} deg (speed limit)"
                            )
            targets[name] = v
            speeds[name] = sp
            self.position[name] = v
            self.last_t[name] = cmd.t
        acc = cmd.acceleration
        if acc is not None and not math.isfinite(acc):
            raise DriverError(f"refused a non-finite acceleration {acc!r}")
        if acc is not None:
            acc = min(max(acc, 1.0), 255.0)
        return Command(cmd.t, targets, speeds, acc, cmd.duration)


class ServoController:
    """Base class of every driver. Use as a context manager::

    with get_driver("ssc32")(robot, port="/dev/ttyUSB0") as drv:
        drv.send(Command(0.0, {"base": 10.0}))
    """

    name = "base"
    controller = ""  # the key of the robot file's calibration for this controller
    default_baud = 9600
    speed_control = False
    description = ""

    def __init__(
        self,
        robot: Robot,
        port: str | None = None,
        *,
        baud: int | None = None,
        serial=None,
        write_timeout: float = 0.5,
        home_speed_fraction: float = 0.25,
    ):
        self.robot = robot
        self.port_name = port
        self.baud = baud or self.default_baud
        self._serial = serial
        self._owns_serial = serial is None
        self.write_timeout = write_timeout
        self.home_speed_fraction = home_speed_fraction
        self.gate = SafetyGate(robot, speed_control=self.speed_control)
        self.bytes_sent = 0
        self.busy_until = 0.0  # transmit bookkeeping: when the wire is free again (s, show clock)
        self.log: list[str] = []
        self.closed = True
        self.joints = self.driven_joints()
        if not self.joints:
            raise DriverError(
                f"robot {robot.name!r} has no {self.controller} calibration; "
                f"drivers it can use: {', '.join(robot.controllers) or 'none'}"
            )
        self.driven = {j.name for j in self.joints}
        self.skipped = [j.name for j in robot.joints if j.name not in self.driven]

    def driven_joints(self):
        """The joints this controller drives: those the robot file calibrates for it."""
        return [j for j in self.robot.joints if self.controller in j.controllers]

    # -- life cycle -----------------------------------------------------------------------------
    def open(self) -> ServoController:
        if self._serial is None:
            if not self.port_name:
                raise DriverError(f"driver {self.name} needs --port (a serial device)")
            try:
                import serial
            except ImportError:  # pragma: no cover - pyserial is a dependency of the serial extra
                raise DriverError(
                    "pyserial is not installed: pip install 'melomotion[serial]'"
                ) from None
            try:
                self._serial = serial.serial_for_url(
                    self.port_name,
                    baudrate=self.baud,
                    timeout=0.2,
                    write_timeout=self.write_timeout,
                )
            except (serial.SerialException, OSError, ValueError) as exc:
                raise DriverError(f"cannot open {self.port_name}: {exc}") from None
        self.closed = False
        self.log.append(f"opened {self.port_name or 'port'} at {self.baud} baud")
        self.on_open()
        return self

    def on_open(self) -> None:
        """Protocol set-up after the port opens (probe, speeds). Default: nothing."""

    def close(self, *, home: bool = True) -> None:
        if self.closed:
            return
        try:
            if home:
                self.go_home()
        except DriverError as exc:
            self.log.append(f"could not home: {exc}")
        finally:
            self.closed = True
            if self._serial is not None and self._owns_serial:
                try:
                    self._serial.close()
                except Exception:  # noqa: BLE001 - a vanished port may fail to close; we are done
                    pass
            self.log.append("closed")

    def __enter__(self) -> ServoController:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -- commands ---------------------------------------------------------------------------------
    def units(self, name: str, degrees: float) -> float:
        return self.robot.joint(name).controllers[self.controller].to_units(degrees)

    def channel(self, name: str):
        return self.robot.joint(name).controllers[self.controller]

    def encode(self, commands: Sequence[Command]) -> bytes:
        """Commands (already through the gate) -> the protocol's bytes. Pure."""
        raise NotImplementedError

    def prepare(self, cmd: Command) -> bytes:
        """Gate a command for this controller's joints and encode it."""
        mine = {k: v for k, v in cmd.targets.items() if k in self.driven}
        admitted = self.gate.admit(Command(cmd.t, mine, cmd.speed, cmd.acceleration, cmd.duration))
        return self.encode([admitted]) if admitted.targets else b""

    def transmit_time(self, n_bytes: int) -> float:
        return n_bytes * 10 / self.baud

    def write(self, data: bytes, at: float | None = None) -> float:
        """Send bytes; return their transmit time. Faults become :class:`DriverError`."""
        if not data:
            return 0.0
        if self.closed:
            raise DriverError("the port is closed")
        try:
            n = self._serial.write(data)
            flush = getattr(self._serial, "flush", None)
            if flush is not None:
                flush()
        except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException/OSError/timeout
            kind = type(exc).__name__
            if "Timeout" in kind:
                raise DriverError(
                    f"write to {self.port_name or 'port'} timed out after {self.write_timeout:g} s"
                ) from None
            raise DriverError(f"lost {self.port_name or 'the port'}: {exc}") from None
        if n is not None and n != len(data):
            raise DriverError(
                f"short write to {self.port_name or 'port'}: {n} of {len(data)} bytes"
            )
        self.bytes_sent += len(data)
        tx = self.transmit_time(len(data))
        start = max(at if at is not None else 0.0, self.busy_until)
        self.busy_until = start + tx
        self.check_reply()
        return tx

    def send(self, cmd: Command) -> float:
        return self.write(self.prepare(cmd), cmd.t)

    def check_reply(self) -> None:
        """Read and check a reply where the protocol sends one. Default: none."""

    def read_exact(self, n: int, what: str) -> bytes:
        try:
            data = self._serial.read(n)
        except Exception as exc:  # noqa: BLE001
            raise DriverError(
                f"lost {self.port_name or 'the port'} reading {what}: {exc}"
            ) from None
        if len(data) != n:
            raise DriverError(
                f"no reply to {what} from {self.port_name or 'the controller'} "
                f"({len(data)} of {n} bytes)"
            )
        return data

    def go_home(self) -> None:
        """Move every joint home slowly: at ``home_speed_fraction`` of its speed limit."""
        home = {j.name: j.home for j in self.joints}
        frac = self.home_speed_fraction
        if self.speed_control:
            slow = {j.name: j.max_speed_dps * frac for j in self.joints}
            t = max(self.gate.last_t.values(), default=0.0)
            self.write(self.prepare(Command(t, home, slow)))
            self.log.append("homed slowly")
            return
        # no speed control: interpolate in 20 ms steps at the slow speed
        pos = dict(self.gate.position)
        dist = max((abs(pos[j] - home[j]) for j in home), default=0.0)
        speed = min(j.max_speed_dps for j in self.joints) * frac
        steps = max(1, min(200, math.ceil(dist / speed / 0.02)))
        t = max(self.gate.last_t.values(), default=0.0)
        for k in range(1, steps + 1):
            f = k / steps
            t += dist / speed / steps
            self.write(self.prepare(Command(t, {j: pos[j] + f * (home[j] - pos[j]) for j in home})))
            self.pace(dist / speed / steps)
        self.log.append("homed slowly")

    def pace(self, seconds: float) -> None:
        """Wait between homing steps (real time; emulated ports need no wait)."""
        if self._owns_serial and seconds > 0:
            time.sleep(min(seconds, 0.05))
