"""Shared fixtures: MIDI files written with mido (an independent encoder), the thesis fixture,
music21 corpus pieces converted to MIDI, and an in-process CLI runner."""

from __future__ import annotations

import os
from pathlib import Path

import mido
import pytest

DATA = Path(__file__).parent / "data"
THESIS_MED = DATA / "thesis_fig53.med"

# The note events of thesis Fig. 5.3 / 5.15: (tick, len, pitch, velocity, release)
THESIS_EVENTS = [
    (1532, 568, 92, 110, 64),
    (1534, 568, 80, 89, 64),
    (1540, 558, 56, 85, 64),
    (1542, 550, 55, 98, 64),
    (1542, 554, 60, 89, 64),
    (2196, 96, 92, 110, 64),
    (2196, 44, 80, 89, 64),
    (2198, 40, 56, 89, 64),
    (2200, 26, 60, 85, 64),
    (2204, 22, 55, 98, 64),
    (2970, 120, 83, 110, 64),
    (2972, 90, 89, 98, 64),
    (2972, 84, 53, 93, 64),
    (2974, 80, 59, 89, 64),
    (3076, 64, 84, 51, 64),
    (3092, 136, 89, 73, 64),
    (3168, 88, 84, 76, 64),
    (3242, 64, 83, 98, 64),
    (3346, 32, 77, 79, 64),
    (3446, 102, 82, 98, 64),
    (3530, 142, 83, 98, 64),
    (3732, 428, 82, 93, 64),
    (3736, 410, 58, 79, 64),
    (3740, 394, 52, 85, 64),
    (4230, 254, 80, 98, 64),
    (4502, 42, 77, 98, 64),
    (4506, 32, 56, 82, 64),
    (4508, 22, 60, 79, 64),
    (4512, 18, 55, 82, 64),
]


def mido_file(
    tracks: list[list[tuple[int, int, int, int, int]]],
    *,
    ticks_per_beat: int = 480,
    tempos: list[tuple[int, int]] = ((0, 500_000),),
    channels: list[int] | None = None,
    type: int = 1,
) -> mido.MidiFile:
    """A MIDI file built with mido from note tuples (start, duration, pitch, velocity, release).

    Note-offs are real note_off messages; at equal ticks offs come before ons.
    """
    mid = mido.MidiFile(type=type, ticks_per_beat=ticks_per_beat)
    channels = channels or list(range(len(tracks)))

    def append(track, events):
        last = 0
        for tick, _, msg in sorted(events, key=lambda e: (e[0], e[1])):
            track.append(msg.copy(time=tick - last))
            last = tick

    tempo_events = [(t, 0, mido.MetaMessage("set_tempo", tempo=us)) for t, us in tempos]
    note_events = []
    for notes, ch in zip(tracks, channels, strict=True):
        ev = []
        for s, d, p, v, r in notes:
            ev.append((s, 2, mido.Message("note_on", channel=ch, note=p, velocity=v)))
            ev.append(
                (s + d, 1 if d else 3, mido.Message("note_off", channel=ch, note=p, velocity=r))
            )
        note_events.append(ev)
    if type == 0:
        t = mido.MidiTrack()
        append(t, tempo_events + [e for ev in note_events for e in ev])
        mid.tracks.append(t)
    else:
        t0 = mido.MidiTrack()
        append(t0, tempo_events)
        mid.tracks.append(t0)
        for ev in note_events:
            t = mido.MidiTrack()
            append(t, ev)
            mid.tracks.append(t)
    return mid


@pytest.fixture
def write_mid(tmp_path):
    counter = iter(range(10_000))

    def write(tracks, name=None, **kw) -> Path:
        path = tmp_path / (name or f"song{next(counter)}.mid")
        mido_file(tracks, **kw).save(path)
        return path

    return write


@pytest.fixture
def thesis_mid(tmp_path) -> Path:
    """The thesis events as a MIDI file at 384 ticks per beat, 120 bpm."""
    path = tmp_path / "thesis_fig53.mid"
    mido_file([THESIS_EVENTS], ticks_per_beat=384).save(path)
    return path


STUDIO_TOKEN = "test-token"


