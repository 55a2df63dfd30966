"""Gesture mode (thesis 5.3.5, designed but never built there): the robot chooses its own scenario
from the music, then performs it as in scenario mode.

The melody is read surface by surface (melodic surfaces separated by rests, thesis 5.3.1.2.3).
Inside a surface, a gesture is chosen for the next few timed events (a *window* of up to four), by
these rules, in order:

1. ``sustained``: the window's notes last 1.5 beats or more on average -> an iconic gesture;
2. ``rising``: the window climbs 3 semitones or more -> an upward deictic gesture (``point_up*``);
3. ``falling``: it falls 3 semitones or more -> a downward deictic gesture (``point_down*``);
4. ``repeated``: every interval in the window has the same size (repeated notes, or a figure going
   back and forth by one interval) -> a beat gesture;
5. ``leap``: otherwise, a leap of 7 semitones or more in it -> another deictic gesture (left, right,
   forward, back);
6. ``steady``: otherwise a beat gesture.

Among the gestures that fit, a random generator picks one; it is seeded with ``seed`` and the
melody's pitches, so the same seed and song give the same performance and another song another one.
The same gesture is not chosen a fourth time in a row unless the window's notes repeat the previous
window's (the music itself repeats). The gesture's strokes take the window's time markers (and Acc,
Pos) in turn; strokes left over when the surface ends are spread evenly up to the surface's end.
After a surface, a rest of two beats or more sends the robot home (``rest -> home``), a shorter one
holds (``rest -> hold``, a cue with no targets). Every cue's ``cause`` names the rule.
"""

from __future__ import annotations

import random
import zlib

from ..analysis import Analysis
from ..analysis.surfaces import Rest, Surface
from ..errors import InputError
from ..gestures.model import HOME, Gesture, GestureLibrary
from ..gestures.scenario import GestureUse
from ..performance import Cue, Performance
from ..robots import Robot
from .free import source_info
from .scene import MAXRANGE_DEG, Timing, flatten, perform

WINDOW = 4
LONG_REST_BEATS = 2


def classify(window, ticks_per_beat: int) -> tuple[str, str]:
    """(rule, category wanted) for a window of timed events; see the module docstring."""
    pitches = [e.pitch for e in window]
    steps = [b - a for a, b in zip(pitches, pitches[1:], strict=False)]
    beats = sum(e.note.duration_ticks for e in window) / len(window) / ticks_per_beat
    if beats >= 1.5:
        return "sustained", "iconic"
    rise = pitches[-1] - pitches[0]
    if rise >= 3:
        return "rising", "deictic_up"
    if rise <= -3:
        return "falling", "deictic_down"
    if steps and len({abs(s) for s in steps}) == 1:
        return "repeated", "beat"
    if steps and max(abs(s) for s in steps) >= 7:
        return "leap", "deictic_side"
    return "steady", "beat"


def _candidates(lib: GestureLibrary, want: str) -> list[Gesture]:
    gs = [g for g in lib.gestures.values() if g.category != HOME]
    if want == "deictic_up":
        pick = [g for g in gs if g.category == "deictic" and "up" in g.name]
    elif want == "deictic_down":
        pick = [g for g in gs if g.category == "deictic" and "down" in g.name]
    elif want == "deictic_side":
        pick = [
            g for g in gs if g.category == "deictic" and "up" not in g.name and "down" not in g.name
        ]
    else:
        pick = [g for g in gs if g.category == want]
    if not pick:  # a user library without that kind: any deictic, then anything
        pick = [g for g in gs if g.category == want.split("_")[0]] or gs
    return sorted(pick, key=lambda g: g.name)


