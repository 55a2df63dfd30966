"""Mutation fuzzing of every reader, shared by the test suite (a few hundred cases) and
``fuzz/run_fuzz.py`` (10,000+ per reader). Only two outcomes are allowed: a valid result, or an
:class:`~melomotion.errors.InputError` with a one-line message - within ``TIME_LIMIT_S`` of CPU.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from pathlib import Path

from melomotion.errors import InputError

TIME_LIMIT_S = 2.0


def mutate(seed: bytes, ops: list[tuple[str, int, int]]) -> bytes:
    """Apply mutations: ("flip", index, byte), ("cut", index, _), ("huge", index, _) writes
    FF FF FF FF, ("dup", index, length) repeats a slice, ("del", index, length)."""
    b = bytearray(seed)
    for op, i, v in ops:
        if not b:
            break
        i %= len(b)
        if op == "flip":
            b[i] = v & 0xFF
        elif op == "cut":
            del b[i:]
        elif op == "huge":
            b[i : i + 4] = b"\xff\xff\xff\xff"
        elif op == "dup":
            b[i:i] = b[i : i + (v % 64) + 1] * 8
        elif op == "del":
            del b[i : i + (v % 16) + 1]
    return bytes(b)


def check(reader: Callable[[Path], object], path: Path) -> str:
    """Run ``reader`` on ``path``; return "ok" or "error"; raise AssertionError otherwise. The
    time limit is on this process's CPU time, so a loaded machine does not fail it."""
    t0 = time.process_time()
    try:
        reader(path)
        outcome = "ok"
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, f"not a one-line message: {msg!r}"
        outcome = "error"
    elapsed = time.process_time() - t0
    assert elapsed < TIME_LIMIT_S, f"took {elapsed:.2f} s of CPU"
    return outcome


def readers() -> dict[str, tuple[Callable[[Path], object], str]]:
    """Reader name -> (reader, file suffix)."""
    from melomotion.choreography import load_performance
    from melomotion.gestures import load_library, load_scenario
    from melomotion.music import read_song
    from melomotion.music.audio import read_audio
    from melomotion.robots import load_robot, load_robot_file

    khr1 = load_robot("khr1")
    return {
        "midi": (read_song, ".mid"),
        "muse": (read_song, ".med"),
        "audio_header": (read_audio, ".wav"),
        "robot_yaml": (load_robot_file, ".yaml"),
        "gesture_yaml": (lambda p: load_library(p, khr1), ".yaml"),
        "scenario_yaml": (load_scenario, ".yaml"),
        "performance_json": (load_performance, ".json"),
    }


def seeds() -> dict[str, list[bytes]]:
    """Real files to mutate, per reader."""
    from importlib import resources

    import numpy as np

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.robots import load_robot

    root = Path(str(resources.files("melomotion")))
    songs = root / "data" / "songs"
    midi = [p.read_bytes() for p in sorted(songs.glob("*.mid"))]
    muse = []
    fixture = Path(__file__).resolve().parents[2] / "tests" / "data" / "thesis_fig53.med"
    if fixture.is_file():
        muse.append(fixture.read_bytes())
    muse.append(
        b'<muse version="2.0"><song><tempolist fix="500000"/><miditrack><part>'
        b'<poslen tick="0"/><event tick="0" len="384" a="60" b="90" c="64"/></part>'
        b"</miditrack></song></muse>"
    )
    import wave

    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes((np.sin(np.arange(8000) / 5) * 8000).astype("<i2").tobytes())
    robots = [(root / "robots" / "data" / f).read_bytes() for f in ("al5a.yaml", "khr1.yaml")]
    gestures = [(root / "gestures" / "data" / "khr1.yaml").read_bytes()]
    scen = (
        b"robot: khr1\nsequence:\n  - home\n  - {gesture: box, repeat: 2}\n"
        b"  - {gesture: head_updown, invert: true}\n"
    )
    perf = dance(analyze(read_song(songs / "beethoven_5.mid")), load_robot("al5a"), preset="thesis")
    return {
        "midi": midi,
        "muse": muse,
        "audio_header": [buf.getvalue()],
        "robot_yaml": robots,
        "gesture_yaml": gestures,
        "scenario_yaml": [scen],
        "performance_json": [perf.to_json().encode()],
    }


HOSTILE = {
    "muse": [
        b'<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">'
        + b"".join(
            b'<!ENTITY a%d "%s">' % (i, (b"&a;" if i == 1 else b"&a%d;" % (i - 1)) * 10)
            for i in range(1, 9)
        )
        + b"]><muse><song>&a8;</song></muse>",
        b"<muse>" + b"<x>" * 200000 + b"</x>" * 200000 + b"</muse>",
    ],
    "robot_yaml": [
        b"a: &a [x, x, x, x, x, x, x, x, x]\n"
        + b"".join(
            b"%c: &%c [*%c, *%c, *%c, *%c, *%c, *%c]\n" % ((98 + i,) * 2 + (97 + i,) * 6)
            for i in range(8)
        ),
        b"&a [*a]\n",
        b"[" * 100000 + b"]" * 100000,
        b"[a, " * 200000,  # brackets with something between them, near the 1 MiB cap
    ],
    "performance_json": [b"[" * 200000 + b"]" * 200000, b'{"format": NaN}'],
}


# ---- hostile files: small (or merely legal) files that ask for huge work -----------------------
def _smf(tracks: list[bytes], tpb: int = 480, fmt: int = 1) -> bytes:
    import struct

    out = b"MThd" + struct.pack(">IHHH", 6, fmt, len(tracks), tpb)
    for t in tracks:
        out += b"MTrk" + struct.pack(">I", len(t)) + t
    return out


