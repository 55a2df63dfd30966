"""One API for the three modes, shared by every face (the command line, the studio, batch).

Each mode has a typed option object that validates itself (errors name the option as the API
does, not as one face spells it) and builds a performance:

=====================  ====================================================================
:class:`DanceOptions`     the thesis's Free mode and the expressive preset (:func:`.dance`)
:class:`ScenarioOptions`  a scenario of gestures with a song's timing (:func:`.scenario`)
:class:`ImproviseOptions` gestures chosen from the melody (:func:`.improvise`)
:func:`options_for`       a mode's options from a plain mapping (a request body, a batch job)
:func:`song_analysis`     read and analyse a song as the options say (tempo, melody track)
=====================  ====================================================================

Example::

    opts = DanceOptions(preset="expressive", beat_track=1)
    perf = opts.build(song_analysis("song.mid", opts), load_robot("khr1"))
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from typing import Any

from .choreography.presets import PRESETS
from .errors import InputError

MODES = ("dance", "scenario", "improvise")
BLENDS = ("none", "sigmoid")
IDLE = ("none", "breathing")


def _number(name: str, v, lo: float, hi: float, *, whole: bool = False, open_lo: bool = False):
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(None, f"{name} must be a number, got {v!r}")
    if whole and v != int(v):
        raise InputError(None, f"{name} must be a whole number, got {v!r}")
    if (v <= lo if open_lo else v < lo) or v > hi:
        low = f"greater than {lo:g}" if open_lo else f"at least {lo:g}"
        raise InputError(None, f"{name} must be {low} and at most {hi:g}, got {v:g}")
    return int(v) if whole else float(v)


def _choice(name: str, v, allowed: tuple[str, ...]) -> str:
    if v not in allowed:
        raise InputError(None, f"{name} must be one of {', '.join(allowed)}, got {v!r}")
    return v


@dataclass(frozen=True)
class SongOptions:
    """How the song is read: ``tempo`` (bpm, instead of the file's), the melody ``track``, and
    the ``analyzer`` that transcribes a recording (:data:`melomotion.music.analyzers.NAMES`;
    ``None``: the default, ``neural`` when installed)."""

    tempo: float | None = None
    track: int | None = None
    analyzer: str | None = None

    def validate(self) -> SongOptions:
        if self.analyzer is not None:
            from .music.analyzers import NAMES

            _choice("analyzer", self.analyzer, NAMES)
        if self.tempo is not None:
            _number("tempo", self.tempo, 0, 2000, open_lo=True)
        if self.track is not None:
            _number("track", self.track, 0, 10_000, whole=True)
        return self


@dataclass(frozen=True)
class DanceOptions(SongOptions):
    """Dance mode: ``preset`` (expressive or thesis), ``beat_track`` (expressive: the track whose
    onsets drive the head and base), ``idle`` (none, or breathing while nothing plays)."""

    preset: str = "expressive"
    beat_track: int | None = None
    idle: str = "none"

    def validate(self) -> DanceOptions:
        SongOptions.validate(self)
        _choice("preset", self.preset, PRESETS)
        _choice("idle", self.idle, IDLE)
        if self.beat_track is not None:
            _number("beat_track", self.beat_track, 0, 10_000, whole=True)
        return self

    def build(self, analysis, robot):
        from .choreography.free import dance

        self.validate()
        perf = dance(analysis, robot, preset=self.preset, beat_track=self.beat_track)
        if self.idle == "breathing":
            from .motion.ambient import add_breathing

            perf = add_breathing(perf)
        return perf


@dataclass(frozen=True)
class _GestureOptions(SongOptions):
    preset: str = "expressive"
    factor: float = 0.1
    blend: str = "none"
    overlap: float = 0.25

    def validate(self):
        SongOptions.validate(self)
        _choice("preset", self.preset, PRESETS)
        _choice("blend", self.blend, BLENDS)
        _number("factor", self.factor, 0, 10)
        _number("overlap", self.overlap, 0, 10)
        return self


@dataclass(frozen=True)
class ScenarioOptions(_GestureOptions):
    """Scenario mode: ``factor`` (weight of the music's displacement), ``spacing`` (seconds
    between strokes without a song), ``blend`` (none or sigmoid) and its ``overlap`` (s)."""

    spacing: float = 0.5

    def validate(self) -> ScenarioOptions:
        _GestureOptions.validate(self)
        _number("spacing", self.spacing, 0, 60, open_lo=True)
        return self

    def build(self, uses, robot, analysis=None, *, source: str | None = None):
        from .choreography.scene import scenario

        self.validate()
        return scenario(
            uses,
            robot,
            analysis,
            factor=self.factor,
            spacing=self.spacing,
            blend=self.blend,
            overlap=self.overlap,
            scenario_source=source,
            preset=self.preset,
        )


@dataclass(frozen=True)
class ImproviseOptions(_GestureOptions):
    """Gesture mode: ``seed`` of the gesture choice, and the gesture options of a scenario."""

    seed: int = 0

    def validate(self) -> ImproviseOptions:
        _GestureOptions.validate(self)
        _number("seed", self.seed, 0, 2**31 - 1, whole=True)
        return self

    def build(self, analysis, robot, library):
        from .choreography.gesture_mode import improvise

        self.validate()
        return improvise(
            analysis,
            robot,
            library,
            seed=self.seed,
            factor=self.factor,
            blend=self.blend,
            overlap=self.overlap,
            preset=self.preset,
        )


OPTIONS = {"dance": DanceOptions, "scenario": ScenarioOptions, "improvise": ImproviseOptions}


def option_names(mode: str) -> list[str]:
    """The options a mode takes, by their API names."""
    return [f.name for f in fields(OPTIONS[_choice("mode", mode, MODES)])]


def options_for(mode: str, values: dict[str, Any] | None = None):
    """A mode's validated options from a mapping (unknown keys are refused, ``None`` means the
    default), e.g. a studio request body or a batch job."""
    cls = OPTIONS[_choice("mode", mode, MODES)]
    values = dict(values or {})
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise InputError(
            None,
            f"{mode} takes no option {', '.join(unknown)}; options: {', '.join(sorted(names))}",
        )
    given = {k: v for k, v in values.items() if v is not None}
    for k in ("track", "beat_track", "seed"):
        if k in given and isinstance(given[k], float) and given[k] == int(given[k]):
            given[k] = int(given[k])
    return cls(**given).validate()


def song_analysis(path: str | os.PathLike, opts: SongOptions, *, max_notes: int | None = None):
    """Read and analyse a song as ``opts`` say: its tempo (or ``opts.tempo``) and melody track."""
    from .analysis import analyze
    from .music import read_song

    opts.validate()
    score = read_song(path, max_notes=max_notes, analyzer=opts.analyzer)
    if opts.tempo is not None:
        score = score.with_tempo(opts.tempo)
    return analyze(score, track=opts.track)
