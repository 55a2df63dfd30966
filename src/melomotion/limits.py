"""Cost limits, stated once, checked before the work starts.

A small file can ask for a huge amount of work (a 56-byte MIDI file with one tick per beat and one
delta of 0x0FFFFFFF asks for 268 million beats; a 425-byte scenario asks for ten thousand
repeats of a long gesture). Every reader and every entry point checks these bounds first and
refuses with one line naming the file and the bound, so memory and time grow with the music,
never with the numbers written in a file.

=======================  ==========  ==========================================================
``MAX_SONG_S``           3 hours      a song's length (MIDI, MusE, audio)
``MAX_BEATS``            100,000      beats of its grid (3 hours at 555 bpm)
``MAX_NOTES``            250,000      notes in one song file (a long orchestral MIDI has
                                      50,000-150,000); the parse stops when it is passed
``MAX_SCENARIO_USES``    2,000        gesture uses in a scenario after repeats are unrolled
``MAX_SCENARIO_S``       3 hours      a scene's length
``MAX_UPLOAD_BYTES``     20 MiB       a song uploaded to the studio (streamed, stopped there)
``MAX_JSON_BYTES``       1 MiB        a JSON request body in the studio
``MAX_JSON_DEPTH``       32           nesting of a JSON request body
``MAX_EDIT_BYTES``       32 MiB       an edited performance sent back by the studio's editor
                                      (a 10-minute dance is 1-3 MiB)
``MAX_STUDIO_NOTES``     100,000      notes of a song the studio accepts (generation is
                                      interactive there)
``JOB_TIMEOUT_S``        120 s        one studio job (analysis, generation, rendering)
=======================  ==========  ==========================================================
"""

from __future__ import annotations

MAX_SONG_S = 3 * 3600
MAX_BEATS = 100_000
MAX_NOTES = 250_000
MAX_SCENARIO_USES = 2_000
MAX_SCENARIO_S = 3 * 3600
MAX_UPLOAD_BYTES = 20 * 2**20
MAX_JSON_BYTES = 2**20
MAX_EDIT_BYTES = 32 * 2**20
MAX_JSON_DEPTH = 32
MAX_STUDIO_NOTES = 100_000
JOB_TIMEOUT_S = 120.0