def _vlq(n: int) -> bytes:
    out = [n & 0x7F]
    n >>= 7
    while n:
        out.append(0x80 | (n & 0x7F))
        n >>= 7
    return bytes(reversed(out))


def hostile_songs() -> dict[str, tuple[str, bytes]]:
    """Name -> (suffix, bytes): the tiny-MIDI family, huge tempo values, MusE files with huge
    ticks, and a file of two million notes. Each must be refused or performed within the
    harness's time and memory bounds."""
    end = b"\x00\xff\x2f\x00"
    note_then_gap = b"\x00\x90\x3c\x64" + _vlq(0x0FFFFFFF) + b"\x80\x3c\x00"
    songs: dict[str, tuple[str, bytes]] = {
        # 1 tick per beat and one delta of 0x0FFFFFFF: 268 million beats in 37 bytes
        "tiny_huge_delta": (".mid", _smf([note_then_gap + end], tpb=1)),
        # the same in 16 tracks, and at 960 ticks per beat
        "tiny_16_tracks": (".mid", _smf([note_then_gap + end] * 16, tpb=1)),
        "huge_delta_960": (".mid", _smf([note_then_gap + end], tpb=960)),
        # the slowest tempo there is (0xFFFFFF us per beat: 16.8 s a beat) over 2,000 beats
        "slowest_tempo": (
            ".mid",
            _smf(
                [
                    b"\x00\xff\x51\x03\xff\xff\xff"
                    + b"".join(b"\x00\x90\x3c\x64\x83\x60\x80\x3c\x00" for _ in range(2000))
                    + end
                ]
            ),
        ),
        # the fastest tempo (1 us per beat) with a huge delta: few seconds, 268 M beats
        "fastest_tempo": (
            ".mid",
            _smf([b"\x00\xff\x51\x03\x00\x00\x01" + note_then_gap + end], tpb=1),
        ),
        # ten thousand tempo changes, one per tick, in a short song
        "tempo_storm": (
            ".mid",
            _smf(
                [
                    b"".join(
                        b"\x01\xff\x51\x03" + (200_000 + 37 * k).to_bytes(3, "big")
                        for k in range(10_000)
                    )
                    + b"\x00\x90\x3c\x64\x60\x80\x3c\x00"
                    + end
                ]
            ),
        ),
        "muse_huge_tick": (
            ".med",
            b'<muse version="2.0"><song><tempolist fix="500000"/><miditrack><part>'
            b'<poslen tick="0" len="10"/><event tick="21474800" len="30" a="60" b="90"/>'
            b"</part></miditrack></song></muse>",
        ),
        "muse_huge_tempo": (
            ".med",
            b'<muse version="2.0"><song><tempolist fix="500000"><tempo at="21474837">'
            b"<tick>0</tick><val>2147483647</val></tempo></tempolist><miditrack><part>"
            b'<event tick="0" len="384" a="60" b="90"/><event tick="38400" len="384" a="62" '
            b'b="90"/></part></miditrack></song></muse>',
        ),
        "muse_huge_offset": (
            ".med",
            b'<muse version="2.0"><song><miditrack><part><poslen tick="4294967295" len="1"/>'
            b'<event tick="0" len="5" a="60" b="90"/></part></miditrack></song></muse>',
        ),
    }
    # two million notes: 11 MB of running-status note pairs
    body = bytearray(b"\x00\x90\x3c\x64")
    pair = b"\x01\x3c\x00\x00\x3e\x64"
    body += pair * 1_999_999 + b"\x01\x3c\x00" + end
    songs["two_million_notes"] = (".mid", _smf([bytes(body)]))
    return songs


def hostile_scenarios() -> dict[str, bytes]:
    """Scenario files of a few hundred bytes that ask for hours of motion."""
    return {
        "repeat_bomb": b"robot: khr1\nsequence:\n" + b"  - {gesture: box, repeat: 1000}\n" * 10,
        "alias_bomb": b"robot: khr1\nsequence: &s [box, box, box, box]\nx: [*s, *s, *s, *s]\n",
    }


PERFORM = """
import resource, sys, time
t0 = time.perf_counter()
from melomotion.errors import InputError
kind, path = sys.argv[1], sys.argv[2]
try:
    if kind == "song":
        from melomotion.analysis import analyze
        from melomotion.choreography import dance
        from melomotion.music import read_song
        from melomotion.robots import load_robot
        a = analyze(read_song(path))
        for preset in ("thesis", "expressive"):
            dance(a, load_robot("al5a"), preset=preset)
    else:
        from melomotion.gestures import expand, load_library, load_scenario
        from melomotion.robots import load_robot
        r = load_robot("khr1")
        expand(load_scenario(path), load_library(None, r), r)
    outcome = "performed"
except InputError as exc:
    outcome = "refused: " + str(exc).split(": ", 1)[-1]
import re
status = open("/proc/self/status").read()  # this process's own peak (ru_maxrss is inherited)
m = re.search(r"VmHWM:\\s+(\\d+)", status)
rss = int(m.group(1)) / 1024 if m else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(f"{outcome}\\t{time.perf_counter() - t0:.3f}\\t{rss:.0f}")
"""


def run_hostile(kind: str, path: Path) -> tuple[str, float, float]:
    """Read and perform a hostile file in a fresh process: (outcome, seconds, peak RSS MB)."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", PERFORM, kind, str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if out.returncode != 0:
        return f"crashed: {out.stderr.strip().splitlines()[-1:]}", float("inf"), float("inf")
    outcome, secs, rss = out.stdout.strip().rsplit("\t", 2)
    return outcome, float(secs), float(rss)
