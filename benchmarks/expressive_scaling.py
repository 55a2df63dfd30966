"""The expressive preset's planner in linear-logarithmic time: ``melomotion.choreography.dance``
on one track of random notes, 1k / 4k / 16k / 64k notes, expressive against the thesis preset in
the same run (medians of interleaved runs), with the peak traced memory of the expressive plan.

    python benchmarks/expressive_scaling.py [--sizes 1000,4000,16000,64000] [--repeat 3] [--check]

``--check`` exits 1 unless 16,000 notes take at most 1.5 times the thesis preset's time and the
memory per note stays within a factor 2 from the smallest size to the largest.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
import tracemalloc


def song(n: int, seed: int = 3):
    from melomotion.music.score import RawTrack, TempoMap, build_score

    rng = random.Random(seed)
    notes, t = [], 0
    for _ in range(n):
        d = rng.choice((60, 120, 120, 240, 480))
        notes.append((t, d, rng.randint(55, 84), rng.randint(30, 120), 64))
        t += d if rng.random() < 0.9 else d + 480  # a few rests
    # 240 bpm: 64,000 notes last about 1.7 hours, inside the 3-hour song limit
    return build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480, [(0, 250_000)]))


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
    for n in (int(x) for x in args.sizes.split(",")):
        a = analyze(song(n))
        times = {"thesis": [], "expressive": []}
        for _ in range(args.repeat):
            for preset in ("thesis", "expressive"):
                t0 = time.perf_counter()
                dance(a, bot, preset=preset)
                times[preset].append(time.perf_counter() - t0)
        tracemalloc.start()
        perf = dance(a, bot, preset="expressive")
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        th, ex = statistics.median(times["thesis"]), statistics.median(times["expressive"])
        rows.append((n, th, ex, ex / th, peak / n, len(perf.cues)))
    print("| notes | thesis | expressive | ratio | expressive peak memory per note | cues |")
    print("|---|---|---|---|---|---|")
    for n, th, ex, r, mem, cues in rows:
        print(
            f"| {n:,} | {th * 1e3:.0f} ms | {ex * 1e3:.0f} ms | {r:.2f} | {mem / 1024:.1f} KiB | "
            f"{cues:,} |"
        )
    if args.check:
        at16 = [r for r in rows if r[0] == 16000]
        mem = [r[4] for r in rows]
        bad = (at16 and at16[0][3] > 1.5) or max(mem) > 2 * min(mem)
        if bad:
            print("TARGET MISSED")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
