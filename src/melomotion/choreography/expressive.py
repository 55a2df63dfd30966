"""The ``expressive`` preset: a dance mapping beyond the thesis, and the default.

The thesis mapping (one note per beat, |pitch - 60| with no direction, displacements clipped at the
limits, long notes accelerating harder) is kept as the ``thesis`` preset. This one follows what the
thesis's own criteria and audience asked for (thesis 3.1, 6.2): variety, vertical motion on rising
melodies, stops on rests, motion that fits the servo. Its rules, each named in every cue's
``cause.rule``:

1. **events at every melody note the servos can follow**: the melody's monophonic line, keeping a
   note when at least ``MIN_IOI`` (0.12 s) has passed since the last kept one;
2. **direction from the contour**: within its phrase (LBDM; phrases under 8 notes join the one
   before), a note's height is its place between
   the phrase's lowest and highest pitch, -1..1; high is up/outward (``both`` joints: positive;
   ``positive`` joints: further out; ``negative`` joints, whose home is their upper end: nearer
   home), so a rising melody moves up and a falling one down;
3. **amplitude from interval and loudness**: ``0.3 + 0.5 * velocity (normalised over the piece) +
   0.2 * interval / octave``, grown or shrunk by up to 30 % by the dynamics trend of the last notes
   and the note's own amplitude gradient (thesis eq. 5.12): a crescendo grows;
4. **speed and acceleration from loudness and articulation** (Laban Time and Weight): short loud
   notes sudden (full speed, high acceleration), long soft notes sustained (slower, gentler);
5. **long notes keep moving** while they sound (a slow drift of up to 8 % of each joint's range,
   as loud as the note, lasting the note; cause ``sustain``), and **rests stop the motion** at the
   note-off (a hold cue on the pose reached) and, when two beats or
   longer, send the robot home;
6. **phrases change the lead**: each LBDM phrase gives full amplitude to one joint group and 45 % to
   the others, the lead passing from group to group;
7. **several tracks**: with a beat track (``--tracks melody=1,beat=2``; default: a drum track, if
   any), its onsets drive small alternating beats of the head and base groups, the melody the rest;
8. **safe poses**: on a robot with an arm model (the KHR-1), a step that would put an arm into
   the torso or hips is shortened until it does not (``cause.collision_avoided``);
9. **servo-aware**: every target is reachable from the previous one within the joint's speed and
   acceleration limits in the time available, or its displacement is scaled down (``cause.scaled``);
   with the show's landing lead each pose then arrives on its note.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..analysis import Analysis
from ..analysis.surfaces import Rest
from ..errors import InputError
from ..gestures.collision import collisions
from ..music.score import Note, Track
from ..robots import Robot
from ..robots.dynamics import move_time, reachable_distance
from .performance import Cue

MIN_IOI = 0.12
LONG_REST_BEATS = 2
ACC_FULL = 50.0
REACH_MARGIN = 0.97
MIN_PHRASE_NOTES = 8
SUSTAIN_MIN_S = 0.35  # notes at least this long drift while they sound
SUSTAIN_DELAY_S = 0.04
SUSTAIN_SHARE = 0.08  # of the joint's range, at full loudness


@dataclass(frozen=True, slots=True)
class ExpressivePreset:
    name: str = "expressive"
    min_ioi: float = MIN_IOI
    follower_share: float = 0.45
    beat_amplitude: float = 0.35

    def to_dict(self) -> dict:
        return asdict(self)


def _height(pitch: int, lo: int, hi: int) -> float:
    return 0.0 if hi == lo else 2 * (pitch - lo) / (hi - lo) - 1


def _target(joint, height: float, amp: float) -> float:
    if joint.directions == "both":
        reach = min(joint.max - joint.home, joint.home - joint.min)
        return joint.home + height * amp * reach
    if joint.directions == "positive":
        return joint.home + (0.5 + 0.5 * height) * amp * (joint.max - joint.home)
    return joint.home - (0.5 - 0.5 * height) * amp * (joint.home - joint.min)


def _accel(joint, acc_value: float) -> float:
    return joint.max_accel_dps2 * min(max(acc_value, 1.0), ACC_FULL) / ACC_FULL


def _reachable(robot: Robot, prev: dict, want: dict, dt: float, speed: float, acc: float):
    """Scale each joint's step so it completes in ``dt``; return targets and the smallest scale."""
    out, smallest = {}, 1.0
    for name, v in want.items():
        j = robot.joint(name)
        vmax = min(speed, j.max_speed_dps)
        a = _accel(j, acc)
        step = v - prev[name]
        if move_time(step, vmax, a) <= dt:
            out[name] = v
            continue
        room = reachable_distance(dt, vmax, a) * REACH_MARGIN
        scale = room / abs(step) if step else 1.0
        smallest = min(smallest, scale)
        out[name] = prev[name] + step * scale
    return out, smallest


