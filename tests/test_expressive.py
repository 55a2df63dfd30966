"""The expressive preset's rules on constructed melodies, breathing, shaping, and expressive
against thesis on corpus pieces and the bundled songs."""

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from conftest import DYNAMIC_PIECES

from melomotion.analysis import analyze
from melomotion.choreography import dance
from melomotion.evaluate import evaluate, flatten
from melomotion.motion import simulate
from melomotion.motion.ambient import AMP_SHARE, F_BREATH, add_breathing
from melomotion.motion.shaping import band_gains, shape
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import load_robot

AL5A, KHR1 = load_robot("al5a"), load_robot("khr1")
SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))


def _melody(pitches, vel=None, step=480, dur=400, gap_after=None, program=None):
    notes, t = [], 0
    for k, p in enumerate(pitches):
        v = vel[k] if vel else 90
        notes.append((t, dur, p, v, 64))
        t += step
        if gap_after is not None and k == gap_after:
            t += 4 * 480
    return analyze(build_score([RawTrack("m", notes, 0, False, 0, program)], TempoMap(480)))


def _base_angles(perf):
    return [c.targets["base"] for c in perf.cues if c.cause.get("kind") == "note"]


def _note_angles(perf, joint):
    return [c.targets[joint] for c in perf.cues if c.cause.get("kind") == "note"]


def test_rising_scale_moves_up_and_falling_moves_down():
    up = dance(_melody([60, 62, 64, 65, 67, 69, 71, 72]), AL5A, preset="expressive")
    down = dance(_melody([72, 71, 69, 67, 65, 64, 62, 60]), AL5A, preset="expressive")
    # the AL5A's shoulder and elbow (negative-only, home at their top) rise toward home with a
    # rising melody and sink with a falling one
    for joint in ("shoulder", "elbow"):
        assert np.all(np.diff(_note_angles(up, joint)) >= -1e-9)
        assert _note_angles(up, joint)[-1] > _note_angles(up, joint)[0] + 10
        assert np.all(np.diff(_note_angles(down, joint)) <= 1e-9)
        assert _note_angles(down, joint)[-1] < _note_angles(down, joint)[0] - 10
    # the sideways base sways from side to side on the notes, its centre moving up the contour
    base = np.array(_note_angles(up, "base"))
    assert np.all(np.sign(np.diff(base))[1:] == -np.sign(np.diff(base))[:-1])
    centres = (base[1:] + base[:-1]) / 2
    assert centres[-1] > centres[0]
    # the KHR-1 raises its arms (shoulder pitch, positive-only) on a rising melody
    k_up = dance(_melody([60, 62, 64, 65, 67, 69, 71, 72]), KHR1, preset="expressive")
    for joint in ("l_shoulder_pitch", "r_shoulder_pitch"):
        angles = _note_angles(k_up, joint)
        # (how far: in proportion to how loud the song sounds, a steady mezzo-forte here)
        assert np.all(np.diff(angles) >= -1e-9) and angles[-1] > angles[0] + 12


def test_a_rest_stops_the_motion_within_one_servo_update():
    a = _melody([60, 64, 67, 72, 67, 64], gap_after=2, dur=300)
    perf = dance(a, AL5A, preset="expressive")
    holds = [c for c in perf.cues if c.cause.get("rule") == "rests stop the motion"]
    assert holds
    traj = simulate(perf, rate=1000)
    for h in holds:
        i = int(np.searchsorted(traj.t, h.t + 0.02))  # one 50 Hz servo update after the note-off
        assert np.abs(traj.qd[i]).max() < 1.0
    # a rest of two beats or more returns home afterwards
    assert any(c.cause.get("rule") == "long rests return home" for c in perf.cues)


def test_a_crescendo_grows_the_amplitude():
    pitches = [60, 67] * 6
    cresc = dance(_melody(pitches, vel=list(range(30, 126, 8))), AL5A, preset="expressive")
    amps = [c.cause["amplitude"] for c in cresc.cues if c.cause.get("kind") == "note"]
    assert amps[-1] > 1.8 * amps[0] and np.polyfit(range(len(amps)), amps, 1)[0] > 0
    spans = np.abs(np.diff(_base_angles(cresc)))
    assert spans[-3:].mean() > spans[:3].mean()


def test_every_cue_is_reachable_or_scaled_and_lands_on_its_note():
    a = analyze(read_song(SONGS / "mozart_k545.mid"))
    for robot in (AL5A, KHR1):
        perf = dance(a, robot, preset="expressive")
        res = flatten(evaluate(perf, a))
        assert res["safety.reached_share"] == 1.0
        assert abs(res["timing.mean_asynchrony_ms"]) < 20
        assert res["safety.limit_violations"] == 0 and res["safety.speed_violations"] == 0
        assert any(c.cause.get("scaled", 1) < 1 for c in perf.cues)  # some amplitudes were scaled


