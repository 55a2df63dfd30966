"""Servo model, MuJoCo physics, video and the scenario plots."""

import os
import subprocess
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from melomotion.analysis import analyze
from melomotion.choreography import Cue, Performance, dance, scenario
from melomotion.gestures import expand, load_library, load_scenario
from melomotion.motion import move_time, simulate
from melomotion.music import read_song
from melomotion.robots import load_robot

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
AL5A, KHR1 = load_robot("al5a"), load_robot("khr1")


def _one(robot, targets, t=0.5, acc=None, duration=2.0):
    return Performance(robot, "dance", "thesis", (Cue(t, targets, acc),), {"duration_s": duration})


@pytest.mark.parametrize("distance", [2.0, 10.0, 40.0, -25.0])
def test_unit_step_takes_the_trapezoid_time(distance):
    j = AL5A.joint("base")
    tr = simulate(_one(AL5A, {"base": distance}), rate=1000, lead="none")
    col = tr.column("base")
    arrived = tr.t[np.argmax(np.abs(col - distance) < 1e-6)]
    expected = move_time(distance, j.max_speed_dps, j.max_accel_dps2)
    assert (
        col.min() >= min(0, distance) - 1e-9 and col.max() <= max(0, distance) + 1e-9
    )  # no overshoot
    assert arrived - 0.5 == pytest.approx(expected, abs=0.005)  # within 5 steps of 1 kHz
    assert np.abs(tr.qd[:, 0]).max() <= j.max_speed_dps + 1e-6


def test_thesis_acceleration_scales_the_ramp():
    slow = simulate(_one(AL5A, {"base": 40.0}, acc=5), rate=1000, lead="none")
    fast = simulate(_one(AL5A, {"base": 40.0}, acc=50), rate=1000, lead="none")
    t_slow = slow.t[np.argmax(slow.column("base") >= 40 - 1e-6)]
    t_fast = fast.t[np.argmax(fast.column("base") >= 40 - 1e-6)]
    j = AL5A.joint("base")
    assert t_fast - 0.5 == pytest.approx(
        move_time(40, j.max_speed_dps, j.max_accel_dps2), abs=0.005
    )
    assert t_slow - 0.5 == pytest.approx(
        move_time(40, j.max_speed_dps, j.max_accel_dps2 * 5 / 50), abs=0.005
    )


def test_faster_than_the_servo_is_reported_not_reached():
    cues = tuple(Cue(0.5 + 0.05 * k, {"base": 40.0 if k % 2 == 0 else -25.0}) for k in range(10))
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": 1.5})
    traj = simulate(perf, lead="none")
    rep = traj.report
    assert rep.reached_share < 0.2
    assert not rep.reaches[0].reached and rep.reaches[0].error > 10
    assert rep.reaches[-1].reached  # the last one has time
    # the plan says which poses it left out (no time to move) instead of twitching toward them
    merged = [c for c in traj.plan.cues if c.status == "merged"]
    assert len(merged) >= 8 and all(c.merged_into is not None for c in merged)
    assert any(p.reason == "time" for p in traj.plan.passages)


def test_land_lead_makes_reachable_poses_arrive_on_the_note():
    perf = dance(analyze(read_song(SONGS / "mozart_k545.mid")), AL5A)
    on_time = simulate(perf, lead="land").report
    late = simulate(perf, lead="none").report

    def landings(rep):  # a cue whose joints all arrive lands when its slowest one does
        per: dict = {}
        full = rep.per_cue()
        for r in rep.reaches:
            if full[r.cue] and r.arrival is not None:
                per[r.cue] = max(per.get(r.cue, -1e9), r.arrival)
        return list(per.values())

    arrivals, without = landings(on_time), landings(late)
    # the thesis preset asks for moves longer than its beats: with the lead they still land, most
    # on their notes and the rest a little late (reported per cue); without it they land late
    assert abs(np.median(arrivals)) <= 0.05 and np.median(without) > 0.1
    assert max(arrivals) < max(without)
    assert on_time.reached_share >= 0.9 > late.reached_share
    # the expressive preset plans moves that fit: every pose lands on its note
    perf = dance(analyze(read_song(SONGS / "mozart_k545.mid")), AL5A, preset="expressive")
    traj = simulate(perf, lead="land")
    assert traj.plan.summary()["late"] == 0 and traj.report.reached_share == 1.0
    assert abs(np.median(landings(traj.report))) <= 0.005


