"""Live drive: the editor's joint sliders move a controller in real time.

A drive session holds one open driver (``sim``, or a serial controller on a device port). Each
pose the page sends passes the driver's safety gate like any show command: targets clamped to the
joint limits, speeds capped at the joint's speed limit, and on protocols without speed control the
step cut to what the limit allows since the last command. Poses go out at most every
:data:`MIN_PERIOD_S` (a faster one waits its turn); a session that hears nothing for
:data:`IDLE_S` goes home and closes. STOP ends it the same way, and a show cannot start while a
session is open (nor a session while a show plays).

The reported pose is the controller's: for ``sim`` the simulated servo angles at this moment
(each move runs at its commanded speed), for a serial controller the last commanded targets.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections import deque

from ..errors import InputError
from ..live.log import LiveLog

MIN_PERIOD_S = 0.02  # 50 poses a second at most
IDLE_S = 120.0
LEVEL_KEYS = ("peak_db", "level_db", "gain_db")  # a level record's figures the panel shows


class DriveSession:
    def __init__(self, robot, driver_cls, port: str | None, baud: int | None):
        self.robot = robot
        self.lock = threading.Lock()
        self.driver = driver_cls(robot, port, baud=baud)
        self.driver.open()
        self.t0 = time.monotonic()
        self.last = -MIN_PERIOD_S
        self.sent = 0
        self.closed = False

    def now(self) -> float:
        return time.monotonic() - self.t0

    def move(self, pose) -> dict:
        """Send ``pose`` ({joint: degrees}) now; the reported pose comes back."""
        from ..drivers.base import Command

        if not isinstance(pose, dict) or not pose or len(pose) > 64:
            raise InputError(None, "pose must be an object {joint: degrees}")
        names = set(self.robot.joint_names)
        for name, v in pose.items():
            if name not in names:
                raise InputError(None, f"robot {self.robot.name!r} has no joint {name!r}")
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(None, f"{name}: {v!r} is not a finite number of degrees")
        with self.lock:
            if self.closed:
                raise InputError(None, "the drive session is closed; connect again")
            wait = MIN_PERIOD_S - (self.now() - self.last)
            if wait > 0:
                time.sleep(wait)
            t = self.now()
            targets = {k: float(v) for k, v in pose.items() if k in self.driver.driven}
            if targets:
                self.driver.send(Command(t, targets))
                self.sent += 1
            self.last = t
            return self.report_locked()

    def report_locked(self) -> dict:
        t = self.now()
        if hasattr(self.driver, "position"):
            pose = {j: round(self.driver.position(j, t), 3) for j in self.robot.joint_names}
        else:
            pose = {j: round(v, 3) for j, v in self.driver.gate.position.items()}
        return {
            "state": "closed" if self.closed else "driving",
            "driver": self.driver.name,
            "t": round(t, 3),
            "pose": pose,
            "sent": self.sent,
            "clamped": self.driver.gate.report.clamped,
            "step_limited": self.driver.gate.report.step_limited,
        }

    def report(self) -> dict:
        with self.lock:
            if not self.closed and self.now() - self.last > IDLE_S:
                self._close_locked()
            return self.report_locked()

    def _close_locked(self) -> None:
        if not self.closed:
            self.closed = True
            self.driver.close(home=True)

    def close(self) -> dict:
        with self.lock:
            self._close_locked()
            return self.report_locked()


class PanelLog(LiveLog):
    """The Listen panel's log: the figures its status shows, kept up to date as each record is
    written, not the records themselves (``keep``: those too, for a test). A sound card heard
    through a two-hour show writes some 15 records a second; a status walking them all would
    grow with the show, on the studio's event loop, and so would the memory they take. The
    panel's status needs only counts, the last moves' beats, the pose they left and the last
    things said."""

    BEATS = 9  # the last moves' beats: the tempo shown is their intervals' median
    SAID = 5

    def __init__(self, home: dict[str, float], keep: bool = False):
        super().__init__(keep=keep)
        self.counts: dict[str, int] = {}
        self.beats: deque[float] = deque(maxlen=self.BEATS)
        self.said: deque[dict] = deque(maxlen=self.SAID)
        self.pose = dict(home)  # the last target each joint was sent on a beat
        self.tapped_bpm: float | None = None
        self.pitch: float | None = None
        self.level: dict | None = None  # the last second's level record (LiveDance._say_level)
        self.loudest_db: float | None = None  # the loudest second's peak so far

    def write(self, record: dict, *, stamp: bool = True) -> dict:
        record = super().write(record, stamp=stamp)
        kind = record.get("kind")
        with self.lock:
            self.counts[kind] = self.counts.get(kind, 0) + 1
            if kind == "command":
                self.beats.append(record["beat"])
                self.pose.update(record["targets"])
            elif kind == "tap" and "bpm" in record:
                self.tapped_bpm = record["bpm"]
            elif kind == "pitch":
                self.pitch = record["pitch"]
            elif kind == "level":
                self.level = {k: record[k] for k in LEVEL_KEYS if k in record}
                peak = record["peak_db"]
                self.loudest_db = peak if self.loudest_db is None else max(self.loudest_db, peak)
            elif kind in ("rest", "beat_lost", "beat_found", "count_in"):
                said = {"t": record["t"], "kind": kind}
                if "reason" in record:
                    said["reason"] = record["reason"]
                if kind == "beat_lost" and "pulse" in record:  # no steady pulse (applause)
                    said["pulse"] = record["pulse"]
                if kind == "count_in":  # the downbeat counted in, or missed
                    said["downbeat"] = record.get("downbeat", record.get("missed"))
                    said["missed"] = "missed" in record
                self.said.append(said)
        return record

    def summary(self) -> dict:
        """A copy of the figures, taken under the log's lock (the listener writes from its own
        thread)."""
        with self.lock:
            return {
                "counts": dict(self.counts),
                "beats": list(self.beats),
                "said": list(self.said),
                "pose": dict(self.pose),
                "tapped_bpm": self.tapped_bpm,
                "pitch": self.pitch,
                "level": None if self.level is None else dict(self.level),
                "loudest_db": self.loudest_db,
            }


class ListenSession:
    """The studio's Listen panel: a song from the library heard live (streamed at real-time pace
    through :func:`melomotion.live.listen.listen_file`, the same path as ``melomotion listen
    --input-file``), or a sound-card input (``device``, ``channel``: :func:`melomotion.live.
    listen.listen_device`, as ``melomotion listen --device``), the robot dancing on the predicted
    beats. STOP ends it (home, closed)."""

    def __init__(
        self,
        robot,
        driver_cls,
        port,
        baud,
        wav: str | None,
        device=None,
        channel=1,
        tempo=None,
        count_in=0,
        idle="none",
        auto_gain=False,
    ):
        self.robot = robot
        self.driver = driver_cls(robot, port, baud=baud)
        self.driver.open()
        self.stop_event = threading.Event()
        self.log = PanelLog(robot.home)
        self.error: str | None = None
        self.t0 = time.monotonic()
        self.source = (wav, device, channel)
        self.tempo = tempo  # given (bpm): listen --tempo
        self.count_in = count_in  # beats tapped before the music: listen --count-in
        self.idle = idle  # at rest: listen --idle
        self.auto_gain = auto_gain  # heard at one level: listen --auto-gain
        # to the listener
        self.options = {"tempo": tempo, "count_in": count_in, "idle": idle, "auto_gain": auto_gain}
        self.taps: queue.SimpleQueue = queue.SimpleQueue()  # the Tap button's: listen --tap
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        from ..live.listen import listen_device, listen_file

        wav, device, channel = self.source
        try:
            if wav is not None:
                listen_file(
                    wav,
                    self.driver,
                    log=self.log,
                    pace=1.0,
                    stop=self.stop_event,
                    taps=self.taps,
                    **self.options,
                )
            else:
                listen_device(
                    self.driver,
                    device=device,
                    channel=channel,
                    log=self.log,
                    stop=self.stop_event,
                    taps=self.taps,
                    **self.options,
                )
        except Exception as exc:  # noqa: BLE001 - said in the status, one line
            self.error = f"{type(exc).__name__}: {exc}".splitlines()[0]
        finally:
            self.driver.close(home=True)

    @property
    def closed(self) -> bool:
        return not self.thread.is_alive()

    def tap(self) -> dict:
        """The Tap button: a beat tapped now (as ``listen --tap``'s Enter); the report."""
        self.taps.put(time.monotonic())
        return self.report()

    def report(self) -> dict:
        """The panel's status, from :class:`PanelLog`'s running figures: as cheap an hour into a
        show as at its start."""
        from ..live.listen import quiet_input
        from ..music.tracks import note_name

        got = self.log.summary()
        counts, beats = got["counts"], got["beats"]
        gaps = sorted(b - a for a, b in zip(beats, beats[1:], strict=False))
        tempo = 60.0 / gaps[len(gaps) // 2] if gaps else None
        # on the input's clock, as the beats are (the log's zero: its first sample taken in)
        t = time.monotonic() - (self.log.t0 if self.log.t0 is not None else self.t0)
        pitch = got["pitch"]
        loudest = got["loudest_db"]
        return {
            "state": "listening" if not self.closed else ("failed" if self.error else "done"),
            "t": round(t, 3),
            "moves": counts.get("command", 0),
            "tempo_bpm": None if tempo is None else round(tempo, 1),
            "tempo_given": self.tempo,
            "count_in": self.count_in,
            "idle": self.idle,
            "breaths": counts.get("breath", 0),
            "taps": counts.get("tap", 0),
            "tempo_tapped": got["tapped_bpm"],
            "beats": [round(b, 3) for b in beats],
            "onsets": counts.get("onset", 0),
            "pitch": None if pitch is None else note_name(round(pitch)),
            "pose": {k: round(v, 3) for k, v in got["pose"].items()},
            "sways": counts.get("sway", 0),
            # the input's level (its last second's; melomotion listen says it at the end)
            "level": got["level"],
            "loudest_db": loudest,
            "auto_gain": self.auto_gain,
            "quiet": quiet_input(counts.get("level", 0), loudest),  # raise the gain
            "said": got["said"],
            "error": self.error,
        }

    def close(self) -> dict:
        self.stop_event.set()
        self.thread.join(timeout=10)
        return self.report()
