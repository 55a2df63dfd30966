"""Transitions between gestures (thesis 5.2.2.2, eq. 5.7-5.9).

The thesis blends the recovery of gesture i with the preparation of gesture i+1,
``T(w) = (1 - alpha(w)) R_i + alpha(w) P_{i+1}`` with the sigmoid ``alpha(w) = 1 / (1 + e^-w)`` over
``w`` in [-5, 5), starting before gesture i ends (Disney's "overlap"), so the first gesture never
quite reaches home. A plain sigmoid is 0.0067 at w = -5, so the blend would start with a jump; the
*normalised* logistic used here is exactly 0 and 1 at the ends, and a rate limit at each joint's
``max_speed_dps`` keeps every sample reachable. (Van Breemen's iCat transition filter is the
linear-alpha version of the same idea.)
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from ..robots import Robot

W_RANGE = 5.0


def normalized_logistic(u: float) -> float:
    """The thesis's sigmoid over w = -5..5 for u = 0..1, rescaled to run exactly from 0 to 1."""
    u = min(max(u, 0.0), 1.0)
    lo = 1.0 / (1.0 + math.exp(W_RANGE))
    hi = 1.0 / (1.0 + math.exp(-W_RANGE))
    w = -W_RANGE + 2 * W_RANGE * u
    return (1.0 / (1.0 + math.exp(-w)) - lo) / (hi - lo)


def blend(
    a: Mapping[str, float],
    b: Mapping[str, float],
    t0: float,
    t1: float,
    robot: Robot,
    *,
    dt: float = 0.01,
) -> list[tuple[float, dict[str, float], float]]:
    """Samples of the blend from pose ``a`` (at ``t0``) to pose ``b`` (at ``t1``).

    Returns ``(t, pose, alpha)`` at ``t0 + dt, t0 + 2 dt, ...`` up to ``t1`` (the last sample is
    the grid point at or just before ``t1``, where alpha is taken as 1); each joint moves at most
    ``max_speed_dps * dt`` per sample, so a short window may end short of ``b``. Joints in only
    one of the poses blend from or to home.
    """
    if t1 - t0 < dt / 2:
        return []
    home = robot.home
    joints = list(dict.fromkeys([*a, *b]))
    start = {j: a.get(j, home[j]) for j in joints}
    end = {j: b.get(j, home[j]) for j in joints}
    speed = {j: robot.joint(j).max_speed_dps * (1 - 1e-9) for j in joints}
    # samples on an exact dt grid from t0 (the last one at or just before t1), so any window of
    # length dt holds one sample and one step of at most max_speed * dt
    n = max(1, math.floor((t1 - t0) / dt + 1e-9))
    cur = dict(start)
    out = []
    for k in range(1, n + 1):
        t = t0 + k * dt
        span = dt
        alpha = 1.0 if k == n else normalized_logistic((t - t0) / (t1 - t0))
        pose = {}
        for j in joints:
            want = (1 - alpha) * start[j] + alpha * end[j]
            lim = speed[j] * span
            step = max(-lim, min(lim, want - cur[j]))
            pose[j] = robot.joint(j).clamp(cur[j] + step)
        cur = pose
        out.append((t, pose, alpha))
    return out