# ---- physics ------------------------------------------------------------------------------------


@pytest.mark.slow
def test_every_builtin_gesture_runs_in_physics_without_warnings_or_collisions():
    from melomotion.sim import run_physics

    for robot in (AL5A, KHR1):
        lib = load_library(None, robot)
        for name in lib.gestures:
            uses = expand(
                __import__("melomotion.gestures", fromlist=["x"]).scenario_from_dict(
                    {"robot": robot.name, "sequence": [name]}
                ),
                lib,
                robot,
            )
            perf = scenario(uses, robot, None, spacing=0.6)
            rep = run_physics(perf)
            assert rep.warnings == {}, (robot.name, name)
            assert rep.collisions == [], (robot.name, name, rep.collisions)


@pytest.mark.parametrize(
    "song",
    ["mozart_k545.mid", pytest.param("beethoven_5.mid", marks=pytest.mark.slow)],  # 4 s each
)
@pytest.mark.parametrize("robot", [AL5A, KHR1], ids=["al5a", "khr1"])
def test_bundled_performances_in_physics_agree_with_the_servo_model(song, robot):
    from melomotion.sim import run_physics

    perf = dance(analyze(read_song(SONGS / song)), robot)
    rep = run_physics(perf)
    assert rep.warnings == {} and rep.collisions == [] and rep.limit_contacts == []
    # stated tolerance: the physics servos track the servo model within 3 deg RMS, 6 deg max
    # (thesis moves that need the joints' full acceleration to land are the hardest to track)
    assert max(rep.tracking_rms_deg.values()) < 3.0
    assert max(rep.tracking_max_deg.values()) < 6.0


def test_a_colliding_khr1_pose_is_reported_with_its_cue():
    from melomotion.sim import run_physics

    cues = (Cue(0.3, {"r_shoulder_pitch": 40.0}), Cue(1.0, {"l_elbow_roll": 80.0, "l_elbow": 90.0}))
    perf = Performance(KHR1, "dance", "thesis", cues, {"duration_s": 2.0})
    rep = run_physics(perf)
    assert ("l_forearm", "torso") in rep.collision_pairs
    assert all(c.cue == 1 for c in rep.collisions)


# ---- video --------------------------------------------------------------------------------------


def _probe(path):
    import imageio_ffmpeg

    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    r = subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-v",
            "error",
            "-i",
            str(path),
            "-vn",
            "-ac",
            "1",
            "-ar",
            "8000",
            "-f",
            "s16le",
            "-",
        ],
        capture_output=True,
    )
    return frames, secs, len(r.stdout) / 2 / 8000


def _frames_at(path, times, fps):
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    want = {int(round(t * fps)): t for t in times}
    out = {}
    for k, f in enumerate(gen):
        if k in want:
            out[want[k]] = np.frombuffer(f, np.uint8).reshape(meta["size"][1], meta["size"][0], 3)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("renderer", ["2d", "mujoco"])
def test_video_with_audio(renderer, tmp_path):
    from melomotion.render.video import gl_available, render_video

    if renderer == "mujoco":
        assert gl_available("al5a") or os.environ.get("MELOMOTION_NO_GL"), (
            "EGL should work on this machine"
        )
    song = SONGS / "beethoven_5.mid"
    perf = dance(analyze(read_song(song)), AL5A)
    out = tmp_path / "show.mp4"
    info = render_video(perf, out, audio=song, size=(320, 240), fps=24, renderer=renderer, tail=1.0)
    frames, secs, audio_s = _probe(out)
    assert info["renderer"] == renderer
    assert frames == info["frames"] and abs(secs - (perf.duration_s + 1.0)) <= 1 / 24 + 1e-6
    assert audio_s == pytest.approx(secs, abs=0.1)  # the song, as long as the video
    # frames at two cue times where the robot moved differ
    t1, t2 = perf.cues[2].t, perf.cues[3].t
    imgs = _frames_at(out, [t1 + 0.2, t2 + 0.2], 24)
    assert np.abs(imgs[t1 + 0.2].astype(int) - imgs[t2 + 0.2].astype(int)).mean() > 0.5


