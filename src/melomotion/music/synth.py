"""The song as sound: FluidSynth renders of MIDI and MusE songs, a small built-in synthesiser,
and recordings read as samples. The show (:mod:`melomotion.show.audio`), the video
(:mod:`melomotion.render.video`) and the studio all play what :func:`song_audio` returns.

- :func:`song_audio`: the samples to play for a song file. MIDI and MusE songs are rendered with
  FluidSynth when it is installed (Debian ``fluidsynth`` with ``fluid-soundfont-gm`` or
  ``timgm6mb-soundfont``), else with :func:`synthesize`, a small additive synthesiser; WAV files
  are read with the standard library, other formats with soundfile.
- :func:`find_soundfont`: ``MELOMOTION_SOUNDFONT``, else the first installed General MIDI font.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import wave
from pathlib import Path

from ..errors import InputError

SOUNDFONTS = (
    "/usr/share/sounds/sf2/FluidR3_GM.sf2",
    "/usr/share/sounds/sf2/TimGM6mb.sf2",
    "/usr/share/sounds/sf2/default-GM.sf2",
    "/usr/share/soundfonts/default.sf2",
)
SAMPLE_RATE = 44100


def find_soundfont() -> str | None:
    env = os.environ.get("MELOMOTION_SOUNDFONT")
    if env and os.path.isfile(env):
        return env
    return next((p for p in SOUNDFONTS if os.path.isfile(p)), None)


def read_wav(path: str | os.PathLike):
    """(samples float32 shaped (n, channels), sample rate) of a PCM WAV file."""
    import numpy as np

    try:
        with wave.open(str(path), "rb") as w:
            sr, ch, width, n = w.getframerate(), w.getnchannels(), w.getsampwidth(), w.getnframes()
            raw = w.readframes(n)
    except (wave.Error, EOFError) as exc:
        raise InputError(path, f"not a readable WAV file: {exc}") from None
    if width == 2:
        data = np.frombuffer(raw, "<i2").astype(np.float32) / 32768
    elif width == 4:
        data = np.frombuffer(raw, "<i4").astype(np.float32) / 2**31
    elif width == 1:
        data = (np.frombuffer(raw, np.uint8).astype(np.float32) - 128) / 128
    else:
        raise InputError(path, f"WAV sample width {width} bytes is not supported")
    return data.reshape(-1, ch), sr


def synthesize(score, sample_rate: int = 22050):
    """A plain additive rendering of a Score: each note three decaying harmonics with a short attack
    and release, loudness from its velocity; drums as short noise bursts. Mono float32."""
    import numpy as np

    end = score.duration_s + 0.5
    out = np.zeros(int(end * sample_rate) + 1, np.float32)
    rng = np.random.default_rng(0)
    for tr in score.tracks:
        for n in tr.notes:
            start = int(n.start_s * sample_rate)
            dur = max(n.duration_s, 0.03)
            length = int((dur + 0.08) * sample_rate)
            t = np.arange(length, dtype=np.float32) / sample_rate
            amp = 0.12 * (n.velocity / 127) ** 1.5
            env = np.minimum(1.0, t / 0.005) * np.exp(-t * 2.5)
            env *= np.clip((dur + 0.08 - t) / 0.08, 0, 1)
            if tr.is_drum:
                wave_ = rng.standard_normal(length).astype(np.float32) * np.exp(-t * 30)
            else:
                f = 440.0 * 2 ** ((n.pitch - 69) / 12)
                wave_ = (
                    np.sin(2 * np.pi * f * t)
                    + 0.4 * np.sin(4 * np.pi * f * t)
                    + 0.15 * np.sin(6 * np.pi * f * t)
                )
            seg = out[start : start + length]
            seg += (amp * env * wave_)[: len(seg)]
    peak = float(np.max(np.abs(out))) or 1.0
    return (out / peak * 0.9).reshape(-1, 1), sample_rate


def song_audio(path: str | os.PathLike, *, prefer_fluidsynth: bool = True):
    """Samples ``(array (n, ch) float32, sample_rate, how)`` for a song file."""
    p = Path(path)
    head = p.read_bytes()[:4] if p.is_file() else b""
    if not p.is_file():
        raise InputError(p, "audio file not found")
    if head == b"RIFF" and p.suffix.lower() == ".wav":
        data, sr = read_wav(p)
        return data, sr, "wav"
    from . import MIDI_SUFFIXES, MUSE_SUFFIXES

    if head in (b"MThd",) or p.suffix.lower() in MIDI_SUFFIXES + MUSE_SUFFIXES:
        from . import read_song

        score = read_song(p)
        font = find_soundfont() if prefer_fluidsynth else None
        exe = shutil.which("fluidsynth") if prefer_fluidsynth else None
        if font and exe and head == b"MThd":
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "song.wav"
                r = subprocess.run(
                    [exe, "-ni", "-q", "-r", str(SAMPLE_RATE), "-F", str(out), font, str(p)],
                    capture_output=True,
                    text=True,
                    timeout=600,
                )
                if r.returncode == 0 and out.is_file():
                    data, sr = read_wav(out)
                    return data, sr, f"fluidsynth ({Path(font).name})"
        data, sr = synthesize(score)
        return data, sr, "built-in synthesiser"
    try:
        import soundfile as sf
    except ImportError:
        raise InputError(
            p, "this audio format needs soundfile: pip install 'melomotion[audio]'"
        ) from None
    try:
        data, sr = sf.read(str(p), dtype="float32", always_2d=True)
    except RuntimeError as exc:
        raise InputError(p, f"cannot read audio: {exc}") from None
    return data, sr, "soundfile"
