"""Shaping tools for any performance (``melomotion shape``): multiresolution band gains, Kochanek-
Bartels interpolation between cues, and timewarping. The result passes the safety gate (targets
clamped to the limits; the servos keep their speed limits).

- **Multiresolution filtering** (Bruderlin & Williams 1995): per joint, the commanded pose at each
  cue is the signal ``theta``; ``G_0 = theta``, ``G_{k+1}[i] = sum_j w[j] G_k[i + 2^k j]`` with
  ``w = [1 4 6 4 1] / 16`` (no downsampling, edges reflected), bands ``L_k = G_k - G_{k+1}``, and
  ``theta' = theta + sum_k (g_k - 1) L_k`` (the same reconstruction as ``G_K + sum g_k L_k``,
  written so that all gains 1 give ``theta`` back bit for bit). ``exaggerate G`` sets the gains of
  the lower bands (k >= 1) to G; ``calm G`` the finest band (k = 0) to G.
- **Kochanek-Bartels splines** (tension, continuity, bias; 0,0,0 = Catmull-Rom) through the poses
  at the cue times, sampled at 20 Hz between cues, with the uneven-spacing tangent scaling of
  reference/algorithms.md.
- **Timewarp** ``theta'(t) = theta(t / F)``: every cue time multiplied by ``F``.
"""

from __future__ import annotations

import math

from ..errors import InputError
from ..performance import Cue, Performance

KERNEL = (1 / 16, 4 / 16, 6 / 16, 4 / 16, 1 / 16)
SMOOTH_RATE = 20.0


def _reflect(i: int, n: int) -> int:
    if n == 1:
        return 0
    period = 2 * (n - 1)
    i = abs(i) % period
    return period - i if i >= n else i


def bands(theta: list[float], levels: int | None = None) -> tuple[list[list[float]], list[float]]:
    """The band-pass signals ``L_0..L_{K-1}`` and the low-pass ``G_K`` of a signal."""
    n = len(theta)
    k_max = levels if levels is not None else max(1, min(6, int(math.log2(max(n, 2))) - 1))
    g = list(theta)
    out = []
    for k in range(k_max):
        step = 1 << k
        nxt = [
            sum(w * g[_reflect(i + step * (j - 2), n)] for j, w in enumerate(KERNEL))
            for i in range(n)
        ]
        out.append([a - b for a, b in zip(g, nxt, strict=True)])
        g = nxt
    return out, g


def band_gains(theta: list[float], gains: list[float]) -> list[float]:
    ls, _ = bands(theta, len(gains))
    out = list(theta)
    for gk, lk in zip(gains, ls, strict=True):
        if gk != 1:
            out = [o + (gk - 1) * v for o, v in zip(out, lk, strict=True)]
    return out


def _poses(perf: Performance) -> tuple[list[str], list[dict[str, float]]]:
    moved = [j for j in perf.robot.joint_names if any(j in c.targets for c in perf.cues)]
    pose = dict(perf.robot.home)
    out = []
    for c in perf.cues:
        pose.update(c.targets)
        out.append({j: pose[j] for j in moved})
    return moved, out


def kb_tangents(p: list[float], t: list[float], tension: float, continuity: float, bias: float):
    """Incoming and outgoing Kochanek-Bartels tangents at each key (uneven key spacing)."""
    n = len(p)
    tin, tout = [0.0] * n, [0.0] * n
    for i in range(n):
        if i == 0 or i == n - 1:
            d = (p[1] - p[0]) if i == 0 else (p[-1] - p[-2])
            tin[i] = tout[i] = d * (1 - tension)
            continue
        a, b = p[i] - p[i - 1], p[i + 1] - p[i]
        out = (1 - tension) * (1 + continuity) * (1 + bias) / 2 * a + (1 - tension) * (
            1 - continuity
        ) * (1 - bias) / 2 * b
        inc = (1 - tension) * (1 - continuity) * (1 + bias) / 2 * a + (1 - tension) * (
            1 + continuity
        ) * (1 - bias) / 2 * b
        n0, n1 = t[i] - t[i - 1], t[i + 1] - t[i]
        tin[i] = inc * 2 * n0 / (n0 + n1)
        tout[i] = out * 2 * n1 / (n0 + n1)
    return tin, tout


