"""Batch throughput: ``melomotion batch`` over 50 music21-corpus chorales (converted to MIDI by
music21 once, cached under benchmarks/out/) and one corrupt file, dance mode on the AL5A with
metrics, with 1 job and with 2 jobs in the same run. Targets: 2 jobs at least 1.6 times faster;
the corrupt file is reported and the batch goes on.

    python benchmarks/batch_throughput.py [--songs 50] [--check]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

OUT = Path(__file__).resolve().parent / "out" / "corpus_chorales"


def corpus(n: int) -> Path:
    from music21 import corpus as m21
    from music21 import midi

    OUT.mkdir(parents=True, exist_ok=True)
    have = sorted(OUT.glob("*.mid"))
    if len(have) >= n:
        return OUT
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for p in m21.getComposer("bach")[: n * 2]:
            if len(list(OUT.glob("*.mid"))) >= n:
                break
            name = Path(str(p)).stem
            if not str(p).endswith(".mxl"):
                continue
            try:
                s = m21.parse(p)
                mf = midi.translate.streamToMidiFile(s)
                mf.open(str(OUT / f"{name}.mid"), "wb")
                mf.write()
                mf.close()
            except Exception:  # noqa: BLE001 - skip pieces music21 cannot convert
                continue
    return OUT


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--songs", type=int, default=50)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    from melomotion.batch import run_batch

    src = corpus(args.songs)
    with tempfile.TemporaryDirectory() as tmp:
        songs = Path(tmp) / "songs"
        songs.mkdir()
        for p in sorted(src.glob("*.mid"))[: args.songs]:
            shutil.copy(p, songs / p.name)
        (songs / "zz_corrupt.mid").write_bytes(b"MThd\x00\x00\x00\x06\x00\x01\x00\x05\x01\xe0MTrk")
        times = {}
        for jobs in (1, 2):
            t0 = time.perf_counter()
            res = run_batch(songs, Path(tmp) / f"out{jobs}", robot="al5a", jobs=jobs)
            times[jobs] = time.perf_counter() - t0
            ok = sum(r.ok for r in res)
            failed = [f"{Path(r.song).name}: {r.error}" for r in res if not r.ok]
    n = args.songs
    print(
        f"{n} chorales and one corrupt file, dance + evaluate on al5a: {ok} ok, "
        f"reported and skipped: {'; '.join(failed) or 'none'}\n"
    )
    print("| jobs | wall time | songs per second | speed-up |")
    print("|---|---|---|---|")
    for j in (1, 2):
        print(f"| {j} | {times[j]:.2f} s | {n / times[j]:.2f} | {times[1] / times[j]:.2f} |")
    if args.check and times[1] / times[2] < 1.6:
        print("\nTARGET MISSED: 2 jobs less than 1.6x faster")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
