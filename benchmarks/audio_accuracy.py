"""Audio transcription accuracy against MIDI ground truth, next to librosa's defaults.

Each piece (music21 corpus, converted to MIDI by music21, plus the bundled songs) is rendered to
audio with FluidSynth, read back with melomotion's audio reader, and scored with mir_eval:

- onset F-measure (50 ms window) of the detected onsets against every note-on of the MIDI file;
- beat F-measure (70 ms) of the tracked beats against the score's quarter notes, and against the
  beats its time signatures name (an eighth in 3/8, a half in 2/2: a quarter-note grid is no
  metrical level of a 3/8 piece), each bar's counted from its own downbeat (:func:`bar_beats`;
  music21 writes a pickup's notes from tick 0); a bundled song's from its MIDI file's grid;
- pitch: the share of timed events (one per beat) whose pitch is within a semitone of a note of the
  MIDI melody track starting within 70 ms of it, over the events that have such a note;
- speed: analysis time (decode + transcription + analysis) against the audio's length.

Baseline, in the same run: ``librosa.onset.onset_detect(y, sr)`` and ``librosa.beat.beat_track``
with their defaults.

    python benchmarks/audio_accuracy.py [--font PATH] [--pieces N] [--json OUT] [--analyzer NAME]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

from _songs import to_midi

PIECES = [  # (music21 corpus name or bundled song, kind)
    ("joplin/maple_leaf_rag", "piano"),
    ("cpebach/h186", "piano"),
    ("bundled:mozart_k545.mid", "piano"),
    ("schubert/Lindenbaum", "voice and piano"),
    ("verdi/laDonnaEMobile", "voice and piano"),
    ("bach/bwv66.6", "chorale"),
    ("bach/bwv1.6", "chorale"),
    ("ryansMammoth/7thRegimentReel", "folk (monophonic)"),
    ("ryansMammoth/42dHighlandRegimentStrathspey", "folk (monophonic)"),
    ("ryansMammoth/AcrobatsHornpipe", "folk (monophonic)"),
    ("bundled:beethoven_5.mid", "orchestra"),
]
FONTS = ("/usr/share/sounds/sf2/FluidR3_GM.sf2", "/usr/share/sounds/sf2/TimGM6mb.sf2")


def render(mid: Path, font: str, out: Path) -> Path:
    wav = out / (mid.stem + ".wav")
    subprocess.run(
        ["fluidsynth", "-ni", "-q", "-r", "22050", "-F", str(wav), font, str(mid)], check=True
    )
    return wav


def pickup(name: str) -> float:
    """The anacrusis of a corpus piece in quarter notes (0 for a bundled song): music21 writes a
    pickup bar's notes from tick 0, so the MIDI file's beat grid starts that far off the meter."""
    if name.startswith("bundled:"):
        return 0.0
    import warnings

    from _songs import corpus_score

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = corpus_score(name)
        first = s.parts[0].getElementsByClass("Measure")[0]
        return float(first.paddingLeft)


def _beat_unit(ts) -> float:
    """The beat of a time signature in quarter notes: its denominator's note, a dotted quarter in
    6/8, 9/8 and 12/8."""
    unit = 4.0 / ts.denominator
    return unit * 3 if ts.denominator == 8 and ts.numerator in (6, 9, 12) else unit


def meter_beats(ref, pad: float = 0.0) -> list[float]:
    """The beats the time signatures name: the denominator's note (a half in 2/2, an eighth in
    3/8), a dotted quarter in 6/8, 9/8 and 12/8; signatures from the last note on are ignored.
    ``pad``: the pickup (quarters) the first bar lacks; the grid counts from the missing
    downbeat."""
    last = max(n.start_tick for t in ref.tracks for n in t.notes)
    sigs = [  # a 1/32 "bar" is an export's stub for a short last measure, no meter
        ts
        for ts in ref.time_signatures
        if ts.tick < last and ts.numerator > 1 and ts.denominator in (2, 4, 8, 16)
    ]
    if not sigs or sigs[0].tick > 0:
        from melomotion.music import TimeSignature

        sigs = [TimeSignature(0, 4, 4), *sigs]
    out = []
    for i, ts in enumerate(sigs):
        unit = int(round(ref.ticks_per_beat * _beat_unit(ts)))
        stop = sigs[i + 1].tick if i + 1 < len(sigs) else ref.end_tick + 1
        start = ts.tick
        if i == 0 and pad:
            start += int(round((-pad * ref.ticks_per_beat) % unit))
        out += [ref.tempo_map.tick_to_seconds(k) for k in range(start, stop, max(unit, 1))]
    return [t for t in out if t <= ref.duration_s]


def bar_beats(name: str, unit: float | None = None, per: int = 1) -> list[float] | None:
    """The beats of a corpus piece's bars, in quarter notes from the MIDI file's tick 0 (music21
    writes the score from tick 0 with its repeats expanded); ``None`` for a bundled song.

    Each bar's beats count from its own downbeat, every time signature's beat (``unit``
    quarters where given), or ``per`` to each of them (a subdivision). A bar shorter than its
    time signature is a pickup, its downbeat before it and missing, where it is the first,
    follows another short bar (the rest of a bar that a section ended short, before a repeat)
    or starts a section (after a double bar); any other ends early (a section's last bar, a bar
    written short). Counted so, the grid stays on the notes where a tune's bars do not add up;
    run on from the first bar's pickup, or restarted at each time-signature event (music21
    writes one where a repeat starts again), it drifts off them there (Norfolk Hornpipe, from
    its repeat on: an eighth). Of the parts, the one with the fewest bars longer than their
    time signature (an encoding's miscount: one violin of Haydn's op. 1/1 has a bar 23/24 of a
    quarter too long; the others and the MIDI file's notes do not)."""
    if name.startswith("bundled:"):
        return None
    from _songs import corpus_score
    from music21 import bar

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = corpus_score(name).expandRepeats()

    def bars(part):
        out, ts = [], None
        for m in part.getElementsByClass("Measure"):
            ts = m.timeSignature or ts
            full = ts.barDuration.quarterLength if ts is not None else 4.0
            out.append((m, ts, float(full), float(m.duration.quarterLength)))
        return out

    def over(part) -> int:
        return sum(dur > full + 1e-6 for _m, _ts, full, dur in bars(part))

    beats: list[float] = []
    prev_short, prev_bar = True, None
    for m, ts, full, dur in bars(min(s.parts, key=over)):
        short = dur < full - 1e-6
        section = isinstance(m.leftBarline, bar.Repeat) or (
            prev_bar is not None and prev_bar.type in ("double", "final", "light-heavy")
        )
        start = float(m.offset)
        down = start - (full - dur) if short and (prev_short or section) else start
        step = (unit or (_beat_unit(ts) if ts is not None else 1.0)) / per
        k = math.ceil((start - down) / step - 1e-6)
        while down + k * step < start + dur - 1e-6:
            beats.append(down + k * step)
            k += 1
        prev_short, prev_bar = short, m.rightBarline
    return beats


def at_quarters(ref, quarters) -> list[float]:
    """The times (s) of positions in quarter notes from tick 0 of a song read from MIDI, up to its
    end."""
    tpb = ref.ticks_per_beat
    out = [ref.tempo_map.tick_to_seconds(int(round(q * tpb))) for q in quarters]
    return [t for t in out if t <= ref.duration_s]


def score_piece(
    mid: Path, wav: Path, analyzer: str | None = None, pad: float = 0.0, name: str = ""
) -> dict:
    import librosa
    import mir_eval
    import numpy as np

    from melomotion.analysis import analyze
    from melomotion.music import read_song

    ref = read_song(mid)
    onsets_ref = np.unique(
        np.round([n.start_s for t in ref.tracks if not t.is_drum for n in t.notes], 3)
    )
    end = ref.duration_s
    tpb = ref.ticks_per_beat
    shift = int(round((-pad * tpb) % tpb))  # a pickup's grid counts from its missing downbeat
    beats_ref = np.array(
        [
            ref.tempo_map.tick_to_seconds(shift + b * tpb)
            for b in range(int((ref.end_tick - shift) / tpb) + 1)
        ]
    )
    beats_ref = beats_ref[beats_ref <= end]
    meter_ref = meter_beats(ref, pad)
    quarters = bar_beats(name, unit=1.0) if name else None
    if quarters is not None:  # a corpus piece: each bar's beats from its own downbeat
        beats_ref = np.array(at_quarters(ref, quarters))
        meter_ref = at_quarters(ref, bar_beats(name))
    t0 = time.perf_counter()
    song = read_song(wav, analyzer=analyzer)
    a = analyze(song)
    elapsed = time.perf_counter() - t0
    est_onsets = np.array(song.audio["onsets"])
    est_beats = np.array(song.audio["beats"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        onset_f = mir_eval.onset.f_measure(onsets_ref, est_onsets, window=0.05)[0]
        beat_f = mir_eval.beat.f_measure(beats_ref, est_beats, f_measure_threshold=0.07)
        meter_f = mir_eval.beat.f_measure(np.array(meter_ref), est_beats, f_measure_threshold=0.07)
        y, sr = librosa.load(str(wav), sr=22050)
        base_on = librosa.onset.onset_detect(y=y, sr=sr, units="time")
        _, base_b = librosa.beat.beat_track(y=y, sr=sr, units="time")
        base_onset_f = mir_eval.onset.f_measure(onsets_ref, base_on, window=0.05)[0]
        base_beat_f = mir_eval.beat.f_measure(beats_ref, base_b, f_measure_threshold=0.07)
    # the MIDI note of the melody track that starts nearest the audio event (within 70 ms)
    melody = analyze(ref).track.notes
    ref_t = np.array([n.start_s for n in melody])
    hits = total = 0
    for e in a.events:
        near = np.nonzero(np.abs(ref_t - e.t) <= 0.07)[0]
        if len(near):
            total += 1
            hits += any(abs(melody[k].pitch - e.pitch) <= 1 for k in near)
    return {
        "onset_f": float(onset_f),
        "beat_f": float(beat_f),
        "meter_beat_f": float(meter_f),
        "pitch": hits / total if total else 0.0,
        "pitch_events": total,
        "base_onset_f": float(base_onset_f),
        "base_beat_f": float(base_beat_f),
        "seconds": song.audio["seconds"],
        "analysis_s": elapsed,
        "speed_x": song.audio["seconds"] / elapsed,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--font", default=next((f for f in FONTS if Path(f).is_file()), None))
    ap.add_argument("--pieces", type=int, default=len(PIECES))
    ap.add_argument("--json", type=Path)
    ap.add_argument(
        "--analyzer", default=None, help="neural or dsp (default: the default analyzer)"
    )
    args = ap.parse_args()
    if not args.font:
        print("no soundfont found (apt-get install fluid-soundfont-gm)")
        return 1
    rows = []
    import numpy as np

    from melomotion.music.audio import transcribe

    t = np.arange(22050 * 2) / 22050  # warm-up (numba): four plucked tones
    warm = np.sin(2 * np.pi * 440 * t) * np.exp(-6 * (t % 0.5)) * (t > 0.25)
    transcribe(warm.astype("float32") * 0.3, 22050)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name, kind in PIECES[: args.pieces]:
            mid = to_midi(name, out)
            wav = render(mid, args.font, out)
            r = score_piece(mid, wav, args.analyzer, pickup(name), name)
            rows.append({"piece": name.split(":")[-1], "kind": kind, **r})
            print(
                f"  {name}: onset F {r['onset_f']:.3f}, beat F {r['beat_f']:.3f}, pitch {r['pitch']:.2f}",
                file=sys.stderr,
                flush=True,
            )
    from melomotion.music.analyzers import default_analyzer

    print(f"soundfont: {Path(args.font).name}; analyzer: {args.analyzer or default_analyzer()}\n")
    print(
        "| piece | kind | onset F (librosa default) | beat F (librosa default) | beat F, the meter's beat | pitch within a semitone | x real time |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['piece']} | {r['kind']} | {r['onset_f']:.3f} ({r['base_onset_f']:.3f}) | "
            f"{r['beat_f']:.3f} ({r['base_beat_f']:.3f}) | {r['meter_beat_f']:.3f} | "
            f"{r['pitch']:.2f} ({r['pitch_events']} events) | "
            f"{r['speed_x']:.0f} |"
        )
    mean = statistics.mean
    print(
        f"| **all** | | {mean(r['onset_f'] for r in rows):.3f} ({mean(r['base_onset_f'] for r in rows):.3f}) | "
        f"{mean(r['beat_f'] for r in rows):.3f} ({mean(r['base_beat_f'] for r in rows):.3f}) | "
        f"{mean(r['meter_beat_f'] for r in rows):.3f} | "
        f"{mean(r['pitch'] for r in rows):.2f} | {mean(r['speed_x'] for r in rows):.0f} |"
    )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
