"""Reading songs into a :class:`~melomotion.music.score.Score`.

=====================  ==========================================================
:func:`read_song`      any supported song file, chosen by its content and extension
:func:`read_midi`      Standard MIDI Files (``.mid``, ``.midi``, ``.rmi``)
:func:`read_muse`      MusE projects (``.med``)
:func:`read_audio_song`  recordings (WAV, FLAC, OGG, MP3), transcribed (:mod:`.audio`)
:func:`write_midi`     a Score back to a type 1 MIDI file
:func:`select_track`   the melody track
=====================  ==========================================================
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError
from .midi import read_midi, write_midi
from .muse import read_muse
from .score import Note, Score, TempoMap, TimeSignature, Track, select_track

MIDI_SUFFIXES = (".mid", ".midi", ".smf", ".rmi", ".kar")
AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".oga", ".mp3", ".aiff", ".aif")
MUSE_SUFFIXES = (".med",)
SONG_SUFFIXES = MIDI_SUFFIXES + MUSE_SUFFIXES + AUDIO_SUFFIXES  # every song file melomotion reads


def read_song(
    path: str | os.PathLike, *, max_notes: int | None = None, analyzer: str | None = None
) -> Score:
    """Read a song file, whatever its kind.

    The kind comes from the file's first bytes (``MThd``/``RIFF`` for MIDI, ``<`` for MusE XML),
    so a misnamed file is still read; an unknown kind is an :class:`InputError`. ``max_notes``
    (default :data:`melomotion.limits.MAX_NOTES`) refuses bigger songs as soon as it is passed.
    ``analyzer`` names how a recording is transcribed (:mod:`.analyzers`; MIDI and MusE files
    ignore it).
    """
    p = Path(path)
    if not p.exists():
        raise InputError(p, "file not found")
    if p.is_dir():
        raise InputError(p, "is a directory, expected a song file")
    try:
        with open(p, "rb") as f:
            head = f.read(64)
    except OSError as exc:
        raise InputError(p, f"cannot read: {exc.strerror or exc}") from None
    if not head:
        raise InputError(p, "file is empty")
    suffix = p.suffix.lower()
    if (
        suffix in AUDIO_SUFFIXES
        or head.startswith(
            (b"fLaC", b"OggS", b"ID3", b"\xff\xfb", b"\xff\xf3", b"\xff\xf2", b"FORM")
        )
        or (head.startswith(b"RIFF") and head[8:12] == b"WAVE")
    ):
        from .audio import read_audio_song

        return read_audio_song(p, analyzer)
    if head.startswith((b"MThd", b"RIFF")):
        return read_midi(p, max_notes=max_notes)
    if head.lstrip().startswith(b"<"):
        return read_muse(p, max_notes=max_notes)
    if suffix in MIDI_SUFFIXES:
        return read_midi(p, max_notes=max_notes)  # reports "not a MIDI file"
    if suffix in MUSE_SUFFIXES:
        return read_muse(p, max_notes=max_notes)
    raise InputError(
        p, "unknown song format (expected MIDI, a MusE .med project, or WAV/FLAC/OGG/MP3)"
    )


__all__ = [
    "AUDIO_SUFFIXES",
    "MIDI_SUFFIXES",
    "MUSE_SUFFIXES",
    "SONG_SUFFIXES",
    "Note",
    "Score",
    "TempoMap",
    "TimeSignature",
    "Track",
    "read_midi",
    "read_muse",
    "read_song",
    "select_track",
    "write_midi",
]
