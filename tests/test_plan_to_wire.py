"""What the robot is sent is what ``simulate`` predicts, on every controller.

Each show is played through its driver into the controller's emulator (bytes decoded the way the
controller reads them); the decoded commands, with the times they take effect and the speeds and
accelerations the controller was told, are fed through the servo model and compared with
``simulate`` of the same performance on the same controller.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from conftest import THESIS_MED

from melomotion.analysis import analyze
from melomotion.choreography import Cue, Performance, dance
from melomotion.drivers import get_driver
from melomotion.drivers.dynamixel import VELOCITY_UNIT_RPM
from melomotion.drivers.emulators import EMULATORS, EmulatorPort
from melomotion.motion import SetPoint, follow, plan_commands, simulate
from melomotion.music import read_song
from melomotion.robots import load_robot, load_robot_file
from melomotion.show import SimulatedClock, plan_show, run_show

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
AL5A, KHR1 = load_robot("al5a"), load_robot("khr1")
DXL = load_robot_file("examples/robots/dxl_arm.yaml")

DRIVERS = {
    "asc16": (AL5A, {}, {}),
    "ssc32": (AL5A, {"probe": False}, {}),
    "maestro": (AL5A, {"probe": False}, {}),
    "maestro-pololu": (AL5A, {"protocol": "pololu", "crc": True, "probe": False}, {"crc": True}),
    "rcb1": (KHR1, {}, {}),
    "dynamixel": (DXL, {"probe": False}, {}),
    "sim": (AL5A, {}, None),
}


class Wire(EmulatorPort):
    """The emulator's port, recording per write when its bytes take effect and what the
    emulator decoded from them (new targets and settings)."""

    def __init__(self, emu, clock, baud, latency):
        super().__init__(emu)
        self.clock, self.baud, self.latency = clock, baud, latency
        self.writes: list[tuple[float, list, list]] = []

    def written(self, data, received, settings):
        t = self.clock.now() + len(data) * 10 / self.baud + self.latency
        self.writes.append((t, received, settings))


def _decode(name: str, robot, wire: Wire) -> list[SetPoint]:
    """Set-points from what the controller received: units -> degrees by the robot file's
    calibration, speeds and accelerations from the controller's own settings."""
    ctrl = name.split("-")[0]
    by_key = {}
    for j in robot.joints:
        cal = j.controllers.get(ctrl)
        if cal is not None:
            by_key[EMULATORS[ctrl].key_of(cal)] = (j, cal)
    speed: dict[str, float] = {}
    acc: dict[str, float] = {}
    last_units: dict[object, float] = {}
    out = []
    for t, received, settings in wire.writes:
        targets, speeds = {}, {}
        moved_units = {}
        for key, units in received:
            if key not in by_key:
                continue
            j, cal = by_key[key]
            targets[j.name] = cal.to_degrees(units)
            moved_units[j.name] = (key, units)
        for what, key, value in settings:
            if ctrl == "maestro" and what == "speed":
                j, cal = by_key[key]
                speed[j.name] = value * 100 / 4 / abs(cal.per_degree) if value else None
            elif ctrl == "dynamixel" and what == "register 112":
                j, cal = by_key[key]
                speed[j.name] = value * VELOCITY_UNIT_RPM * 6
            elif ctrl == "asc16" and what == "acceleration":
                j, _ = by_key[key]
                acc[j.name] = value
            elif ctrl == "ssc32" and what == "time_ms":
                for jn, (key2, units) in moved_units.items():
                    cal = by_key[key2][1]
                    du = abs(units - last_units.get(key2, cal.to_units(robot.joint(jn).home)))
                    speeds[jn] = max(du / abs(cal.per_degree) / (value / 1000), 1e-6)
        for key, units in moved_units.values():
            last_units[key] = units
        if not targets:
            continue
        if ctrl in ("maestro", "dynamixel"):
            speeds = {n: speed[n] for n in targets if speed.get(n)}
        accs = {acc[n] for n in targets if n in acc}
        out.append(
            SetPoint(
                t, targets, speeds or None, accs.pop() if len(accs) == 1 else None, -1, False, t
            )
        )
    return out


