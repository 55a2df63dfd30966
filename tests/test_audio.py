"""Audio songs: transcription accuracy against MIDI ground truth (rendered with FluidSynth), every
mode from a recording, the formats and the bad inputs."""

import json
import shutil
import subprocess
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from melomotion.analysis import analyze
from melomotion.errors import InputError
from melomotion.music import read_song
from melomotion.music.audio import read_audio

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
# the targets hold on FluidR3 renders (Debian's fluid-soundfont-gm, which apt installs with
# fluidsynth); the small TimGM6mb font sounds poorer and its pitch target is lower
FONTS = ("/usr/share/sounds/sf2/FluidR3_GM.sf2", "/usr/share/sounds/sf2/TimGM6mb.sf2")
FONT = next((f for f in FONTS if Path(f).is_file()), None)
PITCH_TARGET = 0.80 if FONT == FONTS[0] else 0.75


def _render(mid: Path, out: Path) -> Path:
    assert shutil.which("fluidsynth") and FONT, "the test command installs fluidsynth and TimGM6mb"
    wav = out / (mid.stem + ".wav")
    subprocess.run(
        ["fluidsynth", "-ni", "-q", "-r", "22050", "-F", str(wav), FONT, str(mid)], check=True
    )
    return wav


def _scores(mid: Path, wav: Path, analyzer: str | None = None):
    import mir_eval

    ref = read_song(mid)
    song = read_song(wav, analyzer=analyzer)
    onsets = np.unique(np.round([n.start_s for t in ref.tracks for n in t.notes], 3))
    beats = np.array(
        [
            ref.tempo_map.tick_to_seconds(b * ref.ticks_per_beat)
            for b in range(int(ref.end_tick / ref.ticks_per_beat) + 1)
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        onset_f = mir_eval.onset.f_measure(onsets, np.array(song.audio["onsets"]), window=0.05)[0]
        beat_f = mir_eval.beat.f_measure(
            beats, np.array(song.audio["beats"]), f_measure_threshold=0.07
        )
    melody = analyze(ref).track.notes
    ref_t = np.array([n.start_s for n in melody])
    hits = total = 0
    for e in analyze(song).events:
        near = np.nonzero(np.abs(ref_t - e.t) <= 0.07)[0]
        if len(near):
            total += 1
            hits += any(abs(melody[k].pitch - e.pitch) <= 1 for k in near)
    return onset_f, beat_f, hits / max(total, 1), song


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, corpus_midi):
    out = tmp_path_factory.mktemp("audio")
    return {
        "k545": (SONGS / "mozart_k545.mid", _render(SONGS / "mozart_k545.mid", out)),
        "reel": (
            corpus_midi["ryansMammoth/7thRegimentReel"],
            _render(corpus_midi["ryansMammoth/7thRegimentReel"], out),
        ),
        "chorale": (corpus_midi["bach/bwv66.6"], _render(corpus_midi["bach/bwv66.6"], out)),
    }


@pytest.mark.slow
@pytest.mark.parametrize("analyzer", ["neural", "dsp"])
def test_accuracy_against_midi_ground_truth(rendered, analyzer):
    """Renders are a regression check for both analyzers (their settings come from real
    recordings, benchmarks/real_audio.py, not from these)."""
    onset_f, beat_f, _, _ = _scores(*rendered["k545"], analyzer)
    assert onset_f >= 0.90 and beat_f >= 0.85  # piano, steady tempo
    onset_f, beat_f, pitch, _ = _scores(*rendered["reel"], analyzer)
    assert onset_f >= 0.85 and pitch >= PITCH_TARGET  # monophonic folk melody
    onset_f, beat_f, _, _ = _scores(*rendered["chorale"], analyzer)
    assert onset_f >= 0.85 and beat_f >= 0.85


def test_every_mode_accepts_a_recording(rendered, cli, tmp_path):
    wav = rendered["k545"][1]
    for args in (
        ["dance", wav, "--robot", "al5a"],
        ["improvise", wav, "--robot", "khr1"],
        ["scenario", "examples/scenarios/khr1_thesis.yaml", wav],
    ):
        out = tmp_path / f"{args[0]}.json"
        code, _, err = cli(*args, "-o", out)
        assert code == 0, err
        d = json.loads(out.read_text())
        assert d["cues"] and d["source"]["path"] == str(wav)
    code, out, err = cli("analyze", wav, "--json")
    assert code == 0, err
    d = json.loads(out)
    for key in ("onsets", "beats", "tempo", "events", "rests"):
        assert key in d
    assert len(d["onsets"]) > 50 and d["tempo"]["bpm"] == pytest.approx(132, rel=0.1)
    code, out, _ = cli("analyze", wav)
    assert code == 0 and "Time markers and timed events" in out


def _tone_song(sr, channels, seconds=4.0):
    t = np.arange(int(sr * seconds)) / sr
    y = np.zeros_like(t)
    for k in range(1, int(seconds * 2)):  # a note every half second, after a short silence
        s = int(k * 0.5 * sr)
        e = s + int(0.3 * sr)
        f = 440 * 2 ** ((k % 5) / 12)
        env = np.exp(-4 * t[: e - s]) * np.minimum(
            1, (e - s - np.arange(e - s)) / (0.03 * sr)
        )  # 30 ms release
        y[s:e] += 0.5 * np.sin(2 * np.pi * f * t[: e - s]) * env
    return np.repeat(y[:, None], channels, axis=1).astype(np.float32)


@pytest.mark.parametrize(
    "sr, channels, fmt",
    [(8000, 1, "WAV"), (96000, 6, "WAV"), (44100, 2, "FLAC"), (44100, 2, "OGG"), (44100, 1, "MP3")],
)
def test_formats_rates_and_channels(tmp_path, sr, channels, fmt):
    path = tmp_path / f"tones.{fmt.lower()}"
    data = _tone_song(sr, channels)
    with sf.SoundFile(str(path), "w", samplerate=sr, channels=channels, format=fmt) as f:
        for k in range(0, len(data), 4096):  # written in chunks: one big OGG write can crash
            f.write(data[k : k + 4096])
    song = read_song(path)
    onsets = song.audio["onsets"]
    truth = np.arange(0.5, 4, 0.5)
    assert len(onsets) == len(truth)
    err = np.min(np.abs(np.subtract.outer(onsets, truth)), axis=0)
    assert err.max() < 0.05  # every note found within 50 ms
    a = analyze(song)
    expected = [69 + k % 5 for k in range(1, 8)]  # A4 + 0..4 semitones
    assert [n.pitch for n in song.tracks[0].notes] == expected
    assert {e.pitch for e in a.events} <= set(expected)


def test_bad_audio(tmp_path, cli):
    empty = tmp_path / "empty.wav"
    empty.write_bytes(b"")
    text = tmp_path / "text.wav"
    text.write_text("not audio at all")
    silent = tmp_path / "silent.wav"
    sf.write(str(silent), np.zeros(22050 * 2, np.float32), 22050)
    short = tmp_path / "short.wav"
    sf.write(str(short), np.zeros(100, np.float32), 22050)
    folder = tmp_path / "takes.wav"  # a folder named like a recording: said, not "not found"
    folder.mkdir()
    for path, message in (
        (empty, "file is empty"),
        (text, "not a readable audio file"),
        (silent, "no note events found"),
        (short, "too short"),
    ):
        with pytest.raises(InputError, match=message):
            read_song(path)
        code, _, err = cli("dance", path, "--robot", "al5a", "-o", tmp_path / "o.json")
        assert code == 2 and message in err and err.count("\n") == 1
    from melomotion.live.listen import read_clip

    for reader in (read_audio, read_clip):
        with pytest.raises(InputError, match="is a directory, expected an audio file"):
            reader(folder)
    code, _, err = cli("listen", "--robot", "al5a", "--input-file", folder)
    assert code == 2 and "takes.wav: is a directory" in err and err.count("\n") == 1
    # an MP3 with a broken frame: a sensible result or a one-line error, never a crash
    mp3 = tmp_path / "tones.mp3"
    with sf.SoundFile(str(mp3), "w", samplerate=44100, channels=1, format="MP3") as f:
        f.write(_tone_song(44100, 1))
    raw = bytearray(mp3.read_bytes())
    mid = len(raw) // 2
    raw[mid : mid + 400] = bytes(400)
    broken = tmp_path / "broken.mp3"
    broken.write_bytes(bytes(raw))
    code, _, err = cli("dance", broken, "--robot", "al5a", "-o", tmp_path / "b.json")
    assert code in (0, 2) and "Traceback" not in err
    if code == 2:
        assert err.count("\n") == 1
    else:
        assert json.loads((tmp_path / "b.json").read_text())["cues"]


def test_tracked_beats_sit_on_the_attacks_and_keep_their_notes(rendered):
    """The tracker's beats come a few frames after the attacks; aligned, they sit on the MIDI
    beats (median offset within one 11.6 ms frame), and the note on a beat falls in that beat."""
    from melomotion.music.audio import TPB, align_beats

    for key in ("k545", "chorale"):
        mid, wav = rendered[key]
        ref, song = read_song(mid), read_song(wav)
        ref_beats = np.array(
            [
                ref.tempo_map.tick_to_seconds(b * ref.ticks_per_beat)
                for b in range(int(ref.end_tick / ref.ticks_per_beat) + 1)
            ]
        )
        est = np.array(song.audio["beats"])
        k = np.clip(np.searchsorted(ref_beats, est), 1, len(ref_beats) - 1)
        near = np.where(
            np.abs(ref_beats[k] - est) < np.abs(ref_beats[k - 1] - est),
            ref_beats[k],
            ref_beats[k - 1],
        )
        off = (est - near)[np.abs(est - near) < 0.1]
        assert len(off) > 0.8 * len(est) and abs(np.median(off)) < 0.0116
        # each MIDI beat that starts a note: the audio note nearest it starts in a beat whose grid
        # time is that beat (not in the beat before)
        notes = song.tracks[0].notes
        starts = np.array([n.start_s for n in notes])
        grid = [song.tempo_map.tick_to_seconds((n.start_tick // TPB) * TPB) for n in notes]
        ok = total = 0
        for b in ref_beats:
            j = int(np.argmin(np.abs(starts - b)))
            if abs(starts[j] - b) < 0.03:
                total += 1
                ok += abs(grid[j] - b) < 0.03
        assert total >= 10 and ok / total >= 0.9
    # the alignment itself: beats 46 ms late snap back onto onsets; in order, no duplicates
    onsets = np.arange(0, 10, 0.5)
    late = onsets[::2] + 0.046 + np.random.default_rng(0).normal(0, 0.005, 10)
    assert np.allclose(align_beats(late, onsets), onsets[::2])
    assert list(align_beats([0.045, 0.05, 1.046], [0.0, 1.0])) == [0.0, 1.0]


# --- the neural analyzer: weights read without their frameworks, the decoder, the faces ---


def test_beatnet_weights_read_without_torch_fit_the_network():
    """The state dict is read from the BeatNet package's own file; its shapes are the CRNN's, and
    the filterbank built from the feature description gives the 136 bands its input needs."""
    from melomotion.music import beat_model
    from melomotion.music.weights import package_file, read_state_dict

    w = read_state_dict(package_file("BeatNet", "models/model_1_weights.pt"))
    assert w["conv1.weight"].shape == (2, 1, 10) and w["linear.weight"].shape == (3, 150)
    assert w["lstm.weight_ih_l0"].shape == (600, 150) and w["lstm.weight_hh_l1"].shape == (600, 150)
    bands = beat_model.filterbank().shape[1]
    assert bands == 136
    # 2 bands x 136 -> conv of 10 -> pooled by 2, times 2 kernels = the dense layer's input
    assert w["linear0.weight"].shape == (150, 2 * ((2 * bands - 10 + 1) // 2))
    assert np.isfinite(w["linear0.weight"]).all() and 0.01 < np.abs(w["linear0.weight"]).mean() < 1


def test_weights_reader_refuses_a_pickle_that_runs_code(tmp_path):
    import pickle
    import zipfile

    from melomotion.music.weights import WeightsError, read_state_dict

    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    bad = tmp_path / "evil.pt"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("archive/data.pkl", pickle.dumps({"w": Evil()}))
    with pytest.raises(WeightsError, match="refusing"):
        read_state_dict(bad)
    assert not marker.exists()
    (tmp_path / "junk.pt").write_bytes(b"not a zip")
    with pytest.raises(WeightsError, match="not a PyTorch zip"):
        read_state_dict(tmp_path / "junk.pt")


@pytest.mark.parametrize("meter,bpm", [(3, 100.0), (4, 150.0), (4, 72.0)])
def test_bar_pointer_decoder_finds_tempo_meter_and_downbeats(meter, bpm):
    from melomotion.music.beat_model import FPS, decode

    rng = np.random.default_rng(meter)
    n = int(30 * FPS)
    act = np.zeros((n, 3))
    act[:, 0] = rng.uniform(0, 0.05, n)
    beats = np.arange(0.5, 29.5, 60 / bpm)
    for i, t in enumerate(beats):
        f = int(round(t * FPS))
        act[f, 1 if i % meter == 0 else 0] = rng.uniform(0.5, 0.9)
    act[:, 2] = 1 - act[:, 0] - act[:, 1]
    got = decode(act)
    assert got.meter == meter
    assert abs(got.tempo_bpm - bpm) / bpm < 0.02 and got.octave_confidence > 0.8
    found = np.array(got.beats)
    near = np.abs(found[:, None] - beats[None, :]).min(1)
    assert len(found) >= len(beats) - 1 and np.all(near <= 1.5 / FPS)
    downs = beats[::meter]
    assert all(np.abs(downs - d).min() <= 1.5 / FPS for d in got.downbeats)
    assert len(got.downbeats) >= len(downs) - 1


def test_neural_analyzer_on_a_rendered_chorale(rendered):
    """bwv66.6 (4/4, 96 bpm): the tracked beats, the tempo within 4 % (no octave error), four
    beats a bar, and the notes of all voices against the MIDI file."""
    import mir_eval

    mid, wav = rendered["chorale"]
    ref, song = read_song(mid), read_song(wav, analyzer="neural")
    rec = song.audio
    assert rec["analyzer"] == "neural" and rec["meter"] == 4
    tpb = ref.ticks_per_beat
    beats = np.array([ref.tempo_map.tick_to_seconds(b * tpb) for b in range(ref.end_tick // tpb)])
    assert abs(rec["tempo_bpm"] - 96.0) / 96.0 < 0.04
    assert mir_eval.beat.f_measure(beats, np.array(rec["beats"]), 0.07) >= 0.9
    assert set(rec["downbeats"]) <= set(rec["beats"])
    assert len(rec["downbeats"]) >= 0.2 * len(rec["beats"])
    assert rec["tempo_alternatives"] == [rec["tempo_bpm"] / 2, rec["tempo_bpm"] * 2]
    every = [t for t in song.tracks if t.name.startswith("audio notes")][0]
    ri = np.array([[n.start_s, n.start_s + n.duration_s] for t in ref.tracks for n in t.notes])
    rp = np.array([440 * 2 ** ((n.pitch - 69) / 12) for t in ref.tracks for n in t.notes])
    ei = np.array([[n.start_s, n.start_s + n.duration_s] for n in every.notes])
    ep = np.array([440 * 2 ** ((n.pitch - 69) / 12) for n in every.notes])
    _p, _r, f, _o = mir_eval.transcription.precision_recall_f1_overlap(
        ri, rp, ei, ep, onset_tolerance=0.05, offset_ratio=None
    )
    assert f >= 0.6, f


@pytest.mark.slow  # every face on a recording, 8 s; the default run has one in every mode
def test_analyzer_option_on_every_face(rendered, cli, tmp_path):
    """--analyzer on analyze and the modes; the JSON carries the tracked beats themselves; the
    performance records the analyzer and evaluate reads the recording the same way; a bad name
    is a one-line error with exit code 2; the option API refuses it too."""
    from melomotion.modes import option_names, options_for

    wav = rendered["k545"][1]
    code, out, _err = cli("analyze", str(wav), "--json", "--analyzer", "neural")
    assert code == 0
    rec = json.loads(out)["recording"]
    song = read_song(wav, analyzer="neural")
    assert rec["beats"] == pytest.approx(song.audio["beats"]) and rec["beats"][0] > 0.0
    assert rec["meter"] in (3, 4) and rec["tempo"]["octave_confidence"] is not None
    code, out, _err = cli("analyze", str(wav), "--json", "--analyzer", "dsp")
    assert code == 0 and json.loads(out)["recording"]["analyzer"] == "dsp"
    perf = tmp_path / "p.json"
    code, _out, _err = cli("dance", str(wav), "-r", "al5a", "-o", str(perf), "--analyzer", "dsp")
    assert code == 0 and json.loads(perf.read_text())["source"]["analyzer"] == "dsp"
    code, out, _err = cli("evaluate", str(perf), "--json", "--no-audio")
    assert code == 0
    bad = tmp_path / "q.json"
    code, _out, err = cli("dance", str(wav), "-r", "al5a", "-o", str(bad), "--analyzer", "madmom")
    assert code == 2 and "analyzer must be one of neural, dsp" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "q.json").exists()
    for mode in ("dance", "scenario", "improvise"):
        assert "analyzer" in option_names(mode)
    with pytest.raises(InputError, match="analyzer must be one of"):
        options_for("dance", {"analyzer": "bogus"})
