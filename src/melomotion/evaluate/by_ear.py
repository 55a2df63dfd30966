"""Expression by ear: does the motion's energy follow the sound a listener hears?

The measure is built from what sounds and what moves, never from a preset's own inputs:

- **loudness**: the RMS level (dB) of the song's audio in 1 s windows: for a MIDI or MusE song the
  synthesised audio the show and the video play (:func:`melomotion.music.synth.song_audio`), for a
  recording the recording itself;
- **motion energy**: the summed joint speed (deg/s) of the simulated commanded trajectory
  (:func:`melomotion.motion.simulate`), averaged over the same windows;
- **rho**: Spearman's rank correlation of the two over the music's span;
- **the shuffled twin**: the same correlation with the motion shifted in time against the sound
  (circular shifts of 10 % to 90 % of the span, which keep each signal's own rhythm and
  smoothness); ``twin_p95`` is their 95th percentile, and a performance follows the sound when
  its rho is above it. A random reordering of windows would be too easy to beat: loudness and
  motion both change slowly, so neighbouring windows are alike.
"""

from __future__ import annotations

from dataclasses import dataclass

WINDOW_S = 1.0
SILENCE_DB = -80.0  # the level given to a digitally silent window


@dataclass(frozen=True)
class ByEar:
    """The result of :func:`by_ear`: ``rho`` (-1..1), ``twin_p95`` (-1..1), ``windows``."""

    rho: float | None
    twin_p95: float | None
    windows: int

    @property
    def above_twin(self) -> bool:
        return self.rho is not None and self.twin_p95 is not None and self.rho > self.twin_p95

    def to_dict(self) -> dict:
        return {
            "rho": self.rho,
            "twin_p95": self.twin_p95,
            "above_twin": self.above_twin,
            "windows": self.windows,
        }


def audio_level_db(samples, sr: int, edges) -> list[float]:
    """The RMS level (dB re full scale, all channels) of ``samples`` between successive ``edges``
    (seconds)."""
    import numpy as np

    x = np.asarray(samples, np.float64)
    if x.ndim == 2:
        x = (x**2).mean(axis=1)
    else:
        x = x**2
    csum = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.clip((np.asarray(edges) * sr).astype(int), 0, len(x))
    out = []
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        ms = (csum[b] - csum[a]) / (b - a) if b > a else 0.0
        out.append(10 * np.log10(ms) if ms > 1e-8 else SILENCE_DB)
    return out


def motion_energy(traj, edges) -> list[float]:
    """Summed joint speed (deg/s) of a trajectory, averaged between successive ``edges``."""
    import numpy as np

    speed = np.abs(traj.qd).sum(axis=1)
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (traj.t >= a) & (traj.t < b)
        out.append(float(speed[sel].mean()) if sel.any() else 0.0)
    return out


def _spearman(x, y) -> float | None:
    import numpy as np
    from scipy.stats import spearmanr

    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(spearmanr(x, y).statistic)


def follow(loud, energy) -> ByEar:
    """rho of ``energy`` against ``loud`` (equal windows) and its shuffled twin's 95th
    percentile."""
    import numpy as np

    n = len(loud)
    rho = _spearman(loud, energy)
    if rho is None:
        return ByEar(None, None, n)
    shifts = range(max(1, int(0.1 * n)), max(2, int(0.9 * n) + 1))
    twins = [r for k in shifts if (r := _spearman(loud, np.roll(energy, k))) is not None]
    p95 = float(np.percentile(twins, 95)) if twins else None
    return ByEar(rho, p95, n)


def by_ear(perf, samples, sr: int, span: tuple[float, float], *, trajectory=None) -> ByEar:
    """How closely ``perf``'s motion energy follows the audio ``samples`` over ``span`` (s)."""
    import numpy as np

    from ..motion import simulate

    traj = trajectory if trajectory is not None else simulate(perf, rate=100.0)
    start, end = span
    n = int((end - start) // WINDOW_S)
    if n < 3:
        return ByEar(None, None, max(n, 0))
    edges = start + WINDOW_S * np.arange(n + 1)
    return follow(audio_level_db(samples, sr, edges), motion_energy(traj, edges))


def music_span(score) -> tuple[float, float]:
    """First onset to last note-off of a Score's non-drum notes (all notes if only drums)."""
    notes = [n for tr in score.tracks if not tr.is_drum for n in tr.notes] or [
        n for tr in score.tracks for n in tr.notes
    ]
    if not notes:
        return (0.0, 0.0)
    return (min(n.start_s for n in notes), max(n.end_s for n in notes))
