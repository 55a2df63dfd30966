"""Drivers end to end through emulators on pseudo-terminals; scheduling; faults; audio."""

import threading
import time
from importlib import resources
from pathlib import Path

import pytest

from melomotion.analysis import analyze
from melomotion.choreography import Cue, Performance, dance, scenario
from melomotion.drivers import get_driver
from melomotion.drivers.emulators import EMULATORS, PtyLink
from melomotion.gestures import expand, load_library, load_scenario
from melomotion.music import read_song
from melomotion.music.synth import song_audio, synthesize
from melomotion.robots import load_robot, load_robot_file
from melomotion.show import MonotonicClock, ShowError, SimulatedClock, plan_show, run_show
from melomotion.show.audio import FakeSink, Player

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
AL5A, KHR1 = load_robot("al5a"), load_robot("khr1")
DXL = load_robot_file("examples/robots/dxl_arm.yaml")

CASES = {
    "asc16": (AL5A, {}, {}),
    "ssc32": (AL5A, {}, {}),
    "maestro": (AL5A, {}, {}),
    "maestro-pololu-crc": (AL5A, {"protocol": "pololu", "crc": True}, {"crc": True}),
    "rcb1": (KHR1, {}, {}),
    "dynamixel": (DXL, {}, {}),
}


def _perf(robot, song="mozart_k545.mid"):
    return dance(analyze(read_song(SONGS / song)), robot)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bundled_performance_through_each_driver_into_its_emulator(case):
    robot, opts, emu_opts = CASES[case]
    name = case.split("-")[0]
    perf = _perf(robot)
    emu = EMULATORS[name](robot, **emu_opts)
    with PtyLink(emu) as link:

        def make():
            return get_driver(name)(robot, link.port, **opts)

        log = run_show(perf, make, clock=SimulatedClock())
        link.wait_idle()
    plan = log.plan
    assert log.sent == len(plan.dispatches) and emu.malformed == []
    # every set-point of the commanded trajectory went out; every pose the plan kept is among
    # them (speed-commanding controllers: one command per cue; the others: ramps ending on it)
    kept = {c.cue for c in plan.cue_plans if c.status != "merged"}
    assert {d.cue for d in plan.dispatches if d.final} == kept
    sp_final = [sp for sp in plan.commands.setpoints if sp.final]
    assert len(sp_final) == len(kept)
    if get_driver(name).speed_control:
        assert len(plan.dispatches) == len(kept)
    else:
        assert len(plan.dispatches) > len(kept)
    key = emu.key_of
    expected: dict = {}
    for sp in plan.commands.setpoints:
        for j, deg in sp.targets.items():
            cal = robot.joint(j).controllers.get(name)
            if cal is not None:
                expected.setdefault(key(cal), []).append(cal.to_units(deg))
    got = emu.targets_by_key()
    tol = {"asc16": 0.5, "ssc32": 0.5, "maestro": 0.125, "rcb1": 0.5, "dynamixel": 0.5}[name]
    for k, values in expected.items():
        received = got[k]
        if name == "rcb1":  # every frame carries all 12 channels: drop the repeats
            received = [v for i, v in enumerate(received) if i == 0 or v != received[i - 1]]
            values = [v for i, v in enumerate(values) if i == 0 or round(v) != round(values[i - 1])]
        show = received[: len(values)]
        assert show == pytest.approx(values, abs=tol), (case, k)
    # the safety gate never had to cut a step: the plan's ramps stay within the speed limits
    assert plan.encoder.gate.report.step_limited == 0
    # and then it went home slowly
    for k in expected:
        home_units = [
            robot.joint(j.name).controllers[name].to_units(j.home)
            for j in robot.joints
            if name in j.controllers and key(j.controllers[name]) == k
        ]
        assert got[k][-1] == pytest.approx(home_units[0], abs=tol)


