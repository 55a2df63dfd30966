"""Emulator base and the pseudo-terminal link that puts one behind a real serial device path."""

from __future__ import annotations

import os
import threading
import time

from ...robots import Robot


class Emulator:
    """Decodes bytes into commands; subclasses implement :meth:`parse`.

    ``received`` lists ``(key, value)`` in arrival order (key: the channel or servo id, value in the
    controller's units); ``malformed`` lists what was rejected; servo motion is simulated per key
    with the speed limit of the joint on that channel.
    """

    controller = ""

    def __init__(self, robot: Robot | None = None, *, garbage: bool = False):
        self.buffer = bytearray()
        self.received: list[tuple[object, float]] = []
        self.settings: list[tuple[str, object, float]] = []  # (what, key, value): speeds, accels
        self.malformed: list[str] = []
        self.garbage = garbage  # answer every request with nonsense (fault tests)
        self.lock = threading.Lock()
        self._servo: dict[object, list[float]] = {}  # key -> [position, target, t_last]
        self._speed: dict[object, float] = {}
        if robot is not None:
            for j in robot.joints:
                cal = j.controllers.get(self.controller)
                if cal is not None:
                    key = self.key_of(cal)
                    home = cal.to_units(j.home)
                    self._servo[key] = [home, home, time.monotonic()]
                    self._speed[key] = j.max_speed_dps * abs(cal.per_degree)  # units/s

    @staticmethod
    def key_of(cal) -> object:
        return cal.channel

    def feed(self, data: bytes) -> bytes:
        """Take bytes from the wire; return the controller's replies."""
        with self.lock:
            self.buffer += data
            return self.parse()

    def parse(self) -> bytes:  # pragma: no cover - abstract
        raise NotImplementedError

    def target(self, key, value: float) -> None:
        now = time.monotonic()
        self.received.append((key, value))
        if key in self._servo:
            self._servo[key] = [self.position(key, now), value, now]
        else:
            self._servo[key] = [value, value, now]

    def position(self, key, now: float | None = None) -> float:
        """The simulated servo position (controller units), moving at the joint's speed limit."""
        now = time.monotonic() if now is None else now
        pos, tgt, last = self._servo[key]
        step = self._speed.get(key, float("inf")) * max(now - last, 0.0)
        return tgt if abs(tgt - pos) <= step else pos + step * (1 if tgt > pos else -1)

    def targets_by_key(self) -> dict[object, list[float]]:
        out: dict[object, list[float]] = {}
        for k, v in self.received:
            out.setdefault(k, []).append(v)
        return out


class EmulatorPort:
    """A serial port in memory whose far end is ``emulator``: what a driver writes is decoded at
    once, what the emulator answers is read back. For driving a real driver against an emulator
    without a pseudo-terminal (tests, benchmarks); pass it as the driver's ``serial``.
    :meth:`written` is told, after each write, the bytes and what the emulator decoded from
    them (new targets, new settings); a subclass records what it needs there."""

    def __init__(self, emulator: Emulator):
        self.emu = emulator
        self.replies = bytearray()

    def write(self, data) -> int:
        n_rx, n_set = len(self.emu.received), len(self.emu.settings)
        self.replies += self.emu.feed(bytes(data))
        self.written(bytes(data), self.emu.received[n_rx:], self.emu.settings[n_set:])
        return len(data)

    def written(self, data: bytes, received: list, settings: list) -> None:
        """Called after each write (nothing by default)."""

    def read(self, n: int) -> bytes:
        out = bytes(self.replies[:n])
        del self.replies[:n]
        return out

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


class PtyLink:
    """Serve an emulator on a pseudo-terminal pair: pyserial opens :attr:`port`, the emulator
    reads the other end in a thread. ``close()`` makes the port vanish (fault tests)."""

    def __init__(self, emulator: Emulator):
        import tty

        self.emulator = emulator
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tty.setraw(self.master)
        self.port = os.ttyname(self.slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self.bytes_in = 0

    def __enter__(self) -> PtyLink:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _serve(self) -> None:
        import select

        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.master], [], [], 0.02)
                if not ready:
                    continue
                data = os.read(self.master, 4096)
            except OSError:
                return
            if not data:
                return
            self.bytes_in += len(data)
            reply = self.emulator.feed(data)
            if reply:
                try:
                    os.write(self.master, reply)
                except OSError:
                    return

    def wait_idle(self, seconds: float = 0.3) -> None:
        """Wait until the emulator has read everything written so far."""
        deadline = time.monotonic() + seconds
        last = -1
        while time.monotonic() < deadline:
            if self.bytes_in == last:
                break
            last = self.bytes_in
            time.sleep(0.03)

    def close(self) -> None:
        self._stop.set()
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if self._thread.is_alive():
            self._thread.join(timeout=1)
