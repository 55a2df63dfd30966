"""Choreography: from an Analysis and a Robot to a Performance.

=======================  ==========================================================
:func:`dance`            dance mode (the thesis's Free mode)
:class:`Performance`     the central artefact; :func:`load_performance` reads a file
=======================  ==========================================================
"""

from .dance import dance
from .performance import Cue, Performance, load_performance, performance_from_dict
from .presets import PRESETS, get_preset

__all__ = [
    "PRESETS",
    "Cue",
    "Performance",
    "dance",
    "get_preset",
    "load_performance",
    "performance_from_dict",
]
