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


def _scores(mid: Path, wav: Path):
    import mir_eval

    ref = read_song(mid)
    song = read_song(wav)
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
def test_accuracy_against_midi_ground_truth(rendered):
    onset_f, beat_f, _, _ = _scores(*rendered["k545"])
    assert onset_f >= 0.90 and beat_f >= 0.85  # piano, steady tempo
    onset_f, beat_f, pitch, _ = _scores(*rendered["reel"])
    assert onset_f >= 0.85 and pitch >= PITCH_TARGET  # monophonic folk melody
    onset_f, beat_f, _, _ = _scores(*rendered["chorale"])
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
