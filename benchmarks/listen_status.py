"""The studio's Listen panel status: its cost as a show goes on, against walking the log.

The panel's status (``GET /api/listen``, and the answer to each Tap) once walked every record
the listener had written: some 15 a second (onsets, pitches, beats, moves), so an hour into a
show each status walked 50,000 records on the studio's event loop, and the records stayed in
memory. :class:`melomotion.studio.drive.PanelLog` keeps the status's figures up to date as each
record is written instead. This script hears a bundled song (rendered with FluidSynth) through
:func:`melomotion.live.listen.listen_file` once, repeats its records on the listener's clock to
the length of a show, and times, at each length, the walk (the status as it was computed before,
the baseline) against :meth:`PanelLog.summary`, in the same run: medians of 30 calls. It checks
that both give the same figures, and reports the memory the kept records take.

    python benchmarks/listen_status.py [--minutes 1 10 60 120] [--check]

``--check`` fails (exit 1) where the kept figures take a millisecond or more at any length.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import tracemalloc
from importlib import resources
from pathlib import Path

from _timing import median_ms

SONG = Path(str(resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")))
FONTS = ("/usr/share/sounds/sf2/TimGM6mb.sf2", "/usr/share/sounds/sf2/FluidR3_GM.sf2")


def walked(records: list[dict], home: dict) -> dict:
    """The status's figures as the panel computed them before: a walk over every record."""
    tapped = [r for r in records if r.get("kind") == "tap"]
    moves = [r for r in records if r.get("kind") == "command"]
    pose = dict(home)
    for r in moves:
        pose.update(r["targets"])
    said = [r for r in records if r.get("kind") in ("rest", "beat_lost", "beat_found")]
    pitches = [r["pitch"] for r in records if r.get("kind") == "pitch"]
    return {
        "moves": len(moves),
        "taps": len(tapped),
        "tapped_bpm": next((r["bpm"] for r in reversed(tapped) if "bpm" in r), None),
        "beats": [r["beat"] for r in moves][-9:],
        "onsets": sum(1 for r in records if r.get("kind") == "onset"),
        "sways": sum(1 for r in records if r.get("kind") == "sway"),
        "pitch": pitches[-1] if pitches else None,
        "pose": pose,
        "said": [r["kind"] for r in said][-5:],
    }


def kept(got: dict) -> dict:
    """:meth:`PanelLog.summary`'s figures, named as :func:`walked` names them."""
    c = got["counts"]
    return {
        "moves": c.get("command", 0),
        "taps": c.get("tap", 0),
        "tapped_bpm": got["tapped_bpm"],
        "beats": got["beats"],
        "onsets": c.get("onset", 0),
        "sways": c.get("sway", 0),
        "pitch": got["pitch"],
        "pose": got["pose"],
        "said": [s["kind"] for s in got["said"]],
    }


def heard(tmp: Path) -> tuple[list[dict], float]:
    """One listening to the bundled song: its records (in memory) and its length (s)."""
    from melomotion.drivers import get_driver
    from melomotion.live.listen import listen_file
    from melomotion.robots import load_robot
    from melomotion.studio.drive import PanelLog

    font = next((f for f in FONTS if Path(f).is_file()), None)
    if font is None:
        raise SystemExit("listen_status: no soundfont (apt-get install timgm6mb-soundfont)")
    wav = tmp / "song.wav"
    subprocess.run(
        ["fluidsynth", "-ni", "-q", "-r", "44100", "-F", str(wav), font, str(SONG)], check=True
    )
    robot = load_robot("al5a")
    drv = get_driver("sim")(robot, None)
    drv.open()
    log = PanelLog(robot.home, keep=True)
    dance = listen_file(wav, drv, log=log, pace=0, taps=[2.0, 2.5, 3.0, 3.5])
    return list(log.records), dance.heard_s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, nargs="+", default=[1, 10, 60, 120])
    ap.add_argument("--check", action="store_true", help="fail where a status takes 1 ms")
    args = ap.parse_args(argv)
    from melomotion.robots import load_robot
    from melomotion.studio.drive import PanelLog

    home = load_robot("al5a").home
    with tempfile.TemporaryDirectory() as tmp:
        one, length = heard(Path(tmp))
    one = [r for r in one if r.get("kind") != "clock"]
    rate = len(one) / length
    print(f"one hearing: {len(one)} records over {length:.0f} s ({rate:.1f} a second)\n")
    print(
        "| show | records | walk (before): median ms | kept (now): median ms | ratio | kept records' memory (MB) |"
    )
    print("|---|---|---|---|---|---|")
    worst = 0.0
    for minutes in args.minutes:
        records, log = [], PanelLog(home)
        tracemalloc.start()
        k = 0
        while len(records) < minutes * 60 * rate:
            for r in one:
                r = {**r, "t": r["t"] + k * length}
                if "beat" in r:
                    r["beat"] += k * length
                records.append(r)
                log.write(r)
            k += 1
        mem = tracemalloc.get_traced_memory()[0] / 2**20
        tracemalloc.stop()
        got = kept(log.summary())
        if got != walked(records, home):
            raise SystemExit(f"listen_status: the figures differ at {minutes:g} min")
        before = median_ms(lambda: walked(records, home))  # noqa: B023
        now = median_ms(log.summary)
        worst = max(worst, now)
        print(
            f"| {minutes:g} min | {len(records):,} | {before:.2f} | {now:.4f} | "
            f"{before / now:,.0f}x | {mem:.0f} |"
        )
    if args.check and worst >= 1.0:
        print(f"missed: a status took {worst:.2f} ms (target under 1 ms)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
