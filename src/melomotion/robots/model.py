"""Robot and Joint models, loaded from YAML and validated.

A robot file (see ``data/al5a.yaml``) lists joints with limits in degrees, the directions the thesis
allows a joint to be displaced in (Table 5.3), speed and acceleration limits, and for each
controller the channel and calibration that convert degrees to that controller's units::

    units = zero + degrees * per_degree

Limits may also be written in a controller's units, ``min: "1000 asc16"``, and numbers that are
ratios as ``"1400/60"``; both are converted to degrees on load. Validation failures name the file,
the joint and the field.
"""

from __future__ import annotations

import math
import os
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from ..errors import RobotError

Direction = Literal["both", "positive", "negative"]
Units = Literal["asc16", "us", "rcb1_deg", "dxl", "degrees"]
# what each kind of controller unit can express (reference/protocols.md)
UNIT_RANGES: dict[str, tuple[float, float]] = {
    "asc16": (0, 4000),  # ASC16 position counts
    "us": (500, 2500),  # hobby-servo pulse width, microseconds
    "rcb1_deg": (0, 180),  # Kondo RCB-1 position, degrees
    "dxl": (0, 4095),  # Dynamixel X goal position
    "degrees": (-360, 360),
}


def _number(value: Any, where: str) -> float:
    """A YAML number, or a ratio written as a string such as ``"1400/60"``."""
    if isinstance(value, bool):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        try:
            return float(Fraction(value.replace(" ", "")))
        except (ValueError, ZeroDivisionError):
            pass
    raise ValueError(f"{where}: expected a number or a ratio like '1400/60', got {value!r}")


class Calibration(BaseModel):
    """How one joint appears on one controller."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    channel: int = Field(ge=0, le=255)
    board: int = Field(default=0, ge=0, le=255)  # board or device id (RCB-1 ID, Dynamixel ID)
    units: Units
    zero: float  # controller units at 0 degrees
    per_degree: float  # controller units per degree (negative for a mirrored servo)

    @field_validator("zero", "per_degree", mode="before")
    @classmethod
    def _ratio(cls, v: Any) -> float:
        return _number(v, "calibration")

    @field_validator("per_degree")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0 or not math.isfinite(v):
            raise ValueError("per_degree must be a non-zero number")
        return v

    def to_units(self, degrees: float) -> float:
        return self.zero + degrees * self.per_degree

    def to_degrees(self, units: float) -> float:
        return (units - self.zero) / self.per_degree


class Joint(BaseModel):
    """One joint (servo) of a robot. Angles in degrees."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    group: str = "body"
    description: str = ""
    home: float = 0.0
    min: float
    max: float
    directions: Direction = "both"
    max_speed_dps: float = Field(gt=0)
    max_accel_dps2: float = Field(gt=0)
    dance: bool = True
    controllers: dict[str, Calibration] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _limits(self) -> Joint:
        for field in ("home", "min", "max", "max_speed_dps", "max_accel_dps2"):
            if not math.isfinite(getattr(self, field)):
                raise ValueError(f"joint {self.name}: {field} must be finite")
        if not self.min < self.max:
            raise ValueError(
                f"joint {self.name}: min ({self.min:g}) must be below max ({self.max:g})"
            )
        if not self.min <= self.home <= self.max:
            raise ValueError(
                f"joint {self.name}: home {self.home:g} is outside its limits "
                f"{self.min:g}..{self.max:g} degrees"
            )
        for ctrl, cal in self.controllers.items():
            lo, hi = UNIT_RANGES[cal.units]
            for deg in (self.min, self.max):
                u = cal.to_units(deg)
                if not lo - 1e-6 <= u <= hi + 1e-6:
                    raise ValueError(
                        f"joint {self.name}: limit {deg:g} degrees is {u:g} {cal.units} on {ctrl}, "
                        f"outside what it can express ({lo:g}..{hi:g})"
                    )
        return self

    def clamp(self, degrees: float) -> float:
        """``degrees`` limited to ``min..max`` (the safety gate's position rule)."""
        return min(max(degrees, self.min), self.max)

    def contains(self, degrees: float, tol: float = 1e-9) -> bool:
        return self.min - tol <= degrees <= self.max + tol


