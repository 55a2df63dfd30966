"""Expression by ear: does the motion's energy follow what a listener hears?

Each song (music21 corpus pieces written to MIDI, and the bundled songs) is rendered to audio with
FluidSynth (the FluidR3 General MIDI font when installed: the synth the show and the video use),
danced by both presets on both robots, and simulated (the commanded trajectory through the servo
model). The loudness is the RMS level in dB of the render per 1 s window; the motion energy is the
summed joint speed per 1 s window; rho is Spearman's over the music's span, next to its shuffled
twin (the motion shifted in time against the sound; :mod:`melomotion.evaluate.by_ear`). Nothing
here reads the preset's own loudness. The shared real recordings are measured the same way
against their own audio (``--real``). Timing is checked alongside: cues reached, mean landing
asynchrony, limit and speed violations (:func:`melomotion.evaluate.evaluate`).

    python benchmarks/expression_by_ear.py [--robots al5a,khr1] [--songs N] [--real] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

SONGS = [
    ("bach/bwv66.6", "chorale"),
    ("bach/bwv244.3", "chorale"),
    ("corelli/opus3no1/1grave", "trio sonata"),
    ("ryansMammoth/7thRegimentReel", "folk"),
    ("handel/rinaldo/Lascia_chio_pianga", "opera aria"),
    ("haydn/opus74no1/movement2", "string quartet"),
    ("joplin/maple_leaf_rag", "piano rag"),
    ("bundled:mozart_k545.mid", "piano sonata"),
    ("schubert/Lindenbaum", "lied"),
    ("verdi/laDonnaEMobile", "opera aria"),
    ("weber/concertino_clarinet", "clarinet and orchestra"),
    ("bundled:beethoven_5.mid", "orchestra (reduction)"),
    ("cpebach/h186", "keyboard"),
]
REAL = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real_audio"


def measure(perf, samples, sr, span, analysis):
    from melomotion.evaluate import evaluate, flatten
    from melomotion.evaluate.by_ear import by_ear
    from melomotion.motion import simulate

    traj = simulate(perf, rate=100.0)
    ear = by_ear(perf, samples, sr, span, trajectory=traj)
    m = flatten(evaluate(perf, analysis, trajectory=traj))
    return {
        **ear.to_dict(),
        "reached": m["safety.reached_share"],
        "async_ms": m["timing.mean_asynchrony_ms"],
        "violations": (m["safety.limit_violations"] or 0) + (m["safety.speed_violations"] or 0),
    }


def main(argv=None) -> int:
    from _songs import to_midi

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="al5a,khr1")
    ap.add_argument("--songs", type=int, default=len(SONGS))
    ap.add_argument("--real", action="store_true", help="also the shared real recordings")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.evaluate.by_ear import music_span
    from melomotion.music import read_song
    from melomotion.music.synth import song_audio
    from melomotion.robots import load_robot

    robots = [load_robot(r) for r in args.robots.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        items = [
            (to_midi(name, Path(tmp)), name.removeprefix("bundled:"), kind)
            for name, kind in SONGS[: args.songs]
        ]
        if args.real and REAL.is_dir():
            items += [(REAL / "vocadito" / "vocadito_1.wav", "vocadito_1 (real)", "solo singing")]
        for path, name, kind in items:
            samples, sr, how = song_audio(path)
            a = analyze(read_song(path))
            span = music_span(a.score) if path.suffix == ".mid" else (0.0, len(samples) / sr)
            for bot in robots:
                row = {"song": name, "kind": kind, "robot": bot.name, "audio": how}
                for preset in ("thesis", "expressive"):
                    row[preset] = measure(dance(a, bot, preset=preset), samples, sr, span, a)
                rows.append(row)
                print(
                    f"{name:34s} {bot.name:5s} thesis {row['thesis']['rho']:+.2f}  "
                    f"expressive {row['expressive']['rho']:+.2f}",
                    file=sys.stderr,
                )

    print(
        "| song | kind | robot | thesis rho | twin p95 | expressive rho | twin p95 | reached | async ms |"
    )
    print("|---|---|---|---|---|---|---|---|---|")

    def f(v, fmt="{:+.2f}"):
        return "-" if v is None else fmt.format(v)

    for r in rows:
        th, ex = r["thesis"], r["expressive"]
        print(
            f"| {r['song']} | {r['kind']} | {r['robot']} | {f(th['rho'])} | {f(th['twin_p95'])} | "
            f"**{f(ex['rho'])}**{' *' if ex['above_twin'] else ''} | {f(ex['twin_p95'])} | "
            f"{ex['reached']:.0%} | {ex['async_ms']:.1f} |"
        )
    print()
    print(
        "| robot | preset | mean rho | range | above twin p95 | mean async ms | reached | violations |"
    )
    print("|---|---|---|---|---|---|---|---|")
    summary = {}
    for bot in robots:
        for preset in ("thesis", "expressive"):
            sel = [r[preset] for r in rows if r["robot"] == bot.name and "(real)" not in r["song"]]
            rho = [s["rho"] for s in sel if s["rho"] is not None]
            above = sum(s["above_twin"] for s in sel)
            asy = statistics.fmean(abs(s["async_ms"]) for s in sel)
            reached = min(s["reached"] for s in sel)
            viol = sum(s["violations"] for s in sel)
            summary[f"{bot.name}/{preset}"] = {
                "mean_rho": statistics.fmean(rho),
                "above": above,
                "n": len(sel),
            }
            print(
                f"| {bot.name} | {preset} | {statistics.fmean(rho):.2f} | {min(rho):+.2f} .. "
                f"{max(rho):+.2f} | {above} of {len(sel)} | {asy:.1f} | {reached:.0%} min | {viol} |"
            )
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
