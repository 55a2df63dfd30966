"""The live log: JSON lines on one clock, so anyone can check what was heard against what was sent.

The first line states the clock: ``{"kind": "clock", "t0_unix": ..., "clock": "monotonic"}``, the
Unix time of the log's zero (the moment the input's first sample was taken in, or the first message
or cue arrived). Every later line has ``t``, seconds on that clock, and a ``kind``: ``note`` (a MIDI
note heard), ``onset`` (an onset heard in audio, with ``known``: when it could be known), ``pitch``
(the melody's pitch at that onset, MIDI number), ``beat`` (a predicted beat, its tempo, and whether
a move was sent for it), ``command`` (targets sent to the controller, with the bytes' count and,
listening, the beat it lands on, the beats it ``passed`` over and the share of its travel kept where
it was ``shortened``), ``tempo`` (a changed tempo heard in the intervals between onsets, told to the
tracker), ``sway`` (a slow move while the beat is lost), ``rest``, ``listening``, ``beat_lost``,
``beat_found``, ``level`` (each second of input: its loudest frame, ``peak_db`` dBFS; the level
the analysis takes, ``level_db``; with ``--auto-gain``, the ``gain_db`` it is heard with),
``dropped`` (input the sound card dropped, ``ms`` of it heard as silence), ``cue``
(a show-control cue fired), ``stop``, ``home``, ``error``.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path


class LiveLog:
    """A thread-safe JSON-lines writer; ``path=None`` keeps the records in memory only.

    ``tell``, if given, is called with each record after it is written (from the writer's
    thread): ``melomotion listen`` says what the robot does as it happens.

    The clock's zero is set once, by :meth:`zero`: a listener calls it when the input's first
    sample is taken in, so that every time it logs on the input's clock (an onset, a command's
    send time) is a time since ``t0_unix``. A log whose source sets none is zeroed by its first
    record (a MIDI note's arrival, a cue), and its records are stamped on that clock.
    """

    def __init__(self, path: str | Path | None = None, *, keep: bool = True, tell=None):
        self.t0: float | None = None  # time.monotonic() at the zero
        self.t0_unix: float | None = None
        self.lock = threading.Lock()
        self.records: list[dict] = []
        self.keep = keep
        self.file = open(path, "w", encoding="utf-8") if path is not None else None  # noqa: SIM115
        self.tell = tell  # called with each record as it is written (the CLI says some of them)

    def zero(self, at: float | None = None) -> None:
        """Set the clock's zero to ``at`` (a ``time.monotonic()`` reading; default: now) and
        write the clock line, unless it has been set already."""
        with self.lock:
            if self.t0 is not None:
                return
            mono = time.monotonic()
            self.t0 = mono if at is None else at
            self.t0_unix = time.time() - (mono - self.t0)
        self.write({"kind": "clock", "t0_unix": self.t0_unix, "clock": "monotonic"}, stamp=False)

    def now(self) -> float:
        if self.t0 is None:
            self.zero()
        return time.monotonic() - self.t0

    def write(self, record: dict, *, stamp: bool = True) -> dict:
        if self.t0 is None:
            self.zero()
        if stamp and "t" not in record:
            record = {"t": round(self.now(), 6), **record}
        with self.lock:
            if self.keep:
                self.records.append(record)
            if self.file is not None:
                self.file.write(json.dumps(record) + "\n")
                self.file.flush()
        if self.tell is not None:
            self.tell(record)
        return record

    def close(self) -> None:
        with self.lock:
            if self.file is not None:
                self.file.close()
                self.file = None
