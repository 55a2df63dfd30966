"""The level of a recording as a listener hears it: ITU-R BS.1770 K-weighting.

The K filter is a high shelf (+4 dB above about 1.7 kHz, the head's effect) followed by a high
pass (about 38 Hz, the ear's low-frequency roll-off), as ITU-R BS.1770-4 specifies it at 48 kHz;
other sample rates use the same analogue filters through the bilinear transform.
:func:`k_weighted_power` gives the mean square of the filtered signal per frame; ``-0.691 + 10
log10`` of a frame's power is its loudness in LUFS (one channel). :func:`integrated_loudness` is
BS.1770's gated programme loudness (400 ms blocks with 75 % overlap, an absolute gate at -70
LUFS and a relative one 10 LU below).
"""

from __future__ import annotations

import math

SHELF_DB, SHELF_HZ, SHELF_Q = 3.999843853973347, 1681.974450955533, 0.7071752369554196
SHELF_VB_EXP = 0.4996667741545416  # the shelf's mid-band gain, as a power of its top gain
HIGHPASS_HZ, HIGHPASS_Q = 38.13547087602444, 0.5003270373238773


def k_filter(sr: int):
    """The two biquads ``[(b, a), (b, a)]`` of the K-weighting at ``sr`` Hz: the analogue shelf
    and high pass behind BS.1770's 48 kHz coefficients, discretised with the bilinear transform
    at ``sr`` (the parametrisation used by libebur128; at 48 kHz it gives BS.1770's table)."""
    k = math.tan(math.pi * SHELF_HZ / sr)
    vh = 10 ** (SHELF_DB / 20)
    vb = vh**SHELF_VB_EXP
    a0 = 1 + k / SHELF_Q + k * k
    shelf_b = [
        (vh + vb * k / SHELF_Q + k * k) / a0,
        2 * (k * k - vh) / a0,
        (vh - vb * k / SHELF_Q + k * k) / a0,
    ]
    shelf_a = [1.0, 2 * (k * k - 1) / a0, (1 - k / SHELF_Q + k * k) / a0]
    k = math.tan(math.pi * HIGHPASS_HZ / sr)
    a0 = 1 + k / HIGHPASS_Q + k * k
    hp_b = [1.0, -2.0, 1.0]
    hp_a = [1.0, 2 * (k * k - 1) / a0, (1 - k / HIGHPASS_Q + k * k) / a0]
    return [(shelf_b, shelf_a), (hp_b, hp_a)]


def k_weighted(y, sr: int):
    """``y`` (samples, or samples x channels) through the K filter."""
    import numpy as np
    from scipy.signal import lfilter

    out = np.asarray(y, np.float64)
    for b, a in k_filter(sr):
        out = lfilter(b, a, out, axis=0)
    return out


def k_weighted_power(y, sr: int, hop_s: float = 0.05):
    """Mean square of the K-weighted signal per ``hop_s`` frame, summed over channels (mono:
    the one channel); ``(power, frame rate)``."""

    z = k_weighted(y, sr) ** 2
    if z.ndim == 2:
        z = z.sum(axis=1)
    hop = max(1, int(round(hop_s * sr)))
    n = len(z) // hop
    return z[: n * hop].reshape(n, hop).mean(axis=1), sr / hop


def integrated_loudness(y, sr: int) -> float:
    """BS.1770 integrated loudness (LUFS) of ``y``: gated 400 ms blocks; ``-inf`` for silence."""
    import numpy as np

    z = k_weighted(y, sr) ** 2
    if z.ndim == 2:
        z = z.sum(axis=1)
    block, step = int(0.4 * sr), int(0.1 * sr)
    if len(z) < block:
        blocks = np.array([z.mean()]) if len(z) else np.zeros(0)
    else:
        csum = np.concatenate([[0.0], np.cumsum(z)])
        starts = np.arange(0, len(z) - block + 1, step)
        blocks = (csum[starts + block] - csum[starts]) / block
    with np.errstate(divide="ignore"):
        lk = -0.691 + 10 * np.log10(blocks)
    kept = blocks[lk > -70]
    if not len(kept):
        return float("-inf")
    rel = -0.691 + 10 * np.log10(kept.mean()) - 10
    kept = blocks[(lk > -70) & (lk > rel)]
    return float(-0.691 + 10 * np.log10(kept.mean()))
