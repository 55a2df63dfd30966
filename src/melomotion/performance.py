"""The Performance: timed cues per joint, the artefact every later stage reads.

File format (JSON, ``"format": "melomotion-performance"``, ``"version": 1``)::

    {"format": "melomotion-performance", "version": 1,
     "robot": "al5a", "mode": "dance", "preset": "thesis",
     "source": {"path": "song.mid", "sha256": "...", "track": 0, "duration_s": 12.3,
                "tempo_bpm": null},
     "joints": ["base", "shoulder", "elbow", "head"],
     "cues": [{"t": 1.9948, "targets": {"base": 43.89, ...}, "acceleration": 44.375,
               "speed": null, "duration": null,
               "cause": {"kind": "note", "tick": 1532, "pitch": 92, "velocity": 110}}],
     "parameters": {...},
     "robot_model": {...the whole robot description...}}

``t`` is seconds from the start of the music, targets are degrees (only the joints a cue moves),
``acceleration`` is in ASC16 units (drivers convert), ``cause`` explains the cue. The file embeds
the robot description (``robot_model``) so that export, plot and play never depend on finding the
same robot file again and can check every target against the limits it was made for.

Constructing a :class:`Performance` enforces the safety rules: cues sorted by time, finite numbers,
known joints, every target inside its joint's limits. A file that breaks them does not load.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._io import atomic_write_text
from .errors import PerformanceError, RobotError
from .robots import Robot, robot_from_dict

FORMAT = "melomotion-performance"
MAX_PERFORMANCE_BYTES = 256 * 2**20
VERSION = 1


@dataclass(frozen=True, slots=True)
class Cue:
    """One timed command: move these joints to these angles (degrees) at time ``t`` (seconds)."""

    t: float
    targets: dict[str, float]
    acceleration: float | None = None
    speed: float | None = None
    duration: float | None = None
    cause: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "targets": dict(self.targets),
            "acceleration": self.acceleration,
            "speed": self.speed,
            "duration": self.duration,
            "cause": dict(self.cause),
        }


@dataclass(frozen=True, slots=True)
class Performance:
    """A robot's performance of a song: its cues, and where they came from."""

    robot: Robot
    mode: str
    preset: str
    cues: tuple[Cue, ...]
    source: dict[str, Any] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_cues(self.robot, self.cues)

    @property
    def joints(self) -> list[str]:
        return self.robot.joint_names

    @property
    def duration_s(self) -> float:
        end = self.cues[-1].t if self.cues else 0.0
        return max(end, float(self.source.get("duration_s") or 0.0))

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "robot": self.robot.name,
            "mode": self.mode,
            "preset": self.preset,
            "source": dict(self.source),
            "joints": self.joints,
            "cues": [c.to_dict() for c in self.cues],
            "parameters": dict(self.parameters),
            "robot_model": self.robot.model_dump(mode="json"),
        }

    def to_json(self) -> str:
        """The file's text: the header indented, one cue per line (so a diff shows the cues that
        changed; and encoded by the C encoder, which ``indent`` would disable)."""
        d = self.to_dict()
        cues = d.pop("cues")
        head = json.dumps({**d, "cues": []}, indent=1, allow_nan=False)
        enc = json.JSONEncoder(allow_nan=False, separators=(", ", ": "))
        # one call of the C encoder for all cues, cut where one cue ends and the next begins:
        # every cue starts with its "t" key, and a '{"t": ' inside a string would be escaped;
        # if a cause holds a nested object of that shape too, the count tells, and each cue is
        # encoded on its own instead
        parts = enc.encode(cues)[1:-1].split(', {"t": ') if cues else []
        if len(parts) == len(cues):
            lines = ',\n  {"t": '.join(parts)
        else:
            lines = ",\n  ".join(enc.encode(c) for c in cues)
        body = f"[\n  {lines}\n ]" if cues else "[]"
        return head.replace('"cues": []', f'"cues": {body}', 1) + "\n"

    def save(self, path: str | os.PathLike) -> Path:
        """Write the performance file atomically (no partial file on failure)."""
        return atomic_write_text(path, self.to_json())


def check_cues(robot: Robot, cues: tuple[Cue, ...], source: str | None = None) -> None:
    """The safety rules every performance obeys; :class:`PerformanceError` on the first breach."""
    limits = {j.name: (j.min, j.max) for j in robot.joints}
    last = -math.inf
    for i, cue in enumerate(cues):
        if (
            isinstance(cue.t, bool)
            or not isinstance(cue.t, int | float)
            or not math.isfinite(cue.t)
            or cue.t < 0
        ):
            raise PerformanceError(source, f"cue {i}: time {cue.t!r} must be a finite number >= 0")
        if cue.t < last:
            raise PerformanceError(
                source, f"cue {i}: time {cue.t:g} s comes before the previous cue ({last:g} s)"
            )
        last = cue.t
        for name, value in cue.targets.items():
            lim = limits.get(name)
            if lim is None:
                raise PerformanceError(
                    source, f"cue {i}: robot {robot.name!r} has no joint {name!r}"
                )
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise PerformanceError(
                    source, f"cue {i}: target {name}={value!r} is not a finite number"
                )
            if not lim[0] - 1e-9 <= value <= lim[1] + 1e-9:
                raise PerformanceError(
                    source,
                    f"cue {i} at {cue.t:g} s: {name} target {value:g} degrees is outside its "
                    "limits "
                    f"{lim[0]:g}..{lim[1]:g}",
                )
        for key in ("acceleration", "speed", "duration"):
            v = getattr(cue, key)
            if v is not None and (not isinstance(v, int | float) or not math.isfinite(v) or v < 0):
                raise PerformanceError(
                    source, f"cue {i}: {key} {v!r} must be a number >= 0 or null"
                )