def _clear(robot: Robot, prev: dict, tg: dict) -> tuple[dict, float]:
    """``tg``, or the largest part of the step from ``prev`` that keeps the arms out of the body
    (the gesture library's collision test); the previous pose is clear by construction."""
    full = {**prev, **tg}
    if not collisions(robot, full):
        return tg, 1.0
    for f in (0.75, 0.5, 0.25, 0.0):
        cand = {k: prev[k] + f * (v - prev[k]) for k, v in tg.items()}
        if not collisions(robot, {**prev, **cand}):
            return cand, f
    return {k: prev[k] for k in tg}, 0.0


def _line(notes, min_ioi: float) -> list[Note]:
    """The melody's top line, thinned to notes at least ``min_ioi`` apart."""
    best: dict[int, Note] = {}
    for n in notes:
        cur = best.get(n.start_tick)
        if cur is None or n.pitch > cur.pitch:
            best[n.start_tick] = n
    out: list[Note] = []
    for t in sorted(best):
        n = best[t]
        if out and n.start_s - out[-1].start_s < min_ioi:
            continue
        out.append(n)
    return out


def expressive_cues(
    analysis: Analysis, robot: Robot, preset: ExpressivePreset, beat_track: Track | None = None
) -> list[Cue]:
    joints = robot.dance_joints
    if not joints:
        raise InputError(None, f"robot {robot.name!r} marks no joint for dance (set dance: true)")
    beat_joints = (
        [j for j in joints if j.group in ("head", "base")] if beat_track is not None else []
    )
    melody_joints = [j for j in joints if j not in beat_joints] or joints
    groups = list(dict.fromkeys(j.group for j in melody_joints))
    line = _line(analysis.track.notes, preset.min_ioi)
    if not line:
        raise InputError(analysis.source, "the melody has no notes")
    vels = [n.velocity for n in line]
    vmin, vmax = min(vels), max(vels)
    # phrases (LBDM) of at least MIN_PHRASE_NOTES notes: shorter ones join the one before
    bounds: list[tuple[float, float]] = []
    count = 0
    for p in analysis.boundaries.phrases:
        n_notes = p.last_note - p.first_note + 1
        if bounds and count < MIN_PHRASE_NOTES:
            bounds[-1] = (bounds[-1][0], p.end_s)
            count += n_notes
        else:
            bounds.append((p.start_s, p.end_s))
            count = n_notes
    if len(bounds) > 1 and count < MIN_PHRASE_NOTES:
        last = bounds.pop()
        bounds[-1] = (bounds[-1][0], last[1])
    bounds = bounds or [(line[0].start_s, line[-1].end_s)]

    def phrase_of(t: float) -> int:
        for i, (_a, b) in enumerate(bounds):
            if t <= b + 1e-9:
                return i
        return len(bounds) - 1

    ranges: dict[int, tuple[int, int]] = {}
    for n in line:
        i = phrase_of(n.start_s)
        lo, hi = ranges.get(i, (n.pitch, n.pitch))
        ranges[i] = (min(lo, n.pitch), max(hi, n.pitch))
    rests = [s for s in analysis.segments if isinstance(s, Rest)]
    events: list[tuple[float, str, object]] = [(n.start_s, "note", n) for n in line]
    for r in rests:
        before = [n.end_s for n in line if n.start_s < r.start_s]
        if before:  # the rest is handled at the note-off that starts it
            events.append((max(before), "rest", r))
    if beat_track is not None and beat_joints:
        for k, n in enumerate(_line(beat_track.notes, max(preset.min_ioi, 0.2))):
            events.append((n.start_s, "beat", (k, n)))
    events.sort(key=lambda e: (e[0], e[1] != "rest"))

    pos = dict(robot.home)
    last_t = -1.0
    cues: list[Cue] = []
    prev_pitch = None
    recent: list[int] = []
    for t, kind, item in events:
        dt = max(t - last_t, 1e-3) if cues else max(t, 1.0)
        if kind == "rest":
            rest = item
            # the note-off before the rest: hold what has been reached
            t_hold = max(t, last_t)
            cues.append(
                Cue(
                    t_hold,
                    {j.name: pos[j.name] for j in melody_joints},
                    None,
                    None,
                    None,
                    {"kind": "rest", "rule": "rests stop the motion", "beats": rest.n_beats},
                )
            )
            last_t = t_hold
            if rest.n_beats >= LONG_REST_BEATS:
                t_home = t_hold + min(0.5, rest.duration_s / 3)
                home = {j.name: j.home for j in melody_joints}
                speed = min(j.max_speed_dps for j in melody_joints) * 0.5
                tg, scale = _reachable(robot, pos, home, t_home - t_hold, speed, 20.0)
                cues.append(
                    Cue(
                        t_home,
                        tg,
                        20.0,
                        speed,
                        None,
                        {
                            "kind": "rest",
                            "rule": "long rests return home",
                            "beats": rest.n_beats,
                            "scaled": round(scale, 4),
                        },
                    )
                )
                pos.update(tg)
                last_t = t_home
            continue
        if kind == "beat":
            k, n = item
            loud = n.velocity / 127
            amp = preset.beat_amplitude * (0.5 + 0.5 * loud)
            want = {j.name: _target(j, 1 if k % 2 == 0 else -1, amp) for j in beat_joints}
            speed = min(j.max_speed_dps for j in beat_joints)
            tg, scale = _reachable(robot, pos, want, dt, speed, 40.0)
            tg, _ = _clear(robot, pos, tg)
            cues.append(
                Cue(
                    t,
                    tg,
                    40.0,
                    speed,
                    None,
                    {
                        "kind": "note",
                        "rule": "beat track drives head and base",
                        "tick": n.start_tick,
                        "pitch": n.pitch,
                        "velocity": n.velocity,
                        "scaled": round(scale, 4),
                    },
                )
            )
            pos.update(tg)
            last_t = t
            continue
        n: Note = item
        ph = phrase_of(n.start_s)
        lo, hi = ranges[ph]
        height = _height(n.pitch, lo, hi)
        loud = 0.7 if vmax == vmin else (n.velocity - vmin) / (vmax - vmin)
        interval = 0.0 if prev_pitch is None else min(abs(n.pitch - prev_pitch) / 12, 1.0)
        recent = (recent + [n.velocity])[-4:]
        trend = (recent[-1] - recent[0]) / 127 if len(recent) > 1 else 0.0
        grad = (
            max(-1.0, min(1.0, n.release_velocity - n.velocity)) / 127 if n.duration_s > 0 else 0.0
        )
        grow = 1 + max(-0.3, min(0.3, 2.0 * trend + grad))
        amp = max(0.15, min(1.0, (0.3 + 0.5 * loud + 0.2 * interval) * grow))
        lead = groups[ph % len(groups)]
        nxt = min((e[0] for e in events if e[0] > t + 1e-9), default=t + n.duration_s)
        legato = min(1.0, n.duration_s / max(nxt - t, 1e-3))
        sudden = 0.6 * loud + 0.4 * (1 - legato)
        speed = min(j.max_speed_dps for j in melody_joints) * (0.4 + 0.6 * sudden)
        acc = ACC_FULL * (0.3 + 0.7 * sudden)
        want = {}
        for j in melody_joints:
            share = 1.0 if (j.group == lead or len(groups) == 1) else preset.follower_share
            want[j.name] = j.clamp(_target(j, height, amp * share))
        tg, scale = _reachable(robot, pos, want, dt, speed, acc)
        tg, clear = _clear(robot, pos, tg)
        rule = (
            "rising: up"
            if prev_pitch is not None and n.pitch > prev_pitch
            else "falling: down"
            if prev_pitch is not None and n.pitch < prev_pitch
            else "repeated: hold height"
        )
        cues.append(
            Cue(
                t,
                tg,
                acc,
                speed,
                None,
                {
                    "kind": "note",
                    "rule": f"expressive ({rule}; lead {lead})",
                    "tick": n.start_tick,
                    "pitch": n.pitch,
                    "velocity": n.velocity,
                    "height": round(height, 4),
                    "amplitude": round(amp, 4),
                    "phrase": ph,
                    "scaled": round(scale, 4),
                },
            )
        )
        pos.update(tg)
        last_t = t
        prev_pitch = n.pitch
        # a long note keeps moving while it sounds: a slow drift, as loud as the note
        hold = min(n.duration_s, nxt - t)
        if hold >= SUSTAIN_MIN_S:
            t2 = t + SUSTAIN_DELAY_S
            drift = {}
            for j in melody_joints:
                span = j.max - j.min
                d = SUSTAIN_SHARE * span * (0.3 + 0.7 * loud) * (1 if height >= 0 else -1)
                drift[j.name] = j.clamp(pos[j.name] + d)
            dur = hold - SUSTAIN_DELAY_S - 0.02
            dist = max(abs(drift[k] - pos[k]) for k in drift)
            if dist > 0.5 and dur > 0:
                sp = min(min(j.max_speed_dps for j in melody_joints), max(dist / dur, 1.0))
                tg2, scale2 = _reachable(robot, pos, drift, dur, sp, 10.0)
                tg2, _ = _clear(robot, pos, tg2)
                cues.append(
                    Cue(
                        t2,
                        tg2,
                        10.0,
                        sp,
                        None,
                        {
                            "kind": "sustain",
                            "rule": "long notes keep moving while they sound",
                            "tick": n.start_tick,
                            "scaled": round(scale2, 4),
                        },
                    )
                )
                pos.update(tg2)
                last_t = t2
    return cues
