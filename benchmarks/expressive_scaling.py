"""The expressive preset's planner in linear-logarithmic time: one track of random notes, 1k / 4k /
16k / 64k notes, expressive against the thesis preset in the same run (medians of interleaved
runs), both as the library call ``dance()`` and as the command ``melomotion dance`` a person runs
(read, analyse, plan, write), with each command's peak resident memory (RSS, from the kernel)
and its CPU time (user + system, from the kernel).

    python benchmarks/expressive_scaling.py [--sizes 1000,4000,16000,64000] [--repeat 3] [--check]

The command's ratio is the median of the ratios of interleaved pairs (thesis, then expressive, on
the same file), so a slow spell of a shared machine weighs on both sides of a pair alike.
``--check`` exits 1 unless ``melomotion dance`` on 16,000 notes takes at most 1.5 times the thesis
preset's time and the expressive command's memory grows linearly: the RSS added per note from one
size to the next stays within a factor 2 across the sizes.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def song(n: int, seed: int = 3):
    from melomotion.music.score import RawTrack, TempoMap, build_score

    return build_score([RawTrack("m", _notes(n, seed), 0, False, 0)], TempoMap(480, [(0, 250_000)]))


def _notes(n: int, seed: int = 3) -> list[tuple[int, int, int, int, int]]:
    rng = random.Random(seed)
    notes, t = [], 0
    for _ in range(n):
        d = rng.choice((60, 120, 120, 240, 480))
        notes.append((t, d, rng.randint(55, 84), rng.randint(30, 120), 64))
        t += d if rng.random() < 0.9 else d + 480  # a few rests
    # 240 bpm: 64,000 notes last about 1.7 hours, inside the 3-hour song limit
    return notes


def write_midi(n: int, path: Path) -> Path:
    """The same notes as :func:`song`, as a type-0 MIDI file (mido)."""
    import mido

    mf = mido.MidiFile(ticks_per_beat=480)
    tr = mido.MidiTrack()
    mf.tracks.append(tr)
    tr.append(mido.MetaMessage("set_tempo", tempo=250_000))
    ev = []
    for start, dur, pitch, vel, _rel in _notes(n):
        ev.append((start, 1, mido.Message("note_on", note=pitch, velocity=vel)))
        ev.append((start + dur, 0, mido.Message("note_off", note=pitch, velocity=64)))
    ev.sort(key=lambda e: (e[0], e[1]))
    now = 0
    for tick, _k, msg in ev:
        tr.append(msg.copy(time=tick - now))
        now = tick
    mf.save(str(path))
    return path


def run_cli(midi: Path, preset: str, out: Path) -> tuple[float, int, float]:
    """Wall time, peak RSS (bytes) and CPU time of one ``melomotion dance`` run."""
    cmd = [sys.executable, "-m", "melomotion", "dance", str(midi), "-r", "al5a", "--preset"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd + [preset, "-o", str(out)], stdout=subprocess.DEVNULL)
    _pid, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"melomotion dance failed on {midi}")
    return wall, usage.ru_maxrss * 1024, usage.ru_utime + usage.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,4000,16000,64000")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.robots import load_robot

    bot = load_robot("al5a")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(x) for x in args.sizes.split(",")):
            a = analyze(song(n))
            midi = write_midi(n, Path(tmp) / f"n{n}.mid")
            lib = {"thesis": [], "expressive": []}
            cli = {"thesis": [], "expressive": []}
            rss = {"thesis": [], "expressive": []}
            cpu = {"thesis": [], "expressive": []}
            for _ in range(args.repeat):
                for preset in ("thesis", "expressive"):
                    t0 = time.perf_counter()
                    perf = dance(a, bot, preset=preset)
                    lib[preset].append(time.perf_counter() - t0)
                    wall, peak, used = run_cli(midi, preset, Path(tmp) / "out.json")
                    cli[preset].append(wall)
                    rss[preset].append(peak)
                    cpu[preset].append(used)
            med = {k: statistics.median(v) for k, v in lib.items()}
            cmed = {k: statistics.median(v) for k, v in cli.items()}
            pair = statistics.median(
                e / t for t, e in zip(cli["thesis"], cli["expressive"], strict=True)
            )
            cpu_pair = statistics.median(
                e / t for t, e in zip(cpu["thesis"], cpu["expressive"], strict=True)
            )
            rows.append(
                (
                    n,
                    med["thesis"],
                    med["expressive"],
                    cmed["thesis"],
                    cmed["expressive"],
                    max(rss["thesis"]),
                    max(rss["expressive"]),
                    len(perf.cues),
                    pair,
                    cpu_pair,
                )
            )
    print(
        "| notes | dance() thesis | dance() expressive | ratio | `melomotion dance` thesis | "
        "expressive | ratio (pairs) | CPU ratio | peak RSS thesis | expressive | expressive cues |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n, lt, le, ct, ce, rt, re_, cues, pair, cpu_pair in rows:
        print(
            f"| {n:,} | {lt * 1e3:.0f} ms | {le * 1e3:.0f} ms | {le / lt:.2f} | {ct * 1e3:.0f} ms | "
            f"{ce * 1e3:.0f} ms | {pair:.2f} | {cpu_pair:.2f} | {rt / 2**20:.0f} MiB | "
            f"{re_ / 2**20:.0f} MiB | {cues:,} |"
        )
    growth = [
        (b[6] - a[6]) / (b[0] - a[0]) for a, b in zip(rows, rows[1:], strict=False)
    ]  # bytes of RSS per added note
    if growth:
        print("expressive RSS per added note: " + ", ".join(f"{g / 1024:.1f} KiB" for g in growth))
    if args.check:
        at16 = [r for r in rows if r[0] == 16000]
        bad = bool(at16) and at16[0][8] > 1.5
        pos = [g for g in growth if g > 0]
        bad |= len(pos) > 1 and max(pos) > 2 * min(pos)
        if bad:
            print("TARGET MISSED")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
