"""Beats, downbeats and meter of a recording from a trained network and a bar-pointer model.

**Activations.** BeatNet's CRNN (Heydari, Cwitkowitz and Duan, "BeatNet: CRNN and particle
filtering for online joint beat downbeat and meter tracking", ISMIR 2021; weights in the
``BeatNet`` package on PyPI, CC BY 4.0) gives, 50 times a second, the probability of a beat, a
downbeat, or neither. Its input, computed here with NumPy as its authors' feature extractor
specifies it: the mono signal at 22,050 Hz in Hann-windowed frames of 1,411 samples (64 ms) every
441 (20 ms), centred on the hop; the magnitude spectrum through a logarithmic filterbank of 24
bands per octave from 30 Hz to 17 kHz (triangular, unit-area filters between the FFT bins nearest
each band's frequency, A4 = 440 Hz, duplicate bins merged: 136 bands), ``log10(1 + x)``, and
its positive first difference: 272 values per frame. The network (a 1-D convolution of 2
kernels of 10 over the frequency axis, max-pooling by 2, a dense layer of 150, two LSTM layers
of 150, a dense layer of 3 and a softmax) runs here in NumPy from the weights file, read without
torch (:func:`melomotion.music.weights.read_state_dict`). The LSTM is causal, so the same
activations serve a live performance.

**Decoding.** The bar-pointer state space of Krebs, Boeck and Widmer ("An efficient state-space
model for joint tempo and meter tracking", ISMIR 2015) as madmom uses it: a state is a tempo (a
whole number of frames per beat, 55..215 bpm) and a position in the bar; the position advances
one frame per frame; the tempo may change only where a beat begins, with probability
``exp(-100 |ratio - 1|)``; the first 1/16 of each beat observes the beat probability (the first
beat of the bar the downbeat probability), the rest the "neither" probability shared out. Viterbi
decoding for 3 and 4 beats a bar; the meter with the likelier path wins. Each beat is then moved to
the activation's peak within its beat region. The decoder is written here (NumPy), not taken from
madmom.

**Tempo octave.** The tempo is the median beat interval of the path. Its confidence is how much
weaker the activation is half-way between the beats than on them (1: nothing between the beats,
so double the tempo is unlikely; 0: as strong between as on the beats); half and double tempo
are reported as the alternatives.
"""

from __future__ import annotations

from dataclasses import dataclass

SR = 22050
FRAME, HOP, FPS = 1411, 441, 50
BANDS_PER_OCTAVE, FMIN, FMAX, FREF = 24, 30.0, 17000.0, 440.0
MIN_BPM, MAX_BPM = 55.0, 215.0
TEMPO_LAMBDA = 100.0
OBS_LAMBDA = 16
ACT_THRESHOLD = 0.05
METERS = (3, 4)
MODEL = 1  # BeatNet's model 1 (the one trained with GTZAN held out)
LICENCE = "BeatNet weights: CC BY 4.0, Mojtaba Heydari et al. (github.com/mjhydri/BeatNet)"


@dataclass(frozen=True)
class BeatTrack:
    """Beats (s), which of them are downbeats, the meter (beats a bar) and the tempo."""

    beats: tuple[float, ...]
    downbeats: tuple[float, ...]
    meter: int
    tempo_bpm: float
    octave_confidence: float


def available() -> bool:
    from .weights import package_file

    return package_file("BeatNet", f"models/model_{MODEL}_weights.pt") is not None


def filterbank(frame: int = FRAME, sr: int = SR):
    """The logarithmic filterbank ``(frame // 2, bands)`` described in the module docstring."""
    import numpy as np

    nb = frame >> 1
    binf = np.fft.fftfreq(nb * 2, 1.0 / sr)[:nb]
    left = np.floor(np.log2(FMIN / FREF) * BANDS_PER_OCTAVE)
    right = np.ceil(np.log2(FMAX / FREF) * BANDS_PER_OCTAVE)
    f = FREF * 2.0 ** (np.arange(left, right) / BANDS_PER_OCTAVE)
    f = f[np.searchsorted(f, FMIN) :]
    f = f[: np.searchsorted(f, FMAX, "right")]
    idx = np.clip(binf.searchsorted(f), 1, nb - 1)
    idx = idx - ((f - binf[idx - 1]) < (binf[idx] - f))
    idx = np.unique(idx)
    fb = np.zeros((nb, len(idx) - 2), np.float32)
    for b in range(len(idx) - 2):
        start, center, stop = (int(v) for v in idx[b : b + 3])
        if stop - start < 2:
            center, stop = start, start + 1
        tri = np.concatenate(
            [
                np.linspace(0, 1, center - start, endpoint=False),
                np.linspace(1, 0, stop - center, endpoint=False),
            ]
        )
        fb[start:stop, b] = tri / tri.sum()
    return fb


