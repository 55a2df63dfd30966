"""Live MIDI in: notes from a keyboard or a DAW move the robot as they are played.

The thesis's Free mode (section 5.3.3) on the live note stream, the lowest-latency path: each
note-on becomes one command the moment it arrives (on a controller without speed commands, a
ramp of frames whose first leaves at once: :func:`run_midi`). Its displacement is the thesis's
eq. 5.14 with what has been heard:
``Pos = |pitch - basenote| / (|highest - basenote| + 1) * maxrange`` where ``highest`` is the
pitch farthest from the base note among the notes of the last ``window_s``
(the thesis takes the beat's notes; a live stream has no beat grid yet); the joints the robot
marks for dance move by it away from home in their allowed direction, ``both`` joints alternating
(the first note adds), clamped to the limits as in :func:`melomotion.choreography.free.dance`.
The acceleration, which the thesis takes from the note's duration (unknown at note-on), comes from
the velocity: ``velocity / 127 * max_acc``. Notes closer than ``min_gap_s`` to the last command
are folded into the next one (a chord is one move; the wire is not flooded).

Deviation from the thesis, stated: the event is the note-on, not the earliest note of a beat, and
``Acc`` comes from the velocity, because neither the beat nor the duration is known yet when a
live note starts.
"""

from __future__ import annotations

import queue
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

BASENOTE = 60
MAX_ACC = 30.0  # the thesis's max_acc (ASC16 units)


@contextmanager
def quiet_stderr():
    """The process's standard error (file descriptor 2) sent to /dev/null for the block: ALSA's
    C library writes to it directly, past Python's ``sys.stderr``."""
    import os
    import sys

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no descriptor 2 (a service): nothing to quiet
        yield
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(null, 2)
        finally:
            os.close(null)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def list_midi_inputs() -> list[str]:
    """This machine's MIDI input ports (mido's rtmidi backend), by the names ``listen
    --midi-in``, ``--tap-midi`` and ``--msc-in`` take; a one-line
    :class:`~melomotion.errors.InputError` where none can be listed (no mido or python-rtmidi,
    or no ALSA sequencer: a machine without ``/dev/snd/seq``)."""
    from ..errors import InputError

    try:
        import mido
    except ImportError:
        raise InputError(
            None, "live MIDI needs mido and python-rtmidi: pip install 'melomotion[live]'"
        ) from None
    try:
        with quiet_stderr():  # libasound prints its own line where there is no sequencer
            return [str(n) for n in mido.get_input_names()]
    except Exception as exc:  # noqa: BLE001 - rtmidi raises its own kinds; one line
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(None, f"cannot list the MIDI inputs: {text}") from None


def midi_inputs_said(most: int = 4) -> str:
    """The MIDI inputs there are, for an error's line (the first ``most``); ``""`` where none
    can be listed (the error being said is then the reason)."""
    try:
        found = list_midi_inputs()
    except Exception:  # noqa: BLE001 - InputError, or anything rtmidi raises
        return ""
    if not found:
        return "this machine has no MIDI input"
    more = f" and {len(found) - most} more" if len(found) > most else ""
    return f"the MIDI inputs: {', '.join(map(repr, found[:most]))}{more}"


class QueuePort:
    """An in-process MIDI input port (``mido`` messages through a queue), for rehearsal and tests;
    :meth:`send` stamps each message with ``time.perf_counter()`` as it goes in."""

    name = "in-process"

    def __init__(self):
        self.q: queue.Queue = queue.Queue()
        self.closed = False

    def send(self, msg) -> None:
        self.q.put((time.perf_counter(), msg))

    def receive(self, timeout: float | None = None):
        try:
            return self.q.get(timeout=timeout)
        except queue.Empty:
            return None

    def close(self) -> None:
        self.closed = True


