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


TAIL_S = 2.0  # the sound after the last note-off that is kept (release, reverb)


def _render(exe: str, font: str, midi: Path, out: Path, seconds: float) -> bool:
    """Render ``midi`` to the WAV file ``out`` with FluidSynth, stopped once it holds ``seconds``
    of sound: a voice left sounding (an overlapping note whose note-off went to its twin, a
    looped sample) keeps FluidSynth rendering for ever otherwise (a 517 s corpus piece reached
    4,900 s in 20 s). False if FluidSynth fails. Where util-linux's ``setpriv`` is installed,
    FluidSynth is killed when this process dies, whatever kills it: an orphan renders for ever
    (one left by a killed benchmark wrote 62 GB in an hour)."""
    import time

    limit = 44 + int(seconds * SAMPLE_RATE) * 4  # 16-bit stereo after the header
    guard = shutil.which("setpriv")  # the parent-death signal, set before FluidSynth is run
    proc = subprocess.Popen(
        ([guard, "--pdeathsig", "KILL", "--"] if guard else [])
        + [exe, "-ni", "-q", "-r", str(SAMPLE_RATE), "-F", str(out), font, str(midi)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60 + seconds  # far beyond FluidSynth's ~200x real time
    try:
        while proc.poll() is None:
            if (out.is_file() and out.stat().st_size >= limit) or time.monotonic() > deadline:
                proc.kill()
                proc.wait()
                return out.is_file() and out.stat().st_size > 44 and _fix_wav_header(out)
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode == 0 and out.is_file()


def _fix_wav_header(path: Path) -> bool:
    """Make the sizes in a WAV header cut short by a killed writer match the data written."""
    import struct

    size = path.stat().st_size
    with open(path, "r+b") as f:
        head = f.read(44)
        if len(head) < 44 or head[:4] != b"RIFF" or head[36:40] != b"data":
            return False
        data = size - 44
        data -= data % 4
        f.truncate(44 + data)
        f.seek(4)
        f.write(struct.pack("<I", 36 + data))
        f.seek(40)
        f.write(struct.pack("<I", data))
    return True


def score_audio(score, *, midi: Path | None = None, prefer_fluidsynth: bool = True):
    """Samples ``(array (n, ch) float32, sample_rate, how)`` of a Score as the show would play it:
    FluidSynth on ``midi`` (the song's own MIDI file, controllers and all) or else on the Score's
    notes written as MIDI (a MusE project, a song played at another tempo); the built-in
    synthesiser without FluidSynth."""
    font = find_soundfont() if prefer_fluidsynth else None
    exe = shutil.which("fluidsynth") if prefer_fluidsynth else None
    if font and exe:
        with tempfile.TemporaryDirectory() as tmp:
            if midi is None:
                from .midi import write_midi

                midi = write_midi(score, Path(tmp) / "song.mid")
            out = Path(tmp) / "song.wav"
            if _render(exe, font, midi, out, score.duration_s + TAIL_S):
                data, sr = read_wav(out)
                return (
                    data[: int((score.duration_s + TAIL_S) * sr)],
                    sr,
                    f"fluidsynth ({Path(font).name})",
                )
    data, sr = synthesize(score)
    return data, sr, "built-in synthesiser"


def audio_path(path: str | os.PathLike) -> Path:
    """``path`` as the file :func:`song_audio` would play: a one-line :class:`InputError` if it
    is missing, a directory, or not a regular file (a pipe or a device is never opened: a
    read could wait for ever). Cheap: a caller checks it before any work starts."""
    from .._io import check_readable

    return check_readable(path, "an audio or song file", missing="audio file not found")


def song_audio(path: str | os.PathLike, *, prefer_fluidsynth: bool = True):
    """Samples ``(array (n, ch) float32, sample_rate, how)`` for a song file."""
    p = audio_path(path)
    with open(p, "rb") as f:  # the first bytes, not the whole file
        head = f.read(4)
    if head == b"RIFF" and p.suffix.lower() == ".wav":
        data, sr = read_wav(p)
        return data, sr, "wav"
    from . import MIDI_SUFFIXES, MUSE_SUFFIXES

    if head in (b"MThd",) or p.suffix.lower() in MIDI_SUFFIXES + MUSE_SUFFIXES:
        from . import read_song

        return score_audio(
            read_song(p), midi=p if head == b"MThd" else None, prefer_fluidsynth=prefer_fluidsynth
        )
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
