"""Scenario mode (thesis 5.3.4, Fig. 5.19-5.20): a directed scene performed with the music's timing
and dynamics.

Every stroke of the expanded scenario (preparation, strokes, recovery of each gesture, in order)
takes the next time marker: stroke k gets time marker k and acceleration k (``Acc``). A stroke that
moves joints becomes one cue whose targets are the stroke's poses offset by ``Pos_k * factor`` (Pos
in units of maxrange, 1400 counts = 60 degrees) in each joint's allowed direction: ``positive``
joints add, ``negative`` subtract, ``both`` joints move further from home (away from it in the
direction the pose already lies; a pose at home alternates, the first stroke adding), and every
target is clamped to its limits. A hold ``S(t)`` takes its marker but sends nothing; the robot keeps
the pose until the next marker. When the scenario has more strokes than the song has markers, the
markers start again from the first, shifted by the last marker's time (the thesis's proposed fix).
The number of data points per joint is the scenario's own (thesis Fig. 5.21).

Two deliberate choices, stated here and in the performance's ``parameters``:
- the music offsets only joints the robot file marks ``dance: true``: the KHR-1's legs keep their
  poses, so the music never bends the knees of a standing robot;
- without a song, the *mechanical baseline* the thesis compared against: every stroke at an equal
  ``spacing``, unmodified, with ``duration = spacing`` so each one runs to completion.

``blend="sigmoid"`` replaces each recovery and the next preparation (between two gestures that are
not the home gesture) by a blend sampled at 100 Hz, starting ``overlap`` seconds before the recovery
(thesis eq. 5.9, see :mod:`melomotion.gestures.transitions`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..analysis import Analysis
from ..errors import InputError
from ..gestures.model import HOME
from ..gestures.scenario import GestureUse
from ..gestures.transitions import blend as blend_poses
from ..performance import Cue, Performance
from ..robots import Robot
from .free import source_info

MAXRANGE_DEG = 60.0
BLEND_DT = 0.01


@dataclass(frozen=True, slots=True)
class Slot:
    """One stroke of the expanded scenario, in order."""

    use: int
    gesture: str
    category: str
    phase: str
    stroke: int
    pose: dict[str, float]
    hold: float | None


@dataclass(frozen=True, slots=True)
class Timing:
    t: float
    acc: float | None
    pos: float  # displacement in maxrange units (0 for the baseline)
    marker: int | None
    duration: float | None = None
    extra: dict | None = None  # more cause fields (the rule that chose the gesture)


def flatten(uses: Sequence[GestureUse]) -> list[Slot]:
    return [
        Slot(u.index, u.gesture.name, u.gesture.category, s.phase, i, dict(s.pose), s.hold)
        for u in uses
        for i, s in enumerate(u.gesture.strokes)
    ]


def marker_timings(analysis: Analysis, n: int) -> list[Timing]:
    """Time marker k, Acc k and Pos k for strokes k = 0..n-1, wrapping around (thesis's fix)."""
    events = analysis.events
    if not events:
        raise InputError(analysis.source, "the song has no time markers")
    last = events[-1].t
    out = []
    for k in range(n):
        lap, i = divmod(k, len(events))
        if lap and last <= 0:
            raise InputError(
                analysis.source,
                "cannot wrap the time markers of a song whose only marker is at 0 s",
            )
        e = events[i]
        out.append(Timing(e.t + lap * last, e.acc, e.pos, i))
    return out


def spaced_timings(n: int, spacing: float) -> list[Timing]:
    if not spacing > 0:
        raise InputError(None, f"spacing must be a positive number of seconds, got {spacing:g}")
    return [Timing(k * spacing, None, 0.0, None, spacing) for k in range(n)]


def modulate(robot: Robot, pose: dict[str, float], pos_deg: float, k: int) -> dict[str, float]:
    """A stroke's targets offset by ``pos_deg`` in each dance joint's allowed direction, clamped."""
    out = {}
    for name, v in pose.items():
        j = robot.joint(name)
        if not j.dance or pos_deg == 0:
            out[name] = j.clamp(v)
            continue
        if j.directions == "positive":
            sign = 1
        elif j.directions == "negative":
            sign = -1
        elif abs(v - j.home) > 1e-9:
            sign = 1 if v > j.home else -1
        else:
            sign = 1 if k % 2 == 0 else -1
        out[name] = j.clamp(v + sign * pos_deg)
    return out


def perform(
    slots: Sequence[Slot],
    timings: Sequence[Timing],
    robot: Robot,
    *,
    factor: float,
    maxrange: float,
    blend: str = "none",
    overlap: float = 0.25,
) -> list[Cue]:
    """The cues of a planned scene: one per moving stroke, plus blends if asked."""
    if blend not in ("none", "sigmoid"):
        raise InputError(None, f"blend must be none or sigmoid, got {blend!r}")
    if not overlap >= 0:
        raise InputError(None, f"overlap must be at least 0 seconds, got {overlap:g}")
    scale = MAXRANGE_DEG / maxrange
    cues: list[Cue | None] = []
    targets: list[dict[str, float] | None] = []
    for k, (slot, tm) in enumerate(zip(slots, timings, strict=True)):
        if slot.hold is not None:
            cues.append(None)
            targets.append(None)
            continue
        tg = modulate(robot, slot.pose, tm.pos * factor * scale, k)
        cause = {
            "kind": "gesture",
            "gesture": slot.gesture,
            "use": slot.use,
            "phase": slot.phase,
            "stroke": slot.stroke,
            "marker": tm.marker,
            "pos": tm.pos,
            "original": dict(slot.pose),
            **(tm.extra or {}),
        }
        cues.append(Cue(tm.t, tg, tm.acc, None, tm.duration, cause))
        targets.append(tg)
    if blend == "sigmoid":
        return _blend(slots, timings, cues, targets, robot, overlap)
    return [c for c in cues if c is not None]


def _blend(slots, timings, cues, targets, robot: Robot, overlap: float) -> list[Cue]:
    """Replace R_i and P_{i+1} with the sampled blend between two adjacent non-home gestures."""
    out: list[Cue] = []
    skip: set[int] = set()
    extra: dict[int, list[Cue]] = {}
    by_use: dict[int, list[int]] = {}
    for k, s in enumerate(slots):
        by_use.setdefault(s.use, []).append(k)
    uses = sorted(by_use)
    home = robot.home
    # the commanded pose as the blends so far leave it: ``actual`` are the targets each slot really
    # sends (a blended preparation: its last sample; a blended recovery: nothing)
    actual = list(targets)
    cur = dict(home)
    upto = 0
    for a, b in zip(uses, uses[1:], strict=False):
        ka, kb = by_use[a], by_use[b]
        if slots[ka[0]].category == HOME or slots[kb[0]].category == HOME:
            continue
        rec, prep = ka[-1], kb[0]
        moves = [k for k in ka[:-1] if targets[k] is not None]
        if not moves or targets[prep] is None:
            continue
        last = moves[-1]
        # blend from what is commanded when gesture a's last stroke has been sent, to where the
        # recovery of a and the preparation of b would have put those joints
        end = {**targets[rec], **targets[prep]} if targets[rec] is not None else dict(targets[prep])
        while upto <= last:
            if actual[upto] is not None:
                cur = {**cur, **actual[upto]}
            upto += 1
        pose_a = {j: cur.get(j, home[j]) for j in end}
        t_last, t_rec, t_prep = timings[last].t, timings[rec].t, timings[prep].t
        t0 = max(t_rec - overlap, t_last)
        samples = blend_poses(pose_a, end, t0, t_prep, robot, dt=BLEND_DT)
        if not samples:
            continue
        skip.update((rec, prep))
        actual[prep] = samples[-1][1]
        actual[rec] = None
        reached = all(abs(samples[-1][1][j] - end[j]) < 1e-6 for j in end)
        extra[prep] = [
            Cue(
                t,
                pose,
                timings[prep].acc,
                None,
                None,
                {
                    "kind": "blend",
                    "from": slots[rec].gesture,
                    "to": slots[prep].gesture,
                    "from_use": a,
                    "to_use": b,
                    "alpha": round(alpha, 6),
                    "reached": reached,
                    "rule": "thesis eq. 5.9, normalised logistic, rate-limited",
                },
            )
            for t, pose, alpha in samples
        ]
    for k, cue in enumerate(cues):
        if k in extra:
            out.extend(extra[k])
        if cue is not None and k not in skip:
            out.append(cue)
    out.sort(key=lambda c: c.t)  # blends start before the recovery they replace
    return out


def scenario(
    uses: Sequence[GestureUse],
    robot: Robot,
    analysis: Analysis | None = None,
    *,
    factor: float = 0.1,
    spacing: float = 0.5,
    blend: str = "none",
    overlap: float = 0.25,
    scenario_source: str | None = None,
    preset: str = "thesis",
) -> Performance:
    """Perform a scenario to a song (scenario mode) or, without one, at an equal spacing.

    Parameters
    ----------
    uses : the expanded scenario (:func:`melomotion.gestures.expand`)
    analysis : the song, or None for the mechanical baseline
    factor : weight of the music's displacement (thesis: 0.1)
    spacing : seconds between strokes of the baseline
    blend, overlap : transitions between gestures
    preset : {"thesis", "expressive"}
        How the music modulates the strokes: ``thesis`` adds ``Pos * factor`` in each joint's
        direction (the library default); ``expressive`` (the command line's default) scales them
        by loudness and sets their speed and acceleration from loudness and articulation
        (:func:`melomotion.choreography.expressive.modulate_gestures`).
    """
    if preset not in ("thesis", "expressive"):
        raise InputError(None, f"unknown preset {preset!r}; available: expressive, thesis")
    if not 0 <= factor <= 10:
        raise InputError(None, f"factor must be at least 0 and at most 10, got {factor:g}")
    slots = flatten(uses)
    if analysis is None:
        timings = spaced_timings(len(slots), spacing)
        maxrange, preset, source = (
            1400.0,
            "baseline",
            {"path": None, "duration_s": len(slots) * spacing},
        )
    else:
        timings = marker_timings(analysis, len(slots))
        maxrange, source = analysis.maxrange, source_info(analysis)
    expressive = analysis is not None and preset == "expressive"
    cues = perform(
        slots,
        timings,
        robot,
        factor=0.0 if expressive else factor,
        maxrange=maxrange,
        blend=blend,
        overlap=overlap,
    )
    if expressive and analysis is not None:
        from .expressive import modulate_gestures

        cues = modulate_gestures(cues, analysis, robot, factor=factor)
    elif analysis is not None:
        preset = "thesis"
    return Performance(
        robot,
        "scenario",
        preset,
        tuple(cues),
        {**source, "scenario": scenario_source},
        {
            "factor": factor,
            "spacing": spacing if analysis is None else None,
            "blend": blend,
            "overlap": overlap,
            "strokes": len(slots),
            "gestures": [u.gesture.name for u in uses],
            "music_moves": "dance joints only",
            "maxrange_deg": MAXRANGE_DEG,
        },
    )
