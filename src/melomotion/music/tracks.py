"""What a song's tracks are: the listing behind ``melomotion tracks`` and the studio's song panel.

:func:`track_summaries` describes every track that has notes (the indices ``--track N`` and
``--tracks melody=N,beat=M`` take): name, channel, program and its General MIDI instrument name,
drum or not, note count, pitch range, median pitch, and which one the automatic melody rule picks
and why. A recording is one transcribed track.
"""

from __future__ import annotations

from typing import Any

from .score import Score, median_pitch, melody_choice

# General MIDI level 1 program names, programs 0..127 (MIDI Manufacturers Association, GM 1 spec)
GM_PROGRAMS = (
    "Acoustic Grand Piano", "Bright Acoustic Piano", "Electric Grand Piano", "Honky-tonk Piano",
    "Electric Piano 1", "Electric Piano 2", "Harpsichord", "Clavinet",
    "Celesta", "Glockenspiel", "Music Box", "Vibraphone",
    "Marimba", "Xylophone", "Tubular Bells", "Dulcimer",
    "Drawbar Organ", "Percussive Organ", "Rock Organ", "Church Organ",
    "Reed Organ", "Accordion", "Harmonica", "Tango Accordion",
    "Acoustic Guitar (nylon)", "Acoustic Guitar (steel)", "Electric Guitar (jazz)",
    "Electric Guitar (clean)", "Electric Guitar (muted)", "Overdriven Guitar",
    "Distortion Guitar", "Guitar Harmonics",
    "Acoustic Bass", "Electric Bass (finger)", "Electric Bass (pick)", "Fretless Bass",
    "Slap Bass 1", "Slap Bass 2", "Synth Bass 1", "Synth Bass 2",
    "Violin", "Viola", "Cello", "Contrabass",
    "Tremolo Strings", "Pizzicato Strings", "Orchestral Harp", "Timpani",
    "String Ensemble 1", "String Ensemble 2", "Synth Strings 1", "Synth Strings 2",
    "Choir Aahs", "Voice Oohs", "Synth Voice", "Orchestra Hit",
    "Trumpet", "Trombone", "Tuba", "Muted Trumpet",
    "French Horn", "Brass Section", "Synth Brass 1", "Synth Brass 2",
    "Soprano Sax", "Alto Sax", "Tenor Sax", "Baritone Sax",
    "Oboe", "English Horn", "Bassoon", "Clarinet",
    "Piccolo", "Flute", "Recorder", "Pan Flute",
    "Blown Bottle", "Shakuhachi", "Whistle", "Ocarina",
    "Lead 1 (square)", "Lead 2 (sawtooth)", "Lead 3 (calliope)", "Lead 4 (chiff)",
    "Lead 5 (charang)", "Lead 6 (voice)", "Lead 7 (fifths)", "Lead 8 (bass + lead)",
    "Pad 1 (new age)", "Pad 2 (warm)", "Pad 3 (polysynth)", "Pad 4 (choir)",
    "Pad 5 (bowed)", "Pad 6 (metallic)", "Pad 7 (halo)", "Pad 8 (sweep)",
    "FX 1 (rain)", "FX 2 (soundtrack)", "FX 3 (crystal)", "FX 4 (atmosphere)",
    "FX 5 (brightness)", "FX 6 (goblins)", "FX 7 (echoes)", "FX 8 (sci-fi)",
    "Sitar", "Banjo", "Shamisen", "Koto",
    "Kalimba", "Bagpipe", "Fiddle", "Shanai",
    "Tinkle Bell", "Agogo", "Steel Drums", "Woodblock",
    "Taiko Drum", "Melodic Tom", "Synth Drum", "Reverse Cymbal",
    "Guitar Fret Noise", "Breath Noise", "Seashore", "Bird Tweet",
    "Telephone Ring", "Helicopter", "Applause", "Gunshot",
)  # fmt: skip

_NAMES = ("C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B")


def note_name(pitch: int) -> str:
    """Scientific pitch name of a MIDI note: 60 is C4."""
    return f"{_NAMES[pitch % 12]}{pitch // 12 - 1}"


def instrument_name(program: int | None, is_drum: bool) -> str:
    if is_drum:
        return "drums"
    if program is None:
        return "-"
    return GM_PROGRAMS[program] if 0 <= program < 128 else f"program {program}"


def track_summaries(score: Score) -> dict[str, Any]:
    """Every track with notes, and the automatic melody rule's choice.

    Returns
    -------
    dict
        ``{"source", "kind", "melody": {"track", "reason"}, "tracks": [{"index", "name",
        "channel", "program", "instrument", "drum", "notes", "lowest", "highest",
        "median_pitch", "melody"}]}``; ``channel`` is 1-based as musicians count (10 = drums).
    """
    chosen, reason = melody_choice(score)
    rows = []
    for tr in score.tracks:
        lo, hi = tr.pitch_range
        rows.append(
            {
                "index": tr.index,
                "name": tr.name,
                "channel": None if tr.channel is None else tr.channel + 1,
                "program": tr.program,
                "instrument": instrument_name(tr.program, tr.is_drum),
                "drum": tr.is_drum,
                "notes": len(tr.notes),
                "lowest": lo,
                "highest": hi,
                "median_pitch": median_pitch(tr),
                "melody": tr.index == chosen.index,
            }
        )
    kind = "recording" if score.audio is not None else "notes"
    if kind == "recording":
        reason = "a recording is one transcribed track"
    return {
        "source": score.source,
        "kind": kind,
        "melody": {"track": chosen.index, "reason": reason},
        "tracks": rows,
    }
