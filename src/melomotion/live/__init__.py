"""Live performance: the robot follows music as it is played, and a show-control desk fires cues.

- :mod:`.midi`: notes from a keyboard or a DAW (a MIDI input port) drive the robot as they are
  played, with the thesis's Free-mode rules on the live note stream (:class:`LiveNotes`).
- :mod:`.clock_follow`: a prepared performance follows a DAW's MIDI clock and Song Position.
- :mod:`.listen`: audio heard live (a sound card, or a recording at real-time pace): moves that
  land on the predicted beats.
- :mod:`.show_control`: a cue list of prepared performances fired by MIDI Show Control (GO, STOP,
  RESUME with cue numbers) or OSC (``/melomotion/go <cue>``, ``/melomotion/stop``,
  ``/melomotion/home``), as theatre desks such as QLab send them; STOP and home always win.
- :mod:`.log`: the JSON-lines log of what was heard and sent, on one stated clock.

Every command goes through the driver's safety gate (joint limits, speed limits), as in ``play``.
"""

from .clock_follow import ClockFollower, follow_clock
from .log import LiveLog
from .midi import LiveNotes, QueuePort, run_midi
from .show_control import CueList, ShowControl, parse_msc

__all__ = [
    "ClockFollower",
    "CueList",
    "LiveLog",
    "LiveNotes",
    "QueuePort",
    "ShowControl",
    "follow_clock",
    "parse_msc",
    "run_midi",
]