def test_scenario_figures_and_simulated_overlay(tmp_path):
    from melomotion.render import plot_performance, plot_scenario

    sc = load_scenario("examples/scenarios/khr1_thesis.yaml")
    uses = expand(sc, load_library(None, KHR1), KHR1)
    perf = scenario(uses, KHR1, analyze(read_song(SONGS / "beethoven_5.mid")))
    p = plot_scenario(perf, tmp_path / "fig521.png", joint="head_tilt")
    assert p.read_bytes()[:4] == b"\x89PNG"
    assert plot_performance(perf, tmp_path / "sim.png", simulated=True).stat().st_size > 20_000


@pytest.mark.slow
def test_cli_simulate_render_and_plots(cli, tmp_path):
    perf = tmp_path / "p.json"
    code, _, err = cli("dance", SONGS / "beethoven_5.mid", "--robot", "khr1", "-o", perf)
    assert code == 0, err
    code, out, err = cli("simulate", perf, "--report", "--physics", "-o", tmp_path / "tr.csv")
    assert code == 0, err
    assert "cues reached:" in out and "physics: 0 self-collisions" in out and "reached" in out
    header = (tmp_path / "tr.csv").read_text().splitlines()[0]
    assert header.startswith("t,head_tilt,head_pan")
    code, _, err = cli(
        "render",
        perf,
        "-o",
        tmp_path / "v.mp4",
        "--size",
        "320x240",
        "--fps",
        "12",
        "--renderer",
        "2d",
        "--no-audio",
    )
    assert code == 0, err and "2d renderer" in err
    code, _, err = cli("render", perf, "-o", tmp_path / "v.mp4", "--size", "321x240")
    assert code == 2 and "multiple of 16" in err
    code, _, err = cli("plot", perf, "--simulated", "-o", tmp_path / "s.png")
    assert code == 0, err
    code, _, err = cli("plot", perf, "--scenario", "-o", tmp_path / "f.png")
    assert code == 2 and "not a scenario performance" in err
    bad = tmp_path / "bad.json"
    data = perf.read_text().replace('"l_elbow": 0.0', '"l_elbow": 0.0')
    bad.write_text(data)
    collide = Performance(
        KHR1,
        "dance",
        "thesis",
        (Cue(0.5, {"l_elbow_roll": 80.0, "l_elbow": 90.0}),),
        {"duration_s": 1.5},
    )
    collide.save(bad)
    code, out, _ = cli("simulate", bad, "--physics")
    assert code == 1 and "collision at" in out and "l_forearm / torso (cue 0" in out


def test_the_video_sound_track_is_at_web_loudness(tmp_path):
    """The MP4's sound, decoded back by ffmpeg and measured with BS.1770 gating, is within 2 LU of
    -16 LUFS (the synthesised song alone is near -40), and no sample clips."""
    import imageio_ffmpeg

    from melomotion.music.level import integrated_loudness
    from melomotion.music.synth import song_audio
    from melomotion.render.video import render_video

    song = SONGS / "mozart_k545.mid"
    perf = dance(analyze(read_song(song)), AL5A)
    out = tmp_path / "loud.mp4"
    info = render_video(perf, out, audio=song, size=(160, 128), fps=12, renderer="2d")
    raw = subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-v",
            "error",
            "-i",
            str(out),
            "-vn",
            "-ac",
            "2",
            "-ar",
            "48000",
            "-f",
            "s16le",
            "-",
        ],
        capture_output=True,
        check=True,
    ).stdout
    pcm = np.frombuffer(raw, "<i2").astype(np.float64).reshape(-1, 2) / 32768
    assert integrated_loudness(pcm, 48000) == pytest.approx(-16.0, abs=2.0)
    assert np.abs(pcm).max() < 0.999
    before, sr, _ = song_audio(song)
    assert integrated_loudness(before, sr) < -25 and info["audio_gain_db"] > 9


