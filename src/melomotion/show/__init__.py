"""Playing a show: clocks, the scheduler, audio, and the runner.

=====================  ==========================================================
:func:`plan_show`      when each command leaves (``t - lead``), with the bandwidth check
:func:`run_show`       play a performance on a driver, on the music's clock
:class:`SimulatedClock`, :class:`MonotonicClock`, :class:`AudioClock`
:class:`Player`        the song as sound; :class:`FakeSink` for machines with no sound card
=====================  ==========================================================
"""

from .clock import AudioClock, MonotonicClock, SimulatedClock
from .runner import ShowError, ShowLog, run_show
from .scheduler import Dispatch, Passage, Plan, plan_show

__all__ = [
    "AudioClock",
    "Dispatch",
    "MonotonicClock",
    "Passage",
    "Plan",
    "ShowError",
    "ShowLog",
    "SimulatedClock",
    "plan_show",
    "run_show",
]
