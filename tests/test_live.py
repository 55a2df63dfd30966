"""Live: MIDI notes drive the robot as they are played; a show-control desk (OSC, MIDI Show
Control) fires prepared performances from a cue list; the JSON-lines log."""

import json
import re
import sys
import threading
import time

import mido
import pytest

from melomotion.drivers import get_driver
from melomotion.drivers.emulators import EmulatorPort
from melomotion.drivers.emulators.protocols import SSC32Emulator
from melomotion.errors import InputError
from melomotion.live import CueList, LiveLog, LiveNotes, QueuePort, ShowControl, parse_msc, run_midi
from melomotion.live.show_control import msc_message, run_msc, serve_osc
from melomotion.performance import Cue, Performance
from melomotion.robots import load_robot

AL5A = load_robot("al5a")


class Wire(EmulatorPort):
    """The emulator's port, recording when each write returned, and each write's bytes and what
    they decoded to."""

    def __init__(self, emu):
        super().__init__(emu)
        self.writes = []
        self.frames = []

    def written(self, data, received, settings):
        self.writes.append((time.perf_counter(), len(self.emu.received)))
        self.frames.append((data, list(received)))


def _ssc32(robot=AL5A):
    emu = SSC32Emulator(robot)
    return emu, get_driver("ssc32")(robot, "/dev/emulated", serial=Wire(emu))


def _played(emus):
    """The emulator behind the driver that played last (planning alone writes nothing)."""
    return [e for e in emus if e.received][-1]


def _degrees(robot, emu):
    """The last target the emulator decoded per joint, in degrees (the robot's calibration)."""
    out = {}
    by_channel = {
        j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers
    }
    for ch, units in emu.received:
        j = by_channel[ch]
        out[j.name] = j.controllers["ssc32"].to_degrees(units)
    return out


# ---- MIDI Show Control ---------------------------------------------------------------------------


def test_msc_messages_as_the_standard_writes_them():
    # MSC 1.1 (RP-002): F0 7F <device> 02 <command format> <command> <Q_number> [00 <Q_list>] F7;
    # the spec's own example, GO cue 235.6 of list 36.6 for lighting (format 01), device 1
    spec = bytes.fromhex("F07F0102010132 33352E36 00 33362E36 F7".replace(" ", ""))
    assert parse_msc(spec) == ("go", "235.6")
    assert parse_msc(bytes.fromhex("F07F7F027F02F7")) == ("stop", None)  # all-call, all types
    assert parse_msc((0x7F, 0x05, 0x02, 0x10, 0x03, 0x34)) == ("resume", "4")  # mido: unframed
    assert parse_msc(bytes.fromhex("F07F0102010A F7".replace(" ", ""))) == ("home", None)
    assert parse_msc(bytes.fromhex("F07F0102010131F7"), device=2) is None  # another device
    assert parse_msc(bytes.fromhex("F07F7F02010131F7"), device=2) == ("go", "1")  # all-call
    assert parse_msc(bytes.fromhex("F07E7F0601F7")) is None  # identity request, not MSC
    assert parse_msc(bytes.fromhex("F07F01020111F7")) is None  # a command we do not take
    assert parse_msc(bytes.fromhex("F07F010201013141F7")) is None  # a cue "1A"
    assert parse_msc(msc_message("go", "12.5")) == ("go", "12.5")


# ---- live notes ----------------------------------------------------------------------------------


def test_live_notes_follow_the_thesis_free_mode_rules():
    rules = LiveNotes(AL5A, min_gap_s=0.05)
    a = rules.note_on(0.0, 72, 127)
    # eq. 5.14 on what was heard: |72 - 60| / (12 + 1) * 60 degrees; base/head "both" add first,
    # shoulder/elbow "negative" subtract; accelerations from the velocity
    pos = 12 / 13 * 60
    dirs = {j.name: j.directions for j in AL5A.dance_joints}
    for name, v in a.targets.items():
        j = AL5A.joint(name)
        want = j.home - pos if dirs[name] == "negative" else j.home + pos
        assert v == pytest.approx(j.clamp(want), abs=1e-6) or j.min <= v <= j.max
    assert a.acceleration == pytest.approx(30.0)
    assert rules.note_on(0.02, 84, 64) is None  # a chord: folded into the last move
    b = rules.note_on(0.2, 64, 64)
    assert b.acceleration == pytest.approx(64 / 127 * 30)
    both = [n for n, d in dirs.items() if d == "both"]
    assert all(b.targets[n] < AL5A.joint(n).home for n in both)  # the second note subtracts
    for cmd in (a, b):
        assert all(AL5A.joint(n).min <= v <= AL5A.joint(n).max for n, v in cmd.targets.items())


def test_note_on_to_the_wire_within_5_ms_p99(corpus_midi):
    """A chorale's note-ons, played into an in-process port, reach the SSC-32 emulator's wire
    within 5 ms (p99) of arriving; what the emulator decodes is what the rules commanded."""
    notes = [
        m
        for m in mido.MidiFile(str(corpus_midi["bach/bwv66.6"]))
        if m.type == "note_on" and m.velocity > 0
    ][:240]
    emu, drv = _ssc32()
    drv.open()
    port, stop, ready = QueuePort(), threading.Event(), threading.Event()
    log = LiveLog()
    out = {}
    rules = LiveNotes(AL5A, min_gap_s=0.0)
    th = threading.Thread(
        target=lambda: out.setdefault(
            "lat", run_midi(port, drv, log=log, stop=stop, rules=rules, ready=ready)
        )
    )
    th.start()
    assert ready.wait(5)
    for m in notes:
        port.send(m)
        time.sleep(0.004)
    deadline = time.time() + 5
    while len(out.get("lat", [])) < len(notes) and time.time() < deadline:
        time.sleep(0.01)
        if len([r for r in log.records if r.get("kind") == "command"]) == len(notes):
            break
    stop.set()
    th.join(5)
    drv.close(home=False)
    lat = sorted(out["lat"])
    assert len(lat) == len(notes)
    p99 = lat[int(0.99 * (len(lat) - 1))]
    print(
        f"live MIDI: note-on to wire p50 {lat[len(lat) // 2] * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms"
    )
    assert p99 <= 0.005
    commands = [r for r in log.records if r.get("kind") == "command"]
    assert len(commands) == len(notes) and all(r["bytes"] > 0 for r in commands)
    got = _degrees(AL5A, emu)
    for name, v in commands[-1]["targets"].items():
        assert got[name] == pytest.approx(v, abs=0.2)  # the emulator's units, back in degrees
    assert not emu.malformed


def _ramp_frames(robot, ctrl, drv, frames, joints) -> list[dict[str, float]]:
    """Each frame ``drv`` (a controller without speed commands) sent, as the degrees of the
    joints it drives, each step asserted within the speed limit over one ramp period, plus the
    stopping distance a ramp's frames lead the servo by (the plan's ramps, and the gate's
    allowance)."""
    from melomotion.drivers.base import GATE_SLACK
    from melomotion.drivers.emulators import EMULATORS
    from melomotion.motion.commanded import WIRE_SHARE

    caps = drv.capabilities()
    by_key = {
        EMULATORS[ctrl].key_of(j.controllers[ctrl]): j
        for j in robot.joints
        if ctrl in j.controllers
    }
    period = max(caps.frame_period, caps.tx([j.name for j in joints]) / WIRE_SHARE)
    last = dict(robot.home)
    out = []
    for _data, received in frames:
        got = {}
        for key, units in received:
            if key not in by_key:  # an RCB-1 frame carries every channel, driven or not
                continue
            j = by_key[key]
            deg = j.controllers[ctrl].to_degrees(units)
            stop = j.max_speed_dps**2 / (2 * j.max_accel_dps2)
            room = j.max_speed_dps * period * GATE_SLACK + stop + 0.5
            assert abs(deg - last[j.name]) <= room, (j.name, deg, last[j.name])
            last[j.name] = got[j.name] = deg
        out.append(got)
    return out


def _live_notes_on(robot, ctrl):
    """For :func:`run_midi` on controller ``ctrl``: its emulator, an open driver on the
    emulator's wire (:class:`Wire`), how many frames its set-up sent, an in-process port, the
    stop and ready events and a log."""
    from melomotion.drivers.emulators import EMULATORS

    emu = EMULATORS[ctrl](robot)
    drv = get_driver(ctrl)(robot, serial=Wire(emu))
    drv.open()
    skip = len(drv._serial.frames)
    return emu, drv, skip, QueuePort(), threading.Event(), threading.Event(), LiveLog()


@pytest.mark.parametrize("robot_name, ctrl", [("al5a", "asc16"), ("khr1", "rcb1")])
def test_live_notes_reach_a_ramp_controller_as_ramps(robot_name, ctrl, corpus_midi):
    """On the ASC16 and the RCB-1, which take no speed, a note-on's move leaves as a ramp of
    frames (its first within 5 ms p99 of the note, as on the SSC-32), each frame a step within
    the speed limit over one period (plus the stopping distance a ramp's frames lead the servo
    by): before, each note was one frame, cut by the gate to what the limit allows since the
    note before. A note that comes before the ramp has ended takes over from its last frame
    sent; one that comes after gets its pose, and once the port closes the last ramp runs to
    its end."""

    robot = load_robot(robot_name)
    notes = [
        m
        for m in mido.MidiFile(str(corpus_midi["bach/bwv66.6"]))
        if m.type == "note_on" and m.velocity > 0
    ][:48]
    emu, drv, skip, port, stop, ready, log = _live_notes_on(robot, ctrl)
    rules = LiveNotes(robot)
    out = {}
    th = threading.Thread(
        target=lambda: out.setdefault(
            "lat", run_midi(port, drv, log=log, stop=stop, rules=rules, ready=ready)
        )
    )
    th.start()
    assert ready.wait(5)
    for k, m in enumerate(notes):
        port.send(m)
        time.sleep(0.3 if k % 8 == 7 else 0.07)  # a phrase's notes, then a breath
    port.close()
    th.join(10)
    assert not th.is_alive()
    lat = sorted(out["lat"])
    commands = [r for r in log.records if r.get("kind") == "command"]
    assert len(lat) == len(commands) >= 24
    assert lat[int(0.99 * (len(lat) - 1))] <= 0.005
    assert all(r["frames"] > 1 for r in commands)
    frames = drv._serial.frames[skip:]
    assert len(frames) > 3 * len(commands)
    last = dict(robot.home)
    for got in _ramp_frames(robot, ctrl, drv, frames, rules.joints):
        last.update(got)
    assert drv.gate.report.step_limited == 0
    # the last note's pose, reached once the port closed
    for name, v in commands[-1]["targets"].items():
        assert last[name] == pytest.approx(v, abs=0.6)
    drv.close(home=False)
    assert not emu.malformed


class _OneWay(LiveNotes):
    """Each note moves every joint 7 degrees further from home, the way it may move (a line that
    climbs: the thesis's rule on a rising line, without its saturation), within its limits."""

    def note_on(self, t, pitch, velocity):
        self.count += 1
        step = 7.0 * self.count
        return self._command(
            t,
            {j.name: j.clamp(j.home + self._sign.get(j.directions, 1) * step) for j in self.joints},
            None,
            30.0,
        )


@pytest.mark.parametrize("robot_name, ctrl", [("al5a", "asc16"), ("khr1", "rcb1")])
def test_a_live_note_takes_over_the_ramp_in_flight_from_where_the_joints_are_going(
    robot_name, ctrl
):
    """Eight notes 80 ms apart, each 7 degrees further the same way: each note's ramp takes over
    the one before while it is on its way, from where its profile has the joints and how fast
    they go (``move_ramp``'s ``velocity``). Through the servo model of the decoded frames every
    joint is on the last note's pose within 0.16 s of that note (the AL5A's shoulder, the
    slowest: 0.12 s; the KHR-1's joints 0.084 s). Before, each ramp started from rest at the
    last frame sent, the servos fell behind the line a little more at each note, and the
    shoulder got there 0.235 s after the last note (the KHR-1's, 0.099 s). Every frame's step stays within the speed limit over its period
    (:func:`_ramp_frames`); no gate cut."""
    import numpy as np

    from melomotion.motion import follow
    from melomotion.motion.commanded import SetPoint

    robot = load_robot(robot_name)
    emu, drv, skip, port, stop, ready, log = _live_notes_on(robot, ctrl)
    rules = _OneWay(robot)
    th = threading.Thread(
        target=lambda: run_midi(port, drv, log=log, stop=stop, rules=rules, ready=ready)
    )
    th.start()
    assert ready.wait(5)
    notes = []
    for _k in range(8):
        notes.append(time.perf_counter())
        port.send(mido.Message("note_on", note=64, velocity=100))
        time.sleep(0.08)
    port.close()
    th.join(10)
    assert not th.is_alive()
    assert drv.gate.report.step_limited == 0
    commands = [r for r in log.records if r.get("kind") == "command"]
    assert len(commands) == 8 and all(r["frames"] > 1 for r in commands)
    frames = drv._serial.frames[skip:]
    at = [t - notes[0] for t, _n in drv._serial.writes[skip:]]
    got = _ramp_frames(robot, ctrl, drv, frames, rules.joints)
    sps = [SetPoint(t, g, None, None, -1, False, t) for t, g in zip(at, got, strict=True) if g]
    traj = follow(
        Performance(robot, "dance", "expressive", (), {"duration_s": 2.0}), sps, rate=1000.0
    )
    last = commands[-1]["targets"]
    after = []
    for j in rules.joints:
        q = traj.q[:, robot.joint_names.index(j.name)]
        there = np.flatnonzero(np.abs(q - last[j.name]) <= 0.5)
        assert len(there), j.name
        after.append(float(traj.t[there[0]]) - (notes[-1] - notes[0]))
    print(f"{ctrl}: on the last note's pose after it, s: {np.round(after, 3)}")
    assert max(after) <= 0.16, after
    drv.close(home=False)
    assert not emu.malformed


# ---- show control ------------------------------------------------------------------------------


@pytest.fixture
def cue_list(tmp_path):
    for name, v in (("intro", 20.0), ("waltz", -25.0)):
        cues = tuple(Cue(0.5 * k, {"base": v if k % 2 == 0 else v / 2}) for k in range(8))
        Performance(AL5A, "dance", "thesis", cues, {"duration_s": 4.0}).save(
            tmp_path / f"{name}.json"
        )
    (tmp_path / "show.yaml").write_text(
        "cues:\n  - {number: 1, performance: intro.json}\n"
        "  - {number: '2.5', performance: waltz.json, name: the waltz}\n"
    )
    return tmp_path / "show.yaml"