@pytest.mark.parametrize("robot", [AL5A, KHR1], ids=["al5a", "khr1"])
def test_the_camera_keeps_the_whole_robot_in_the_picture(robot):
    """Rendered with MuJoCo's segmentation (which geom each pixel shows), at home, at every
    joint's limits and at random extreme poses: no pixel on the picture's edge shows the robot
    (the AL5A's raised head was cut off), and the robot fills a fair part of the picture."""
    import math as m
    import random

    mujoco = pytest.importorskip("mujoco")
    from melomotion.render.video import frame_camera, gl_available
    from melomotion.sim.physics import load_model

    if not gl_available(robot.name):
        pytest.skip("no GL on this machine")
    model, data = load_model(robot.name)
    w, h = 320, 240
    cam = frame_camera(model, data, robot, w, h)
    r = mujoco.Renderer(model, h, w)
    r.enable_segmentation_rendering()
    adr = {
        j.name: model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)]
        for j in robot.joints
    }
    rng = random.Random(7)
    poses = [dict(robot.home)] + [
        {**robot.home, j.name: v} for j in robot.joints for v in (j.min, j.max)
    ]
    poses += [
        {j.name: rng.choice((j.min, j.max)) if j.dance else j.home for j in robot.joints}
        for _ in range(20)
    ]
    robot_geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] != 0}
    try:
        for pose in poses:
            for n, a in adr.items():
                data.qpos[a] = m.radians(pose[n])
            mujoco.mj_forward(model, data)
            r.update_scene(data, camera=cam)
            seg = r.render()
            ids = seg[..., 0]
            is_robot = np.isin(ids, list(robot_geoms)) & (
                seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
            )
            edge = np.concatenate([is_robot[0], is_robot[-1], is_robot[:, 0], is_robot[:, -1]])
            assert not edge.any(), pose
            assert is_robot.mean() > 0.02
    finally:
        r.close()


