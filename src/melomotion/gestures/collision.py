"""A simple geometric self-collision test for humanoid arms (thesis 5.3.3: a KHR-1 arm can catch on
its hip or torso and damage its servos).

The robot file's ``geometry`` describes the arms and the body as boxes, in millimetres, with x to
the
robot's left, y forward and z up::

    geometry:
      link_radius_mm: 12
      body_boxes_mm: {torso: {x: [-45, 45], y: [-35, 35], z: [0, 100]}, hips: {...}}
      arms:
        left: {side: 1, shoulder_mm: [60, 0, 90], upper_arm_mm: 60, forearm_mm: 65,
               pitch: l_shoulder_pitch, roll: l_shoulder_roll, elbow_roll: l_elbow_roll,
               elbow: l_elbow}

Forward kinematics: at 0 degrees an arm hangs straight down; shoulder pitch swings it forward and up
(about the lateral axis), shoulder roll swings it outward (about the forward axis, after the pitch),
elbow roll turns the elbow's bending plane inward, elbow bend folds the forearm forward in that
plane. Each link is a capsule of ``link_radius_mm``; the test samples points along both links and
reports a pose whose capsule enters a body box. Robots without ``geometry.arms`` are not checked.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from ..robots import Robot

Vec = tuple[float, float, float]


def _rx(v: Vec, a: float) -> Vec:
    c, s = math.cos(a), math.sin(a)
    x, y, z = v
    return (x, y * c - z * s, y * s + z * c)


def _ry(v: Vec, a: float) -> Vec:
    c, s = math.cos(a), math.sin(a)
    x, y, z = v
    return (x * c + z * s, y, -x * s + z * c)


def _add(a: Vec, b: Vec, k: float = 1.0) -> Vec:
    return (a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2])


def arm_points(arm: Mapping, pose: Mapping[str, float]) -> tuple[Vec, Vec, Vec]:
    """Shoulder, elbow and hand positions (mm) of one arm in ``pose`` (degrees; missing: 0)."""
    side = float(arm.get("side", 1))
    pitch = math.radians(pose.get(arm["pitch"], 0.0))
    roll = math.radians(pose.get(arm["roll"], 0.0)) * side
    eroll = math.radians(pose.get(arm.get("elbow_roll", ""), 0.0))
    bend = math.radians(pose.get(arm["elbow"], 0.0))

    def frame(v: Vec) -> Vec:  # roll about the forward axis, then pitch about the lateral axis
        return _rx(_ry(v, -roll), pitch)

    u = frame((0.0, 0.0, -1.0))  # along the upper arm
    fwd = frame((0.0, 1.0, 0.0))
    out = frame((side, 0.0, 0.0))
    bend_dir = _add(tuple(math.cos(eroll) * c for c in fwd), out, -math.sin(eroll))
    forearm = _add(tuple(math.cos(bend) * c for c in u), bend_dir, math.sin(bend))
    s = tuple(float(c) for c in arm["shoulder_mm"])
    e = _add(s, u, float(arm["upper_arm_mm"]))
    h = _add(e, forearm, float(arm["forearm_mm"]))
    return s, e, h


def collisions(robot: Robot, pose: Mapping[str, float], samples: int = 12) -> list[str]:
    """Which arm links of ``robot`` enter which body box in ``pose`` (empty list: none).

    Joints missing from ``pose`` are at home.
    """
    geo = robot.geometry
    arms = geo.get("arms")
    if not arms:
        return []
    full = {**robot.home, **pose}
    r = float(geo.get("link_radius_mm", 0.0))
    boxes = geo.get("body_boxes_mm", {})
    found = []
    for arm_name, arm in arms.items():
        s, e, h = arm_points(arm, full)
        # the first sample of the upper arm sits in the shoulder joint itself; start past it
        for link, a, b, start in (("upper arm", s, e, 2 * r), ("forearm", e, h, 0.0)):
            length = math.dist(a, b)
            points = [
                tuple(a[i] + k / samples * (b[i] - a[i]) for i in range(3))
                for k in range(samples + 1)
                if k / samples * length >= start
            ]
            for box_name, box in boxes.items():
                if any(
                    all(box[ax][0] - r < p[i] < box[ax][1] + r for i, ax in enumerate("xyz"))
                    for p in points
                ):
                    found.append(f"{arm_name} {link} enters the {box_name}")
    return sorted(set(found))
