"""Show control: a cue list of prepared performances fired by a theatre desk.

**Cue list** (YAML)::

    cues:
      - {number: "1", performance: intro.json}
      - {number: "2.5", performance: dance.json, name: the waltz}

Paths are relative to the cue list. Every performance is loaded (and so validated against its
robot's limits) and planned for the controller when the list is opened, so a GO only starts the
clock: the first command leaves within milliseconds.

**MIDI Show Control** (MMA/USITT RP-002, MIDI Show Control 1.1): a universal real-time System
Exclusive message ``F0 7F <device> 02 <command format> <command> <data> F7``. Commands used:
``01`` GO, ``02`` STOP, ``03`` RESUME, ``0A`` RESET (taken as home); the data starts with the cue
number in ASCII (digits and ``.``), ended by ``00`` or the message's end. Messages for another
device ID (not ours, not ``7F`` all-call) are ignored.

**OSC** (python-osc): ``/melomotion/go <cue>``, ``/melomotion/stop``, ``/melomotion/resume
<cue>``, ``/melomotion/home``; while the robot listens to audio (:class:`ListenControl`: no cue
list), ``/melomotion/tap`` taps the beat, as a lighting desk's tap-tempo key sends it, and STOP
or HOME end the listening, the robot going home.

STOP ends the running cue the way Ctrl-C ends ``play``: the robot goes home slowly, the port
closes. RESUME plays the stopped cue on from where it stopped. HOME stops and homes. A GO while a
cue runs stops it first. Every command passes the driver's safety gate.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError

MSC_COMMANDS = {0x01: "go", 0x02: "stop", 0x03: "resume", 0x0A: "home"}


def parse_msc(data, device: int = 0x7F):
    """``(command, cue)`` of a MIDI Show Control message, or ``None`` when it is not one for us.

    ``data``: the System Exclusive bytes, with or without the ``F0``/``F7`` framing (``mido``'s
    ``sysex`` messages carry them without). ``cue`` is the cue number as text, or ``None``.
    """
    b = bytes(data)
    if b[:1] == b"\xf0":
        b = b[1:]
    if b[-1:] == b"\xf7":
        b = b[:-1]
    if len(b) < 5 or b[0] != 0x7F or b[2] != 0x02:
        return None
    if b[1] not in (device, 0x7F) and device != 0x7F:
        return None
    command = MSC_COMMANDS.get(b[4])
    if command is None:
        return None
    cue_bytes = b[5:].split(b"\x00", 1)[0]
    cue = cue_bytes.decode("ascii", "replace") if cue_bytes else None
    if cue is not None and not all(c.isdigit() or c == "." for c in cue):
        return None
    return command, cue


def msc_message(command: str, cue: str | None = None, device: int = 0x7F, fmt: int = 0x7F):
    """The System Exclusive data (without ``F0``/``F7``) of an MSC command, for tests and tools."""
    code = {v: k for k, v in MSC_COMMANDS.items()}[command]
    data = [0x7F, device, 0x02, fmt, code]
    if cue is not None:
        data += list(cue.encode("ascii"))
    return tuple(data)


@dataclass
class CueList:
    path: Path
    performances: dict[str, object]  # cue number -> Performance
    names: dict[str, str] = field(default_factory=dict)

    @classmethod
    def load(cls, path) -> CueList:
        from .._yaml import load_yaml_with_lines
        from ..performance import load_performance

        p = Path(path)
        doc, _ = load_yaml_with_lines(p)
        cues = doc.get("cues") if isinstance(doc, dict) else None
        if not isinstance(cues, list) or not cues:
            raise InputError(str(p), "expected 'cues:' with a list of {number, performance}")
        perfs: dict[str, object] = {}
        names: dict[str, str] = {}
        robot = None
        for i, c in enumerate(cues):
            if not isinstance(c, dict) or "number" not in c or "performance" not in c:
                raise InputError(str(p), f"cue {i}: needs 'number' and 'performance'")
            num = str(c["number"]).strip()
            if not num or not all(ch.isdigit() or ch == "." for ch in num):
                raise InputError(str(p), f"cue {i}: number {num!r} must be digits and dots")
            if num in perfs:
                raise InputError(str(p), f"cue {num} is listed twice")
            perf = load_performance(p.parent / str(c["performance"]))
            if robot is not None and perf.robot.name != robot:
                raise InputError(
                    str(p), f"cue {num} is for robot {perf.robot.name!r}, the others {robot!r}"
                )
            robot = perf.robot.name
            perfs[num] = perf
            names[num] = str(c.get("name") or c["performance"])
        return cls(p, perfs, names)


class ShowControl:
    """Fire the cue list's performances on a controller (module docstring)."""

    def __init__(self, cues: CueList, make_driver, *, log=None, realtime: bool = True):
        self.cues = cues
        self.make_driver = make_driver
        self.log = log
        self.realtime = realtime
        self.lock = threading.RLock()
        self.thread: threading.Thread | None = None
        self.stop_event = threading.Event()
        self.current: str | None = None
        self.stopped_at: dict[str, float] = {}  # cue -> show time it was stopped at
        self.first_write: dict[str, float] = {}  # cue -> perf_counter of its first bytes
        self.received: dict[str, float] = {}
        self.results: dict[str, str] = {}
        self.plans: dict[str, object] = {}
        for num in cues.performances:
            self._plan(num)

    def _plan(self, num: str, perf=None):
        from ..show import plan_show

        perf = perf or self.cues.performances[num]
        self.plans[num] = plan_show(perf, self.make_driver)
        return self.plans[num]

    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    def handle(self, command: str, cue: str | None, received: float | None = None) -> str:
        """Carry out a desk's command; returns a one-line answer (also logged)."""
        received = received if received is not None else time.perf_counter()
        if command == "go":
            return self.go(cue, received)
        if command == "resume":
            return self.go(cue, received, resume=True)
        if command == "stop":
            return self.stop()
        if command == "home":
            return self.home()
        return f"unknown command {command!r}"

    def go(self, cue: str | None, received: float, *, resume: bool = False) -> str:
        with self.lock:
            if cue is None or cue not in self.cues.performances:
                return self._say("error", f"no cue {cue!r} in the cue list")
            if self.running():
                self._stop_and_wait()
            perf = self.cues.performances[cue]
            offset = self.stopped_at.pop(cue, 0.0) if resume else 0.0
            if offset > 0:
                perf = _from(perf, offset)
                plan = self._plan(cue, perf)
            else:
                plan = self.plans.get(cue) or self._plan(cue)
            self.plans[cue] = None  # its encoder is used up by this run
            self.stop_event = threading.Event()
            self.current = cue
            self.received[cue] = received
            self.first_write.pop(cue, None)
            self.thread = threading.Thread(
                target=self._run, args=(cue, perf, plan, self.stop_event, offset), daemon=True
            )
            self.thread.start()
            what = "resume" if resume else "go"
            return self._say("cue", f"{what} {cue}: {self.cues.names[cue]}", cue=cue)

    def _run(self, cue, perf, plan, stop, offset):
        from ..show import ShowError, run_show

        def progress(log, k):
            if k == 0:
                self.first_write[cue] = time.perf_counter()

        started = time.perf_counter()
        try:
            log = run_show(
                perf,
                self.make_driver,
                plan=plan,
                stop=stop,
                progress=progress,
                realtime=self.realtime,
            )
            self.results[cue] = f"done: {log.sent} commands"
        except ShowError as exc:
            played = time.perf_counter() - started - plan.preroll
            self.stopped_at[cue] = offset + max(0.0, played)
            self.results[cue] = str(exc)
        finally:
            self._plan(cue)  # ready for the next GO
            self._say("done", f"cue {cue}: {self.results.get(cue)}", cue=cue)

    def _stop_and_wait(self) -> None:
        self.stop_event.set()
        if self.thread is not None:
            self.thread.join(timeout=30)

    def stop(self) -> str:
        with self.lock:
            if not self.running():
                return self._say("stop", "nothing is playing")
            cue = self.current
            self._stop_and_wait()
            return self._say("stop", f"stopped cue {cue}: the robot went home", cue=cue)

    def home(self) -> str:
        with self.lock:
            if self.running():
                self._stop_and_wait()
            drv = self.make_driver()
            try:
                drv.open()
            finally:
                drv.close(home=True)
            return self._say("home", "the robot went home")

    def _say(self, kind: str, message: str, **extra) -> str:
        if self.log is not None:
            self.log.write({"kind": kind, "message": message, **extra})
        return message

    def close(self) -> None:
        with self.lock:
            if self.running():
                self._stop_and_wait()


