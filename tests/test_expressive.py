"""The expressive preset's rules on constructed melodies, breathing, shaping, and expressive
against thesis on corpus pieces and the bundled songs."""

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from conftest import CORPUS_PIECES

from melomotion.analysis import analyze
from melomotion.choreography import dance
from melomotion.choreography.ambient import AMP_SHARE, F_BREATH, add_breathing
from melomotion.evaluate import evaluate, flatten
from melomotion.motion import simulate
from melomotion.motion.shaping import band_gains, shape
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import load_robot

AL5A, KHR1 = load_robot("al5a"), load_robot("khr1")
SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))


def _melody(pitches, vel=None, step=480, dur=400, gap_after=None):
    notes, t = [], 0
    for k, p in enumerate(pitches):
        v = vel[k] if vel else 90
        notes.append((t, dur, p, v, 64))
        t += step
        if gap_after is not None and k == gap_after:
            t += 4 * 480
    return analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))


def _base_angles(perf):
    return [c.targets["base"] for c in perf.cues if c.cause.get("kind") == "note"]


def test_rising_scale_moves_up_and_falling_moves_down():
    up = dance(_melody([60, 62, 64, 65, 67, 69, 71, 72]), AL5A, preset="expressive")
    down = dance(_melody([72, 71, 69, 67, 65, 64, 62, 60]), AL5A, preset="expressive")
    assert np.all(np.diff(_base_angles(up)) > 0)  # base: up/outward is positive
    assert np.all(np.diff(_base_angles(down)) < 0)
    # the shoulder (negative-only, home at its top) rises toward home with the melody
    sh = [c.targets["shoulder"] for c in up.cues if c.cause.get("kind") == "note"]
    assert np.all(np.diff(sh) >= -1e-9) and sh[-1] > sh[0]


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
    from melomotion.choreography.ambient import Perlin1D, breathing_offset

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


def test_expressive_against_thesis_on_corpus_and_bundled(corpus_midi):
    songs = [corpus_midi[p] for p in CORPUS_PIECES[:10]] + [
        SONGS / "mozart_k545.mid",
        SONGS / "beethoven_5.mid",
    ]
    rows = []
    for song in songs:
        a = analyze(read_song(song))
        th = flatten(evaluate(dance(a, AL5A, preset="thesis"), a))
        ex = flatten(evaluate(dance(a, AL5A, preset="expressive"), a))
        rows.append((th, ex))
        assert ex["safety.reached_share"] == 1.0
        assert abs(ex["timing.mean_asynchrony_ms"]) < 20
        assert ex["safety.limit_violations"] == 0 and ex["safety.speed_violations"] == 0
        assert ex["expression.distinct_poses"] > th["expression.distinct_poses"]
    assert np.mean([th["safety.reached_share"] for th, _ in rows]) < 1.0  # the thesis preset is not
    ex_corr = np.mean([ex["expression.energy_loudness_spearman"] for _, ex in rows])
    th_corr = np.mean([th["expression.energy_loudness_spearman"] for th, _ in rows])
    assert ex_corr > th_corr
