"""Ambient motion: breathing when nothing else moves (thesis 3.1: "ambient breathing-like motion
when nothing else moves"; reference/algorithms.md, "Perlin noise for ambient motion").

``breathing(t) = A (1 - cos(2 pi f_b t)) / 2 + A_n F(f_n t)``: a slow sway at ``f_b`` = 0.25 Hz
(within the 0.2-0.3 Hz of human breathing) plus fractal Perlin noise ``F`` (improved-noise fade
``6f^5 - 15f^4 + 10f^3``, three octaves, persistence 0.5, lacunarity 2) at ``f_n`` = 0.4 Hz. ``A``
is 3 % of each breathing joint's range and ``A_n`` a third of it, around the pose held, clamped so
it never reaches a limit. It plays only in idle windows: before the music, after it, and in rests
(from a ``rest`` hold cue until shortly before the next cue), sampled at 10 Hz.
"""

from __future__ import annotations

import math
import random

from ..performance import Cue, Performance

F_BREATH = 0.25
F_NOISE = 0.4
AMP_SHARE = 0.03
RATE = 10.0
MARGIN_S = 0.4  # stop this long before the next cue


class Perlin1D:
    """Improved gradient noise in one dimension (Perlin 2002), seeded."""

    def __init__(self, seed: int = 0):
        rng = random.Random(seed)
        perm = list(range(256))
        rng.shuffle(perm)
        self.perm = perm * 2
        self.grad = [rng.uniform(-1, 1) for _ in range(256)]

    def noise(self, x: float) -> float:
        i = math.floor(x)
        f = x - i
        g0 = self.grad[self.perm[i & 255]]
        g1 = self.grad[self.perm[(i + 1) & 255]]
        u = f * f * f * (f * (f * 6 - 15) + 10)
        return (1 - u) * g0 * f + u * g1 * (f - 1)

    def fractal(
        self, x: float, octaves: int = 3, persistence: float = 0.5, lacunarity: float = 2.0
    ) -> float:
        total = norm = 0.0
        amp, freq = 1.0, 1.0
        for _ in range(octaves):
            total += amp * self.noise(x * freq)
            norm += amp
            amp *= persistence
            freq *= lacunarity
        return total / norm * 2  # about -1..1


def breathing_offset(t: float, amp: float, noise: Perlin1D) -> float:
    return amp * (1 - math.cos(2 * math.pi * F_BREATH * t)) / 2 + amp / 3 * noise.fractal(
        F_NOISE * t
    )


def breathing_joints(robot) -> list:
    """The joints that breathe: the danced ones of the head and base groups, or the first one
    danced."""
    return [j for j in robot.dance_joints if j.group in ("head", "base")] or robot.dance_joints[:1]


def breath(joint, base: float, t: float, noise: Perlin1D) -> float:
    """``joint``'s angle ``t`` s into a breath around ``base``: :func:`breathing_offset` at
    ``AMP_SHARE`` of its range, clamped half a degree clear of its limits."""
    v = base + breathing_offset(t, AMP_SHARE * (joint.max - joint.min), noise)
    return min(max(v, joint.min + 0.5), joint.max - 0.5)


def idle_windows(perf: Performance, tail: float = 2.0) -> list[tuple[float, float]]:
    cues = [c for c in perf.cues if c.targets]
    if not cues:
        return [(0.0, perf.duration_s + tail)]
    out = [(0.0, cues[0].t - MARGIN_S)]
    for a, b in zip(cues, cues[1:], strict=False):
        if a.cause.get("kind") == "rest":
            out.append((a.t + 0.3, b.t - MARGIN_S))
    out.append((cues[-1].t + 0.5, max(perf.duration_s, cues[-1].t) + tail))
    return [(a, b) for a, b in out if b - a >= 1.0]


def add_breathing(perf: Performance, *, seed: int = 0) -> Performance:
    """The performance with breathing cues (cause ``ambient``) in its idle windows."""
    robot = perf.robot
    joints = breathing_joints(robot)
    noise = Perlin1D(seed)
    extra: list[Cue] = []
    pose = dict(robot.home)
    held = []  # the commanded pose at each cue time
    for c in perf.cues:
        pose.update(c.targets)
        held.append((c.t, dict(pose)))
    for a, b in idle_windows(perf):
        base = dict(robot.home)
        for t, p in held:
            if t <= a:
                base = p
        n = int((b - a) * RATE)
        for k in range(1, n + 1):
            t = a + k / RATE
            targets = {j.name: breath(j, base[j.name], t - a, noise) for j in joints}
            extra.append(
                Cue(
                    t, targets, None, None, None, {"kind": "ambient", "rule": "breathing when idle"}
                )
            )
        # back to the held pose before the next move
        extra.append(
            Cue(
                b + 1e-3,
                {j.name: base[j.name] for j in joints},
                None,
                None,
                None,
                {"kind": "ambient", "rule": "breathing ends"},
            )
        )
    cues = sorted([*perf.cues, *extra], key=lambda c: c.t)
    return Performance(
        robot,
        perf.mode,
        perf.preset,
        tuple(cues),
        perf.source,
        {**perf.parameters, "idle": "breathing"},
    )