@pytest.mark.parametrize("robot", [AL5A, KHR1], ids=["al5a", "khr1"])
def test_the_joint_by_joint_model_is_the_whole_robot_model_to_the_bit(robot, corpus_midi):
    """``follow`` integrates each joint alone and skips its rests; on a corpus piece, as the sim
    and the ramp-sending ASC16 command it, and on interrupted moves carried into an end stop,
    it gives what stepping every joint together gives (benchmarks/simulate_speed.py), bit for
    bit: positions, speeds and every cue's reach."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from simulate_speed import reference_follow, same

    from melomotion.cli import _capabilities
    from melomotion.motion import follow
    from melomotion.motion.commanded import IDEAL, SetPoint, plan_commands

    a = analyze(read_song(corpus_midi["bach/bwv66.6"]))
    perf = dance(a, robot, preset="expressive")
    j = robot.joints[0]
    hard = Performance(
        robot,
        "dance",
        "thesis",
        (Cue(0.2, {j.name: j.max}), Cue(0.3, {j.name: j.min}), Cue(0.4, {j.name: j.max})),
        {"duration_s": 3.0},
    )
    # set-points as a wire may carry them: each interrupts the last at full speed, one at half
    # speed, the last aims past the end stop (a joint's momentum then stops on its limit)
    hard_sps = [
        SetPoint(0.2, {j.name: np.float64(j.max)}, None, None, 0, True, 0.2),  # numpy's, too
        SetPoint(0.3, {j.name: j.min}, {j.name: j.max_speed_dps / 2}, 20, 1, True, 0.3),
        SetPoint(0.4, {j.name: j.max + 5}, None, None, 2, True, 0.4),
    ]
    asc16 = _capabilities("asc16", robot)
    runs = (
        (perf, plan_commands(perf, IDEAL).setpoints, 100.0),
        (perf, plan_commands(perf, asc16).setpoints, 30.0),  # ramps of set-points
        (hard, hard_sps, 1000.0),
    )
    for p, sps, rate in runs:
        fast, ref = follow(p, sps, rate=rate), reference_follow(p, sps, rate=rate)
        assert same(fast, ref), (p.mode, rate)
        assert len(fast.report.reaches) > 0
    tr = follow(hard, hard_sps, rate=1000)
    assert [r.reached for r in tr.report.reaches] == [False, False, False]  # each cut short
    assert tr.column(j.name).max() == j.max  # held by the end stop


def test_the_sim_drivers_present_angle_is_kept_not_walked():
    """:class:`melomotion.drivers.sim.SimDriver`: the angle after the last command is kept as
    commands are encoded, and equals the walk through the whole trace at any time from then
    on; earlier times are walked; a command out of time order turns the kept angle off, and
    the answers still equal the walk."""
    import random

    from melomotion.drivers import get_driver
    from melomotion.drivers.base import Command
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    drv = get_driver("sim")(robot, None)
    rng = random.Random(3)
    names = [j.name for j in robot.joints]
    t = 0.0
    for _ in range(400):
        t += rng.uniform(0.0, 0.3)
        picked = rng.sample(names, rng.randint(1, len(names)))
        targets = {n: robot.joint(n).clamp(rng.uniform(-90, 90)) for n in picked}
        speed = {n: rng.uniform(20, 200) for n in picked} if rng.random() < 0.5 else None
        drv.encode([Command(t, targets, speed)])
        later = t + rng.uniform(0.0, 1.0)
        for n in names:
            assert drv.position(n, later) == drv._walk(n, later)
            assert drv.position(n, t - 0.5) == drv._walk(n, t - 0.5)  # the past: walked
    moved = [drv.position(n, t + 0.01) for n in names]
    assert any(abs(v - robot.joint(n).home) > 1 for v, n in zip(moved, names, strict=True))
    drv.encode([Command(t - 1.0, {names[0]: 0.0})])  # out of time order
    assert not drv._ordered
    for n in names:
        assert drv.position(n, t + 2.0) == drv._walk(n, t + 2.0)


def test_the_sim_drivers_trace_keeps_its_last_commands_and_answers_the_same():
    """A long live drive does not grow the ``sim`` driver's memory without end: the trace keeps
    its last ``TRACE_KEEP`` entries (here 60) at least and twice that at most, its older ones
    folded into each joint's state after them. At any time from the oldest kept entry on, and
    after a command out of time order at any time after the last, the angles equal those of a
    driver that keeps all."""
    import random

    from melomotion.drivers import get_driver
    from melomotion.drivers.base import Command
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    short, full = get_driver("sim")(robot, None), get_driver("sim")(robot, None)
    short.TRACE_KEEP, full.TRACE_KEEP = 60, 10**9
    rng = random.Random(5)
    names = [j.name for j in robot.joints]
    t = 0.0
    for k in range(600):
        t += rng.uniform(0.0, 0.3)
        if k == 500:
            t -= 3.0  # one command out of time order: both walk from now on
        picked = rng.sample(names, rng.randint(1, len(names)))
        targets = {n: robot.joint(n).clamp(rng.uniform(-90, 90)) for n in picked}
        speed = {n: rng.uniform(20, 200) for n in picked} if rng.random() < 0.5 else None
        for drv in (short, full):
            drv.encode([Command(t, targets, speed)])
        assert len(short.trace) < 120 and short.folded + len(short.trace) == len(full.trace)
        assert len(short.trace) >= min(60, len(full.trace))
        later = [t + rng.uniform(0.0, 1.0)]  # and, in time order, a time among those kept
        between = [rng.uniform(short.trace[0][0], t)] if short._ordered else []
        for when in later + between:
            for n in names:
                assert short.position(n, when) == pytest.approx(full.position(n, when), abs=1e-9)
    assert short.folded > 400 and not short._ordered