def test_osc_go_starts_the_right_cue_within_20_ms_and_stop_homes(cue_list):
    emus = []

    def make():
        emu, drv = _ssc32()
        emus.append(emu)
        return drv

    log = LiveLog()
    control = ShowControl(CueList.load(cue_list), make, log=log, realtime=False)
    server = serve_osc(control, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    from pythonosc.udp_client import SimpleUDPClient

    client = SimpleUDPClient("127.0.0.1", server.server_address[1])
    try:
        for _ in range(3):
            control.first_write.pop("2.5", None)
            sent = time.perf_counter()
            client.send_message("/melomotion/go", "2.5")
            deadline = time.time() + 2
            while "2.5" not in control.first_write and time.time() < deadline:
                time.sleep(0.001)
            delay = control.first_write["2.5"] - sent
            print(f"OSC GO to the first bytes: {delay * 1e3:.2f} ms")
            assert delay <= 0.020
            time.sleep(0.3)
            emu = _played(emus)
            assert _degrees(AL5A, emu)["base"] == pytest.approx(-25.0, abs=0.5)  # the waltz
            client.send_message("/melomotion/stop", [])
            deadline = time.time() + 5
            while control.running() and time.time() < deadline:
                time.sleep(0.01)
            assert not control.running()
            assert _degrees(AL5A, emu)["base"] == pytest.approx(AL5A.joint("base").home, abs=0.5)
            assert "stopped" in control.results["2.5"]
        # RESUME plays the stopped cue on from where it stopped; a cue that is not listed is said
        client.send_message("/melomotion/resume", "2.5")
        time.sleep(0.3)
        assert control.running() and control.current == "2.5"
        client.send_message("/melomotion/go", "9")
        time.sleep(0.1)
        assert control.current == "2.5"
        client.send_message("/melomotion/home", [])
        time.sleep(0.5)
        assert not control.running()
    finally:
        server.shutdown()
        control.close()
    kinds = [r["kind"] for r in log.records]
    assert kinds[0] == "clock" and "cue" in kinds and "stop" in kinds and "home" in kinds
    assert any(r["kind"] == "error" and "no cue '9'" in r["message"] for r in log.records)


def test_msc_go_on_a_midi_port_fires_its_cue(cue_list):
    emus = []

    def make():
        emu, drv = _ssc32()
        emus.append(emu)
        return drv

    control = ShowControl(CueList.load(cue_list), make, realtime=False)
    port, stop = QueuePort(), threading.Event()
    th = threading.Thread(target=run_msc, args=(control, port), kwargs={"device": 1, "stop": stop})
    th.start()
    port.send(mido.Message("note_on", note=60))  # not MSC: ignored
    port.send(mido.Message("sysex", data=msc_message("go", "1", device=2)))  # not our device
    time.sleep(0.1)
    assert not control.running()
    port.send(mido.Message("sysex", data=msc_message("go", "1", device=1)))
    time.sleep(0.3)
    assert control.current == "1" and control.running()
    assert _degrees(AL5A, _played(emus))["base"] == pytest.approx(20.0, abs=0.5)
    port.send(mido.Message("sysex", data=msc_message("stop", device=0x7F)))
    time.sleep(0.5)
    assert not control.running()
    stop.set()
    th.join(2)
    control.close()


def test_cue_list_errors_name_the_file_and_the_cue(tmp_path, cue_list):
    for text, needle in (
        ("cues: []\n", "expected 'cues:'"),
        ("cues:\n  - {number: 1}\n", "cue 0: needs 'number' and 'performance'"),
        ("cues:\n  - {number: 1a, performance: intro.json}\n", "digits and dots"),
        (
            "cues:\n  - {number: 1, performance: intro.json}\n  - {number: 1, performance: waltz.json}\n",
            "listed twice",
        ),
        ("cues:\n  - {number: 1, performance: missing.json}\n", "missing.json"),
    ):
        bad = cue_list.parent / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(InputError, match=needle):
            CueList.load(bad)
    khr = load_robot("khr1")
    Performance(khr, "dance", "thesis", (Cue(0.0, {"head_pan": 5.0}),)).save(
        cue_list.parent / "k.json"
    )
    (cue_list.parent / "mixed.yaml").write_text(
        "cues:\n  - {number: 1, performance: intro.json}\n  - {number: 2, performance: k.json}\n"
    )
    with pytest.raises(InputError, match="robot 'khr1', the others 'al5a'"):
        CueList.load(cue_list.parent / "mixed.yaml")


# ---- the command -------------------------------------------------------------------------------


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_listen_rehearses_a_midi_file_and_logs_on_one_clock(cli, tmp_path, corpus_midi):
    log = tmp_path / "live.jsonl"
    t0 = time.time()
    code, _out, err = cli(
        "listen",
        "--robot",
        "al5a",
        "--midi-file",
        corpus_midi["bach/bwv66.6"],
        "--seconds",
        "2.5",
        "--log",
        log,
    )
    assert code == 0, err
    assert "the robot is home" in err
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    assert lines[0]["kind"] == "clock" and abs(lines[0]["t0_unix"] - t0) < 2
    notes = [r for r in lines if r["kind"] == "note"]
    cmds = [r for r in lines if r["kind"] == "command"]
    assert len(notes) >= 5 and len(cmds) >= 3
    assert all(0 <= r["t"] <= 3.0 for r in lines[1:])
    assert [r["t"] for r in lines[1:]] == sorted(r["t"] for r in lines[1:])


def test_osc_is_heard_only_from_the_desks_allowed_and_a_flood_cannot_pile_up(cue_list):
    """OSC has no login: a server that allows only another desk ignores this machine's GO (and
    logs the address once), while STOP from an allowed desk always gets through. A flood of
    GOs from an allowed desk is handled a few at a time (each may wait for the running cue to
    home), the rest dropped, never one thread each."""
    from pythonosc.udp_client import SimpleUDPClient

    from melomotion.live import show_control

    log = LiveLog()
    control = ShowControl(CueList.load(cue_list), lambda: _ssc32()[1], log=log, realtime=False)
    server = serve_osc(control, "127.0.0.1", 0, allow=["10.1.2.3"])
    threading.Thread(target=server.serve_forever, daemon=True).start()
    client = SimpleUDPClient("127.0.0.1", server.server_address[1])
    try:
        for _ in range(3):
            client.send_message("/melomotion/go", "1")
        time.sleep(0.3)
        assert not control.running() and control.current is None
        said = [r for r in log.records if r["kind"] == "error"]
        assert [r["message"] for r in said] == ["OSC from 127.0.0.1 ignored: not a desk"]
    finally:
        server.shutdown()
    busy = threading.Event()
    handle, most, now = control.handle, [0], [0]
    lock = threading.Lock()

    def slow_handle(command, cue, received=None):  # a GO that waits for a cue to home
        with lock:
            now[0] += 1
            most[0] = max(most[0], now[0])
        try:
            if command == "go":
                busy.wait(1.0)
            return handle(command, cue)
        finally:
            with lock:
                now[0] -= 1

    control.handle = slow_handle
    server = serve_osc(control, "127.0.0.1", 0)  # this machine's desk: heard
    threading.Thread(target=server.serve_forever, daemon=True).start()
    client = SimpleUDPClient("127.0.0.1", server.server_address[1])
    try:
        threads = threading.active_count()
        for _ in range(200):
            client.send_message("/melomotion/go", "1")
        time.sleep(0.2)
        assert most[0] <= show_control.OSC_IN_FLIGHT + 1
        assert threading.active_count() <= threads + show_control.OSC_IN_FLIGHT + 2
        client.send_message("/melomotion/stop", [])  # taken though every slot is busy
        time.sleep(0.2)
        assert any(r["kind"] == "stop" for r in log.records)
        busy.set()
    finally:
        server.shutdown()
        control.close()


def test_a_desk_taps_the_beat_and_stops_the_listening_over_osc():
    """While the robot listens to audio (no cue list), OSC ``/melomotion/tap`` puts the time it
    arrives in the listener's tap queue, a lighting desk's tap-tempo key; ``/stop`` and
    ``/home`` end the listening (the event Ctrl-C sets); GO has no cue to fire and says so;
    a desk not allowed is not heard. A cue list's server takes a tap as no command."""
    import queue

    from pythonosc.udp_client import SimpleUDPClient

    from melomotion.live.show_control import ListenControl

    def wait_for(cond, timeout=2.0):
        deadline = time.monotonic() + timeout
        while not cond() and time.monotonic() < deadline:
            time.sleep(0.005)
        return cond()

    log, taps, stop = LiveLog(), queue.SimpleQueue(), threading.Event()
    control = ListenControl(taps, stop, log=log)
    for allow, heard in ((["10.1.2.3"], False), (None, True)):
        server = serve_osc(control, "127.0.0.1", 0, allow=allow)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        client = SimpleUDPClient("127.0.0.1", server.server_address[1])
        try:
            sent = []
            for _ in range(3):
                sent.append(time.monotonic())
                client.send_message("/melomotion/tap", [])
                time.sleep(0.1)
            assert wait_for(lambda: taps.qsize() == 3, 1.0 if heard else 0.3) is heard
            if heard:
                got = [taps.get_nowait() for _ in range(3)]
                assert all(0 <= g - s < 0.02 for g, s in zip(got, sent, strict=True)), got
                client.send_message("/melomotion/go", "1")
                assert wait_for(lambda: any(r["kind"] == "error" for r in log.records))
                assert not stop.is_set()
                client.send_message("/melomotion/stop", [])
                assert wait_for(stop.is_set)
                assert log.records[-1] == {
                    "t": log.records[-1]["t"],
                    "kind": "stop",
                    "message": "listening stopped: the robot goes home",
                }
            else:
                assert taps.empty() and not stop.is_set()
        finally:
            server.shutdown()
    said = [r["message"] for r in log.records if r["kind"] == "error"]
    assert said == ["OSC from 127.0.0.1 ignored: not a desk", "GO 1: no cue list (listen --cues)"]
    assert ShowControl.handle(None, "tap", None) == "unknown command 'tap'"


def test_a_pad_or_a_foot_switch_taps_the_beat_over_midi():
    """``listen --tap-midi``: a note-on (a pad) and a pedal's press (its value crossing 64
    upward) are taps, stamped with their arrival on the monotonic clock; a note-on of velocity
    0, a pedal held or let go, and other messages are not. The port's end ends it."""
    import queue

    from melomotion.live.midi import run_taps

    port, taps = QueuePort(), queue.SimpleQueue()
    worker = threading.Thread(target=run_taps, args=(port, taps), daemon=True)
    worker.start()
    sent = []
    for msg, tap in (
        (mido.Message("note_on", note=36, velocity=100), True),
        (mido.Message("note_off", note=36), False),
        (mido.Message("note_on", note=36, velocity=0), False),
        (mido.Message("control_change", control=64, value=127), True),
        (mido.Message("control_change", control=64, value=127), False),  # still held
        (mido.Message("control_change", control=64, value=0), False),  # let go
        (mido.Message("control_change", control=64, value=100), True),
        (mido.Message("clock"), False),
    ):
        before = time.monotonic()
        port.send(msg)
        if tap:
            sent.append(before)
        time.sleep(0.02)
    port.close()
    worker.join(timeout=2)
    assert not worker.is_alive()
    got = []
    while not taps.empty():
        got.append(taps.get_nowait())
    lags = [g - s for g, s in zip(got, sent, strict=True)]  # the two clocks read a moment apart
    assert len(got) == 3 and all(-0.001 <= lag < 0.015 for lag in lags), lags


def test_listen_bad_arguments_are_one_line_errors(cli, tmp_path, cue_list):
    for args, needle in (
        (("--robot", "al5a"), "give one of --input-file FILE, --device NAME, --midi-in"),
        (("--robot", "al5a", "--input-file", tmp_path / "none.wav"), "none.wav"),
        (("--robot", "al5a", "--input-file", tmp_path / "x.wav", "--pace", "-1"), "--pace"),
        (("--robot", "al5a", "--cues", cue_list), "--cues needs --osc"),
        (("--robot", "al5a", "--cues", cue_list, "--osc", "nowhere"), "--osc takes HOST:PORT"),
        (
            ("--robot", "al5a", "--cues", cue_list, "--osc", "0.0.0.0:9000"),
            "--osc 0.0.0.0 is open to the network and OSC has no login: give --osc-allow",
        ),
        (
            ("--robot", "al5a", "--cues", cue_list, "--osc", "0.0.0.0:9", "--osc-allow", "desk"),
            "--osc-allow takes IP addresses, got 'desk'",
        ),
        (("--robot", "al5a", "--midi-in", "x", "--osc-allow", "10.0.0.2"), "give --osc HOST:PORT"),
        (("--robot", "khr1", "--cues", cue_list, "--osc", "127.0.0.1:9"), "not 'khr1'"),
        (("--robot", "al5a", "--midi-file", tmp_path / "none.mid"), "none.mid"),
        (("--robot", "al5a", "--midi-in", "x", "--seconds", "0"), "--seconds"),
        (("--robot", "al5a", "--midi-in", "x", "--driver", "ssc32"), "needs --port"),
        (("--robot", "al5a", "--osc", "127.0.0.1:9", "--midi-in", "x"), "give --cues FILE too"),
        (
            ("--robot", "al5a", "--osc", "127.0.0.1:9", "--midi-file", tmp_path / "x.mid"),
            "--osc hears a desk: give --cues FILE",
        ),
        (("--robot", "al5a", "--msc-in", "x", "--midi-in", "y"), "--msc-in fires cues"),
        (
            ("--robot", "al5a", "--input-file", tmp_path / "x.wav", "--midi-in", "x"),
            "give one source to listen to, not --input-file and --midi-in",
        ),
        (("--robot", "al5a", "--midi-in", "x", "--channel", "2"), "--channel picks an audio"),
        (("--robot", "al5a", "--device", "0", "--channel", "0"), "counted from 1, not 0"),
        (("--robot", "al5a", "--midi-in", "x", "--tempo", "116"), "--tempo is the tempo to listen"),
        (("--robot", "al5a", "--device", "0", "--tempo", "300"), "55 to 215 bpm"),
        (("--robot", "al5a", "--device", "0", "--tempo", "nan"), "--tempo nan"),
        (("--robot", "al5a", "--midi-in", "x", "--tap"), "--tap taps the beat of music heard"),
        (("--robot", "al5a", "--device", "0", "--tap", "--count-in", "1"), "2 to 8 (0: none)"),
        (("--robot", "al5a", "--device", "0", "--count-in", "4"), "give --tap, --tap-midi or"),
        (("--robot", "al5a", "--midi-in", "x", "--count-in", "4"), "--count-in counts in music"),
        (("--robot", "al5a", "--device", "0", "--idle", "snore"), "none or breathing, not 'snore'"),
        (("--robot", "al5a", "--midi-in", "x", "--idle", "breathing"), "--idle is what the robot"),
        (("--robot", "al5a", "--midi-in", "x", "--tap-midi", "y"), "--tap-midi taps the beat"),
        (
            (
                "--robot",
                "al5a",
                "--input-file",
                tmp_path / "x.wav",
                "--tap-midi",
                "y",
                "--pace",
                "0",
            ),
            "--tap needs the music at real-time pace",
        ),
        (
            ("--robot", "al5a", "--input-file", tmp_path / "x.wav", "--tap", "--pace", "0"),
            "--tap needs the music at real-time pace",
        ),
    ):
        code, _out, err = cli("listen", *args)
        assert code == 2, (args, err)
        assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_listen_to_a_channel_the_recording_lacks_is_a_one_line_error(cli, tmp_path):
    import numpy as np
    import soundfile as sf

    wav = tmp_path / "stereo.wav"
    sf.write(str(wav), np.zeros((22050, 2), np.float32), 22050)
    log = tmp_path / "log.jsonl"
    code, _out, err = cli(
        "listen", "--robot", "al5a", "--input-file", wav, "--channel", "3", "--log", log
    )
    assert code == 2 and "stereo.wav: has channels 1..2, not 3" in err, err
    assert len(err.strip().splitlines()) == 1 and not log.exists()  # nothing written


# ---- listening to audio ------------------------------------------------------------------------


def _fluidsynth(mid, wav, font=None):
    """``mid`` rendered to ``wav`` at 22,050 Hz with FluidSynth and ``font``, by default the
    small General MIDI font the test command installs (the full one where it is absent)."""
    import os
    import shutil
    import subprocess

    assert shutil.which("fluidsynth"), "the test command installs fluidsynth"
    font = font or next(
        f
        for f in ("/usr/share/sounds/sf2/TimGM6mb.sf2", "/usr/share/sounds/sf2/FluidR3_GM.sf2")
        if os.path.exists(f)
    )
    assert os.path.exists(font), f"the test command installs {font}"
    subprocess.run(
        ["fluidsynth", "-ni", "-q", "-r", "22050", "-F", str(wav), font, str(mid)],
        check=True,
        timeout=300,
    )
    return wav


def _rag(out, font=None):
    """The first 60 s of Maple Leaf Rag (music21's corpus) rendered with FluidSynth and ``font``
    (:func:`_fluidsynth`), and its beat grid (counted from the pickup's missing downbeat)."""
    import warnings

    import soundfile as sf
    from music21 import corpus

    from melomotion.music import read_song

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = corpus.parse("joplin/maple_leaf_rag")
        pad = float(s.parts[0].getElementsByClass("Measure")[0].paddingLeft)
        s.write("midi", fp=str(out / "rag.mid"))
    _fluidsynth(out / "rag.mid", out / "rag.wav", font)
    ref = read_song(out / "rag.mid")
    tpb = ref.ticks_per_beat
    shift = int(round((-pad * tpb) % tpb))
    beats = [
        ref.tempo_map.tick_to_seconds(shift + b * tpb)
        for b in range(int((ref.end_tick - shift) / tpb) + 1)
    ]
    y, sr = sf.read(str(out / "rag.wav"), dtype="float32", always_2d=True)
    sf.write(str(out / "rag60.wav"), y[: 60 * sr], sr)
    return out / "rag60.wav", [b for b in beats if b <= 60]


@pytest.fixture(scope="module")
def rag_render(tmp_path_factory):
    """:func:`_rag` with the test command's small font."""
    return _rag(tmp_path_factory.mktemp("rag"))


def _beat_probabilities(peaks, seconds, fps=100):
    """Beat probabilities over ``seconds``: a peak of ``height`` (3 frames) at each ``(time,
    height)`` of ``peaks``, 0.02 between."""
    import numpy as np

    act = np.full(int(seconds * fps), 0.02)
    for t, height in peaks:
        i = int(round(t * fps))
        act[max(0, i - 1) : i + 2] = np.maximum(act[max(0, i - 1) : i + 2], height)
    return act


def _click_beats(spans, fps=100):
    """:func:`_beat_probabilities` with a peak of ``height`` every ``period`` s over each
    ``(start, end, period, height)`` of ``spans``."""
    import numpy as np

    peaks = [(t, h) for start, end, period, h in spans for t in np.arange(start, end, period)]
    return _beat_probabilities(peaks, max(e for _s, e, _p, _h in spans), fps)


def test_a_tempo_change_hands_the_beat_to_the_supple_tracker():
    """Beat probabilities that peak every 0.5 s for 30 s, then every 0.4545 s (10 % faster):
    while the tempo holds, the stiff tempo model predicts the observations better and weighs
    more; within two beats of the change the supple one leads (less than it would alone: the
    stiff one, mixed with it, follows too), and from the fourth beat on every next beat
    predicted half a beat ahead is within 20 ms of the peak."""
    import numpy as np

    from melomotion.live.listen import TwoTempoBeats

    fps = 100
    peaks = [*np.arange(0, 30, 0.5), *(30 + np.arange(1, 34) * (0.5 / 1.1))]
    act = _beat_probabilities([(t, 0.9) for t in peaks], 46, fps)
    beats = TwoTempoBeats(fps)
    weights, ahead = [], []
    for a in act:
        j, _ivl, _mass = beats.update(a)
        weights.append(beats.weight)
        ahead.append(j)
    assert max(weights[10 * fps : 30 * fps]) < 0.5  # steady: the stiff model's
    assert weights[31 * fps] > 0.6  # two beats after the change: the supple model's
    after = [t for t in peaks if t > 30 + 4 * 0.4545]
    for prev, nxt in zip(after, after[1:], strict=False):
        k = int(round((prev + nxt) / 2 * fps))  # half a beat before the peak
        predicted = (k + ahead[k]) / fps
        assert abs(predicted - nxt) <= 0.02, (prev, predicted, nxt)


def test_a_held_beat_resists_a_rival_pulse_but_follows_a_new_tempo():
    """A beat every 0.5 s for 20 s; then for 12 s the beat goes on more softly and a stronger
    pulse sounds every 0.375 s (a rag's syncopations, three sixteenths apart). While the beat is
    held (heard and danced to), the tracker keeps the beat's tempo; not held, it takes the
    rival's. A real change of tempo by a third (the old beat gone) is followed within 2 s even
    while held."""
    from melomotion.live.listen import TwoTempoBeats

    fps = 100
    rival = _click_beats([(0, 20, 0.5, 0.9), (20, 32, 0.5, 0.5), (20, 32, 0.375, 0.7)])

    def intervals(act, hold):
        beats = TwoTempoBeats(fps)
        return [beats.update(a, hold=hold)[1] / fps for a in act]

    held, free = intervals(rival, True), intervals(rival, False)
    for t in (19, 25, 28, 31):
        assert abs(held[t * fps] - 0.5) < 0.02, (t, held[t * fps])
    assert abs(free[28 * fps] - 0.375) < 0.02, free[28 * fps]
    jump = intervals(_click_beats([(0, 20, 0.5, 0.9), (20, 30, 0.375, 0.9)]), True)
    assert all(abs(v - 0.375) < 0.02 for v in jump[22 * fps : 30 * fps])


def _dotted(seconds, gain, fps=100, long=0.7, short=0.75, penalty=0.0):
    """A dotted rhythm's beat probabilities (long notes on the beats every 0.5 s at ``long``,
    the short note a sixteenth, 0.125 s, before each at ``short``: the network's activation
    peaks on the short notes as much or more) through :class:`TwoTempoBeats`, each long note
    accented by ``gain`` (none if 0) as :meth:`LiveDance._accent` does, and the short note
    before it made ``penalty`` times less likely a beat (none if 0): the predicted beat half
    a beat before each long note from 10 s on, against that note's time."""
    import numpy as np

    from melomotion.live.listen import ACCENT_WIN_S, LONG_NOTE_S, TwoTempoBeats

    longs = np.arange(0.5, seconds, 0.5)
    peaks = [*[(t, long) for t in longs], *[(t - 0.125, short) for t in longs]]
    act = _beat_probabilities(peaks, seconds, fps)
    late = {int(round((t + LONG_NOTE_S) * fps)) for t in longs}
    beats = TwoTempoBeats(fps)
    ahead = []
    for i, a in enumerate(act):
        ahead.append(beats.update(a)[0])
        if gain and i in late:
            beats.accent(int(round(LONG_NOTE_S * fps)), gain, round(ACCENT_WIN_S * fps))
        if penalty and i in late:
            ago = int(round((LONG_NOTE_S + 0.125) * fps))
            beats.accent(ago, 1.0 / penalty, round(ACCENT_WIN_S * fps))
    out = []
    for t in longs[longs > 10]:
        k = int(round((t - 0.25) * fps))
        out.append((k + ahead[k]) / fps - t)
    return np.asarray(out)


def test_a_dotted_rhythm_is_danced_on_its_long_notes():
    """Where a dotted rhythm's short notes peak as high as its long ones, the tracker alone
    takes the short notes (a sixteenth early); the long notes' durational accent puts every
    predicted beat on the long notes."""
    import numpy as np

    from melomotion.live.listen import ACCENT_GAIN

    plain, accented = _dotted(20, 0), _dotted(20, ACCENT_GAIN)
    assert np.all(np.abs(plain + 0.125) <= 0.02), plain  # the short notes
    assert np.all(np.abs(accented) <= 0.02), accented


def test_regular_long_notes_outweigh_louder_short_ones():
    """Where the short notes peak well above the long ones (0.8 against 0.62, as in fresh
    hornpipes' renders), a lone long note's accent is not enough; long notes that recur on the
    beat, weighed by ``ACCENT_GAIN_REGULAR``, put the predicted beats on them."""
    import numpy as np

    from melomotion.live.listen import ACCENT_GAIN, ACCENT_GAIN_REGULAR

    lone = _dotted(20, ACCENT_GAIN, long=0.62, short=0.8)
    regular = _dotted(20, ACCENT_GAIN_REGULAR, long=0.62, short=0.8)
    assert np.all(np.abs(lone + 0.125) <= 0.02), lone  # the short notes
    assert np.all(np.abs(regular) <= 0.02), regular


def test_a_run_of_regular_long_notes_outweighs_much_louder_short_ones():
    """Where the short notes peak far above the long ones (0.8 against 0.5: in some hornpipes'
    renders the network hears the short notes as the beat, 0.9 against 0.3), a regular long
    note's weight is not enough to take the beat off them; a run of regular long notes,
    weighed by ``ACCENT_GAIN_STREAK``, puts every predicted beat from 10 s on on the long
    notes."""
    import numpy as np

    from melomotion.live.listen import ACCENT_GAIN_REGULAR, ACCENT_GAIN_STREAK

    regular = _dotted(20, ACCENT_GAIN_REGULAR, long=0.5, short=0.8)
    run = _dotted(20, ACCENT_GAIN_STREAK, long=0.5, short=0.8)
    assert np.all(np.abs(regular + 0.125) <= 0.02), regular  # the short notes
    assert np.all(np.abs(run) <= 0.02), run


def test_the_short_note_before_a_runs_long_note_is_no_beat():
    """Where the network hears the short notes as the beat (0.9 against 0.4 at the long
    notes, as in the Dick Sands and Locker's Hornpipes' renders: 0.9 against 0.3-0.5), a run
    of regular long notes alone leaves every predicted beat on the short notes; with the short
    note before each long one ``SHORT_PENALTY`` times less likely a beat, on the long notes."""
    import numpy as np

    from melomotion.live.listen import ACCENT_GAIN_STREAK, SHORT_PENALTY

    run = _dotted(20, ACCENT_GAIN_STREAK, long=0.4, short=0.9)
    both = _dotted(20, ACCENT_GAIN_STREAK, long=0.4, short=0.9, penalty=SHORT_PENALTY)
    assert np.all(np.abs(run + 0.125) <= 0.02), run  # the short notes
    assert np.all(np.abs(both) <= 0.02), both


def test_a_pulses_tempo_weighs_only_the_states_at_its_interval():
    """:meth:`OnlineBeats.accent` with an interval: of the states that had a beat at the
    note's onset, only those whose beat interval is within the tolerance of it are weighed."""
    import numpy as np

    from melomotion.live.listen import OnlineBeats

    beats = OnlineBeats(100)
    ago, win = 30, 3
    at = (beats.phase - ago + win) % beats.ivl <= 2 * win
    near = np.abs(beats.ivl / 45.0 - 1.0) <= 0.04
    before = beats.alpha.copy()
    beats.accent(ago, 300.0, win, 45.0, 0.04)
    ratio = beats.alpha / before
    assert np.allclose(ratio[at & near], 300.0 * ratio[~at].max())
    assert np.allclose(ratio[at & ~near], ratio[~at].max())  # a beat there, another tempo
    assert set(np.unique(beats.ivl[at & near])) == {44, 45, 46}


def test_a_tempo_given_keeps_the_tracker_at_its_level():
    """:meth:`OnlineBeats.give`: a beat probability peaking every two eighths of a jig at 116
    (174 bpm) takes the tracker to 174 bpm; with the dotted quarter's 116 given, the tempi
    further than ``TEMPO_GIVEN_BAND`` from it lose their posterior frame by frame, and the
    tracker settles at 116, every third peak a beat (:attr:`LiveDance.tempo`, ``--tempo``)."""
    import numpy as np

    from melomotion.live.listen import TEMPO_GIVEN_BAND, OnlineBeats

    def heard(given=None):
        beats = OnlineBeats(100)
        if given:
            beats.give(6000.0 / given)
        period = 6000.0 / 174
        for t in range(1500):  # 15 s
            beats.filter(0.9 if t % period < 1 else 0.05)
        far = np.abs(np.log(beats.ivl * 116 / 6000.0)) > np.log(TEMPO_GIVEN_BAND)
        return 6000.0 / float(beats.alpha @ beats.ivl), float(beats.alpha[far].sum())

    bpm, far = heard()
    assert abs(bpm - 174) < 2 and far > 0.99
    bpm, far = heard(116)
    assert abs(bpm - 116) < 2 and far < 1e-6


@pytest.mark.parametrize("given", [None, 120.0])
def test_taps_give_the_tempo_and_the_phase_tapped(given):
    """:meth:`LiveDance.tap` (``listen --tap``): a series' first tap says nothing; from the
    second, the tempo tapped is the tempo given and most of the posterior is at it, with a
    beat at the last tap, in both models; a slip of the finger (a double tap) does not move
    it; a tap over ``TAP_SERIES_GAP_S`` later starts a new series, and one at a tempo the
    tracker cannot follow sets nothing. A silence ends the song: the tempo given at the start
    (``given``, ``listen --tempo``) is back. Taps each 30 ms early and late in turn: the line
    through them is within 2.5 % of the tempo and 20 ms of the beat (their median interval is
    11 % off, the last tap 30 ms). From a series' fifth tap on, a tap weighs the posterior by
    up to ``TAP_GAIN`` at its time instead of moving it there (an operator tapping along)."""
    import numpy as np

    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen.LiveDance(AL5A, drv, log=log, tempo=given)
    sr = listen.bm.SR
    noise = np.random.default_rng(1).normal(0.0, 0.05, 3 * sr).astype(np.float32)
    dance.feed(noise, 3.0)  # 3 s of music heard
    assert not dance.resting
    assert dance.tap(1.0) is False and dance.tempo == given
    assert dance.tap(1.6) is True and dance.tempo == pytest.approx(100.0)
    tfps = listen.bm.FPS * listen.UPSAMPLE

    def at_tap(t, interval=0.6):  # the posterior at that tempo with a beat at t, each model
        ago = int(round(((len(dance.acts) - 1) / listen.bm.FPS - t) * tfps))
        win = int(round(listen.TAP_WIN_S * tfps))
        out = []
        for m in dance.beats.models:
            at = m._at_interval(interval * tfps, listen.PULSE_TEMPO_TOL) & m._beat_then(ago, win)
            out.append(float(m.alpha[at].sum()))
        return out

    assert min(at_tap(1.6)) >= listen.TAP_SHARE
    assert all(m.far_given is not None for m in dance.beats.models)
    dance.tap(2.2)
    dance.tap(2.25)  # a double tap: intervals 0.6, 0.6, 0.05; its second is dropped
    assert dance.tempo == pytest.approx(100.0) and min(at_tap(2.2)) >= listen.TAP_SHARE
    assert dance.tap(2.25 + listen.TAP_SERIES_GAP_S + 0.1) is False  # a new series
    assert dance.taps == [2.25 + listen.TAP_SERIES_GAP_S + 0.1]
    assert dance.tap(dance.taps[0] + 0.1) is False  # 600 bpm: nothing set
    assert dance.tempo == pytest.approx(100.0)
    taps = [r for r in log.records if r["kind"] == "tap"]
    assert [r.get("bpm") for r in taps] == [None, 100.0, 100.0, 100.0, None, None]
    dance.feed(np.zeros(2 * sr, np.float32), 5.0)  # a silence: the song has ended
    assert dance.resting and dance.tempo == given
    assert all((m.far_given is None) == (given is None) for m in dance.beats.models)
    dance.feed(np.concatenate([noise, noise]), 11.0)  # the next song: heard to 11 s
    jitter = [7.03, 7.57, 8.23, 8.77]  # beats at 7.0 + 0.6 k, 30 ms late, early, late, early
    assert np.median(np.diff(jitter)) == pytest.approx(0.54)
    for t in jitter:
        dance.tap(t)
    assert dance.tempo == pytest.approx(100.0, rel=0.025)
    beat = log.records[-1]["beat"]
    assert abs(beat - 8.8) <= 0.02 and min(at_tap(beat, 60.0 / dance.tempo)) >= listen.TAP_SHARE
    near = [at_tap(9.4, 60.0 / dance.tempo)[k] for k in range(2)]
    assert dance.tap(9.4) is True  # the fifth: weighs the posterior, moves nothing
    after = at_tap(9.4, 60.0 / dance.tempo)
    assert all(near[k] + 0.05 < after[k] < listen.TAP_SHARE for k in range(2)), (near, after)


def test_taps_in_a_silence_count_the_next_song_in():
    """A band's count-in: taps in the silence after a song (as the robot goes to rest) are kept
    for the next song, not dropped with the last song's tempo, and the tracker keeps their phase
    through the silence, ready for the first beat."""
    import numpy as np

    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv, log=LiveLog())
    sr, tfps = listen.bm.SR, listen.bm.FPS * listen.UPSAMPLE
    dance.feed(np.random.default_rng(1).normal(0.0, 0.05, 3 * sr).astype(np.float32), 3.0)
    taps, t = [3.2, 3.8, 4.4], 3.0  # at 100 bpm; the robot rests at 4.5 s, after the count
    while t < 5.0:  # silence, a tenth of a second at a time, the taps given as heard
        t = round(t + 0.1, 1)
        dance.feed(np.zeros(sr // 10, np.float32), t)
        while taps and taps[0] <= (len(dance.acts) - 1) / listen.bm.FPS:
            dance.tap(taps.pop(0))
    assert dance.resting and dance.tempo == pytest.approx(100.0)
    ago = int(round(((len(dance.acts) - 1) / listen.bm.FPS - 4.4) * tfps))
    win = int(round(listen.TAP_WIN_S * tfps))
    for m in dance.beats.models:
        at = m._at_interval(0.6 * tfps, listen.PULSE_TEMPO_TOL) & m._beat_then(ago, win)
        assert m.alpha[at].sum() >= 0.5  # the beat tapped, 0.6 s of silence later


def _counted_rag(rag_render, count_in, late_s=0.0, seconds=9.0, music=True):
    """The rag's first ``seconds`` from its first downbeat (its pickup left out, so the music
    comes in on the beat after the count) after a silence in which an operator counts four in at
    its tempo, each tap 20 ms off (seeded), heard by a listener told ``count_in``; the fourth tap
    reaches it ``late_s`` late (a desk's tap over a slow network). ``music``: the rag, or
    silence throughout. ``(dance, log, landings from the emulator's bytes, the downbeat s,
    the beat interval s, the emulator)``."""
    import numpy as np

    _benchmarks()
    from live_timing import emulated, landings

    from melomotion.live import listen

    wav, beats = rag_render
    y, sr = listen.read_clip(wav)
    y = y[int(round(beats[0] * sr)) :]  # from its first downbeat: the pickup left out
    ivl = beats[1] - beats[0]
    pad = 4 * ivl + 0.6
    clip = np.zeros(int((pad + seconds) * sr), np.float32)
    if music:
        clip[int(pad * sr) :] = y[: len(clip) - int(pad * sr)]
    downbeat = pad
    rng = np.random.default_rng(3)
    taps = [downbeat - k * ivl + rng.normal(0.0, 0.02) for k in (4, 3, 2, 1)]
    emu, wire, drv = emulated(AL5A, 115200)
    log = LiveLog()
    dance = listen.LiveDance(AL5A, drv, log=log, count_in=count_in)
    t = 0.0
    while t < len(clip) / sr - 0.01:  # a hundredth of a second at a time, each tap as heard
        a, t = int(round(t * sr)), round(t + 0.01, 2)
        dance.feed(clip[a : int(round(t * sr))], t)
        while taps and taps[0] + (late_s if len(taps) == 1 else 0.0) <= dance.heard_s:
            dance.tap(taps.pop(0))
    # landed by the servo model: the decoded bytes, acceleration included
    return dance, log, landings(dance, AL5A, wire, drv), downbeat, ivl, emu


def test_a_count_in_lands_the_first_move_as_the_music_comes_in(rag_render):
    """A band leader counts four in, tapped in the silence before the music (``listen --tap
    --count-in 4``): the robot's move for the beat after the count leaves by its lead and lands
    (decoded from the emulator's bytes through the servo model) on the music's first beat
    where the count says, within the taps' error, and it dances on from there. Told no count-in, the same taps set the tempo
    and the phase, but the robot makes its first move only once the music is heard, and misses
    the downbeat."""
    dance, log, land, downbeat, ivl, emu = _counted_rag(rag_render, 4)
    said = [r for r in log.records if r["kind"] == "count_in"]
    # the operator's count, each tap 20 ms off, says where the music comes in; the robot
    # lands where it says
    assert len(said) == 1 and said[0]["downbeat"] == pytest.approx(downbeat, abs=0.05)
    assert land[0] == pytest.approx(said[0]["downbeat"], abs=0.005)
    assert dance.sent[0].send < downbeat - 0.05  # it left before any music was heard
    after = [t for t in land if t > downbeat + 0.5 * ivl]
    assert len(after) >= 8 and after[0] < downbeat + 1.5 * ivl  # and danced on from the next
    assert not emu.malformed
    untold, log, land, _db, _ivl, _emu = _counted_rag(rag_render, 0)
    heard = next(r["t"] for r in log.records if r["kind"] == "listening")  # the downbeat
    assert untold.sent[0].send >= heard and min(abs(t - downbeat) for t in land) > 0.05
    assert not any(r["kind"] == "count_in" for r in log.records)


def test_a_count_in_the_music_does_not_follow_sends_the_robot_home(rag_render):
    """Counted in and no music comes: the downbeat's move is made (within the joints' limits)
    and, a beat after it with still nothing heard, the robot goes home slowly. A count-in tap
    that reaches the listener too late for the move to land on the downbeat makes no move at
    all, and says so: never a move late."""
    dance, log, land, downbeat, ivl, emu = _counted_rag(rag_render, 4, music=False, seconds=4)
    counted = next(r["downbeat"] for r in log.records if r["kind"] == "count_in")
    assert len(land) == 1 and land[0] == pytest.approx(counted, abs=0.005)
    moved = dance.sent[0].targets
    assert all(j.min <= moved[j.name] <= j.max for j in AL5A.joints if j.name in moved)
    assert any(abs(v - AL5A.home[n]) > 10 for n, v in moved.items())  # a move one sees
    rest = [r for r in log.records if r["kind"] == "rest"]
    assert rest and 0.9 * ivl <= rest[-1]["t"] - counted <= 1.1 * ivl + 0.05  # a beat on
    assert _degrees(AL5A, emu) == pytest.approx(AL5A.home, abs=0.2)  # home again
    late = ivl - 0.05  # the fourth tap heard 50 ms before the downbeat: a move needs longer
    dance, log, land, downbeat, ivl, emu = _counted_rag(rag_render, 4, late, 4, music=False)
    said = [r for r in log.records if r["kind"] == "count_in"]
    assert [r.get("message") for r in said] == [None, "too late to land on it"]
    assert land == [] and not emu.received  # no move on the downbeat, none late


def test_at_rest_the_robot_breathes_until_the_music_comes_back(rag_render):
    """``listen --idle breathing``: in a silence, once the slow way home has landed, the head
    and the base breathe around home (the offline modes' idle breathing: a 0.25 Hz swell and
    noise, 3 % of each joint's range) five times a second, each command within the joints'
    limits and speed limits, the other joints still; when the music comes in the breathing
    stops, and the robot dances. Still (the default), nothing moves in the silence."""
    import numpy as np

    from melomotion.live import listen

    wav, _beats = rag_render
    y, sr = listen.read_clip(wav)
    clip = np.concatenate([y[: 6 * sr], np.zeros(8 * sr, np.float32), y[6 * sr : 12 * sr]])
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen.LiveDance(AL5A, drv, log=log, idle="breathing")
    t = 0.0
    while t < len(clip) / sr - 0.1:
        a, t = int(t * sr), round(t + 0.1, 1)
        dance.feed(clip[a : int(t * sr)], t)
    kinds = [(r["kind"], r["t"]) for r in log.records if "t" in r]
    rest = next(t for k, t in kinds if k == "rest")
    back = next(t for k, t in kinds if k == "listening" and t > rest)
    breaths = [r for r in log.records if r["kind"] == "breath"]
    during = [r for r in breaths if rest < r["t"] < back]
    assert 6 + 1.5 < rest < 6 + 2.5 and 14.0 <= back < 14.2
    assert len(during) >= 5 * (back - rest - 3) and all(r["t"] < back for r in breaths)
    gaps = np.diff([r["t"] for r in during])
    assert np.median(gaps) == pytest.approx(listen.BREATH_PERIOD_S, abs=0.02)
    moved = {n for r in during for n in r["targets"]}
    assert moved == {"base", "head"}  # the AL5A's base and head groups
    for name in moved:
        j = AL5A.joint(name)
        seen = [r["targets"][name] for r in during]
        amp = 0.03 * (j.max - j.min)
        assert all(j.min < v < j.max for v in seen)
        assert max(seen) - min(seen) > 0.3 * amp  # one sees it breathe ...
        assert all(abs(v - j.home) <= 1.5 * amp for v in seen)  # ... and no more
    # the bytes say the same: each breath's targets, in order, among those the emulator decoded
    by_ch = {j.controllers["ssc32"].channel: j for j in AL5A.joints if "ssc32" in j.controllers}
    wire = [
        (by_ch[ch].name, by_ch[ch].controllers["ssc32"].to_degrees(u)) for ch, u in emu.received
    ]
    at = 0
    for r in during:
        for name, v in r["targets"].items():
            at = next(
                k for k in range(at, len(wire)) if wire[k][0] == name and abs(wire[k][1] - v) < 0.2
            )
    assert any(r["kind"] == "command" and r["t"] > back for r in log.records)  # it dances again
    still = listen.LiveDance(AL5A, _ssc32()[1], log=LiveLog())
    assert still.idle == "none"
    with pytest.raises(InputError, match="--idle is none or breathing, not 'snore'"):
        listen.LiveDance(AL5A, drv, idle="snore")


def test_an_operator_tapping_along_keeps_a_beat_the_music_does_not_mark():
    """Noise has no beat: the robot sways, the beat "not clear". An operator taps along (every
    beat, 100 bpm, from 10 s): from the second tap the beat is found and danced, and not lost
    while the taps keep coming; once they stop, over ``TAP_SERIES_GAP_S`` after the last, the
    music is judged again and the beat lost. (On some noise the tracker, left to itself, later
    finds the network's rare peaks regular enough to call a beat: seed 1's salience climbs to
    5 by 26 s; this seed's stays under ``UNCLEAR_BELOW``.)"""
    import numpy as np

    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen.LiveDance(AL5A, drv, log=log)
    sr = listen.bm.SR
    noise = np.random.default_rng(2).normal(0.0, 0.05, 20 * sr).astype(np.float32)
    taps = [10.0 + 0.6 * k for k in range(8)]
    t, lost = 0.0, {}
    while t < 20.0:  # a tenth of a second at a time, each tap given as heard
        a, t = int(t * sr), round(t + 0.1, 1)
        dance.feed(noise[a : int(t * sr)], t)
        while taps and taps[0] <= (len(dance.acts) - 1) / listen.bm.FPS:
            dance.tap(taps.pop(0))
        lost[t] = dance.lost
    said = [(r["kind"], r["t"]) for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
    assert lost[10.0] and said[0][0] == "beat_lost" and said[0][1] < 10.0
    assert said[1] == ("beat_found", pytest.approx(10.6))  # the second tap
    last_tap = 10.0 + 0.6 * 7
    assert not any(lost[x] for x in lost if 10.7 <= x <= last_tap + listen.TAP_SERIES_GAP_S)
    assert said[2][0] == "beat_lost" and said[2][1] > last_tap + listen.TAP_SERIES_GAP_S
    moves = [r for r in log.records if r["kind"] == "command" and 11.0 <= r["t"] <= last_tap]
    assert len(moves) >= 4  # danced on the beats tapped


def _listened(y, log=None, seconds: float | None = None, auto_gain: bool = False):
    """A :class:`melomotion.live.listen.LiveDance` on the AL5A (an SSC-32's emulator) fed ``y``
    (mono, at the listener's rate) a tenth of a second at a time, as a sound card gives it, for
    ``seconds`` (default: all but the last tenth): ``(dance, log, emulator)``."""
    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    log = LiveLog() if log is None else log
    dance = listen.LiveDance(AL5A, drv, log=log, auto_gain=auto_gain)
    sr = listen.bm.SR
    end = len(y) / sr - 0.1 if seconds is None else seconds
    t = 0.0
    while t < end:
        a, t = int(t * sr), round(t + 0.1, 1)
        dance.feed(y[a : int(t * sr)], t)
    return dance, log, emu


@pytest.mark.parametrize("seed", [1, 4])
def test_a_hiss_is_never_danced_to(seed):
    """A fan's or a mixer's hiss (white noise, half a minute at -26 dBFS, no silence for the robot
    to rest in): the network's activation peaks on it at random (its mean 0.25-0.35) and the
    tracker, following those peaks, once called the beat clear after 17-23 s and danced. A beat
    lost as unclear is found again only where the onsets mark the predicted beats too (their
    flux over its mean at least ``ONSETS_CLEAR``; about 1.15 on noise, 1.5-8 on the renders the
    robot dances): on the hiss the robot stays swaying, its beat lost."""
    import numpy as np

    from melomotion.live import listen

    sr = listen.bm.SR
    hiss = np.random.default_rng(seed).normal(0.0, 0.05, 30 * sr).astype(np.float32)
    dance, log, _emu = _listened(hiss, seconds=30.0)
    said = [r["kind"] for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
    assert said == ["beat_lost"] and dance.lost and not dance.resting
    assert dance.onset_salience < listen.ONSETS_CLEAR
    moves = [r for r in log.records if r["kind"] == "command" and r["t"] > 6.0]
    assert not moves  # only sways since the beat was lost


def _applause(seconds: float, people: int, seed: int, sr: int):
    """A crowd applauding, out of time with one another: each person claps at a rate of their
    own (about 4 a second, SD 0.6, unsynchronised applause as Neda et al. measured it, "The
    sound of many hands clapping", Nature 403, 2000), each interval 5 % off; each clap a burst
    of noise rung through a resonance of 0.9-2.5 kHz (the cupped hands), decaying in about
    6 ms, its loudness varying by 0.4 in log; -20 dBFS in all."""
    import numpy as np
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    y = np.zeros(int((seconds + 0.1) * sr))
    n = int(0.03 * sr)
    decay = np.exp(-np.arange(n) / (0.006 * sr))
    for _ in range(people):
        rate = max(2.0, rng.normal(4.2, 0.6))
        t = rng.uniform(0.0, 1.0 / rate)
        while t < seconds:
            w, q = 2 * np.pi * rng.uniform(900.0, 2500.0) / sr, rng.uniform(0.95, 0.99)
            clap = lfilter([1.0], [1.0, -2 * q * np.cos(w), q * q], rng.normal(0, 1, n)) * decay
            a = int(t * sr)
            y[a : a + n] += clap / np.abs(clap).max() * rng.lognormal(0.0, 0.4)
            t += rng.normal(1.0 / rate, 0.05 / rate)
    y = y[: int(seconds * sr)]
    return (0.1 * y / np.sqrt(np.mean(y**2))).astype(np.float32)


@pytest.mark.parametrize("people,seed,why", [(15, 4, "pulse"), (40, 2, "salience")])
def test_a_crowds_applause_is_not_danced_to(people, seed, why):
    """Applause (:func:`_applause`) has onsets everywhere, so the network peaks near any beat
    the tracker predicts and the onsets mark it too: the beat was called clear and the robot
    danced 55-150 moves a minute to it. The flux's autocorrelation at the tracked beat
    (:meth:`LiveDance._periodicity`) is near 0 on it (0.1; 0.5-0.8 on the renders danced): under
    ``PULSE_LOST`` the beat is lost, and it is not found again unless it reaches ``PULSE_FOUND``
    at each of the last ``PULSE_BEATS`` beats. (A few people clapping, each steadily, still
    can be: eight people, one seed of six, in the module docstring.)"""
    from melomotion.live import listen
    from melomotion.studio.drive import PanelLog

    clapping = _applause(30.0, people, seed, listen.bm.SR)
    panel_log = PanelLog(AL5A.home, keep=True)  # the studio's Listen panel's, which says why
    dance, log, _emu = _listened(clapping, panel_log, seconds=30.0)
    said = [r for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
    assert [r["kind"] for r in said] == ["beat_lost"] and said[0]["t"] < 12.0
    assert dance.lost and not dance.resting and dance.pulse < listen.PULSE_FOUND
    assert not [r for r in log.records if r["kind"] == "command" and r["t"] > 12.0]
    assert why in said[0]  # lost by the pulse, or by the network's salience first
    panel = log.summary()["said"][-1]  # and the studio's panel says which
    assert panel["kind"] == "beat_lost" and panel.get("pulse") == said[0].get("pulse")


@pytest.mark.slow  # a render
def test_the_applause_after_a_song_is_not_danced_to_for_long(rag_render):
    """A song that ends in applause, as in a theatre (35 s of the rag, then 20 s of fifteen
    people clapping, as loud as the song's last 5 s): the beat is lost in the applause and the
    robot makes no move on a beat after its first 5 s. No pitched music is heard a second into
    it, and the pulse over the 3 s with none is low by then (module docstring): lost 4.1 s
    in. The 6 s pulse alone took 5-11 s to hear mostly applause (9.5 s here), and without the
    pulse the robot danced on through all of it."""
    import numpy as np
    import soundfile as sf
    from scipy.signal import resample_poly

    from melomotion.live import listen

    y, sr0 = sf.read(str(rag_render[0]), dtype="float32", always_2d=True)
    sr = listen.bm.SR
    song = resample_poly(y.mean(1)[: 35 * sr0], sr, sr0).astype(np.float32)
    clapping = _applause(20.0, 15, 1, sr)
    clapping *= np.sqrt(np.mean(song[-5 * sr :] ** 2)) / np.sqrt(np.mean(clapping**2))
    end = len(song) / sr
    dance, log, _emu = _listened(np.concatenate([song, clapping]))
    moves = [r["beat"] for r in log.records if r["kind"] == "command"]
    said = [r for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
    assert sum(b < end for b in moves) > 50  # the song danced
    # (in 100 ms blocks the rag's beat is lost for its 6th to 9th second, then found: the
    # tracker's start, not the applause)
    in_applause = [r["kind"] for r in said if r["t"] > end]
    assert in_applause == ["beat_lost"] and said[-1]["t"] < end + 5.0, (said, end)
    assert max(moves) < end + 5.0 and dance.lost and not dance.resting, (max(moves), end)


@pytest.mark.slow  # a render
def test_a_drummer_alone_is_danced_to(tmp_path):
    """Drums alone (a rock groove at 100 bpm, kick, snare and eighth hi-hats from General MIDI's
    kit through FluidSynth, 36 s): no pitched music is heard (the lasting spectral peaks' share
    of the power, :meth:`BeatStream._tonality`, under ``TONAL_BELOW`` from 4 s on), as in
    applause, but the pulse over those 3 s stays far above ``PULSE_SHORT_LOST``: the beat is
    never lost and the robot lands on it. A rule that took a sound with no pitch for applause
    would have stopped at a drum solo."""
    import mido
    import numpy as np
    import soundfile as sf

    from melomotion.live import listen

    beat = 0.6
    mf = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(100))])
    mf.tracks.append(track)
    hits = []  # (tick, GM drum key, velocity)
    for q in range(60):  # 15 bars of four
        t = q * 480
        hits += [(t, 36 if q % 2 == 0 else 38, 110), (t, 42, 80), (t + 240, 42, 60)]
    events = sorted(
        [(t, 1, mido.Message("note_on", channel=9, note=n, velocity=v)) for t, n, v in hits]
        + [(t + 40, 0, mido.Message("note_off", channel=9, note=n)) for t, n, _v in hits],
        key=lambda e: (e[0], e[1]),
    )
    now = 0
    for t, _order, msg in events:
        track.append(msg.copy(time=t - now))
        now = t
    mf.save(tmp_path / "groove.mid")
    _fluidsynth(tmp_path / "groove.mid", tmp_path / "groove.wav")
    y, sr = sf.read(str(tmp_path / "groove.wav"), dtype="float32", always_2d=True)
    assert sr == listen.bm.SR
    dance, log, emu = _listened(y.mean(1)[: int(36 * sr)])
    tonal = np.asarray(list(dance.stream.tonal), float)
    medians = [np.median(tonal[f - listen.TONAL_FRAMES : f]) for f in range(200, len(tonal))]
    assert max(medians) < listen.TONAL_BELOW  # no pitch heard: the short pulse is judged
    assert not dance.lost_events and not dance.lost
    assert len(dance.short_pulses) == listen.PULSE_SHORT_BEATS
    assert min(dance.short_pulses) > 2 * listen.PULSE_SHORT_LOST
    ref = np.arange(0.0, 36.0, beat)
    land = np.asarray([c.land for c in dance.sent if 8.0 <= c.land <= 35.0])
    asyn = np.abs([t - ref[np.argmin(np.abs(ref - t))] for t in land])
    assert len(land) >= 0.9 * (27.0 / beat) and np.mean(asyn) <= 0.030, (len(land), asyn.mean())
    assert not emu.malformed


@pytest.mark.slow  # renders
def test_the_robot_holds_still_when_the_music_stops(tmp_path, rag_render):
    """When a song is over, the robot holds still: after a chorale's last chord (Bach's BWV
    66.6, melomotion's renderer) had died away it made two more moves on the beats it predicted,
    until the rest's 1.5 s sent it home; now the beats two beats past the last onset in silence
    are logged ``hushed`` with no move, one move at most lands in the silence, and it rests. A
    band's stop on a beat (a general pause of 0.8 s in the rag) is not taken for the end: the
    move for the beat it comes back on is made, on time."""
    import warnings

    import numpy as np
    import soundfile as sf
    from music21 import corpus

    from melomotion.live import LiveLog
    from melomotion.live.listen import SILENCE_DB, listen_file
    from melomotion.music.synth import song_audio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        corpus.parse("bach/bwv66.6").write("midi", fp=str(tmp_path / "bwv66.mid"))
    y, sr, _how = song_audio(tmp_path / "bwv66.mid")
    y = np.asarray(y, np.float32).reshape(len(y), -1).mean(1)
    sf.write(str(tmp_path / "bwv66.wav"), y, sr)
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen_file(tmp_path / "bwv66.wav", drv, log=log, pace=0)
    # where the sound is gone: from the last 20 ms over -50 dBFS on
    hop = sr // 50
    level = [
        20 * np.log10(np.sqrt(np.mean(y[a : a + hop] ** 2)) + 1e-12) for a in range(0, len(y), hop)
    ]
    gone = (max(i for i, v in enumerate(level) if v >= SILENCE_DB) + 1) / 50
    moves = [c.land for c in dance.sent]
    assert len(moves) > 20 and sum(m > gone + 0.05 for m in moves) <= 1, (gone, moves[-4:])
    hushed = [r for r in log.records if r["kind"] == "beat" and r.get("hushed")]
    assert hushed and min(r["t"] for r in hushed) > gone - 0.5
    assert dance.resting and [r["kind"] for r in log.records][-1] != "command"
    assert not emu.malformed

    # a general pause in the rag: 0.8 s of silence from 20 s
    y, sr = sf.read(str(rag_render[0]), dtype="float32", always_2d=True)
    y = y.mean(1)[: 30 * sr]
    y[20 * sr : int(20.8 * sr)] = 0.0
    sf.write(str(tmp_path / "pause.wav"), y, sr)
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen_file(tmp_path / "pause.wav", drv, log=log, pace=0)
    back = min(b for b in rag_render[1] if b >= 20.8)  # the beat the band comes back on
    land = np.asarray([c.land for c in dance.sent])
    assert np.min(np.abs(land - back)) < 0.03, (back, land[(land > 19.5) & (land < 22)])
    assert not [r for r in log.records if r["kind"] == "beat" and r.get("hushed")]
    assert np.sum((land > 20.8) & (land < 23.0)) >= 4  # and the dance goes on
    assert not dance.resting and not emu.malformed


def test_a_spoken_introduction_is_not_danced_to(tmp_path):
    """An MC between the numbers (half a minute of speech, spoken by espeak-ng in two voices):
    syllables come four or five a second but keep no pulse, and the robot, listening, says the
    beat is lost within 8 s and makes no move on a beat after it; it does not find the beat in
    the speech."""
    import subprocess

    import numpy as np
    import soundfile as sf

    from melomotion.live import listen

    text = (
        "Good evening, ladies and gentlemen, and welcome to tonight's performance. Our next "
        "number was written in the spring of eighteen ninety nine, in a small town on the "
        "Missouri river, by a young pianist who would become known as the king of ragtime. "
        "Tonight our robot will dance it for you, with a little help from the band. The fire "
        "exits are to your left and to your right, and the bar will open at the interval."
    )
    sr = listen.bm.SR
    for voice in ("en", "en+f2"):
        wav = tmp_path / f"{voice}.wav"
        subprocess.run(["espeak-ng", "-v", voice, "-s", "160", "-w", str(wav), text], check=True)
        y, rate = sf.read(str(wav), dtype="float32")
        assert rate == sr and len(y) > 20 * sr
        y *= 0.1 / np.sqrt(np.mean(y**2))
        dance, log, _emu = _listened(y)
        said = [r for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
        assert [r["kind"] for r in said] == ["beat_lost"] and said[0]["t"] < 8.0, voice
        assert not [r for r in log.records if r["kind"] == "command" and r["t"] > said[0]["t"]]


def _landed(clip, block_s: float = 0.1):
    """``clip`` (mono, at the listener's rate) heard by a listener on the AL5A (an SSC-32 at its
    default 9,600 baud) in blocks of ``block_s``, as a sound card gives them: ``(dance, log,
    landings decoded from the emulator's bytes through the servo model)``."""
    _benchmarks()
    from live_timing import emulated, landings

    from melomotion.live import listen

    _emu, wire, drv = emulated(AL5A)
    log = LiveLog()
    dance = listen.LiveDance(AL5A, drv, log=log)
    sr, n = listen.bm.SR, int(round(block_s * listen.bm.SR))
    for a in range(0, len(clip) - n + 1, n):
        dance.feed(clip[a : a + n], (a + n) / sr)
    # landed by the servo model: the decoded bytes, acceleration included
    return dance, log, landings(dance, AL5A, wire, drv)


def test_the_band_after_the_mc_is_danced_to_in_a_sound_cards_blocks(tmp_path, rag_render):
    """An MC speaks (espeak-ng), then the band plays the rag, heard in 100 ms blocks as a sound
    card may give them. The beat lost in the speech is found in the rag, and from 10 s into it
    the robot lands on its beats (the emulator's bytes through the servo model) within 30 / 60
    ms, on most of them. Each move is decided at the last frame heard before it must leave: a
    block's frames are heard together, and the next block comes 100 ms later, so a move that
    must leave before then is decided at the block's last frame and sent at its time. Decided
    only where it had to leave within a frame, the robot passed over every beat whose move had
    to leave in the 80 ms after a block: here, after the speech, 11 moves in 30 s of the rag."""
    import subprocess

    import numpy as np
    import soundfile as sf

    from melomotion.live import listen

    sr = listen.bm.SR
    wav = tmp_path / "mc.wav"
    text = (
        "Good evening, ladies and gentlemen, and welcome to tonight's performance. Our next "
        "number was written in the spring of eighteen ninety nine, in a small town on the "
        "Missouri river, by a young pianist who would become known as the king of ragtime."
    )
    subprocess.run(["espeak-ng", "-v", "en", "-s", "160", "-w", str(wav), text], check=True)
    speech, rate = sf.read(str(wav), dtype="float32")
    assert rate == sr
    speech *= 0.1 / np.sqrt(np.mean(speech**2))
    y, _ = listen.read_clip(rag_render[0])
    lead_in = np.concatenate([speech, np.zeros(int(0.5 * sr), np.float32)])
    start = len(lead_in) / sr
    dance, log, land = _landed(np.concatenate([lead_in, y[: 30 * sr]]))
    said = [(r["kind"], r["t"]) for r in log.records if r["kind"] in ("beat_lost", "beat_found")]
    assert said[0][0] == "beat_lost" and said[0][1] < start  # in the speech
    assert said[-1][0] == "beat_found" and said[-1][1] < start + 10.0  # in the rag
    beats = np.asarray(
        [b + start for b in rag_render[1] if start + 10.0 <= b + start <= start + 29]
    )
    heard = np.asarray([t for t in land if start + 10.0 <= t <= start + 29.5])
    assert len(heard) >= 0.8 * len(beats), (len(heard), len(beats))
    err = np.abs(heard[:, None] - beats[None, :]).min(1)
    hit = np.mean([np.min(np.abs(heard - b)) <= 0.07 for b in beats])
    assert np.mean(err) <= 0.03 and np.percentile(err, 95) <= 0.06 and hit >= 0.8, (
        np.mean(err),
        np.percentile(err, 95),
        hit,
    )


def test_a_silence_says_nothing_of_the_tempo(monkeypatch):
    """At rest the tracker observes every state alike: a silence says nothing of the beat. With
    the network's near-zero activation observed instead, as until December 2026, 4 s of silence
    (before the first song, or between two) left all but 1e-7 of the posterior on tempi under
    80 bpm, the ones with the fewest beats to miss, and the music that came after was danced at
    half its tempo or lost for seconds. And when the robot goes to rest after a song, the
    posterior starts again as at the start (the next song starts free), unless a count-in has
    begun."""
    import numpy as np

    from melomotion.live import listen

    def slow(m):  # the posterior's share on tempi under 80 bpm
        return float(m.alpha[60.0 * m.fps / m.ivl < 80].sum())

    bare = listen.OnlineBeats(fps=listen.bm.FPS * listen.UPSAMPLE)
    start = slow(bare)
    for _ in range(4 * bare.fps):
        bare.filter(0.0)  # the network's activation in a silence
    assert start < 0.6 and slow(bare) > 0.999
    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv, log=LiveLog())
    sr = listen.bm.SR
    for k in range(40):  # 4 s of silence, a tenth of a second at a time
        dance.feed(np.zeros(sr // 10, np.float32), (k + 1) / 10)
    assert dance.resting and all(abs(slow(m) - start) < 0.01 for m in dance.beats.models)
    # a song, then a silence: at rest the posterior starts again
    clicks = np.zeros(6 * sr, np.float32)
    for b in np.arange(0.0, 6.0, 0.5):  # 120 bpm
        clicks[int(b * sr) : int(b * sr) + 200] = 0.5
    restarted = []
    orig = listen.TwoTempoBeats.restart

    def restart(self):
        orig(self)
        restarted.append([slow(m) for m in self.models])

    monkeypatch.setattr(listen.TwoTempoBeats, "restart", restart)
    t = 4.0
    for piece in (clicks, np.zeros(3 * sr, np.float32)):
        for a in range(0, len(piece), sr // 10):
            t = round(t + 0.1, 1)
            dance.feed(piece[a : a + sr // 10], t)
    rest = [r["t"] for r in dance.log.records if r["kind"] == "rest"]
    assert len(restarted) == 1 and rest and rest[-1] > 10.0
    assert all(abs(s - start) < 1e-9 for s in restarted[0])


def test_recent_is_indexed_as_the_whole_sequence_would_be():
    """:class:`melomotion.live.listen.Recent` against a list holding everything: the same
    length, items, slices (from the start, from the end, past either) and bisection, over
    the items kept; fewer than twice ``keep`` items held however long it grows; equal to a
    list only while nothing has been dropped, and cleared to a new sequence."""
    import random

    from melomotion.live.listen import Recent, _bisect_left

    rng = random.Random(5)
    whole, recent = [], Recent(50)
    for n in range(1, 1200):
        x = n + rng.random()  # ascending, for the bisection
        whole.append(x)
        recent.append(x) if n % 3 else recent.extend([x])
        assert len(recent) == len(whole) and len(recent.items) < 2 * recent.keep
        assert recent[-1] == whole[-1]
        if n >= 50:
            assert recent[len(whole) - 50] == whole[-50] == recent[-50]
        for a, b in ((-50, None), (len(whole) - 20, len(whole) - 3), (-10, -2), (n - 7, n + 9)):
            assert recent[a:b] == whole[a:b]
        probe = whole[-1] - rng.uniform(0, 40)
        assert _bisect_left(recent, probe) == _bisect_left(whole, probe)
    assert recent.start > 0 and recent[0 : len(whole)] == whole[recent.start :]
    with pytest.raises(IndexError):
        recent[recent.start - 1]
    recent[-1] = 0.0
    assert recent[len(recent) - 1] == 0.0
    assert recent != whole[recent.start :]  # not the whole sequence: items were dropped
    recent.clear()
    assert len(recent) == 0 and recent == [] and recent.start == 0
    recent.extend([1.0, 2.0])
    assert recent == [1.0, 2.0] and recent[0] == 1.0


@pytest.mark.slow  # a render
def test_listening_keeps_only_the_last_minutes_and_moves_the_same(rag_render, monkeypatch):
    """Listening all day holds two minutes of each frame's figures and the last onsets, not
    the day's (:class:`melomotion.live.listen.Recent`). Nothing reads further back: with 20 s
    kept instead of 120, three times through the rag (as a 180 s song) the robot sends the
    same bytes at the same times and says the same, and what it holds stays bounded."""
    import numpy as np
    import soundfile as sf
    from scipy.signal import resample_poly

    from melomotion.live import listen

    y, sr0 = sf.read(str(rag_render[0]), dtype="float32", always_2d=True)
    sr = listen.bm.SR
    y = np.tile(resample_poly(y.mean(1), sr, sr0).astype(np.float32), 3)

    def heard():
        dance, log, emu = _listened(y)
        return dance, [r for r in log.records if r["kind"] != "clock"], emu.received

    whole, said, wire = heard()
    monkeypatch.setattr(listen, "RECALL_FRAMES", 20 * listen.bm.FPS)
    monkeypatch.setattr(listen, "RECALL_EVENTS", 80)  # the furthest back read: 64 beats
    short, said_short, wire_short = heard()
    assert len(said) > 500 and said_short == said and wire_short == wire
    assert len(short.acts) == len(whole.acts) > 170 * listen.bm.FPS
    for seq in (short.acts, short.stream.flux, short.stream.rms, short.onsets, short.melody):
        assert seq.start > 0 and len(seq.items) < 2 * seq.keep
    assert len(whole.acts.items) < 2 * 120 * listen.bm.FPS


def test_a_move_whose_lead_grew_past_its_beat_is_shortened_not_dropped():
    """:meth:`LiveDance._shortened`: the targets moved towards the pose so that the lead (the
    servos' trapezoids, acceleration included) fits the time left, each joint between where it
    is and its target (so within its limits), as long as ``SHORTEN_MIN`` of the way is left;
    with less, none (the beat is passed over). A move's time is not in proportion to its
    distance, so the share of the way kept is not the share of the time."""
    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv)
    targets = {j.name: j.clamp(j.home + 25.0) for j in dance.joints}
    fixed = dance.tx + dance.latency
    full = dance._lead(targets) - fixed
    assert full > 0.05

    def part(share):
        return {n: dance.pose[n] + share * (v - dance.pose[n]) for n, v in targets.items()}

    least = dance._lead(part(listen.SHORTEN_MIN)) - fixed
    assert listen.SHORTEN_MIN * full + 0.01 < least < full  # a share of the way, not of time
    for left in (0.97 * full, 0.85 * full, least + 0.002):
        short, kept = dance._shortened(targets, fixed + left)
        assert listen.SHORTEN_MIN <= kept < 1.0
        # the longest share that fits: its lead is the time left, a little more would not fit
        assert dance._lead(short) - fixed == pytest.approx(left, abs=1e-4)
        assert dance._lead(part(kept + 0.01)) - fixed > left
        for n, v in short.items():
            home, to = dance.pose[n], targets[n]
            assert v == pytest.approx(home + kept * (to - home))
            assert min(home, to) - 1e-9 <= v <= max(home, to) + 1e-9
    assert dance._shortened(targets, fixed + least - 0.002) is None
    assert dance._shortened(targets, dance.tx) is None
    assert dance._shortened(dict(dance.pose), 1.0) is None  # no travel: nothing to shorten


def test_a_held_note_of_one_line_says_nothing_of_the_beat():
    """:meth:`LiveDance._observation`: while one line is heard and its last onset was more
    than ``HELD_BEATS`` beats ago, a frame observes ``1 / OBS_LAMBDA``, which weighs every
    state alike, whatever the network says; not within the beat, not at an onset, not once the
    note has fallen 20 dB under its attack (a rest), and not where the onsets have few pitches
    (voices interleave: the network hears the others)."""
    import numpy as np

    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv)
    dance.bpm = 120.0  # a beat is 25 frames
    times = [0.25 * k for k in range(16)]  # sixteen onsets, the last at frame 188
    dance.onsets = [(t, 1.0) for t in times]
    dance._melody_t = list(times)  # each with a pitch: one line
    dance.last_onset = int(round(times[-1] * bm.FPS))
    dance.stream.flux = [0.0] * 400
    dance.stream.bass = [0.0] * 400
    dance.stream.rms = [0.2] * 400
    beat = 60.0 * bm.FPS / dance.bpm
    within, after = dance.last_onset + int(beat), dance.last_onset + int(beat) + 2
    assert dance._observation(within, 0.9) == pytest.approx(0.9 * (1 - listen.BASS_SHARE))
    assert dance._observation(after, 0.9) == 1.0 / bm.OBS_LAMBDA
    assert dance._observation(after, 0.01) == 1.0 / bm.OBS_LAMBDA
    dance.stream.rms[after] = 0.2 * 10 ** (-19 / 20)  # fading, but still sounding
    assert dance._observation(after, 0.9) == 1.0 / bm.OBS_LAMBDA
    dance.stream.rms[after] = 0.2 * 10 ** (-21 / 20)  # 21 dB under its attack: a rest, heard
    assert dance._observation(after, 0.9) == pytest.approx(0.9 * (1 - listen.BASS_SHARE))
    dance.stream.rms[after] = 0.2
    dance.stream.flux[after] = 5.0  # a new note's onset at that frame: heard as ever
    assert dance._is_onset(after)
    assert dance._observation(after, 0.9) == pytest.approx(0.9 * (1 - listen.BASS_SHARE))
    dance.stream.flux[after] = 0.0
    dance._melody_t = times[:6]  # six of the sixteen with a pitch: not one line
    assert dance._observation(after, 0.9) == pytest.approx(0.9 * (1 - listen.BASS_SHARE))
    beats = listen.OnlineBeats(100)
    before = beats.alpha.copy()
    beats.filter(1.0 / bm.OBS_LAMBDA)
    shifted = np.empty_like(before)  # what the transitions alone make of the posterior
    shifted[1:] = before[:-1]
    shifted[beats.off] = before[beats.last] @ beats.trans
    assert np.allclose(beats.alpha, shifted / shifted.sum())


def test_a_tempo_heard_weighs_its_states_as_far_as_the_onsets_fall_on_their_beats():
    """:meth:`OnlineBeats.tempo`: whatever their phase, the states at the interval (to within
    the tolerance) weighed by the gain; with onsets, by one plus the gain less one times the
    square of the share of those onsets on one of a state's beats (within ``win``): all three
    on its beats, the whole gain; one of two, a quarter of it; none, nothing; other tempi never."""
    import numpy as np

    from melomotion.live.listen import OnlineBeats

    def ratio(agos=(), win=3, gain=3000.0):
        beats = OnlineBeats(100)
        before = beats.alpha.copy()
        beats.tempo(50.0, 0.04, gain, agos, win)
        r = beats.alpha / before
        return beats, r / r[np.abs(beats.ivl / 50.0 - 1.0) > 0.04].max()

    beats, r = ratio()
    near = np.abs(beats.ivl / 50.0 - 1.0) <= 0.04
    assert np.allclose(r[near], 3000.0) and np.allclose(r[~near], 1.0)
    ivl, phase = beats.ivl, beats.phase
    _, r = ratio(agos=[0, 50, 100])  # a beat now, one and two beats ago
    on_beat = near & (ivl == 50) & ((phase <= 3) | (phase >= 47))
    assert np.allclose(r[on_beat], 3000.0) and np.allclose(r[~near], 1.0)
    between = near & (ivl == 50) & (np.abs(phase - 25) <= 10)
    assert np.allclose(r[between], 1.0)
    _, r = ratio(agos=[0, 25])  # a beat now and one half a beat ago
    half = near & (ivl == 50) & ((phase <= 3) | (np.abs(phase - 25) <= 3) | (phase >= 47))
    assert np.allclose(r[half], 1.0 + 2999.0 / 4)
    assert np.allclose(r[near & (ivl == 50) & ~half & (np.abs(phase - 12) <= 5)], 1.0)


def test_the_tempo_model_that_lags_takes_up_the_leaders_posterior():
    """Interacting multiple models: each frame, each tempo model starts from its posterior
    mixed with the other's by ``MODEL_SWITCH`` weighed by how far the other leads. Where the
    supple model leads (weight 0.99) the stiff one takes up about a tenth of its posterior in
    one frame; where neither leads (0.5), only ``MODEL_SWITCH`` of it; the leader hardly
    changes."""
    import numpy as np

    from melomotion.live import listen

    def after_one_frame(weight):
        beats = listen.TwoTempoBeats(100)
        supple, stiff = beats.models
        fast = supple.ivl == supple.intervals[10]  # two tempi, every phase
        slow = supple.ivl == supple.intervals[-10]
        supple.alpha = np.where(fast, 1.0, 0.0) / fast.sum()
        stiff.alpha = np.where(slow, 1.0, 0.0) / slow.sum()
        beats.weight = weight
        beats.update(1.0 / listen.bm.OBS_LAMBDA)  # the same likelihood at every phase
        return stiff.alpha[fast].sum(), supple.alpha[slow].sum()

    pi, w = listen.MODEL_SWITCH, 0.99
    taken, given = after_one_frame(w)
    share = pi * w / (pi * w + (1 - pi) * (1 - w))
    assert abs(taken - share) < 0.01 and 0.08 < taken < 0.1, taken
    assert given < 2 * pi * (1 - w), given
    taken, _ = after_one_frame(0.5)
    assert abs(taken - pi) < 2e-4, taken


def _told_dance(tempi=None):
    """A :class:`LiveDance` whose tracker only records what it is told: ``(frames_ago, gain,
    interval, tol)`` for each :meth:`TwoTempoBeats.accent`, and into ``tempi`` (a list, if
    given) ``(interval, tol, gain, agos, win)`` for each :meth:`TwoTempoBeats.tempo`."""
    from melomotion.live import listen

    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv)
    told = []

    def accent(_self, ago, gain, _win, interval=0.0, tol=0.0):
        told.append((ago, gain, interval, tol))

    def tempo(_self, interval, tol, gain, agos=(), win=0):
        if tempi is None:
            raise AssertionError("a tempo was told")
        tempi.append((interval, tol, gain, list(agos), win))

    dance.beats = type("Told", (), {"accent": accent, "tempo": tempo})()
    return dance, told


def test_long_notes_are_regular_on_the_beat_or_in_a_pulse():
    """A long note weighs ``ACCENT_GAIN_REGULAR`` a beat, two or four (at the tempo heard) after
    an earlier one, or as far after the last as that was after the one before: a pulse of long
    notes that the tracker's tempo has not caught up with, whose tempo is told too (by
    ``PULSE_GAIN``, at the pulse's interval); a second regular one in a row and those after it
    ``ACCENT_GAIN_STREAK``; any other ``ACCENT_GAIN``."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    dance, told = _told_dance()
    late = int(round(listen.LONG_NOTE_S * bm.FPS))
    tfps = bm.FPS * listen.UPSAMPLE

    def long_notes(*times, bpm=120.0):
        told.clear()
        dance.bpm = bpm
        for t in times:
            dance.last_onset = int(round(t * bm.FPS))
            dance._accent(dance.last_onset + late - 1)  # not yet known to be long
            dance._accent(dance.last_onset + late)
        kind = {
            listen.ACCENT_GAIN: "lone",
            listen.ACCENT_GAIN_REGULAR: "regular",
            listen.ACCENT_GAIN_STREAK: "run",
        }
        pulses = [(g, round(ivl / tfps, 3), tol) for _ago, g, ivl, tol in told if ivl]
        assert all(
            g == listen.PULSE_GAIN and tol == listen.PULSE_TEMPO_TOL for g, _i, tol in pulses
        )
        return [kind[g] for _ago, g, ivl, _tol in told if not ivl], [i for _g, i, _t in pulses]

    # a beat, a beat, two beats: regular, then a run; the tracker's tempo, none told
    assert long_notes(1.0, 1.5, 2.0, 3.0) == (["lone", "regular", "run", "run"], [])
    # the tempo quickens by a fifth while the tracker still hears 120 bpm: the first long
    # note at the new tempo is a lone one (the run ends), the next ones a pulse, told at its
    # own beat interval
    assert long_notes(3.4, 3.8, 4.2) == (["lone", "regular", "run"], [0.4, 0.4])
    # off the beat and the pulse; a run anew
    assert long_notes(4.54, 5.04) == (["lone", "regular"], [])
    dance.long_notes.clear()
    # two gaps 40 ms apart (each onset is known to a frame, 20 ms) still make a pulse
    assert long_notes(6.0, 6.4, 6.84) == (["lone", "lone", "regular"], [0.42])
    dance.long_notes.clear()
    # four beats apart (a phrase's long note two 2/4 bars on): regular, then a run; three
    # beats or six (slower than any beat, so no pulse either) are not
    assert long_notes(10.0, 12.0, 14.0) == (["lone", "regular", "run"], [])
    dance.long_notes.clear()
    assert long_notes(20.0, 21.5, 23.0) == (["lone"] * 3, [])
    dance.long_notes.clear()
    assert long_notes(30.0, 33.0, 36.0) == (["lone"] * 3, [])


def test_in_a_run_the_short_note_before_a_long_one_is_made_less_likely_a_beat():
    """From a run's first long note (the second regular one in a row), the onset just before
    each long note, if it came at most ``SHORT_BEFORE`` of a beat before it (a dotted
    rhythm's short note), is made ``SHORT_PENALTY`` times less likely a beat, at its own
    onset; not before a run, and not an even rhythm's note half a beat before."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    dance, told = _told_dance()
    late = int(round(listen.LONG_NOTE_S * bm.FPS))
    dance.bpm = 120.0

    def notes(before, *times):
        """Long notes at ``times``, each ``before`` s after the note before it: the times (s)
        made less likely a beat, and the long notes' gains."""
        told.clear()
        for t in times:
            for on in (t - before, t):
                dance.last_onset = int(round(on * bm.FPS))
                dance.onsets.append((dance.last_onset / bm.FPS, 1.0))
            dance._accent(dance.last_onset + late)
        f = dance.last_onset + late
        less = [
            round(f / bm.FPS - ago / (bm.FPS * listen.UPSAMPLE), 2) for ago, g, *_ in told if g < 1
        ]
        assert all(g == 1.0 / listen.SHORT_PENALTY for _ago, g, *_ in told if g < 1)
        return less, [g for _ago, g, *_ in told if g >= 1]

    less, gains = notes(0.125, 1.0, 1.5)  # lone, regular: no run yet
    assert less == [] and gains == [listen.ACCENT_GAIN, listen.ACCENT_GAIN_REGULAR]
    for t, short in ((2.0, 1.88), (2.5, 2.38)):  # a run: its short notes, each once
        assert notes(0.125, t) == ([short], [listen.ACCENT_GAIN_STREAK])
    # an even rhythm: the note before each long one half a beat before it
    assert notes(0.25, 3.0)[0] == [] and notes(0.25, 3.5)[0] == []
    assert dance.streak >= listen.ACCENT_STREAK  # a run all the same


def test_a_melodys_note_longer_than_the_one_before_is_a_long_note_sooner():
    """Where most of the last onsets had a pitch (one line heard), a note ``LONG_RATIO`` times
    longer than the one before it is accented as a long note, though it is shorter than
    ``LONG_NOTE_S``: a 2/4 hornpipe's dotted pairs in sixteenths (0.18 s and 0.06 s) have their
    long notes accented, not their short ones; a run of sixteenths (0.1 s) has its eighths
    (0.22 s: the faster tempo after a 10 % change) accented. Without pitches (dense
    polyphony, where the intervals between onsets interleave the voices) neither is."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    dance, told = _told_dance()
    dance.bpm = 120.0

    def accented(iois, voiced):
        """The onsets (their indices) the tracker is told are long notes, ``iois`` frames
        apart."""
        told.clear()
        for seq in (dance.onsets, dance.melody, dance._melody_t, dance.long_notes):
            seq.clear()
        dance.streak, f, out = 0, 50, []
        for k, ioi in enumerate(iois):
            dance.last_onset = f
            dance.onsets.append((f / bm.FPS, 1.0))
            if voiced:
                dance.melody.append((f / bm.FPS, 69.0))
                dance._melody_t.append(f / bm.FPS)
            n = len(told)
            for g in range(f + 1, f + ioi):  # the frames heard before the next onset
                dance._accent(g)
            if any(gain >= 1 for _ago, gain, *_ in told[n:]):
                out.append(k)
            f += ioi
        return out

    recent = listen.VOICED_RECENT
    dotted = [9, 3] * 16
    assert accented(dotted, True) == [k for k in range(recent - 1, len(dotted)) if k % 2 == 0]
    assert accented(dotted, False) == []
    eighths = [5] * recent + [5, 5, 5, 11] * 4
    assert accented(eighths, True) == [k for k, ioi in enumerate(eighths) if ioi == 11]
    assert accented(eighths, False) == []
    assert 11 < round(listen.LONG_NOTE_S * bm.FPS)  # shorter than a long note on its own


def test_equal_notes_at_the_long_notes_threshold_are_alike():
    """One line whose notes' intervals lie at the long note's threshold (eighths of 0.25 s, each
    onset known to a 20 ms frame: 12 and 13 frames in turn): none of them is a long note, as
    none is longer than the one before it; a quarter after them is. Without the rule every
    13-frame eighth was accented, a beat every other eighth that the music does not have."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    dance, told = _told_dance()
    dance.bpm = 120.0
    threshold = round(listen.LONG_NOTE_S * bm.FPS)
    assert threshold == 12  # the eighths below straddle it
    iois = [12, 13] * listen.VOICED_RECENT + [25, 12, 13, 12, 13, 25, 12, 13]
    f, accented = 50, []
    for k, ioi in enumerate(iois):
        dance.last_onset = f
        dance.onsets.append((f / bm.FPS, 1.0))
        dance.melody.append((f / bm.FPS, 69.0))
        dance._melody_t.append(f / bm.FPS)
        n = len(told)
        for g in range(f, f + ioi):  # the onset's frame, then those heard before the next
            dance._accent(g)
        if any(gain >= 1 for _ago, gain, *_ in told[n:]):
            accented.append(k)
        f += ioi
    quarters = [k for k, ioi in enumerate(iois) if ioi == 25]
    assert accented[-2:] == quarters  # one line heard by then: only the quarters
    assert all(iois[k] == 13 for k in accented[:-2])  # before, the threshold alone


def test_a_note_much_shorter_than_the_one_before_is_no_long_note_for_the_metre():
    """One line in a jig's quarter-eighth pairs at music21's tempo (a dotted quarter of 80: a
    quarter 25 frames, an eighth 12 or 13): the 13-frame eighths after the quarters are long
    notes (``LONG_NOTE_S``), accented, but not the metre's (:meth:`LiveDance._meter_after`:
    never sooner than ``METER_AFTER_SHARE`` of the quarter before); the quarters are both, the
    metre asked at the same frame as the accent. With the eighths among them the metre's long
    notes came an eighth apart, no pulse of the jig's, and the rule never fired there (Barney's
    Goat danced two eighths: 56.9 / 125.6 ms)."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    dance, told = _told_dance()
    dance.bpm = 120.0
    asked = []
    dance._meter = lambda t, since: asked.append((round(t * bm.FPS), since))
    iois = [12, 13] * listen.VOICED_RECENT + [25, 13, 25, 12, 25, 13, 25]
    f, accented, onsets = 50, {}, []
    for ioi in iois:
        dance.last_onset = f
        dance.onsets.append((f / bm.FPS, 1.0))
        dance.melody.append((f / bm.FPS, 69.0))
        dance._melody_t.append(f / bm.FPS)
        for g in range(f, f + ioi):  # the onset's frame, then those heard before the next
            n = len(told)
            dance._accent(g)
            if any(gain >= 1 for _ago, gain, *_ in told[n:]):
                accented.setdefault(f, g - f)  # the frame its accent came, after its onset
        onsets.append(f)
        f += ioi
    tail = len(iois) - 7
    quarters = [onsets[k] for k in range(tail, len(iois)) if iois[k] == 25]
    eighths = [onsets[k] for k in range(tail, len(iois)) if iois[k] == 13]
    assert set(eighths) <= set(accented) and set(quarters) <= set(accented)
    assert [(a, since) for a, since in asked if a >= onsets[tail]] == [
        (q, accented[q]) for q in quarters
    ]
    assert listen.METER_AFTER_SHARE * 25 > 13  # the eighth after a quarter is never one


def _meter_dance(bpm, beats, voiced=True):
    """:func:`_told_dance` at ``bpm``, its predicted beats ``beats`` (s) and sixteen onsets
    before 10 s (with pitches if ``voiced``: one line), whose :meth:`TwoTempoBeats.reseed` calls
    are kept as ``(interval, tol, frames_ago, win, share)`` in ``dance.reseeds`` (and the
    damping it is told, in ``dance.dampings``)."""
    from melomotion.live import listen

    dance, _told = _told_dance()
    reseeds, dampings = [], []
    cls = type(dance.beats)
    cls.reseed = lambda _self, *a: reseeds.append(a)
    cls.damping = lambda _self, share: dampings.append(share)
    dance.reseeds, dance.dampings = reseeds, dampings
    dance.bpm, dance.resting = bpm, False  # dancing: not resting, not lost
    dance.predicted = list(beats)
    for k in range(listen.VOICED_RECENT):
        t = 9.0 + k * 0.05
        dance.onsets.append((t, 1.0))
        if voiced:
            dance.melody.append((t, 69.0))
            dance._melody_t.append(t)
    return dance


def test_a_compound_meters_beat_is_heard_in_its_long_notes():
    """:meth:`LiveDance._meter`: where one line is heard, the tracker hears two eighths of a jig as
    its beat (120 bpm) and its last four long notes come a dotted quarter apart or two (0.75 s),
    fewer than all on the tracker's beats, ``METER_SHARE`` of the posterior is moved to that tempo
    with a beat at the last long note, and the network is not heard for ``METER_HOLD_S`` (longer
    than the tempo takes to be held), not renewed by the long notes on the beat that follow, then
    heard again. Not where the long notes are all on its beats, nor where they make a pulse twice as
    fast (the beat's halves: a level the beat has), nor where no line is heard."""
    import numpy as np

    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    tfps = bm.FPS * listen.UPSAMPLE
    duple = np.arange(0.0, 20.0, 0.5)

    def heard(dance, *times, since=12):
        for t in times:
            dance.meter_notes.append(t)  # as LiveDance._accent keeps them, then asks
            dance._meter(t, since)
        return dance.reseeds

    dance = _meter_dance(120.0, duple)
    assert heard(dance, 10.25, 11.0, 11.75) == []  # three long notes: not yet
    (told,) = heard(dance, 13.25)  # 3, 2 dotted quarters after: 2 of 4 on the tracker's beats
    interval, tol, ago, win, share = told
    assert interval == pytest.approx(0.75 * tfps) and tol == listen.PULSE_TEMPO_TOL
    assert ago == 12 * listen.UPSAMPLE and share == listen.METER_SHARE
    assert win == round(listen.ACCENT_WIN_S * tfps)
    assert dance.compound == (pytest.approx(0.75), 13.25 + listen.METER_HOLD_S)
    assert dance.dampings == [listen.METER_DAMP] and listen.METER_DAMP < listen.TEMPO_DAMP
    f = int(16.0 * bm.FPS)
    dance.last_onset = f  # no held note: only the meter keeps the network unheard
    assert dance._observation(f, 0.9) == 1.0 / bm.OBS_LAMBDA
    assert listen.METER_HOLD_S > listen.TEMPO_HOLD_AFTER_S
    # the tracker now at the pulse's tempo, a long note on its beat leaves the hold as it was
    dance.bpm, dance.predicted = 80.0, list(np.arange(13.25, 30.0, 0.75))
    heard(dance, 14.0)
    assert len(dance.reseeds) == 1 and dance.compound[1] == 13.25 + listen.METER_HOLD_S
    after = int((13.25 + listen.METER_HOLD_S) * bm.FPS) + 1
    dance.last_onset = after  # the hold over: the network is heard again
    dance.stream.bass.extend([0.0] * (after + 1 - len(dance.stream.bass)))
    assert dance._observation(after, 0.9) != 1.0 / bm.OBS_LAMBDA

    assert heard(_meter_dance(120.0, duple), 10.0, 11.0, 12.0, 13.5) == []  # all on its beats
    assert heard(_meter_dance(120.0, duple), 10.25, 10.5, 10.75, 11.0) == []  # its halves
    off_line = _meter_dance(120.0, duple, voiced=False)
    assert heard(off_line, 10.25, 11.0, 11.75, 13.25) == []


def test_a_compound_meters_firmer_damping_ends_with_the_song():
    """Once the compound meter's rule has fired, far tempi keep ``METER_DAMP`` of their
    posterior a frame while the beat is held, not ``TEMPO_DAMP``: in both tempo models, which
    damp by it (:meth:`OnlineBeats.filter`). A silence (the song over: the robot rests) drops
    the metre and the firmer damping, so that the next song starts free."""
    import math

    import numpy as np

    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    beats = listen.OnlineBeats(100)
    beats.alpha = np.full(beats.n, 1.0 / beats.n)
    beats.held = int(listen.TEMPO_HOLD_AFTER_S * 100)
    beats.damp = 0.5
    beats.filter(1.0 / bm.OBS_LAMBDA, hold=True)  # every state alike: only the damping acts
    centre = float(np.exp(beats.alpha @ beats.log_ivl))
    far = np.abs(np.log(beats.ivl / centre)) > math.log(listen.TEMPO_BAND)
    near_state, far_state = np.flatnonzero(~far)[0], np.flatnonzero(far)[0]
    assert beats.alpha[far_state] == pytest.approx(0.5 * beats.alpha[near_state], rel=0.05)

    emu, drv = _ssc32()
    drv.open()
    dance = listen.LiveDance(AL5A, drv)
    dance.resting = False
    dance.compound = (0.5, 3.0)
    dance.beats.damping(listen.METER_DAMP)
    assert [m.damp for m in dance.beats.models] == [listen.METER_DAMP] * 2
    dance.feed(np.zeros(int(2.0 * bm.SR), np.float32), 2.0)  # 2 s of silence
    assert dance.resting and dance.compound is None
    assert [m.damp for m in dance.beats.models] == [listen.TEMPO_DAMP] * 2


def test_a_reseed_moves_a_share_of_the_posterior_to_a_tempo_and_phase():
    """:meth:`OnlineBeats.reseed`: ``share`` of the posterior taken from every state and spread
    evenly over the states at the interval (to its tolerance) that had a beat at the note's
    onset; the posterior still sums to one and the held tempo is released."""
    import numpy as np

    from melomotion.live.listen import OnlineBeats

    beats = OnlineBeats(100)
    beats.alpha = np.random.default_rng(3).random(beats.n)
    beats.alpha /= beats.alpha.sum()
    beats.held = 900
    ago, win = 30, 3
    at = ((beats.phase - ago + win) % beats.ivl <= 2 * win) & (np.abs(beats.ivl / 75 - 1) <= 0.04)
    before = beats.alpha.copy()
    beats.reseed(75.0, 0.04, ago, win, 0.5)
    assert beats.alpha.sum() == pytest.approx(1.0)
    assert np.allclose(beats.alpha[~at], 0.5 * before[~at])
    assert np.allclose(beats.alpha[at], 0.5 * before[at] + 0.5 / at.sum())
    assert set(np.unique(beats.ivl[at])) == set(range(73, 78)) and beats.held == 0


def test_a_compound_meters_reseed_moves_the_predicted_beat_to_the_pulse():
    """After the tracker has followed two eighths (174 bpm) for 8 s, one reseed at the 3 : 2
    pulse (``METER_SHARE``) with a beat at a long note 12 frames ago moves the next predicted
    beat to the pulse: its interval, and one pulse after the note, while the network is
    unheard (each frame weighing every state alike). With half the posterior moved the old
    tempo's half, concentrated, kept the likeliest time to the beat, and the robot danced two
    eighths until the rule fired again (the Broken Lantern Jig, 3 s later)."""
    from melomotion.live import listen
    from melomotion.live.listen import TwoTempoBeats
    from melomotion.music import beat_model as bm

    tfps = bm.FPS * listen.UPSAMPLE
    beats = TwoTempoBeats(tfps)
    fast = 60.0 * tfps / 174.0  # frames a beat
    for f in range(8 * tfps):
        d = f % fast
        beats.update(0.9 if min(d, fast - d) < 1.0 else 0.02, hold=True)
    pulse, ago = 1.5 * fast, 12
    beats.reseed(pulse, listen.PULSE_TEMPO_TOL, ago, 3, listen.METER_SHARE)
    seen = [beats.update(1.0 / bm.OBS_LAMBDA) for _ in range(int(fast))]
    for k, (ahead, interval, _mass) in enumerate(seen):
        assert interval == pytest.approx(pulse, rel=listen.PULSE_TEMPO_TOL)
        assert ahead == pytest.approx(pulse - ago - 1 - k, abs=2) or ahead == pytest.approx(
            2 * pulse - ago - 1 - k, abs=2
        )


def test_a_changed_tempo_is_heard_in_the_intervals_between_onsets():
    """Of the onsets of the last three beats, the pairs a beat interval (or two) apart: where a
    tempo 5-15 % from the tracker's has ``IOI_MIN_PAIRS`` of them and twice as many as the
    tracker's (and one more), twice in a row, its states are weighed: where nearly every onset
    had a pitch (``IOI_PHASE_VOICED`` of the last 16), by ``IOI_PHASE_GAIN`` as far as the
    onsets of those pairs fall on their beats; where fewer did, by ``IOI_GAIN``, whatever their
    phase. A strathspey's rhythm (dotted pairs and Scotch snaps) 10 % faster than the tracker's
    tempo is told within three beats, at its beat interval, with every onset of the pairs (and
    no other); at the tracker's own tempo, 25 % faster (out of reach: a dotted rhythm's 3/4 of
    a beat is no tempo change), or without pitches (the intervals of interleaved voices), it is
    not; nor while resting or lost."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    tempi = []
    dance, _told = _told_dance(tempi)
    tfps = bm.FPS * listen.UPSAMPLE
    # a bar of 4/4 in beats: long-short, snap (short-long), long-short, a quarter
    bar = [0.0, 0.75, 1.0, 1.25, 2.0, 2.75, 3.0]

    def heard(beat_s, voiced=True, bpm=120.0, beats=8, **state):
        """The first onset (its time, s) at which a tempo is told, with what is told, for the
        rhythm at ``beat_s`` a beat, the tracker at ``bpm``; ``None`` if none is. ``voiced``:
        every onset has a pitch, or none, or (a number) every onset but each ``voiced``-th."""
        tempi.clear()
        for seq in (dance.onsets, dance.melody, dance._melody_t):
            seq.clear()
        dance.bpm, dance.lost, dance.resting, dance._tempo_heard = bpm, False, False, None
        for k, v in state.items():
            setattr(dance, k, v)
        at = [8.0 + beat_s * (4 * b + x) for b in range(beats // 4) for x in bar]
        before = [8.0 - 0.25 * (listen.VOICED_RECENT - k) for k in range(listen.VOICED_RECENT)]
        for n, t in enumerate(before + at):  # the tune so far, at the tracker's tempo, then
            dance.onsets.append((t, 1.0))  # the rhythm
            if voiced is True or (voiced and n % voiced):
                dance.melody.append((t, 69.0))
                dance._melody_t.append(t)
            dance._interval_heard(t + listen.LATENCY_S)
            if tempi:
                return t, tempi[0]
        return None

    faster = 0.5 / 1.1
    t, (interval, tol, gain, agos, win) = heard(faster)
    assert t - 8.0 <= 3 * faster  # within three beats of the change
    assert interval / tfps == pytest.approx(faster, abs=0.01)
    assert (tol, gain) == (listen.PULSE_TEMPO_TOL, listen.IOI_PHASE_GAIN)
    assert win == round(listen.ACCENT_WIN_S * tfps)
    # the onsets a beat (or two) apart at the new tempo, as frames before the last one
    recent = [o for o, _v in dance.onsets if o >= t - max(1.5, 3 * 0.5)]
    paired = [
        o
        for o in recent
        if any(abs(abs(o - p) - k * interval / tfps) <= 0.025 for p in recent for k in (1, 2))
    ]
    assert 4 <= len(paired) < len(recent)
    f = round(t * bm.FPS)
    assert agos == [(f - round(o * bm.FPS)) * listen.UPSAMPLE for o in paired]
    # one onset in four with no pitch: still one line, but too few to place the beat by
    t4, (interval4, _tol, gain4, agos4, _win) = heard(faster, voiced=4)
    assert (t4, interval4) == (t, interval) and (gain4, agos4) == (listen.IOI_GAIN, [])
    assert heard(0.5) is None  # the tempo it has
    assert heard(0.5 / 1.25) is None  # out of reach
    assert heard(faster, voiced=False) is None
    assert heard(faster, lost=True) is None and heard(faster, resting=True) is None
    assert heard(0.5 * 1.1, bpm=120.0) is not None  # slower is heard too


def test_only_long_notes_are_accented(monkeypatch, tmp_path):
    """Clicks in a dotted rhythm (a long note every 0.5 s, a short one 0.125 s before it)
    heard live: the tracker is told of each long note 0.25 s after its onset, of no short
    note (but that a run's short notes are less likely beats), and of nothing where the onsets
    run every 0.125 s."""
    import numpy as np
    import soundfile as sf

    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    sr = bm.SR
    click = np.sin(2 * np.pi * 1000 * np.arange(int(0.02 * sr)) / sr) * np.hanning(int(0.02 * sr))
    y = np.zeros(16 * sr, np.float32)
    longs = np.arange(1.0, 8.0, 0.5)
    run = np.arange(8.0, 15.0, 0.125)
    for t in [*longs, *(longs - 0.125), *run]:
        i = int(t * sr)
        y[i : i + len(click)] += 0.5 * click
    calls, gains = [], []
    frames = [0]
    update, accent = listen.TwoTempoBeats.update, listen.TwoTempoBeats.accent

    def counting(self, *a, **k):
        frames[0] += 1
        return update(self, *a, **k)

    def told(self, frames_ago, gain, win):
        calls.append((frames[0] - 1 - frames_ago) / (bm.FPS * listen.UPSAMPLE))
        gains.append(gain)
        return accent(self, frames_ago, gain, win)

    monkeypatch.setattr(listen.TwoTempoBeats, "update", counting)
    monkeypatch.setattr(listen.TwoTempoBeats, "accent", told)
    sf.write(str(tmp_path / "dotted.wav"), y, sr)
    emu, drv = _ssc32()
    drv.open()
    dance = listen.listen_file(tmp_path / "dotted.wav", drv, pace=0)
    heard = np.asarray([t for t, _flux in dance.onsets])
    assert len(heard) >= len(longs) * 2 + len(run) - 2  # the clicks are heard
    calls, gains = np.asarray(calls), np.asarray(gains)
    # in the run of long notes, the short note before each is made less likely a beat
    less = calls[gains < 1]
    assert np.all(gains[gains < 1] == 1.0 / listen.SHORT_PENALTY)
    assert len(less) == len(set(np.round(less, 2))) >= len(longs) - 5
    assert np.max(np.min(np.abs(less[:, None] - (longs - 0.125)[None, :]), axis=1)) <= 0.03
    told, gains = calls[gains > 1], list(gains[gains > 1])
    assert len(told) == len(set(np.round(told, 2)))  # once each
    for t in longs:
        assert np.min(np.abs(told - t)) <= 0.03, t
    assert np.min(np.abs(told[:, None] - (longs - 0.125)[None, :])) > 0.06  # no short note
    assert not np.any((told > 7.6) & (told < run[-1] - 0.01))  # nor the running notes
    assert len(told) == len(longs) + 1  # and the run's last note, which silence follows
    # the first long note is a lone one; once the beat is heard, those a beat apart are
    # regular; the run's last note, far from any long note's beat, is a lone one again
    assert gains[-1] == listen.ACCENT_GAIN
    # and from the second regular one in a row, a run
    assert gains[0] == listen.ACCENT_GAIN and listen.ACCENT_GAIN_REGULAR in gains[1:4], gains
    assert all(g == listen.ACCENT_GAIN_STREAK for g in gains[4:-1]), gains


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_beat_stream_equals_the_offline_network_frame_for_frame(rag_render):
    import numpy as np

    from melomotion.live.listen import BeatStream, read_clip
    from melomotion.music import beat_model

    y, _sr = read_clip(rag_render[0])
    y = y[: 22050 * 12]
    offline = beat_model.activations(y)

    def heard(stream, y):
        rows = []
        for a in range(0, len(y), 333):  # blocks that do not line up with the hop
            acts, _first = stream.push(y[a : a + 333])
            rows.extend(acts)
        return np.asarray(rows)

    live = heard(BeatStream(level=False), y)  # as it comes, as the offline network hears it
    n = len(live)
    assert n >= len(offline) - 2  # the last frames wait for samples that never come
    assert np.abs(live - offline[:n]).max() < 1e-4


@pytest.mark.slow  # a render
def test_the_beat_stream_hears_any_input_level_alike(rag_render):
    """A sound card's gain sets the input's level, and the network does not hear a quieter input as
    the same music (the rag 6 dB quieter was danced half a beat off, by it and by the offline
    tracker; here, in 100 ms blocks, 12 dB quieter and 6 dB louder, 0.27 of the moves landed where
    the other's did): the stream hears the input at ``LEVEL_REF_DB``, by a gain of the level's
    difference, the level the mean power of the loudest ``LEVEL_TOP`` frames of the last 8 s. The
    rag 12 dB quieter and 6 dB louder: the levels are 18 dB apart, and so are the gains from the
    second second on; the robot lands on the same beats (to 10 ms), on the rag's."""
    import numpy as np

    from melomotion.live import listen
    from melomotion.live.listen import read_clip

    y, _sr = read_clip(rag_render[0])
    y = y[: 22050 * 30]
    ref = np.asarray(rag_render[1])
    runs = []
    for db in (-12.0, 6.0):
        dance, _log, emu = _listened(y * 10 ** (db / 20), auto_gain=True)
        assert not emu.malformed
        land = np.asarray([c.land for c in dance.sent if c.land > 8.0])
        asyn = np.abs([t - ref[np.argmin(np.abs(ref - t))] for t in land])
        assert len(land) >= 40 and asyn.mean() < 0.030, (db, asyn.mean())
        runs.append((land, dance.stream))
    (quiet, s_quiet), (loud, s_loud) = runs
    same = [np.min(np.abs(loud - t)) < 0.010 for t in quiet]  # heard as it came: 0.27 of them
    assert np.mean(same) >= 0.9 and abs(len(quiet) - len(loud)) <= 2, np.mean(same)
    assert s_quiet.level_db == pytest.approx(s_loud.level_db - 18.0, abs=1e-6)
    assert s_quiet.gain_db == pytest.approx(s_loud.gain_db + 18.0, abs=1e-6)
    # the level: the loudest 40 frames' power over the last 8 s, each frame's centre hop
    rms = np.asarray(list(s_loud.rms)[-400:], np.float64)
    top = np.sort(rms**2)[-listen.LEVEL_TOP :]
    assert s_loud.level_db == pytest.approx(10 * np.log10(top.mean()), abs=1e-6)
    assert s_loud.gain_db == pytest.approx(listen.LEVEL_REF_DB - s_loud.level_db, abs=0.5)


def test_the_log_says_the_inputs_level_each_second():
    """Each second of input the log says its level (``level``): the loudest frame's RMS over the
    second, ``peak_db``, and the level the analysis takes; with ``auto_gain``, the gain it hears
    the input with. A tone 3 s at -20 dB RMS, 3 s at -45, then 3 s of silence: each second's
    peak is the tone's RMS in it (a sine's: its amplitude over sqrt 2), the silence's at the
    floor; the gain brings the level to ``LEVEL_REF_DB``."""
    import numpy as np

    from melomotion.live import listen

    sr = listen.bm.SR
    t = np.arange(3 * sr) / sr
    tone = np.sin(2 * np.pi * 440.0 * t) * np.sqrt(2)  # RMS 1 (0 dB)
    y = np.concatenate([tone * 0.1, tone * 10 ** (-45 / 20), np.zeros(3 * sr)]).astype(np.float32)
    for auto in (False, True):
        _dance, log, _emu = _listened(y, seconds=9.0, auto_gain=auto)
        levels = [r for r in log.records if r["kind"] == "level"]
        # one a second, at the second's last frame (heard a frame's latency on)
        assert len(levels) == 8
        secs = [(r["t"] - listen.LATENCY_S) for r in levels]
        assert np.allclose(np.diff(secs), 1.0, atol=0.011)
        peaks = [r["peak_db"] for r in levels]
        assert peaks[:3] == pytest.approx([-20.0] * 3, abs=0.2)
        # the 4th and 7th seconds' first frames are centred on the change: half of each level
        assert peaks[3] == pytest.approx(10 * np.log10((0.01 + 10**-4.5) / 2), abs=0.2)
        assert peaks[4:6] == pytest.approx([-45.0] * 2, abs=0.2)
        assert peaks[6] == pytest.approx(-45.0 - 3.0, abs=0.2)
        assert peaks[7] <= -100.0  # silence
        assert levels[1]["level_db"] == pytest.approx(-20.0, abs=0.2)
        if auto:
            assert levels[1]["gain_db"] == pytest.approx(listen.LEVEL_REF_DB + 20.0, abs=0.3)
        else:
            assert all("gain_db" not in r for r in levels)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_moves_land_on_the_beats_of_a_render_heard_live(rag_render):
    import numpy as np

    from melomotion.live.listen import listen_file

    wav, beats = rag_render
    emu, drv = _ssc32()
    drv.open()
    dance = listen_file(wav, drv, pace=0)
    ref = np.asarray(beats)
    land = np.asarray([c.land for c in dance.sent])
    land = land[(land > 8.0) & (land < ref[-1])]
    asyn = np.array([t - ref[np.argmin(np.abs(ref - t))] for t in land])
    print(
        f"live on Maple Leaf Rag: {len(land)} moves after 8 s, mean |asynchrony| "
        f"{np.mean(np.abs(asyn)) * 1e3:.1f} ms, p95 {np.percentile(np.abs(asyn), 95) * 1e3:.1f} ms"
    )
    assert len(land) >= 0.8 * np.sum(ref > 8.0)
    assert dance.lost_events == []  # a rag's beat is clear: never lost
    assert np.mean(np.abs(asyn)) <= 0.030 and np.percentile(np.abs(asyn), 95) <= 0.060
    # every move was sent before its beat, by its lead, and reached the wire decoded
    assert all(c.send < c.beat for c in dance.sent)
    assert not emu.malformed and len(emu.received) >= len(dance.sent)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_only_the_chosen_channel_of_a_recording_is_heard(rag_render, tmp_path):
    """A rehearsal recording with the band on its second channel and a silent first one: the
    robot dances to the second when told to, rests on the first, and hears the mix by default."""
    import numpy as np
    import soundfile as sf

    from melomotion.live.listen import listen_file

    y, sr = sf.read(str(rag_render[0]), dtype="float32", always_2d=True)
    band = y[: 16 * sr].mean(axis=1)
    stereo = tmp_path / "rehearsal.wav"
    sf.write(str(stereo), np.stack([np.zeros_like(band), band], axis=1), sr)
    heard = {}
    for channel in (None, 1, 2):
        _emu, drv = _ssc32()
        drv.open()
        heard[channel] = listen_file(stereo, drv, pace=0, channel=channel)
    assert heard[1].onsets == [] and heard[1].sent == []  # a silent channel: the robot rests
    assert len(heard[2].onsets) >= 40 and len(heard[2].sent) >= 15
    # the mix is the band at half its level (6 dB lower: the log spectrum's flux differs a
    # little): nearly the same onsets
    assert abs(len(heard[None].onsets) - len(heard[2].onsets)) <= 0.05 * len(heard[2].onsets)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_the_logs_clock_is_the_clips_however_long_the_set_up_takes(rag_render, tmp_path):
    """The log is opened, then the robot's port and the clip take a while (here 0.4 s); its
    clock line still states the moment the clip's first sample was taken in: every command's
    logged send time, on that clock, is when its bytes were written, to the wall clock."""
    import json
    import time

    import numpy as np
    import soundfile as sf

    from melomotion.live.listen import listen_file

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "rag_9s.wav"
    sf.write(str(clip), y[: 9 * sr], sr)
    path = tmp_path / "live.jsonl"
    log = LiveLog(path, keep=False)
    time.sleep(0.4)  # opening the robot's port, decoding a long recording
    _emu, drv = _ssc32()
    drv.open()
    written = []
    write = drv.write
    drv.write = lambda data, at=None: (written.append(time.time()), write(data, at))[1]
    dance = listen_file(clip, drv, log=log, pace=1.0)
    log.close()
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert lines[0]["kind"] == "clock" and [r["kind"] for r in lines].count("clock") == 1
    sent = [lines[0]["t0_unix"] + r["t"] for r in lines if r["kind"] == "command"]
    assert len(sent) == len(dance.sent) == len(written) >= 8
    late = np.asarray(written) - np.asarray(sent)  # a command leaves within 2 ms of its time
    assert np.all(np.abs(late) <= 0.015), late


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_beat_the_music_does_not_sound_is_said_and_the_robot_sways(tmp_path):
    """Mozart's K. 80 (music21's corpus) as its MIDI file asks, a General MIDI string ensemble:
    slow, legato attacks that mark no beat. The tracker still predicts beats; the robot must say
    that they are not clear and sway with the music instead of dancing on guesses."""
    import warnings

    import numpy as np
    import soundfile as sf
    from music21 import corpus

    from melomotion.live import LiveLog
    from melomotion.live.listen import UNCLEAR_BELOW, listen_file
    from melomotion.music.synth import song_audio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        corpus.parse("mozart/k80/movement1").write("midi", fp=str(tmp_path / "k80.mid"))
    # melomotion's renderer: it ends at the song's end (FluidSynth alone keeps on rendering
    # this file's last sounding note)
    y, sr, _how = song_audio(tmp_path / "k80.mid")
    sf.write(str(tmp_path / "k80_50.wav"), y[: 50 * sr], sr)
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    dance = listen_file(tmp_path / "k80_50.wav", drv, log=log, pace=0)
    lost = [r for r in log.records if r["kind"] == "beat_lost"]
    assert lost and lost[0]["reason"] == "unclear" and lost[0]["salience"] < UNCLEAR_BELOW
    assert "not clear" in lost[0]["message"]
    # after the warm-up the beat stays lost most of the time: few moves on guessed beats,
    # slow sways instead, every one within the joints' limits (the emulator checks them)
    predicted = [b for b in dance.predicted if b > 8.0]
    moved = [c for c in dance.sent if c.beat > 8.0]
    assert len(predicted) > 40 and len(moved) <= 0.25 * len(predicted)
    sways = [r for r in log.records if r["kind"] == "sway"]
    assert len(sways) == dance.sways and dance.sways >= 10
    assert np.all(np.diff([r["t"] for r in sways]) >= 1.99)
    assert not emu.malformed
    limits = {j.name: (j.min, j.max) for j in drv.robot.joints}
    for r in sways:
        assert all(limits[k][0] <= v <= limits[k][1] for k, v in r["targets"].items())


def test_a_beat_on_regular_long_notes_is_clear_where_the_network_peaks_elsewhere():
    """The beat's salience, with the network's activation 0.9 at a dotted rhythm's short notes
    and 0.15 at its long notes, the predicted beats on the long notes: by the activation alone
    the beat is not clear (the robot would sway through a tune it dances right); a predicted
    beat on a regular long note counts as heard, and the beat stays found."""
    from melomotion.live import listen
    from melomotion.music import beat_model as bm

    def salience(regular):
        emu, drv = _ssc32()
        drv.open()
        dance = listen.LiveDance(AL5A, drv)
        dance.resting = False
        acts = [0.02] * (12 * bm.FPS)  # as traced on the Locker's Hornpipe's render
        beats = [1.0 + 0.5 * k for k in range(20)]
        for b in beats:
            k, short = int(round(b * bm.FPS)), int(round((b - 0.125) * bm.FPS))
            acts[short - 4 : short + 5] = [0.08, 0.17, 0.29, 0.47, 0.9, 0.54, 0.32, 0.12, 0.05]
            acts[k] = 0.15
        dance.acts = acts
        dance.predicted = beats
        if regular:
            dance.regular_notes.extend(beats)
        f = len(acts) - 1
        dance._clarity(f, f / bm.FPS)
        return dance.salience, dance.lost

    plain, lost = salience(False)
    assert plain < listen.UNCLEAR_BELOW and lost, plain
    heard, lost = salience(True)
    assert heard >= listen.CLEAR_ABOVE and not lost, heard


def _hear_card(fake, channel=1, log=None, wrap=None):
    """``listen_device`` on the stand-in card until its audio ends: (emulator, driver, dance).
    ``wrap(driver)`` is called once the driver is open, before anything is heard."""
    from melomotion.live.listen import listen_device

    fake["done"].clear()
    stop = threading.Event()
    threading.Thread(target=lambda: (fake["done"].wait(60), stop.set()), daemon=True).start()
    emu, drv = _ssc32()
    drv.open()
    if wrap is not None:
        wrap(drv)
    return emu, drv, listen_device(drv, device="Fake In", channel=channel, stop=stop, log=log)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_sound_card_input_is_heard_on_its_channel(fake_sound_input, rag_render):
    """``listen --device``'s path on a sound card's input (a stand-in: this machine has none):
    the rag on channel 2 of a 44,100 Hz stereo input, silence on channel 1. The moves land on
    the rag's beats on the input's clock, so the channel, the rate and the resampling are right;
    a missing device or channel is a one-line error."""

    import numpy as np
    import soxr

    from melomotion.errors import InputError
    from melomotion.live.listen import check_input, read_clip

    y, sr = read_clip(rag_render[0])
    y = soxr.resample(y[: 24 * sr], sr, 44100).astype(np.float32)
    fake_sound_input["audio"] = np.stack([np.zeros_like(y), y], axis=1)
    emu, _drv, dance = _hear_card(fake_sound_input, channel=2)
    assert fake_sound_input["streams"] == [{"device": "Fake In", "channels": 2, "rate": 44100}]
    ref = np.asarray([b for b in rag_render[1] if 8.0 < b < 23.0])
    land = np.asarray([c.land for c in dance.sent if 8.0 < c.land < 23.0])
    asyn = np.abs([t - ref[np.argmin(np.abs(ref - t))] for t in land])
    assert len(land) >= 0.8 * len(ref) and np.mean(asyn) <= 0.030, (len(land), np.mean(asyn))
    assert not emu.malformed
    with pytest.raises(InputError, match="no audio input 'nope'"):
        check_input("nope", 1)
    with pytest.raises(InputError, match="has channels 1..2, not 3"):
        check_input("Fake In", 3)
    assert check_input(" 0 ", 1)[:2] == (0, 1) and check_input("", 2)[:2] == (None, 2)


def test_the_inputs_there_are_are_listed_and_named_where_one_is_wrong(
    cli, fake_sound_input, monkeypatch
):
    """``melomotion inputs`` lists the sound-card inputs (PortAudio's devices with an input
    channel: not an output) and the MIDI inputs, as ``listen --device`` and ``--midi-in`` take
    them; an input that is not there is a one-line error naming the ones that are."""
    import mido

    from melomotion.errors import InputError
    from melomotion.live.listen import check_input, list_inputs

    fake_in = dict(index=0, name="Fake In", channels=2, rate=44100, host="ALSA", default=True)
    assert list_inputs() == [fake_in]
    monkeypatch.setattr(mido, "get_input_names", lambda: ["KeyStep Pro 0", "FS-1 24:0"])
    code, out, err = cli("inputs")
    assert code == 0 and not err, err
    assert "Fake In" in out and "1-2" in out and "Fake Out" not in out
    assert "KeyStep Pro 0" in out and "FS-1 24:0" in out
    with pytest.raises(InputError, match=r"no audio input 'USB'.*the inputs: 0 'Fake In';"):
        check_input("USB", 1)

    def refused(name):
        raise OSError(f"unknown port {name!r}\nsecond line")

    monkeypatch.setattr(mido, "open_input", refused)
    code, _out, err = cli("listen", "--robot", "al5a", "--midi-in", "KeyStep", "--seconds", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "cannot open MIDI input 'KeyStep'" in err
    assert "the MIDI inputs: 'KeyStep Pro 0', 'FS-1 24:0'" in err

    # no MIDI backend to ask (this machine: no ALSA sequencer), and no PortAudio: each is said
    def no_sequencer():
        raise RuntimeError("MidiInAlsa::initialize: error creating ALSA sequencer client object.")

    monkeypatch.setattr(mido, "get_input_names", no_sequencer)
    monkeypatch.setitem(sys.modules, "sounddevice", None)  # import fails, as without the library
    code, out, err = cli("inputs")
    assert code == 0 and not err, err
    assert "audio inputs: cannot list the audio inputs" in out and "libportaudio2" in out
    assert "MIDI inputs: cannot list the MIDI inputs: MidiInAlsa::initialize" in out
    with pytest.raises(InputError, match="libportaudio2"):
        list_inputs()


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_input_the_sound_card_dropped_is_heard_as_silence_and_the_beat_stays_on_time(
    fake_sound_input, rag_render
):
    """An input overflow loses 0.3 s of the rag at 12 s (the machine was busy). Counted only by
    the samples that came, the input clock would run 0.3 s behind the music from then on and
    every later move land that much off its beat; filled with silence, as long as the next
    block's capture time says, the moves after it land on the rag's beats. Where the host
    gives no capture time, the blocks' arrival tells the gap (at real-time pace)."""

    import numpy as np
    import soxr

    from melomotion.live.listen import read_clip

    y, sr = read_clip(rag_render[0])
    y = soxr.resample(y[: 24 * sr], sr, 44100).astype(np.float32)

    def hear(audio, drop, adc, pace):
        fake_sound_input.update(audio=audio, drop=drop, adc=adc, pace=pace)
        log = LiveLog()
        return _hear_card(fake_sound_input, log=log)[2], log

    dance, log = hear(y[:, None], (12.0, 0.3), True, 4.0)
    assert dance.dropped_s == pytest.approx(0.3, abs=0.011)
    [said] = [r for r in log.records if r["kind"] == "dropped"]
    assert said["ms"] == pytest.approx(300, abs=11) and said["t"] == pytest.approx(12.0, abs=0.011)
    ref = np.asarray([b for b in rag_render[1] if 14.0 < b < 23.0])
    land = np.asarray([c.land for c in dance.sent if 14.0 < c.land < 23.0])
    asyn = np.abs([t - ref[np.argmin(np.abs(ref - t))] for t in land])
    assert len(land) >= 0.8 * len(ref) and np.mean(asyn) <= 0.030, (len(land), np.mean(asyn))
    dance, _log = hear(y[: 6 * 44100, None], (3.0, 0.3), False, 1.0)
    assert dance.dropped_s == pytest.approx(0.3, abs=0.03)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_sound_cards_delay_is_made_up_so_moves_land_on_the_beat_on_the_wall_clock(
    fake_sound_input, rag_render
):
    """A sound card whose blocks come 60 ms after their samples were captured (PortAudio's
    input latency), in real time: the robot must move on the music's beats as they sounded,
    not 60 ms after. Each command is written at its time (the wall clock, read at each write),
    and moves from there by its lead; the landings are set against the rag's beats as the
    stream captured them."""
    import time

    import numpy as np
    import soxr

    from melomotion.live.listen import read_clip

    y, sr = read_clip(rag_render[0])
    y = soxr.resample(y[: 15 * sr], sr, 44100).astype(np.float32)
    fake_sound_input.update(audio=y[:, None], pace=1.0, latency=0.06)
    written = []

    def stamped(drv):  # each write's wall-clock time and bytes
        write = drv.write
        drv.write = lambda data, at=None: (
            written.append((time.monotonic(), data)),
            write(data, at),
        )[1]

    _emu, _drv, dance = _hear_card(fake_sound_input, wrap=stamped)
    moves = iter(written)  # each move's own write (a sway, where the beat was lost, is not one)
    at = [next(w for w, data in moves if data == c.data) for c in dance.sent]
    assert len(at) == len(dance.sent) >= 20
    assert 0.055 <= dance.input_delay <= 0.09  # the card's 60 ms, and the analysis's own
    t0 = fake_sound_input["t0"]
    land = np.asarray([w - t0 + (c.land - c.send) for w, c in zip(at, dance.sent, strict=True)])
    ref = np.asarray([b for b in rag_render[1] if 8.0 < b < 14.5])
    land = land[(land > 8.0) & (land < 14.5)]
    asyn = np.asarray([t - ref[np.argmin(np.abs(ref - t))] for t in land])
    assert len(land) >= 0.8 * len(ref)
    assert np.mean(np.abs(asyn)) <= 0.030 and abs(np.mean(asyn)) <= 0.015, asyn


def test_stop_wins_over_moves_still_waiting_for_their_time(tmp_path, monkeypatch, fake_sound_input):
    """A move decided for a beat a second ahead, then STOP: whether the robot hears a recording
    or a sound card, the move waiting for its time is never sent."""
    import threading

    import numpy as np
    import soundfile as sf

    from melomotion.live import listen

    wav = tmp_path / "two_seconds.wav"
    sf.write(str(wav), np.zeros(2 * 22050, np.float32), 22050)
    fake_sound_input.update(audio=np.zeros((2 * 44100, 1), np.float32), pace=1.0)
    for hear in (
        lambda drv, stop: listen.listen_file(wav, drv, pace=1.0, stop=stop),
        lambda drv, stop: listen.listen_device(drv, device="Fake In", stop=stop),
    ):
        stop = threading.Event()

        def feed(self, y, now, send=None, stop=stop):
            if not stop.is_set():
                send(now + 1.0, b"#0 P1500 T100\r")  # a move for a second from now
                stop.set()

        monkeypatch.setattr(listen.LiveDance, "feed", feed)
        emu, drv = _ssc32()
        drv.open()
        hear(drv, stop)
        assert stop.is_set() and emu.received == []


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_slow_wire_never_queues_moves_that_would_land_late(rag_render):
    """An SSC-32 at 300 baud: one move takes longer on the wire than a beat of the rag lasts.
    No move may leave while the last is still being sent or moving: each goes to the first
    predicted beat it can still land on, the beats passed over are counted in the log, and the
    moves land on their beats, not late."""
    from melomotion.live import LiveLog
    from melomotion.live.listen import listen_file

    emu = SSC32Emulator(AL5A)
    drv = get_driver("ssc32")(AL5A, "/dev/emulated", baud=300, serial=Wire(emu))
    drv.open()
    log = LiveLog()
    dance = listen_file(rag_render[0], drv, log=log, pace=0)
    assert dance.tx > 0.5  # the rag's beat is 0.5 s
    sends = [c.send for c in dance.sent]
    assert len(sends) > 10
    assert all(b - a >= dance.tx - 1e-9 for a, b in zip(sends, sends[1:], strict=False))
    assert all(b.send >= a.land - 1e-9 for a, b in zip(dance.sent, dance.sent[1:], strict=False))
    # a move every third beat (its 33 bytes take 1.1 s: budgeted 39, 1.3 s, it was every fourth)
    passed = [r.get("passed", 0) for r in log.records if r["kind"] == "command"]
    assert sum(p >= 1 for p in passed) >= 0.8 * len(passed)
    late = [c.land - c.beat for c in dance.sent if c.beat > 8.0]
    assert late and max(abs(x) for x in late) < 0.06
    assert not emu.malformed


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_the_bass_onsets_keep_a_rag_on_its_beat(tmp_path, monkeypatch):
    """Maple Leaf Rag's first 60 s rendered with the full General MIDI font (FluidR3, which the
    test command installs): the network's beat activation alone puts moves on the wrong beats
    here (2 of 99 more than 60 ms from any beat, 12.5 / 15.0 ms, with moves sent by the servos'
    whole lead; 4 of 105 timed at the speed limits; 7 before moves were shortened rather than
    passed over, a p95 of 235 ms); with the left hand's bass onsets in the tracker's
    observation (``BASS_SHARE``) no move after the warm-up does, and they land within 30 ms
    mean and 60 ms p95 of the score's beats."""
    import numpy as np

    from melomotion.live import listen

    wav, grid = _rag(tmp_path, "/usr/share/sounds/sf2/FluidR3_GM.sf2")
    beats = np.asarray(grid)

    def heard(share):
        monkeypatch.setattr(listen, "BASS_SHARE", share)
        emu, drv = _ssc32()
        drv.open()
        dance = listen.listen_file(wav, drv, pace=0)
        assert not emu.malformed
        land = np.asarray([c.land for c in dance.sent])
        land = land[(land > 8.0) & (land < 59.0)]
        asyn = np.abs([t - beats[np.argmin(np.abs(beats - t))] for t in land])
        off = int(np.sum(asyn > 0.060))
        return len(land), float(np.mean(asyn)), float(np.percentile(asyn, 95)), off

    n, mean, p95, off = heard(listen.BASS_SHARE)
    n0, mean0, p95_0, off0 = heard(0.0)
    print(
        f"with the bass: {n} moves {mean * 1e3:.1f} / {p95 * 1e3:.1f} ms, {off} off the beats; "
        f"network alone: {n0} moves {mean0 * 1e3:.1f} / {p95_0 * 1e3:.1f} ms, {off0} off"
    )
    assert n >= 0.9 * np.sum((beats > 8.0) & (beats < 59.0))
    assert mean <= 0.030 and p95 <= 0.060 and off == 0
    assert off0 >= 2 and mean0 > 2 * mean  # what the bass is there for


def _benchmarks():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.mark.parametrize("tune", ["RialtoHornpipe", "ClearTheTrackHornpipe"])
def test_the_benchmarks_beats_count_each_bar_from_its_own_downbeat(tmp_path, tune):
    """Both tunes end a section with a short bar and start the next with a pickup that does not
    make it up (Rialto: 2.75 + 1.25 quarters where music21 restarts the time signature; Clear
    the Track: a last bar written an eighth short). The reference beats of the live benchmark
    (each bar's from its own downbeat) all fall on a note of the MIDI file; the grid of its time
    signatures, as the benchmark counted it before, leaves the notes after the join."""
    _benchmarks()
    from _songs import to_midi
    from audio_accuracy import meter_beats, pickup
    from live_timing import ref_beats

    from melomotion.music import read_song

    mid = to_midi(f"ryansMammoth/{tune}", tmp_path)
    beats, last = ref_beats(mid, f"ryansMammoth/{tune}")
    song = read_song(mid)
    notes = sorted({n.start_s for t in song.tracks for n in t.notes})

    def off_notes(grid):
        return sum(min(abs(b - n) for n in notes) > 0.02 for b in grid if b <= last)

    assert len([b for b in beats if b <= last]) >= 60
    assert off_notes(beats) == 0
    assert off_notes(meter_beats(song, pickup(f"ryansMammoth/{tune}"))) >= 9


def test_the_benchmark_takes_one_tune_of_a_collection_by_its_number(tmp_path):
    """``oneills1850/0001-0050#11`` is that opus's twelfth tune (The Red Haired Girl, in 3/4),
    not its first: its MIDI file and its reference beats, a quarter apart, are that tune's."""
    _benchmarks()
    from _songs import corpus_score, to_midi
    from live_timing import ref_beats

    from melomotion.music import read_song

    name = "oneills1850/0001-0050#11"
    assert corpus_score(name).metadata.title == "The Red Haired Girl"
    assert corpus_score("oneills1850/0001-0050").metadata.title != "The Red Haired Girl"
    mid = to_midi(name, tmp_path)
    beats, last = ref_beats(mid, name)
    song = read_song(mid)
    notes = sorted({n.start_s for t in song.tracks for n in t.notes})
    quarter = next(
        m.tempo for t in mido.MidiFile(str(mid)).tracks for m in t if m.type == "set_tempo"
    )
    gaps = sorted(b - a for a, b in zip(beats, beats[1:], strict=False))
    assert gaps[len(gaps) // 2] == pytest.approx(quarter / 1e6, rel=0.01)  # 3/4: a quarter
    scored = [b for b in beats if b <= last]
    off = sum(min(abs(b - n) for n in notes) > 0.02 for b in scored)  # a beat in a held note
    assert len(notes) >= 60 and len(scored) >= 40 and off <= 0.1 * len(scored)


def test_the_benchmarks_operator_keeps_time_as_people_do():
    """The benchmark's operator tapping along (``--tapped-along``) corrects each tap by the last
    one's asynchrony in phase and period: at a steady tempo the taps are off by 20 ms (SD) and
    do not drift; after a sudden 10 % faster tempo they come late for some beats (a person's
    lag, which the taps once lacked) and then keep the new tempo."""
    import numpy as np

    _benchmarks()
    from live_timing import TAP_ERROR_S, keeping_time

    steady = [0.5 * k for k in range(400)]
    off = np.concatenate(
        [np.asarray(keeping_time(steady, np.random.default_rng(s))) - steady for s in range(20)]
    )
    assert abs(off.std() - TAP_ERROR_S) < 0.003 and abs(off.mean()) < 0.003
    beats = [0.5 * k for k in range(40)] + [19.5 + 0.5 / 1.1 * k for k in range(1, 41)]
    late = np.mean(
        [np.asarray(keeping_time(beats, np.random.default_rng(s))) - beats for s in range(50)], 0
    )
    assert late[40:46].mean() > 0.04  # the first six beats after the change: late
    assert late[40:46].max() > 0.06 and np.all(late[39:] > -0.05)
    assert np.abs(late[60:]).max() < 0.015  # twenty beats on: the new tempo kept


def test_the_benchmarks_hall_reverberates_as_it_says():
    """``live_timing.py --room RT60``: a click heard in the hall decays as a room with that
    reverberation time does, measured as acousticians measure it (the energy decay curve by
    Schroeder's backward integration, its slope from -5 to -25 dB extrapolated to -60), its
    direct sound ``--room-drr`` over the reverberation, and the hall's noise ``--room-snr``
    under the music; the clip's RMS is kept."""
    import numpy as np

    _benchmarks()
    from live_timing import through_room

    sr = 22050
    y = np.zeros(4 * sr)
    y[sr // 2] = 0.5
    for rt60, drr in ((1.0, 0.0), (0.6, 5.0)):
        h = np.asarray(through_room(y, sr, rt60, drr, 300.0), np.float64)[sr // 2 :]
        direct, tail = h[0] ** 2, np.sum(h[1:] ** 2)
        assert 10 * np.log10(direct / tail) == pytest.approx(drr, abs=0.1)
        edc = 10 * np.log10(np.cumsum(h[1:][::-1] ** 2)[::-1] / tail)
        t = np.arange(len(edc)) / sr
        span = (edc <= -5) & (edc >= -25)
        slope = np.polyfit(t[span], edc[span], 1)[0]  # dB a second
        assert -60.0 / slope == pytest.approx(rt60, rel=0.05)
        assert np.sqrt(np.mean(np.asarray(through_room(y, sr, rt60, drr, 300.0)) ** 2)) == (
            pytest.approx(np.sqrt(np.mean(y**2)), rel=1e-3)
        )
    # the noise, on a tone: what the room adds beside the reverberated tone
    tone = 0.1 * np.sin(2 * np.pi * 440 * np.arange(4 * sr) / sr)
    noisy = np.asarray(through_room(tone, sr, 0.6, 5.0, 30.0), np.float64)
    clean = np.asarray(through_room(tone, sr, 0.6, 5.0, 300.0), np.float64)
    snr = 10 * np.log10(np.mean(clean**2) / np.mean((noisy - clean) ** 2))
    assert snr == pytest.approx(30.0, abs=0.5)


def test_the_benchmark_writes_the_clips_it_derives_in_a_scratch_folder(
    tmp_path, monkeypatch, rag_render
):
    """A clip cut to the benchmark's length, heard at another level (``--gain-db``) or in a hall
    (``--room``) is written to a scratch folder, never next to the clip: the real clips' folder
    is a reference, left as it is (it was not, and a hall's copies of the real clips were left
    there). The clip is still heard cut, quieter and in the hall, and danced to."""
    import numpy as np
    import soundfile as sf

    _benchmarks()
    import live_timing

    wav, beats = rag_render
    y, sr = sf.read(str(wav), dtype="float32")
    folder = tmp_path / "reference"
    folder.mkdir()
    sf.write(str(folder / "clip.wav"), y[: 16 * sr], sr)
    monkeypatch.setattr(live_timing, "GAIN_DB", -6.0)
    monkeypatch.setattr(live_timing, "ROOM_S", 1.0)
    r = live_timing.run_clip(folder / "clip.wav", beats, max_s=14.0)
    assert sorted(p.name for p in folder.iterdir()) == ["clip.wav"]
    assert r["duration_s"] == pytest.approx(14.0) and r["moves"] > 10
    assert np.isfinite(r["live"]["mean_ms"])


def test_the_benchmarks_clip_filter_names_a_clip_it_cannot_find():
    """``live_timing.py --clip`` picks renders by their corpus name; one that matches none is
    said, with the set it looked in, before anything is rendered."""
    _benchmarks()
    from live_timing import SETS, main

    with pytest.raises(SystemExit, match="no clip in --set dances matches 'Monarch'"):
        main(["--set", "dances", "--clip", "Monarch", "--no-five-minutes"])
    assert any("Monarch" in name for name, _f in SETS["next-dances"])


def test_a_repeat_after_a_short_last_bar_keeps_the_beats_phase():
    """Norfolk Hornpipe (2/4): an eighth's pickup, and a last bar of three eighths before the
    repeat takes the pickup again, so its beats lie an eighth after each quarter throughout
    (0.5, 1.5, ... quarters); music21 writes the time signature again where the repeat starts
    (quarter 16), and a grid restarted there puts the beats on the quarters. A bar written
    longer than its time signature in one part only (Haydn op. 1/1's first violin) does not
    move the beats: the bars are the other parts'."""
    _benchmarks()
    from audio_accuracy import bar_beats

    beats = bar_beats("ryansMammoth/NorfolkHornpipe")
    assert len(beats) == 64
    assert all(abs(b % 1.0 - 0.5) < 1e-9 for b in beats)
    assert bar_beats("bundled:beethoven_5.mid") is None
    haydn = bar_beats("haydn/opus1no1/movement3")
    assert all(abs(b - round(b)) < 1e-9 for b in haydn[:60])  # 4/4 from the first bar


def _heard_with_tempo_change(
    piece,
    tmp_path,
    log=None,
    factor=1.10,
    beat_bpm=None,
    tempo=None,
    tapped=False,
    along=False,
    counted=False,
    from_start=False,
):
    """``piece`` with its tempo raised by 10 % half-way (``factor``) (a set_tempo written into its MIDI
    file), rendered and heard live (into ``log``, a :class:`LiveLog`, if given); its landings
    (decoded from the emulator's bytes through the servo model) scored against the score's
    beats as ``benchmarks/live_timing.py`` does: (score, metrical level kept). ``beat_bpm``:
    its beat first put at this tempo (the benchmark's ``at_beat_tempo``); ``tempo``: given to the
    live path (``listen --tempo``); ``tapped``: its second to fifth beats tapped, as the
    benchmark's ``--tapped`` taps them (``listen --tap``); ``along``: every beat from the second
    tapped, as ``--tapped-along``; ``counted``: counted in, four beats tapped in a silence before
    it (``listen --count-in 4``), and scored from its first note, no warm-up (``--counted-in``);
    ``from_start``: scored
    so without a count-in (``--no-warm-up``)."""
    _benchmarks()
    from _songs import to_midi
    from live_timing import (
        at_beat_tempo,
        at_level,
        counted_clip,
        emulated,
        landings,
        ref_beats,
        render,
        score,
        with_tempo_change,
    )
    from live_timing import tapped as taps_of

    from melomotion.live.listen import listen_file

    mid = to_midi(piece, tmp_path)
    if beat_bpm:
        mid = at_beat_tempo(mid, beat_bpm, tmp_path)
    mid, change = with_tempo_change(mid, factor, tmp_path)
    beats, last = ref_beats(mid, piece)
    assert 8.0 < change < last - 8.0
    wav = render(mid, tmp_path)
    emu, wire, drv = emulated(AL5A, 115200)
    finer = {n: ref_beats(mid, piece, per=n)[0] for n in (2, 3)}
    name = piece + (f"@{beat_bpm:g}" if beat_bpm else "")  # the benchmark's, which seeds the taps
    taps = taps_of(name, beats, finer, along=along) if (tapped or along) else None
    start = 0.0 if from_start else 8.0
    if counted:
        start, taps, wav, beats, finer = counted_clip(name, wav, beats, finer)
        change, last = change + start, last + start
    count_in = 4 if counted else 0  # the listener told the count, as the benchmark's
    dance = listen_file(wav, drv, log=log, pace=0, tempo=tempo, taps=taps, count_in=count_in)
    land = landings(dance, AL5A, wire, drv)  # the decoded bytes through the servo model
    assert len(land) == len(dance.sent) and not emu.malformed
    heard = [t for t in land if t >= start]
    grid, level = at_level(beats, heard, finer)
    r = score(land, list(grid), start, change, last)
    print(f"{piece} x{factor:g} at {change:.1f} s, heard live: {r}, level {level}")
    return r, level


def _meets(r, followed=True, hit=0.8, p95=60.0, follow=4):
    """The issue's measure on a clip scored by :func:`_heard_with_tempo_change`: within 30 ms
    mean and 60 ms p95 after the warm-up, on at least ``hit`` of the beats, and (``followed``)
    its tempo change followed within 4 beats. ``p95`` and ``follow``: where a clip falls short
    of the issue's measure by the servo model (its docstring says by how much), the bound it
    is held to: still far from what it was without the rule it tests."""
    if followed:
        assert r["follow"] <= follow
    assert r["mean_ms"] <= 30 and r["p95_ms"] <= p95
    assert r["hit"] >= hit


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize(
    "piece, follow",
    [("verdi/laDonnaEMobile", 4), ("bach/bwv57.8", 9), ("joplin/maple_leaf_rag", 4)],
)
def test_a_tempo_change_of_ten_percent_is_followed_within_four_beats(tmp_path, piece, follow):
    """A corpus piece whose tempo rises by 10 % half-way, heard live: the landings are on the
    score's beats within 8 beats in a row from the 4th beat after the change at the latest, and
    within 30 ms mean and 60 ms p95 after the 8 s warm-up (the issue's measure). BWV 57.8 falls
    short by the servo model: its second move after the change is decided by the servos' whole
    lead (some 110 ms sooner than at the speed limits) and lands 66 ms off, and its eight in a
    row begin at the 9th beat (6.9 / 29.6 ms)."""
    r, level = _heard_with_tempo_change(piece, tmp_path)
    assert level == 1  # the score's beat, not a subdivision or every other beat
    _meets(r, hit=0.9, follow=follow)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_tempo_change_is_followed_where_the_accompaniment_blurs_the_beat(tmp_path):
    """Der Lindenbaum: the piano's even sextuplets sound on the beats and between them alike.
    The 10 % tempo change is followed within 4 beats (with the bass at 0.3 of the observation
    and untempered, it took 21) and the landings are within 30 ms mean, 60 ms p95 after the
    warm-up (with one tracker, the offline one's tempo stiffness, 35 / 249 ms: the
    introduction was danced on the off-beat)."""
    r, level = _heard_with_tempo_change("schubert/Lindenbaum", tmp_path)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_hornpipe_is_danced_on_its_long_notes_not_its_short_ones(tmp_path):
    """The Acrobat's Hornpipe (a fiddle tune in dotted rhythm) with its tempo raised by 10 %
    half-way, heard live: within 30 ms mean and 60 ms p95 after the warm-up, on at least 80 % of
    the beats (the half-bars) and the change followed within 4 beats. Without the long notes'
    accent the robot danced a sixteenth early for seconds at a time (63.6 / 138 ms)."""
    r, level = _heard_with_tempo_change("ryansMammoth/AcrobatsHornpipe", tmp_path)
    assert level in (1 / 2, 1)  # the score's beat or its halves
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize("tune", ["FantasticHornpipe", "OldTanglefootHornpipe", "LockersHornpipe"])
def test_a_hornpipe_whose_short_notes_peak_higher_is_danced_on_its_long_notes(tmp_path, tune):
    """A hornpipe whose rendered short notes the network hears as more beat-like than its long
    ones, with its tempo raised by 10 % half-way, heard live: within 30 / 60 ms on at least
    80 % of the half-bars from the warm-up on. The Fantastic: with a lone long note's accent
    alone (no regular one) the robot danced the short notes for the first half (24.6 / 131
    ms). Old Tanglefoot, where the network takes the short notes for the beat (its activation
    0.9 there, 0.3 at the long notes): with a regular long note's weight alone (no run of
    them) the robot still danced the short notes until 12 s (13.1 / 130 ms). The Locker's,
    where the network hears the short notes as the beat more strongly still (0.9 against
    0.15): with the run's weight alone the robot danced the short notes for half the tune
    (44.3 / 131 ms); with their penalty too but the beat's salience measured by the network
    alone, it landed right but called the beat "not clear" and swayed for 11 s (hit 0.79)."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path)
    assert level in (1 / 2, 1)
    _meets(r, followed=False)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize("tune", ["FijiyamaHornpipe", "NationalGuardsHornpipe"])
def test_a_dotted_hornpipes_tempo_change_is_followed_by_its_pulse_of_long_notes(tmp_path, tune):
    """A dotted hornpipe with its tempo raised by 10 % half-way, heard live: the change is
    followed within 4 beats (the half-bars) and the tune danced within 30 / 60 ms. The
    Fijiyama: right after the change the network's activation peaks on the short notes; with
    long notes regular only at the tempo the tracker heard, none after the change was, and
    the change was followed after 8 beats (7.3 / 27.7 ms). The National Guards: with the
    pulse's long notes weighed but its tempo not told to the tracker, after 15 beats."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path)
    assert level in (1 / 2, 1)
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_2_4_clog_in_sixteenths_is_danced_on_its_beat(tmp_path):
    """Bob Taylor's Clog (2/4, in dotted sixteenths: its long notes, 0.19 s, are shorter than a
    long note on its own) with its tempo raised by 10 % half-way, heard live: within 30 / 60 ms
    of the quarter-note beats on at least 80 % of them from the warm-up on. Without the long
    note that is longer than the one before it, the robot danced the dotted pairs' short notes
    or the off-beat for much of it (32.7 / 156 ms on 0.60 of the beats). By the servo model it
    falls short of the 60 ms p95: 15.2 / 68.0 ms on 0.92 of them, two moves a beat after the
    change landing 150-210 ms early (decided by the servos' whole lead, some 110 ms sooner)."""
    r, level = _heard_with_tempo_change("ryansMammoth/BobTaylorsClog", tmp_path)
    assert level == 1
    _meets(r, followed=False, p95=90.0)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_clogs_tempo_change_is_followed_on_its_dotted_pairs(tmp_path):
    """The Empress Clog (dotted eighths, its short notes 0.125 s) with its tempo raised by 10 %
    half-way, heard live: its long notes are known 0.2 s after their onsets, not 0.25 s, and
    the change is followed within 4 beats (the half-bars), within 30 / 60 ms. Known at 0.25 s,
    it was followed after 6."""
    r, level = _heard_with_tempo_change("ryansMammoth/EmpressClog", tmp_path)
    assert level in (1 / 2, 1)
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_strathspeys_tempo_change_is_heard_in_the_intervals_between_its_onsets(tmp_path):
    """Lady Louden's Strathspey (dotted pairs and Scotch snaps) with its tempo raised by 10 %
    half-way, heard live: the network's activation fades for beats after the change and its
    long notes make no pulse, but the intervals between its onsets show the new tempo, which
    the tracker is told; the change is followed within 4 beats, within 30 / 60 ms. Not told,
    it was followed after 12 beats, at 16.1 / 100.5 ms."""
    r, level = _heard_with_tempo_change("ryansMammoth/LadyLoudensStrathspey", tmp_path)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_strathspeys_new_tempo_is_told_with_its_beat_where_its_onsets_pair(tmp_path):
    """Lord Alexander Gordon's Strathspey with its tempo raised by 10 % half-way, heard live:
    when the new tempo is first told, the tracker, late by the old tempo, still expects the
    beat it has already missed, and the states at the new tempo with a beat where the onsets
    of its pairs fall (one line: every onset has a pitch) are weighed, not those at every
    phase; the change is followed within 4 beats, within 30 / 60 ms. At every phase, it was
    followed after 5 beats, at 11.6 / 68.1 ms."""
    r, level = _heard_with_tempo_change("ryansMammoth/LordAlexanderGordonsStrathspey", tmp_path)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_move_whose_lead_grows_at_the_last_frame_still_lands_on_its_beat(tmp_path):
    """Sandy Buchanan's Strathspey with its tempo raised by 10 % half-way, heard live: a move
    made wider at the frame before it was due (a higher note heard) than the time left allows
    is shortened and lands on its beat, and the change is followed within 4 beats, within
    30 / 60 ms. Timed at the speed limits, the move a beat after the new tempo was caught was
    one (passed over, the change was followed after 6 beats); by the servos' whole lead,
    decided sooner, it no longer is, and the moves shortened are at 2.2 and 8.5 s. The log
    says which moves were shortened, and by how much."""
    from melomotion.live import LiveLog
    from melomotion.live.listen import SHORTEN_MIN

    log = LiveLog()
    r, level = _heard_with_tempo_change("ryansMammoth/SandyBuchanansStrathspey", tmp_path, log)
    assert level == 1
    _meets(r)
    short = [x for x in log.records if x["kind"] == "command" and "shortened" in x]
    assert short and all(SHORTEN_MIN <= x["shortened"] < 1.0 for x in short)
    assert all(x["land"] == pytest.approx(x["beat"], abs=1e-6) for x in short)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_a_clogs_held_notes_leave_its_beat_where_it_was(tmp_path):
    """The Monarch Clog with its tempo lowered by 10 % half-way, heard live: through its notes
    held for a beat and more (44.2-45.2 s), where the network's activation peaks off the
    beat, the tracker keeps its beat, and the clip is within 30 / 60 ms with its change
    followed within 4 beats. Observing the network there (``HELD_BEATS`` infinite), the beats
    after the held note landed up to 175 ms late: 11.9 / 94.4 ms."""
    r, level = _heard_with_tempo_change("ryansMammoth/MonarchClog", tmp_path, factor=0.90)
    assert level == 1 / 2  # every eighth of its 2/4 bars' quarter beats
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize(
    "tune, factor", [("MissStuartsStrathspey", 0.90), ("BelleOfTheKitchenJig", 1.10)]
)
def test_long_notes_four_beats_apart_are_regular_too(tmp_path, tune, factor):
    """Miss Stuart's Strathspey with its tempo lowered by 10 % half-way, and the Belle of the
    Kitchen Jig (at music21's tempo) with its tempo raised by 10 %, heard live: a long note
    four beats after one of the last long notes (two bars of 2/4, a bar of 4/4) is a regular
    one too, and both are within 30 / 60 ms with their change followed within 4 beats. With
    long notes regular only a beat or two apart: 38.9 / 151.3 ms and 20.1 / 65.4 ms (by the
    speed-limit timing). By the servo model Miss Stuart's falls short of the 60 ms p95: 17.1 /
    80.2 ms, its moves decided by the servos' whole lead, some 110 ms sooner."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path, factor=factor)
    assert level == 1
    _meets(r, p95=90.0 if tune == "MissStuartsStrathspey" else 60.0)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize("tune", ["BridalJig", "ComeUnderMyDimityJig"])
def test_a_jig_given_its_tempo_is_danced_on_its_dotted_quarters(tmp_path, tune):
    """A jig at a dance's tempo (its dotted quarter at 116) with its tempo raised by 10 %
    half-way, heard live: running eighths with a long note at a strain's end, nothing for the
    compound meter's rule to go on, so the robot dances the two eighths the network hears (56.0
    / 97.6 ms, the Bridal Jig, and 55.4 / 90.6, Come Under My Dimity, on a third of the beats).
    Given its tempo, 116 (``listen --tempo``), it dances the dotted quarters within 30 / 60 ms,
    its change followed within 4 beats."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path, beat_bpm=116)
    assert level == 1 / 2 and r["hit"] < 0.5  # two eighths
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path, beat_bpm=116, tempo=116.0)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize("tune", ["CaptainHolmesJig", "CastleGardenJig"])
def test_a_jig_tapped_along_is_danced_on_its_beat(tmp_path, tune):
    """A jig at 116 (its tempo raised by 10 % half-way) whose tempo given (``listen --tempo
    116``) keeps the dotted quarter but not its phase: danced an eighth off, on hardly any beat
    (160.7 / 181.9 ms, Captain Holmes'; 159.5 / 177.0, Castle Garden). An operator taps its
    second to fifth beats, 20 ms off (``listen --tap``): the tempo and the phase tapped, it is
    danced within 30 / 60 ms, its change followed within 4 beats."""
    piece = f"ryansMammoth/{tune}"
    r, level = _heard_with_tempo_change(piece, tmp_path, beat_bpm=116, tempo=116.0)
    assert level == 1 and r["hit"] < 0.1  # the dotted quarter, an eighth off
    r, level = _heard_with_tempo_change(piece, tmp_path, beat_bpm=116, tapped=True)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render
def test_a_string_quartet_tapped_along_is_danced_on_its_beat(tmp_path):
    """Mozart's K. 80 (a string quartet; its tempo raised by 10 % half-way): its slow, legato
    attacks do not mark the beat, and heard alone the robot sways with the beat lost, on hardly
    a beat. An operator taps along, every beat, keeping time as people do (20 ms off, late for
    some beats after the change: the benchmark's ``--tapped-along``; ``listen --tap``,
    conducting): the beat is never lost while the taps come, and the robot lands within
    30 / 60 ms on nearly every beat (the tempo change followed after a few more than 4 beats,
    as the operator's taps are: after 9, each move decided by the servos' whole lead, and
    its p95 62.4 ms)."""
    piece = "mozart/k80/movement1"
    r, _level = _heard_with_tempo_change(piece, tmp_path)
    assert r["hit"] < 0.3
    r, level = _heard_with_tempo_change(piece, tmp_path, along=True)
    assert level == 1 and r["follow"] <= 9
    _meets(r, followed=False, hit=0.9, p95=70.0)  # by the servo model 25.0 / 62.4 ms


@pytest.mark.slow  # a render
def test_a_reel_counted_in_is_danced_on_its_beat_from_the_first_note(tmp_path):
    """The All Aboard Reel (its tempo raised by 10 % half-way), one of the 2/4 reels the robot
    dances an eighth off when left to itself (173.6 / 249.6 ms after the warm-up; scored from
    the first note, as here, 145.3 / 249.6), and four taps in the music do not change that.
    Counted in, four beats tapped in a silence before it, 20 ms off (``listen --tap``, the
    benchmark's ``--counted-in``), the taps' tempo and phase carry over the silence and hold:
    within 30 / 60 ms from the first note, the change followed within 4 beats."""
    piece = "ryansMammoth/AllAboardReel"
    r, _level = _heard_with_tempo_change(piece, tmp_path, from_start=True)
    assert r["p95_ms"] > 120
    (tmp_path / "counted").mkdir()
    r, level = _heard_with_tempo_change(piece, tmp_path / "counted", counted=True)
    assert level == 1
    _meets(r)


@pytest.mark.slow  # a render
def test_an_operator_lagging_after_a_tempo_change_does_not_hold_the_robot_back(
    tmp_path, monkeypatch
):
    """Le Petre's Hornpipe, its tempo raised by 10 % half-way, tapped along by an operator who
    keeps time as people do: after the change the taps come late for some beats. From a
    series' fifth tap on, a tap weighs the tracker's states instead of moving its posterior,
    so the music leads where it marks the beat: the robot lands within 30 / 60 ms and follows
    the change within 4 beats. Had every tap moved the posterior (as each did until December
    2026), the robot would dance the operator's lag (p95 over 60 ms)."""
    from melomotion.live import listen

    piece = "ryansMammoth/LePetresHornpipe"
    r, level = _heard_with_tempo_change(piece, tmp_path, along=True)
    assert level == 1
    _meets(r)
    monkeypatch.setattr(listen, "TAP_MOVES", 10**9)
    (tmp_path / "moved").mkdir()
    r, _level = _heard_with_tempo_change(piece, tmp_path / "moved", along=True)
    assert r["p95_ms"] > 60


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize(
    "tune",
    [
        "BattleTheCashJig",
        "BillyORourkesJig",
        "BloomingMeadowsJig",
        pytest.param(
            "BrokenLanternJig",
            marks=pytest.mark.xfail(
                strict=True,
                reason="by the servo model 25.5 / 133.5 ms: two moves decided by the servos' "
                "whole lead, before the change, land 200 ms early on a beat the tracker then "
                "moved (issue 20 is open on it)",
            ),
        ),
    ],
)
def test_a_jig_is_danced_on_its_dotted_quarters_not_on_two_eighths(tmp_path, tune):
    """A jig (6/8) at a dance's tempo, its dotted quarter at 116 bpm, with its tempo raised by
    10 % half-way, heard live: the network hears two eighths as the beat (174 bpm, a level a
    6/8 bar does not have), but the long notes come a dotted quarter apart or two, and the
    robot dances the dotted quarters within 30 / 60 ms with the change followed within 4
    beats. Without the compound meter's rule it danced two eighths all through: 56.2 / 92.7
    ms (Battle the Cash) and 57.2 / 95.5 ms (Billy O'Rourke's) on a third of the beats. With
    the network unheard while every long note on the beat renewed the rule's hold, Blooming
    Meadows drifted late on the long notes alone and followed its change late: 18.0 / 71.8.
    With half the posterior moved by the rule, the Broken Lantern's first move did not hold
    and it danced two eighths for 3 s more: 37.2 / 174.8. By the servo model the Broken
    Lantern falls short of the measure (25.5 / 133.5 ms: its moves decided by the servos'
    whole lead, some 110 ms sooner, two of them land 200 ms early on a beat the tracker moved
    after they had left); the test says so until it is met."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path, beat_bpm=116)
    assert level == 1  # the dotted quarter
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
@pytest.mark.parametrize("tune", ["BarneysGoatJig", "BarneyBrallagansJig", "BattleTheCashJig"])
def test_a_jig_at_music21s_tempo_is_danced_on_its_dotted_quarters(tmp_path, tune):
    """A jig as music21 writes it (a dotted quarter of 80), its tempo raised by 10 % half-way,
    heard live: its eighths (0.25 s) are long notes by ``LONG_NOTE_S``, but an eighth after a
    quarter is not one of the metre's, and the compound meter's rule finds the dotted quarters
    in the quarters: within 30 / 60 ms, its change followed within 4 beats. With the eighths
    counted the rule never fired and the robot danced two eighths all through: 56.9 / 125.6 ms
    (Barney's Goat), 55.7 / 125.6 (Barney Brallagan's). With the held tempo damped as before the
    rule (``METER_DAMP`` at ``TEMPO_DAMP``), Battle the Cash went back to two eighths for a beat
    or two after each hold ended: 31.4 / 249.3 ms."""
    r, level = _heard_with_tempo_change(f"ryansMammoth/{tune}", tmp_path)
    assert level == 1  # the dotted quarter
    _meets(r)


@pytest.mark.slow  # a render, or a song streamed at real-time pace
def test_listen_input_file_logs_beats_moves_and_rests(cli, tmp_path, rag_render):
    import soundfile as sf

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "clip.wav"
    import numpy as np

    sf.write(
        str(clip), np.concatenate([y[: sr * 14], np.zeros((sr * 5,) + y.shape[1:], y.dtype)]), sr
    )
    log = tmp_path / "listen.jsonl"
    code, _out, err = cli(
        "listen",
        "--robot",
        "al5a",
        "--input-file",
        clip,
        "--pace",
        "0",
        "--log",
        log,
        "--idle",
        "breathing",
    )
    assert code == 0, err
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    assert lines[0]["kind"] == "clock"
    cmds = [r for r in lines if r["kind"] == "command"]
    assert len(cmds) > 15
    assert all(
        r["t"] <= r["beat"] and r["land"] == pytest.approx(r["beat"], abs=0.06) for r in cmds[5:]
    )
    assert any(r["kind"] == "rest" and r["t"] > 14 for r in lines)  # the silence at the end
    moved = [r for r in lines if r["kind"] == "beat" and r["moved"]]
    assert len(moved) == len(cmds)  # every move is for a beat the log names
    summary = next(line for line in err.splitlines() if line.startswith("heard:"))
    assert f"{len(cmds)} moves" in summary and " onsets (" in summary
    rest = next(r["t"] for r in lines if r["kind"] == "rest" and r["t"] > 14)
    breaths = [r for r in lines if r["kind"] == "breath"]  # --idle breathing, in the silence
    assert len(breaths) >= 10 and all(r["t"] > rest for r in breaths)
    assert f"{len(breaths)} breaths at rest" in summary
    # the level said: the power of the loudest 40 frames (0.8 s) of the last 8 s, 11-19 s
    hop = sr // 50
    tail = y[sr * 11 : sr * 14].astype(np.float64)
    powers = sorted(np.mean(tail[a : a + hop] ** 2) for a in range(0, len(tail) - hop, hop))
    level = 10 * np.log10(np.mean(powers[-40:]))
    said = next(line for line in err.splitlines() if line.startswith("input level"))
    heard_at = float(said.split()[2])
    assert abs(heard_at - level) <= 1.0 and "warning: the input is quiet" not in err, said
    # and as it happened, each with its time on the log's clock: the rest in the silence
    told = [line.split() for line in err.splitlines() if line.strip()[:1].isdigit()]
    rests = [float(w[0]) for w in told if w[2:3] == ["rest:"]]
    assert rests and rests[-1] == pytest.approx(rest, abs=0.05), err
    assert "silence: the robot rests at home" in err

    # the same, 30 dB quieter (a sound card's gain set too low): said, with what to do, as
    # soon as 3 s of it are heard, and again at the end
    sf.write(str(clip), y[: sr * 6] * 10 ** (-30 / 20), sr)
    code, _out, err = cli("listen", "--robot", "al5a", "--input-file", clip, "--pace", "0")
    assert code == 0, err
    assert "warning: the input is quiet" in err and "raise the sound card's input gain" in err
    live = next(line for line in err.splitlines() if "quiet so far" in line)
    assert float(live.split()[0]) == pytest.approx(3.0, abs=0.1), live
    lines = err.splitlines()
    assert lines.index(live) < next(i for i, x in enumerate(lines) if x.startswith("heard:"))


@pytest.mark.slow  # a render
def test_the_listen_panels_status_is_kept_as_it_is_written_not_walked(tmp_path, rag_render):
    """The studio's Listen panel (:class:`melomotion.studio.drive.PanelLog`): its status comes
    from figures kept up to date as the listener writes each record, so it costs the same an
    hour into a show as at its start, and the records are not kept. Those figures are the ones a
    walk over every record gives: moves, onsets, sways and taps counted, the last nine moves'
    beats, the pose they left, the tempo tapped, the last pitch and the last five things said."""
    import numpy as np
    import soundfile as sf

    from melomotion.live.listen import listen_file
    from melomotion.studio.drive import PanelLog

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "clip.wav"  # 20 s of the rag, 2 s of silence (a rest), 6 s more
    gap = np.zeros((2 * sr,) + y.shape[1:], y.dtype)
    sf.write(str(clip), np.concatenate([y[: 20 * sr], gap, y[20 * sr : 26 * sr]]), sr)
    taps = [3.0, 3.5, 4.0, 4.5, 5.0]
    emu, drv = _ssc32()
    drv.open()
    log = PanelLog(AL5A.home, keep=True)
    listen_file(clip, drv, log=log, pace=0, taps=taps)
    records = log.records
    got = log.summary()
    moves = [r for r in records if r["kind"] == "command"]
    pose = dict(AL5A.home)
    for r in moves:
        pose.update(r["targets"])
    said = [r for r in records if r["kind"] in ("rest", "beat_lost", "beat_found")]
    assert len(moves) > 30 and any(r["kind"] == "rest" for r in said)
    assert got["counts"]["command"] == len(moves)
    assert got["counts"]["onset"] == sum(r["kind"] == "onset" for r in records) > 30
    assert got["counts"]["tap"] == len(taps)
    assert got["beats"] == [r["beat"] for r in moves][-9:]
    assert got["pose"] == pose != dict(AL5A.home)
    assert got["tapped_bpm"] == [r["bpm"] for r in records if "bpm" in r and r["kind"] == "tap"][-1]
    assert got["pitch"] == [r["pitch"] for r in records if r["kind"] == "pitch"][-1]
    assert [x["kind"] for x in got["said"]] == [r["kind"] for r in said][-5:]
    assert not PanelLog(AL5A.home).keep  # the panel's own keeps no records


@pytest.mark.slow  # a song streamed at real-time pace
def test_listen_tap_takes_the_beat_from_the_enter_key(tmp_path, rag_render):
    """``listen --tap``: each line typed (Enter) is a beat tapped at the moment it arrives, on
    the input clock; from the second, the log says the tempo tapped (four taps half a second
    apart: 120 bpm), and the robot keeps dancing."""
    import subprocess
    import sys

    import soundfile as sf

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "clip.wav"
    sf.write(str(clip), y[: sr * 7], sr)
    log = tmp_path / "listen.jsonl"
    cmd = [sys.executable, "-m", "melomotion", "listen", "--robot", "al5a"]
    cmd += ["--input-file", str(clip), "--tap", "--log", str(log)]
    proc = subprocess.Popen(
        cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        said = []
        while not any(line.startswith("listening:") for line in said):
            said.append(proc.stderr.readline())
            assert said[-1], said  # it said what it listens to before it listens
        assert any("press Enter on the beat" in line for line in said), said
        time.sleep(2.0)
        for _ in range(4):
            proc.stdin.write("\n")
            proc.stdin.flush()
            time.sleep(0.5)
        _out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    taps = [r for r in lines if r["kind"] == "tap"]
    assert len(taps) == 4 and "bpm" not in taps[0]
    assert all(110 <= r["bpm"] <= 130 for r in taps[1:]), taps
    assert all(0.4 <= b["t"] - a["t"] <= 0.6 for a, b in zip(taps, taps[1:], strict=False))
    assert 1.5 <= taps[0]["t"] <= 4.0  # on the clip's clock, two seconds or so in
    cmds = [r for r in lines if r["kind"] == "command"]
    assert sum(r["t"] > taps[-1]["t"] for r in cmds) >= 3  # dancing after the taps


@pytest.mark.slow  # a song streamed at real-time pace
def test_listen_osc_taps_from_a_desk_and_stop_ends_it(tmp_path, rag_render):
    """``listen --input-file --osc``: a desk's ``/melomotion/tap`` is a beat tapped at the
    moment it arrives (four, half a second apart: 120 bpm from the second); its
    ``/melomotion/stop`` ends the listening before the clip does, the robot home, exit 0."""
    import socket
    import subprocess
    import sys

    import soundfile as sf
    from pythonosc.udp_client import SimpleUDPClient

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "clip.wav"
    sf.write(str(clip), y[: sr * 15], sr)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:  # a free UDP port
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    log = tmp_path / "listen.jsonl"
    cmd = [sys.executable, "-m", "melomotion", "listen", "--robot", "al5a"]
    cmd += ["--input-file", str(clip), "--osc", f"127.0.0.1:{port}", "--log", str(log)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        said = []
        while not any(line.startswith("listening:") for line in said):
            said.append(proc.stderr.readline())
            assert said[-1], said
        assert any(f"/melomotion/tap (a beat), /stop, /home on 127.0.0.1:{port}" in x for x in said)
        client = SimpleUDPClient("127.0.0.1", port)
        time.sleep(2.0)
        for _ in range(4):
            client.send_message("/melomotion/tap", [])
            time.sleep(0.5)
        time.sleep(1.0)
        client.send_message("/melomotion/stop", [])
        _out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "the robot is home" in err
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    taps = [r for r in lines if r["kind"] == "tap"]
    assert len(taps) == 4 and "bpm" not in taps[0]
    assert all(110 <= r["bpm"] <= 130 for r in taps[1:]), taps
    stops = [r for r in lines if r["kind"] == "stop"]
    assert len(stops) == 1 and stops[0]["t"] > taps[-1]["t"]
    assert max(r["t"] for r in lines[1:]) < 12.0  # ended by the desk, not by the clip's end


@pytest.mark.slow  # a song streamed at real-time pace
def test_listen_tap_midi_takes_the_beat_from_a_pad(cli, tmp_path, rag_render, monkeypatch):
    """``listen --input-file --tap-midi PORT``: the port opened by name (here an in-process
    one: this machine has no MIDI), each pad hit a beat tapped at its arrival, on the clip's
    clock; from the second, the log says the tempo tapped (four hits half a second apart)."""
    import soundfile as sf

    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    clip = tmp_path / "clip.wav"
    sf.write(str(clip), y[: sr * 6], sr)
    port, opened = QueuePort(), []
    monkeypatch.setattr(mido, "open_input", lambda name: opened.append(name) or port)
    log = tmp_path / "listen.jsonl"

    def pad():  # once listening has begun (the log's clock line), four hits
        deadline = time.monotonic() + 30
        while not (log.is_file() and log.read_text()) and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(1.5)
        for _ in range(4):
            port.send(mido.Message("note_on", note=38, velocity=110))
            time.sleep(0.5)

    hits = threading.Thread(target=pad, daemon=True)
    hits.start()
    code, _out, err = cli(
        "listen", "--robot", "al5a", "--input-file", clip, "--tap-midi", "Pad", "--log", log
    )
    hits.join(timeout=5)
    assert code == 0, err
    assert opened == ["Pad"] and "each note or pedal press on MIDI input Pad" in err
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    taps = [r for r in lines if r["kind"] == "tap"]
    assert len(taps) == 4 and "bpm" not in taps[0]
    assert all(110 <= r["bpm"] <= 130 for r in taps[1:]), taps
    assert all(0.4 <= b["t"] - a["t"] <= 0.6 for a, b in zip(taps, taps[1:], strict=False))


def test_live_onsets_and_pitch_of_a_melody_follow_the_score(tmp_path):
    """A chorale's soprano line (music21's corpus), rendered with FluidSynth and streamed
    through the live path: the onsets found with no look-ahead match the score's note starts,
    the pitch read after each onset is the score's note, and the log says them all, with the
    beats, on the clip's clock."""
    import warnings

    import mir_eval
    import numpy as np
    from music21 import corpus

    from melomotion.live.listen import listen_file
    from melomotion.music import read_song

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        corpus.parse("bach/bwv66.6").parts[0].write("midi", fp=str(tmp_path / "soprano.mid"))
    wav = _fluidsynth(tmp_path / "soprano.mid", tmp_path / "soprano.wav")
    notes = [n for t in read_song(tmp_path / "soprano.mid").tracks for n in t.notes]
    starts = np.unique(np.round([n.start_s for n in notes], 3))
    emu, drv = _ssc32()
    drv.open()
    log_path = tmp_path / "live.jsonl"
    log = LiveLog(log_path)
    try:
        dance = listen_file(wav, drv, pace=0, log=log)
    finally:
        log.close()
    found = np.asarray([t for t, _v in dance.onsets])
    f, _p, _r = mir_eval.onset.f_measure(starts, found[found <= starts[-1] + 0.1], window=0.05)
    print(f"live onsets on the soprano line: F {f:.3f} ({len(found)} found, {len(starts)} notes)")
    assert f >= 0.8
    # each onset's pitch against the note sounding there (repeated notes share a pitch)
    by_start = {round(n.start_s, 3): n.pitch for n in notes}
    right = total = 0
    for t, midi in dance.melody:
        k = int(np.argmin(np.abs(starts - t)))
        if abs(starts[k] - t) <= 0.05:
            total += 1
            right += abs(midi - by_start[starts[k]]) <= 0.5
    assert total >= 0.7 * len(starts) and right >= 0.9 * total
    lines = [json.loads(x) for x in log_path.read_text().splitlines()]
    kinds = {r["kind"] for r in lines}
    assert {"clock", "onset", "pitch", "beat", "command"} <= kinds
    onsets = [r for r in lines if r["kind"] == "onset"]
    # said when it could be known: after the onset by at most the stated latency and a frame
    assert all(0 <= r["known"] - r["t"] <= 0.032 + 0.021 for r in onsets)
    beats = [r for r in lines if r["kind"] == "beat"]
    assert beats and all(60 <= r["bpm"] <= 220 for r in beats[4:])


def _ringing(notes, rt60: float = 1.0):
    """Harmonic notes (``(start s, end s, MIDI pitch)``, six partials each), each ringing on
    after its end and dying away 60 dB in ``rt60`` s (as a hall rings, or a piano's sustain),
    at the listener's rate, peaking at -14 dBFS."""
    import numpy as np

    from melomotion.live import listen

    sr = listen.bm.SR
    total = int((max(end for _s, end, _p in notes) + 1.0) * sr)
    y = np.zeros(total)
    for start, end, p in notes:
        a = int(start * sr)
        t = np.arange(total - a) / sr
        hz = 440.0 * 2 ** ((p - 69) / 12)
        x = sum(np.sin(2 * np.pi * k * hz * t + k) / k for k in range(1, 7))
        decay = 10 ** (-3 * np.maximum(t - (end - start), 0.0) / rt60)
        y[a:] += x * np.minimum(1.0, t / 0.01) * decay
    return (0.2 * y / np.max(np.abs(y))).astype(np.float32)


def test_a_note_ringing_under_the_next_is_cancelled_to_hear_the_next():
    """A4 rings under E4 (a hall's reverberation, a piano's sustain): YIN on the frames finds
    their common undertone, A2 (110 Hz, of which both are partials), in every frame its pitch is read in;
    with A4 cancelled (the frame less itself delayed by A4's period, de Cheveigne's
    cancellation model) it finds E4 to 10 cents in each. A note cancelled at its own pitch
    leaves no pitch, and a frame no longer kept has none."""
    import math

    from melomotion.live import listen

    stream = listen.BeatStream()
    stream.push(_ringing([(0.0, 0.5, 69), (0.5, 1.0, 64)])[: int(1.0 * listen.bm.SR)])
    onset = int(0.5 * listen.bm.FPS)

    def cents(hz, midi):
        return 1200 * abs(math.log2(hz / (440.0 * 2 ** ((midi - 69) / 12))))

    for f in range(onset, onset + listen.PITCH_FRAMES + 1):  # where the onset's pitch is read
        assert stream.pitch[f] > 0 and cents(stream.pitch[f], 45) < 10  # YIN alone: A2
        assert cents(stream.pitch_under(f, 440.0), 64) < 10
    assert cents(stream.pitch[onset - 5], 69) < 10  # before E4: A4 alone
    assert stream.pitch_under(onset - 5, 440.0) == 0.0  # A4 less A4: nothing clear
    assert stream.pitch_under(0, 440.0) == 0.0  # long gone (PITCH_KEEP frames are kept)
    assert stream.pitch_under(onset + 5, 0.0) == 0.0


def test_a_ringing_lines_pitches_are_heard(monkeypatch):
    """A melody of 64 notes, each ringing 1 s under the ones after it: with the note before
    cancelled (:meth:`LiveDance._ringing`) over 75 % of the onsets have their note's pitch,
    where YIN on the frames alone gives it to under half."""
    import numpy as np

    from melomotion.live import listen

    rng = np.random.default_rng(0)
    scale = [62, 64, 66, 67, 69, 71, 73, 74, 76, 78, 79, 81]  # D major
    i, pitches = 5, []
    for _ in range(64):  # by steps and leaps of up to a fourth
        i = int(np.clip(i + rng.choice([-3, -2, -1, 1, 2, 3]), 0, len(scale) - 1))
        pitches.append(scale[i])
    y = _ringing([(0.25 * k, 0.25 * (k + 1), p) for k, p in enumerate(pitches)])

    def right(dance):
        return sum(
            abs(t - 0.25 * round(t / 0.25)) <= 0.05
            and round(t / 0.25) < len(pitches)
            and abs(midi - pitches[round(t / 0.25)]) <= 0.5
            for t, midi in dance.melody
        )

    dance, _log, _emu = _listened(y)
    assert len(dance.onsets) >= 60
    heard = right(dance)
    monkeypatch.setattr(listen, "RING_OWN", 10**6)  # never cancelled: YIN alone
    alone = right(_listened(y)[0])
    print(f"a ringing line: {heard} of 64 pitches right, YIN alone {alone}")
    assert heard >= 0.75 * 64 and alone < 0.5 * 64


@pytest.mark.slow  # renders
def test_a_tune_in_a_hall_keeps_its_pitches_and_a_quartet_is_not_made_one_line(
    tmp_path, monkeypatch
):
    """A hornpipe (Ryan's Mammoth, music21's corpus; nothing was chosen on it) rendered with
    FluidSynth, dry and through the benchmark's hall (reverberation falling 60 dB in 1 s, as
    loud as the direct sound): each onset's pitch is its note's for over 90 % of the onsets dry
    and 70 % in the hall, where YIN alone gives 69 % and 49 % (the piano's notes ring under the
    next, dry too). A string quartet (the first 45 s of Mozart's K. 80) has no more onsets
    with a pitch than YIN alone gives it: one line is not heard in its frames, so no note is
    cancelled; without that gate the voices left would give twice as many."""
    import numpy as np
    import soundfile as sf

    from melomotion.live import listen
    from melomotion.music import read_song

    _benchmarks()
    from _songs import to_midi
    from live_timing import render, through_room

    mid = to_midi("ryansMammoth/AldridgesHornpipe", tmp_path)
    y, sr = sf.read(str(_fluidsynth(mid, tmp_path / "hornpipe.wav")), dtype="float32")
    y = (y.mean(1) if y.ndim > 1 else y)[: 40 * sr]
    notes = [n for t in read_song(mid).tracks for n in t.notes]
    starts = np.array([n.start_s for n in notes])
    pitch = np.array([n.pitch for n in notes])

    def right(dance):  # onsets within 50 ms of a note's start, with that note's pitch
        t, m = np.array(list(dance.melody)).T
        k = np.argmin(np.abs(starts[None, :] - t[:, None]), 1)
        return int(np.sum((np.abs(starts[k] - t) <= 0.05) & (np.abs(m - pitch[k]) <= 0.5)))

    hall = np.asarray(through_room(y, sr, 1.0, 0.0, 30.0), np.float32)
    for clip, least, alone_below in ((y, 0.9, 0.75), (hall, 0.7, 0.6)):
        monkeypatch.undo()
        dance = _listened(clip)[0]
        heard, onsets = right(dance), len(dance.onsets)
        monkeypatch.setattr(listen, "RING_OWN", 10**6)  # never cancelled: YIN alone
        alone = right(_listened(clip)[0])
        print(f"{heard} of {onsets} onsets with their note's pitch, YIN alone {alone}")
        assert heard >= least * onsets and alone < alone_below * onsets

    monkeypatch.undo()
    y, sr = sf.read(
        str(render(to_midi("mozart/k80/movement1", tmp_path), tmp_path)), dtype="float32"
    )
    y = (y.mean(1) if y.ndim > 1 else y)[: 45 * sr]
    pitched = []
    for ring_own in (listen.RING_OWN, 10**6, 0):  # as it is; never cancelled; no gate
        monkeypatch.setattr(listen, "RING_OWN", ring_own)
        pitched.append(len(_listened(y)[0].melody))
    print(f"K. 80: {pitched} onsets with a pitch (as it is, YIN alone, no gate)")
    assert pitched[0] == pitched[1] and pitched[2] >= 1.5 * pitched[1]


# ---- following a DAW's clock -------------------------------------------------------------------


def _follow(f, clocks: int, period: float, now: float, step_ms: int = 1) -> float:
    """Feed ``f`` ``clocks`` clocks ``period`` apart from ``now``, woken every ``step_ms`` between
    them as :func:`follow_clock` is; the time of the last clock."""
    for k in range(clocks):
        t = now + k * period
        f.handle(mido.Message("clock"), t)
        for ms in range(step_ms, int(period * 1000) + 1, step_ms):
            f.tick(t + ms / 1000)
            assert 0 <= f.wait(t + ms / 1000) <= 0.05
    return now + (clocks - 1) * period


def test_a_performance_follows_midi_clock_tempo_and_song_position():
    from melomotion.live import ClockFollower
    from melomotion.show import plan_show

    cues = tuple(
        Cue(0.5 * k, {"base": 8.0 if k == 8 else 10.0 if k % 2 else -10.0}, speed=60.0)
        for k in range(1, 13)
    )
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 6.5})
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    f = ClockFollower(perf, drv, bpm=120.0, log=log)
    period = 60 / 132 / 24  # the DAW runs 10 % faster than the performance was made
    f.handle(mido.Message("start"), 0.0)
    first = 0.004  # the first clock after start is beat 0 (MIDI 1.0), each after it a 24th
    f.handle(mido.Message("clock"), first)
    assert f.position == 0.0
    now = _follow(f, 24 * 4, period, first + period)  # four beats more
    assert f.position == pytest.approx(4 * 0.5)
    assert f.rate() == pytest.approx(1.1, rel=1e-3)
    # the bytes are play's, frame for frame: the cue's own speed (60 deg/s), not the limit's
    played = plan_show(perf, lambda: _ssc32()[1]).dispatches
    wrote = [data for data, got in drv._serial.frames if got]
    assert len(wrote) == len(f.sent) == 4 and wrote == [d.data for d in played[:4]]
    # each frame leaves its lead (travel at 60 deg/s, the wire's time) before the DAW plays its
    # note, 0.5 k / 1.1 s after the first clock, to the millisecond it is woken at
    assert [i for _t, i in f.sent] == [0, 1, 2, 3]
    for (t, i), d in zip(f.sent, played, strict=False):
        step = abs(cues[i].targets["base"] - (cues[i - 1].targets["base"] if i else 0.0))
        travel = step / 60 + 60 / AL5A.joint("base").max_accel_dps2  # the trapezoid's time
        assert d.cue == i and d.lead == pytest.approx(travel + d.tx, abs=0.002)
        due = first + d.cue_t / 1.1 - d.lead
        assert due - 0.0005 <= t <= due + 0.0015, (i, t, due)
    assert _degrees(AL5A, emu)["base"] == pytest.approx(cues[3].targets["base"], abs=0.3)
    # stop holds; a song position jump to beat 9 (36 sixteenths) skips to the cue at 4.5 s
    # (+10), its move planned again from where the robot is (-10): play's frame for it moves
    # the 2 degrees from the cue before (+8) in its group time, which over these 20 degrees is
    # faster than the speed limit
    f.handle(mido.Message("stop"), now)
    n = len(f.sent)
    f.handle(mido.Message("clock"), now + period)
    assert len(f.sent) == n
    f.handle(mido.Message("songpos", pos=36), now)
    f.handle(mido.Message("continue"), now + 1.0)
    _follow(f, 24, period, now + 1.0 + period)
    assert f.sent[n][1] == 8 and cues[8].t == pytest.approx(4.5)

    def group_s(data):
        return int(re.search(rb"T(\d+)", data).group(1)) / 1000

    data = [d for d, got in drv._serial.frames if got][n]
    limit = AL5A.joint("base").max_speed_dps
    assert 20 / group_s(data) <= limit  # late (it leaves at the jump), within the limit
    assert 20 / group_s(played[8].data) > limit  # what the jump would have sent unplanned
    assert _degrees(AL5A, emu)["base"] == pytest.approx(
        cues[f.sent[-1][1]].targets["base"], abs=0.3
    )
    kinds = [r["kind"] for r in log.records]
    assert {"start", "stop", "songpos", "continue", "command"} <= set(kinds)


def test_a_daw_looping_while_it_plays_is_followed_into_the_loop():
    """A DAW in loop (cycle) mode sends a song position between two clocks while it plays, no
    stop or continue: the next clock is the new position. The show is planned again from there
    at once, so the loop's moves are sent again, each its lead before the DAW plays its note,
    none before the move on its way at the jump has landed, every one within the speed limit.
    (Before, the jump was kept for a ``continue`` that never came: the robot stood still until
    the song came back to where it had been.)"""
    from melomotion.live import ClockFollower

    cues = tuple(Cue(0.5 * k, {"base": 10.0 if k % 2 else -10.0}, speed=60.0) for k in range(1, 13))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 6.5})
    emu, drv = _ssc32()
    drv.open()
    log = LiveLog()
    f = ClockFollower(perf, drv, bpm=120.0, log=log)
    period = 60 / 120 / 24
    f.handle(mido.Message("start"), 0.0)
    first = 0.004
    now = _follow(f, 24 * 3 + 12 + 1, period, first)  # to 1.75 s: cue 3 (2.0 s) on its way
    n = len(f.sent)
    assert [i for _t, i in f.sent] == [0, 1, 2, 3]
    lands = f.sent[-1][0] + [d for d in f.dispatches if d.cue == 3][-1].lead
    assert lands > now + period  # the move to cue 3 is on its way at the jump
    f.handle(mido.Message("songpos", pos=2), now + 0.001)  # back to beat 0.5 (0.25 s)
    jump = now + period  # the next clock: the loop's start
    f.handle(mido.Message("clock"), jump)
    assert f.position == pytest.approx(0.25)
    _follow(f, 24 * 3, period, jump + period)
    again = f.sent[n:]
    assert {1, 2, 3} <= {i for _t, i in again}  # the loop's moves, sent again
    assert again[0][0] >= lands - 0.001  # none before the move on its way has landed
    planned = {d.cue: d for d in f.dispatches}
    for t, i in again:
        d = planned[i]
        due = jump + (d.cue_t - 0.25) - d.lead
        if due > lands:
            assert due - 0.0005 <= t <= due + 0.0015, (i, t, due)
    limit = AL5A.joint("base").max_speed_dps
    frames = [data for data, got in drv._serial.frames if got]
    at = cues[3].targets["base"]
    for data in frames[n:]:
        target = float(_degrees_of(data))
        group = int(re.search(rb"T(\d+)", data).group(1)) / 1000
        assert abs(target - at) / group <= limit * 1.01
        at = target
    kinds = [r["kind"] for r in log.records]
    assert "songpos" in kinds and "continue" not in kinds


def _degrees_of(data: bytes) -> float:
    """The AL5A base's target in an SSC-32 group move, in degrees (its calibration)."""
    cal = AL5A.joint("base").controllers["ssc32"]
    return cal.to_degrees(int(re.search(rb"#%dP(\d+)" % cal.channel, data).group(1)))


def test_a_ramp_controller_following_a_faster_daw_never_steps_faster_than_planned():
    """The ASC16 takes no speed: a move is a ramp of set-points, each a step the speed limit
    allows in the frame's time. A DAW 10 % faster brings the notes closer: until a beat of its
    clocks is measured the frames are play's, byte for byte; then the rest is planned again at
    the DAW's tempo, between two moves. A move's frames never come closer together than
    planned, the rest between two moves shrinks to one frame's time at most, and every step the
    emulator decoded is within what the speed limit allows in the wall time between frames."""
    from melomotion.drivers.base import GATE_SLACK
    from melomotion.drivers.emulators.protocols import ASC16Emulator
    from melomotion.live import ClockFollower
    from melomotion.show import plan_show

    cues = tuple(Cue(0.5 * k, {"base": 25.0 if k % 2 else -25.0}) for k in range(1, 9))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 4.5})
    drv = get_driver("asc16")(AL5A, serial=Wire(ASC16Emulator(AL5A)))
    drv.open()
    log = LiveLog()
    f = ClockFollower(perf, drv, bpm=120.0, log=log)
    played = plan_show(perf, lambda: get_driver("asc16")(AL5A, serial=object())).dispatches
    assert len(played) > 2 * len(cues)  # ramps: several frames a move
    f.handle(mido.Message("start"), 0.0)
    _follow(f, 24 * 9, 60 / 132 / 24, 0.0)
    kinds = [r["kind"] for r in log.records]
    assert kinds.count("replan") == 1
    before = kinds[: kinds.index("replan")].count("command")
    frames = [(data, got) for data, got in drv._serial.frames if got]
    assert 0 < before < len(frames)
    assert [data for data, _got in frames[:before]] == [d.data for d in played[:before]]
    # every decoded step within what the limit allows in the wall time since the frame before
    j = AL5A.joint("base")
    cal = j.controllers["asc16"]
    stop = j.max_speed_dps**2 / (2 * j.max_accel_dps2)  # the gate's allowance (drivers.base)
    times = [t for t, _i in f.sent]
    degrees = [cal.to_degrees(got[-1][1]) for _data, got in frames]
    for k in range(1, len(frames)):
        room = j.max_speed_dps * (times[k] - times[k - 1]) * GATE_SLACK + 0.5 + stop
        assert abs(degrees[k] - degrees[k - 1]) <= room + 1e-6, k
    # and the moves land on the DAW's notes: each cue's last frame leaves its lead before it
    last = {i: t for t, i in f.sent}
    late = [last[d.cue] - (d.cue_t / 1.1 - d.lead) for d in f.dispatches if d.final]
    assert late and max(late) < 0.06 and sorted(late)[len(late) // 2] < 0.0015, late
    assert degrees[-1] == pytest.approx(cues[-1].targets["base"], abs=0.1)


@pytest.mark.parametrize(
    "robot_name, ctrl, baud",
    [
        ("al5a", "ssc32", 9600),
        ("al5a", "ssc32", 115200),
        ("al5a", "asc16", 9600),
        ("al5a", "maestro", 9600),
        ("al5a", "maestro", 115200),
        ("examples/robots/dxl_arm.yaml", "dynamixel", 57600),
        ("examples/robots/dxl_arm.yaml", "dynamixel", 1000000),
    ],
)
def test_a_live_move_lands_when_the_listener_says_whatever_the_baud(
    robot_name, ctrl, baud, rag_render, tmp_path
):
    """The listener leaves a move its travel, the wire's time and the latency before its beat;
    the wire's time is the frame's own bytes (``Capabilities.tx_expected``), not the bound the
    wire is budgeted by. Through the servo model, the emulator's decoded bytes, each on the wire
    for its own length (as the benchmark times them), land every move of 20 s of the rag when
    the listener says, 1-3 ms after (the servo trails a frame), at 9600 baud as at 115200. By
    the bound they took effect, and landed, 4-6 ms early at 9600 (SSC-32 group moves of four
    joints: 33 bytes, budgeted 39; ASC16 frames 3 bytes a joint, budgeted 5), and on a Maestro,
    which is told a channel's speed only where it changes (a move at the limits: its targets
    alone, half the bound), 17 ms early at 9600 and 1.4 ms at 115200; on a Dynamixel bus (the
    example X-series arm: goals alone, 34 bytes, budgeted 72) 4-6 ms early at its default
    57600."""
    import numpy as np
    import soundfile as sf

    from melomotion.live.listen import listen_file

    _benchmarks()
    import live_timing

    robot = load_robot(robot_name)
    y, sr = sf.read(str(rag_render[0]), dtype="float32")
    sf.write(str(tmp_path / "rag20.wav"), y[: 20 * sr], sr)
    _emu, wire, drv = live_timing.emulated(robot, baud, ctrl)
    assert drv.baud == baud
    dance = listen_file(tmp_path / "rag20.wav", drv, pace=0)
    land = live_timing.landings(dance, robot, wire, drv)
    assert len(land) == len(dance.sent) >= 20
    off = (np.asarray(land) - np.asarray([c.land for c in dance.sent])) * 1e3
    print(f"{ctrl} at {baud}: landing - listener's land, ms: {np.percentile(off, [0, 50, 100])}")
    assert 0.0 <= float(np.median(off)) <= 3.0, off
    assert float(np.min(off)) >= -1.0 and float(np.max(off)) <= 5.0, off


@pytest.mark.parametrize("robot_name, ctrl", [("al5a", "asc16"), ("khr1", "rcb1")])
def test_listening_on_a_ramp_controller_sends_each_move_as_a_ramp(
    robot_name, ctrl, rag_render, tmp_path
):
    """The ASC16 and the RCB-1 take no speed: ``play`` sends a move there as a ramp of frames
    along its trapezoid, and now the listener does too. Listening to 30 s of the rag, no frame
    steps a joint further than its speed limit allows in one ramp period (plus the stopping
    distance by which a ramp's frames lead the servo); before, each move was one frame (on BWV 66.6's
    render, steps of up to 44 degrees) that the servo ran at its own speed. Each move's frames are the ones play's
    plan makes for that move from that pose, leaving when the plan says. Through the servo
    model the decoded frames land every move when the listener says it lands, acceleration
    included: 1-3 ms after on the ASC16 (a frame holds for its period), 0-6 ms after on the
    RCB-1 (its frames' whole degrees rounded toward the target: to the nearest, its moves
    landed up to 22 ms after, a period, median 5 ms). A move's frames never
    leave before the move in flight has landed, and the log says each move's frames."""
    import numpy as np
    import soundfile as sf

    from melomotion.drivers.emulators import EMULATORS
    from melomotion.live.listen import listen_file
    from melomotion.motion import follow
    from melomotion.motion.commanded import Resume, SetPoint, move_ramp, plan_commands

    robot = load_robot(robot_name)
    path, _beats = rag_render
    y, sr = sf.read(str(path), dtype="float32")
    sf.write(str(tmp_path / "rag30.wav"), y[: 30 * sr], sr)
    emu = EMULATORS[ctrl](robot)
    drv = get_driver(ctrl)(robot, serial=Wire(emu))
    drv.open()
    times = []
    write = drv.write

    def timed(data, at=None):
        times.append(at)
        return write(data, at)

    drv.write = timed
    skip = len(drv._serial.frames)  # the set-up's
    log = LiveLog()
    dance = listen_file(tmp_path / "rag30.wav", drv, pace=0, log=log)
    said = [r for r in log.records if r["kind"] == "command"]
    assert [(r["bytes"], r["frames"] > 1) for r in said] == [
        (len(c.data), True) for c in dance.sent
    ]
    caps = drv.capabilities()
    frames = drv._serial.frames[skip:]
    assert len(dance.sent) > 40 and len(frames) > 4 * len(dance.sent)  # ramps
    last: dict[str, float] = dict(robot.home)
    sps = []
    got_frames = _ramp_frames(robot, ctrl, drv, frames, dance.joints)
    for at, (data, _r), got in zip(times, frames, got_frames, strict=True):
        targets = {n: d for n, d in got.items() if d != last[n] or n in dance.sent[0].targets}
        last.update(got)
        t = at + drv.transmit_time(len(data)) + caps.latency  # its own bytes on the wire
        sps.append(SetPoint(t, targets, None, None, -1, False, t))
    # through the servo model: each move's frames are its bytes, the last carries its targets
    cues, k, i = [], 0, 0
    first: list[bytes] = []  # each move's first frame
    while i < len(frames) and k < len(dance.sent):
        c = dance.sent[k]
        if abs(times[i] - c.send) > 1e-9 or not c.data.startswith(frames[i][0]):
            i += 1  # a write of its own (the set-up, a sway, the way home)
            continue
        first.append(frames[i][0])
        got = b""
        while got != c.data:
            got += frames[i][0]
            i += 1
        sp = sps[i - 1]
        sps[i - 1] = SetPoint(sp.t, sp.targets, None, None, len(cues), True, sp.t)
        # on the targets as the controller received them (its own rounding)
        cues.append((c, Cue(c.send, {n: sp.targets[n] for n in c.targets})))
        k += 1
    assert k == len(dance.sent)
    perf = Performance(
        robot, "dance", "expressive", tuple(q for _c, q in cues), {"duration_s": 32.0}
    )
    arrivals: dict[int, list] = {}
    for r in follow(perf, sps, rate=1000.0).report.reaches:
        arrivals.setdefault(r.cue, []).append(r.arrival)
    off = [
        cues[i][0].send + max(a) - cues[i][0].land
        for i, a in sorted(arrivals.items())
        if None not in a
    ]
    assert len(off) >= 0.9 * len(cues)
    # a frame holds for its period: the servo trails the profile by a few milliseconds; on the
    # RCB-1, whose positions are whole units, a little more (its frames round toward the target)
    late_ms = (3, 5) if ctrl == "asc16" else (3, 8)
    assert float(np.median(np.abs(off))) * 1e3 <= late_ms[0], off
    assert float(np.max(np.abs(off))) * 1e3 <= late_ms[1], off
    # each move's frames are the ones play's plan makes for that move from that pose, and its
    # first leaves when play's scheduler sends that frame: its own bytes before it is due
    for (prev, _q), (c, _r), data in zip(cues, cues[1:], first[1:], strict=False):
        one = Performance(robot, "dance", "expressive", (Cue(c.land, c.targets),), {})
        plan = plan_commands(one, caps, lead="land", resume=Resume(prev.targets, prev.land))
        want = [sp.targets for sp in plan.setpoints]
        assert [sp.targets for sp in move_ramp(robot, caps, prev.targets, c.targets, 0.0)] == want
        due = plan.setpoints[0].t
        assert due - drv.transmit_time(len(data)) - caps.latency == pytest.approx(c.send, abs=1e-6)
    for prev, nxt in zip(dance.sent, dance.sent[1:], strict=False):
        assert nxt.send >= prev.land - 1e-9


def _faster_daw(perf, drv, beats: int):
    """``perf`` (made at 120 bpm) followed on ``drv`` (opened here) for ``beats`` beats of a DAW
    10 % faster, its clocks fed as :func:`follow_clock` would; the follower, which planned the
    rest again once at the DAW's tempo."""
    from melomotion.live import ClockFollower

    drv.open()
    log = LiveLog()
    f = ClockFollower(perf, drv, bpm=120.0, log=log)
    f.handle(mido.Message("start"), 0.0)
    _follow(f, 24 * beats, 60 / 132 / 24, 0.0)
    assert [r["kind"] for r in log.records].count("replan") == 1
    return f


def test_an_rcb1_following_a_faster_daw_moves_no_joint_ahead_of_its_cue():
    """An RCB-1 frame carries every channel's position, from what its encoder remembers. The
    follower encodes a stretch ahead of what it sends, so at a re-plan (a DAW 10 % faster) the
    encoder is taken back to the last frame sent: the frames after it carry each joint where
    the robot was told, not where a later cue will send it. Every decoded step of every channel
    is within what the speed limit allows in the wall time between frames, and homing after
    the follower starts from the last pose sent."""
    from melomotion.drivers.base import GATE_SLACK
    from melomotion.drivers.emulators.protocols import RCB1Emulator
    from melomotion.live import follow_clock

    khr = load_robot("khr1")
    arms = ("head_pan", "l_elbow_roll")
    swing = (-60.0, 50.0, -40.0, 30.0, -20.0, 60.0, -50.0)  # each cue's target another
    cues = tuple(Cue(0.5 * k, {arms[k % 2]: swing[(k // 2) % 7]}) for k in range(1, 15))
    perf = Performance(khr, "dance", "thesis", cues, {"duration_s": 8.0})
    emu = RCB1Emulator(khr)
    drv = get_driver("rcb1")(khr, serial=Wire(emu))
    f = _faster_daw(perf, drv, beats=14)
    by_key = {
        (j.controllers["rcb1"].board, j.controllers["rcb1"].channel): j
        for j in khr.joints
        if "rcb1" in j.controllers
    }
    frames = [got for _data, got in drv._serial.frames if got]
    times = [t for t, _i in f.sent]
    assert len(frames) == len(times) > 2 * len(cues)
    at = {n: khr.joint(n).home for n in arms}
    for k, got in enumerate(frames):
        moving = cues[f.sent[k][1]].targets
        for key, units in got:
            j = by_key.get(key)
            if j is None or j.name not in arms:
                continue
            deg = j.controllers["rcb1"].to_degrees(units)
            if j.name not in moving:  # a joint its cue does not move stays where it was told
                assert abs(deg - at[j.name]) <= 1.0, (k, j.name, deg, at[j.name])
            elif k:
                stop = j.max_speed_dps**2 / (2 * j.max_accel_dps2)
                room = j.max_speed_dps * (times[k] - times[k - 1]) * GATE_SLACK + 0.5 + stop
                assert abs(deg - at[j.name]) <= room + 1.0, (k, j.name, deg, at[j.name])
            at[j.name] = deg
    port = QueuePort()
    port.close()
    follow_clock(port, f)  # returns at once, the encoder as the wire was left
    assert drv.encoder_state() == f.dispatches[f.k - 1].state


def test_the_sim_driver_following_a_faster_daw_simulates_only_what_was_sent():
    """The ``sim`` driver simulates the commands it encodes; the follower encodes a stretch
    ahead and plans again at a faster DAW's tempo, so the commands encoded but never sent are
    taken back out: its trace is what went out, entry for entry."""

    class Sent:
        def __init__(self):
            self.data = []

        def write(self, data):
            self.data.append(bytes(data))
            return len(data)

        def close(self):
            pass

    cues = tuple(Cue(0.5 * k, {"base": 10.0 if k % 2 else -10.0}) for k in range(1, 13))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 6.5})
    port = Sent()
    drv = get_driver("sim")(AL5A, serial=port)
    f = _faster_daw(perf, drv, beats=6)
    f.rewind()
    sent = [d for d in port.data if d.strip()]
    assert 0 < len(sent) < len(cues)
    assert len(drv.trace) == sum(d.count(b"=") for d in sent)
    assert [round(e[2], 3) for e in drv.trace] == [
        float(x.split(b"=")[1].split(b"@")[0]) for d in sent for x in d.split()
    ]


def test_follow_clock_wakes_between_clocks_to_send_on_time():
    """:func:`follow_clock` over an in-process port, in real time, a DAW at 60 bpm (a clock
    every 41.7 ms): each frame leaves when it is due, not at the next clock. Judged on the
    median, so a loaded machine's late wake-up does not fail it."""
    import statistics

    from melomotion.live import ClockFollower, follow_clock

    cues = tuple(Cue(0.25 + 0.25 * k, {"base": 10.0 if k % 2 else -10.0}) for k in range(8))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 2.5})
    emu, drv = _ssc32()
    drv.open()
    f = ClockFollower(perf, drv, bpm=60.0)
    port, stop = QueuePort(), threading.Event()
    reader = threading.Thread(target=follow_clock, args=(port, f), kwargs={"stop": stop})
    reader.start()
    period = 1.0 / 24
    port.send(mido.Message("start"))
    first = time.perf_counter() + 0.01
    for k in range(24 * 3):
        while time.perf_counter() < first + k * period:
            time.sleep(0.0005)
        port.send(mido.Message("clock"))
    stop.set()
    reader.join()
    start = port.q.queue[0][0] if port.q.queue else None
    assert start is None  # every message was read
    assert len(f.sent) == len(f.dispatches) == len(cues)
    errors = [t - (first + d.cue_t - d.lead) for (t, _i), d in zip(f.sent, f.dispatches, strict=1)]
    assert min(errors) > -0.002  # never early
    assert abs(statistics.median(errors)) < 0.005, errors  # not up to 42 ms early, or late


def _follow_jittered(f, arrivals, start):
    """Feed ``f`` a start at ``start`` and a clock at each of ``arrivals``, ticking it every
    0.1 ms between them (simulated time: what a reader woken on time would do)."""
    f.handle(mido.Message("start"), start)
    t, k = start, 0
    while k < len(arrivals):
        if t >= arrivals[k]:
            f.handle(mido.Message("clock"), arrivals[k])
            k += 1
        else:
            f.tick(t)
        t += 0.0001


@pytest.mark.parametrize("late_ms", [1.0, 3.0])
def test_a_late_clock_after_start_sends_no_move_early(late_ms):
    """The DAW's rate is measured from its clocks, and a move leaves its lead ahead of its note
    at that rate: measured as the slope between the first two clocks after a start, a first
    clock 1 ms late (60 bpm, a clock every 41.7 ms: a USB MIDI frame's jitter) made the DAW
    2.5 % fast and sent the first move 4.9 ms early (14.9 ms at 3 ms late); the clock
    follower's real-time test failed so on a loaded machine. Within what jitter explains, the
    rate is the plan's (:func:`melomotion.live.clock_follow.measured_rate`)."""
    from melomotion.live import ClockFollower

    cues = tuple(Cue(0.25 + 0.25 * k, {"base": 10.0 if k % 2 else -10.0}) for k in range(8))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 2.5})
    _emu, drv = _ssc32()
    drv.open()
    f = ClockFollower(perf, drv, bpm=60.0)
    first, period = 100.0, 1.0 / 24
    arrivals = [first + k * period + (late_ms / 1000 if k == 0 else 0.0) for k in range(72)]
    _follow_jittered(f, arrivals, first - 0.01)
    assert len(f.sent) == len(f.dispatches) == len(cues)
    errors = [t - (first + d.cue_t - d.lead) for (t, _i), d in zip(f.sent, f.dispatches, strict=1)]
    assert all(-0.0005 < e < 0.0005 for e in errors), [round(e * 1000, 2) for e in errors]


def test_the_daws_rate_is_measured_through_jitter_and_found_within_clocks_when_it_differs():
    """:func:`measured_rate` on clocks each up to 0.5 ms off: at the plan's own tempo it stays
    within 0.3 % of it from the second clock on (the two ends' slope, as before, was up to
    2.2 % off at 60 bpm, 4.9 % at 132); a DAW at 1.5 times or half the plan's tempo (132 bpm)
    is measured within 3 % by the fourth clock, and one 10 % faster within 2 % by the fifth
    (the slope itself is no closer: 2.5 % and 1.4 %)."""
    import random
    from collections import deque

    from melomotion.live.clock_follow import SPEED_CLOCKS, measured_rate

    rng = random.Random(7)
    for bpm, ratio, by, within in ((60, 1.0, 2, 0.003), (132, 1.0, 2, 0.003),
                                   (132, 1.5, 4, 0.03), (132, 0.5, 4, 0.03),
                                   (132, 1.1, 5, 0.02)):  # fmt: skip
        song_period = 60 / bpm / 24
        for _trial in range(20):
            clocks = deque(maxlen=SPEED_CLOCKS + 1)
            for k in range(48):
                arrival = k * song_period / ratio + rng.uniform(-0.0005, 0.0005)
                clocks.append((arrival, k * song_period))
                rate = measured_rate(clocks, 1.0)
                if k + 1 >= by:
                    assert abs(rate / ratio - 1) < within, (bpm, ratio, k, rate)


def test_listen_follow_says_the_tempo_it_follows_and_refuses_a_bad_one(cli, tmp_path):
    def save_performance(perf, path):
        path.write_text(json.dumps(perf.to_dict()))

    cues = (Cue(0.5, {"base": 10.0}),)
    old = tmp_path / "old.json"  # made before performances kept their song's tempo
    save_performance(Performance(AL5A, "dance", "thesis", cues, {"duration_s": 1.0}), old)
    code, _out, err = cli("listen", "-r", "al5a", "--follow", old, "--midi-in", "no such port")
    assert code == 2 and "old.json: the performance does not say its song's tempo" in err
    assert "followed as made at 120 bpm; give --bpm" in err
    bad = tmp_path / "bad.json"
    source = {"duration_s": 1.0, "tempo_map": [[0, 120.0], [0, 90.0]]}
    save_performance(Performance(AL5A, "dance", "thesis", cues, source), bad)
    code, _out, err = cli("listen", "-r", "al5a", "--follow", bad, "--midi-in", "no such port")
    line = err.strip().splitlines()[-1]
    assert code == 2 and "bad.json: source.tempo_map[1]: quarter notes start at 0 and rise" in line
    assert "Traceback" not in err
    code, _out, err = cli("listen", "-r", "al5a", "--follow", old, "--bpm", "500", "--midi-in", "x")
    assert code == 2 and "--bpm: the performance's tempo must be 10..400 bpm, got 500" in err


@pytest.mark.slow  # 4 s at real-time pace
def test_listen_follow_rehearses_to_a_midi_files_clock(cli, tmp_path, corpus_midi):
    """``listen --follow P.json --midi-file F`` plays F's clock as a DAW playing it would send
    (a Standard MIDI File holds none): here the chorale the dance was made from, 25 % faster.
    End to end through the command: the DAW's tempo is measured and the rest planned again at
    it, and each move leaves when the song reaches its note less its lead at the DAW's tempo."""
    from dataclasses import replace

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.show import plan_show

    perf = dance(analyze(read_song(corpus_midi["bach/bwv66.6"])), AL5A, preset="expressive")
    made = tmp_path / "chorale.json"
    perf.save(made)
    mid = mido.MidiFile(str(corpus_midi["bach/bwv66.6"]))
    for track in mid.tracks:
        for msg in track:
            if msg.type == "set_tempo":
                msg.tempo = round(msg.tempo / 1.25)
    daw = tmp_path / "faster.mid"
    mid.save(str(daw))
    log = tmp_path / "follow.jsonl"
    code, _out, err = cli(
        "listen", "-r", "al5a", "--follow", made, "--midi-file", daw, "--seconds", "4",
        "--log", log,
    )  # fmt: skip
    assert code == 0, err
    assert "the robot is home" in err
    records = [json.loads(x) for x in log.read_text().splitlines()]
    kinds = [r["kind"] for r in records]
    assert kinds.count("start") == 1 and kinds.count("replan") >= 1
    replan = records[kinds.index("replan")]
    assert replan["rate"] == pytest.approx(1.25, abs=0.01)
    after = [r for r in records[kinds.index("replan") :] if r["kind"] == "command"][2:]
    assert len(after) >= 4
    # the moves' leads at the DAW's tempo: the show planned with its notes 1.25 times closer
    sim = get_driver("sim")(AL5A)
    faster = tuple(replace(c, t=c.t / 1.25) for c in perf.cues)
    plan = plan_show(Performance(AL5A, perf.mode, perf.preset, faster, {}), lambda: sim)
    lead = {d.cue: d.lead for d in plan.dispatches if d.final}
    errors = [r["position_s"] - (perf.cues[r["cue"]].t - 1.25 * lead[r["cue"]]) for r in after]
    assert max(map(abs, errors)) < 0.025 and sorted(map(abs, errors))[len(errors) // 2] < 0.003


def test_a_dance_keeps_its_songs_tempo_map_for_a_daws_clock(corpus_midi):
    """A performance keeps its song's tempo map, so a DAW's clock (quarter notes) is followed
    through the song's tempo changes: the song's time at each quarter note is the MIDI file's."""
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.live import ClockFollower
    from melomotion.music import read_song

    a = analyze(read_song(corpus_midi["bach/bwv66.6"]))
    perf = dance(a, AL5A, preset="expressive")
    tm = a.score.tempo_map
    assert perf.source["tempo_map"][0] == [0.0, pytest.approx(tm.bpm_at(0))]
    f = ClockFollower(perf, _ssc32()[1])
    assert not f.assumed
    for q in (0, 3.5, 17, 40.25):
        assert f.seconds(q) == pytest.approx(tm.tick_to_seconds(q * tm.ticks_per_beat), abs=1e-5)


def _tiled(perf, copies: int):
    """``perf`` played ``copies`` times over, each a whole number of its song's beats later."""
    import math
    from dataclasses import replace

    bpm = perf.source["tempo_map"][-1][1]
    span = math.ceil((perf.cues[-1].t + 0.5) * bpm / 60) * 60 / bpm
    cues = tuple(replace(c, t=c.t + k * span) for k in range(copies) for c in perf.cues)
    return Performance(perf.robot, perf.mode, perf.preset, cues, dict(perf.source))


def test_a_long_show_is_planned_a_stretch_at_a_time_and_sent_as_play_plans_it(corpus_midi):
    """A show is planned a few seconds of cues at a time, not all at once (a 5-minute show
    planned at once stalled the follower 50-100 ms at every re-plan): each stretch is at most
    ``WINDOW_S + OVERLAP_S`` of the song, and the next is planned before any of its frames is
    due. Followed at its own tempo from start to end, the show sends play's frames, byte for
    byte, each its lead before the DAW plays its note."""
    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.live import ClockFollower
    from melomotion.live.clock_follow import OVERLAP_S, WINDOW_S
    from melomotion.music import read_song
    from melomotion.show import plan_show

    one = dance(analyze(read_song(corpus_midi["bach/bwv66.6"])), AL5A, preset="expressive")
    perf = _tiled(one, 3)
    emu, drv = _ssc32()
    drv.open()
    f = ClockFollower(perf, drv)
    stretches = []
    extend = f._extend

    def planned():
        before = f.next_cue
        extend()
        stretches.append((before, f.next_cue))

    f._extend = planned
    f.handle(mido.Message("start"), 0.0)
    first, k, t = 0.004, 0, 0.004
    end = f.times[-1] + 1.0
    while f.seconds(k / 24) < end:  # the DAW at the song's own tempo, woken every 2 ms
        t = first + f.seconds(k / 24)
        f.handle(mido.Message("clock"), t)
        gap = f.seconds((k + 1) / 24) - f.seconds(k / 24)
        for ms in range(2, int(gap * 1000) + 1, 2):
            f.tick(t + ms / 1000)
        k += 1
    played = plan_show(perf, lambda: _ssc32()[1]).dispatches
    wrote = [data for data, got in drv._serial.frames if got]
    assert len(wrote) == len(played) > 3 * len(one.cues) // 2
    assert wrote == [d.data for d in played]
    for (sent, i), d in zip(f.sent, played, strict=True):
        due = max(first + d.cue_t - d.lead, 0.0)  # a frame due before the start leaves at it
        assert i == d.cue and due - 0.0005 <= sent <= due + 0.0025 + d.tx, (i, sent, due)
    assert len(stretches) >= perf.cues[-1].t // (WINDOW_S + OVERLAP_S)
    for a, b in stretches:
        assert f.times[b - 1] - f.times[a] <= WINDOW_S + OVERLAP_S, (a, b)
    assert _degrees(AL5A, emu)["base"] == pytest.approx(perf.cues[-1].targets["base"], abs=0.3)


def _dense(robot, seed: int, lead: str = "land"):
    """120 cues at random, some milliseconds apart, some too far for their time: a performance
    whose plan merges cues for want of wire time and of time to move."""
    import random

    rng = random.Random(seed)
    if lead != robot.show.lead:
        robot = robot.model_copy(update={"show": robot.show.model_copy(update={"lead": lead})})
    t, cues = 0.0, []
    for _ in range(120):
        t += rng.choice([0.002, 0.005, 0.05, 0.1, 0.3, 0.5, 1.0])
        joints = rng.sample(list(robot.joints), k=rng.randint(0, 3))
        targets = {j.name: rng.uniform(j.min, j.max) for j in joints}
        cues.append(Cue(t, targets, speed=rng.choice([None, 30.0, 90.0])))
    return Performance(robot, "dance", "expressive", tuple(cues), {})


def _chain(robot):
    """Moves too far for the tenth of a second between them, for 3 s at a time: with moves
    leaving on their notes (``lead: start``) each pose joins the next, one chain of merges 3 s
    long, longer than the plan's look past a stretch's end."""
    robot = robot.model_copy(update={"show": robot.show.model_copy(update={"lead": "start"})})
    cues = []
    for rep in range(3):
        for k in range(30):
            cues.append(Cue(rep * 5.0 + 0.1 * (k + 1), {"base": 25.0 if k % 2 else -25.0}, 30.0))
    return Performance(robot, "dance", "expressive", tuple(cues), {})


@pytest.mark.parametrize(
    "robot, driver, baud, make",
    [
        ("al5a", "ssc32", 9600, lambda r: _dense(r, 1)),
        ("al5a", "asc16", None, lambda r: _dense(r, 2, "start")),
        ("khr1", "asc16", 9600, lambda r: _dense(r, 3)),
        ("khr1", "rcb1", None, lambda r: _dense(r, 4, "start")),
        ("al5a", "ssc32", None, _chain),
    ],
)
def test_a_show_planned_a_stretch_at_a_time_is_the_show_planned_at_once(robot, driver, baud, make):
    """Stretches a third of a second long, through passages whose cues are merged for want of
    wire time or of time to move (chains of them longer than the look past a stretch's end),
    give the frames of the plan made at once: the same cues, bytes, send times and ends."""
    from dataclasses import replace

    from melomotion.live import ClockFollower
    from melomotion.live.clock_follow import PLAN_AHEAD
    from melomotion.show import plan_show

    perf = make(load_robot(robot))

    def driven():
        return get_driver(driver)(perf.robot, "/dev/x", serial=object(), baud=baud)

    f = ClockFollower(perf, driven())
    f.window_s = 0.3
    f._plan(0.0)
    while f.next_cue < len(f.times):
        f._extend()
    later = tuple(replace(c, t=c.t + PLAN_AHEAD) for c in perf.cues)  # as the follower plans
    whole = plan_show(Performance(perf.robot, perf.mode, perf.preset, later, {}), driven)
    merged = [c for c in whole.cue_plans if c.status == "merged"]
    assert len(merged) >= 20
    assert [(d.cue, d.data, d.final) for d in f.dispatches] == [
        (d.cue, d.data, d.final) for d in whole.dispatches
    ]
    assert [d.send_t for d in f.dispatches] == pytest.approx([d.send_t for d in whole.dispatches])
