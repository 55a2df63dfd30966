"""Write the bundled example songs as MIDI files.

Both works are in the public domain; these files are the project's own engravings of their openings
(not copies of anyone's MIDI file):

- ``mozart_k545.mid``: W. A. Mozart, Piano Sonata No. 16 in C major, K. 545, I. Allegro, bars 1-8
  (right hand melody on channel 1, Alberti bass on channel 2), 132 bpm.
- ``beethoven_5.mid``: L. van Beethoven, Symphony No. 5 in C minor, Op. 67, I. Allegro con brio,
  bars 1-21 (melody with octave doublings, strings), with the fermatas written as tempo changes, so
  the file has several tempos.

Run ``python examples/compose_songs.py`` to regenerate ``src/melomotion/data/songs/``; the test
suite checks that the committed files match what this script writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

from melomotion.music.midi import write_midi
from melomotion.music.score import RawTrack, TempoMap, TimeSignature, build_score

TPB = 480
OUT = Path(__file__).resolve().parent.parent / "src" / "melomotion" / "data" / "songs"
NAMES = {"C": 0, "D": 2, "E": 4, "F": 5, "G": 7, "A": 9, "B": 11}


def pitch(name: str) -> int:
    """'C5' -> 72, 'Eb4' -> 63, 'F#3' -> 54."""
    letter, rest = name[0], name[1:]
    alter = 0
    while rest and rest[0] in "#b":
        alter += 1 if rest[0] == "#" else -1
        rest = rest[1:]
    return 12 * (int(rest) + 1) + NAMES[letter] + alter


def line(spec: str, start: int = 0, velocity: int = 80, legato: float = 0.92):
    """Notes from 'C5/2 E5/4 r/8 ...' (duration as a fraction of a whole note; '.' dots it)."""
    notes, tick = [], start
    for tok in spec.split():
        name, dur = tok.split("/")
        dotted = dur.endswith(".")
        ticks = 4 * TPB // int(dur.rstrip("."))
        ticks = ticks * 3 // 2 if dotted else ticks
        vel = velocity
        if "!" in name:  # accent
            name, vel = name.replace("!", ""), min(127, velocity + 20)
        if name != "r":
            for p in name.split("+"):  # chords: C4+E4
                notes.append((tick, max(1, int(ticks * legato)), pitch(p), vel, 64))
        tick += ticks
    return notes


def k545():
    rh = line(
        "C5!/2 E5/4 G5/4 B4/4. C5/16 D5/16 C5/2 A5!/2 G5/4 C6/4 G5/4 F5/8 E5/8 F5/8 E5/8 D5/4 "
        "A4/16 B4/16 C5/16 D5/16 E5/16 F5/16 G5/16 A5/16 G4/16 A4/16 B4/16 C5/16 D5/16 E5/16 F5/16 G5/16 "
        "F4/16 G4/16 A4/16 B4/16 C5/16 D5/16 E5/16 F5/16 E4/16 F4/16 G4/16 A4/16 B4/16 C5/16 D5/16 E5/16 "
        "D4/16 E4/16 F4/16 G4/16 A4/16 B4/16 C5/16 D5/16 C4/16 D4/16 E4/16 F4/16 G4/16 A4/16 B4/16 C5/16 "
        "D5/4 G4/4 C5!/2",
        velocity=84,
    )
    alberti = {
        "C": "C4 G4 E4 G4",
        "G7": "D4 G4 F4 G4",
        "F": "C4 A4 F4 A4",
        "G": "B3 G4 D4 G4",
        "Am": "C4 A4 E4 A4",
        "Dm": "D4 A4 F4 A4",
    }
    harmony = ["C", "C", "G7", "C", "F", "C", "G7", "C", "F", "F", "C", "C", "G7", "G7", "C", "C"]
    bass = " ".join(f"{p}/8" for chord in harmony for p in alberti[chord].split())
    lh = line(bass + " G3+B3+F4/4 G3+B3+D4/4 C3+C4/2", velocity=58, legato=0.85)
    tm = TempoMap(TPB, [(0, round(60e6 / 132))])
    return build_score(
        [RawTrack("Right hand", rh, 0, False, 1, 0), RawTrack("Left hand", lh, 1, False, 2, 0)],
        tm,
        time_signatures=[TimeSignature(0, 4, 4)],
    )


def beethoven5():
    # bars of 2/4; fermata bars slow the tempo down
    motif = (
        "r/8 G4!/8 G4/8 G4/8 Eb4!/2 r/8 F4!/8 F4/8 F4/8 D4!/2 D4/2 "
        "r/8 G4/8 G4/8 G4/8 Eb4/8 Ab4!/8 Ab4/8 Ab4/8 G4/8 Eb5!/8 Eb5/8 Eb5/8 C5/2 "
        "r/8 G4/8 G4/8 G4/8 D4/8 Ab4/8 Ab4/8 Ab4/8 G4/8 F5/8 F5/8 F5/8 D5/2 "
        "r/8 G5!/8 G5/8 F5/8 Eb5/8 Eb5/8 D5/8 C5/8 C5/8 Bb4/8 Ab4/8 G4/2 F4/2 G4!/2"
    )
    melody = line(motif, velocity=96)
    low = [(t, d, p - 12, v - 6, r) for t, d, p, v, r in line(motif, velocity=96)]
    bar = 2 * TPB
    fast, slow = round(60e6 / 200), round(60e6 / 70)
    # fermatas on bar 2 (Eb) and bars 4-5 (D): slow during them, back to tempo after
    tm = TempoMap(
        TPB, [(0, fast), (1 * bar, slow), (2 * bar, fast), (3 * bar, slow), (5 * bar, fast)]
    )
    return build_score(
        [
            RawTrack("Violins", melody, 0, False, 1, 48),
            RawTrack("Cellos and basses", low, 1, False, 2, 48),
        ],
        tm,
        time_signatures=[TimeSignature(0, 2, 4)],
    )


SONGS = {"mozart_k545.mid": k545, "beethoven_5.mid": beethoven5}


def main(out: Path = OUT) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, make in SONGS.items():
        write_midi(make(), out / name)
        print(out / name)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)
