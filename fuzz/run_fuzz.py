"""The long fuzzing run: N mutated files per reader (default 10,000), each must give a valid
result or a one-line InputError within 2 s. Prints a table of outcomes and the slowest case.

    python fuzz/run_fuzz.py [--cases 10000] [--seed 1] [--hostile]

``--hostile`` runs the hostile-file set instead (files that ask for huge work: the tiny-MIDI
family, huge tempo values, MusE files with huge ticks, two million notes, scenario bombs), each
read and performed in a fresh process: refused or performed within 2 s and 500 MB.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--hostile", action="store_true", help="run the hostile-file set")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).parent))
    import hostile as _fuzz

    if args.hostile:
        return hostile(_fuzz)

    readers, seeds = _fuzz.readers(), _fuzz.seeds()
    rng = random.Random(args.seed)
    kinds = ["flip", "cut", "huge", "dup", "del"]
    rows, failures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (reader, suffix) in readers.items():
            ok = err = 0
            slowest = 0.0
            t_all = time.perf_counter()
            path = Path(tmp) / f"case{suffix}"
            for k in range(args.cases):
                seed = rng.choice(seeds[name])
                ops = [
                    (rng.choice(kinds), rng.randrange(1 << 20), rng.randrange(256))
                    for _ in range(rng.randint(1, 6))
                ]
                path.write_bytes(_fuzz.mutate(seed, ops))
                t0 = time.perf_counter()
                try:
                    if _fuzz.check(reader, path) == "ok":
                        ok += 1
                    else:
                        err += 1
                except Exception as exc:  # noqa: BLE001 - a finding
                    failures.append((name, k, ops, f"{type(exc).__name__}: {exc}"[:300]))
                slowest = max(slowest, time.perf_counter() - t0)
            rows.append(
                (
                    name,
                    args.cases,
                    ok,
                    err,
                    args.cases - ok - err,
                    slowest,
                    time.perf_counter() - t_all,
                )
            )
            print(f"  {name}: done", file=sys.stderr, flush=True)
    print("| reader | cases | valid | InputError | other (must be 0) | slowest case | total |")
    print("|---|---|---|---|---|---|---|")
    for name, n, ok, err, bad, slow, total in rows:
        print(f"| {name} | {n} | {ok} | {err} | {bad} | {slow * 1e3:.0f} ms | {total:.0f} s |")
    for f in failures[:20]:
        print("FAILURE", f)
    return 1 if failures else 0


def hostile(_fuzz) -> int:
    rows, bad = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("song", n, s, b) for n, (s, b) in _fuzz.hostile_songs().items()]
        cases += [("scenario", n, ".yaml", b) for n, b in _fuzz.hostile_scenarios().items()]
        for kind, name, suffix, blob in cases:
            path = Path(tmp) / f"{name}{suffix}"
            path.write_bytes(blob)
            outcome, secs, rss = _fuzz.run_hostile(kind, path)
            ok = secs < 2.0 and rss < 500 and not outcome.startswith("crashed")
            bad += not ok
            rows.append((name, len(blob), outcome, secs, rss, ok))
    print("| hostile file | bytes | outcome | seconds | peak RSS MB | within 2 s, 500 MB |")
    print("|---|---|---|---|---|---|")
    for name, size, outcome, secs, rss, ok in rows:
        print(
            f"| {name} | {size:,} | {outcome[:70]} | {secs:.2f} | {rss:.0f} | {'yes' if ok else 'NO'} |"
        )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
