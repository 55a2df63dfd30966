"""Audio songs (WAV, FLAC, OGG, MP3) read into the same :class:`~melomotion.music.score.Score` the
MIDI reader makes, so every analysis and mode works on a recording unchanged (extra ``audio``).

The recording is decoded once, in blocks (soundfile), mixed to mono and resampled to 22,050 Hz;
then (librosa):

- **onsets** from the spectral-flux onset envelope (hop 256 = 11.6 ms), peaks picked with short
  windows and a low threshold (``PEAK_PICK``, so fast runs are found), backtracked to the
  energy minimum at most 35 ms before, and dropped when the level of the next 46 ms is more
  than 6 dB under that of the 46 ms before (the splash of an abrupt release is no onset), so an
  event starts where its attack starts (an unlimited backtrack walks into the silence before a
  note);
- **beats and tempo** from librosa's dynamic-programming beat tracker on the same envelope, moved
  back onto the attacks (:func:`align_beats`: the tracker's beats lag them by a few frames); the
  score's tempo map has a tempo change at every tracked beat, so its beat grid *is* the tracked
  beats and "one event per beat" keeps its meaning (thesis S1);
- **loudness**: the RMS level just after each onset, mapped linearly from (peak - 40 dB) .. peak to
  velocity 1..127;
- **pitch**: the predominant pitch just after each onset, from a constant-Q spectrum with harmonic
  summation (four harmonics, weights 1, 1/2, 1/3, 1/4) over MIDI 36..96; of the pitches within
  6 dB of the strongest, the highest (the melody is usually the top voice);
- **duration**: to the next onset, or to where the level has fallen 30 dB below the onset's, if
  sooner, so silences become rests.

References: Boeck & Widmer 2013 and Ellis 2007 (librosa's onset and beat methods); Klapuri 2006
(harmonic summation). ``NUMBA_CACHE_DIR`` is set to a user cache when site-packages is not
writable, so librosa compiles once (about 20 s) and later imports take seconds.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from ..errors import InputError
from .score import RawTrack, Score, TempoMap, build_score

AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".oga", ".mp3", ".aiff", ".aif")
SR = 22050
HOP = 256
TPB = 480
BLOCK = 1 << 16
MIN_SECONDS = 0.5
MAX_AUDIO_SECONDS = 3 * 3600
TOP_VOICE_RATIO = 0.5
BACKTRACK = 3  # frames (35 ms): how far an onset may move back to the start of its attack
# peak picking of the onset envelope (frames of 11.6 ms; librosa normalises the envelope to 0..1):
# a peak is the largest within 23 ms before and 12 ms after, at least 0.02 above the mean of the
# 46 ms either side, and 23 ms after the previous one. librosa's defaults (delta 0.07, means over
# about 100 ms) miss the notes of fast runs and ornaments (under 100 ms apart): on the FluidR3
# renders of benchmarks/audio_accuracy.py they find 42 % of C. P. E. Bach's H 186, these 91 %,
# with the precision still 1.0.
# the level in the 46 ms after an onset is at most 6 dB under the 46 ms before, or it is none
RISE_FRAMES, MAX_FALL_DB = 4, 6.0
SNAP_S = 0.035  # a tracked beat snaps to an onset this close (after removing the tracker's lag)
PEAK_PICK = {"pre_max": 2, "post_max": 1, "pre_avg": 4, "post_avg": 4, "delta": 0.02, "wait": 2}


def _numba_cache() -> None:
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    try:
        import importlib.util

        spec = importlib.util.find_spec("librosa")
        site = Path(spec.origin).parent if spec and spec.origin else None
        if site is not None and os.access(site, os.W_OK):
            return
    except Exception:  # noqa: BLE001
        pass
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "melomotion" / "numba"
    cache.mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = str(cache)


def _compiled_before() -> bool:
    """Whether numba has cached librosa's compiled code here (``*.nbi`` index files)."""
    import importlib.util

    places = []
    if "NUMBA_CACHE_DIR" in os.environ:
        places.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    spec = importlib.util.find_spec("librosa")
    if spec and spec.origin:
        places.append(Path(spec.origin).parent)
    return any(next(p.rglob("*.nbi"), None) is not None for p in places if p.is_dir())