def test_dispatch_happens_exactly_when_planned():
    perf = _perf(AL5A, "beethoven_5.mid")
    emu = EMULATORS["ssc32"](AL5A)
    with PtyLink(emu) as link:

        def make():
            return get_driver("ssc32")(AL5A, link.port)

        clock = SimulatedClock()
        log = run_show(perf, make, clock=clock)
    assert log.errors == [0.0] * len(log.plan.dispatches)
    # each command leaves its transmit time before it must take effect: the cue's departure,
    # travel before the note, never before the previous cue's moment or the previous landing
    departs = {c.cue: c for c in log.plan.cue_plans if c.status != "merged"}
    prev = None
    for d in log.plan.dispatches:
        tx = len(d.data) * 10 / 9600
        c = departs[d.cue]
        assert d.send_t == pytest.approx(c.depart - tx, abs=1e-9)
        if prev is not None:
            assert c.depart >= max(prev.t, prev.land) - 1e-9
            assert d.send_t >= log.plan.dispatches[0].send_t
        assert c.land == pytest.approx(c.depart + c.travel)
        prev = c


def test_bandwidth_check_thins_a_dense_show_at_9600_baud():
    sc = load_scenario("examples/scenarios/khr1_thesis.yaml")
    uses = expand(sc, load_library(None, KHR1), KHR1)
    a = analyze(read_song(SONGS / "beethoven_5.mid"))
    perf = scenario(uses, KHR1, a, blend="sigmoid", overlap=0.3)  # 100 Hz blends: too dense
    plan = plan_show(perf, lambda: get_driver("asc16")(KHR1, serial=object()))
    assert plan.passages and all(p.merged >= 1 for p in plan.passages)
    assert any(p.reason == "bandwidth" for p in plan.passages)
    merged = [c for c in plan.cue_plans if c.status == "merged"]
    assert merged and len(merged) < plan.cues_in
    # after thinning the wire is never double-booked and every frame arrives before it is due
    for a_, b_ in zip(plan.dispatches, plan.dispatches[1:], strict=False):
        assert b_.send_t >= a_.send_t + a_.tx - 1e-9
    for d in plan.dispatches:
        assert d.send_t + d.tx <= d.t + 1e-9
    # at 115200 baud the same show needs less thinning
    fast = plan_show(perf, lambda: get_driver("asc16")(KHR1, serial=object(), baud=115200))
    n_fast = sum(p.merged for p in fast.passages if p.reason == "bandwidth")
    assert n_fast < sum(p.merged for p in plan.passages if p.reason == "bandwidth")


def test_safety_gate_limits_every_command():
    bot = AL5A
    wild = Performance.__new__(Performance)  # bypass the constructor's check: a corrupt show
    object.__setattr__(wild, "robot", bot)
    object.__setattr__(
        wild, "cues", (Cue(0.0, {"base": 500.0, "head": -500.0}), Cue(0.01, {"base": -500.0}))
    )
    emu = EMULATORS["asc16"](bot)
    drv = get_driver("asc16")(bot, serial=_Sink(emu))
    drv.open()
    for c in wild.cues:
        drv.send(
            __import__("melomotion.drivers", fromlist=["Command"]).Command(c.t, dict(c.targets))
        )
    lo, hi = 1000, 2660
    assert all(lo - 0.5 <= v <= hi + 0.5 for _, v in emu.received)
    # on the ASC16 (no speed command) a direct command's step is cut to what 10 ms allows (with
    # the gate's 10 % and half a degree of slack); shows never hit this net, they send ramps
    base = [v for k, v in emu.received if k == 1]
    j = bot.joint("base")
    room_deg = j.max_speed_dps * 0.01 * 1.1 + 0.5 + j.max_speed_dps**2 / (2 * j.max_accel_dps2)
    assert abs(base[1] - base[0]) <= room_deg * 1400 / 60 + 1
    assert drv.gate.report.clamped >= 2 and drv.gate.report.step_limited == 1


class _Sink:
    def __init__(self, emu):
        self.emu = emu

    def write(self, data):
        self.emu.feed(data)
        return len(data)

    def read(self, n):
        return b""

    def close(self):
        pass


