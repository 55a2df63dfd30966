"""The audio path on real recordings with human annotations (issue 18's development set).

The shared set (``../shared/reference/real_audio/``, README there: sources, licences, scoring):
a short music excerpt with onsets and beats, a piano excerpt with notes, and solo singing with
notes by two annotators. Per clip, in the same run, every analyzer melomotion ships
(:data:`melomotion.music.analyzers.ANALYZERS`: ``neural`` and ``dsp``) next to librosa's defaults
(``onset_detect`` and ``beat_track`` as they come), and what ``melomotion listen`` hears
streaming the clip with no look-ahead (``live (listen)``: its onsets, the beats it moved on, each
onset's pitch as the melody):

- onset F at 50 ms (mir_eval; onsets closer than 30 ms merged; estimates cropped to the
  annotated span), against each annotator where there are two;
- beat F at 70 ms where beats are annotated;
- note F for the melody where notes are annotated (mir_eval transcription: onset within 50 ms,
  pitch within 50 cents, offsets ignored);
- the tempo (median beat interval) of the beats found against the annotated beats';
- the real-time factor of each analyzer after its first import (whose time is reported).

    python benchmarks/real_audio.py [--set DIR] [--analyzers neural,dsp]

The files are read from the shared folder and never copied into the project.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

SET = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real_audio"


def _merge(times, gap=0.03):
    out = []
    for t in sorted(times):
        if not out or t - out[-1] >= gap:
            out.append(t)
    return out


def _crop(est, ref, margin=0.05):
    if not len(ref):
        return est
    return [t for t in est if ref[0] - margin <= t <= ref[-1] + margin]


def onset_f(ref, est) -> float:
    import mir_eval
    import numpy as np

    ref = np.array(_merge(ref))
    est = np.array(_merge(_crop(est, ref)))
    return float(mir_eval.onset.f_measure(ref, est, window=0.05)[0])


def beat_f(ref, est) -> float:
    import mir_eval
    import numpy as np

    ref = np.array(ref)
    est = np.array(_crop(est, ref, 0.07))
    return float(mir_eval.beat.f_measure(ref, est, f_measure_threshold=0.07))


def note_f(ref_notes, est_notes) -> float:
    """mir_eval transcription F (onset 50 ms, pitch 50 cents, no offsets); notes as (onset s,
    duration s, frequency Hz)."""
    import mir_eval
    import numpy as np

    def arr(notes):
        iv = np.array([[a, a + max(d, 0.01)] for a, d, _f in notes]).reshape(-1, 2)
        return iv, np.array([f for _a, _d, f in notes])

    ri, rp = arr(ref_notes)
    ei, ep = arr(est_notes)
    if not len(ei):
        return 0.0
    p, r, f, _ = mir_eval.transcription.precision_recall_f1_overlap(
        ri, rp, ei, ep, onset_tolerance=0.05, pitch_tolerance=50.0, offset_ratio=None
    )
    return float(f)


def _hz(midi: float) -> float:
    return 440.0 * 2 ** ((midi - 69) / 12)


def load_set(root: Path):
    """(name, audio path, onsets per annotator, beats or None, notes per annotator or None)."""
    import csv

    def numbers(path, cols):
        rows = []
        for line in path.read_text().splitlines():
            if line.startswith("#") or not line.strip():
                continue
            parts = line.replace(",", " ").split()
            rows.append([float(parts[c]) for c in cols])
        return rows

    mm = root / "madmom"
    notes = [(a, d, _hz(p)) for a, p, d, _v in numbers(mm / "stereo_sample.notes", (0, 1, 2, 3))]
    voc = []
    for who in ("A1", "A2"):
        with open(root / "vocadito" / f"vocadito_1_notes{who}.csv") as f:
            voc.append([(float(a), float(d), float(hz)) for a, hz, d in csv.reader(f)])
    return [
        (
            "sample (music excerpt)",
            mm / "sample.wav",
            [[r[0] for r in numbers(mm / "sample.onsets", (0,))]],
            [r[0] for r in numbers(mm / "sample.beats", (0,))],
            None,
        ),
        (
            "stereo_sample (piano)",
            mm / "stereo_sample.flac",
            [sorted({a for a, _d, _f in notes})],
            None,
            [notes],
        ),
        (
            "vocadito_1 (singing)",
            root / "vocadito" / "vocadito_1.wav",
            [[a for a, _d, _f in v] for v in voc],
            None,
            voc,
        ),
    ]


def librosa_defaults(y, sr):
    import librosa

    onsets = librosa.onset.onset_detect(y=y, sr=sr, units="time")
    _tempo, beats = librosa.beat.beat_track(y=y, sr=sr, units="time")
    return list(onsets), list(beats)


def _tempo(beats):
    import numpy as np

    return float(60 / np.median(np.diff(beats))) if len(beats) > 1 else 0.0


def live_estimates(path: Path) -> dict:
    """What ``melomotion listen`` hears in the clip, streamed through its code path (as fast as
    it computes, on the clip's clock) into the SSC-32 emulator: its onsets (no look-ahead), the
    beats its moves were sent for, and its melody (each onset's pitch, held to the next onset)."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EmulatorPort
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.live.listen import listen_file
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    drv = get_driver("ssc32")(robot, "/dev/emulated", serial=EmulatorPort(SSC32Emulator(robot)))
    drv.open()
    d = listen_file(path, drv, pace=0)
    if d.onsets.start or d.melody.start or d.sent.start:  # a clip longer than a listener keeps
        raise SystemExit(f"real_audio: {path} is longer than the onsets a listener keeps")
    onsets = [t for t, _v in d.onsets]
    melody = list(d.melody)
    mel = [
        (t, (melody[i + 1][0] if i + 1 < len(melody) else t + 0.3) - t, _hz(p))
        for i, (t, p) in enumerate(melody)
    ]
    return {"onsets": onsets, "beats": [c.beat for c in d.sent], "notes": mel, "melody": mel}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", type=Path, default=SET)
    ap.add_argument(
        "--analyzers", default=None, help="comma-separated (default: every one installed)"
    )
    args = ap.parse_args(argv)
    if not args.set.is_dir():
        print(f"no annotated set at {args.set}", file=sys.stderr)
        return 2
    from melomotion.music.analyzers import ANALYZERS, transcribe
    from melomotion.music.audio import read_audio

    names = (
        args.analyzers.split(",")
        if args.analyzers
        else [n for n, a in ANALYZERS.items() if a.available()]
    )
    clips = load_set(args.set)
    loads = {}
    y0, sr0, _ = read_audio(clips[0][1])
    for name in names:  # the first import, compile or model load is not the analysis
        t0 = time.perf_counter()
        transcribe(y0[: sr0 * 2], sr0, analyzer=name)
        loads[name] = time.perf_counter() - t0
    rows = []
    for clip, path, onset_refs, beat_ref, note_refs in clips:
        y, sr, _info = read_audio(path)
        secs = len(y) / sr
        lo, lb = librosa_defaults(y, sr)
        est = {"librosa defaults": {"onsets": lo, "beats": lb, "notes": None, "melody": None}}
        rtf = {}
        for name in names:
            t0 = time.perf_counter()
            score, details = transcribe(y, sr, analyzer=name)
            rtf[name] = secs / (time.perf_counter() - t0)
            tracks = {t.name: t for t in score.tracks}
            mel = score.tracks[0].notes if score.tracks else ()
            every = tracks.get(
                "audio notes (all voices)", score.tracks[0] if score.tracks else None
            )
            est[name] = {
                "onsets": details["onsets"],
                "beats": details["beats"],
                "melody": [(n.start_s, n.duration_s, _hz(n.pitch)) for n in mel],
                "notes": [(n.start_s, n.duration_s, _hz(n.pitch)) for n in every.notes]
                if every
                else [],
            }
        t0 = time.perf_counter()
        est["live (listen)"] = live_estimates(path)
        rtf["live (listen)"] = secs / (time.perf_counter() - t0)
        for who, e in est.items():
            rows.append(
                {
                    "clip": clip,
                    "analyzer": who,
                    "onset": [onset_f(r, e["onsets"]) for r in onset_refs],
                    "beat": None if beat_ref is None else beat_f(beat_ref, e["beats"]),
                    "tempo": None
                    if beat_ref is None
                    else (_tempo(_crop(e["beats"], beat_ref, 0.07)), _tempo(beat_ref)),
                    "notes": None
                    if note_refs is None or e["notes"] is None
                    else [note_f(r, e["notes"]) for r in note_refs],
                    "melody": None
                    if note_refs is None or e["melody"] is None
                    else [note_f(r, e["melody"]) for r in note_refs],
                    "n_onsets": (len(e["onsets"]), [len(r) for r in onset_refs]),
                    "rtf": rtf.get(who),
                }
            )

    def pair(v):
        return "-" if v is None else " / ".join(f"{a:.3f}" for a in v)

    print(
        "| clip | analyzer | onset F | beat F | tempo (found / annotated) | note F, all notes | note F, melody | onsets (found / people) | x real time |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        beat = "-" if r["beat"] is None else f"{r['beat']:.3f}"
        tempo = "-" if r["tempo"] is None else f"{r['tempo'][0]:.1f} / {r['tempo'][1]:.1f}"
        rt = "-" if r["rtf"] is None else f"{r['rtf']:.0f}"
        print(
            f"| {r['clip']} | {r['analyzer']} | {pair(r['onset'])} | {beat} | {tempo} | "
            f"{pair(r['notes'])} | {pair(r['melody'])} | {r['n_onsets'][0]} / "
            f"{'/'.join(map(str, r['n_onsets'][1]))} | {rt} |"
        )
    print()
    print("| analyzer | mean onset F (clip means) | mean beat F | first load (s) |")
    print("|---|---|---|---|")
    import statistics

    for who in ["librosa defaults", *names, "live (listen)"]:
        mine = [r for r in rows if r["analyzer"] == who]
        on = statistics.mean(statistics.mean(r["onset"]) for r in mine)
        beats = [r["beat"] for r in mine if r["beat"] is not None]
        bf = f"{statistics.mean(beats):.3f}" if beats else "-"
        ld = f"{loads[who]:.1f}" if who in loads else "-"
        print(f"| {who} | {on:.3f} | {bf} | {ld} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