def test_breathing_bounds_and_absent_while_notes_play():
    a = _melody([60, 64, 67, 72, 67, 64, 60, 55], gap_after=3)
    perf = add_breathing(dance(a, KHR1, preset="expressive"))
    amb = [
        c
        for c in perf.cues
        if c.cause.get("kind") == "ambient" and c.cause["rule"] == "breathing when idle"
    ]
    assert amb
    for c in amb:
        for j, v in c.targets.items():
            joint = KHR1.joint(j)
            assert joint.min < v < joint.max
    # within a window the sway stays within its amplitude around the pose it started from
    windows, cur = [], [amb[0]]
    for a_, b_ in zip(amb, amb[1:], strict=False):
        if b_.t - a_.t > 0.15:
            windows.append(cur)
            cur = []
        cur.append(b_)
    windows.append(cur)
    for w in windows:
        for j in w[0].targets:
            joint = KHR1.joint(j)
            assert np.ptp([c.targets[j] for c in w]) <= 1.4 * AMP_SHARE * (joint.max - joint.min)
    sounding = [(n.start_s, n.end_s) for n in a.track.notes]
    assert not any(s <= c.t <= e for c in amb for s, e in sounding)
    # the sway itself: a dominant frequency of 0.25 Hz, within its amplitude
    from melomotion.motion.ambient import Perlin1D, breathing_offset

    noise = Perlin1D(0)
    t = np.arange(0, 40, 0.1)
    x = np.array([breathing_offset(v, 3.0, noise) for v in t])
    spec = np.abs(np.fft.rfft(x - x.mean()))
    assert np.fft.rfftfreq(len(x), 0.1)[np.argmax(spec)] == pytest.approx(F_BREATH, abs=0.03)
    assert x.min() >= -1.4 and x.max() <= 3.0 * 1.4


def test_shaping_identity_exaggerate_calm():
    a = analyze(read_song(SONGS / "beethoven_5.mid"))
    perf = dance(a, AL5A, preset="expressive")
    same = shape(perf, exaggerate=1.0, calm=1.0)
    assert same.cues == perf.cues  # all band gains 1: the input exactly
    x = list(np.sin(np.linspace(0, 9, 50)) * 20)
    assert band_gains(x, [1.0, 1.0, 1.0]) == x
    big = shape(perf, exaggerate=1.5)

    def rom(p):
        return np.ptp([c.targets["shoulder"] for c in p.cues if "shoulder" in c.targets])

    assert rom(big) > rom(perf)
    calm = shape(perf, calm=0.3)

    def jerk(p):  # third difference of the commanded base angle, cue to cue
        pose, seq = 0.0, []
        for c in p.cues:
            pose = c.targets.get("base", pose)
            seq.append(pose)
        return float(np.abs(np.diff(seq, 3)).mean())

    assert jerk(calm) < 0.8 * jerk(perf)
    smooth = shape(perf, smooth=(0.0, 0.0, 0.0))
    assert len(smooth.cues) > len(perf.cues) and all(
        AL5A.joint(j).contains(v) for c in smooth.cues for j, v in c.targets.items()
    )
    slow = shape(perf, timewarp=2.0)
    assert slow.cues[-1].t == pytest.approx(perf.cues[-1].t * 2)


@pytest.mark.slow
def test_expressive_against_thesis_on_corpus_and_bundled(corpus_midi):
    """Judged by ear: each song rendered as the show plays it (FluidSynth; CI's TimGM6mb font,
    not the FluidR3 the preset's loudness model was measured on), the motion energy of the
    simulated trajectory against the RMS level of that audio. The expressive preset follows the
    sound, beats its shuffled twin and the thesis preset, and still lands every cue on time."""
    from melomotion.music.synth import song_audio

    songs = [corpus_midi[p] for p in DYNAMIC_PIECES] + [
        SONGS / "mozart_k545.mid",
        SONGS / "beethoven_5.mid",
    ]
    rows = []
    for song in songs:
        a = analyze(read_song(song))
        samples, sr, how = song_audio(song)
        assert how.startswith("fluidsynth")
        th = flatten(evaluate(dance(a, AL5A, preset="thesis"), a, audio=(samples, sr)))
        ex = flatten(evaluate(dance(a, AL5A, preset="expressive"), a, audio=(samples, sr)))
        rows.append((th, ex))
        assert ex["safety.reached_share"] == 1.0
        assert abs(ex["timing.mean_asynchrony_ms"]) < 10
        assert ex["safety.limit_violations"] == 0 and ex["safety.speed_violations"] == 0
        assert ex["expression.distinct_poses"] > th["expression.distinct_poses"]
    assert np.mean([th["safety.reached_share"] for th, _ in rows]) < 1.0  # the thesis preset is not
    ex_rho = [ex["expression.energy_loudness_spearman"] for _, ex in rows]
    th_rho = [th["expression.energy_loudness_spearman"] for th, _ in rows]
    assert np.mean(ex_rho) >= 0.45 and np.mean(ex_rho) > np.mean(th_rho) + 0.25
    above = [
        ex["expression.energy_loudness_spearman"] > ex["expression.energy_loudness_twin_p95"]
        for _, ex in rows
    ]
    assert sum(above) >= 0.8 * len(rows)


