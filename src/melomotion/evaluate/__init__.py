"""Objective measures of a performance: the thesis's survey questions (timing, expression, overall)
answered with numbers, on the servo model's trajectory rather than the raw commands.

=====================  ==========================================================
:func:`evaluate`       all metrics of a performance against its song's analysis
:data:`GROUPS`         the metric names by question
=====================  ==========================================================

Timing (survey question 1): each cue's *landing* is when the servos it moves arrive (all of them),
or, for a move interrupted before it arrives, when the next command takes over (the motion changes
direction); its *asynchrony* is landing minus the note's time. Landings are scored with
mir_eval's beat F-measure (70 ms) against the melody's note onsets and against the beat grid, and
the Beat Align Score relates the motion beats (local minima of overall joint speed) to the music's
beats, both ways, next to its chance level.

Expression (question 2), by ear: Spearman correlation of the motion energy (summed joint speed)
with the RMS level of the song's audio in 1 s windows, next to its shuffled twin
(:mod:`.by_ear`; needs the audio). Against the notes: Spearman correlation of motion energy
(sum of squared joint speeds) with the notes' loudness
(:func:`melomotion.analysis.dynamics.mean_loudness`: the root of the summed squared velocities
of the sounding notes, time-averaged), both in 100 ms frames and then averaged over 1 s
windows, over the music's span (first onset to last note-off), with the lag of the best
cross-correlation. The 1 s window is deliberate: the motion lands on the notes, so its speed is
lowest exactly where a new note makes the sound loudest, and a dance follows loudness over a
gesture or two, not within one; the correlation of the raw 100 ms frames is reported as
``energy_note_loudness_spearman_100ms``. A song whose loudness does not vary (within 10 % of its
median in 90 % of the windows, e.g. a chorale or fiddle tune at one velocity) has nothing to
follow: the correlation is ``None``. Also: Laban Weight, Time, Space and Flow per phrase (LBDM);
range of motion per joint; variety (distinct poses at 5 degrees, distinct gestures, longest run
of one pose).

Safety: samples of the trajectory outside a joint's limits or faster than its speed limit (both
must be 0) and the share of joint moves that reached their target (over the cues that set a goal:
an expressive sustain drift is meant to be cut short by the next note).
"""

from __future__ import annotations

import math

from ..analysis import Analysis
from ..analysis.dynamics import texture_loudness
from ..motion.servo import Trajectory, simulate
from ..performance import Performance
from . import metrics

GROUPS = ("timing", "expression", "safety")

#: every metric's unit and one-line meaning (the ``evaluate`` table, ``--json``'s ``about`` block
#: and the docs); per-joint metrics are listed once by their prefix
METRICS: dict[str, tuple[str, str]] = {
    "timing.events": ("count", "melody notes that could be danced to"),
    "timing.mean_asynchrony_ms": ("ms", "mean landing minus note time (+ late, - early)"),
    "timing.sd_asynchrony_ms": ("ms", "spread of the asynchrony"),
    "timing.p95_abs_asynchrony_ms": ("ms", "95 % of landings are this close to their note"),
    "timing.onset_f_measure": ("0..1", "landings matched to note onsets within 70 ms (F)"),
    "timing.beat_f_measure": ("0..1", "landings matched to the beats within 70 ms (F)"),
    "timing.motion_beats": ("count", "local minima of the overall joint speed"),
    "timing.beat_align_music_to_motion": ("0..1", "music beats near a motion beat (BAS)"),
    "timing.beat_align_motion_to_music": ("0..1", "motion beats near a music beat (BAS)"),
    "timing.beat_align_chance_music_to_motion": ("0..1", "the same for random motion beats"),
    "timing.beat_align_chance_motion_to_music": ("0..1", "the same for random music beats"),
    "expression.energy_loudness_spearman": (
        "-1..1",
        "motion energy follows the sound's RMS level, 1 s windows (by ear; None: no audio)",
    ),
    "expression.energy_loudness_twin_p95": (
        "-1..1",
        "the same with the motion shifted in time (95th percentile): chance level",
    ),
    "expression.energy_note_loudness_spearman": (
        "-1..1",
        "motion energy follows the notes' loudness (1 s windows; None: no dynamics)",
    ),
    "expression.energy_note_loudness_lag_s": ("s", "lag of the best energy-note loudness fit"),
    "expression.energy_note_loudness_spearman_at_lag": ("-1..1", "the correlation at that lag"),
    "expression.energy_note_loudness_spearman_100ms": ("-1..1", "the same on 100 ms frames"),
    "expression.laban_weight": ("deg^2/s^2", "Laban Weight: peak squared joint speed"),
    "expression.laban_time": ("deg/s^2", "Laban Time: mean joint acceleration (sudden: high)"),
    "expression.laban_space": ("ratio >= 1", "Laban Space: path over net displacement"),
    "expression.laban_flow": ("deg/s^3", "Laban Flow: mean jerk (free: high, bound: low)"),
    "expression.phrases": ("count", "LBDM phrases the Laban efforts are averaged over"),
    "expression.range_of_motion_deg": ("deg", "each joint's range used"),
    "expression.range_of_motion_share": ("0..1", "each joint's range used, share of its limits"),
    "expression.mean_range_of_motion_share": ("0..1", "mean share over the joints that move"),
    "expression.distinct_poses": ("count", "different poses on a 5 degree grid"),
    "expression.distinct_gestures": ("count", "different gestures performed"),
    "expression.longest_repetition": ("cues", "longest run of one pose"),
    "safety.limit_violations": ("samples", "trajectory samples outside a joint's limits (0)"),
    "safety.speed_violations": ("samples", "samples faster than a joint's speed limit (0)"),
    "safety.reached_share": ("0..1", "joint moves that reached their target"),
    "safety.worst_lateness_ms": ("ms", "the latest landing after its note"),
    "safety.cues": ("count", "cues in the performance"),
}


