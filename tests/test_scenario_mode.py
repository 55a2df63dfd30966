"""Scenario mode (thesis 5.3.4), the mechanical baseline, and sigmoid transitions."""

from importlib import resources
from pathlib import Path

import pytest

from melomotion.analysis import analyze
from melomotion.choreography import load_performance, scenario
from melomotion.choreography.scene import flatten
from melomotion.gestures import expand, load_library, load_scenario, scenario_from_dict
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import load_robot

KHR1 = load_robot("khr1")
SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
THESIS = load_scenario("examples/scenarios/khr1_thesis.yaml")
USES = expand(THESIS, load_library(None, KHR1), KHR1)


@pytest.mark.parametrize("song", ["mozart_k545.mid", "beethoven_5.mid"])
def test_thesis_scenario_with_each_bundled_song(song, tmp_path):
    a = analyze(read_song(SONGS / song))
    factor = 0.1
    perf = scenario(USES, KHR1, a, factor=factor)
    slots = flatten(USES)
    moving = [(k, s) for k, s in enumerate(slots) if s.hold is None]
    # stroke count preserved: one cue per moving stroke, the scenario's own data points
    assert len(perf.cues) == len(moving)
    markers, last = a.markers, a.markers[-1]
    for cue, (k, slot) in zip(perf.cues, moving, strict=True):
        lap, i = divmod(k, len(markers))
        assert cue.t == pytest.approx(markers[i] + lap * last)  # stroke k at time marker k
        assert cue.acceleration == pytest.approx(a.events[i].acc)
        assert set(cue.targets) == set(slot.pose)
        off = a.events[i].pos * factor * 60 / 1400
        for j, v in cue.targets.items():
            joint = KHR1.joint(j)
            orig = slot.pose[j]
            assert joint.min <= v <= joint.max
            if not joint.dance:
                assert v == orig
            elif v not in (joint.min, joint.max):
                assert abs(v - orig) == pytest.approx(off)  # original +/- Pos * factor
            if joint.directions == "positive" and joint.dance:
                assert v >= orig
    assert load_performance(perf.save(tmp_path / "p.json")).cues == perf.cues


def test_more_strokes_than_markers_wrap_around():
    notes = [(i * 480, 240, 72, 90, 64) for i in range(5)]
    a = analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))
    perf = scenario(USES, KHR1, a)
    times = [c.t for c in perf.cues]
    assert times == sorted(times) and len(perf.cues) == 60
    # marker k of lap L is marker (k mod 5) + L * last marker (2.0 s)
    assert [c.cause["marker"] for c in perf.cues[:6]] == [0, 1, 2, 3, 4, 0]
    assert perf.cues[5].t == pytest.approx(0.0 + 2.0)


def test_baseline_is_evenly_spaced_and_unmodified():
    perf = scenario(USES, KHR1, None, spacing=0.5)
    slots = flatten(USES)
    moving = [(k, s) for k, s in enumerate(slots) if s.hold is None]
    assert [c.t for c in perf.cues] == pytest.approx([k * 0.5 for k, _ in moving])
    assert all(
        c.targets == s.pose and c.duration == 0.5
        for c, (_, s) in zip(perf.cues, moving, strict=True)
    )
    assert perf.preset == "baseline"


def _held(perf, t):
    """The commanded pose at time t (zero-order hold of the cues)."""
    pose = dict(KHR1.home)
    for c in perf.cues:
        if c.t > t + 1e-12:
            break
        pose.update(c.targets)
    return pose


