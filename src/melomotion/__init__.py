"""melomotion: make robots perform to music.

The pipeline runs one way, each stage a pure function over immutable data::

    song --read--> Score --analyze--> Analysis --choreograph--> Performance --> play/plot/export

Stages (one sub-package each): :mod:`melomotion.music` (Score, readers),
:mod:`melomotion.analysis` (beat grid, time markers, timed events, surfaces, LBDM),
:mod:`melomotion.robots` (robot models from YAML), :mod:`melomotion.choreography` (dance mode
and the Performance file), :mod:`melomotion.render` (plots and exports).

Vocabulary used throughout the code and the files
-------------------------------------------------
``t``         time in seconds from the start of the music (float)
``tick``      MIDI tick (int); ``ticks_per_beat`` from the file (MusE: 384)
``pitch``     MIDI note number 0..127 (60 = middle C)
``velocity``  note-on velocity 0..127; ``release_velocity`` the note-off velocity
``beat``      0-based index of a beat of ``ticks_per_beat`` ticks (the thesis's S1 grid)
angles        degrees, relative to the calibration zero of each joint; ``home`` is a pose in degrees
trajectories  arrays shaped ``(n_frames, n_joints)``

Ticks are converted to seconds in :mod:`melomotion.music.score` and nowhere else.
"""

__version__ = "0.1.0"