@dataclass
class LiveNotes:
    """The thesis's Free-mode rules on a live note stream (module docstring)."""

    robot: object
    maxrange_deg: float = 60.0
    window_s: float = 0.5
    min_gap_s: float = 0.06
    recent: list = field(default_factory=list)  # (t, pitch)
    count: int = 0
    last_t: float = -1e9

    def __post_init__(self):
        from ..choreography.free import _SIGN, _thesis_target
        from ..drivers.base import Command

        self._sign, self._target, self._command = _SIGN, _thesis_target, Command
        self.joints = list(self.robot.dance_joints)
        if not self.joints:
            from ..errors import InputError

            raise InputError(None, f"robot {self.robot.name!r} marks no joint for dance")

    def note_on(self, t: float, pitch: int, velocity: int):
        """The command for a note-on at ``t`` (s), or ``None`` when it folds into the last one."""
        self.recent = [(a, p) for a, p in self.recent if t - a <= self.window_s]
        self.recent.append((t, pitch))
        if t - self.last_t < self.min_gap_s:
            return None
        far = max(abs(p - BASENOTE) for _, p in self.recent)
        pos = abs(pitch - BASENOTE) / (far + 1) * self.maxrange_deg
        both = 1 if self.count % 2 == 0 else -1
        targets = {
            j.name: self._target(j, j.home + self._sign.get(j.directions, both) * pos)
            for j in self.joints
        }
        self.count += 1
        self.last_t = t
        acc = max(1.0, velocity / 127 * MAX_ACC)
        return self._command(t, targets, None, acc)


def run_midi(
    port, driver, *, log=None, stop: threading.Event | None = None, rules=None, ready=None
):
    """Drive ``driver`` (open) from ``port`` until ``stop`` is set or the port closes.

    ``port``: a ``mido`` input port or a :class:`QueuePort`. Returns the per-note latencies (s) from
    the message's arrival (its stamp for a :class:`QueuePort`, else the moment it was read) to the
    return of the serial write of its command. ``ready`` (an event) is set once it listens.

    On a controller without speed commands (the ASC16, the RCB-1) a note's move is a ramp of
    frames along its trapezoid from where the last frame sent put the joints, as ``play`` sends
    a move there (:func:`melomotion.motion.commanded.move_ramp`): the first frame leaves at
    once, the others at their times, and the next note's ramp replaces the frames not yet sent,
    going on from where the ramp before has the joints and how fast (until December 2026 it
    started from rest at the last frame sent, and the servos fell a little further behind a
    line of notes at each: 0.235 s after the last of eight, 80 ms apart and 7 degrees each, on
    the AL5A's shoulder; now 0.12 s).
    Until December 2026 a note was one frame there: a step the servo ran at its own speed, cut
    by the gate to what the limit allows since the note before, so the pose was often not
    reached (48 of a chorale's notes, 70 ms apart in phrases of eight: steps of up to 56 degrees
    on the AL5A's ASC16 and 61 on the KHR-1's RCB-1, 93 and 107 joint steps cut; now at most
    6.4 and 10 degrees a frame, none cut, the first frame on the wire 1.6 and 2.2 ms p99 after
    its note). The first frame leaves before the rest of the ramp is planned
    (``move_ramp``'s ``first_only``). Where the port closes the last ramp is sent to its end;
    STOP drops it. The loop runs as a show dispatches (:class:`melomotion.show.runner.Realtime`:
    the real-time scheduler where allowed, the objects alive at its start frozen out of the
    garbage collector's passes; a full pass held a note 80 ms).
    """
    from ..drivers.base import Command
    from ..motion.commanded import move_ramp
    from ..show.runner import Realtime

    rules = rules or LiveNotes(driver.robot)
    caps = driver.capabilities()
    latencies: list[float] = []
    pending: list = []  # a ramp's frames still to leave: (perf_counter s, Command)
    flight = None  # the last ramp sent (its profiles), for the next note's to take over from
    t0 = time.perf_counter()

    def due(until: float) -> None:
        while pending and pending[0][0] <= until:
            driver.send(pending.pop(0)[1])

    with Realtime():  # as a show dispatches: no collector pass or time slice holds a note
        if ready is not None:
            ready.set()
        while stop is None or not stop.is_set():
            wait = 0.05 if not pending else max(0.0, min(0.05, pending[0][0] - time.perf_counter()))
            got = _receive(port, wait)
            due(time.perf_counter() + 0.0005)
            if got is None:
                if getattr(port, "closed", False):
                    break
                continue
            stamp, msg = got
            if msg.type != "note_on" or msg.velocity == 0:
                continue
            t = stamp - t0
            cmd = rules.note_on(t, msg.note, msg.velocity)
            if log is not None:
                log.write({"kind": "note", "pitch": msg.note, "velocity": msg.velocity})
            if cmd is None:
                continue
            n = driver.bytes_sent
            frames = 1
            if caps.speed:
                driver.send(cmd)
                done = time.perf_counter()
                end = {k: v for k, v in driver.gate.position.items() if k in cmd.targets}
            else:
                pending.clear()  # the frames of the move before, not yet sent: this one takes over
                now = time.perf_counter() - t0
                targets = {k: v for k, v in cmd.targets.items() if k in driver.driven}
                depart = now + caps.tx_expected(targets, cmd.acceleration) + caps.latency
                pose, velocity = dict(driver.gate.position), None
                if flight is not None and depart < flight.end:  # from where it is, how fast
                    on, velocity = flight.state(depart)
                    pose.update(on)
                ramp = move_ramp(
                    driver.robot,
                    caps,
                    pose,
                    targets,
                    depart,
                    wire_free=now,
                    acceleration=cmd.acceleration,
                    velocity=velocity,
                    first_only=True,
                )
                sp = ramp[0]
                driver.send(Command(sp.send_t, sp.targets, None, sp.acceleration))
                done = time.perf_counter()  # the first frame has gone: the rest is planned now
                flight = ramp.complete()
                frames = len(ramp)
                rest = [Command(sp.send_t, sp.targets, None, sp.acceleration) for sp in ramp[1:]]
                pending.extend((t0 + c.t, c) for c in rest)
                end = ramp[-1].targets  # where the ramp ends (the gate has seen its first frame)
            latencies.append(done - stamp)
            if log is not None:
                log.write(
                    {
                        "kind": "command",
                        "targets": {k: round(v, 3) for k, v in end.items()},
                        "bytes": driver.bytes_sent - n,
                        "latency_ms": round((done - stamp) * 1e3, 3),
                        **({"frames": frames} if frames > 1 else {}),
                    }
                )
        while pending and (stop is None or not stop.is_set()):  # the port has closed: the last
            wait = max(0.0, pending[0][0] - time.perf_counter())  # move to its end, unless STOP
            if stop.wait(wait) if stop is not None else time.sleep(wait):
                break
            due(time.perf_counter() + 0.0005)
    return latencies