class ListenControl:
    """A desk's commands while the robot listens to audio (``listen --input-file`` or
    ``--device`` with ``--osc``): TAP puts the time it arrives (``time.monotonic()``) in
    ``taps``, the queue :meth:`melomotion.live.listen.LiveDance.tap` is fed from; STOP and HOME
    set ``stop``, which ends the listening as Ctrl-C does (the robot goes home); GO and RESUME
    have no cue to fire and are answered so."""

    def __init__(self, taps, stop: threading.Event, *, log=None):
        self.taps = taps
        self.stop_event = stop
        self.log = log

    def handle(self, command: str, cue: str | None, received: float | None = None) -> str:
        """Carry out a desk's command; returns a one-line answer (logged, but for a tap: the
        listener logs each tap it takes)."""
        if command == "tap":
            self.taps.put(time.monotonic())
            return "tap"
        if command in ("stop", "home"):
            self.stop_event.set()
            return self._say(command, "listening stopped: the robot goes home")
        if command in ("go", "resume"):
            return self._say("error", f"{command.upper()} {cue}: no cue list (listen --cues)")
        return f"unknown command {command!r}"

    def _say(self, kind: str, message: str) -> str:
        if self.log is not None:
            self.log.write({"kind": kind, "message": message})
        return message


def _from(perf, offset: float):
    """``perf`` from ``offset`` seconds on, shifted to start at 0 (for RESUME)."""
    from dataclasses import replace

    from ..performance import Performance

    cues = tuple(replace(c, t=c.t - offset) for c in perf.cues if c.t >= offset)
    src = dict(perf.source)
    if src.get("duration_s"):
        src["duration_s"] = max(0.0, float(src["duration_s"]) - offset)
    return Performance(perf.robot, perf.mode, perf.preset, cues, src, perf.parameters)


