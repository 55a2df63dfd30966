"""Running a show: plan, open the controller, start the music, dispatch every command on the
music's clock, and always end with the robot home and the port closed.

Ctrl-C, any error or a vanished port: the robot goes home slowly (where the port still works), the
port closes, and :class:`ShowError` carries a one-line reason; the command line exits non-zero.
"""

from __future__ import annotations

import math
import statistics
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from ..drivers.base import DriverError, ServoController
from ..errors import MelomotionError
from ..performance import Performance
from .clock import AudioClock, Clock, MonotonicClock, SimulatedClock
from .scheduler import Plan, plan_show


class ShowError(MelomotionError):
    """A show stopped before its end; ``code`` is the exit code (1 fault, 130 interrupted)."""

    def __init__(self, message: str, code: int = 1, log: ShowLog | None = None):
        super().__init__(message)
        self.code = code
        self.log = log


@dataclass(slots=True)
class ShowLog:
    plan: Plan
    sent: int = 0
    errors: list[float] = field(default_factory=list)  # actual - planned send time, seconds
    reason: str = "completed"
    driver_log: list[str] = field(default_factory=list)
    priority: str = "normal"  # the dispatch thread's scheduling: "realtime (SCHED_FIFO 50)" ...

    def stats(self) -> dict[str, float]:
        if not self.errors:
            return {"p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        e = sorted(abs(x) for x in self.errors)
        p99 = e[min(len(e) - 1, math.ceil(0.99 * len(e)) - 1)]
        return {"p50_ms": statistics.median(e) * 1e3, "p99_ms": p99 * 1e3, "max_ms": e[-1] * 1e3}


RT_PRIORITY = 50
SWITCH_INTERVAL_S = 0.0005  # during a show (Python's default is 5 ms)


_SHARED = {"users": 0, "switch": None}  # Realtime's process-wide settings, while any is on
_SHARED_LOCK = threading.Lock()


class Realtime:
    """While a show dispatches, its thread runs under the real-time FIFO scheduler where the OS
    allows it (Linux, root or CAP_SYS_NICE / an rtprio limit), so a busy machine cannot delay a
    command by a scheduler time slice; it sleeps between commands, so it takes no core from
    anything else. Restored afterwards. Where not allowed, the thread keeps normal priority and
    the log says so. While it dispatches, the interpreter's switch interval is 0.5 ms, so work in
    other threads of the process (the studio's server) gives the GIL back within that, and the
    objects alive at the start are frozen out of the garbage collector's passes (a full pass
    over a server's objects holds the GIL for tens of milliseconds; over the 70,000 objects of
    a process that had read a music21 score, 80 ms on this machine, which held a live MIDI
    note that long). The live loops that send at their moment (:func:`melomotion.live.run_midi`,
    :func:`melomotion.live.follow_clock`) run under it as a show does. The switch interval and
    the freeze are the process's: with several threads under it at once (``listen`` with live
    MIDI and show control), they stay until the last one leaves."""

    def __init__(self, enabled: bool = True):
        self.enabled = enabled
        self.label = "normal"
        self._old = None
        self._on = False

    def __enter__(self):
        import gc
        import os
        import sys

        if not self.enabled:
            return self
        with _SHARED_LOCK:
            if not _SHARED["users"]:
                # a thread that holds the GIL hands it over within 0.5 ms when the sender wakes
                _SHARED["switch"] = sys.getswitchinterval()
                sys.setswitchinterval(SWITCH_INTERVAL_S)
                gc.freeze()  # the cyclic collector's passes skip the objects alive now
            _SHARED["users"] += 1
            self._on = True
        if not hasattr(os, "sched_setscheduler"):
            return self
        try:
            self._old = (os.sched_getscheduler(0), os.sched_getparam(0))
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
            self.label = f"realtime (SCHED_FIFO {RT_PRIORITY})"
        except (OSError, AttributeError):
            self._old = None
        return self

    def __exit__(self, *exc):
        import gc
        import os
        import sys

        if self._on:
            self._on = False
            with _SHARED_LOCK:
                _SHARED["users"] -= 1
                if not _SHARED["users"]:
                    sys.setswitchinterval(_SHARED["switch"])
                    gc.unfreeze()
        if self._old is not None:
            try:
                os.sched_setscheduler(0, self._old[0], self._old[1])
            except OSError:  # pragma: no cover - restoring what we set cannot fail
                pass


def run_show(
    perf: Performance,
    make_driver: Callable[[], ServoController],
    *,
    clock: Clock | None = None,
    player=None,
    lead_mode: str | None = None,
    latency: float | None = None,
    progress: Callable[[ShowLog, int], None] | None = None,
    plan: Plan | None = None,
    stop=None,
    realtime: bool = True,
) -> ShowLog:
    """Play ``perf``; return its log. Raises :class:`ShowError` if it cannot finish.

    ``stop`` (a :class:`threading.Event`) ends the show early the same way Ctrl-C does: the robot
    goes home slowly and the port closes. ``realtime``: dispatch under the real-time scheduler
    where allowed (:class:`Realtime`); the bytes are all encoded before the show starts, so the
    loop only waits and writes.
    """
    if plan is None:
        plan = plan_show(perf, make_driver, lead_mode=lead_mode, latency=latency)
    driver = plan.encoder or make_driver()
    log = ShowLog(plan)
    start = -plan.preroll
    last = None
    try:
        try:
            driver.open()
        except DriverError as exc:
            raise ShowError(str(exc), 1, log) from None
        if clock is None:
            clock = AudioClock(player, start) if player is not None else MonotonicClock(start)
        clock.reset(start)
        started_audio = False
        with Realtime(realtime and not isinstance(clock, SimulatedClock)) as rt:
            log.priority = rt.label
            for k, d in enumerate(plan.dispatches):
                if player is not None and not started_audio and d.send_t >= 0:
                    player.start()
                    started_audio = True
                while stop is not None and d.send_t - clock.now() > 0.05:
                    if stop.is_set():
                        raise KeyboardInterrupt
                    clock.sleep_until(min(d.send_t, clock.now() + 0.05))
                if stop is not None and stop.is_set():
                    raise KeyboardInterrupt
                clock.sleep_until(d.send_t)
                log.errors.append(clock.now() - d.send_t)
                driver.write(d.data, d.send_t)
                last = d
                log.sent += 1
                if progress is not None:
                    progress(log, k)
        if player is not None and not started_audio:
            player.start()
        # the show lasts as long as the music: home only after the last cue has landed
        end = perf.duration_s
        if player is not None:
            while not player.done.is_set() and clock.now() < end + 1.0:
                clock.sleep_until(min(clock.now() + 0.05, end + 1.0))
        else:
            clock.sleep_until(max(end, plan.dispatches[-1].t if plan.dispatches else 0.0))
    except KeyboardInterrupt:
        log.reason = (
            "stopped: the robot went home"
            if stop is not None and stop.is_set()
            else "interrupted (Ctrl-C): the robot went home"
        )
        raise ShowError(log.reason, 130, log) from None
    except DriverError as exc:
        log.reason = str(exc)
        raise ShowError(f"show stopped: {exc}", 1, log) from None
    finally:
        if last is not None:
            driver.gate.position.update(last.positions)
        if player is not None:
            player.stop()
        driver.close(home=True)
        log.driver_log = list(driver.log)
    return log