def messages(port, stop: threading.Event | None = None):
    """``(arrival stamp, message)`` from ``port`` until ``stop`` is set or the port closes."""
    while stop is None or not stop.is_set():
        got = _receive(port)
        if got is not None:
            yield got
        elif getattr(port, "closed", False):
            return


def _receive(port, timeout: float = 0.05):
    """(arrival stamp, message) from a port, waiting at most ``timeout`` (s), or ``None``; a
    mido port is polled, its message stamped as it is taken."""
    if isinstance(port, QueuePort):
        return port.receive(timeout=timeout)
    msg = port.poll()
    if msg is None:
        time.sleep(min(0.0005, timeout))
        return None
    return time.perf_counter(), msg


def run_taps(port, taps, stop: threading.Event | None = None) -> None:
    """A MIDI input as a tap-tempo key (``listen --tap-midi``): each note-on (a pad, a key) and
    each press of a controller (a foot switch or sustain pedal: its value crossing 64 upward)
    puts its arrival, on ``time.monotonic()``'s clock, in the queue ``taps``
    (:meth:`melomotion.live.listen.LiveDance.tap`), until ``stop`` is set or the port closes;
    note-offs, releases and every other message are no taps."""
    down: dict[tuple[int, int], bool] = {}  # (channel, controller) -> pressed
    for stamp, msg in messages(port, stop):
        if msg.type == "note_on" and msg.velocity > 0:
            pass
        elif msg.type == "control_change":
            key, pressed = (msg.channel, msg.control), msg.value >= 64
            was = down.get(key, False)
            down[key] = pressed
            if not pressed or was:
                continue
        else:
            continue
        taps.put(time.monotonic() - max(0.0, time.perf_counter() - stamp))
