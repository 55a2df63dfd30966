import json
import math

import pytest
from conftest import THESIS_MED
from hypothesis import given, settings
from hypothesis import strategies as st

from melomotion.analysis import analyze
from melomotion.choreography import Cue, Performance, dance, load_performance, performance_from_dict
from melomotion.errors import PerformanceError
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import builtin_robots, load_robot

ROBOTS = {name: load_robot(name) for name in builtin_robots()}


@pytest.mark.parametrize("source", ["med", "mid"])
def test_first_cue_on_al5a_in_asc16_counts(source, thesis_mid):
    path = THESIS_MED if source == "med" else thesis_mid
    perf = dance(analyze(read_song(path).with_tempo(120)), ROBOTS["al5a"])
    cue = perf.cues[0]
    assert cue.t == pytest.approx(1.9948, abs=5e-5)
    counts = {j: perf.robot.to_units("asc16", j, v) for j, v in cue.targets.items()}
    assert counts == pytest.approx(
        {"base": 2660, "shoulder": 1202.42, "elbow": 1202.42, "head": 2660}, abs=0.005
    )
    assert cue.acceleration == pytest.approx(44.375)
    assert cue.cause == {**cue.cause, "kind": "note", "tick": 1532, "pitch": 92, "velocity": 110}
    # thesis Table 5.4 row 2: the second event (Pos 5600) subtracts on the both-direction joints
    # and on the negative ones; 1636 - 5600 and 2560 - 5600 fall below zero counts, and the thesis
    # system took the absolute value before its 1000..2660 clamp, so all four joints are at 2660
    second = {j: perf.robot.to_units("asc16", j, v) for j, v in perf.cues[1].targets.items()}
    assert second == pytest.approx(
        {"base": 2660, "shoulder": 2660, "elbow": 2660, "head": 2660}, abs=0.005
    )
    assert perf.cues[1].cause["pos"] == pytest.approx(5600, abs=0.01)
    # a displacement that stays above zero counts is clamped as before: home 1636 - 1357.58
    third = {j: perf.robot.to_units("asc16", j, v) for j, v in perf.cues[2].targets.items()}
    assert third == pytest.approx(
        {"base": 2660, "shoulder": 2560 - 1357.58, "elbow": 2560 - 1357.58, "head": 2660}, abs=0.01
    )


def test_khr1_dance_moves_only_dance_joints_in_allowed_directions(thesis_mid):
    bot = ROBOTS["khr1"]
    perf = dance(analyze(read_song(thesis_mid)), bot)
    dancers = {j.name for j in bot.dance_joints}
    for i, cue in enumerate(perf.cues):
        assert set(cue.targets) == dancers
        for name, v in cue.targets.items():
            j = bot.joint(name)
            if j.directions == "positive":
                assert v >= j.home
            elif j.directions == "negative":
                assert v <= j.home
            else:
                sign = 1 if i % 2 == 0 else -1
                raw = j.home + sign * cue.cause["pos"] * 60 / 1400
                cal = j.controllers["asc16"]
                if cal.zero + raw * cal.per_degree < 0:  # the thesis's abs() of negative counts
                    assert v == pytest.approx(
                        min(
                            max(
                                (-(cal.zero + raw * cal.per_degree) - cal.zero) / cal.per_degree,
                                j.min,
                            ),
                            j.max,
                        )
                    )
                else:
                    assert (v >= j.home) if sign > 0 else (v <= j.home)


scores = st.builds(
    lambda notes, tpb, tempos: build_score(
        [RawTrack("m", notes, 0, False, 0)], TempoMap(tpb, [(0, 500_000), *tempos])
    ),
    st.lists(
        st.tuples(
            st.integers(0, 20_000),
            st.integers(0, 3000),
            st.integers(0, 127),
            st.integers(1, 127),
            st.integers(0, 127),
        ),
        min_size=1,
        max_size=60,
    ),
    st.sampled_from([96, 120, 384, 480, 960]),
    st.lists(st.tuples(st.integers(0, 20_000), st.integers(150_000, 3_000_000)), max_size=4),
)