def test_a_chorale_at_one_velocity_has_no_loudness_to_follow(corpus_midi):
    a = analyze(read_song(corpus_midi["bach/bwv66.6"]))
    res = evaluate(dance(a, AL5A, preset="expressive"), a)
    assert res["expression"]["energy_note_loudness_spearman"] is None
    assert res["expression"]["energy_note_loudness_spearman_100ms"] is not None
    assert res["expression"]["energy_loudness_spearman"] is None  # no audio given


def test_a_melody_rest_over_a_playing_accompaniment_is_an_interlude():
    melody = [(0, 400, 72, 90, 64), (480, 400, 74, 90, 64), (4320, 400, 76, 90, 64)]
    bass = [(t, 200, 48 + (t // 240) % 5, 80, 64) for t in range(0, 4800, 240)]
    a = analyze(
        build_score(
            [RawTrack("melody", melody, 0, False, 0), RawTrack("bass", bass, 1, False, 1)],
            TempoMap(480),
        ),
        track=0,
    )
    assert a.rests  # the melody rests between beats 2 and 9 ...
    perf = dance(a, AL5A, preset="expressive")
    r = a.rests[0]
    inside = [c for c in perf.cues if r.start_s < c.t < r.end_s]
    # ... but the bass plays on, so its line leads the dance there and nothing stops
    assert sum("interlude" in c.cause.get("rule", "") for c in inside) >= 8
    assert not any(c.cause.get("kind") == "rest" for c in perf.cues)


def test_held_notes_keep_the_pulse_and_louder_moves_faster():
    # two held notes of four beats each, soft then loud, over the same interval, on an
    # instrument that holds its level (strings: a piano's held note fades, and so would the motion)
    a = _melody(
        [60, 67, 60, 67], vel=[40, 40, 120, 120], step=4 * 480, dur=4 * 480 - 10, program=48
    )
    perf = dance(a, AL5A, preset="expressive")
    pulses = [c for c in perf.cues if c.cause.get("kind") == "pulse"]
    assert len(pulses) >= 6 and all(set(c.targets) == {"base", "head"} for c in pulses)
    traj = simulate(perf, rate=100)
    energy = (traj.qd**2).sum(axis=1)  # the evaluator's motion energy
    t, half = traj.t, a.duration_s / 2
    soft, loud = energy[(t > 0.5) & (t < half)].mean(), energy[(t > half) & (t < 2 * half)].mean()
    assert soft < 0.7 * loud
    res = flatten(evaluate(perf, a))
    assert res["safety.reached_share"] == 1.0 and res["safety.speed_violations"] == 0


def test_every_cue_names_a_stable_rule_and_the_rules_follow_the_music():
    """Each expressive cue carries ``cause.rule_id`` from the preset's table, and the identifier
    says what the melody did: rising notes are ``note.rising``, falling ones ``note.falling``,
    a long rest stops (``rest.stop``) and then goes home (``rest.home``)."""
    from melomotion.choreography.expressive import RULES

    a = _melody([60, 62, 64, 65, 67, 65, 64, 62, 62, 60], gap_after=4)
    perf = dance(a, AL5A, preset="expressive")
    ids = [c.cause["rule_id"] for c in perf.cues]
    assert set(ids) <= set(RULES)
    notes = [c for c in perf.cues if c.cause["kind"] == "note"]
    pitches = [c.cause["pitch"] for c in notes]
    for prev, cur, c in zip(pitches, pitches[1:], notes[1:], strict=False):
        want = "note.rising" if cur > prev else "note.falling" if cur < prev else "note.repeated"
        assert c.cause["rule_id"] == want
    k = ids.index("rest.stop")
    assert ids[k + 1] == "rest.home"
    stop, home = perf.cues[k], perf.cues[k + 1]
    for j in AL5A.dance_joints:  # toward home, all the way unless the step was scaled
        assert abs(home.targets[j.name] - j.home) <= abs(stop.targets[j.name] - j.home) + 1e-9
        if home.cause["scaled"] == 1:
            assert home.targets[j.name] == pytest.approx(j.home)


def test_the_preset_object_holds_the_tunables():
    """A tunable changed in the preset object changes the dance the way its docstring says: a
    smaller follower share shrinks the joints that do not lead; the parameters are written to
    the performance."""
    from dataclasses import replace

    from melomotion.choreography.expressive import ExpressivePreset
    from melomotion.choreography.free import _expressive

    a = _melody([60, 64, 67, 72, 67, 64, 60, 64, 67, 72, 67, 64] * 2)
    base = _expressive(a, KHR1, ExpressivePreset(), None)
    small = _expressive(a, KHR1, replace(ExpressivePreset(), follower_share=0.1), None)
    assert small.parameters["follower_share"] == 0.1 and base.parameters["follower_share"] == 0.45

    def spread(perf):  # the mean excursion from home of the joints whose group does not lead
        out = []
        for c in perf.cues:
            if c.cause["kind"] != "note":
                continue
            lead = c.cause["rule"].split("lead ")[1].split(")")[0]
            out += [
                abs(c.targets[j.name] - j.home)
                for j in KHR1.dance_joints
                if j.group != lead and j.directions != "both" and j.name in c.targets
            ]
        return sum(out) / len(out)

    assert spread(small) < 0.5 * spread(base)


def test_the_dance_follows_what_a_listener_hears():
    """By ear, on the bundled K. 545 opening rendered as the show plays it: the expressive
    preset's motion energy follows the sound's level, above its shuffled twin and the thesis
    preset's, and the old note-loudness figure is kept under its own name."""
    from melomotion.music.synth import song_audio

    song = SONGS / "mozart_k545.mid"
    a = analyze(read_song(song))
    x, sr, _how = song_audio(song)
    ex = flatten(evaluate(dance(a, AL5A, preset="expressive"), a, audio=(x, sr)))
    th = flatten(evaluate(dance(a, AL5A, preset="thesis"), a, audio=(x, sr)))
    assert ex["expression.energy_loudness_spearman"] > ex["expression.energy_loudness_twin_p95"]
    assert (
        ex["expression.energy_loudness_spearman"] > th["expression.energy_loudness_spearman"] + 0.2
    )
    assert "expression.energy_note_loudness_spearman" in ex


def _step_from_dynamics(vlim, accs, prev, want, window, dt, cap, margin):
    """The planner's step built from :mod:`melomotion.robots.dynamics` itself, as it read before
    the formulas were inlined into the hot loop."""
    from melomotion.robots.dynamics import fill_speed, move_time, reachable_distance

    need, fits = 1.0, set()
    for name, v in want.items():
        c = min(cap, vlim[name])
        f = fill_speed(v - prev[name], window, c, accs[name])
        if f < c:
            fits.add(name)
        need = max(need, f)
    speed = min(need, cap)
    out, smallest = {}, 1.0
    for name, v in want.items():
        if window <= dt and name in fits:
            out[name] = v
            continue
        vmax, a, step = min(speed, vlim[name]), accs[name], v - prev[name]
        if move_time(step, vmax, a) <= dt:
            out[name] = v
            continue
        scale = reachable_distance(dt, vmax, a) * margin / abs(step) if step else 1.0
        smallest = min(smallest, scale)
        out[name] = prev[name] + step * scale
    return out, speed, smallest


def test_inlined_step_is_the_servo_model_exactly():
    """The planner inlines move_time, reachable_distance and fill_speed for speed; on random
    moves (long and short, fitting and not, zero steps, dt under and over the window) it gives
    bit for bit what the dynamics module's own functions give."""
    import random

    from melomotion.choreography.expressive import _step

    rng = random.Random(7)
    names = ["a", "b", "c", "d"]
    for _ in range(5000):
        vlim = {n: rng.uniform(30, 400) for n in names}
        accs = {n: rng.uniform(50, 3000) for n in names}
        prev = {n: rng.uniform(-90, 90) for n in names}
        want = {n: prev[n] if rng.random() < 0.1 else rng.uniform(-90, 90) for n in names}
        window = rng.choice([0.0, rng.uniform(0.01, 2.0)])
        dt = rng.choice([window, rng.uniform(0.001, 2.0)])
        cap = rng.choice([math.inf, rng.uniform(5, 300)])
        margin = rng.uniform(0.9, 1.0)
        got = _step(vlim, accs, prev, want, window, dt, cap, margin)
        assert got == _step_from_dynamics(vlim, accs, prev, want, window, dt, cap, margin)
