"""Strokes and gestures (thesis 5.2.2.1, eq. 5.3-5.6) and gesture library files.

A gesture is ``P S+ R``: a preparation stroke from home, one or more strokes, a recovery stroke back
to home. A deictic gesture's stroke phase may be a hold ``S(t)`` (eq. 5.5) or empty, ``P R``
(eq. 5.6). A stroke is a partial pose (the joints it moves, degrees) or a hold (seconds). The home
gesture is one stroke that puts every joint at home; every robot has it.

Library file::

    robot: khr1
    gestures:
      point_up_right:
        category: deictic            # iconic | deictic | beat
        preparation: {r_shoulder_pitch: 170, r_shoulder_roll: 15}
        strokes: [{hold: 0.5}]
        recovery: home

Validation names the file, line, gesture and stroke at fault.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .._yaml import load_yaml_with_lines
from ..errors import InputError
from ..robots import Robot

CATEGORIES = ("iconic", "deictic", "beat")
HOME = "home"


class GestureError(InputError):
    """A gesture library or scenario file is invalid."""


@dataclass(frozen=True, slots=True)
class Stroke:
    """One movement: a partial pose in degrees, or a hold of ``hold`` seconds."""

    phase: str  # "preparation" | "stroke" | "recovery" | "home"
    pose: dict[str, float] = field(default_factory=dict)
    hold: float | None = None

    @property
    def is_hold(self) -> bool:
        return self.hold is not None


@dataclass(frozen=True, slots=True)
class Gesture:
    name: str
    category: str  # iconic | deictic | beat | home
    strokes: tuple[Stroke, ...]  # P, S..., R in order (home: one stroke)
    description: str = ""

    @property
    def joints(self) -> list[str]:
        out: list[str] = []
        for s in self.strokes:
            out.extend(j for j in s.pose if j not in out)
        return out

    @property
    def n_strokes(self) -> int:
        return len(self.strokes)

    def poses(self, home: dict[str, float]) -> list[dict[str, float]]:
        """The full pose (over the gesture's joints) after each stroke; a hold keeps the pose."""
        cur = {j: home[j] for j in self.joints}
        out = []
        for s in self.strokes:
            cur = {**cur, **s.pose}
            out.append(dict(cur))
        return out


@dataclass(frozen=True, slots=True)
class GestureLibrary:
    robot: str
    gestures: dict[str, Gesture]
    source: str | None = None

    def get(self, name: str, where: str | None = None) -> Gesture:
        try:
            return self.gestures[name]
        except KeyError:
            known = ", ".join(sorted(self.gestures))
            raise GestureError(
                where or self.source, f"unknown gesture {name!r}; the library has: {known}"
            ) from None

    def by_category(self, category: str) -> list[Gesture]:
        return [g for g in self.gestures.values() if g.category == category]


def home_gesture(robot: Robot) -> Gesture:
    return Gesture(HOME, HOME, (Stroke(HOME, dict(robot.home)),), "every joint to its home pose")


def _where(source: str | None, lines: dict[tuple, int], path: tuple) -> str | None:
    line = None
    for k in range(len(path), -1, -1):
        line = lines.get(path[:k])
        if line is not None:
            break
    if source is None:
        return None
    return f"{source}:{line}" if line else source


def _pose(raw: Any, robot: Robot, what: str, where) -> dict[str, float]:
    if not isinstance(raw, dict) or not raw:
        raise GestureError(where, f"{what}: expected a pose (joint: degrees), got {raw!r}")
    pose = {}
    for joint, value in raw.items():
        try:
            j = robot.joint(str(joint))
        except InputError:
            raise GestureError(
                where, f"{what}: unknown joint {joint!r} for robot {robot.name!r}"
            ) from None
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise GestureError(where, f"{what}: {joint} must be a number of degrees, got {value!r}")
        if not j.contains(value):
            raise GestureError(
                where,
                f"{what}: {joint} {value:g} degrees is outside its limits {j.min:g}..{j.max:g}",
            )
        pose[j.name] = float(value)
    return pose


def gesture_from_dict(
    name: str,
    raw: Any,
    robot: Robot,
    *,
    source: str | None = None,
    lines: dict | None = None,
    path: tuple = (),
) -> Gesture:
    """Build and validate one gesture (see the module docstring for the format)."""
    lines = lines or {}

    def where(*sub):
        return _where(source, lines, (*path, *sub))

    if not isinstance(raw, dict):
        raise GestureError(
            where(),
            f"gesture {name!r}: expected a mapping with category, preparation, strokes, recovery",
        )
    unknown = set(raw) - {"category", "preparation", "strokes", "recovery", "description"}
    if unknown:
        raise GestureError(where(), f"gesture {name!r}: unknown fields {sorted(unknown)}")
    category = raw.get("category")
    if category not in CATEGORIES:
        raise GestureError(
            where("category"),
            f"gesture {name!r}: category must be one of {', '.join(CATEGORIES)}, got {category!r}",
        )
    for phase in ("preparation", "recovery"):
        if raw.get(phase) is None:
            raise GestureError(where(), f"gesture {name!r}: missing {phase} phase")
    if raw["preparation"] == HOME:
        raise GestureError(
            where("preparation"), f"gesture {name!r}: the preparation must move away from home"
        )
    prep = Stroke(
        "preparation",
        _pose(raw["preparation"], robot, f"gesture {name!r} preparation", where("preparation")),
    )
    strokes_raw = raw.get("strokes")
    if strokes_raw is None:
        strokes_raw = []
    if not isinstance(strokes_raw, list):
        raise GestureError(where("strokes"), f"gesture {name!r}: strokes must be a list")
    if not strokes_raw and category != "deictic":
        raise GestureError(
            where(), f"gesture {name!r}: missing stroke phase (only a deictic gesture may be P R)"
        )
    strokes = []
    for i, s in enumerate(strokes_raw):
        what = f"gesture {name!r} stroke {i}"
        if isinstance(s, dict) and set(s) == {"hold"}:
            t = s["hold"]
            if isinstance(t, bool) or not isinstance(t, int | float) or not (0 <= t < 3600):
                raise GestureError(
                    where("strokes", i), f"{what}: hold must be 0..3600 seconds, got {t!r}"
                )
            if category != "deictic":
                raise GestureError(
                    where("strokes", i), f"{what}: a hold stroke S(t) belongs to a deictic gesture"
                )
            if t > 0:  # eq. 5.6: a hold of 0 is no stroke at all
                strokes.append(Stroke("stroke", {}, float(t)))
        else:
            strokes.append(Stroke("stroke", _pose(s, robot, what, where("strokes", i))))
    rec_raw = raw["recovery"]
    joints = list(dict.fromkeys([*prep.pose, *(j for s in strokes for j in s.pose)]))
    home = robot.home
    if rec_raw == HOME:
        recovery = Stroke("recovery", {j: home[j] for j in joints})
    else:
        rec = _pose(rec_raw, robot, f"gesture {name!r} recovery", where("recovery"))
        off = [j for j in joints if abs(rec.get(j, math.inf) - home[j]) > 1e-9]
        if off or set(rec) - set(joints):
            raise GestureError(
                where("recovery"),
                f"gesture {name!r}: the recovery must return to home "
                f"(joints not at home: {', '.join(off or sorted(set(rec) - set(joints)))})",
            )
        recovery = Stroke("recovery", rec)
    return Gesture(name, category, (prep, *strokes, recovery), str(raw.get("description", "")))


def load_library(source: str | os.PathLike | None, robot: Robot) -> GestureLibrary:
    """A gesture library: a file, or (``None``) the built-in library of ``robot``.

    The home gesture is always present.
    """
    if source is None:
        path = resources.files(__package__).joinpath("data").joinpath(f"{robot.name}.yaml")
        if not path.is_file():
            return GestureLibrary(robot.name, {HOME: home_gesture(robot)}, None)
        source = Path(str(path))
    src = str(source)
    data, lines = load_yaml_with_lines(source, GestureError)
    if not isinstance(data, dict) or not isinstance(data.get("gestures"), dict):
        raise GestureError(src, "not a gesture library (expected 'robot' and a 'gestures' mapping)")
    if data.get("robot") not in (None, robot.name):
        raise GestureError(
            _where(src, lines, ("robot",)),
            f"library is for robot {data.get('robot')!r}, not {robot.name!r}",
        )
    gestures = {HOME: home_gesture(robot)}
    for name, raw in data["gestures"].items():
        if name == HOME:
            raise GestureError(
                _where(src, lines, ("gestures", name)), "'home' is built in and cannot be redefined"
            )
        gestures[str(name)] = gesture_from_dict(
            str(name), raw, robot, source=src, lines=lines, path=("gestures", name)
        )
    return GestureLibrary(robot.name, gestures, src)
