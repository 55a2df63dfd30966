"""Metric functions over plain arrays (times in seconds). References: reference/algorithms.md.

=============================  ==============================================================
:func:`asynchrony`             landing time minus event time, per event
:func:`f_measure`              mir_eval's beat F-measure of estimated against reference times
:func:`beat_align_score`       Beat Align Score (AIST++/FACT, Bailando) and its chance baseline
:func:`motion_beats`           motion beats: local minima of overall joint speed
:func:`spearman_with_lag`      Spearman correlation of two signals, best cross-correlation lag
:func:`laban_efforts`          Laban Weight, Time, Space, Flow of a trajectory window
                               (Larboulette & Gibet 2015)
=============================  ==============================================================
"""

from __future__ import annotations

from collections.abc import Sequence

BAS_SIGMA = 0.05  # seconds, as AIST++ and Bailando


def asynchrony(events: Sequence[float], landings: Sequence[float]) -> dict[str, float | None]:
    """Statistics of ``landing - event`` (s), paired in order: mean, SD, p95 of |.|, in ms
    (``None`` without events)."""
    import numpy as np

    d = np.asarray(landings, float) - np.asarray(events, float)
    if not len(d):
        return {"mean_asynchrony_ms": None, "sd_asynchrony_ms": None, "p95_abs_asynchrony_ms": None}
    return {
        "mean_asynchrony_ms": float(d.mean() * 1e3),
        "sd_asynchrony_ms": float(d.std() * 1e3),
        "p95_abs_asynchrony_ms": float(np.percentile(np.abs(d), 95) * 1e3),
    }


def f_measure(
    reference: Sequence[float], estimated: Sequence[float], window: float = 0.07
) -> float:
    """mir_eval.beat.f_measure (``f_measure_threshold=window``); 0 when either side is empty."""
    import warnings

    import mir_eval
    import numpy as np

    ref = np.unique(np.asarray(reference, float))
    est = np.unique(np.asarray(estimated, float))
    if not len(ref) or not len(est):
        return 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(mir_eval.beat.f_measure(ref, est, f_measure_threshold=window))


def _bas(a, b, sigma: float) -> float:
    import numpy as np

    a, b = np.sort(np.asarray(a, float)), np.sort(np.asarray(b, float))
    if not len(a) or not len(b):
        return 0.0
    idx = np.clip(np.searchsorted(b, a), 1, len(b) - 1) if len(b) > 1 else np.zeros(len(a), int)
    d = (
        np.minimum(np.abs(a - b[idx]), np.abs(a - b[np.maximum(idx - 1, 0)]))
        if len(b) > 1
        else np.abs(a - b[0])
    )
    return float(np.mean(np.exp(-(d**2) / (2 * sigma**2))))


def beat_align_score(
    music: Sequence[float],
    motion: Sequence[float],
    *,
    duration: float,
    sigma: float = BAS_SIGMA,
    trials: int = 50,
    seed: int = 0,
) -> dict[str, float]:
    """Beat Align Score both ways and the score of random motion beats (same count, uniform).

    ``music_to_motion`` averages over music beats (recall-like), ``motion_to_music`` over motion
    beats (precision-like). Random motion scores about ``sqrt(2 pi) sigma / IBI``; the chance
    baselines are estimated from ``trials`` random motion-beat sets.
    """
    import numpy as np

    rng = np.random.default_rng(seed)
    m2m = _bas(music, motion, sigma)
    back = _bas(motion, music, sigma)
    n = len(motion)
    if n and duration > 0:
        rand = [np.sort(rng.uniform(0, duration, n)) for _ in range(trials)]
        chance_m2m = float(np.mean([_bas(music, r, sigma) for r in rand]))
        chance_back = float(np.mean([_bas(r, music, sigma) for r in rand]))
    else:
        chance_m2m = chance_back = 0.0
    return {
        "beat_align_music_to_motion": m2m,
        "beat_align_motion_to_music": back,
        "beat_align_chance_music_to_motion": chance_m2m,
        "beat_align_chance_motion_to_music": chance_back,
    }


def motion_beats(t, speed, *, min_gap: float = 0.1, min_drop: float = 0.2) -> list[float]:
    """Times of the local minima of a joint-speed signal that follow real motion.

    A minimum counts when the speed before it rose to at least ``min_drop`` of the signal's 95th
    percentile above the minimum (so a robot standing still has no beats), and minima closer than
    ``min_gap`` merge.
    """
    import numpy as np

    t, s = np.asarray(t, float), np.asarray(speed, float)
    if len(s) < 3:
        return []
    top = np.percentile(s, 95)
    if top <= 1e-9:
        return []
    out: list[float] = []
    peak = 0.0
    for i in range(1, len(s) - 1):
        peak = max(peak, s[i])
        if s[i] <= s[i - 1] and s[i] < s[i + 1] and peak - s[i] >= min_drop * top:
            if out and t[i] - out[-1] < min_gap:
                continue
            out.append(float(t[i]))
            peak = s[i]
    return out


def spearman_with_lag(x, y, *, rate: float, max_lag: float = 1.0) -> dict[str, float]:
    """Spearman rho of two equally sampled signals, and the lag (s) of the best Pearson
    cross-correlation of their ranks within +-``max_lag`` (positive: ``y`` follows ``x``)."""
    import numpy as np
    from scipy.stats import rankdata, spearmanr

    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return {"rho": 0.0, "lag_s": 0.0, "rho_at_lag": 0.0}
    rho = float(spearmanr(x, y).statistic)
    rx, ry = rankdata(x), rankdata(y)
    best, best_lag = -2.0, 0
    kmax = int(max_lag * rate)
    for k in range(-kmax, kmax + 1):
        a, b = (rx[: len(rx) - k], ry[k:]) if k >= 0 else (rx[-k:], ry[: len(ry) + k])
        if len(a) < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
            continue
        r = float(np.corrcoef(a, b)[0, 1])
        if r > best:
            best, best_lag = r, k
    return {"rho": rho, "lag_s": best_lag / rate, "rho_at_lag": best}


def laban_efforts(q, rate: float, weights=None) -> dict[str, float]:
    """Laban Effort descriptors of a window ``q`` (n_frames, n_joints) in degrees at ``rate`` Hz
    (Larboulette & Gibet 2015): Weight = max_t sum_j a_j |v_j|^2, Time = mean_t sum_j a_j |acc_j|,
    Space = sum_j a_j path_j / max(|net_j|, 1 degree), Flow = mean_t sum_j a_j |jerk_j|."""
    import numpy as np

    q = np.asarray(q, float)
    if q.ndim != 2 or len(q) < 4:
        return {"weight": 0.0, "time": 0.0, "space": 0.0, "flow": 0.0}
    n = q.shape[1]
    a = np.full(n, 1.0 / n) if weights is None else np.asarray(weights, float)
    v = np.gradient(q, 1 / rate, axis=0)
    acc = np.gradient(v, 1 / rate, axis=0)
    jerk = np.gradient(acc, 1 / rate, axis=0)
    path = np.abs(np.diff(q, axis=0)).sum(axis=0)
    net = np.maximum(np.abs(q[-1] - q[0]), 1.0)
    return {
        "weight": float((np.abs(v) ** 2 @ a).max()),
        "time": float((np.abs(acc) @ a).mean()),
        "space": float((path / net) @ a),
        "flow": float((np.abs(jerk) @ a).mean()),
    }