def _played(name, perf):
    robot, opts, emu_opts = DRIVERS[name]
    ctrl = name.split("-")[0]
    clock = SimulatedClock()
    if emu_opts is None:  # the sim driver: its own trace is the wire
        drv = get_driver("sim")(robot)
        plan = plan_show(perf, lambda: drv)
        n_show = len(drv.trace)  # what the plan encoded; the rest is going home afterwards
        log = run_show(perf, lambda: drv, clock=clock, plan=plan)
        sps = [
            SetPoint(t, {n: deg}, {n: sp}, acc, -1, False, t)
            for t, n, deg, sp, acc in drv.trace[:n_show]
        ]
        return log, sps
    emu = EMULATORS[ctrl](robot, **emu_opts)
    holder = {}

    def make():
        if "drv" not in holder:
            d = get_driver(ctrl)(robot, serial=None, **opts)
            wire = Wire(emu, clock, d.baud, robot.show.latency_ms / 1000)
            d._serial, d._owns_serial = wire, False
            holder.update(drv=d, wire=wire)
        return holder["drv"]

    first = {}

    def progress(log, k):  # called after each dispatch's write: the first one marks the set-up
        if k == 0:
            first["at"] = len(holder["wire"].writes) - 1

    log = run_show(perf, make, clock=clock, plan=plan_show(perf, make), progress=progress)
    assert emu.malformed == []
    # before the first dispatch: set-up writes (speeds, torque); after the last: going home
    wire = holder["wire"]
    n_show = len(log.plan.dispatches)
    wire.writes = wire.writes[first["at"] : first["at"] + n_show]
    return log, _decode(name, robot, wire)


def _compare(perf, name, decoded):
    robot = DRIVERS[name][0]
    ctrl = name.split("-")[0]
    caps = get_driver(ctrl)(robot, serial=object(), **_no_probe(DRIVERS[name][1])).capabilities()
    want = simulate(perf, caps=caps, rate=200.0)
    got = follow(perf, decoded, rate=200.0)
    cols = [robot.joint_names.index(j.name) for j in robot.joints if _drives(ctrl, j)]
    err = []
    for c in cols:
        err.append(np.interp(want.t, got.t, got.q[:, c]) - want.q[:, c])
    err = np.abs(np.array(err))
    return float(np.sqrt(np.mean(err**2))), float(err.max())


def _drives(ctrl, joint):
    return ctrl == "sim" or ctrl in joint.controllers


def _no_probe(opts):
    return {k: v for k, v in opts.items() if k != "probe"} | (
        {"probe": False} if "probe" in opts else {}
    )


def _song_perf(robot, preset, song):
    return dance(analyze(read_song(song)), robot, preset=preset)


FAST_SONGS = ["mozart_k545.mid", "beethoven_5.mid"]


@pytest.mark.parametrize("preset", ["thesis", "expressive"])
@pytest.mark.parametrize("name", sorted(DRIVERS))
def test_decoded_wire_through_the_servo_model_is_what_simulate_predicts(name, preset):
    robot = DRIVERS[name][0]
    for song in FAST_SONGS:
        perf = _song_perf(robot, preset, SONGS / song)
        log, decoded = _played(name, perf)
        assert decoded, name
        rms, worst = _compare(perf, name, decoded)
        assert rms <= 0.5 and worst <= 2.0, (name, preset, song, rms, worst)


