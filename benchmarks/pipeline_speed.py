"""Speed of the MIDI path, measured side by side with a baseline in the same run.

1. In one process, on a 2,000-note, 200 s MIDI file: melomotion's read + analyze + dance against
   ``pretty_midi.PrettyMIDI(path)`` alone (parse only). Target: ratio <= 1.
2. Wall time of ``melomotion dance song.mid --robot al5a -o p.json`` as a fresh process (what a user
   waits for, imports included), next to ``python -c pass``. Target: < 0.5 s.

Runs are interleaved (A, B, A, B, ...) so drift affects both sides alike; medians are reported.

    python benchmarks/pipeline_speed.py [--repeat 21] [--check]

``--check`` exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import json
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def make_song(path: Path, n_notes: int = 2000, seconds: float = 200.0, seed: int = 7) -> None:
    """A two-track piece: a melody and an accompaniment of n_notes/2 notes each, tempo changes."""
    import mido

    rng = random.Random(seed)
    tpb = 480
    mid = mido.MidiFile(type=1, ticks_per_beat=tpb)
    meta = mido.MidiTrack()
    # 120 bpm with a gentle tempo change every 20 s (about 40 beats); still ~200 s long
    beats_total = seconds * 2
    last = 0
    for k in range(10):
        tick = int(k * beats_total / 10 * tpb)
        meta.append(
            mido.MetaMessage("set_tempo", tempo=500_000 + (k % 3 - 1) * 20_000, time=tick - last)
        )
        last = tick
    mid.tracks.append(meta)
    per_track = n_notes // 2
    span = int(beats_total * tpb)
    for ch, (lo, hi) in enumerate([(64, 88), (40, 60)]):
        track = mido.MidiTrack()
        events = []
        step = span // per_track
        for i in range(per_track):
            start = i * step + rng.randint(0, step // 4)
            dur = rng.randint(step // 3, step)
            pitch = rng.randint(lo, hi)
            events.append(
                (
                    start,
                    1,
                    mido.Message("note_on", channel=ch, note=pitch, velocity=rng.randint(40, 120)),
                )
            )
            events.append(
                (start + dur, 0, mido.Message("note_off", channel=ch, note=pitch, velocity=64))
            )
        events.sort(key=lambda e: (e[0], e[1]))
        last = 0
        for tick, _, msg in events:
            track.append(msg.copy(time=tick - last))
            last = tick
        mid.tracks.append(track)
    mid.save(path)


def melomotion_pipeline(path: Path):
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.robots import load_robot

    return dance(analyze(read_song(path)), load_robot("al5a"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=21)
    ap.add_argument("--cli-repeat", type=int, default=9)
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args()

    import pretty_midi

    from melomotion.music import read_song

    tmp = Path(tempfile.mkdtemp(prefix="melomotion-bench-"))
    try:
        song = tmp / "bench_2000_notes.mid"
        make_song(song)
        score = read_song(song)
        n_notes = sum(len(t.notes) for t in score.tracks)
        perf = melomotion_pipeline(song)  # warm-up (robot cache, imports)
        pretty_midi.PrettyMIDI(str(song))

        ours, theirs = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            pretty_midi.PrettyMIDI(str(song))
            t1 = time.perf_counter()
            melomotion_pipeline(song)
            t2 = time.perf_counter()
            theirs.append(t1 - t0)
            ours.append(t2 - t1)
        med_ours, med_theirs = statistics.median(ours), statistics.median(theirs)

        exe = shutil.which("melomotion")
        cmd = [exe] if exe else [sys.executable, "-m", "melomotion"]
        cli, bare = [], []
        for _ in range(args.cli_repeat):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True)
            t1 = time.perf_counter()
            subprocess.run(
                [*cmd, "dance", str(song), "--robot", "al5a", "-o", str(tmp / "p.json")],
                check=True,
                capture_output=True,
            )
            t2 = time.perf_counter()
            bare.append(t1 - t0)
            cli.append(t2 - t1)
        med_cli, med_bare = statistics.median(cli), statistics.median(bare)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    ratio = med_ours / med_theirs
    print(
        f"song: {n_notes} notes, {score.duration_s:.1f} s, {len(perf.cues)} cues; "
        f"medians of {args.repeat} interleaved runs\n"
    )
    print("| measurement | median | baseline | ratio | target |")
    print("|---|---|---|---|---|")
    print(
        f"| read + analyze + dance (in process) vs pretty_midi.PrettyMIDI(path) | "
        f"{med_ours * 1e3:.1f} ms | {med_theirs * 1e3:.1f} ms | {ratio:.2f} | <= 1.00 |"
    )
    print(
        f"| `melomotion dance song.mid -o p.json` wall time vs `python -c pass` | "
        f"{med_cli * 1e3:.0f} ms | {med_bare * 1e3:.0f} ms | {med_cli / med_bare:.1f}x | < 500 ms |"
    )
    figures = {
        "notes": n_notes,
        "duration_s": score.duration_s,
        "pipeline_ms": med_ours * 1e3,
        "pretty_midi_ms": med_theirs * 1e3,
        "ratio": ratio,
        "cli_ms": med_cli * 1e3,
        "python_startup_ms": med_bare * 1e3,
    }
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")
    ok = ratio <= 1.0 and med_cli < 0.5
    if args.check and not ok:
        print("\nTARGET MISSED")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
