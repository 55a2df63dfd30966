"""Hardening: fuzzed inputs, safety properties over every robot, mode and preset, serial faults,
atomic writes under kill -9, and load."""

import math
import os
import subprocess
import sys
import threading
import time
from importlib import resources
from pathlib import Path

import hostile as _fuzz  # fuzz/hostile.py (pytest's pythonpath)
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from melomotion.analysis import analyze
from melomotion.choreography import dance, improvise, scenario
from melomotion.drivers import Command, DriverError, get_driver
from melomotion.drivers.emulators import EMULATORS, PtyLink
from melomotion.gestures import expand, load_library
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import builtin_robots, load_robot
from melomotion.show import ShowError, SimulatedClock, run_show

READERS = _fuzz.readers()
SEEDS = _fuzz.seeds()
SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
ops = st.lists(
    st.tuples(
        st.sampled_from(["flip", "cut", "huge", "dup", "del"]),
        st.integers(0, 1 << 20),
        st.integers(0, 255),
    ),
    min_size=1,
    max_size=6,
)


@pytest.mark.parametrize("name", sorted(READERS))
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_fuzzed_readers_give_a_result_or_a_one_line_error(name, data, tmp_path):
    reader, suffix = READERS[name]
    seed = data.draw(st.sampled_from(SEEDS[name]))
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(_fuzz.mutate(seed, data.draw(ops)))
    _fuzz.check(reader, path)


@pytest.mark.parametrize("name", sorted(_fuzz.HOSTILE))
def test_hostile_files(name, tmp_path):
    reader, suffix = READERS[name]
    for k, blob in enumerate(_fuzz.HOSTILE[name]):
        path = tmp_path / f"hostile{k}{suffix}"
        path.write_bytes(blob)
        assert _fuzz.check(reader, path) == "error"


def test_oversized_files_are_refused_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# x\n" * (300 * 1024))
    assert _fuzz.check(READERS["robot_yaml"][0], big) == "error"


# ---- safety properties ----------------------------------------------------------------------

ROBOTS = {n: load_robot(n) for n in builtin_robots()}
scores = st.builds(
    lambda notes, tpb: build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(tpb)),
    st.lists(
        st.tuples(
            st.integers(0, 8000),
            st.integers(0, 2000),
            st.integers(0, 127),
            st.integers(1, 127),
            st.integers(0, 127),
        ),
        min_size=1,
        max_size=40,
    ),
    st.sampled_from([96, 480]),
)
MODES = ["dance-thesis", "dance-expressive", "improvise", "scenario"]


def _perform(mode, a, robot):
    if mode.startswith("dance"):
        return dance(a, robot, preset=mode.split("-")[1])
    lib = load_library(None, robot)
    if mode == "improvise":
        return improvise(a, robot, lib, seed=1)
    from melomotion.gestures import scenario_from_dict

    names = [g for g in lib.gestures][:4]
    return scenario(
        expand(scenario_from_dict({"robot": robot.name, "sequence": names}), lib, robot),
        robot,
        a,
        blend="sigmoid",
    )


@settings(max_examples=60, deadline=None)
@given(score=scores, robot=st.sampled_from(sorted(ROBOTS)), mode=st.sampled_from(MODES))
def test_no_unsafe_command_from_any_mode(score, robot, mode):
    bot = ROBOTS[robot]
    try:
        perf = _perform(mode, analyze(score), bot)
    except Exception as exc:  # noqa: BLE001 - a refusal must be an InputError
        from melomotion.errors import InputError

        assert isinstance(exc, InputError), exc
        return
    times = [c.t for c in perf.cues]
    assert times == sorted(times)
    driver = get_driver("sim")(bot)
    for c in perf.cues:
        for j, v in c.targets.items():
            joint = bot.joint(j)
            assert joint.min <= v <= joint.max and math.isfinite(v)
        cmd = driver.gate.admit(
            Command(
                c.t,
                dict(c.targets),
                None if c.speed is None else {j: c.speed for j in c.targets},
                c.acceleration,
            )
        )
        for j, sp in (cmd.speed or {}).items():
            assert sp <= bot.joint(j).max_speed_dps


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_never_reach_an_encoder(bad):
    for name in ("asc16", "ssc32", "maestro", "sim"):
        drv = get_driver(name)(ROBOTS["al5a"], serial=object())
        for cmd in (
            Command(0.0, {"base": bad}),
            Command(bad, {"base": 1.0}),
            Command(0.0, {"base": 1.0}, {"base": bad}),
            Command(0.0, {"base": 1.0}, None, bad),
        ):
            with pytest.raises(DriverError, match="refused"):
                drv.prepare(cmd)


