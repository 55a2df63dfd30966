"""The servo-controller base class: what every driver shares.

A driver turns *commands* (joint targets in degrees, with the speed and acceleration to reach them)
into bytes for one controller protocol, through four steps that are the same everywhere:

1. the **safety gate** (:class:`SafetyGate`): every target is clamped to its joint's limits, every
   commanded speed to its joint's ``max_speed_dps``; on a protocol that cannot command a speed, a
   step larger than the speed limit allows in the time since the joint's previous command (with
   10 % and half a degree of slack for timing, plus the joint's stopping distance at its limit,
   ``v^2 / 2a``, by which a ramp's set-points lead the servo) is cut to that, and the log says
   so. Shows never trigger that net: their moves reach such controllers as ramps of set-points
   within the limit (:mod:`melomotion.motion.commanded`), so nothing is lost; it guards commands
   from elsewhere.
   Nothing reaches a robot outside its limits;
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
from ..motion.commanded import RAMP_PERIOD, Capabilities
from ..robots import Robot

GATE_SLACK = 1.1  # the gate's net for protocols without speed commands: 10 % over the limit


class DriverError(MelomotionError):
    """A fault talking to a controller: the port vanished, a write timed out, a garbage reply."""


def check_port(port: str) -> str:
    """A serial port is a device: a path that exists and is a character device (``/dev/ttyUSB0``,
    a pty), or a Windows ``COMn`` name. Never a pyserial URL (``spy://``, ``socket://``...: those
    can write files and reach the network; a caller that means one passes ``allow_url``).

    Raises
    ------
    InputError
        Naming the port and what is wrong with it.
    """
    import os
    import re
    import stat

    from ..errors import InputError

    if not isinstance(port, str) or not port or "\x00" in port:
        raise InputError(None, f"bad serial port {port!r}")
    if re.fullmatch(r"(?i)COM\d{1,3}", port) and os.name == "nt":  # pragma: no cover - Windows
        return port
    if "://" in port:
        raise InputError(port, "is a URL, not a serial device (tests and bridges: --port-url)")
    try:
        st = os.stat(port)
    except FileNotFoundError:
        raise InputError(
            port, "no such serial device (melomotion drivers --ports lists them)"
        ) from None
    except OSError as exc:
        raise InputError(port, f"cannot use this serial device: {exc.strerror or exc}") from None
    if not stat.S_ISCHR(st.st_mode):
        raise InputError(port, "is not a serial device (not a character device)")
    if not os.access(port, os.R_OK | os.W_OK):
        raise InputError(port, "permission denied (add yourself to the 'dialout' group)")
    return port


def list_ports() -> list[dict]:
    """The serial ports this machine has (pyserial's list): device, description, hardware id."""
    try:
        from serial.tools import list_ports as lp
    except ImportError:  # pragma: no cover - pyserial is a dependency
        return []
    return [
        {"device": p.device, "description": p.description, "hwid": p.hwid}
        for p in sorted(lp.comports(), key=lambda p: p.device)
    ]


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
                    # what the limit allows since the last command, plus the stopping distance a
                    # ramp's feed-forward may lead the servo by (module docstring)
                    stop = j.max_speed_dps**2 / (2 * j.max_accel_dps2)
                    room = j.max_speed_dps * max(cmd.t - prev_t, 0.0) * GATE_SLACK + 0.5 + stop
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


def _copied(value):
    """A copy of an encoder's state: dicts and lists copied all the way down, anything else (a
    number, a string, a tuple) kept, as it cannot change (``copy.deepcopy`` takes two to three times
    as long; :meth:`ServoController.encoded_frame_bytes` copies once a live frame)."""
    if isinstance(value, dict):
        return {k: _copied(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copied(v) for v in value]
    return value


class ServoController:
    """Base class of every driver. Use as a context manager::

    with get_driver("ssc32")(robot, port="/dev/ttyUSB0") as drv:
        drv.send(Command(0.0, {"base": 10.0}))
    """

    name = "base"
    controller = ""  # the key of the robot file's calibration for this controller
    default_baud = 9600
    speed_control = False
    acceleration_control = False  # the cue's acceleration reaches the servo
    ramp_period = RAMP_PERIOD  # fastest set-point stream for ramps (no speed control)
    description = ""
    # the attributes the next command's bytes depend on: what the controller has been told
    # (a Maestro's speeds, an RCB-1's whole frame); see :meth:`encoder_state`
    ENCODER_STATE: tuple[str, ...] = ()

    def __init__(
        self,
        robot: Robot,
        port: str | None = None,
        *,
        baud: int | None = None,
        serial=None,
        write_timeout: float = 0.5,
        home_speed_fraction: float = 0.25,
        allow_url: bool = False,
    ):
        self.allow_url = allow_url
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
        # each joint's last ramp target and its units (realized_position_toward: a ramp asks
        # for it every frame, and it costs half of planning a KHR-1's move)
        self._toward: dict[str, tuple[float, float]] = {}

    def encoder_state(self) -> dict:
        """A copy of what the encoder remembers of the commands before (``ENCODER_STATE``): an
        RCB-1 sends every channel's position in each frame, a Maestro a speed only where it
        changed. Encoding commands ahead of sending them (a show planned a stretch at a time)
        moves it on; :meth:`restore_encoder` takes it back to the last frame sent, so the next
        frame is encoded against what the controller was really told."""
        return {name: _copied(getattr(self, name)) for name in self.ENCODER_STATE}

    def restore_encoder(self, state: dict) -> None:
        """Put back an :meth:`encoder_state` (a copy of it: the same state can be put back
        again)."""
        for name, value in state.items():
            setattr(self, name, _copied(value))

    def capabilities(self) -> Capabilities:
        """What this controller can be told and what its wire costs, for the command plan."""
        return Capabilities(
            name=self.name,
            speed=self.speed_control,
            acceleration=self.acceleration_control,
            frame_period=self.ramp_period,
            latency=self.robot.show.latency_ms / 1000,
            tx_time=lambda joints: self.transmit_time(self.frame_bytes(joints)),
            tx_expected_time=lambda targets, acc=None, speeds=None: self.transmit_time(
                self.expected_frame_bytes(targets, acc, speeds)
            ),
            realize_speed=self.realized_speed,
            realize_acceleration=self.realized_acceleration,
            realize_position=self.realized_position,
            realize_position_toward=self.realized_position_toward,
        )

    def frame_bytes(self, joints) -> int:
        """An upper bound of the bytes one command moving ``joints`` takes (with set-ups such as
        a speed change). Default: 8 per joint."""
        return 8 * len([j for j in joints if j in self.driven])

    def expected_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """The bytes one command setting ``targets`` (joint -> degrees) at ``acceleration`` and
        ``speeds`` (joint -> deg/s; default: the limits) most likely takes: its own encoding,
        with a set-up only where the controller was told another setting before (what a move's
        timing is reckoned from: :meth:`Capabilities.tx_expected`). Default: the bound."""
        return self.frame_bytes(list(targets))

    def encoded_frame_bytes(self, targets, acceleration: float | None = None, speeds=None) -> int:
        """The length of :meth:`encode`'s bytes for one command setting ``targets`` at
        ``acceleration`` and ``speeds``, encoded against a copy of what the controller was told
        (:meth:`encoder_state`) and then put back, so nothing is told: exact by construction,
        set-ups only where a setting changes, byte stuffing included (the Dynamixel's
        :meth:`expected_frame_bytes`). It costs an encode: where a ramp asks once a frame and
        a count is simple, a driver counts by its encoder's own rule instead (Maestro, ASC16)."""
        moved = {n: v for n, v in targets.items() if n in self.driven}
        if not moved:
            return 0
        state = self.encoder_state()
        try:
            cmd = Command(0.0, moved, dict(speeds) if speeds else None, acceleration)
            return len(self.encode([cmd]))
        finally:  # the copy is this call's own: put back as it is
            for name, value in state.items():
                setattr(self, name, value)

    def realized_speed(self, name: str, dps: float) -> float:
        """The speed the controller really runs when asked for ``dps`` (its unit rounding)."""
        return dps

    position_step = 1.0  # the controller's position resolution, in its own units

    def wire_units(self, name: str, degrees: float) -> float:
        """``degrees`` in this controller's units, rounded to ``position_step`` and never outside
        the joint's limits (a rounding that would step over a limit steps inward instead)."""
        j = self.robot.joint(name)
        cal = j.controllers[self.controller]
        q = self.position_step
        u = round(cal.to_units(degrees) / q) * q
        for cand in (u, u - q, u + q):  # the exact value is inside: one neighbour is too
            if j.min - 1e-9 <= cal.to_degrees(cand) <= j.max + 1e-9:
                return cand
        return u

    def realized_position(self, name: str, degrees: float) -> float:
        """The angle the controller really receives: its units rounded to ``position_step``."""
        cal = self.robot.joint(name).controllers.get(self.controller)
        if cal is None:
            return degrees
        return cal.to_degrees(self.wire_units(name, degrees))

    def realized_position_toward(self, name: str, degrees: float, target: float) -> float:
        """The angle the controller really receives for a ramp's frame at ``degrees`` on its way
        to ``target``: its units rounded toward the target, never past the target's own units
        (:meth:`wire_units`). Rounded to the nearest unit instead, a frame early in a move often
        names where the joint already is, and the servo starts a frame late: on the RCB-1's whole
        degrees a KHR-1's move alone landed 3.4 ms after its travel (median; listening, 5.5 ms
        after the beat). Rounded toward the target, a frame leads the profile by less than a
        unit more than the ramp's feed-forward does, and the servo never passes the target."""
        cal = self.robot.joint(name).controllers.get(self.controller)
        if cal is None:
            return degrees
        q = self.position_step
        u = cal.to_units(degrees) / q
        told = self._toward.get(name)
        if told is None or told[0] != target:
            told = self._toward[name] = (target, self.wire_units(name, target))
        end = told[1]
        if end > u * q:
            units = min(math.ceil(u - 1e-9) * q, end)
        else:
            units = max(math.floor(u + 1e-9) * q, end)
        return cal.to_degrees(units)

    def realized_acceleration(self, value: float) -> float:
        """The acceleration value the controller really receives (ASC16 units)."""
        return min(max(value, 1.0), 255.0)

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
            from ..errors import InputError

            try:
                if self.allow_url:
                    self._serial = serial.serial_for_url(
                        self.port_name,
                        baudrate=self.baud,
                        timeout=0.2,
                        write_timeout=self.write_timeout,
                    )
                else:
                    check_port(self.port_name)  # a device, never a URL
                    self._serial = serial.Serial(
                        self.port_name,
                        baudrate=self.baud,
                        timeout=0.2,
                        write_timeout=self.write_timeout,
                    )
            except InputError as exc:
                raise DriverError(f"cannot open {exc}") from None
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
