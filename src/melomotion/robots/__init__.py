"""Robots as data: joints, limits, directions, speed limits and controller calibrations.

=====================  ==========================================================
:func:`load_robot`     a built-in robot by name (``al5a``, ``khr1``) or a YAML file
:func:`builtin_robots` the names of the robots that ship with melomotion
:class:`Robot`         the validated model; :class:`Joint`, :class:`Calibration`
=====================  ==========================================================
"""

from __future__ import annotations

import os
from functools import lru_cache
from importlib import resources
from pathlib import Path

from ..errors import RobotError
from .model import Calibration, Joint, Robot, load_robot_file, robot_from_dict


def builtin_robots() -> list[str]:
    """Names of the built-in robots."""
    files = resources.files(__package__).joinpath("data")
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".yaml"))


@lru_cache(maxsize=16)
def _builtin(name: str) -> Robot:
    path = resources.files(__package__).joinpath("data").joinpath(f"{name}.yaml")
    return load_robot_file(Path(str(path)))


def load_robot(name_or_path: str | os.PathLike) -> Robot:
    """A built-in robot by name, or a robot file by path (anything ending in .yaml/.yml or with a
    path separator).

    Raises
    ------
    RobotError
        Unknown name, missing file, or an invalid description.
    """
    s = os.fspath(name_or_path)
    looks_like_path = s.endswith((".yaml", ".yml")) or os.sep in s or "/" in s
    if not looks_like_path:
        if s in builtin_robots():
            return _builtin(s)
        raise RobotError(
            None,
            f"unknown robot {s!r}; built-in robots: {', '.join(builtin_robots())} "
            "(or pass a robot YAML file)",
        )
    return load_robot_file(s)


__all__ = [
    "Calibration",
    "Joint",
    "Robot",
    "builtin_robots",
    "load_robot",
    "load_robot_file",
    "robot_from_dict",
]