def test_port_vanishes_mid_show():
    perf = _perf(AL5A)
    emu = EMULATORS["asc16"](AL5A)
    link = PtyLink(emu).__enter__()

    def make():
        return get_driver("asc16")(AL5A, link.port)

    threading.Timer(0.3, link.close).start()
    t0 = time.monotonic()
    with pytest.raises(ShowError) as exc:
        run_show(perf, make, clock=MonotonicClock(0.0))
    assert time.monotonic() - t0 < 1.5  # 0.3 s of show, then out within a second
    assert exc.value.code == 1 and "lost" in str(exc.value)


def test_write_timeout_when_nobody_reads():
    import os
    import tty

    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    try:
        drv = get_driver("asc16")(AL5A, os.ttyname(slave), write_timeout=0.2)
        drv.open()
        from melomotion.drivers import Command, DriverError

        t0 = time.monotonic()
        with pytest.raises(DriverError, match="timed out"):
            for k in range(20000):  # fill the pty buffer
                drv.write(bytes([1, 6, 100]) * 100, k)
        assert time.monotonic() - t0 < 5
        drv.close(home=False)
        assert Command
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.parametrize(
    "name, robot", [("maestro", AL5A), ("rcb1", KHR1), ("dynamixel", DXL), ("ssc32", AL5A)]
)
def test_controller_answering_garbage(name, robot):
    perf = _perf(robot)
    emu = EMULATORS[name](robot, garbage=True)
    with PtyLink(emu) as link:
        with pytest.raises(ShowError, match="garbage|did not answer"):
            run_show(perf, lambda: get_driver(name)(robot, link.port), clock=SimulatedClock())


def test_audio_synthesis_and_the_audio_clock(tmp_path):
    score = read_song(SONGS / "mozart_k545.mid")
    samples, sr = synthesize(score)
    assert samples.shape[1] == 1 and len(samples) / sr == pytest.approx(
        score.duration_s + 0.5, abs=0.01
    )
    assert 0.5 < float(abs(samples).max()) <= 0.9
    data, rate, how = song_audio(SONGS / "mozart_k545.mid")
    assert rate in (22050, 44100) and how
    # a short show on the fake sink: the audio clock drives the dispatches
    cues = tuple(Cue(0.1 * k, {"base": (-1) ** k * 1.0}) for k in range(1, 8))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 0.9})
    short = samples[: int(1.0 * sr)]
    player = Player(short, sr, FakeSink(block=256))
    log = run_show(perf, lambda: get_driver("sim")(AL5A), player=player)
    assert log.sent == 7
    assert max(abs(e) for e in log.errors) < 0.02  # within a 256-frame audio block


def test_midi_rendering_uses_fluidsynth_when_installed_and_the_synth_otherwise():
    import shutil

    from melomotion.music.synth import find_soundfont

    data, sr, how = song_audio(SONGS / "beethoven_5.mid")
    if shutil.which("fluidsynth") and find_soundfont():
        assert how.startswith("fluidsynth") and sr == 44100 and data.shape[1] == 2
    else:
        assert how == "built-in synthesiser"
    score = read_song(SONGS / "beethoven_5.mid")
    assert score.duration_s - 0.1 <= len(data) / sr <= score.duration_s + 5.0  # + reverb tail
    data2, sr2, how2 = song_audio(SONGS / "beethoven_5.mid", prefer_fluidsynth=False)
    assert how2 == "built-in synthesiser" and data2.shape[1] == 1


def test_no_sound_card_is_a_clear_error():
    from melomotion.show.audio import AudioError, SoundDeviceSink

    sink = SoundDeviceSink()
    try:
        sink.start(lambda *a: False, 44100, 1)
    except AudioError as exc:
        assert "--no-audio" in str(exc)
    else:  # a machine with a sound card (or a null ALSA device) plays
        sink.stop()


