"""A fingerprint of the cues every mode builds on a fixed set of songs: run it before and after a
refactor that must not change the choreography, and compare the lines.

    python benchmarks/cue_hash.py [--songs bach/bwv66.6,...]

``--ignore rule_id`` leaves a cause key out of the hash (to compare across a change that added it
on purpose). One line per (song, robot, mode, preset): the SHA-256 of the performance's cues as JSON (times,
targets, speeds, accelerations and causes), the number of cues, and a combined hash at the end.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

SONGS = (
    "bundled:mozart_k545.mid",
    "bundled:beethoven_5.mid",
    "bach/bwv66.6",
    "joplin/maple_leaf_rag",
    "haydn/opus74no1/movement2",
    "verdi/laDonnaEMobile",
    "schubert/Lindenbaum",
)


def cue_digest(perf, ignore: tuple[str, ...] = ()) -> str:
    rows = [c.to_dict() if hasattr(c, "to_dict") else c for c in perf.to_dict()["cues"]]
    for r in rows:
        for key in ignore:
            r.get("cause", {}).pop(key, None)
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()


def main() -> int:
    from _songs import to_midi

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--songs", default=",".join(SONGS))
    ap.add_argument(
        "--ignore", default="", help="cause keys left out (a key added on purpose), comma-separated"
    )
    args = ap.parse_args()
    from melomotion.gestures.model import load_library
    from melomotion.modes import DanceOptions, ImproviseOptions, song_analysis
    from melomotion.robots import load_robot

    total = hashlib.sha256()
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.songs.split(","):
            path = to_midi(name, Path(tmp))
            for robot in ("al5a", "khr1"):
                bot = load_robot(robot)
                jobs = [
                    ("dance", DanceOptions(preset="expressive")),
                    ("dance", DanceOptions(preset="thesis")),
                    ("dance", DanceOptions(preset="expressive", idle="breathing")),
                    ("improvise", ImproviseOptions()),
                ]
                if len(song_analysis(path, DanceOptions()).score.tracks) > 1:
                    jobs.append(("dance", DanceOptions(preset="expressive", beat_track=1)))
                lib = load_library(None, bot)
                for mode, opts in jobs:
                    a = song_analysis(path, opts)
                    perf = opts.build(a, bot, lib) if mode == "improvise" else opts.build(a, bot)
                    d = cue_digest(perf, tuple(k for k in args.ignore.split(",") if k))
                    total.update(d.encode())
                    label = getattr(opts, "preset", "")
                    label += "+idle" if getattr(opts, "idle", "none") != "none" else ""
                    label += "+beat" if getattr(opts, "beat_track", None) is not None else ""
                    print(
                        f"{name:34s} {robot:5s} {mode:9s} {label:18s} {len(perf.cues):6d} {d[:16]}"
                    )
    print(f"combined {total.hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