def hermite(p0: float, p1: float, m0: float, m1: float, s: float) -> float:
    return (
        (2 * s**3 - 3 * s**2 + 1) * p0
        + (s**3 - 2 * s**2 + s) * m0
        + (-2 * s**3 + 3 * s**2) * p1
        + (s**3 - s**2) * m1
    )


def shape(
    perf: Performance,
    *,
    exaggerate: float | None = None,
    calm: float | None = None,
    smooth: tuple[float, float, float] | None = None,
    timewarp: float | None = None,
) -> Performance:
    """Apply the shaping tools (see the module docstring); returns a new performance."""
    for name, v, lo, hi in (
        ("exaggerate", exaggerate, 0.0, 5.0),
        ("calm", calm, 0.0, 1.0),
        ("timewarp", timewarp, 0.1, 10.0),
    ):
        if v is not None and not lo <= v <= hi:
            raise InputError(None, f"--{name} must be {lo:g}..{hi:g}, got {v:g}")
    if smooth is not None and not all(-1 <= x <= 1 for x in smooth):
        raise InputError(None, f"--smooth tension, continuity, bias must be -1..1, got {smooth}")
    if not perf.cues:
        return perf
    robot = perf.robot
    moved, poses = _poses(perf)
    times = [c.t for c in perf.cues]
    n_levels = max(1, min(6, int(math.log2(max(len(poses), 2))) - 1))
    gains = [1.0] * n_levels
    if exaggerate is not None:
        gains = [gains[0]] + [exaggerate] * (n_levels - 1) if n_levels > 1 else [exaggerate]
    if calm is not None:
        gains[0] = calm
    shaped = {j: band_gains([p[j] for p in poses], gains) for j in moved}
    cues = []
    for i, c in enumerate(perf.cues):
        targets = {
            j: robot.joint(j).clamp(shaped[j][i])
            for j in moved
            if j in c.targets or gains != [1.0] * n_levels
        }
        if gains == [1.0] * n_levels:
            targets = dict(c.targets)
        cues.append(Cue(c.t, targets, c.acceleration, c.speed, c.duration, dict(c.cause)))
    if smooth is not None:
        tension, continuity, bias = smooth
        dense = []
        keys = {j: [robot.home[j]] + [shaped[j][i] for i in range(len(poses))] for j in moved}
        kt = [min(0.0, times[0] - 0.5)] + times
        tans = {j: kb_tangents(keys[j], kt, tension, continuity, bias) for j in moved}
        for i in range(1, len(kt) - 1):
            a, b = kt[i], kt[i + 1]
            steps = int((b - a) * SMOOTH_RATE)
            for s in range(1, steps):
                t = a + s / SMOOTH_RATE
                u = (t - a) / (b - a)
                tg = {}
                for j in moved:
                    tin, tout = tans[j]
                    tg[j] = robot.joint(j).clamp(
                        hermite(keys[j][i], keys[j][i + 1], tout[i], tin[i + 1], u)
                    )
                dense.append(
                    Cue(
                        t,
                        tg,
                        None,
                        None,
                        None,
                        {"kind": "smooth", "rule": f"Kochanek-Bartels {smooth}"},
                    )
                )
        cues = sorted([*cues, *dense], key=lambda c: c.t)
    source = dict(perf.source)
    if timewarp is not None:
        cues = [
            Cue(
                c.t * timewarp,
                c.targets,
                c.acceleration,
                c.speed,
                None if c.duration is None else c.duration * timewarp,
                c.cause,
            )
            for c in cues
        ]
        if source.get("duration_s"):
            source["duration_s"] = source["duration_s"] * timewarp
    params = {
        **perf.parameters,
        "shaped": {
            "exaggerate": exaggerate,
            "calm": calm,
            "smooth": list(smooth) if smooth else None,
            "timewarp": timewarp,
        },
    }
    return Performance(robot, perf.mode, perf.preset, tuple(cues), source, params)
