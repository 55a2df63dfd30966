"""Servo move timing from a joint's limits (reference/algorithms.md, "Servo motion"): shared by
the choreography (servo-aware planning), the servo model and the scheduler."""

from __future__ import annotations

import math

ACC_FULL = 50.0
"""The cue acceleration value (ASC16 units, 1..255) at and above which a ramp uses the joint's
whole ``max_accel_dps2``: the thesis saw no difference above 50 (thesis 5.3.1.2.2)."""


def accel_dps2(joint, acc_value: float | None) -> float:
    """A cue's acceleration value as deg/s^2 for ``joint``: ``max_accel_dps2 * min(acc, 50) / 50``
    (values under 1 count as 1); ``None``: the joint's limit."""
    if acc_value is None:
        return joint.max_accel_dps2
    return joint.max_accel_dps2 * min(max(acc_value, 1.0), ACC_FULL) / ACC_FULL


def move_time(distance: float, speed: float, accel: float) -> float:
    """Time of a rest-to-rest trapezoidal move: ``D/V + V/A``, or ``2 sqrt(D/A)`` when the move is
    too short to reach ``V``."""
    d = abs(distance)
    if d == 0:
        return 0.0
    if d >= speed * speed / accel:
        return d / speed + speed / accel
    return 2 * math.sqrt(d / accel)


def reachable_distance(seconds: float, speed: float, accel: float) -> float:
    """The longest rest-to-rest move that :func:`move_time` completes in ``seconds``."""
    if seconds <= 0:
        return 0.0
    if seconds >= 2 * speed / accel:
        return speed * (seconds - speed / accel)
    return accel * (seconds / 2) ** 2


def fill_speed(distance: float, seconds: float, speed: float, accel: float) -> float:
    """The lowest peak speed (at most ``speed``) at which a rest-to-rest move of ``distance``
    takes ``seconds``: the root of ``D/V + V/A = T``, ``V = (A T - sqrt(A^2 T^2 - 4 A D)) / 2``.

    A move too long for ``seconds`` even at ``speed`` gets ``speed`` (the caller scales it down);
    a move of no length gets 0.
    """
    d = abs(distance)
    if d == 0:
        return 0.0
    if seconds <= 0:
        return speed
    disc = (accel * seconds) ** 2 - 4 * accel * d
    if disc < 0:
        return speed
    return min(speed, (accel * seconds - math.sqrt(disc)) / 2)
