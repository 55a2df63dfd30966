"""Scenario files: an ordered list of gesture uses, with the thesis editor's ``repeat`` and
``invert`` options (thesis 5.3.2).

::

    robot: khr1
    library: khr1            # optional: a built-in library name, or a file relative to this one
    sequence:
      - home
      - box
      - {gesture: box, repeat: 2}
      - {gesture: head_updown, invert: true}

``invert`` plays the gesture's motion backwards: the poses it visits come in reverse order (the
inverted box is drawn the other way round), holds keep their length, and it still starts from and
returns to home, with the same number of strokes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._yaml import load_yaml_with_lines
from ..robots import Robot
from .model import HOME, Gesture, GestureError, GestureLibrary, Stroke, _where, load_library


@dataclass(frozen=True, slots=True)
class Use:
    gesture: str
    repeat: int = 1
    invert: bool = False
    line: int | None = None


@dataclass(frozen=True, slots=True)
class Scenario:
    robot: str
    library: str | None  # None: the robot's built-in library
    sequence: tuple[Use, ...]
    source: str | None = None


@dataclass(frozen=True, slots=True)
class GestureUse:
    """One gesture as performed: possibly inverted; ``index`` counts uses in the expanded order."""

    index: int
    gesture: Gesture
    inverted: bool
    scenario_item: int
    repeat_index: int


def invert(g: Gesture, home: dict[str, float]) -> Gesture:
    """The gesture with its motion reversed (see the module docstring)."""
    if g.category == HOME:
        return g
    poses = g.poses(home)[:-1]  # after P, S1..Sn (the recovery is home)
    strokes = g.strokes[:-1]
    out = [Stroke("preparation", dict(poses[-1]))]
    for i in range(len(poses) - 2, -1, -1):
        orig_next = strokes[i + 1]
        if orig_next.is_hold:
            out.append(Stroke("stroke", {}, orig_next.hold))
        else:
            out.append(Stroke("stroke", dict(poses[i])))
    out.append(g.strokes[-1])
    return Gesture(g.name, g.category, tuple(out), g.description)


def scenario_from_dict(
    data: Any, *, source: str | None = None, lines: dict | None = None
) -> Scenario:
    lines = lines or {}
    if not isinstance(data, dict) or not isinstance(data.get("sequence"), list):
        raise GestureError(source, "not a scenario (expected 'robot' and a 'sequence' list)")
    unknown = set(data) - {"robot", "library", "sequence", "name", "description"}
    if unknown:
        raise GestureError(source, f"unknown scenario fields {sorted(unknown)}")
    if not data["sequence"]:
        raise GestureError(_where(source, lines, ("sequence",)), "the scenario's sequence is empty")
    uses = []
    for i, item in enumerate(data["sequence"]):
        where = _where(source, lines, ("sequence", i))
        line = lines.get(("sequence", i))
        if isinstance(item, str):
            uses.append(Use(item, line=line))
            continue
        if not isinstance(item, dict) or not isinstance(item.get("gesture"), str):
            raise GestureError(
                where, f"sequence item {i}: expected a gesture name or {{gesture: NAME}}"
            )
        extra = set(item) - {"gesture", "repeat", "invert"}
        if extra:
            raise GestureError(where, f"sequence item {i}: unknown options {sorted(extra)}")
        rep = item.get("repeat", 1)
        if isinstance(rep, bool) or not isinstance(rep, int) or not 1 <= rep <= 1000:
            raise GestureError(
                where, f"sequence item {i}: repeat must be a whole number 1..1000, got {rep!r}"
            )
        inv = item.get("invert", False)
        if not isinstance(inv, bool):
            raise GestureError(
                where, f"sequence item {i}: invert must be true or false, got {inv!r}"
            )
        uses.append(Use(item["gesture"], rep, inv, line))
    lib = data.get("library")
    if lib is not None and not isinstance(lib, str):
        raise GestureError(source, "library must be a built-in name or a file path")
    robot = data.get("robot")
    if robot is not None and not isinstance(robot, str):
        raise GestureError(source, "robot must be a robot name")
    return Scenario(robot or "", lib, tuple(uses), source)


def load_scenario(path: str | os.PathLike) -> Scenario:
    data, lines = load_yaml_with_lines(path, GestureError)
    return scenario_from_dict(data, source=str(path), lines=lines)


def scenario_library(
    scenario: Scenario, robot: Robot, override: str | os.PathLike | None = None
) -> GestureLibrary:
    """The library a scenario names (resolved relative to the scenario file), or ``override``."""
    lib = override if override is not None else scenario.library
    if lib is None or lib == robot.name:
        return load_library(None, robot)
    p = Path(lib)
    if not p.is_absolute() and scenario.source and override is None:
        p = Path(scenario.source).parent / p
    return load_library(p, robot)


def expand(scenario: Scenario, library: GestureLibrary, robot: Robot) -> list[GestureUse]:
    """The gestures to perform, in order, with repeats unrolled and inversions applied."""
    if scenario.robot and scenario.robot != robot.name:
        raise GestureError(
            scenario.source, f"scenario is for robot {scenario.robot!r}, not {robot.name!r}"
        )
    from ..limits import MAX_SCENARIO_USES

    total = sum(use.repeat for use in scenario.sequence)
    if total > MAX_SCENARIO_USES:
        raise GestureError(
            scenario.source,
            f"{total:,} gesture uses after repeats; at most {MAX_SCENARIO_USES:,} in one scene",
        )
    out: list[GestureUse] = []
    home = robot.home
    for i, use in enumerate(scenario.sequence):
        where = f"{scenario.source}:{use.line}" if scenario.source and use.line else scenario.source
        g = library.get(use.gesture, where)
        if use.invert:
            g = invert(g, home)
        for r in range(use.repeat):
            out.append(GestureUse(len(out), g, use.invert, i, r))
    return out
