"""Video rendering speed against real time: the bundled Beethoven dance on the AL5A at 640x480,
30 fps, MuJoCo offscreen (EGL) and the 2D stick figure, each timed end to end (servo model,
frames, H.264 + AAC encoding). Target: MuJoCo at least 2x faster than real time.

    python benchmarks/render_speed.py [--check]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.render.video import render_video
    from melomotion.robots import load_robot

    song = Path(str(resources.files("melomotion").joinpath("data", "songs", "beethoven_5.mid")))
    perf = dance(analyze(read_song(song)), load_robot("al5a"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for renderer in ("mujoco", "2d"):
            t0 = time.perf_counter()
            info = render_video(
                perf,
                Path(tmp) / f"{renderer}.mp4",
                audio=song,
                size=(640, 480),
                fps=30,
                renderer=renderer,
            )
            wall = time.perf_counter() - t0
            rows.append((renderer, info["seconds"], wall, info["frames"]))
    print("| renderer | video length | wall time | x real time | ms per frame |")
    print("|---|---|---|---|---|")
    for r, secs, wall, frames in rows:
        print(
            f"| {r} 640x480 30 fps | {secs:.2f} s | {wall:.2f} s | {secs / wall:.2f} | "
            f"{wall / frames * 1e3:.1f} |"
        )
    ok = rows[0][1] / rows[0][2] >= 2.0
    if args.check and not ok:
        print("\nTARGET MISSED: MuJoCo rendering below 2x real time")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