@pytest.mark.parametrize("song", [None, "beethoven_5.mid", "mozart_k545.mid"])
@pytest.mark.parametrize("overlap", [0.1, 0.5])
def test_blended_boundaries_respect_speed_limits(song, overlap):
    a = analyze(read_song(SONGS / song)) if song else None
    perf = scenario(USES, KHR1, a, blend="sigmoid", overlap=overlap)
    blends = [c for c in perf.cues if c.cause.get("kind") == "blend"]
    assert blends, "no boundary was blended"
    # every gesture boundary: from the last stroke before the blend to its end, sampled at 100 Hz
    windows = []
    for pair in sorted({(c.cause["from_use"], c.cause["to_use"]) for c in blends}):
        ts = [c.t for c in blends if (c.cause["from_use"], c.cause["to_use"]) == pair]
        # from just after the last stroke before the blend (a stroke is a jump by definition) to
        # just after the blend, with the sampling phase half a step off the blend grid
        windows.append((ts[0] - 0.005, ts[-1] + 0.005))
    for t0, t1 in windows:
        n = round((t1 - t0) / 0.01)
        prev = _held(perf, t0)
        for k in range(1, n + 1):
            cur = _held(perf, t0 + k * 0.01)
            for j, v in cur.items():
                limit = KHR1.joint(j).max_speed_dps * 0.01
                assert abs(v - prev[j]) <= limit + 1e-6, (t0 + k * 0.01, j, v, prev[j])
            prev = cur
    # the blend replaces recoveries: the first gesture never quite reaches home before the next
    assert all(
        c.cause.get("phase") != "recovery"
        or c.cause["use"] not in {b.cause["from_use"] for b in blends}
        for c in perf.cues
    )


def test_blend_is_a_sigmoid_from_one_pose_to_the_next():
    sc = scenario_from_dict({"robot": "khr1", "sequence": ["head_updown", "head_leftright"]})
    uses = expand(sc, load_library(None, KHR1), KHR1)
    perf = scenario(uses, KHR1, None, spacing=1.0, blend="sigmoid", overlap=0.5)
    blends = [c for c in perf.cues if c.cause.get("kind") == "blend"]
    alphas = [c.cause["alpha"] for c in blends]
    assert alphas == sorted(alphas) and alphas[-1] == pytest.approx(1.0)
    # starts from the last nod pose (tilt 20) and ends at the head shake's preparation (pan 40)
    assert blends[-1].targets["head_pan"] == pytest.approx(40.0)
    assert blends[-1].targets["head_tilt"] == pytest.approx(0.0)
    assert blends[0].t == pytest.approx(3.0 - 0.5 + 0.01)


@pytest.mark.slow
def test_expressive_modulation_of_scenario_and_improvise(corpus_midi):
    import numpy as np

    from melomotion.choreography import improvise
    from melomotion.evaluate import evaluate
    from melomotion.evaluate import flatten as flat_metrics

    lib = load_library(None, KHR1)
    for song in (corpus_midi["schubert/Lindenbaum"], SONGS / "mozart_k545.mid"):
        a = analyze(read_song(song))
        for make in (
            lambda p, a=a: scenario(USES, KHR1, a, preset=p),
            lambda p, a=a: improvise(a, KHR1, lib, preset=p),
        ):
            th, ex = make("thesis"), make("expressive")
            assert ex.preset == "expressive" and th.preset == "thesis"
            m_th, m_ex = flat_metrics(evaluate(th, a)), flat_metrics(evaluate(ex, a))
            # the same strokes at the same markers, now reachable and landing on their notes
            assert [c.cause.get("marker") for c in ex.cues] == [
                c.cause.get("marker") for c in th.cues
            ]
            # the thesis's strokes are sent to their end too (the commanded trajectory never
            # shortens a move), so they are reached, but late: the expressive ones land on time
            assert m_ex["safety.reached_share"] == 1.0 >= m_th["safety.reached_share"]
            assert abs(m_ex["timing.mean_asynchrony_ms"]) < 20 < m_th["timing.mean_asynchrony_ms"]
            assert m_ex["safety.limit_violations"] == m_ex["safety.speed_violations"] == 0
            assert all(
                c.cause["modulation"] == "expressive"
                for c in ex.cues
                if c.cause.get("kind") == "gesture"
            )
    # a crescendo grows the gestures
    notes = [(k * 480, 400, 60 + (k % 5), 30 + 6 * k, 64) for k in range(16)]
    a = analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))
    perf = scenario(USES, KHR1, a, preset="expressive")
    gestures = [c for c in perf.cues if c.cause.get("kind") == "gesture"]
    first_lap = [c for c in gestures if c.t <= a.events[-1].t]  # before the markers wrap around
    gains = [c.cause["gain"] for c in first_lap]
    assert len(gains) >= 8
    assert np.polyfit(range(len(gains)), gains, 1)[0] > 0 and gains[-1] > gains[0]
