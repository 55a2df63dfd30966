"""melomotion: make robots perform to music.

The pipeline runs one way, each stage a pure function over immutable data::

    song --read--> Score --analyze--> Analysis --choreograph--> Performance --> play/plot/export

Stages (one sub-package each, each importing only the stages to its left and the contracts):
:mod:`melomotion.music` (Score, readers, synthesis), :mod:`melomotion.analysis` (beat grid, time
markers, timed events, surfaces, LBDM, dynamics), :mod:`melomotion.choreography` (the presets and
the three modes), :mod:`melomotion.motion` (the commanded trajectory, the servo model, shaping,
idle motion), :mod:`melomotion.drivers` and :mod:`melomotion.show` (controllers and the show),
:mod:`melomotion.sim`, :mod:`melomotion.render`, :mod:`melomotion.evaluate`.

Contracts every stage may import: :mod:`melomotion.music.score` (Score), :mod:`melomotion.robots`
(Robot), :mod:`melomotion.performance` (Performance, the central artefact). :mod:`melomotion.modes`
is the one API of the modes (typed options that build a performance), shared by the command line,
the studio and batch, the places that wire stages together.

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
