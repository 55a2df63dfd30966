"""Choreography: from an Analysis, a Robot (and gestures) to a Performance.

=======================  ==========================================================
:func:`dance`            dance mode (the thesis's Free mode)
:func:`scenario`         scenario mode: a directed scene timed by the music (or evenly spaced)
:func:`improvise`        gesture mode: gestures chosen from the melody
:class:`Performance`     the central artefact; :func:`load_performance` reads a file
=======================  ==========================================================
"""

from ..performance import Cue, Performance, load_performance, performance_from_dict
from .free import dance
from .gesture_mode import improvise
from .presets import PRESETS, get_preset
from .scene import scenario

__all__ = [
    "PRESETS",
    "Cue",
    "Performance",
    "dance",
    "get_preset",
    "improvise",
    "load_performance",
    "performance_from_dict",
    "scenario",
]
