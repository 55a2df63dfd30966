"""Dance mode (the thesis's Free mode, section 5.3.3): the music becomes the motion directly.

Each timed event becomes one cue at its time marker. Its displacement ``Pos`` moves every joint the
robot file marks for dance (``dance: true``) away from home in the joint's allowed direction
(thesis Table 5.3): ``negative`` joints subtract, ``positive`` joints add, ``both`` joints alternate
(the first event adds). Targets are clamped to the joint limits, after the thesis system's
absolute value of a negative ASC16 count (:func:`_thesis_target`); the event's ``Acc`` becomes the
cue's acceleration.

Example: the first event of the thesis's Fig. 5.3 snippet at 120 bpm (Pos 1357.58, Acc 44.375) on
the AL5A gives base 2660, shoulder 1202.42, elbow 1202.42, head 2660 ASC16 counts at t = 1.9948 s;
the second (Pos 5600) gives 2660 on all four joints (thesis Table 5.4 row 2).
"""

from __future__ import annotations

import os

from .._io import sha256_file
from ..analysis import Analysis
from ..errors import InputError
from ..performance import Cue, Performance
from ..robots import Robot
from .presets import get_preset

_SIGN = {"positive": 1, "negative": -1}


def dance(
    analysis: Analysis, robot: Robot, *, preset: str = "thesis", beat_track: int | None = None
) -> Performance:
    """Generate a dance from an analysed song.

    Parameters
    ----------
    analysis : Analysis
        From :func:`melomotion.analysis.analyze` (MIDI, MusE or audio alike).
    robot : Robot
    preset : {"thesis", "expressive"}
        ``thesis`` reproduces the thesis (the library default, the regression anchor);
        ``expressive`` is the command line's default (:mod:`.expressive`).
    beat_track : int, optional
        For ``expressive``: the track whose onsets drive the head and base.

    Returns
    -------
    Performance
        One cue per beat that has notes, every target inside the joint limits.
    """
    p = get_preset(preset)
    if p.name == "expressive":
        return _expressive(analysis, robot, p, beat_track)
    joints = robot.dance_joints
    if not joints:
        raise InputError(None, f"robot {robot.name!r} marks no joint for dance (set dance: true)")
    scale = p.maxrange_deg / analysis.maxrange
    cues = []
    for i, ev in enumerate(analysis.events):
        both = p.first_sign if i % 2 == 0 else -p.first_sign
        pos = ev.pos * scale
        targets = {
            j.name: _thesis_target(j, j.home + _SIGN.get(j.directions, both) * pos) for j in joints
        }
        n = ev.note
        cues.append(
            Cue(
                t=ev.t,
                targets=targets,
                acceleration=ev.acc,
                cause={
                    "kind": "note",
                    "beat": ev.beat,
                    "tick": n.start_tick,
                    "pitch": n.pitch,
                    "velocity": n.velocity,
                    "duration_ticks": n.duration_ticks,
                    "pos": ev.pos,
                    "rule": "thesis free mode: one event per beat",
                },
            )
        )
    return _danced(
        analysis,
        robot,
        p,
        cues,
        {
            "basenote": analysis.basenote,
            "maxrange": analysis.maxrange,
            "max_acc": analysis.max_acc,
        },
    )


def _thesis_target(joint, degrees: float) -> float:
    """The thesis system's clamp: where ``home +/- Pos`` falls below zero ASC16 counts, it took
    the absolute value before clamping to the limits (``limitpos(abs(x))`` in the thesis author's
    code). That is why Table 5.4 row 2 (Pos 5600) is 2660 counts on all four AL5A joints, not
    1000. Joints without an ASC16 calibration are only clamped."""
    cal = joint.controllers.get("asc16")
    if cal is not None:
        counts = cal.to_units(degrees)
        if counts < 0:
            degrees = cal.to_degrees(-counts)
    return joint.clamp(degrees)


def _expressive(analysis: Analysis, robot: Robot, p, beat_track: int | None) -> Performance:
    from .expressive import expressive_cues

    tracks = analysis.score.tracks
    beat = None
    if beat_track is not None:
        if not 0 <= beat_track < len(tracks):
            raise InputError(
                analysis.source,
                f"beat track {beat_track} does not exist; tracks with notes "
                f"are 0..{len(tracks) - 1}",
            )
        beat = tracks[beat_track]
    else:
        beat = next((t for t in tracks if t.is_drum), None)
    if beat is not None and beat.index == analysis.track.index:
        beat = None
    cues = expressive_cues(analysis, robot, p, beat)
    return _danced(analysis, robot, p, cues, {"beat_track": None if beat is None else beat.index})


def _danced(analysis: Analysis, robot: Robot, p, cues, extra: dict) -> Performance:
    """The dance-mode Performance of ``cues``, its parameters the preset's and ``extra``."""
    return Performance(
        robot=robot,
        mode="dance",
        preset=p.name,
        cues=tuple(cues),
        source=source_info(analysis),
        parameters={**p.to_dict(), **extra},
    )


def source_info(analysis: Analysis) -> dict:
    """The ``source`` block of a performance: which song, which track, how long, which tempo
    (and, for a recording, which analyzer transcribed it). ``tempo_map`` is the song's tempo as
    ``[quarter note, bpm]`` pairs, each tempo from that quarter note (counted from 0) on: what a
    DAW's clock, which counts quarter notes, is followed by (``listen --follow``)."""
    path = analysis.source
    tm = analysis.score.tempo_map
    sha = sha256_file(path) if path and os.path.isfile(path) else None
    audio = analysis.score.audio
    extra = {"analyzer": audio["analyzer"]} if audio and audio.get("analyzer") else {}
    return {
        **extra,
        "path": path,
        "sha256": sha,
        "track": analysis.track.index,
        "track_name": analysis.track.name,
        "duration_s": analysis.duration_s,
        "tempo_bpm": analysis.score.tempo_overridden,
        "tempo_map": [
            [round(tick / tm.ticks_per_beat, 6), round(60e6 / us, 6)] for tick, us in tm.changes
        ],
    }
