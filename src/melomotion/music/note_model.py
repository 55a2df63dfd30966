"""Notes and onsets of a recording from a trained transcription model and a spectral-flux detector.

**Notes.** Basic Pitch (Bittner, Bosch, Rubinstein, Meseguer-Brocal and Ewert, "A lightweight
instrument-agnostic model for polyphonic note transcription and multipitch estimation", ICASSP
2022; the ONNX model inside the ``basic-pitch`` package on PyPI, Apache-2.0) gives, for 88 piano
keys, the probability that a note sounds and that one starts, about 86 times a second. It reads
the signal at 22,050 Hz in windows of 43,844 samples that overlap by 30 frames of 256 samples;
the first and last 15 frames of each window are dropped and the rest laid end to end (the
package's own layout). A frame's time is computed here from its window's start (``(w * 36164 -
3840 + 256 k) / 22050`` s for frame ``k`` of window ``w``), not from a fixed frame rate, so times
do not drift over a long song. Notes are decoded here (not with the package's code): every local
peak in time of a key's onset probability of at least ``ONSET_THRESHOLD`` starts a note, latest
first; the note lasts while the key's note probability stays over ``FRAME_THRESHOLD``, allowing
gaps of up to ``GAP_FRAMES``; notes shorter than ``MIN_NOTE_FRAMES`` are dropped; a note's frames
(and those of the keys beside it, which a tone leaks into) are used up so a later onset on the
same frames makes no second note. The melody is the top voice: of the notes starting within 50 ms
of each other, the highest whose mean probability is at least half the strongest's, each cut
where the next melody note starts.

**Onsets.** A tonal model misses attacks without pitch (drums, strums), and a spectral detector
finds too many in singing. Onsets are the spectral-flux onsets (SuperFlux, Boeck and Widmer,
"Maximum filter vibrato suppression for onset detection", DAFx 2013: a log-magnitude filterbank
spectrum of 24 bands per octave, a 46 ms window (the paper's 2048 samples at 44.1 kHz; a
93 ms one fired ~20 ms before the attacks people mark), 5 ms hop, the positive difference to
the frame two back after a maximum filter of 3 bands across frequency; peaks the largest within
30 ms, ``FLUX_DELTA`` over the mean of the 100 ms before and 30 ms after, 30 ms apart), joined
by the starts of the model's notes that no flux onset lies within 50 ms of and whose onset
probability is at least ``JOIN_THRESHOLD``. The window, ``FLUX_DELTA`` and ``JOIN_THRESHOLD``
were chosen on the shared development set of real recordings (``benchmarks/real_audio.py``;
each sits inside a plateau of its neighbours' scores), never on renders.
"""

from __future__ import annotations

from dataclasses import dataclass

SR = 22050
WINDOW = 43844  # samples per model window (2 s minus one hop)
OVERLAP_FRAMES = 30
FRAME_HOP = 256
WINDOW_HOP = WINDOW - OVERLAP_FRAMES * FRAME_HOP
ONSET_THRESHOLD = 0.5
FRAME_THRESHOLD = 0.3
MIN_NOTE_FRAMES = 11  # 128 ms
GAP_FRAMES = 11
LOWEST_KEY = 21
BATCH = 8  # model windows per run (16 s of audio)
FLUX_HOP = 110  # 5 ms at 22,050 Hz
FLUX_FRAME = 1024  # 46 ms, the SuperFlux paper's window (2048 samples at 44.1 kHz)
FLUX_LAG = 2
FLUX_DELTA = 0.15  # over the mean, on the onset function scaled to its 99th percentile
NEAR_S = 0.05
JOIN_THRESHOLD = 0.8  # a note start joins the flux onsets when its onset probability is this high
LICENCE = "Basic Pitch model: Apache-2.0, Spotify (github.com/spotify/basic-pitch)"


@dataclass(frozen=True)
class ModelNote:
    """A transcribed note: start and end (s), MIDI pitch, and the model's mean probability."""

    start: float
    end: float
    pitch: int
    strength: float
    onset: float = 1.0  # the peak onset probability that started it