@pytest.fixture
def studio_client(tmp_path):
    """A studio app on a fresh data folder, through FastAPI's test client, with the token."""
    from fastapi.testclient import TestClient

    from melomotion.studio.app import create_app

    app = create_app(tmp_path / "data", token=STUDIO_TOKEN)
    with TestClient(app, headers={"X-Studio-Token": STUDIO_TOKEN}) as c:
        c.data_dir = tmp_path / "data"
        yield c


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: returns (exit code, stdout, stderr)."""
    from melomotion.cli import main

    def run(*args: str):
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    return run


# Real music nobody here wrote: music21's corpus, converted to MIDI by music21 at test time.
CORPUS_PIECES = [
    "bach/bwv1.6",
    "bach/bwv10.7",
    "bach/bwv101.7",
    "bach/bwv102.7",
    "bach/bwv66.6",
    "bach/bwv153.1",
    "bach/bwv244.3",
    "bach/bwv26.6",
    "joplin/maple_leaf_rag",
    "schubert/Lindenbaum",
    "verdi/laDonnaEMobile",
    "handel/rinaldo/Lascia_chio_pianga",
    "mozart/k155/movement2",
    "haydn/opus1no1/movement3",
    "cpebach/h186",
    "weber/concertino_clarinet",
    "monteverdi/madrigal.3.1",
    "palestrina/Agnus_01",
    "ryansMammoth/7thRegimentReel",
    "ryansMammoth/42dHighlandRegimentStrathspey",
    "ryansMammoth/AWillieWeHaveMissdYouStrathspey",
    "ryansMammoth/AcrobatsHornpipe",
    "bach/bwv269",
]
# the pieces with dynamics (velocities that vary): from Joplin to Weber in the list above
DYNAMIC_PIECES = CORPUS_PIECES[
    CORPUS_PIECES.index("joplin/maple_leaf_rag") : CORPUS_PIECES.index("weber/concertino_clarinet")
    + 1
]


@pytest.fixture(scope="session")
def corpus_midi(tmp_path_factory) -> dict[str, Path]:
    """Each corpus piece converted to a MIDI file by music21 (once per test session)."""
    import warnings

    from music21 import corpus, midi, stream

    out = tmp_path_factory.mktemp("corpus")
    files = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in CORPUS_PIECES:
            s = corpus.parse(name)
            if isinstance(s, stream.Opus):
                s = s.scores[0]
            mf = midi.translate.streamToMidiFile(s)
            path = out / (name.replace("/", "_") + ".mid")
            mf.open(str(path), "wb")
            mf.write()
            mf.close()
            files[name] = path
    return files


os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering; set before mujoco is imported


@pytest.fixture
def fake_sound_input(monkeypatch):
    """A stand-in for ``sounddevice`` (this machine has no sound card) with one input, "Fake In": 2
    channels at 44,100 Hz, as PortAudio describes a device. An ``InputStream`` on it calls its
    callback with the test's audio (``state["audio"]``, frames x 2) in 441-frame blocks at
    ``state["pace"]`` x real time, then sets ``state["done"]``; any other device is refused as
    PortAudio refuses it (the device list also has "Fake Out", an output with no input).
    ``state["streams"]`` keeps each stream's arguments. ``state["drop"]``, ``(from s, seconds)``:
    the blocks then are lost, as in an input overflow, and the next one says so (its status's
    ``input_overflow``); each block's ``inputBufferAdcTime`` is its first sample's time on the
    stream's clock, or 0 (unknown) where ``state["adc"]`` is false, and each block comes
    ``state["latency"]`` s after its last sample was captured (its ``currentTime`` says so; the
    stream's ``latency`` is that). ``state["t0"]``: the monotonic time at which the stream's first
    sample was captured."""
    import sys
    import threading
    import time
    import types

    state = {"audio": None, "pace": 4.0, "streams": [], "done": threading.Event(), "drop": None}
    state.update(adc=True, latency=0.0, t0=None)
    info = {"name": "Fake In", "index": 0, "hostapi": 0, "max_input_channels": 2}
    info.update(max_output_channels=0, default_samplerate=44100.0)
    # and an output with no input, which no listing of inputs shows
    out = {
        **info,
        "name": "Fake Out",
        "index": 1,
        "max_input_channels": 0,
        "max_output_channels": 2,
    }

    def query_devices(device=None, kind=None):
        if device is None and kind is None:
            return [dict(info), dict(out)]
        if kind == "input" and device in (None, "Fake In", 0):
            return dict(info)
        raise ValueError(f"No input device matching {device!r}")

    def query_hostapis(index=None):
        return ({"name": "ALSA", "devices": [0, 1], "default_input_device": 0},)

    class InputStream:
        def __init__(self, device=None, channels=None, samplerate=None, callback=None, **kw):
            query_devices(device, "input")
            assert 1 <= channels <= 2 and samplerate == 44100
            self.callback, self.channels = callback, channels
            self.halt = threading.Event()
            self.latency = state["latency"]
            state["streams"].append({"device": device, "channels": channels, "rate": samplerate})

        def __enter__(self):
            self.thread = threading.Thread(target=self._run, daemon=True)
            self.thread.start()
            return self

        def _run(self):
            y, t0 = state["audio"], time.monotonic()
            state["t0"] = t0
            lost, late = False, state["latency"]
            for a in range(0, len(y), 441):
                if self.halt.is_set():
                    return
                block = y[a : a + 441, : self.channels]
                end = (a + len(block)) / 44100
                wait = t0 + end / state["pace"] + late - time.monotonic()
                if wait > 0:
                    time.sleep(wait)  # the block's last sample captured, then its delay
                drop = state["drop"]
                if drop is not None and drop[0] <= a / 44100 < drop[0] + drop[1]:
                    lost = True
                    continue
                adc = 50.0 + a / 44100 if state["adc"] else 0.0
                cur = 50.0 + end + late if state["adc"] else 0.0
                info = types.SimpleNamespace(inputBufferAdcTime=adc, currentTime=cur)
                status = types.SimpleNamespace(input_overflow=lost)
                self.callback(block, len(block), info, status)
                lost = False
            state["done"].set()

        def __exit__(self, *exc):
            self.halt.set()
            self.thread.join(timeout=5)

    mod = types.ModuleType("sounddevice")
    mod.query_devices, mod.query_hostapis, mod.InputStream = (
        query_devices,
        query_hostapis,
        InputStream,
    )
    monkeypatch.setitem(sys.modules, "sounddevice", mod)
    return state
