"""Gestures and scenarios: the pre-programmed motion a robot actor performs.

=========================  ==========================================================
:class:`Gesture`           ``P S+ R`` (thesis eq. 5.4), made of :class:`Stroke` s
:func:`load_library`       a gesture library file, or a robot's built-in library
:func:`load_scenario`      a scenario file (ordered gesture uses with repeat and invert)
:func:`expand`             a scenario -> the gestures to perform, inverted and repeated
:func:`collisions`         the arm self-collision test
:func:`blend`              sigmoid transitions between gestures (thesis eq. 5.9)
=========================  ==========================================================
"""

from .collision import collisions
from .model import CATEGORIES, Gesture, GestureError, GestureLibrary, Stroke, load_library
from .scenario import Scenario, expand, invert, load_scenario, scenario_from_dict
from .transitions import blend, normalized_logistic

__all__ = [
    "CATEGORIES",
    "Gesture",
    "GestureError",
    "GestureLibrary",
    "Scenario",
    "Stroke",
    "blend",
    "collisions",
    "expand",
    "invert",
    "load_library",
    "load_scenario",
    "normalized_logistic",
    "scenario_from_dict",
]