def performance_from_dict(data: Any, source: str | None = None) -> Performance:
    """Validate a parsed performance file; raise :class:`PerformanceError` naming the problem."""
    if not isinstance(data, dict):
        raise PerformanceError(source, "not a melomotion performance (expected a JSON object)")
    if data.get("format") != FORMAT:
        raise PerformanceError(
            source, f"not a melomotion performance (format is {data.get('format')!r})"
        )
    if data.get("version") != VERSION:
        raise PerformanceError(
            source,
            f"performance version {data.get('version')!r} is not supported (expected {VERSION})",
        )
    for key, kind in (
        ("robot", str),
        ("mode", str),
        ("preset", str),
        ("cues", list),
        ("joints", list),
        ("robot_model", dict),
    ):
        if not isinstance(data.get(key), kind):
            raise PerformanceError(source, f"field {key!r} is missing or not a {kind.__name__}")
    try:
        robot = robot_from_dict(data["robot_model"])
    except RobotError as exc:
        raise PerformanceError(source, f"robot_model: {exc.problem}") from None
    if robot.name != data["robot"]:
        raise PerformanceError(
            source, f"robot {data['robot']!r} does not match robot_model {robot.name!r}"
        )
    if data["joints"] != robot.joint_names:
        raise PerformanceError(source, "field 'joints' does not match the robot's joints")
    cues = []
    for i, c in enumerate(data["cues"]):
        if not isinstance(c, dict) or not isinstance(c.get("targets"), dict) or "t" not in c:
            raise PerformanceError(source, f"cue {i} needs 't' and a 'targets' object")
        unknown = set(c) - {"t", "targets", "acceleration", "speed", "duration", "cause"}
        if unknown:
            raise PerformanceError(source, f"cue {i} has unknown fields {sorted(unknown)}")
        cause = c.get("cause") or {}
        if not isinstance(cause, dict):
            raise PerformanceError(source, f"cue {i}: 'cause' must be an object")
        cues.append(
            Cue(
                c["t"],
                dict(c["targets"]),
                c.get("acceleration"),
                c.get("speed"),
                c.get("duration"),
                dict(cause),
            )
        )
    cues_t = tuple(cues)
    check_cues(robot, cues_t, source)
    source_info = data.get("source") or {}
    params = data.get("parameters") or {}
    if not isinstance(source_info, dict) or not isinstance(params, dict):
        raise PerformanceError(source, "'source' and 'parameters' must be objects")
    try:
        return Performance(robot, data["mode"], data["preset"], cues_t, source_info, params)
    except PerformanceError as exc:
        raise PerformanceError(source, exc.problem) from None


def _song_kind(head: bytes) -> str | None:
    """What a file is, when it is a song rather than a performance."""
    if head.startswith((b"MThd", b"RIFF")) and head[8:12] != b"WAVE":
        return "a MIDI file"
    if head.lstrip().startswith(b"<muse") or head.lstrip().startswith(b"<?xml"):
        return "a MusE project"
    if head.startswith((b"fLaC", b"OggS", b"ID3", b"\xff\xfb")) or head[8:12] == b"WAVE":
        return "a recording"
    return None


def load_performance(path: str | os.PathLike) -> Performance:
    """Read and validate a performance file."""
    from ._io import read_capped

    p = Path(path)
    raw = read_capped(p, MAX_PERFORMANCE_BYTES, "a performance file", PerformanceError)
    kind = _song_kind(raw[:64])
    if kind:
        raise PerformanceError(
            p,
            f"is {kind}, not a performance (JSON); make one first: melomotion dance {p.name} "
            "--robot al5a -o perf.json",
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise PerformanceError(p, "is not a performance file (not UTF-8 JSON)") from None
    if not text.strip():
        raise PerformanceError(p, "file is empty")

    def no_constants(name):  # NaN and Infinity are not JSON
        raise ValueError(f"{name} is not allowed")

    try:
        data = json.loads(text, parse_constant=no_constants)
    except json.JSONDecodeError as exc:
        raise PerformanceError(p, f"not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except ValueError as exc:
        raise PerformanceError(p, f"not valid JSON: {exc}") from None
    except RecursionError:
        raise PerformanceError(p, "JSON is nested too deeply") from None
    return performance_from_dict(data, str(p))