def test_fig53_thesis_preset_every_target_reaches_the_asc16_in_order():
    """The issue's reproduction: the Fig. 5.3 snippet, thesis preset, AL5A, ASC16. The wire used
    to carry 2660 -> 2615 -> 2660 -> 1000 -> 1599 -> 1000 -> 2660 on the base."""
    perf = dance(analyze(read_song(THESIS_MED).with_tempo(120)), AL5A, preset="thesis")
    log, decoded = _played("asc16", perf)
    base_counts = [
        round(AL5A.joint("base").controllers["asc16"].to_units(sp.targets["base"]))
        for sp in decoded
        if "base" in sp.targets
    ]
    wanted = [
        round(AL5A.joint("base").controllers["asc16"].to_units(c.targets["base"]))
        for c in perf.cues
    ]
    # every cue's target is commanded, in order, ramps between them; on every joint. The only
    # exception the plan may make is a cue it merged into the next one because the wire cannot
    # carry both (the first two cues are 10 ms apart: 20 bytes at 9600 baud take 21 ms), and it
    # reports that merge
    plan = log.plan.commands
    merged = {c.cue for c in plan.cues if c.status == "merged"}
    assert merged == {0} and plan.passages
    for j in AL5A.joint_names:
        cal = AL5A.joint(j).controllers["asc16"]
        stream = iter([round(cal.to_units(sp.targets[j])) for sp in decoded if j in sp.targets])
        for k, c in enumerate(perf.cues):
            if k not in merged:
                w = round(cal.to_units(c.targets[j]))
                assert any(v == w for v in stream), (j, k, w)
    assert base_counts[-1] == wanted[-1] == 2660
    # and the ramps never step faster than the speed limit allows between frames, beyond the
    # stopping distance by which the set-points lead the servo (feed-forward)
    j = AL5A.joint("base")
    limit = j.max_speed_dps * 1400 / 60
    lead = j.max_speed_dps**2 / (2 * j.max_accel_dps2) * 1400 / 60
    times = [sp.t for sp in decoded if "base" in sp.targets]
    for (a, ta), (b, tb) in zip(
        zip(base_counts, times, strict=True),
        list(zip(base_counts, times, strict=True))[1:],
        strict=False,
    ):
        assert abs(b - a) <= limit * (tb - ta) * 1.1 + lead + 1.5
    assert all(c.status in ("on time", "late", "merged") for c in plan.cues)
    assert log.plan.encoder.gate.report.step_limited == 0


def test_a_move_without_time_lands_late_and_says_so():
    # 30 -> -25 degrees is 55 degrees: 0.42 s on the base; the second cue gives it 0.2 s
    cues = (Cue(1.0, {"base": 30.0}), Cue(1.2, {"base": -25.0}), Cue(3.0, {"base": 0.0}))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 3.5})
    plan = plan_commands(perf)
    second = plan.cues[1]
    assert second.status == "late" and second.lateness > 0.1
    assert second.land == pytest.approx(second.depart + second.travel)
    # the commanded trajectory still ends on the target: nothing was shortened
    traj = simulate(perf)
    i = int(np.searchsorted(traj.t, 2.5))
    assert traj.column("base")[i] == pytest.approx(-25.0, abs=1e-3)
    # a pose that could not land even before the next note is left out, not twitched toward:
    # its targets join the next cue's and the plan reports it
    cues = (
        Cue(1.0, {"base": 40.0}),
        Cue(1.05, {"base": -25.0, "head": 10.0}),
        Cue(1.1, {"base": 40.0}),
    )
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 2})
    plan = plan_commands(perf)
    assert plan.cues[1].status == "merged" and plan.cues[1].merged_into == 2
    assert [p.reason for p in plan.passages] == ["time"]
    last = [sp for sp in plan.setpoints if sp.cue == 2][-1]
    assert last.targets == {"base": 40.0, "head": 10.0}  # the head's target was carried
    # every set-point that is sent is a move sent to its end: departures never overlap moves
    for a, b in zip(plan.cues, plan.cues[1:], strict=False):
        if a.status != "merged" and b.status != "merged":
            assert b.depart >= a.land - 1e-9