def read_audio(path: str | os.PathLike, sr: int = SR, channel: int | None = None):
    """Decode ``path`` to mono float32 at ``sr`` Hz; ``(y, sr, info)``: its channels mixed, or
    only ``channel`` (counted from 1), e.g. the band's microphone of a rehearsal recording whose
    other channel holds a click.

    Raises
    ------
    InputError
        Not audio, empty, too short, or undecodable (a broken MP3 frame that the decoder cannot
        skip), or it has no ``channel``.
    """
    import numpy as np

    from .._io import check_readable

    p = check_readable(path, "an audio file")
    if p.stat().st_size == 0:
        raise InputError(p, "file is empty")
    try:
        import soundfile as sf
    except ImportError:
        raise InputError(
            p, "audio songs need the audio extra: pip install 'melomotion[audio]'"
        ) from None
    try:
        info = sf.info(str(p))
    except Exception as exc:  # noqa: BLE001 - libsndfile raises LibsndfileError/RuntimeError
        raise InputError(p, f"not a readable audio file ({_first_line(exc)})") from None
    if info.frames <= 0 or info.samplerate <= 0:
        raise InputError(p, "audio file has no samples")
    if info.frames / info.samplerate > MAX_AUDIO_SECONDS:
        raise InputError(p, f"audio is longer than {MAX_AUDIO_SECONDS // 3600} hours")
    if channel is not None and not 1 <= channel <= info.channels:
        raise InputError(p, f"has channels 1..{info.channels}, not {channel}")
    blocks = []
    try:
        with sf.SoundFile(str(p)) as f:
            while True:
                block = f.read(BLOCK, dtype="float32", always_2d=True)
                if not len(block):
                    break
                blocks.append(block.mean(axis=1) if channel is None else block[:, channel - 1])
    except Exception as exc:  # noqa: BLE001
        if not blocks:
            raise InputError(p, f"cannot decode audio ({_first_line(exc)})") from None
        # a broken frame late in the file: keep what decoded before it
    y = np.concatenate(blocks) if blocks else np.zeros(0, np.float32)
    if len(y) < MIN_SECONDS * info.samplerate:
        raise InputError(
            p, f"audio is too short ({len(y) / info.samplerate:.2f} s; need {MIN_SECONDS} s)"
        )
    if not np.all(np.isfinite(y)):
        raise InputError(p, "audio contains samples that are not numbers")
    if info.samplerate != sr:
        import soxr

        y = soxr.resample(y, info.samplerate, sr).astype(np.float32)
    return (
        y,
        sr,
        {
            "samplerate": info.samplerate,
            "channels": info.channels,
            "seconds": len(y) / sr,
            "format": info.format,
        },
    )


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0][:120] if str(exc).strip() else type(exc).__name__


def _beat_tempo_map(beats, duration: float) -> tuple[TempoMap, callable]:
    """A tempo map whose beats fall on the tracked beat times, and a seconds -> ticks function."""
    import numpy as np

    b = np.asarray(beats, float)
    if len(b) < 2:  # no beat found: one steady 120 bpm grid
        tm = TempoMap(TPB, [(0, 500_000)])
        return tm, lambda t: t / 0.5 * TPB
    ibi0 = b[1] - b[0]
    k0 = int(round(b[0] / ibi0))
    lead = b[0] / k0 if k0 > 0 else None  # seconds per beat before the first tracked beat
    knots_t = ([0.0] if k0 > 0 else []) + list(b)
    knots_tick = ([0] if k0 > 0 else []) + [(k0 + i) * TPB for i in range(len(b))]
    if k0 == 0 and b[0] > 0:  # first beat a hair after 0: start the grid there
        knots_t[0] = 0.0
    changes = []
    for i in range(len(knots_t) - 1):
        sec = knots_t[i + 1] - knots_t[i]
        beats_in = (knots_tick[i + 1] - knots_tick[i]) / TPB
        changes.append((knots_tick[i], sec / beats_in * 1e6))
    last_ibi = b[-1] - b[-2]
    changes.append((knots_tick[-1], last_ibi * 1e6))
    tm = TempoMap(TPB, changes)
    kt = np.asarray(knots_t)
    kk = np.asarray(knots_tick, float)
    del lead

    def to_tick(t: float) -> float:
        if t >= kt[-1]:
            return kk[-1] + (t - kt[-1]) / last_ibi * TPB
        return float(np.interp(t, kt, kk))

    return tm, to_tick


