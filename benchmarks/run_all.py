"""Run every benchmark and print its table: one command for the whole set.

    python benchmarks/run_all.py [--quick]

Each benchmark measures its figure next to its baseline in the same run (see each script).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = [
    ("pipeline speed vs pretty_midi, CLI wall time", "pipeline_speed.py", []),
    ("scheduler dispatch error vs the thesis loop", "dispatch_timing.py", []),
    ("video rendering vs real time", "render_speed.py", []),
    ("servo model speed vs whole-robot stepping", "simulate_speed.py", []),
    ("batch throughput, 1 and 2 jobs", "batch_throughput.py", []),
    ("audio analysis accuracy and speed vs real time", "audio_accuracy.py", []),
    ("expressive preset vs thesis preset, AL5A", "expressive_vs_thesis.py", []),
    ("expressive preset vs thesis preset, KHR-1", "expressive_vs_thesis.py", ["--robot", "khr1"]),
    ("expressive planner scaling, 1k to 64k notes", "expressive_scaling.py", []),
    ("expression by ear: motion energy against the sound", "expression_by_ear.py", ["--real"]),
    ("studio under load: STOP, dispatch, 5xx, memory", "studio_load.py", []),
    ("editor response: slider to pose, drag redraws", "editor_response.py", []),
    ("live listening: landings against the beats, vs offline", "live_timing.py", []),
    ("live MIDI: note-on to the wire, every board", "midi_latency.py", []),
    ("live MIDI: planning a ramp, vs before", "ramp_planning.py", []),
    ("following a DAW's MIDI clock", "clock_follow.py", []),
    ("live listening: the Listen panel's status over a show", "listen_status.py", []),
    ("live listening: memory held over a long listening", "listen_memory.py", []),
    ("the sim driver's pose after a long live drive", "sim_position.py", []),
]


def main() -> int:
    quick = "--quick" in sys.argv
    failed = []
    for title, script, extra in BENCHMARKS:
        args = list(extra)
        if quick and script == "batch_throughput.py":
            args += ["--songs", "12"]
        if quick and script == "expression_by_ear.py":
            args += ["--songs", "3"]
        if quick and script == "audio_accuracy.py":
            args += ["--pieces", "3"]
        if quick and script == "listen_memory.py":
            args += ["--minutes", "10"]
        if quick and script == "midi_latency.py":
            args += ["--repeats", "1"]
        if quick and script == "live_timing.py":
            args += ["--set", "tuned", "--no-five-minutes"]
        print(f"\n## {title}\n", flush=True)
        # these report, the table judges
        report = (
            "audio_accuracy.py",
            "expression_by_ear.py",
            "live_timing.py",
            "ramp_planning.py",
            "clock_follow.py",  # its 1.5 times row misses 5 ms on purpose (its docstring)
        )
        check = [] if script in report else ["--check"]
        r = subprocess.run([sys.executable, str(HERE / script), *check, *args])
        if r.returncode:
            failed.append(script)
    if failed:
        print(f"\nmissed targets: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