class ShowSettings(BaseModel):
    """How a show times this robot's commands (see :mod:`melomotion.show.scheduler`)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    lead: Literal["land", "start"] = "land"  # land the pose on the note, or start moving on it
    latency_ms: float = Field(default=0.0, ge=0, le=1000)  # controller processing delay


class Robot(BaseModel):
    """A robot: named joints, their limits and controller calibrations."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    references: list[str] = Field(default_factory=list)
    geometry: dict[str, Any] = Field(default_factory=dict)
    show: ShowSettings = Field(default_factory=ShowSettings)
    joints: list[Joint] = Field(min_length=1)
    _index: dict[str, Joint] | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _unique(self) -> Robot:
        seen: set[str] = set()
        channels: dict[tuple[str, int, int], str] = {}
        for j in self.joints:
            if j.name in seen:
                raise ValueError(f"joint name {j.name!r} is used twice")
            seen.add(j.name)
            for ctrl, cal in j.controllers.items():
                key = (ctrl, cal.board, cal.channel)
                if key in channels:
                    raise ValueError(
                        f"joints {channels[key]!r} and {j.name!r} share {ctrl} channel "
                        f"{cal.channel}" + (f" on board {cal.board}" if cal.board else "")
                    )
                channels[key] = j.name
        return self

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def joint(self, name: str) -> Joint:
        index = self._index
        if index is None:
            index = {j.name: j for j in self.joints}
            object.__setattr__(self, "_index", index)  # a cache of immutable data
        try:
            return index[name]
        except KeyError:
            raise RobotError(None, f"robot {self.name!r} has no joint {name!r}") from None

    @property
    def home(self) -> dict[str, float]:
        return {j.name: j.home for j in self.joints}

    @property
    def dance_joints(self) -> list[Joint]:
        return [j for j in self.joints if j.dance]

    @property
    def controllers(self) -> list[str]:
        names: list[str] = []
        for j in self.joints:
            names.extend(c for c in j.controllers if c not in names)
        return names

    def clamp(self, targets: dict[str, float]) -> dict[str, float]:
        """Every target limited to its joint's range."""
        return {name: self.joint(name).clamp(v) for name, v in targets.items()}

    def to_units(self, controller: str, name: str, degrees: float) -> float:
        """Degrees -> a controller's units, through the joint's calibration."""
        cal = self.joint(name).controllers.get(controller)
        if cal is None:
            raise RobotError(
                None, f"joint {name!r} of robot {self.name!r} has no {controller} calibration"
            )
        return cal.to_units(degrees)


def _preconvert(data: Any) -> Any:
    """Turn limits written in controller units (``"1000 asc16"``) and ratios into degrees."""
    if not isinstance(data, dict) or not isinstance(data.get("joints"), list):
        return data
    joints = []
    for j in data["joints"]:
        if not isinstance(j, dict):
            joints.append(j)
            continue
        j = dict(j)
        name = j.get("name", "?")
        ctrls = j.get("controllers")
        if not isinstance(ctrls, dict):  # pydantic reports what is wrong with it
            ctrls = {}
        converted: set[str] = set()
        for field in ("home", "min", "max"):
            v = j.get(field)
            if not isinstance(v, str):
                continue
            parts = v.split()
            if len(parts) == 2 and parts[1] in ctrls:
                cal = ctrls[parts[1]]
                if not isinstance(cal, dict) or "zero" not in cal or "per_degree" not in cal:
                    raise ValueError(f"joint {name}: {field} {v!r} needs a {parts[1]} calibration")
                units = _number(parts[0], f"joint {name} {field}")
                per = _number(cal["per_degree"], f"joint {name} {parts[1]} per_degree")
                zero = _number(cal["zero"], f"joint {name} {parts[1]} zero")
                if per == 0:
                    raise ValueError(f"joint {name}: {parts[1]} per_degree must be non-zero")
                j[field] = (units - zero) / per
                converted.add(field)
            else:
                j[field] = _number(v, f"joint {name} {field}")
        # a mirrored calibration (per_degree < 0) turns the lower limit in units into the upper
        # limit in degrees: order a pair that was given in units
        if converted >= {"min", "max"} and j["min"] > j["max"]:
            j["min"], j["max"] = j["max"], j["min"]
        joints.append(j)
    return {**data, "joints": joints}


def robot_from_dict(data: Any, source: str | os.PathLike | None = None) -> Robot:
    """Validate a parsed robot description; errors become one-line :class:`RobotError`."""
    try:
        return Robot.model_validate(_preconvert(data))
    except ValidationError as exc:
        err = exc.errors()[0]
        msg = err.get("msg", "invalid").removeprefix("Value error, ")
        loc = "" if msg.startswith("joint ") else _location(data, err.get("loc", ()))
        more = f" (and {exc.error_count() - 1} more problems)" if exc.error_count() > 1 else ""
        raise RobotError(source, f"invalid robot file: {loc}{msg}{more}") from None
    except ValueError as exc:
        raise RobotError(source, f"invalid robot file: {exc}") from None


def _location(data: Any, loc: tuple) -> str:
    parts = []
    node = data
    for item in loc:
        if isinstance(item, int) and isinstance(node, list) and 0 <= item < len(node):
            node = node[item]
            name = node.get("name") if isinstance(node, dict) else None
            parts.append(f"joint {name}" if name else f"[{item}]")
        else:
            node = node.get(item) if isinstance(node, dict) else None
            if item != "joints" or item == loc[-1]:
                parts.append(str(item))
    return (" ".join(parts) + ": ") if parts else ""


def load_robot_file(path: str | os.PathLike) -> Robot:
    """Load and validate a robot YAML file."""
    from .._yaml import load_yaml_with_lines

    p = Path(path)
    if not p.exists():
        raise RobotError(p, "robot file not found")
    data, _lines = load_yaml_with_lines(p, RobotError)
    if not isinstance(data, dict):
        raise RobotError(p, "invalid robot file: expected a mapping with 'name' and 'joints'")
    return robot_from_dict(data, p)