def magnitudes(frames, win):
    """``|rfft(frame * win)|`` of each row of ``frames`` ``(k, FRAME)``, the bins the
    filterbank takes."""
    import numpy as np

    return np.abs(np.fft.rfft(frames * win, axis=1))[:, : FRAME >> 1]


def log_spectrum(frames, win, fb):
    """``log10(1 + |rfft(frame * win)| @ fb)`` of each row of ``frames`` ``(k, FRAME)``."""
    import numpy as np

    return np.log10(magnitudes(frames, win) @ fb + 1.0)


def features(y):
    """BeatNet's input, ``(frames, 272)``, for mono ``y`` at 22,050 Hz."""
    import numpy as np

    n = max(1, int(np.ceil(len(y) / HOP)))
    pad = np.concatenate(
        [np.zeros(FRAME // 2, np.float32), np.asarray(y, np.float32), np.zeros(FRAME, np.float32)]
    )
    win = np.hanning(FRAME).astype(np.float32)
    fb = filterbank()
    out = np.empty((n, 2 * fb.shape[1]), np.float32)
    step = 2048  # frames at a time, to bound memory on long songs
    prev = None
    for a in range(0, n, step):
        idx = (np.arange(a, min(n, a + step)) * HOP)[:, None] + np.arange(FRAME)[None, :]
        s = log_spectrum(pad[idx], win, fb)
        d = np.empty_like(s)
        d[0] = 0.0 if prev is None else np.maximum(s[0] - prev, 0)
        d[1:] = np.maximum(s[1:] - s[:-1], 0)
        prev = s[-1]
        out[a : a + len(s)] = np.hstack([s, d])
    return out


_WEIGHTS: dict = {}


def _weights():
    if MODEL not in _WEIGHTS:
        from .weights import loading, package_file, read_state_dict

        path = package_file("BeatNet", f"models/model_{MODEL}_weights.pt")
        if path is None:
            raise ImportError("BeatNet is not installed")
        with loading("the beat model (BeatNet)"):
            _WEIGHTS[MODEL] = read_state_dict(path)
    return _WEIGHTS[MODEL]


def _recurrent(w, layer: int):
    """The LSTM layer's recurrent weights transposed and contiguous, made once: a stream calls
    :func:`network` for every frame, and copying them each time was a fifth of ``melomotion
    listen``'s CPU."""
    import numpy as np

    key = (MODEL, layer)
    if key not in _RECURRENT:
        _RECURRENT[key] = np.ascontiguousarray(w[f"lstm.weight_hh_l{layer}"].T)
    return _RECURRENT[key]


_RECURRENT: dict = {}


def _sigmoid(x):
    import numpy as np

    return 0.5 * (1.0 + np.tanh(0.5 * x))


def activations(y):
    """``(frames, 3)``: probabilities of beat (not downbeat), downbeat, neither, 50 per second."""
    return network(features(y))[0]


def network(x, state=None):
    """The network on feature frames ``x`` ``(frames, 272)``: ``(probabilities (frames, 3),
    state)``. ``state`` (the two LSTM layers' ``(h, c)``, zeros when ``None``) carries on from
    the frames before, so a stream fed in blocks gives the activations of the whole at once."""
    import numpy as np

    w = _weights()
    t = len(x)
    k = w["conv1.weight"][:, 0, :]
    kw = k.shape[1]
    win = np.lib.stride_tricks.sliding_window_view(x, kw, axis=1)
    c = np.maximum(np.einsum("tjk,ck->tcj", win, k) + w["conv1.bias"][None, :, None], 0)
    half = c.shape[2] // 2
    c = c[:, :, : 2 * half].reshape(t, 2, half, 2).max(3).reshape(t, -1)
    h = c @ w["linear0.weight"].T + w["linear0.bias"]
    new_state = []
    for layer in (0, 1):
        wi, wh = w[f"lstm.weight_ih_l{layer}"], w[f"lstm.weight_hh_l{layer}"]
        g_in = h @ wi.T + (w[f"lstm.bias_ih_l{layer}"] + w[f"lstm.bias_hh_l{layer}"])
        n = wh.shape[1]
        whT = _recurrent(w, layer)
        if state is None:
            hs, cs = np.zeros(n, np.float32), np.zeros(n, np.float32)
        else:
            hs, cs = state[layer]
        out = np.empty((t, n), np.float32)
        for i in range(t):  # gates in PyTorch's order: input, forget, cell, output
            g = g_in[i] + hs @ whT
            cs = _sigmoid(g[n : 2 * n]) * cs + _sigmoid(g[:n]) * np.tanh(g[2 * n : 3 * n])
            hs = _sigmoid(g[3 * n :]) * np.tanh(cs)
            out[i] = hs
        new_state.append((hs, cs))
        h = out
    z = h @ w["linear.weight"].T + w["linear.bias"]
    z = np.exp(z - z.max(1, keepdims=True))
    return z / z.sum(1, keepdims=True), new_state


def _viterbi(lobs, intervals, meter, log_tempo):
    """Best bar-pointer path for one meter: ``(log probability, positions, tempo indices)``."""
    import numpy as np

    n = len(intervals)
    lens = meter * intervals
    off = np.concatenate([[0], np.cumsum(lens)[:-1]])
    s = int(lens.sum())
    pos = np.concatenate([np.arange(m) for m in lens])
    tem = np.repeat(np.arange(n), lens)
    region = intervals[tem] / OBS_LAMBDA
    kind = np.where(pos % intervals[tem] < region, np.where(pos < region, 0, 1), 2)
    heads = [off + k * intervals for k in range(meter)]
    tails = [off + (k * intervals - 1) % lens for k in range(meter)]
    t = len(lobs)
    delta = np.full(s, -np.log(s)) + lobs[0][kind]
    ptr = np.zeros((t, meter, n), np.int16)
    cols = np.arange(n)
    new = np.empty(s)
    for i in range(1, t):
        new[1:] = delta[:-1]
        for k in range(meter):
            cand = delta[tails[k]][:, None] + log_tempo
            arg = cand.argmax(0)
            ptr[i, k] = arg
            new[heads[k]] = cand[arg, cols]
        delta, new = new + lobs[i][kind], delta
    state = int(delta.argmax())
    best = float(delta[state])
    path = np.empty(t, np.int64)
    path[-1] = state
    for i in range(t - 1, 0, -1):
        j, p = tem[state], pos[state]
        if p % intervals[j] == 0:
            k = p // intervals[j]
            state = int(tails[k][ptr[i, k, j]])
        else:
            state -= 1
        path[i - 1] = state
    return best, pos[path], tem[path]


def decode(act, fps: int = FPS, meters=METERS) -> BeatTrack:
    """Beats, downbeats and meter from activations ``(frames, >=2)`` (see the module docstring)."""
    import numpy as np

    beat = act[:, 0].astype(np.float64)
    down = act[:, 1].astype(np.float64)
    active = np.nonzero(beat + down > ACT_THRESHOLD)[0]
    if len(active) < 2:
        return BeatTrack((), (), 4, 0.0, 0.0)
    a0, a1 = int(active[0]), int(active[-1]) + 1
    b, d = beat[a0:a1], down[a0:a1]
    intervals = np.unique(
        np.round(np.linspace(60 * fps / MAX_BPM, 60 * fps / MIN_BPM, 400)).astype(int)
    )
    log_tempo = -TEMPO_LAMBDA * np.abs(intervals[None, :] / intervals[:, None] - 1)
    log_tempo -= np.log(np.exp(log_tempo).sum(1, keepdims=True))
    eps = 1e-12
    lobs = np.stack(
        [np.log(d + eps), np.log(b + eps), np.log(np.maximum(1 - b - d, eps) / (OBS_LAMBDA - 1))],
        1,
    )
    best = None
    for m in meters:
        score, pos, tem = _viterbi(lobs, intervals, m, log_tempo)
        if best is None or score > best[0]:
            best = (score, m, pos, tem)
    _score, meter, pos, tem = best
    ivl = intervals[tem]
    starts = np.nonzero(pos % ivl == 0)[0]
    both = b + d
    beats, downs = [], []
    for i in starts:
        w = max(1, int(ivl[i] / OBS_LAMBDA))
        lo, hi = max(0, i - w), min(len(both), i + w + 1)
        at = lo + int(np.argmax(both[lo:hi]))
        tb = (at + a0) / fps
        if beats and tb <= beats[-1]:
            continue
        beats.append(tb)
        if pos[i] == 0:
            downs.append(tb)
    if len(beats) < 2:
        return BeatTrack(tuple(beats), tuple(downs), meter, 0.0, 0.0)
    bt = np.asarray(beats)
    tempo = float(60.0 / np.median(np.diff(bt)))
    frames = np.clip(np.round(bt * fps).astype(int) - a0, 0, len(both) - 1)
    mids = np.clip(np.round((bt[:-1] + bt[1:]) / 2 * fps).astype(int) - a0, 0, len(both) - 1)
    on, off = float(both[frames].mean()), float(both[mids].mean())
    conf = float(np.clip(1.0 - off / on, 0.0, 1.0)) if on > 0 else 0.0
    return BeatTrack(tuple(beats), tuple(downs), int(meter), tempo, conf)


def track_beats(y, sr: int = SR) -> BeatTrack:
    """Beats, downbeats, meter and tempo of mono ``y`` (resampled to 22,050 Hz if need be)."""
    if sr != SR:
        import soxr

        y = soxr.resample(y, sr, SR)
    return decode(activations(y))
