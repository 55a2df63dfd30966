"""Metrics with known answers, the thesis dance against shuffled cues, batch runs."""

import json
import random

import numpy as np
import pytest
from conftest import CORPUS_PIECES

from melomotion.analysis import analyze
from melomotion.batch import run_batch
from melomotion.choreography import Cue, Performance, dance
from melomotion.evaluate import evaluate, flatten, metrics
from melomotion.music import read_song
from melomotion.music.score import RawTrack, TempoMap, build_score
from melomotion.robots import load_robot

AL5A = load_robot("al5a")


def test_landing_on_every_onset_and_shifted_by_100_ms():
    onsets = np.arange(0.5, 20, 0.5)
    exact = metrics.asynchrony(onsets, onsets)
    assert exact["mean_asynchrony_ms"] == 0 and exact["p95_abs_asynchrony_ms"] == 0
    assert metrics.f_measure(onsets, onsets) == 1.0
    late = metrics.asynchrony(onsets, onsets + 0.1)
    assert late["mean_asynchrony_ms"] == pytest.approx(100) and late[
        "sd_asynchrony_ms"
    ] == pytest.approx(0, abs=1e-9)
    assert metrics.f_measure(onsets, onsets + 0.1) < 0.5
    assert metrics.f_measure(onsets, onsets + 0.05) == 1.0  # inside the 70 ms window


def test_random_motion_scores_the_chance_baseline():
    beats = np.arange(0.5, 60, 0.5)  # 120 bpm
    rng = np.random.default_rng(3)
    motion = np.sort(rng.uniform(0, 60, len(beats)))
    bas = metrics.beat_align_score(beats, motion, duration=60.0)
    sigma, ibi = 0.05, 0.5
    assert bas["beat_align_chance_music_to_motion"] == pytest.approx(
        np.sqrt(2 * np.pi) * sigma / ibi, abs=0.05
    )
    assert bas["beat_align_music_to_motion"] == pytest.approx(
        bas["beat_align_chance_music_to_motion"], abs=0.06
    )
    on_beat = metrics.beat_align_score(beats, beats, duration=60.0)
    assert on_beat["beat_align_music_to_motion"] == pytest.approx(1.0)


def test_energy_proportional_to_loudness_correlates_1_and_finds_the_lag():
    loud = np.abs(np.sin(np.linspace(0, 12, 300))) * 100 + 1
    assert metrics.spearman_with_lag(loud, 3 * loud, rate=10)["rho"] == pytest.approx(1.0)
    lagged = np.roll(loud, 4)  # energy follows loudness by 0.4 s
    res = metrics.spearman_with_lag(loud, lagged, rate=10)
    assert res["lag_s"] == pytest.approx(0.4) and res["rho_at_lag"] > 0.99


def test_motion_beats_are_speed_minima():
    t = np.arange(0, 4, 0.01)
    speed = np.abs(np.sin(np.pi * t))  # stops every second
    assert metrics.motion_beats(t, speed) == pytest.approx([1.0, 2.0, 3.0], abs=0.011)
    assert metrics.motion_beats(t, np.zeros_like(t)) == []


def _metronome(n=16, step=480):
    notes = [(k * step, 240, 60 + (k % 2) * 4, 90, 64) for k in range(n)]
    return analyze(build_score([RawTrack("m", notes, 0, False, 0)], TempoMap(480)))


def test_a_reachable_dance_lands_on_its_notes_end_to_end():
    a = _metronome()
    cues = tuple(
        Cue(e.t, {"base": 5.0 if k % 2 else -5.0}, cause={"kind": "note"})
        for k, e in enumerate(a.events)
    )
    perf = Performance(AL5A, "dance", "thesis", cues, {"duration_s": a.duration_s})
    res = evaluate(perf, a)
    assert (
        abs(res["timing"]["mean_asynchrony_ms"]) < 10
        and res["timing"]["p95_abs_asynchrony_ms"] < 15
    )
    assert res["timing"]["onset_f_measure"] == 1.0
    assert res["safety"]["limit_violations"] == 0 and res["safety"]["speed_violations"] == 0
    assert res["safety"]["reached_share"] == 1.0
    late = Performance(
        AL5A,
        "dance",
        "thesis",
        tuple(Cue(c.t + 0.1, c.targets, cause=c.cause) for c in cues),
        {"duration_s": a.duration_s},
    )
    res2 = evaluate(late, a)
    assert res2["timing"]["mean_asynchrony_ms"] == pytest.approx(0, abs=10)  # relative to its cues
    assert res2["timing"]["onset_f_measure"] < 0.5  # but off the music by 100 ms


def _shuffled(perf, seed):
    rng = random.Random(seed)
    end = perf.duration_s
    times = sorted(rng.uniform(0, end) for _ in perf.cues)
    return Performance(
        perf.robot,
        perf.mode,
        "shuffled",
        tuple(
            Cue(t, c.targets, c.acceleration, c.speed, c.duration, c.cause)
            for t, c in zip(times, perf.cues, strict=True)
        ),
        perf.source,
    )