@settings(max_examples=80, deadline=None)
@given(score=scores, robot=st.sampled_from(sorted(ROBOTS)))
def test_dance_properties(score, robot, tmp_path_factory):
    bot = ROBOTS[robot]
    perf = dance(analyze(score), bot)
    notes = score.tracks[0].notes
    beats_with_notes = sorted({n.start_tick // score.ticks_per_beat for n in notes})
    # one cue per beat that has notes, in time order, at that beat's earliest onset
    assert [c.cause["beat"] for c in perf.cues] == beats_with_notes
    times = [c.t for c in perf.cues]
    assert times == sorted(times)
    for cue in perf.cues:
        for name, v in cue.targets.items():
            j = bot.joint(name)
            assert j.min <= v <= j.max and math.isfinite(v)
    # file round trip is exact
    path = tmp_path_factory.mktemp("perf") / "p.json"
    perf.save(path)
    again = load_performance(path)
    assert again.to_dict() == perf.to_dict()
    assert again.cues == perf.cues


def _perf_dict():
    perf = dance(analyze(read_song(THESIS_MED)), ROBOTS["al5a"])
    return json.loads(perf.to_json())


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.update(format="other"), "not a melomotion performance"),
        (lambda d: d.update(version=99), "version 99 is not supported"),
        (
            lambda d: d["cues"][0]["targets"].update(base=90.0),
            "base target 90 degrees is outside its limits",
        ),
        (lambda d: d["cues"][0]["targets"].update(wing=1.0), "has no joint 'wing'"),
        (lambda d: d["cues"][1].update(t=0.1), "comes before the previous cue"),
        (lambda d: d["cues"][0].update(t=-1), "must be a finite number >= 0"),
        (lambda d: d["cues"][0].update(acceleration="fast"), "acceleration"),
        (lambda d: d.pop("cues"), "'cues' is missing"),
        (lambda d: d.update(robot="khr1"), "does not match robot_model"),
        (lambda d: d["robot_model"]["joints"][0].update(min=50), "robot_model"),
    ],
)
def test_performance_schema_is_checked_on_load(mutate, message):
    d = _perf_dict()
    mutate(d)
    with pytest.raises(PerformanceError, match=message):
        performance_from_dict(d, "p.json")


def test_performance_constructor_is_the_safety_gate():
    bot = ROBOTS["al5a"]
    with pytest.raises(PerformanceError, match="outside its limits"):
        Performance(bot, "dance", "thesis", (Cue(0.0, {"shoulder": 10.0}),))
    ok = Performance(
        bot, "dance", "thesis", (Cue(0.0, {"shoulder": bot.joint("shoulder").clamp(10.0)}),)
    )
    assert ok.cues[0].targets["shoulder"] == bot.joint("shoulder").max


@pytest.mark.parametrize(
    "cause",
    [
        {"kind": "note", "rule": 'a "quoted" {"t": 1} rule'},  # the cut string, escaped in text
        {"kind": "edited", "was": [{"t": 1}, {"t": 2}]},  # nested objects that start with "t"
    ],
)
def test_performance_file_has_one_cue_per_line_whatever_the_causes(cause, tmp_path):
    """The file is written by one call of the C encoder and cut between cues; causes that hold
    the cut's own text, escaped or as nested objects, still give one cue per line and the same
    data back."""
    bot = ROBOTS["al5a"]
    home = dict(bot.home)
    cues = tuple(Cue(0.5 * k, home, 20.0, 30.0, None, dict(cause, k=k)) for k in range(5))
    perf = Performance(robot=bot, mode="dance", preset="expressive", cues=cues)
    text = perf.to_json()
    rest = text[text.index('"cues": [') :].splitlines()[1:]
    body = rest[: next(i for i, line in enumerate(rest) if line.strip().startswith("]"))]
    assert len(body) == len(cues)
    assert all(line.strip().startswith('{"t": ') for line in body)
    back = load_performance(perf.save(tmp_path / "p.json"))
    assert [c.to_dict() for c in back.cues] == [c.to_dict() for c in cues]