def about(key: str) -> tuple[str, str]:
    """(unit, meaning) of a flattened metric name; per-joint names use their prefix's entry."""
    if key in METRICS:
        return METRICS[key]
    head = key.rsplit(".", 1)[0]
    return METRICS.get(head, ("", ""))


FRAME_S = 0.1
WINDOW_S = 1.0  # energy and loudness are compared as 1 s moving averages
# loudness within MIN_CHANGE of its median in all but MIN_SHARE of the windows: no dynamics
MIN_CHANGE, MIN_SHARE = 0.1, 0.1
POSE_GRID_DEG = 5.0


def _landings(perf: Performance, traj: Trajectory) -> tuple[list[float], list[float]]:
    """(event times, landing times) of the cues that a musical event caused."""
    ends: dict[int, float] = {}
    for r in traj.report.reaches:
        if r.end_t is not None:
            ends[r.cue] = max(ends.get(r.cue, -math.inf), r.end_t)
    ev, land = [], []
    for k, c in enumerate(perf.cues):
        if c.cause.get("kind") not in ("note", "gesture") or k not in ends:
            continue
        ev.append(c.t)
        land.append(ends[k])
    return ev, land


def evaluate(
    perf: Performance,
    analysis: Analysis,
    *,
    trajectory: Trajectory | None = None,
    audio: tuple | None = None,
) -> dict:
    """All metrics, grouped by question: ``{"timing": ..., "expression": ..., "safety": ...}``.

    ``audio``: the song as it sounds, ``(samples, sample_rate)``
    (:func:`melomotion.music.synth.song_audio`, or the recording); with it,
    ``energy_loudness_spearman`` says how closely the motion follows what a listener hears
    (:mod:`.by_ear`), next to its shuffled twin. Without it those two are ``None``; the
    correlation with the notes' loudness is ``energy_note_loudness_spearman`` either way."""
    import numpy as np

    traj = trajectory or simulate(perf, rate=100.0)
    robot = perf.robot
    t, q, qd = traj.t, traj.q, traj.qd
    duration = max(perf.duration_s, analysis.duration_s)
    # ---- timing
    ev, land = _landings(perf, traj)
    onsets = sorted({n.start_s for n in analysis.track.notes})
    beats = [b.t for b in analysis.beats]
    speed = np.sqrt((qd**2).sum(axis=1))
    mbeats = metrics.motion_beats(t, speed)
    timing = {
        "events": len(ev),
        **metrics.asynchrony(ev, land),
        "onset_f_measure": metrics.f_measure(onsets, land),
        "beat_f_measure": metrics.f_measure(beats, land),
        "motion_beats": len(mbeats),
        **metrics.beat_align_score(beats, mbeats, duration=duration),
    }
    # ---- expression
    frames = np.arange(0.0, duration, FRAME_S)
    energy = np.array(
        [
            float((qd[(t >= f) & (t < f + FRAME_S)] ** 2).sum(axis=1).mean())
            if np.any((t >= f) & (t < f + FRAME_S))
            else 0.0
            for f in frames
        ]
    )
    loud = np.asarray(texture_loudness(analysis.score, frames, frames + FRAME_S))
    raw = metrics.spearman_with_lag(loud, energy, rate=1 / FRAME_S)
    # the music's span (first onset to last note-off), both signals averaged over WINDOW_S
    notes = [n for tr in analysis.score.tracks if not tr.is_drum for n in tr.notes]
    span = (
        (frames >= min(n.start_s for n in notes)) & (frames < max(n.end_s for n in notes))
        if notes
        else np.zeros(len(frames), bool)
    )
    w = max(1, int(round(WINDOW_S / FRAME_S)))
    kernel = np.ones(w) / w
    loud_w = np.convolve(loud[span], kernel, "valid") if span.sum() >= w else np.zeros(0)
    energy_w = np.convolve(energy[span], kernel, "valid") if span.sum() >= w else np.zeros(0)
    dynamic = (
        len(loud_w) > 2
        and np.median(loud_w) > 0
        and np.mean(np.abs(loud_w - np.median(loud_w)) > MIN_CHANGE * np.median(loud_w))
        >= MIN_SHARE
    )
    corr = (
        metrics.spearman_with_lag(loud_w, energy_w, rate=1 / FRAME_S)
        if dynamic
        else {"rho": None, "lag_s": None, "rho_at_lag": None}
    )
    moved = [i for i, n in enumerate(traj.joints) if np.ptp(q[:, i]) > 1e-6]
    phrases = []
    for p in analysis.boundaries.phrases:
        sel = (t >= p.start_s) & (t <= p.end_s)
        if sel.sum() >= 4 and moved:
            phrases.append(metrics.laban_efforts(q[sel][:, moved], traj.rate))
    laban = {
        k: float(np.mean([ph[k] for ph in phrases])) if phrases else 0.0
        for k in ("weight", "time", "space", "flow")
    }
    rom = {n: float(np.ptp(q[:, i])) for i, n in enumerate(traj.joints)}
    rom_share = {n: rom[n] / (robot.joint(n).max - robot.joint(n).min) for n in traj.joints}
    pose = dict(robot.home)
    poses = []
    for c in perf.cues:
        if not c.targets:
            continue
        pose.update(c.targets)
        poses.append(tuple(round(pose[n] / POSE_GRID_DEG) for n in robot.joint_names))
    run = longest = 1 if poses else 0
    for a, b in zip(poses, poses[1:], strict=False):
        run = run + 1 if a == b else 1
        longest = max(longest, run)
    gestures = [c.cause.get("gesture") for c in perf.cues if c.cause.get("kind") == "gesture"]
    ear = None
    if audio is not None:
        from .by_ear import by_ear, music_span

        heard = (0.0, analysis.duration_s) if analysis.score.audio else music_span(analysis.score)
        ear = by_ear(perf, audio[0], audio[1], heard, trajectory=traj)
    expression = {
        "energy_loudness_spearman": ear.rho if ear else None,
        "energy_loudness_twin_p95": ear.twin_p95 if ear else None,
        "energy_note_loudness_spearman": corr["rho"],
        "energy_note_loudness_lag_s": corr["lag_s"],
        "energy_note_loudness_spearman_at_lag": corr["rho_at_lag"],
        "energy_note_loudness_spearman_100ms": raw["rho"],
        **{f"laban_{k}": v for k, v in laban.items()},
        "phrases": len(phrases),
        "range_of_motion_deg": rom,
        "range_of_motion_share": rom_share,
        "mean_range_of_motion_share": float(
            np.mean([rom_share[n] for n in traj.joints if rom[n] > 0])
        )
        if any(rom.values())
        else 0.0,
        "distinct_poses": len(set(poses)),
        "distinct_gestures": len({g for g in gestures if g}),
        "longest_repetition": longest,
    }
    # ---- safety
    lo = np.array([robot.joint(n).min for n in traj.joints])
    hi = np.array([robot.joint(n).max for n in traj.joints])
    vmax = np.array([robot.joint(n).max_speed_dps for n in traj.joints])
    cue_limit = sum(
        1 for c in perf.cues for j, v in c.targets.items() if not robot.joint(j).contains(v)
    )
    safety = {
        "limit_violations": int(((q < lo - 1e-6) | (q > hi + 1e-6)).sum()) + cue_limit,
        "speed_violations": int((np.abs(qd) > vmax * (1 + 1e-6) + 1e-9).sum()),
        # over the cues that set a goal: a sustain drift is meant to be cut short by the next note
        "reached_share": _reached_share(perf, traj),
        "worst_lateness_ms": traj.report.worst_lateness * 1e3,
        "cues": len(perf.cues),
    }
    return {"timing": timing, "expression": expression, "safety": safety}


def _reached_share(perf: Performance, traj: Trajectory) -> float:
    goals = [r for r in traj.report.reaches if perf.cues[r.cue].cause.get("kind") != "sustain"]
    return sum(r.reached for r in goals) / len(goals) if goals else 1.0


def flatten(result: dict) -> dict[str, float | None]:
    """``{"timing.onset_f_measure": 0.8, ...}`` with the per-joint maps left out (a metric that
    is not defined for the song stays, as ``None``)."""
    out: dict[str, float | None] = {}
    for group, values in result.items():
        for k, v in values.items():
            if v is None or isinstance(v, int | float):
                out[f"{group}.{k}"] = v
    return out


__all__ = ["GROUPS", "evaluate", "flatten", "metrics"]