@pytest.mark.slow
def test_thesis_dance_beats_shuffled_cues_on_timing(corpus_midi, cli, tmp_path):
    better = {"thesis": 0, "expressive": 0}
    pieces = CORPUS_PIECES[:10]
    for piece in pieces:
        a = analyze(read_song(corpus_midi[piece]))
        for preset in better:
            perf = dance(a, AL5A, preset=preset)
            real = flatten(evaluate(perf, a))
            fake = flatten(evaluate(_shuffled(perf, 1), a))
            if real["timing.onset_f_measure"] > fake["timing.onset_f_measure"]:
                better[preset] += 1
    # the thesis preset asks for moves longer than a beat on some chorales: sent to their end,
    # they land late (bwv101.7: 150 ms on average), so its onset F can fall to a shuffle's there
    assert better["thesis"] >= len(pieces) - 1
    assert better["expressive"] == len(pieces)
    # and compare shows it
    a_path = corpus_midi[pieces[0]]
    perf = dance(analyze(read_song(a_path)), AL5A)
    perf.save(tmp_path / "thesis.json")
    _shuffled(perf, 1).save(tmp_path / "shuffled.json")
    code, out, err = cli(
        "compare", tmp_path / "thesis.json", tmp_path / "shuffled.json", a_path, "--json"
    )
    assert code == 0, err
    d = json.loads(out)
    assert (
        d["thesis.json"]["timing"]["onset_f_measure"]
        > d["shuffled.json"]["timing"]["onset_f_measure"]
    )
    code, out, _ = cli("compare", tmp_path / "thesis.json", tmp_path / "shuffled.json", a_path)
    assert code == 0 and "timing.onset_f_measure" in out and "shuffled.json" in out


def test_evaluate_cli_json_groups(cli, tmp_path):
    song = tmp_path / "s.mid"
    from conftest import mido_file

    mido_file([[(k * 480, 240, 60 + k, 90, 64) for k in range(8)]]).save(song)
    cli("dance", song, "--robot", "al5a", "-o", tmp_path / "p.json")
    code, out, err = cli("evaluate", tmp_path / "p.json", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert set(d) == {"timing", "expression", "safety", "about"}
    for key in ("onset_f_measure", "mean_asynchrony_ms"):
        assert key in d["timing"]
    assert "energy_loudness_spearman" in d["expression"] and d["safety"]["limit_violations"] == 0
    assert d["expression"]["energy_loudness_twin_p95"] is not None  # measured by ear
    assert d["about"]["timing.mean_asynchrony_ms"]["unit"] == "ms"


def test_every_metric_has_a_unit_and_a_meaning(cli, tmp_path):
    """Each metric ``evaluate`` reports has an entry in ``METRICS`` (unit and one line), the table
    shows them, and no entry is left over for a metric that no longer exists."""
    from melomotion.evaluate import METRICS, about

    song = tmp_path / "s.mid"
    from conftest import mido_file

    mido_file([[(k * 480, 240, 60 + k, 30 + 7 * k, 64) for k in range(12)]]).save(song)
    perf = dance(analyze(read_song(song)), AL5A, preset="expressive")
    res = evaluate(perf, analyze(read_song(song)))
    for key in flatten(res):
        unit, meaning = about(key)
        assert unit and meaning, key
    assert set(METRICS) == {f"{g}.{k}" for g in ("timing", "expression", "safety") for k in res[g]}
    perf.save(tmp_path / "p.json")
    code, out, err = cli("evaluate", tmp_path / "p.json", song)
    assert code == 0, err
    assert "unit" in out and "meaning" in out and "deg^2/s^2" in out


def test_batch_with_a_corrupt_file_and_two_jobs(corpus_midi, tmp_path, cli):
    songs = tmp_path / "songs"
    songs.mkdir()
    for piece in CORPUS_PIECES[:5]:
        (songs / corpus_midi[piece].name).write_bytes(corpus_midi[piece].read_bytes())
    (songs / "broken.mid").write_bytes(b"MThd\x00\x00\x00\x06\x00\x01\x00\x05\x01\xe0MTrk")
    out = tmp_path / "out"
    code, _, err = cli("batch", songs, "--robot", "al5a", "--jobs", "2", "-o", out)
    assert code == 0, err
    assert "5 of 6 songs done" in err and "broken.mid: truncated" in err
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 7 and rows[0].startswith("song,ok,seconds,timing.")
    assert (out / "failures.txt").read_text().startswith("broken.mid: ")
    assert len(list(out.glob("*.json"))) == 5


@pytest.mark.slow
def test_batch_on_a_local_dask_cluster(corpus_midi, tmp_path):
    from dask.distributed import LocalCluster

    songs = tmp_path / "songs"
    songs.mkdir()
    for piece in CORPUS_PIECES[:3]:
        (songs / corpus_midi[piece].name).write_bytes(corpus_midi[piece].read_bytes())
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        results = run_batch(
            songs,
            tmp_path / "out",
            robot="khr1",
            mode="improvise",
            dask_address=cluster.scheduler_address,
        )
    assert [r.ok for r in results] == [True] * 3
    assert all(r.metrics["safety.limit_violations"] == 0 for r in results)
