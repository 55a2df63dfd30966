"""The loudness the dance follows, checked against sound: the perceptual note model against
FluidSynth renders (the synthesiser the show plays), and the K-weighting against ITU-R BS.1770."""

import shutil

import mido
import numpy as np
import pytest

from melomotion.analysis.loudness import PerceivedLoudness, velocity_db
from melomotion.evaluate.by_ear import _spearman, audio_level_db, music_span
from melomotion.music import read_song
from melomotion.music.level import integrated_loudness, k_filter
from melomotion.music.synth import find_soundfont, song_audio

needs_fluidsynth = pytest.mark.skipif(
    not (shutil.which("fluidsynth") and find_soundfont()), reason="FluidSynth is installed in CI"
)


def test_k_filter_at_48k_is_the_bs1770_table_and_a_sine_reads_minus_3_lufs():
    """BS.1770-4 Table 1 and 2 coefficients at 48 kHz, and its calibration fact: a 0 dBFS 997 Hz
    sine in one channel reads -3.01 LUFS (at 44.1 and 22.05 kHz too)."""
    (sb, sa), (hb, ha) = k_filter(48000)
    assert sb == pytest.approx([1.53512485958697, -2.69169618940638, 1.19839281085285], abs=1e-9)
    assert sa == pytest.approx([1.0, -1.69065929318241, 0.73248077421585], abs=1e-9)
    assert hb == [1.0, -2.0, 1.0]
    assert ha == pytest.approx([1.0, -1.99004745483398, 0.99007225036621], abs=1e-9)
    for sr in (48000, 44100, 22050):
        t = np.arange(5 * sr) / sr
        assert integrated_loudness(np.sin(2 * np.pi * 997 * t), sr) == pytest.approx(
            -3.01, abs=0.05
        )
        # 10 dB quieter reads 10 LU less; silence is -inf
        assert integrated_loudness(10 ** (-0.5) * np.sin(2 * np.pi * 997 * t), sr) == pytest.approx(
            -13.01, abs=0.05
        )
    assert integrated_loudness(np.zeros(48000), 48000) == float("-inf")


@needs_fluidsynth
def test_velocity_to_level_is_what_fluidsynth_plays(tmp_path):
    """One held note at several velocities, rendered by FluidSynth with the installed General
    MIDI font: the level differences follow the model's 40 log10(v / 127) within 1.5 dB."""
    mf = mido.MidiFile(ticks_per_beat=480)
    tr = mido.MidiTrack()
    mf.tracks.append(tr)
    tr.append(mido.Message("program_change", program=48))  # string ensemble: no decay
    vels = [127, 96, 64, 32]
    for v in vels:
        tr.append(mido.Message("note_on", note=60, velocity=v, time=0))
        tr.append(mido.Message("note_off", note=60, velocity=64, time=960))
        tr.append(mido.Message("note_on", note=60, velocity=0, time=960))
    path = tmp_path / "v.mid"
    mf.save(path)
    x, sr, how = song_audio(path)
    assert how.startswith("fluidsynth")
    levels = [audio_level_db(x, sr, [2 * k + 0.3, 2 * k + 0.9])[0] for k in range(len(vels))]
    for v, lv in zip(vels[1:], levels[1:], strict=True):
        assert lv - levels[0] == pytest.approx(velocity_db(v), abs=1.5)


@needs_fluidsynth
@pytest.mark.parametrize(
    "piece",
    [
        "bundled:mozart_k545.mid",
        "schubert/Lindenbaum",
        pytest.param("mozart/k155/movement2", marks=pytest.mark.slow),  # 5 s a piece: the
        pytest.param("haydn/opus1no1/movement3", marks=pytest.mark.slow),  # full run has them
    ],
)
def test_the_model_follows_the_rendered_sound(piece, corpus_midi, tmp_path):
    """The model's 1 s levels against the RMS level of the FluidSynth render, window by window:
    Spearman at least 0.75, and better than the old velocity-squared model without decay or
    channels (on the string quartet, two violins share a MIDI channel and cut each other's
    unisons short in the synthesiser)."""
    from melomotion.analysis.dynamics import texture_curve

    if piece.startswith("bundled:"):
        from importlib import resources

        path = resources.files("melomotion").joinpath("data", "songs", piece.split(":")[1])
    else:
        path = corpus_midi[piece]
    score = read_song(path)
    x, sr, _how = song_audio(path)
    lo, hi = music_span(score)
    edges = lo + np.arange(int(hi - lo) + 1)
    heard = audio_level_db(x, sr, edges)
    model = PerceivedLoudness(score)
    ours = [model.db_between(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    old = [v for v in texture_curve(score).mean(edges[:-1], edges[1:])]
    assert _spearman(heard, ours) >= 0.75
    assert _spearman(heard, ours) > _spearman(heard, old)


def test_a_recording_is_followed_by_its_own_measured_loudness(tmp_path):
    """A recording's Score carries its K-weighted power; the loudness model uses it instead of
    the transcribed notes: a tone that swells from quiet to loud is quiet, then loud."""
    import soundfile as sf

    sr = 22050
    t = np.arange(8 * sr) / sr
    env = np.where(t < 4, 0.03, 0.5)
    y = env * np.sin(2 * np.pi * 440 * t) * (1 + 0.3 * np.sin(2 * np.pi * 2 * t))
    path = tmp_path / "swell.wav"
    sf.write(path, y.astype(np.float32), sr)
    score = read_song(path)
    assert score.audio is not None and len(score.audio["power"]) > 100
    m = PerceivedLoudness(score)
    assert m.db_between(5, 7) - m.db_between(1, 3) == pytest.approx(
        20 * np.log10(0.5 / 0.03), abs=1.0
    )
    assert m.level_between(1, 3) < 0.1 and m.level_between(5, 7) > 0.9