def model_path():
    from .weights import package_file

    return package_file("basic_pitch", "saved_models/icassp_2022/nmp.onnx")


def available() -> bool:
    import importlib.util

    return model_path() is not None and importlib.util.find_spec("onnxruntime") is not None


def activations(y, sr: int = SR):
    """``(note, onset, times)``: per-frame note and onset probabilities ``(frames, 88)`` and
    the frames' times (s)."""
    import numpy as np

    from .weights import loading, onnx_session

    if sr != SR:
        import soxr

        y = soxr.resample(y, sr, SR)
    path = model_path()
    if path is None:
        raise ImportError("basic-pitch is not installed")
    with loading("the note model (Basic Pitch, ONNX)"):
        sess = onnx_session(path)
    names = [o.name for o in sess.get_outputs()]
    # the exported graph's outputs: :0 contour (264 bins), :1 note, :2 onset (88 keys)
    i_note = names.index("StatefulPartitionedCall:1")
    i_onset = names.index("StatefulPartitionedCall:2")
    inp = sess.get_inputs()[0].name
    half = OVERLAP_FRAMES // 2
    lead = half * FRAME_HOP
    pad = np.concatenate([np.zeros(lead, np.float32), np.asarray(y, np.float32)])
    keep = np.arange(half, WINDOW // FRAME_HOP + 1 - half)
    starts = list(range(0, len(y) + lead, WINDOW_HOP))
    notes, onsets, times = [], [], []
    for b in range(0, len(starts), BATCH):
        group = starts[b : b + BATCH]
        x = np.zeros((len(group), WINDOW, 1), np.float32)
        for i, start in enumerate(group):
            part = pad[start : start + WINDOW]
            x[i, : len(part), 0] = part
        out = sess.run(None, {inp: x})
        for i, start in enumerate(group):
            notes.append(out[i_note][i, keep])
            onsets.append(out[i_onset][i, keep])
            times.append((start - lead + keep * FRAME_HOP) / SR)
    t = np.concatenate(times)
    inside = t < len(y) / SR
    return np.concatenate(notes)[inside], np.concatenate(onsets)[inside], t[inside]


def decode_notes(note, onset, times) -> list[ModelNote]:
    """Notes from the model's probabilities (see the module docstring)."""
    import numpy as np

    n = len(times)
    if n < 3:
        return []
    peak = (
        (onset[1:-1] > onset[:-2]) & (onset[1:-1] >= onset[2:]) & (onset[1:-1] >= ONSET_THRESHOLD)
    )
    ti, ki = np.nonzero(peak)
    ti = ti + 1
    order = np.lexsort((ki, -ti))
    left = note.copy()
    out = []
    for t0, k in zip(ti[order], ki[order], strict=True):
        t, gap = t0 + 1, 0
        while t < n - 1 and gap < GAP_FRAMES:
            gap = gap + 1 if left[t, k] < FRAME_THRESHOLD else 0
            t += 1
        t -= gap
        if t - t0 <= MIN_NOTE_FRAMES:
            continue
        left[t0:t, max(0, k - 1) : k + 2] = 0
        out.append(
            ModelNote(
                float(times[t0]),
                float(times[min(t, n - 1)]),
                LOWEST_KEY + int(k),
                float(note[t0:t, k].mean()),
                float(onset[t0, k]),
            )
        )
    return sorted(out, key=lambda m: (m.start, m.pitch))


def melody(notes: list[ModelNote]) -> list[ModelNote]:
    """The top voice of ``notes`` (see the module docstring)."""
    groups: list[list[ModelNote]] = []
    for m in notes:
        if groups and m.start - groups[-1][0].start < NEAR_S:
            groups[-1].append(m)
        else:
            groups.append([m])
    top = []
    for g in groups:
        strongest = max(m.strength for m in g)
        top.append(max((m for m in g if m.strength >= 0.5 * strongest), key=lambda m: m.pitch))
    out = []
    for i, m in enumerate(top):
        end = min(m.end, top[i + 1].start) if i + 1 < len(top) else m.end
        out.append(ModelNote(m.start, max(end, m.start + 0.02), m.pitch, m.strength, m.onset))
    return out


def _log_filterbank(n_fft: int, sr: int):
    import numpy as np

    from .beat_model import FREF

    nb = n_fft // 2 + 1
    lo = np.floor(np.log2(30.0 / FREF) * 24)
    hi = np.ceil(np.log2(min(16000.0, sr / 2) / FREF) * 24)
    f = FREF * 2.0 ** (np.arange(lo, hi + 1) / 24)
    idx = np.unique(np.clip(np.round(f * n_fft / sr).astype(int), 1, nb - 1))
    fb = np.zeros((nb, len(idx) - 2), np.float32)
    for b in range(len(idx) - 2):
        a, c, e = (int(v) for v in idx[b : b + 3])
        fb[a : c + 1, b] = np.linspace(0, 1, c - a + 1) if c > a else 1.0
        fb[c : e + 1, b] = np.maximum(fb[c : e + 1, b], np.linspace(1, 0, e - c + 1))
        fb[:, b] /= fb[:, b].sum()
    return fb


def flux_onsets(y, sr: int = SR, delta: float = FLUX_DELTA):
    """SuperFlux onset times (s) of mono ``y`` (see the module docstring)."""
    import numpy as np
    from scipy.ndimage import maximum_filter1d, uniform_filter1d

    n = max(1, int(np.ceil(len(y) / FLUX_HOP)))
    pad = np.concatenate(
        [
            np.zeros(FLUX_FRAME // 2, np.float32),
            np.asarray(y, np.float32),
            np.zeros(FLUX_FRAME, np.float32),
        ]
    )
    win = np.hanning(FLUX_FRAME).astype(np.float32)
    fb = _log_filterbank(FLUX_FRAME, sr)
    spec = np.empty((n, fb.shape[1]), np.float32)
    step = 1024
    for a in range(0, n, step):
        idx = (np.arange(a, min(n, a + step)) * FLUX_HOP)[:, None] + np.arange(FLUX_FRAME)
        spec[a : a + len(idx)] = np.log10(1.0 + 100.0 * (np.abs(np.fft.rfft(pad[idx] * win)) @ fb))
    ref = maximum_filter1d(spec, 3, axis=1)
    odf = np.zeros(n, np.float32)
    odf[FLUX_LAG:] = np.maximum(spec[FLUX_LAG:] - ref[:-FLUX_LAG], 0).sum(1)
    scale = float(np.percentile(odf, 99)) if n > 10 else float(odf.max())
    if scale <= 0:
        return []
    odf /= scale
    fps = sr / FLUX_HOP
    w = max(1, int(round(0.03 * fps)))
    pre, post = int(round(0.1 * fps)), w
    local_max = maximum_filter1d(odf, 2 * w + 1, mode="constant")
    # mean of [t - pre, t + post]: a centred uniform filter shifted by (post - pre) / 2
    size = pre + post + 1
    mean = uniform_filter1d(odf, size, mode="constant", origin=(pre - post) // 2)
    cand = np.nonzero((odf == local_max) & (odf >= mean + delta) & (odf > 0))[0]
    out: list[float] = []
    for f in cand:
        t = f / fps
        if not out or t - out[-1] >= 0.03:
            out.append(float(t))
    return out


def onsets(flux: list[float], notes: list[ModelNote]) -> list[float]:
    """The flux onsets joined by the model's note starts that no flux onset is near."""
    import numpy as np

    fl = np.asarray(flux, float)
    extra = [
        m.start
        for m in notes
        if m.onset >= JOIN_THRESHOLD
        and (not len(fl) or float(np.min(np.abs(fl - m.start))) > NEAR_S)
    ]
    out: list[float] = []
    for t in sorted(list(flux) + extra):
        if not out or t - out[-1] >= 0.03:
            out.append(t)
    return out