# ---- serial faults --------------------------------------------------------------------------


class _Silent:
    """An emulator that never answers (a controller that stopped, or was reset and lost its link)."""

    def __init__(self, inner, answer_first=0):
        self.inner = inner
        self.left = answer_first

    def feed(self, data):
        reply = self.inner.feed(data)
        if self.left > 0:
            self.left -= 1
            return reply
        return b""


@pytest.mark.parametrize(
    "name, robot, answers", [("maestro", "al5a", 0), ("rcb1", "khr1", 3), ("dynamixel", None, 0)]
)
def test_a_controller_that_stops_answering(name, robot, answers):
    from melomotion.robots import load_robot_file

    bot = ROBOTS[robot] if robot else load_robot_file("examples/robots/dxl_arm.yaml")
    perf = dance(analyze(read_song(SONGS / "mozart_k545.mid")), bot, preset="thesis")
    before = set(threading.enumerate())
    link = PtyLink(_Silent(EMULATORS[name](bot), answers))
    with link:
        t0 = time.monotonic()
        with pytest.raises(ShowError) as exc:
            run_show(perf, lambda: get_driver(name)(bot, link.port), clock=SimulatedClock())
        assert time.monotonic() - t0 < 1.0  # stopped, homed (where possible) and closed within 1 s
    assert exc.value.code == 1 and "no reply" in str(exc.value)
    time.sleep(0.1)
    assert set(threading.enumerate()) <= before  # no thread left running


def test_partial_writes_stop_the_show():
    class Short:
        def __init__(self):
            self.n = 0

        def write(self, data):
            self.n += 1
            return len(data) if self.n < 5 else len(data) // 2

        def read(self, n):
            return b""

        def close(self):
            pass

    bot = ROBOTS["al5a"]
    perf = dance(analyze(read_song(SONGS / "mozart_k545.mid")), bot, preset="thesis")
    with pytest.raises(ShowError, match="short write"):
        run_show(perf, lambda: get_driver("asc16")(bot, serial=Short()), clock=SimulatedClock())


# ---- nothing lost -----------------------------------------------------------------------------


@pytest.mark.parametrize("what", ["performance", "export", "scenario_plot"])
def test_a_kill_mid_write_leaves_the_old_file(tmp_path, what):
    target = tmp_path / (
        "out.json" if what == "performance" else "out.csv" if what == "export" else "out.png"
    )
    target.write_text("OLD")
    code = f"""
import time, melomotion._io as io
real_replace = io.os.replace
def slow_replace(a, b):
    time.sleep(30)
    real_replace(a, b)
io.os.replace = slow_replace
from melomotion.analysis import analyze
from melomotion.choreography import dance
from melomotion.music import read_song
from melomotion.robots import load_robot
perf = dance(analyze(read_song({str(SONGS / "mozart_k545.mid")!r})), load_robot('al5a'))
if {what!r} == "performance":
    perf.save({str(target)!r})
elif {what!r} == "export":
    from melomotion.render import write_export
    write_export(perf, {str(target)!r})
else:
    from melomotion.render import plot_performance
    plot_performance(perf, {str(target)!r})
"""
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 60

    def written():
        return [t for t in tmp_path.glob(f".{target.name}.*") if t.stat().st_size > 0]

    while time.time() < deadline and not written():
        time.sleep(0.05)
    time.sleep(0.2)  # inside the (slowed) rename now
    tmps = written()
    assert tmps and tmps[0].stat().st_size > 0, "the new file was never written"
    os.kill(proc.pid, 9)
    proc.wait()
    assert target.read_text() == "OLD"  # the old file, whole