def test_ctrl_c_sends_the_robot_home_and_exits_130():
    perf = _perf(AL5A)
    emu = EMULATORS["maestro"](AL5A)

    def interrupt(log, k):
        if k == 3:
            raise KeyboardInterrupt

    with PtyLink(emu) as link:
        with pytest.raises(ShowError) as exc:
            run_show(
                perf,
                lambda: get_driver("maestro")(AL5A, link.port),
                clock=SimulatedClock(),
                progress=interrupt,
            )
        link.wait_idle()
    assert exc.value.code == 130 and "went home" in str(exc.value)
    got = emu.targets_by_key()
    assert all(v[-1] == 1500 for v in got.values())  # home is 1500 us on every channel
    slow = [v for what, k, v in emu.settings if what == "speed"][-4:]
    fast = [v for what, k, v in emu.settings if what == "speed"][:4]
    assert all(s < f for s, f in zip(slow, fast, strict=True))  # homed at a fraction of the speed


def test_robot_show_settings_change_the_lead():
    perf = _perf(AL5A)
    land = plan_show(perf, lambda: get_driver("ssc32")(AL5A, serial=object()))
    start_bot = AL5A.model_copy(
        update={"show": AL5A.show.model_copy(update={"lead": "start", "latency_ms": 5})}
    )
    perf2 = Performance(start_bot, perf.mode, perf.preset, perf.cues, perf.source)
    start = plan_show(perf2, lambda: get_driver("ssc32")(start_bot, serial=object()))
    by_cue = {d.cue: d for d in land.dispatches}
    both = [(by_cue[b.cue], b) for b in start.dispatches if b.cue in by_cue]
    assert len(both) >= len(start.dispatches) * 0.8
    for a, b in both:  # lead: the cue's note minus when its bytes leave
        assert b.lead == pytest.approx(b.tx + 0.005) and a.lead >= b.lead - 0.005


def test_emulated_servos_move_at_their_speed_limit():
    emu = EMULATORS["ssc32"](AL5A)
    emu.feed(b"#0P2000T100\r")
    t0 = emu._servo[0][2]
    speed = AL5A.joint("base").max_speed_dps * 2000 / 180  # us per second
    assert emu.position(0, t0) == 1500
    assert emu.position(0, t0 + 0.1) == pytest.approx(1500 + speed * 0.1)
    assert emu.position(0, t0 + 10) == 2000


def test_realtime_settings_stay_while_any_thread_is_under_them():
    """:class:`melomotion.show.runner.Realtime` sets the interpreter's switch interval and
    freezes the objects alive out of the collector's passes, both for the whole process; a
    show, a live MIDI loop and a clock follower can be under it at once (``listen`` with live
    MIDI and show control), so the settings stay until the last one leaves, then are as they
    were. A thread's scheduler is its own."""
    import gc
    import sys
    import threading

    from melomotion.show.runner import SWITCH_INTERVAL_S, Realtime

    gc.unfreeze()  # whatever a test before froze (a command's analysis: cli._analysed)
    before = sys.getswitchinterval()
    inside, leave = threading.Event(), threading.Event()

    def other():
        with Realtime():
            inside.set()
            leave.wait(5)

    th = threading.Thread(target=other)
    with Realtime() as rt:
        assert rt.label.startswith(("realtime", "normal"))
        assert sys.getswitchinterval() == pytest.approx(SWITCH_INTERVAL_S)
        assert gc.get_freeze_count() > 0
        th.start()
        assert inside.wait(5)
    # the first to enter has left; the other thread is still under it
    assert sys.getswitchinterval() == pytest.approx(SWITCH_INTERVAL_S)
    assert gc.get_freeze_count() > 0
    leave.set()
    th.join(5)
    assert sys.getswitchinterval() == pytest.approx(before)
    assert gc.get_freeze_count() == 0
    with Realtime(enabled=False):
        assert sys.getswitchinterval() == pytest.approx(before)
        assert gc.get_freeze_count() == 0