OSC_IN_FLIGHT = 8  # GO / RESUME messages handled at once; more are dropped (STOP, HOME never)


def serve_osc(control: ShowControl | ListenControl, host: str, port: int, allow=None):
    """An OSC server (UDP) on ``host:port`` driving ``control`` (a cue list's, or the
    listener's: :class:`ListenControl`); returns it (``serve_forever`` in a thread of the
    caller's choosing, ``shutdown`` to end).

    OSC has no login, and a GO moves the robot: only the desks in ``allow`` (their IP
    addresses; by default this machine's loopback only) are heard, as QLab's OSC access limits
    who may fire cues; a message from any other address is dropped before it is parsed, and
    the first from each is logged (``error``). At most ``OSC_IN_FLIGHT`` GO or RESUME messages
    are handled at once (each may wait for the running cue to stop and home), so a flood
    cannot pile up threads; STOP and HOME are always taken."""
    import ipaddress

    from pythonosc.dispatcher import Dispatcher
    from pythonosc.osc_server import ThreadingOSCUDPServer

    allowed = {ipaddress.ip_address(a) for a in allow} if allow else None
    refused: set[str] = set()
    slots = threading.BoundedSemaphore(OSC_IN_FLIGHT)

    def heard(address: str) -> bool:
        try:
            ip = ipaddress.ip_address(address)
        except ValueError:
            return False
        ip = getattr(ip, "ipv4_mapped", None) or ip
        return ip.is_loopback if allowed is None else ip in allowed

    class DeskServer(ThreadingOSCUDPServer):
        daemon_threads = True

        def verify_request(self, request, client_address):
            if not heard(client_address[0]):
                if client_address[0] not in refused and len(refused) < 64:
                    refused.add(client_address[0])
                    control._say("error", f"OSC from {client_address[0]} ignored: not a desk")
                return False
            data = request[0] if isinstance(request, tuple) else b""
            if data.startswith((b"/melomotion/stop", b"/melomotion/home")):
                return True
            if not slots.acquire(blocking=False):
                return False  # too many at once: dropped
            request_slots.add(id(request))
            return True

        def shutdown_request(self, request):
            if id(request) in request_slots:
                request_slots.discard(id(request))
                slots.release()
            super().shutdown_request(request)

    request_slots: set[int] = set()
    d = Dispatcher()

    def cue_of(args):
        return str(args[0]) if args else None

    d.map("/melomotion/go", lambda _a, *args: control.handle("go", cue_of(args)))
    d.map("/melomotion/resume", lambda _a, *args: control.handle("resume", cue_of(args)))
    d.map("/melomotion/stop", lambda _a, *args: control.handle("stop", None))
    d.map("/melomotion/home", lambda _a, *args: control.handle("home", None))
    d.map("/melomotion/tap", lambda _a, *args: control.handle("tap", None))
    return DeskServer((host, port), d)


def run_msc(control: ShowControl, port, *, device: int = 0x7F, stop=None) -> None:
    """Carry out the MSC messages arriving on a MIDI input ``port`` until ``stop`` is set."""
    from .midi import messages

    for stamp, msg in messages(port, stop):
        if msg.type != "sysex":
            continue
        parsed = parse_msc(msg.data, device)
        if parsed is not None:
            control.handle(parsed[0], parsed[1], stamp)