# ---- load -------------------------------------------------------------------------------------


@pytest.mark.slow
def test_studio_with_20_concurrent_clients(tmp_path):
    import socket
    from concurrent.futures import ThreadPoolExecutor

    import httpx
    import uvicorn

    from melomotion.studio.app import create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(tmp_path / "d", token="t", hosts=[f"127.0.0.1:{port}"])
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    while not srv.started:
        time.sleep(0.05)
    base = f"http://127.0.0.1:{port}"
    try:
        auth = {"X-Studio-Token": "t"}
        with httpx.Client(timeout=60, headers=auth) as c:
            c.post(
                f"{base}/api/songs",
                params={"name": "b5.mid"},
                content=(SONGS / "beethoven_5.mid").read_bytes(),
                headers={"Content-Type": "application/octet-stream"},
            )

        def one(k):
            with httpx.Client(timeout=60, headers=auth) as c:
                r = c.post(
                    f"{base}/api/performances",
                    json={
                        "robot": ["al5a", "khr1"][k % 2],
                        "mode": "dance",
                        "song": "b5.mid",
                        "preset": ["thesis", "expressive"][k % 2],
                    },
                )
                return r.status_code, r.json().get("cues")

        t0 = time.perf_counter()
        with ThreadPoolExecutor(20) as pool:
            results = list(pool.map(one, range(20)))
        elapsed = time.perf_counter() - t0
        assert all(code == 200 and cues for code, cues in results)
        assert {cues for k, (_, cues) in enumerate(results) if k % 2 == 0} == {
            29
        }  # correct, not garbled
        assert elapsed < 90
        with httpx.Client(timeout=5, headers=auth) as c:
            assert c.get(f"{base}/api/robots").status_code == 200  # still responsive
    finally:
        srv.should_exit = True
        th.join(timeout=5)


LONG_SONG = """
import re, sys
from melomotion.analysis import analyze
from melomotion.choreography import dance
from melomotion.music import read_song
from melomotion.robots import load_robot
score = read_song(sys.argv[1])
perf = dance(analyze(score), load_robot("khr1"), preset="expressive")
hwm = int(re.search(r"VmHWM:\\s+(\\d+)", open("/proc/self/status").read()).group(1)) * 1024
print(score.duration_s, len(perf.cues), hwm)
"""


