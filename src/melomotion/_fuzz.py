"""Mutation fuzzing of every reader, shared by the test suite (a few hundred cases) and
``fuzz/run_fuzz.py`` (10,000+ per reader). Only two outcomes are allowed: a valid result, or an
:class:`~melomotion.errors.InputError` with a one-line message - within ``TIME_LIMIT_S``.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from pathlib import Path

from .errors import InputError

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
    """Run ``reader`` on ``path``; return "ok" or "error"; raise AssertionError otherwise."""
    t0 = time.perf_counter()
    try:
        reader(path)
        outcome = "ok"
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, f"not a one-line message: {msg!r}"
        outcome = "error"
    elapsed = time.perf_counter() - t0
    assert elapsed < TIME_LIMIT_S, f"took {elapsed:.2f} s"
    return outcome


def readers() -> dict[str, tuple[Callable[[Path], object], str]]:
    """Reader name -> (reader, file suffix)."""
    from .choreography import load_performance
    from .gestures import load_library, load_scenario
    from .music import read_song
    from .music.audio import read_audio
    from .robots import load_robot, load_robot_file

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

    from .analysis import analyze
    from .choreography import dance
    from .music import read_song
    from .robots import load_robot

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
    ],
    "performance_json": [b"[" * 200000 + b"]" * 200000, b'{"format": NaN}'],
}
