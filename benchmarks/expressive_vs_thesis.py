"""The ``expressive`` preset against the ``thesis`` preset, on the same robot and songs.

Each song (music21 corpus pieces converted to MIDI by music21, plus the bundled songs) is analysed
once and danced with both presets; both performances are measured with
:func:`melomotion.evaluate.evaluate` (the servo model's trajectory at 100 Hz). The table gives,
per song and preset: share of cues reached, energy against the notes' loudness (Spearman rho;
the measure by ear, against the sound, is ``benchmarks/expression_by_ear.py``), mean timing
asynchrony, limit and speed violations, distinct poses.

    python benchmarks/expressive_vs_thesis.py [--robot al5a] [--pieces N] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from _songs import to_midi

PIECES = [
    "bach/bwv1.6",
    "bach/bwv10.7",
    "bach/bwv66.6",
    "bach/bwv244.3",
    "joplin/maple_leaf_rag",
    "schubert/Lindenbaum",
    "verdi/laDonnaEMobile",
    "handel/rinaldo/Lascia_chio_pianga",
    "mozart/k155/movement2",
    "haydn/opus1no1/movement3",
    "cpebach/h186",
    "weber/concertino_clarinet",
    "ryansMammoth/7thRegimentReel",
    "haydn/opus1no1/movement5",
    "haydn/opus74no1/movement2",
    "beethoven/opus18no1/movement2.mxl",
    "bundled:mozart_k545.mid",
    "bundled:beethoven_5.mid",
]
KEYS = (
    ("safety.reached_share", "reached", "{:.0%}"),
    ("expression.energy_note_loudness_spearman", "rho notes 1 s", "{:.2f}"),
    ("expression.energy_note_loudness_spearman_100ms", "rho notes 100 ms", "{:.2f}"),
    ("timing.mean_asynchrony_ms", "async ms", "{:.1f}"),
    ("safety.limit_violations", "limit", "{:d}"),
    ("safety.speed_violations", "speed", "{:d}"),
    ("expression.distinct_poses", "poses", "{:d}"),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="al5a")
    ap.add_argument("--pieces", type=int, default=len(PIECES))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.evaluate import evaluate, flatten
    from melomotion.music import read_song
    from melomotion.robots import load_robot

    robot = load_robot(args.robot)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in PIECES[: args.pieces]:
            a = analyze(read_song(to_midi(name, Path(tmp))))
            row = {"piece": name.removeprefix("bundled:")}
            for preset in ("thesis", "expressive"):
                m = flatten(evaluate(dance(a, robot, preset=preset), a))
                row[preset] = {k: m[k] for k, _, _ in KEYS}
            rows.append(row)

    head = " | ".join(f"{label} (th / ex)" for _, label, _ in KEYS)
    print(f"| piece | {head} |")
    print("|---" * (len(KEYS) + 1) + "|")

    def cell(k, fmt, th, ex):
        def f(v):
            if v is None:
                return "-"
            return fmt.format(int(v)) if "d" in fmt else fmt.format(v)

        return f"{f(th[k])} / {f(ex[k])}"

    for r in rows:
        cells = " | ".join(cell(k, f, r["thesis"], r["expressive"]) for k, _, f in KEYS)
        print(f"| {r['piece']} | {cells} |")

    def avg(p, k):  # over the songs where the metric is defined (rho: songs with dynamics)
        vals = [r[p][k] for r in rows if r[p][k] is not None]
        return statistics.fmean(vals) if vals else float("nan")

    mean = {p: {k: avg(p, k) for k, _, _ in KEYS} for p in ("thesis", "expressive")}
    cells = " | ".join(f"{mean['thesis'][k]:.3g} / {mean['expressive'][k]:.3g}" for k, _, _ in KEYS)
    print(f"| **mean** | {cells} |")
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "mean": mean}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
