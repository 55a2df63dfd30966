"""The analyzers that turn a recording into a :class:`~melomotion.music.score.Score`.

==========  =================================================================================
``neural``  the default when installed: notes from Basic Pitch (:mod:`.note_model`, Apache-2.0
            weights), onsets from SuperFlux joined by the model's note starts, beats, downbeats
            and the meter from BeatNet's network and a bar-pointer decoder
            (:mod:`.beat_model`, CC BY 4.0 weights: credit the authors). Both allow commercial
            use. Installed with ``pip install --no-deps basic-pitch==0.4.0 BeatNet==1.1.3``
            (their declared dependencies, TensorFlow and torch among them, are not needed:
            melomotion runs the ONNX model with onnxruntime and the BeatNet network in NumPy).
``dsp``     librosa's spectral-flux onsets, its dynamic-programming beat tracker and a
            constant-Q pitch per onset (:mod:`.audio`); no meter. Tuned on renders of MIDI files;
            kept as the fallback and as a regression check.
==========  =================================================================================

:func:`transcribe` runs one by name (``None``: the default). Settings of the ``neural`` analyzer
were chosen on real recordings with human annotations (``benchmarks/real_audio.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..errors import InputError

INSTALL_NEURAL = (
    "pip install onnxruntime && pip install --no-deps basic-pitch==0.4.0 BeatNet==1.1.3"
)


@dataclass(frozen=True)
class Analyzer:
    name: str
    summary: str
    licence: str
    available: Callable[[], bool]
    run: Callable


def _neural_available() -> bool:
    from . import beat_model, note_model

    return note_model.available() and beat_model.available()


def _dsp_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("librosa") is not None


def _levels_db(y, hop: int = 256):
    import numpy as np

    n = max(1, len(y) // hop)
    frames = np.asarray(y[: n * hop], np.float64).reshape(n, hop)
    rms = np.sqrt(np.maximum((frames**2).mean(1), 1e-20))
    return 20 * np.log10(rms), hop


def _velocity(db, hop: int, sr: int, t: float, peak_db: float) -> int:
    """The level of the 120 ms after ``t`` mapped from (peak - 40 dB)..peak to 1..127."""
    a = int(t * sr / hop)
    b = max(a + 1, a + int(0.12 * sr / hop))
    level = float(db[min(a, len(db) - 1) : b].max())
    return int(round(min(127, max(1, 1 + 126 * (level - (peak_db - 40)) / 40))))


def _snap(times, onsets, tol: float = 0.035) -> list[float]:
    """Each time moved onto the onset within ``tol`` of it, if any (the beat decoder works in
    20 ms frames; the onsets are 5 ms exact), in order, never two on one onset."""
    import numpy as np

    on = np.asarray(onsets, float)
    out: list[float] = []
    for t in times:
        if len(on):
            k = int(np.argmin(np.abs(on - t)))
            if abs(on[k] - t) <= tol:
                t = float(on[k])
        if not out or t > out[-1] + 1e-3:
            out.append(float(t))
    return out


def run_neural(y, sr: int, *, source: str | None = None):
    """Notes, onsets, beats, downbeats and meter of a recording with the trained models."""
    import numpy as np

    from . import beat_model, note_model
    from .audio import SNAP_S, SR, TPB, _beat_tempo_map
    from .score import RawTrack, TimeSignature, build_score

    if sr != SR:
        import soxr

        y = soxr.resample(y, sr, SR)
        sr = SR
    duration = len(y) / sr
    note_p, onset_p, times = note_model.activations(y, sr)
    notes = note_model.decode_notes(note_p, onset_p, times)
    onsets = note_model.onsets(note_model.flux_onsets(y, sr), notes)
    db, hop = _levels_db(y)
    peak_db = float(db.max()) if len(db) else -200.0
    if not notes or peak_db < -60:
        raise InputError(source, "no note events found: the recording is silent or has no notes")
    track = beat_model.track_beats(y, sr)
    beats = _snap(track.beats, onsets)
    bt = np.asarray(beats, float)
    downbeats = [float(bt[np.argmin(np.abs(bt - d))]) for d in _snap(track.downbeats, onsets)]
    tm, to_tick = _beat_tempo_map(beats, duration)

    def on_beat(t: float) -> float:  # a note this close to a beat starts on it, not before it
        if not len(bt):
            return t
        k = int(np.argmin(np.abs(bt - t)))
        return float(bt[k]) if abs(bt[k] - t) <= SNAP_S else t

    def raw(ns):
        out = []
        for m in ns:
            s = int(round(to_tick(on_beat(m.start))))
            e = max(s + 1, int(round(to_tick(m.end))))
            out.append((s, e - s, m.pitch, _velocity(db, hop, sr, m.start, peak_db), 64))
        return out

    top = note_model.melody(notes)
    tracks = [RawTrack("audio melody", raw(top), 0, False, 0)]
    if len(top) < len(notes):
        tracks.append(RawTrack("audio notes (all voices)", raw(notes), 1, False, 0))
    sigs = []
    if downbeats:
        sigs = [TimeSignature(int(round(to_tick(downbeats[0]))), track.meter, 4)]
    score = build_score(tracks, tm, time_signatures=sigs, source=source)
    tempo = track.tempo_bpm or 120.0
    details = {
        "analyzer": "neural",
        "onsets": [float(t) for t in onsets],
        "beats": [float(b) for b in beats],
        "downbeats": [float(d) for d in downbeats],
        "meter": track.meter if downbeats else None,
        "tempo_bpm": tempo,
        "tempo_confidence": track.octave_confidence,
        "tempo_alternatives": [tempo / 2, tempo * 2],
        "seconds": duration,
        "ticks_per_beat": TPB,
    }
    return score, details


def run_dsp(y, sr: int, *, source: str | None = None):
    from .audio import transcribe as dsp

    score, details = dsp(y, sr, source=source)
    return score, {**details, "analyzer": "dsp", "downbeats": [], "meter": None}


ANALYZERS: dict[str, Analyzer] = {
    "neural": Analyzer(
        "neural",
        "Basic Pitch notes, SuperFlux onsets, BeatNet beats, downbeats and meter",
        "Basic Pitch model Apache-2.0; BeatNet weights CC BY 4.0 (credit Heydari et al.)",
        _neural_available,
        run_neural,
    ),
    "dsp": Analyzer(
        "dsp",
        "librosa onsets and beats, constant-Q pitch (tuned on renders; no meter)",
        "librosa ISC",
        _dsp_available,
        run_dsp,
    ),
}
NAMES = tuple(ANALYZERS)


def default_analyzer() -> str:
    """``neural`` when its models are installed, else ``dsp``."""
    return "neural" if ANALYZERS["neural"].available() else "dsp"


def check_analyzer(name: str | None) -> str:
    """The analyzer's name (``None``: the default); an :class:`InputError` naming the choices,
    or what to install."""
    if name is None:
        return default_analyzer()
    if name not in ANALYZERS:
        raise InputError(None, f"analyzer must be one of {', '.join(NAMES)}, got {name!r}")
    if not ANALYZERS[name].available():
        how = INSTALL_NEURAL if name == "neural" else "pip install 'melomotion[audio]'"
        raise InputError(None, f"the {name} analyzer is not installed: {how}")
    return name


def transcribe(y, sr: int, *, analyzer: str | None = None, source: str | None = None):
    """``(score, details)`` of a recording with the named analyzer (see the module docstring)."""
    return ANALYZERS[check_analyzer(analyzer)].run(y, sr, source=source)