@pytest.mark.parametrize("name", ["ssc32", "maestro", "asc16"])
def test_a_moves_travel_alone_is_the_plans_and_the_servo_models(name):
    """:func:`melomotion.motion.commanded.move_travel` (the lead ``listen`` sends a move by) is
    the travel the plan gives each cue of a real dance, cue for cue (on the controller's own
    rounding and synchronisation), and a move sent alone by it lands, through the servo model,
    when it says: acceleration included, a move takes far longer than at the speed limit."""
    from melomotion.motion.commanded import ACC_FULL, move_travel

    robot, opts, _ = DRIVERS[name]
    caps = get_driver(name)(robot, serial=object(), **_no_probe(opts)).capabilities()
    perf = _song_perf(robot, "expressive", SONGS / "mozart_k545.mid")
    plan = plan_commands(perf, caps)
    pose, after_merge, checked = dict(robot.home), False, 0
    for cp in plan.cues:
        cue = perf.cues[cp.cue]
        if cp.status == "merged" or not cue.targets:
            after_merge = after_merge or cp.status == "merged"
            continue
        if not after_merge:  # a cue carrying merged targets moves more than its own
            acc = cue.acceleration
            speed = cue.speed
            if cp.escalated:  # at the robot's own limits
                acc, speed = (ACC_FULL if acc is not None else None), None
            assert move_travel(robot, caps, pose, cue.targets, speed, acc) == pytest.approx(
                cp.travel, abs=1e-9
            )
            checked += 1
        after_merge = False
        pose.update(cue.targets)
    assert checked > 40
    # alone, sent as the plan sends it, through the servo model
    rng = np.random.default_rng(5)
    for _ in range(20):
        targets = {j.name: j.clamp(float(rng.uniform(-40, 40))) for j in robot.joints[:3]}
        one = Performance(robot, "dance", "expressive", (Cue(0.5, targets),), {"duration_s": 3.0})
        sps = plan_commands(one, caps, lead="start", latency=0.0).setpoints
        traj = follow(one, sps, rate=1000.0)
        arrival = max(r.arrival for r in traj.report.reaches)
        travel = move_travel(robot, caps, robot.home, targets)
        assert arrival == pytest.approx(travel, abs=0.003)
        at_speed = max(
            abs(v - robot.home[n]) / robot.joint(n).max_speed_dps for n, v in targets.items()
        )
        assert travel > at_speed + 0.02


def test_a_move_taken_over_in_flight_goes_on_within_the_limits_to_rest_on_its_target():
    """``move_ramp``'s profile from a moving start (:class:`_MoveOn`, a live note taking over a
    ramp on its way): from any position and signed speed (up to 1.5 times the move's peak: a
    move before may have run faster) it starts where and as fast as it is told, its velocity
    changes by at most the acceleration, it never runs faster than the peak or the speed it
    came with, it ends at rest on the target, and the pieces meet; moving away from the target
    or too fast to stop on it, it brakes first. From rest it is the rest-to-rest trapezoid."""
    import random

    from melomotion.motion.commanded import _Move, _MoveOn
    from melomotion.robots.dynamics import move_time

    rng = random.Random(7)
    for k in range(1500):
        x0, x1 = rng.uniform(-50, 50), rng.uniform(-50, 50)
        if k % 7 == 0:
            x1 = x0  # told to stay: it brakes and comes back
        v, a = rng.uniform(50, 400), rng.uniform(300, 3000)
        u0 = rng.uniform(-1.5 * v, 1.5 * v) if k % 5 else 0.0
        m = _MoveOn(x0, x1, 1.0, u0, v, a)
        assert m.at(1.0) == pytest.approx(x0) and m.velocity(1.0) == pytest.approx(u0)
        assert m.at(1.0 + m.T) == pytest.approx(x1, abs=1e-6)
        if m.T == 0:
            assert x1 == x0 and u0 == 0
            continue
        ts = np.linspace(1.0, 1.0 + m.T, 401)
        us = np.array([m.velocity(t) for t in ts])
        assert np.all(np.abs(np.diff(us)) <= a * (ts[1] - ts[0]) * (1 + 1e-6) + 1e-9)
        assert np.all(np.abs(us) <= max(v, abs(u0)) + 1e-9)
        for (t1, x, u, acc), (t2, x2, u2, _) in zip(m.pieces, m.pieces[1:], strict=False):
            r = t2 - t1
            assert x + u * r + 0.5 * acc * r * r == pytest.approx(x2, abs=1e-6)
            assert u + acc * r == pytest.approx(u2, abs=1e-6)
        t1, x, u, acc = m.pieces[-1]
        assert u + acc * (m.T - t1) == pytest.approx(0.0, abs=1e-6)
        away = (x1 - x0) * u0 < 0 or u0 * u0 / (2 * a) > abs(x1 - x0) + 1e-9
        if away:  # brakes first: its first piece slows it to rest
            assert m.pieces[0][3] * u0 < 0 and abs(u0) / a == pytest.approx(m.pieces[1][0])
        if u0 == 0:
            assert m.T == pytest.approx(move_time(x1 - x0, v, a))
            rest = _Move(x0, x1, 1.0, v, a, move_time(x1 - x0, v, a))
            for t in ts[::40]:
                assert m.at(t) == pytest.approx(rest.at(t), abs=1e-6)
                assert m.lead(t) == pytest.approx(rest.lead(t), abs=1e-6)