def align_beats(beats, onsets, *, tol: float = SNAP_S):
    """Move tracked beats onto the attacks they stand for.

    The beat tracker places a beat on the peak of the onset envelope, which comes a few frames
    after the attack (46 ms on the FluidR3 renders of the accuracy benchmark, for every piece); the
    onsets are backtracked to the attack. So the beats are first moved back by their median lag
    behind the nearest onset (over the beats with an onset within 100 ms), then each snaps to an
    onset within ``tol`` of it. A beat late by the lag would put the note on the beat into the beat
    before (its tick falls short of the grid line). Beats stay in order.
    """
    import numpy as np

    b = np.asarray(beats, float)
    on = np.asarray(onsets, float)
    if len(b) == 0 or len(on) == 0:
        return b

    def nearest(t):
        k = np.clip(np.searchsorted(on, t), 1, max(len(on) - 1, 1))
        if len(on) == 1:
            return np.full(len(t), on[0])
        return np.where(np.abs(on[k] - t) < np.abs(on[k - 1] - t), on[k], on[k - 1])

    d = b - nearest(b)
    close = np.abs(d) < 0.1
    c = b - (float(np.median(d[close])) if close.any() else 0.0)
    near = nearest(c)
    out = np.where(np.abs(near - c) <= tol, near, c)
    out = np.maximum(np.maximum.accumulate(out), 0.0)
    keep = np.concatenate([[True], np.diff(out) > 1e-3])  # two beats never share one onset
    return out[keep]