def _peak_rss(path) -> tuple[float, int, int]:
    """(duration, cues, peak RSS bytes) of read + analyse + dance in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-c", LONG_SONG, str(path)], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    d, c, m = out.stdout.split()
    return float(d), int(c), int(m)


@pytest.mark.slow
def test_a_60_minute_midi_file_in_bounded_memory(tmp_path):
    """Memory as the kernel counts it (peak RSS of a fresh process, not tracemalloc, which made
    this 9x slower): a 60-minute song takes well under 400 MB, and the memory a note adds is
    about what it adds in a 6-minute song (linear, not quadratic)."""
    from conftest import mido_file

    def song(minutes: int, name: str):
        k_mel, k_bass = 240 * minutes, 120 * minutes  # 120 bpm
        notes = [(k * 240, 200, 60 + (k * 7) % 24, 64 + k % 60, 64) for k in range(k_mel)]
        bass = [(k * 480, 400, 40 + k % 12, 80, 64) for k in range(k_bass)]
        path = tmp_path / name
        mido_file([notes, bass]).save(path)
        return path, k_mel + k_bass

    (short, n_short), (long, n_long) = song(6, "short.mid"), song(60, "long.mid")
    _, _, base = _peak_rss(short)
    duration, cues, peak = _peak_rss(long)
    assert duration > 3590 and cues > 5000
    assert peak < 400 * 2**20
    per_note = (peak - base) / (n_long - n_short)
    assert per_note < 8 * 1024  # bytes of RSS per added note


@pytest.mark.parametrize(
    "reader, what",
    [
        ("melomotion.music.midi:read_midi", "MIDI file"),
        ("melomotion.music.muse:read_muse", "MusE project"),
        ("melomotion.performance:load_performance", "performance file"),
        ("melomotion.robots:load_robot", "YAML file"),
        ("melomotion.music.audio:read_audio", "audio file"),  # the analysers' and listen's
        ("melomotion.music.synth:audio_path", "audio or song file"),  # what a show plays
    ],
)
def test_every_file_reader_refuses_a_fifo_a_directory_and_a_missing_file(tmp_path, reader, what):
    """Every file the tool reads (through one capped read, ``_io.read_capped``, or an audio
    reader's own checks before soundfile opens it): a FIFO is refused at once (a plain read
    would block forever), as are a directory and a missing file, each naming the path."""
    import importlib
    import os

    from melomotion.errors import InputError

    mod, name = reader.split(":")
    fn = getattr(importlib.import_module(mod), name)
    fifo = tmp_path / "pipe.mid"
    os.mkfifo(fifo)
    for path, fact in (
        (fifo, "not a regular file"),
        (tmp_path, "is a directory"),
        (tmp_path / "nope.yaml", "not found"),
    ):
        with pytest.raises(InputError) as exc:
            fn(str(path))
        assert fact in str(exc.value) and str(path) in str(exc.value)


def test_a_render_whose_process_is_killed_leaves_no_fluidsynth_writing(tmp_path):
    """A note left sounding keeps FluidSynth rendering for ever (``synth._render`` stops it at
    the song's end); when the process that started it is killed (SIGKILL: no ``finally``
    runs), FluidSynth dies with it, and its file stops growing, instead of filling the disk."""
    import shutil

    import mido

    from melomotion.music.synth import find_soundfont

    font, exe = find_soundfont(), shutil.which("fluidsynth")
    assert font and exe and shutil.which("setpriv")  # the test command installs them
    mid = tmp_path / "held.mid"
    f = mido.MidiFile()
    t = mido.MidiTrack()
    t += [mido.Message("program_change", program=19), mido.Message("note_on", note=60, velocity=90)]
    t.append(mido.MetaMessage("end_of_track", time=480))  # the note is never released
    f.tracks.append(t)
    f.save(str(mid))
    out = tmp_path / "held.wav"
    code = (
        "from pathlib import Path; from melomotion.music.synth import _render; "
        f"_render({exe!r}, {str(font)!r}, Path({str(mid)!r}), Path({str(out)!r}), 36000.0)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.monotonic() + 60
    while not (out.is_file() and out.stat().st_size > 10_000_000):  # rendering, past 60 s
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    time.sleep(0.5)
    size = out.stat().st_size
    time.sleep(1.0)
    assert out.stat().st_size == size  # FluidSynth renders ~200x real time: 35 MB a second


def _raise_in_worker(kind):
    from melomotion.errors import InputError, OutputError, RobotError

    if kind == "input":
        raise InputError("song.mid", "not a MIDI file")
    if kind == "robot":
        raise RobotError(None, "no joints")
    raise OutputError("out.json", "disk full")


def test_an_error_raised_in_a_worker_process_reaches_the_parent_whole():
    """An error raised in a worker process (a benchmark's pool, the studio's children) is sent to
    the parent pickled; rebuilt from its message alone, ``InputError(path, problem)`` failed to
    unpickle there, and the pool's result thread died with the caller waiting for ever."""
    import multiprocessing

    from melomotion.errors import InputError, OutputError, RobotError

    with multiprocessing.get_context("fork").Pool(1) as pool:
        for kind, cls, text in (
            ("input", InputError, "song.mid: not a MIDI file"),
            ("robot", RobotError, "no joints"),
            ("output", OutputError, "out.json: disk full"),
        ):
            res = pool.apply_async(_raise_in_worker, (kind,))
            with pytest.raises(cls) as caught:
                res.get(timeout=30)
            assert str(caught.value) == text and type(caught.value) is cls