@pytest.mark.parametrize("name", ["rcb1", "asc16"])
def test_a_ramps_frames_round_toward_the_target_and_the_move_lands_on_time(name):
    """A ramp's frame names a position the controller can express: its units rounded toward
    the move's target, never past it, less than a unit ahead of the profile's own lead (the
    last frame: the target, rounded to the nearest unit). Rounded to the nearest unit, a
    frame early in a move often named where the joint already was: on the RCB-1's whole
    degrees the servo then started a frame late, and through the servo model a move alone
    landed 3.4 ms after its travel (median; at most 5.7 ms); now 1.3 ms (at most 3.7), and
    on the ASC16 1.4 ms (at most 2.1), joints inverted or not, moving either way."""
    from dataclasses import replace

    from melomotion.motion.commanded import move_ramp, move_travel

    robot, opts, _ = DRIVERS[name]
    drv = get_driver(name)(robot, serial=object(), **_no_probe(opts))
    caps = drv.capabilities()
    exact = replace(caps, realize_position=None, realize_position_toward=None)
    rng = np.random.default_rng(11)
    late = []
    for _ in range(60):
        joints = [robot.joints[i] for i in rng.choice(len(robot.joints), 3, replace=False)]
        pose = {
            j.name: caps.position_of(j.name, j.clamp(float(rng.uniform(-40, 40)))) for j in joints
        }
        targets = {j.name: j.clamp(float(rng.uniform(-40, 40))) for j in joints}
        frames = move_ramp(robot, caps, pose, targets, 0.5)
        leads = move_ramp(robot, exact, pose, targets, 0.5)
        assert [sp.t for sp in frames] == [sp.t for sp in leads]
        for sp, ideal in zip(frames[:-1], leads[:-1], strict=True):
            assert sp.targets.keys() == ideal.targets.keys()
            for n, v in sp.targets.items():
                unit = 1.0 / abs(robot.joint(n).controllers[drv.controller].per_degree)
                to = caps.position_of(n, targets[n])
                assert caps.position_of(n, v) == pytest.approx(v, abs=1e-9)  # a unit's angle
                ahead = (v - ideal.targets[n]) * np.sign(to - pose[n])
                # ahead of the lead by less than a unit, or on the target (the lead, going
                # to the exact target, may pass its rounding)
                assert -1e-9 <= ahead < unit + 1e-9 or v == to, (n, v, ideal.targets[n], to)
                assert (to - v) * np.sign(to - pose[n]) >= -1e-9  # never past the target
        assert frames[-1].targets == {n: caps.position_of(n, v) for n, v in targets.items()}
        # alone, through the servo model: it lands when its travel says
        to = {n: caps.position_of(n, v) for n, v in targets.items()}
        perf = Performance(robot, "dance", "expressive", (Cue(0.5, to),), {"duration_s": 3.0})
        start = {**robot.home, **pose}
        sps = [SetPoint(0.0, start, None, None, -1, False, 0.0), *frames]
        sps[-1] = SetPoint(sps[-1].t, sps[-1].targets, None, None, 0, True, sps[-1].t)
        arrival = max(r.arrival for r in follow(perf, sps, rate=1000.0).report.reaches)
        late.append(arrival - move_travel(robot, caps, pose, targets))  # from the cue's time
    assert float(np.median(late)) <= 0.0025 and max(late) <= 0.0045, sorted(late)[-5:]