def improvise(
    analysis: Analysis,
    robot: Robot,
    library: GestureLibrary,
    *,
    seed: int = 0,
    factor: float = 0.1,
    blend: str = "none",
    overlap: float = 0.25,
    preset: str = "thesis",
) -> Performance:
    """Choose gestures from the melody and perform them (see the module docstring).

    ``preset="expressive"`` (the command line's default) modulates the strokes by loudness and
    articulation (:func:`melomotion.choreography.expressive.modulate_gestures`) instead of the
    thesis's ``Pos * factor`` offset.
    """
    if preset not in ("thesis", "expressive"):
        raise InputError(None, f"unknown preset {preset!r}; available: expressive, thesis")
    if not any(g.category != HOME for g in library.gestures.values()):
        raise InputError(
            library.source, f"the gesture library for {robot.name!r} has no gestures to choose from"
        )
    events = list(analysis.events)
    rng = random.Random(f"{seed}:{zlib.crc32(bytes(e.pitch for e in events))}")
    tpb = analysis.ticks_per_beat
    by_beat = {e.beat: e for e in events}
    uses: list[GestureUse] = []
    timings: list[Timing] = []
    rest_cues: list[Cue] = []
    history: list[str] = []
    prev_window: list[int] | None = None
    for seg in analysis.segments:
        if isinstance(seg, Rest):
            if not uses and not rest_cues:
                continue  # the silence before the music: the robot is at home already
            if seg.n_beats >= LONG_REST_BEATS:
                targets = {j.name: j.home for j in robot.joints if j.dance}
                rule = "rest -> home"
            else:
                targets, rule = {}, "rest -> hold"
            rest_cues.append(
                Cue(
                    seg.start_s,
                    targets,
                    None,
                    None,
                    seg.duration_s,
                    {"kind": "rest", "rule": rule, "beats": seg.n_beats},
                )
            )
            continue
        assert isinstance(seg, Surface)
        seg_events = [
            by_beat[b] for b in range(seg.first_beat, seg.first_beat + seg.n_beats) if b in by_beat
        ]
        i = 0
        while i < len(seg_events):
            window = seg_events[i : i + WINDOW]
            rule, want = classify(window, tpb)
            cands = _candidates(library, want)
            pitches = [e.pitch for e in window]
            repeats_music = prev_window == pitches
            choice = rng.choice(cands)
            if len(history) >= 3 and history[-3:] == [choice.name] * 3 and not repeats_music:
                others = [g for g in cands if g.name != choice.name] or [
                    g
                    for g in library.gestures.values()
                    if g.category != HOME and g.name != choice.name
                ]
                if others:
                    choice = rng.choice(sorted(others, key=lambda g: g.name))
            history.append(choice.name)
            prev_window = pitches
            n = choice.n_strokes
            mine = seg_events[i : i + n]
            extra = {"rule": rule, "chosen_for": want, "window_pitches": pitches}
            for e in mine:
                timings.append(Timing(e.t, e.acc, e.pos, analysis.events.index(e), None, extra))
            left = n - len(mine)
            if left:
                t_last = mine[-1].t
                gap = max(seg.end_s - t_last, 0.05 * (left + 1)) / (left + 1)
                for k in range(1, left + 1):
                    timings.append(
                        Timing(
                            t_last + k * gap,
                            mine[-1].acc,
                            mine[-1].pos,
                            None,
                            None,
                            {**extra, "filled": True},
                        )
                    )
            uses.append(GestureUse(len(uses), choice, False, len(uses), 0))
            i += n
    if not uses:
        raise InputError(analysis.source, "the song has no melodic surfaces to gesture to")
    slots = flatten(uses)
    expressive = preset == "expressive"
    cues = perform(
        slots,
        timings,
        robot,
        factor=0.0 if expressive else factor,
        maxrange=analysis.maxrange,
        blend=blend,
        overlap=overlap,
    )
    merged = sorted([*cues, *rest_cues], key=lambda c: c.t)
    if expressive:
        from .expressive import modulate_gestures

        merged = modulate_gestures(merged, analysis, robot, factor=factor)
    return Performance(
        robot,
        "improvise",
        preset,
        tuple(merged),
        source_info(analysis),
        {
            "seed": seed,
            "factor": factor,
            "blend": blend,
            "overlap": overlap,
            "window": WINDOW,
            "gestures": [u.gesture.name for u in uses],
            "music_moves": "dance joints only",
            "maxrange_deg": MAXRANGE_DEG,
        },
    )