def transcribe(y, sr: int, *, source: str | None = None) -> tuple[Score, dict]:
    """Notes, beats and tempo of a recording (see the module docstring); ``(score, details)``."""
    _numba_cache()
    import sys
    import time

    first = not _compiled_before()
    t0 = time.perf_counter()
    if first:
        print(
            "compiling librosa's audio code (first run only, 20-50 s; cached in "
            f"{os.environ.get('NUMBA_CACHE_DIR', 'site-packages')}) ...",
            file=sys.stderr,
            flush=True,
        )
    import librosa
    import numpy as np

    duration = len(y) / sr
    env = librosa.onset.onset_strength(y=y, sr=sr, hop_length=HOP)
    onset_frames = librosa.onset.onset_detect(
        onset_envelope=env, sr=sr, hop_length=HOP, backtrack=False, units="frames", **PEAK_PICK
    )
    rms = librosa.feature.rms(y=y, frame_length=2 * HOP, hop_length=HOP)[0]
    if len(onset_frames):  # backtrack to the energy minimum just before, at most BACKTRACK frames
        onset_frames = np.array(
            sorted(
                {
                    max(0, f - BACKTRACK + int(np.argmin(rms[max(0, f - BACKTRACK) : f + 1])))
                    if f >= BACKTRACK
                    else int(np.argmin(rms[: f + 1]))
                    for f in onset_frames
                }
            )
        )
    db = librosa.amplitude_to_db(np.maximum(rms, 1e-10), ref=1.0)
    peak_db = float(db.max()) if len(db) else -100.0
    if len(onset_frames):  # an attack raises the level; the splash of a note's release does not
        keep = [
            db[f : f + RISE_FRAMES + 1].max()
            >= db[max(0, f - RISE_FRAMES) : f + 1].max() - MAX_FALL_DB
            for f in onset_frames
        ]
        onset_frames = onset_frames[np.asarray(keep, bool)]
    if not len(onset_frames) or peak_db < -60:
        raise InputError(source, "no note events found: the recording is silent or has no onsets")
    _tempo, beat_frames = librosa.beat.beat_track(onset_envelope=env, sr=sr, hop_length=HOP)
    if first:
        print(f"compiled in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    onsets = librosa.frames_to_time(onset_frames, sr=sr, hop_length=HOP)
    beats = align_beats(librosa.frames_to_time(beat_frames, sr=sr, hop_length=HOP), onsets)
    # pitch: harmonic-summed constant-Q salience just after each onset
    fmin = librosa.midi_to_hz(24)
    n_bins = 96  # MIDI 24..119, one bin per semitone
    C = np.abs(
        librosa.cqt(y, sr=sr, hop_length=HOP * 2, fmin=fmin, n_bins=n_bins, bins_per_octave=12)
    )
    sal = np.zeros_like(C)
    for h, w in ((1, 1.0), (2, 0.5), (3, 1 / 3), (4, 0.25)):
        shift = int(round(12 * math.log2(h)))
        sal[: n_bins - shift] += w * C[shift:]
    lo, hi = 36 - 24, 96 - 24 + 1
    events = []
    nf = len(rms)
    for k, f in enumerate(onset_frames):
        nxt = onset_frames[k + 1] if k + 1 < len(onset_frames) else nf
        a = min(f + 2, nf - 1)
        b = max(a + 1, min(f + 10, nxt))
        level = float(db[a:b].max())
        vel = int(round(np.clip(1 + 126 * (level - (peak_db - 40)) / 40, 1, 127)))
        ca, cb = (f + 2) // 2, max((f + 2) // 2 + 1, min((f + 12) // 2, (nxt + 1) // 2))
        frame = sal[lo:hi, ca:cb].mean(axis=1) if cb <= sal.shape[1] else sal[lo:hi, -1]
        # the melody is usually the top voice: the highest pitch whose salience is within 6 dB of
        # the strongest
        # (local peaks only: a tone leaks into the neighbouring semitone bins)
        padded = np.concatenate([[0.0], frame, [0.0]])
        peaks = (
            (frame >= padded[:-2])
            & (frame >= padded[2:])
            & (frame >= TOP_VOICE_RATIO * frame.max())
        )
        strong = np.nonzero(peaks)[0] if frame.max() > 0 else [0]
        pitch = 36 + int(strong[-1]) if len(strong) else 36 + int(np.argmax(frame))
        # duration: next onset, or the level falls 30 dB below the onset's
        below = np.nonzero(db[a:nxt] < level - 30)[0]
        end_f = a + int(below[0]) if len(below) else nxt
        t0 = float(onsets[k])
        t1 = max(float(librosa.frames_to_time(end_f, sr=sr, hop_length=HOP)), t0 + 0.02)
        events.append((t0, t1, pitch, vel))
    tm, to_tick = _beat_tempo_map(beats, duration)
    notes = []
    for t0, t1, pitch, vel in events:
        s = int(round(to_tick(t0)))
        e = max(s + 1, int(round(to_tick(t1))))
        notes.append((s, e - s, pitch, vel, 64))
    score = build_score([RawTrack("audio melody", notes, 0, False, 0)], tm, source=source)
    details = {
        "onsets": [float(t) for t in onsets],
        "beats": [float(t) for t in beats],
        "tempo_bpm": float(60 / np.median(np.diff(beats))) if len(beats) > 1 else 120.0,
        "seconds": duration,
    }
    return score, details


def read_audio_song(path: str | os.PathLike, analyzer: str | None = None) -> Score:
    """An audio file as a :class:`Score`, transcribed by ``analyzer`` (a name in
    :data:`melomotion.music.analyzers.ANALYZERS`; ``None``: the default)."""
    from .analyzers import check_analyzer
    from .analyzers import transcribe as analyze_recording

    name = check_analyzer(analyzer)  # before decoding: a missing model is reported at once
    y, sr, info = read_audio(path)
    score, details = analyze_recording(y, sr, analyzer=name, source=str(path))
    from dataclasses import replace

    from .level import k_weighted_power

    # the recording's own loudness (K-weighted power per 50 ms), which the choreography follows
    power, rate = k_weighted_power(y, sr, hop_s=0.05)
    details = {**details, "power": power.astype("float32"), "power_rate": rate}
    return replace(score, audio={**details, **info})