def test_a_ramps_frames_take_effect_when_their_own_bytes_have_arrived_acceleration_included():
    """A live move's frames are timed by the bytes each will take (``move_ramp``): on the
    ASC16, the first frame of a move at a new acceleration also tells each channel that (2
    bytes a joint: 8.3 ms more for four joints at 9600 baud), the frames after it do not. Each
    frame takes effect when the driver's own encoding of it, frame after frame, has arrived."""
    from melomotion.drivers.base import Command
    from melomotion.motion.commanded import move_ramp

    drv = get_driver("asc16")(AL5A, serial=object())
    caps = drv.capabilities()
    pose = dict(AL5A.home)
    for acc, first in ((20.0, 5), (20.0, 3), (42.0, 5), (None, 3)):  # bytes a joint
        targets = {n: pose[n] + 25.0 for n in ("base", "shoulder", "elbow", "head")}
        ramp = move_ramp(AL5A, caps, pose, targets, 1.0, acceleration=acc)
        assert len(ramp) > 3
        sizes = []
        for sp in ramp:
            data = drv.encode([Command(sp.send_t, sp.targets, None, sp.acceleration)])
            assert sp.t - sp.send_t == pytest.approx(drv.transmit_time(len(data)) + caps.latency)
            sizes.append(len(data) // len(sp.targets))
        assert sizes == [first] + [3] * (len(ramp) - 1), (acc, sizes)
        pose = dict(ramp[-1].targets)


@pytest.mark.parametrize("robot_name, ctrl", [("al5a", "asc16"), ("khr1", "rcb1")])
def test_a_ramp_planned_first_frame_first_is_the_ramp_planned_whole(robot_name, ctrl):
    """A live note's first frame leaves before the rest of its ramp is planned
    (``move_ramp(first_only=True)``, then :meth:`Ramp.complete`): the ramp holds its first
    set-point alone until then, and completed it is the whole ramp's, set-point for set-point,
    over random moves between random poses, from rest and taking over a move in flight, with
    and without an acceleration."""
    import random

    from melomotion.motion.commanded import move_ramp

    robot = load_robot(robot_name)
    rng = random.Random(3)

    def pose():
        return {j.name: rng.uniform(j.min, j.max) for j in robot.joints}

    for k in range(40):
        caps = get_driver(ctrl)(robot, serial=object()).capabilities()
        a, b = pose(), pose()
        velocity = {j.name: rng.uniform(-30, 30) for j in robot.joints} if k % 2 else None
        acc = rng.choice([None, 10.0, 40.0])
        kw = {"wire_free": 0.5, "acceleration": acc, "velocity": velocity}
        whole = move_ramp(robot, caps, a, b, 0.52, **kw)
        caps = get_driver(ctrl)(robot, serial=object()).capabilities()  # a fresh memo
        lazy = move_ramp(robot, caps, a, b, 0.52, first_only=True, **kw)
        assert list(lazy) == whole[:1] and len(whole) > 1
        assert lazy.complete() == whole and lazy.complete() == whole  # once only
        assert lazy.end == whole.end
